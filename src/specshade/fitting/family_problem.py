r"""The fitter's problem: one family, degrees, squarings, ``n`` and criterion in the scaled
variable, its constraints (the base held decreasing, a rational's denominator away from 0,
the relative criterion's bound) and the steps that solve it: a linear start, sequential
linear programming, the exchange of the error's extrema. :mod:`specshade.fitting.families`
runs them (see its notes) and polishes their result.
"""

from __future__ import annotations

import math

import numpy as np
from scipy import optimize

from .. import _srgb
from ..defaults import CUT_HEIGHT, EPICENTER
from .family_forms import (
    _LIVE_LOBE,
    _base_and_gradient,
    _polynomial,
    _power_rows,
    cut_height,
    cut_point,
)

SCALE_EPICENTER = EPICENTER
# Where the base is held decreasing, its slope in the scaled variable is held at or under
# minus this times that of (1 - x)^(n/2^j) at the peak.
SLOPE_MARGIN = 1e-5
# Denominators of pow2-rational stay at or above this on [0, 1]: no pole, no division by a
# number float32 cannot hold well.
DENOMINATOR_MIN = 1e-3
# Where the absolute criterion's grid stops being dense: the lobe is below this.


def _rescaled(family: str, degrees: tuple, coefficients, scale: float, into_x: bool) -> tuple:
    """Each coefficient of $x^{k+1}$ divided by ``scale^(k+1)`` (``into_x``) or multiplied
    by it; for ``pow2-rational``, the numerator's and the denominator's apart."""
    split = [len(coefficients)] if family != "pow2-rational" else [degrees[0], len(coefficients)]
    parts = [coefficients[start:stop] for start, stop in zip([0, *split[:-1]], split)]
    return tuple(
        float(c) / scale ** (k + 1) if into_x else float(c) * scale ** (k + 1)
        for part in parts
        for k, c in enumerate(part)
    )


class _Problem:
    """One fit: family, degrees, ``j``, ``n``, criterion, in the scaled variable $u$;
    ``bound`` is the largest $|f - t^n|$ on [0, 1] that a relative fit may reach (``None``:
    no bound)."""

    def __init__(self, family, degrees, squarings, n, criterion, epicenter, bound=None):
        self.family, self.degrees, self.squarings = family, tuple(degrees), squarings
        self.n, self.criterion, self.epicenter = n, criterion, epicenter
        self.bound = bound if criterion == "relative" else None
        self.m = 2**squarings
        self.scale = 1.0 - SCALE_EPICENTER ** (1.0 / n)
        self.u_max = 1.0 / self.scale  # x = 1
        if criterion == "relative":
            self.u_end = (1.0 - epicenter ** (1.0 / n)) / self.scale
        else:
            self.u_end = self.u_max
        self.size = sum(degrees) if family != "spherical-gaussian" else 1
        # Where the base's shape is held (decreasing while its power exceeds CUT_HEIGHT),
        # and where the bound is checked: all of [0, 1], dense where the lobe lives.
        self.whole = self.grid(257, whole=True)
        self.bound_grid = self.grid(1025, whole=True)
        self.bound_u = self.bound_grid
        # Points where a step turned the base (see held_at_turn): held decreasing from then
        # on, with a slope at most minus this (a tie at 0 would let it turn between them).
        self.turns: list = []
        self._cuts: dict = {}
        self.slope_margin = SLOPE_MARGIN * (n / self.m) * self.scale
        self.check_u = self.grid(4001, whole=True)

    def grid(self, points: int, whole: bool = False) -> np.ndarray:
        """Chebyshev-Lobatto points where the lobe lives, uniform points past it (the
        epicenter alone for the relative criterion, unless ``whole``)."""
        k = np.arange(points)
        if self.criterion == "relative" and not whole:
            return 0.5 * self.u_end * (1.0 - np.cos(np.pi * k / (points - 1)))
        live = min((1.0 - _LIVE_LOBE ** (1.0 / self.n)) / self.scale, self.u_max)
        dense = 0.5 * live * (1.0 - np.cos(np.pi * k / (points - 1)))
        return np.unique(np.concatenate([dense, np.linspace(0.0, self.u_max, points // 3)]))

    def target(self, u):
        return (1.0 - self.scale * u) ** self.n

    def cut_x(self, a) -> float:
        """:func:`cut_point` of ``a`` (in $x$), remembered for the last few ``a``: the
        fitter asks for the same one several times, and each is a polynomial's roots."""
        key = np.asarray(a, dtype=float).tobytes()
        cut = self._cuts.get(key)
        if cut is None:
            if len(self._cuts) >= 16:
                self._cuts.clear()
            cut = self._cuts[key] = cut_point(self.family, self.degrees, self.in_x(a), 1.0)
        return cut

    def cut_u(self, a) -> float:
        return self.cut_x(a) / self.scale

    def in_x(self, a) -> tuple:
        """Scaled coefficients back in $x$."""
        return _rescaled(self.family, self.degrees, a, self.scale, into_x=True)

    def error(self, a, u, with_jacobian: bool = False, cut=None, criterion=None):
        """The error under the criterion (or ``criterion``) at ``u`` (and its Jacobian in
        ``a``); ``cut`` is :meth:`cut_u` of ``a`` where the caller has it."""
        criterion = self.criterion if criterion is None else criterion
        b, gradient = _base_and_gradient(self.family, self.degrees, a, u)
        live = (u < (self.cut_u(a) if cut is None else cut)) & (b > 0.0)
        b = np.where(live, b, 0.0)
        f = b**self.m
        y = self.target(u)
        if criterion == "relative":
            e = f / y - 1.0
        elif criterion == "display":
            e = _srgb.STEPS * (_srgb.srgb_encode(f) - _srgb.srgb_encode(y))
        else:
            e = f - y
        if not with_jacobian:
            return e
        d = (self.m * b ** (self.m - 1))[:, None] * gradient * live[:, None]
        if criterion == "relative":
            d = d / y[:, None]
        elif criterion == "display":
            d = (_srgb.STEPS * _srgb.srgb_slope(f))[:, None] * d
        return e, (d, live)

    def cut_height(self, a) -> float:
        """How far the lobe falls at its cut (:func:`cut_height`)."""
        if self.family == "spherical-gaussian":
            return 0.0
        return cut_height(self.family, self.degrees, self.squarings, self.in_x(a), self.cut_x(a))

    def absolute_error(self, a, u=None, criterion: str = "absolute") -> float:
        """The largest $|f - t^n|$ (or display error, under ``criterion="display"``) on
        ``u`` (default :attr:`check_u`) and at the cut, past which the lobe is 0 and the
        error that of $t^n$ against 0; ``inf`` where not finite."""
        u = self.check_u if u is None else u
        cut = self.cut_u(a)
        with np.errstate(all="ignore"):
            e = self.error(a, u, cut=cut, criterion=criterion)
        if not np.all(np.isfinite(e)):
            return math.inf
        at_cut = self.target(np.array([cut]))[0] if cut < self.u_max else 0.0
        if criterion == "display":
            at_cut = float(_srgb.display_steps(at_cut, 0.0))
        return max(float(np.max(np.abs(e))), float(at_cut))

    def held_at_turn(self, a) -> bool:
        """Where ``a`` turns the base too high (between the points held decreasing), hold
        the rise from then on: points from the turn to where it falls again; whether there
        was such a turn."""
        if self.family == "spherical-gaussian" or self.cut_height(a) <= CUT_HEIGHT:
            return False
        turn = self.cut_u(a)
        grid = np.linspace(turn, min(turn * 1.05 + 1e-3, self.u_max), 2049)
        with np.errstate(all="ignore"):
            b, _ = _base_and_gradient(self.family, self.degrees, a, grid)
        rising = np.flatnonzero(np.diff(b) >= 0.0)
        end = grid[rising[-1] + 1] if rising.size else grid[1]
        self.turns.extend(np.linspace(turn, end, 9))
        return True

    def admissible(self, a) -> bool:
        """Whether ``a`` keeps the lobe from jumping (its cut falls by at most
        :data:`~specshade.defaults.CUT_HEIGHT`), a rational's denominator away from 0, and
        the bound (if any)."""
        if self.family == "pow2-rational" and not _denominator_holds(self, a):
            return False
        if self.cut_height(a) > CUT_HEIGHT:
            return False
        return self.bound is None or self.absolute_error(a) <= self.bound

    def monotone_rows(self, a, u):
        """Linear constraints ``A d <= c`` on a step ``d``: the base decreasing on
        :attr:`whole` up to where its power falls under a quarter of
        :data:`~specshade.defaults.CUT_HEIGHT` (so that it meets 0, or turns only where
        the lobe is below that), and positive on the epicenter (the relative criterion's
        points of ``u``)."""
        if self.family == "spherical-gaussian":
            # 2^(-s u) decreases for s > 0: -(s + d) <= -tiny.
            return np.array([[-1.0]]), np.array([a[0] - 1e-9])
        grid = np.concatenate([self.whole, u, np.asarray(self.turns, dtype=float)])
        grid = np.unique(grid[(grid >= 0.0) & (grid <= self.u_max)])
        with np.errstate(all="ignore"):
            b, _ = _base_and_gradient(self.family, self.degrees, a, grid)
        alive = b > (0.25 * CUT_HEIGHT) ** (1.0 / self.m)
        dead = np.flatnonzero(~alive)
        held = grid[: dead[0]] if dead.size else grid
        rows, limits = [], []
        if self.family == "pow2-poly":
            d = self.degrees[0]
            derivative = np.stack([k * held ** (k - 1) for k in range(1, d + 1)], axis=1)
            rows.append(derivative)
            limits.append(-(derivative @ a) - self.slope_margin)
            if self.criterion == "relative":
                on = u[u <= self.u_end]
                values = _power_rows(on, d)
                rows.append(-values)
                limits.append(1.0 + values @ a)  # 1 + sum (a + d) u^k >= 0
        else:
            dp, dq = self.degrees
            p, q = _polynomial(held, a[:dp]), _polynomial(held, a[dp:])
            dp_rows = np.stack([k * held ** (k - 1) for k in range(1, dp + 1)], axis=1)
            dq_rows = np.stack([k * held ** (k - 1) for k in range(1, dq + 1)], axis=1)
            p_prime, q_prime = dp_rows @ a[:dp], dq_rows @ a[dp:]
            # N = p' q - p q' <= 0, linearized in (dp, dq).
            value = p_prime * q - p * q_prime
            gradient = np.concatenate(
                [
                    dp_rows * q[:, None] - _power_rows(held, dp) * q_prime[:, None],
                    p_prime[:, None] * _power_rows(held, dq) - p[:, None] * dq_rows,
                ],
                axis=1,
            )
            rows.append(gradient)
            limits.append(-value - self.slope_margin)
            # q >= DENOMINATOR_MIN on all of [0, 1] (linear in the denominator).
            everywhere = np.linspace(0.0, self.u_max, 64)
            q_rows = _power_rows(everywhere, dq)
            q_now = _polynomial(everywhere, a[dp:])
            rows.append(np.concatenate([np.zeros((everywhere.size, dp)), -q_rows], axis=1))
            limits.append(q_now - DENOMINATOR_MIN)
            if self.criterion == "relative":
                on = u[u <= self.u_end]
                p_rows = _power_rows(on, dp)
                rows.append(np.concatenate([-p_rows, np.zeros((on.size, dq))], axis=1))
                limits.append(_polynomial(on, a[:dp]))
        return np.concatenate(rows), np.concatenate(limits)

    def bound_rows(self, a):
        r"""Linear constraints ``A d <= c`` holding $|f - t^n| \le$ :attr:`bound` (to first
        order) at the live points of :attr:`bound_u`, in units of the bound; empty without
        a bound."""
        if self.bound is None:
            return np.zeros((0, self.size)), np.zeros(0)
        with np.errstate(all="ignore"):
            e, (jacobian, live) = self.error(
                a, self.bound_u, with_jacobian=True, criterion="absolute"
            )
        e, jacobian = e[live] / self.bound, jacobian[live] / self.bound
        return np.concatenate([jacobian, -jacobian]), np.concatenate([1.0 - e, 1.0 + e])


def _linear_start(problem: _Problem, u: np.ndarray) -> np.ndarray:
    r"""The base fitted to $g = t^{n/2^j}$ by one linear program (weighted so that its error
    is the criterion's, to first order)."""
    if problem.family == "spherical-gaussian":
        # 2^(-s u) = e^(-n x) matches t^n to second order at the peak.
        return np.array([problem.n * problem.scale / math.log(2.0)])
    m, n = problem.m, problem.n
    x = problem.scale * u
    g = (1.0 - x) ** (n / m)
    if problem.criterion == "relative":
        weight = m / np.maximum(g, 1e-300)
        keep = np.ones_like(u, dtype=bool)
    else:
        weight = m * g ** (m - 1)
        if problem.criterion == "display":
            weight = weight * _srgb.STEPS * _srgb.srgb_slope(g**m)
        keep = g**m > _LIVE_LOBE
    u, g, weight = u[keep], g[keep], weight[keep]
    if problem.family == "pow2-poly":
        rows = _power_rows(u, problem.degrees[0])
        residual = 1.0 - g  # B - g = 1 - g + rows @ a
    else:
        dp, dq = problem.degrees
        rows = np.concatenate([_power_rows(u, dp), -g[:, None] * _power_rows(u, dq)], axis=1)
        residual = 1.0 - g  # p - g q
    size = rows.shape[1]
    weighted = rows * weight[:, None]
    a_ub = np.block([[weighted, -np.ones((u.size, 1))], [-weighted, -np.ones((u.size, 1))]])
    b_ub = np.concatenate([-residual * weight, residual * weight])
    zero = np.zeros(size)
    cost = np.zeros(size + 1)
    cost[-1] = 1.0
    bounds = [(None, None)] * size + [(0.0, None)]
    start = _taylor_start(problem)
    for _ in range(TURN_RETRIES):
        mono_a, mono_b = problem.monotone_rows(zero, u)  # on the points kept
        # At a = 0 the linearized constraints are exact for polynomials; for rationals they
        # are a first approximation, enforced exactly by the next stage.
        result = optimize.linprog(
            cost,
            A_ub=np.concatenate([a_ub, np.concatenate([mono_a, np.zeros((len(mono_a), 1))], 1)]),
            b_ub=np.concatenate([b_ub, mono_b]),
            bounds=bounds,
            method="highs",
        )
        if result.status != 0:
            break
        start = np.asarray(result.x[:size])
        if not problem.held_at_turn(start):  # else: again, with the turn held
            break
    return start


def _taylor_start(problem: _Problem) -> np.ndarray:
    """The base's Taylor coefficients of $(1 - x)^{n/2^j}$ (numerator only for rationals)."""
    alpha = problem.n / problem.m
    d = problem.degrees[0]
    series, term = [], 1.0
    for k in range(1, d + 1):
        term *= -(alpha - k + 1) / k
        series.append(term * problem.scale**k)
    if problem.family == "pow2-rational":
        series = series + [0.0] * problem.degrees[1]
    return np.array(series)


# How many times one SLP run (or linear start) holds a turn and tries again.
TURN_RETRIES = 8


def _max_error(problem, a, u) -> float:
    with np.errstate(all="ignore"):
        e = problem.error(a, u)
    return float(np.max(np.abs(e))) if np.all(np.isfinite(e)) else math.inf


def _feasible(problem, a, u) -> bool:
    rows, limits = problem.monotone_rows(np.asarray(a, float), u)
    # The constraints of a zero step: the current point itself.
    return bool(np.all(limits >= -1e-12)) and problem.admissible(np.asarray(a, float))


def _slp(
    problem: _Problem,
    a: np.ndarray,
    u: np.ndarray,
    iterations: int = 40,
    radius: float = 0.25,
    enough: float = 0.0,
):
    """Sequential linear programming with a trust region (``radius``, relative to each
    coefficient), from ``a``, on the points ``u``; a step is kept only where the error
    falls and the result stays :meth:`~_Problem.admissible`; it stops once the error is at
    or under ``enough``."""
    best = _max_error(problem, a, u)
    size = a.size
    stalls = 0
    turns_held = 0
    for _ in range(iterations):
        with np.errstate(all="ignore"):
            e, (jacobian, _) = problem.error(a, u, with_jacobian=True)
        mono_a, mono_b = problem.monotone_rows(a, u)
        bound_a, bound_b = problem.bound_rows(a)
        # In units of the current error, so that HiGHS's tolerances (1e-7) stay far below
        # the errors it weighs, which reach 1e-8 and less.
        unit = best if best > 0.0 else 1.0
        e, jacobian = e / unit, jacobian / unit
        a_ub = np.block(
            [
                [jacobian, -np.ones((u.size, 1))],
                [-jacobian, -np.ones((u.size, 1))],
                [mono_a, np.zeros((mono_a.shape[0], 1))],
                [bound_a, np.zeros((bound_a.shape[0], 1))],
            ]
        )
        b_ub = np.concatenate([-e, e, mono_b, bound_b])
        scale = np.maximum(np.abs(a), 1e-3)
        bounds = [(-radius * s, radius * s) for s in scale] + [(0.0, None)]
        cost = np.zeros(size + 1)
        cost[-1] = 1.0
        result = optimize.linprog(cost, A_ub=a_ub, b_ub=b_ub, bounds=bounds, method="highs")
        if result.status != 0:
            radius *= 0.25
            if radius < 1e-12:
                break
            continue
        step = result.x[:size]
        if best - unit * result.x[-1] <= 1e-9 * best:  # no gain left within this radius
            radius *= 0.1
            if radius < 1e-5:
                break
            continue
        candidate = a + step
        error = _max_error(problem, candidate, u)
        if error < best and turns_held < TURN_RETRIES and problem.held_at_turn(candidate):
            turns_held += 1
            continue  # the same step again, the turn held
        if error < best and problem.admissible(candidate):
            gain = (best - error) / best if best > 0 else 0.0
            a, best = candidate, error
            if np.max(np.abs(step) / scale) > 0.5 * radius:
                radius = min(radius * 2.0, 4.0)
            stalls = stalls + 1 if gain < 1e-9 else 0
            if stalls >= 2 or best <= enough:
                break
        else:
            radius *= 0.25
            if radius < 1e-12:
                break
    return a, best


def _local_extrema(problem, a, points: int = 4001, criterion=None) -> np.ndarray:
    """The local extrema of the error (under ``criterion``, by default the problem's), on a
    fine grid, refined by a bounded scalar search."""
    whole = criterion is not None and criterion != problem.criterion
    u = problem.grid(points, whole=whole or criterion == "absolute")
    cut = problem.cut_u(a)
    e = np.abs(problem.error(a, u, cut=cut, criterion=criterion))
    inner = np.flatnonzero((e[1:-1] >= e[:-2]) & (e[1:-1] >= e[2:])) + 1
    indices = np.unique(np.concatenate([inner, [0, u.size - 1]]))
    top = indices[np.argsort(e[indices])[::-1][: 3 * (problem.size + 2)]]
    found = [u[i] for i in top]
    for i in top:
        low, high = u[max(i - 1, 0)], u[min(i + 1, u.size - 1)]
        if high <= low:
            continue

        def negative(v):
            return -abs(float(problem.error(a, np.array([v]), cut=cut, criterion=criterion)[0]))

        result = optimize.minimize_scalar(
            negative,
            bounds=(low, high),
            method="bounded",
            options={"xatol": 1e-13 * (high - low)},
        )
        found.append(float(result.x))
    return np.array(found)


def _denominator_holds(problem: _Problem, a) -> bool:
    """Whether a rational's denominator stays at or above :data:`DENOMINATOR_MIN` on
    [0, 1] (checked where :meth:`_Problem.monotone_rows` holds it)."""
    dp = problem.degrees[0]
    everywhere = np.linspace(0.0, problem.u_max, 64)
    return bool(np.all(_polynomial(everywhere, np.asarray(a)[dp:]) >= DENOMINATOR_MIN))


# --------------------------------------------------------------------------- the public fit
