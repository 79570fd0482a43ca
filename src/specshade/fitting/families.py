r"""A multi-parameter minimax fitter for the division-free and rational lobe families.

The families (:mod:`specshade.lobes.pow2_poly`, :mod:`~specshade.lobes.pow2_rational`,
:mod:`~specshade.lobes.spherical_gaussian`) all have the form $f(t) = B(x)^{2^j}$ with
$x = 1 - t$ and a base $B$ with $B(0) = 1$:

* ``pow2-poly``: $B = 1 + c_1 x + \dots + c_d x^d$;
* ``pow2-rational``: $B = (1 + p_1 x + \dots)/(1 + q_1 x + \dots)$;
* ``spherical-gaussian``: $B = 2^{-\lambda x}$, $j = 0$.

Each base is cut to 0 from its first zero or turning point in $(0, 1]$ on
(:func:`cut_point`), so every lobe is monotone, at most 1, and exactly 1 at the peak.

Two criteria (:data:`CRITERIA`):

* ``"relative"``: $\max |f/t^n - 1|$ on the epicenter $t^n \ge y_e$ (the paper's);
* ``"absolute"``: $\max |f - t^n|$ on all of $[0, 1]$ (8-bit lossless is $\le 0.5/255$).

Algorithm
---------
1. A linear start: the base is fitted to $g = t^{n/2^j}$, for which the problem is linear
   in the coefficients (a polynomial directly, a rational through $p - g q$), by a linear
   program (:func:`scipy.optimize.linprog`, HiGHS) on a grid, with the monotonicity of the
   base as linear constraints.
2. Sequential linear programming with a trust region on the true error of $B^{2^j}$: at
   each step the error is linearized in the coefficients, the linear minimax step is solved
   on the grid, and it is kept only where the true largest error falls.
3. Exchange: the local extrema of the error on a fine grid are refined by a bounded scalar
   search and added to the grid; step 2 runs again. Two rounds are enough for 4
   significant digits of the error.
4. Polish (absolute criterion, four coefficients or more: ``pow2-poly`` of degree 4): the
   cut makes that problem non-smooth, and steps 2 and 3 can stop well above a nearby
   minimum; Nelder-Mead on the largest error, the cut's included, restarted while it
   gains, then step 3 once more (:func:`_polish`). On the shipped columns of degree 4 it
   lowered the error by 6 % (one squaring) and 11 % (none) at the median ``n``, by up to
   25 % and more. Fits of fewer coefficients (degree 3, the rationals) gained nothing
   measurable from it (under 0.01 %, at n = 3 to 700) and skip it.

The variable is scaled by the epicenter's width $X = 1 - 0.6^{1/n}$ (so $u = x/X$), which
keeps every coefficient near 1 whatever ``n``; the results are given in $x$.

Under the relative criterion the base is held decreasing and positive on the epicenter, so
the cut lies past it; under the absolute criterion the base is held decreasing up to its
cut, which may fall anywhere.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import lru_cache

import numpy as np
from scipy import optimize

from .. import _srgb
from .._validation import validate_choice, validate_epicenter, validate_exponent
from ..defaults import CUT_HEIGHT, EPICENTER, MAX_ABSOLUTE_ERROR, MAX_SQUARINGS
from ..forms.families import CRITERIA, check_bound_option
from ..forms.families import check_criterion_option as check_criterion
from .family_forms import (  # noqa: F401 - the bases and the measurement: this module's too
    _LIVE_LOBE,
    _NO_CUT,
    _base_and_gradient,
    _polynomial,
    _power_rows,
    cut_height,
    cut_point,
    family_lobe,
    measure_lobe,
    measurement_grid,
)

__all__ = [
    "CRITERIA",
    "FAMILIES",
    "FamilyFit",
    "check_bound",
    "check_criterion",
    "cut_point",
    "family_lobe",
    "fit_family",
    "measure_lobe",
    "scaled_coefficients",
]

FAMILIES = ("pow2-poly", "pow2-rational", "spherical-gaussian")
SCALE_EPICENTER = EPICENTER
# Where the base is held decreasing, its slope in the scaled variable is held at or under
# minus this times that of (1 - x)^(n/2^j) at the peak.
SLOPE_MARGIN = 1e-5
# Denominators of pow2-rational stay at or above this on [0, 1]: no pole, no division by a
# number float32 cannot hold well.
DENOMINATOR_MIN = 1e-3
# Where the absolute criterion's grid stops being dense: the lobe is below this.


@dataclass(frozen=True)
class FamilyFit:
    """A fitted member of a family.

    ``coefficients`` are in $x = 1 - t$, lowest degree first, without the constant 1
    (``pow2-rational``: the numerator's, then the denominator's; ``spherical-gaussian``:
    ``(lambda,)``); ``cut`` is the $x$ from which the base is 0 (2.0: none in $[0, 1]$);
    ``error`` the largest error under ``criterion`` and ``absolute_error`` the largest
    $|f - t^n|$ on [0, 1], measured on the formula itself; ``bound`` the largest absolute
    error the relative fit was held to (``None``: none, and under the absolute criterion),
    and ``least_bound`` the smallest bound the form meets where the bound asked for was out
    of its reach (then ``bound`` is :data:`BOUND_SLACK` times it), else ``None``.
    """

    family: str
    n: float
    degrees: tuple
    squarings: int
    criterion: str
    epicenter: float
    coefficients: tuple
    cut: float
    error: float
    absolute_error: float = math.nan
    bound: float | None = None
    least_bound: float | None = None
    display_error: float = math.nan


# --------------------------------------------------------------------------- the problem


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


def scaled_coefficients(family: str, degrees: tuple, n: float, coefficients) -> tuple:
    """Coefficients in $x$ of a fit of ``n`` in the scaled variable that the fitter starts
    from (the inverse of what a fit returns), as the tables chain their fits.

    Examples
    --------
    >>> scaled_coefficients("pow2-poly", (1,), 1.0, (-1.0,))
    (-0.4,)
    """
    scale = 1.0 - SCALE_EPICENTER ** (1.0 / n)
    return _rescaled(family, tuple(degrees), coefficients, scale, into_x=False)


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


def _solve(problem: _Problem, start=None) -> tuple[np.ndarray, float]:
    """The fit from the linear start (or ``start``): ``(a, error)``, the error ``inf``
    where neither start is :meth:`~_Problem.admissible` (under a bound, see
    :func:`fit_from_starts`)."""
    u = problem.grid(257)
    a = _linear_start(problem, u) if start is None else np.asarray(start, dtype=float)
    if not _feasible(problem, a, u) and problem.bound is not None:
        a = _within_bound(problem, a)
    if not _feasible(problem, a, u) and start is not None:
        a = _linear_start(problem, u)
        if not _feasible(problem, a, u) and problem.bound is not None:
            a = _within_bound(problem, a)
    if not _feasible(problem, a, u):
        return a, math.inf
    # A start from a neighbouring fit is close: a small trust region first.
    radius = 0.25 if start is None else 0.02
    a, _ = _slp(problem, a, u, radius=radius)
    for _ in range(2):
        u = np.unique(np.concatenate([u, _local_extrema(problem, a)]))
        if problem.bound is not None:
            extrema = _local_extrema(problem, a, criterion="absolute")
            problem.bound_u = np.unique(np.concatenate([problem.bound_grid, extrema]))
        a, _ = _slp(problem, a, u, radius=0.02)
    problem.bound_u = problem.bound_grid
    return a, _max_error(problem, a, u)


def _within_bound(problem: _Problem, a) -> np.ndarray:
    """``a`` moved under the bound by steps that lower the absolute error (from a start
    that the bound alone refuses, such as the fit of a neighbouring ``n``); ``a`` itself
    where it is not continuous or no such steps reach the bound."""
    a = np.asarray(a, dtype=float)
    absolute = _Problem(
        problem.family, problem.degrees, problem.squarings, problem.n, "absolute", SCALE_EPICENTER
    )
    if not absolute.admissible(a):
        return a
    moved, _ = _slp(absolute, a, absolute.grid(257), radius=0.02, enough=0.999 * problem.bound)
    return moved


# The polish of a bounded relative fit: the bound a little inside, and the penalty per
# unit of excess over it.
BOUND_MARGIN = 1e-7
BOUND_PENALTY = 1e3
# Nelder-Mead's polish of an absolute fit: at most this many restarts, each of at most
# POLISH_ITERATIONS evaluations per coefficient, while a restart gains more than
# POLISH_GAIN of the error.
POLISH_RESTARTS = 3
POLISH_ITERATIONS = 300
POLISH_GAIN = 1e-4
POLISH_POINTS = 1025
# Below this absolute error a fit is exact up to float64 rounding: nothing to polish.
POLISH_FLOOR = 1e-12
# The polish runs for fits of at least this many coefficients (see fit_from_starts).
POLISH_SIZE = 4


def _absolute_error(problem: _Problem, a, u) -> float:
    """The largest error under the problem's criterion (absolute or display) on ``u`` and
    at the cut itself, past which the error is that of $t^n$ (largest at the cut, which a
    grid only brackets); ``inf`` where not finite or not :meth:`~_Problem.admissible` (a
    lobe that would jump)."""
    a = np.asarray(a, dtype=float)
    if not problem.admissible(a):
        return math.inf
    return problem.absolute_error(a, u, problem.criterion)


def _objective(problem: _Problem, a, u) -> float:
    """What the polish minimizes: :func:`_absolute_error` under the absolute and display
    criteria; under the relative one the largest relative error on ``u``, ``inf`` where
    ``a`` is not :meth:`~_Problem.admissible` (the bound broken, or a jump)."""
    if problem.criterion != "relative":
        return _absolute_error(problem, a, u)
    a = np.asarray(a, dtype=float)
    if problem.cut_height(a) > CUT_HEIGHT or (
        problem.family == "pow2-rational" and not _denominator_holds(problem, a)
    ):
        return math.inf
    error = _max_error(problem, a, u)
    if problem.bound is None:
        return error
    # The bound as a steep penalty, not a wall: a search that starts on it (where the
    # bound is active, as it is at the fit) can then walk along it.
    over = problem.absolute_error(a) / (problem.bound * (1.0 - BOUND_MARGIN)) - 1.0
    return error + BOUND_PENALTY * max(over, 0.0)


def _polish(problem: _Problem, a: np.ndarray, fine: np.ndarray) -> np.ndarray:
    """A derivative-free search for a lower error near ``a``, then the exchange.

    Under the absolute criterion the error jumps where the cut moves, which the linearized
    steps of :func:`_slp` do not see, so they can stop short of the nearest minimum (see
    step 4 of the module notes for what this gains).
    Nelder-Mead on :func:`_absolute_error` (the cut included) on a grid of
    :data:`POLISH_POINTS`, restarted while it gains, walks past that; :func:`_slp` on the
    new extrema finishes. The result is kept only where it is better on ``fine``.
    """
    grid = problem.grid(POLISH_POINTS)
    best_a, best = a, _objective(problem, a, grid)
    if not math.isfinite(best) or best <= POLISH_FLOOR:
        return a
    for _ in range(POLISH_RESTARTS):
        result = optimize.minimize(
            lambda c: _objective(problem, c, grid),
            best_a,
            method="Nelder-Mead",
            options={"xatol": 1e-12, "fatol": 1e-6 * best, "maxfev": POLISH_ITERATIONS * a.size},
        )
        gained = result.fun < best * (1.0 - POLISH_GAIN)
        if result.fun < best:
            best_a, best = np.asarray(result.x), float(result.fun)
        if not gained:
            break
    u = np.unique(np.concatenate([problem.grid(257), _local_extrema(problem, best_a)]))
    finished, _ = _slp(problem, best_a, u, radius=0.02)
    polished = min((finished, best_a), key=lambda c: _objective(problem, c, fine))
    if _objective(problem, polished, fine) < _objective(problem, a, fine):
        return polished
    return a


def _denominator_holds(problem: _Problem, a) -> bool:
    """Whether a rational's denominator stays at or above :data:`DENOMINATOR_MIN` on
    [0, 1] (checked where :meth:`_Problem.monotone_rows` holds it)."""
    dp = problem.degrees[0]
    everywhere = np.linspace(0.0, problem.u_max, 64)
    return bool(np.all(_polynomial(everywhere, np.asarray(a)[dp:]) >= DENOMINATOR_MIN))


# --------------------------------------------------------------------------- the public fit


def check_degrees(family: str, degrees) -> tuple:
    """``degrees`` as a tuple of ints valid for ``family``."""
    degrees = tuple(int(d) for d in degrees)
    if family == "pow2-poly" and not (len(degrees) == 1 and 1 <= degrees[0] <= 4):
        raise ValueError(f"pow2-poly degree {degrees} must be one integer in [1, 4]")
    if family == "pow2-rational" and degrees not in RATIONAL_DEGREES:
        raise ValueError(
            f"pow2-rational degrees {degrees} must be one of "
            + ", ".join(f"{p}/{q}" for p, q in RATIONAL_DEGREES)
        )
    if family == "spherical-gaussian" and degrees != ():
        raise ValueError("spherical-gaussian has no degree")
    return degrees


RATIONAL_DEGREES = ((1, 1), (2, 1), (1, 2))


def fit_family(
    family: str,
    n,
    degrees=(),
    squarings: int = 0,
    criterion: str = "relative",
    epicenter: float = EPICENTER,
    bound=MAX_ABSOLUTE_ERROR,
) -> FamilyFit:
    r"""The minimax member of ``family`` for ``n``, ``degrees``, ``squarings``, ``criterion``.

    Parameters
    ----------
    family
        One of :data:`FAMILIES`.
    n
        The exponent, in [1, 1024].
    degrees
        ``(d,)`` for ``pow2-poly`` (1 to 4), ``(p, q)`` for ``pow2-rational`` (one of
        :data:`RATIONAL_DEGREES`), ``()`` for ``spherical-gaussian``.
    squarings
        $j$, in [0, 10] (0 for ``spherical-gaussian``).
    criterion
        ``"relative"`` (on the epicenter $t^n \ge$ ``epicenter``) or ``"absolute"`` (on
        all of $[0, 1]$).
    epicenter
        The epicenter's lower bound $y_e$, in [1e-10, 1) (used by ``"relative"`` only).
    bound
        ``"relative"`` only: the largest $|f - t^n|$ allowed on all of [0, 1], in (0, 1]
        (default one 8-bit step), or ``None`` for none. Where the form cannot meet it, the
        fit holds :data:`BOUND_SLACK` times the smallest bound it meets and sets
        :attr:`FamilyFit.least_bound`.

    Every fit is continuous: its base decreases until it meets 0 or until its power is at
    most :data:`~specshade.defaults.CUT_HEIGHT`, where it is cut.

    Returns
    -------
    FamilyFit
        Coefficients in $x = 1 - t$, the cut, and the errors measured on the lobe's own
        formula (:func:`measure_lobe`). Fits are cached.

    Raises
    ------
    ValueError
        For an unknown family or criterion, or degrees, squarings, ``n``, ``epicenter`` or
        ``bound`` outside their ranges.

    Examples
    --------
    >>> fit = fit_family("pow2-poly", 256, (2,), 2, "relative")
    >>> round(100 * fit.error, 4)  # percent
    0.0051
    """
    if family not in FAMILIES:
        validate_choice(family, FAMILIES, "family")
    n = validate_exponent(n)
    degrees = check_degrees(family, degrees)
    if (
        isinstance(squarings, bool)
        or not isinstance(squarings, (int, np.integer))
        or not (0 <= squarings <= (0 if family == "spherical-gaussian" else MAX_SQUARINGS))
    ):
        raise ValueError(
            f"squarings = {squarings!r} must be an integer in [0, "
            f"{0 if family == 'spherical-gaussian' else MAX_SQUARINGS}]"
        )
    criterion = check_criterion(criterion)
    epicenter = validate_epicenter(epicenter) if criterion == "relative" else SCALE_EPICENTER
    bound = check_bound(bound) if criterion == "relative" else None
    return _fit_cached(family, n, degrees, int(squarings), criterion, epicenter, bound)


check_bound = check_bound_option


@lru_cache(maxsize=4096)
def _fit_cached(family, n, degrees, squarings, criterion, epicenter, bound) -> FamilyFit:
    return fit_from_starts(family, n, degrees, squarings, criterion, epicenter, bound=bound)[0]


# A bound counts as held where the largest absolute error measured is at most the bound times
# (1 + this): errors are measured to about 4 significant digits or better.
BOUND_RTOL = 1e-4
# Where a relative fit cannot hold the bound asked for, it holds the smallest bound its form
# meets (the absolute fit's error) times this.
BOUND_SLACK = 1.01


def fit_from_starts(
    family,
    n,
    degrees,
    squarings,
    criterion,
    epicenter,
    starts=(),
    relative_start: bool = True,
    bound=MAX_ABSOLUTE_ERROR,
    polish: bool = True,
):
    """``(FamilyFit, scaled coefficients, scaled relative coefficients)``: the best of the
    fits from the linear start and from each of ``starts`` (scaled coefficients of a
    neighbouring fit, as :func:`specshade.fitting.family_tables` chains them).

    Under the absolute criterion the cut makes the problem non-smooth, with local minima;
    the relative fit (smooth, in the same scaled variable) is one more start (unless
    ``relative_start`` is false), and the best of all is kept and polished (step 4 of the
    module notes, for four coefficients or more, unless ``polish`` is false).

    Under the relative criterion ``bound`` (``None``: none) holds $|f - t^n|$ on [0, 1],
    and the absolute fit is one more start (unless ``relative_start`` is false); where the
    form cannot meet the bound, the fit holds :data:`BOUND_SLACK` times the smallest bound
    it meets, and says so (:attr:`FamilyFit.least_bound`).
    """
    bound = bound if criterion == "relative" else None
    problem = _Problem(family, degrees, squarings, n, criterion, epicenter, bound)
    relative_a = None
    candidates = [_solve(problem)] if not any(s is not None for s in starts) else []
    for start in starts:
        if start is not None:
            candidates.append(_solve(problem, start))
    if criterion != "relative" and relative_start:
        relative = _Problem(family, degrees, squarings, n, "relative", SCALE_EPICENTER)
        relative_a = _solve(relative, starts[1] if len(starts) > 1 else None)[0]
        candidates.append(_solve(problem, relative_a))
    absolute = None
    if bound is not None and relative_start:
        # Under a bound the relative problem has local minima; the absolute fit (which
        # meets the smallest bound the form can) is one more start, and often the best.
        absolute, absolute_a, _ = fit_from_starts(
            family, n, degrees, squarings, "absolute", SCALE_EPICENTER, polish=False
        )
        candidates.append(_solve(problem, absolute_a))
    fine = problem.grid(4001)
    held = [c[0] for c in candidates if math.isfinite(c[1]) and problem.admissible(c[0])]
    least_bound = None
    if not held and bound is not None:
        # No start meets the bound: start from the absolute fit, which holds the smallest
        # bound the form meets; where that is over the bound, hold it instead.
        absolute, absolute_a, _ = fit_from_starts(
            family, n, degrees, squarings, "absolute", SCALE_EPICENTER
        )
        if absolute.error > bound:
            least_bound = absolute.error
            bound = BOUND_SLACK * least_bound
            problem = _Problem(family, degrees, squarings, n, criterion, epicenter, bound)
        a, error = _solve(problem, absolute_a)
        held = [a] if math.isfinite(error) and problem.admissible(a) else []
        if not held and problem.admissible(absolute_a):
            held = [absolute_a]
    if not held:
        raise RuntimeError(
            f"no continuous {family} fit of degrees {degrees} with {squarings} squarings "
            f"found for n = {n} ({criterion})"
        )
    if polish and problem.bound is not None:
        # Under a bound the relative problem is non-smooth (past the cut the error is t^n
        # itself) and has local minima: on demand every start is polished and the best
        # kept; along a table's chain, which carries its minimum from row to row, the best.
        if not any(s is not None for s in starts):
            held = [_polish(problem, c, fine) for c in held]
        else:
            held = [_polish(problem, min(held, key=lambda c: _max_error(problem, c, fine)), fine)]
    a = min(held, key=lambda c: _max_error(problem, c, fine))
    if polish and criterion != "relative" and problem.size >= POLISH_SIZE:
        # Under the absolute and display criteria the cut makes the problem non-smooth.
        a = _polish(problem, a, fine)
    coefficients = problem.in_x(a)
    cut = cut_point(family, degrees, coefficients, 1.0)

    def lobe(t):
        return family_lobe(family, degrees, squarings, coefficients, cut, 1.0 - t)

    error = measure_lobe(lobe, n, criterion, epicenter)
    absolute_error = error if criterion == "absolute" else measure_lobe(lobe, n, "absolute")
    display_error = error if criterion == "display" else measure_lobe(lobe, n, "display")
    fit = FamilyFit(
        family,
        n,
        degrees,
        squarings,
        criterion,
        epicenter,
        coefficients,
        cut,
        error,
        absolute_error,
        bound,
        least_bound,
        display_error,
    )
    return fit, a, relative_a
