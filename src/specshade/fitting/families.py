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

from .._validation import validate_choice, validate_epicenter, validate_exponent
from ..defaults import EPICENTER, MAX_SQUARINGS
from ..forms.families import CRITERIA
from ..forms.families import check_criterion_option as check_criterion
from .family_forms import (  # noqa: F401 - the bases and the measurement: this module's too
    _LIVE_LOBE,
    _NO_CUT,
    _base_and_gradient,
    _polynomial,
    _power_rows,
    cut_point,
    family_lobe,
    measure_lobe,
    measurement_grid,
)

__all__ = [
    "CRITERIA",
    "FAMILIES",
    "FamilyFit",
    "check_criterion",
    "cut_point",
    "family_lobe",
    "fit_family",
    "measure_lobe",
    "scaled_coefficients",
]

FAMILIES = ("pow2-poly", "pow2-rational", "spherical-gaussian")
SCALE_EPICENTER = EPICENTER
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
    ``error`` the largest error under ``criterion``, measured on the formula itself.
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
    """One fit: family, degrees, ``j``, ``n``, criterion, in the scaled variable $u$."""

    def __init__(self, family, degrees, squarings, n, criterion, epicenter):
        self.family, self.degrees, self.squarings = family, tuple(degrees), squarings
        self.n, self.criterion, self.epicenter = n, criterion, epicenter
        self.m = 2**squarings
        self.scale = 1.0 - SCALE_EPICENTER ** (1.0 / n)
        self.u_max = 1.0 / self.scale  # x = 1
        if criterion == "relative":
            self.u_end = (1.0 - epicenter ** (1.0 / n)) / self.scale
        else:
            self.u_end = self.u_max
        self.size = sum(degrees) if family != "spherical-gaussian" else 1

    def grid(self, points: int) -> np.ndarray:
        """Chebyshev-Lobatto points where the lobe lives, uniform points past it."""
        k = np.arange(points)
        if self.criterion == "relative":
            return 0.5 * self.u_end * (1.0 - np.cos(np.pi * k / (points - 1)))
        live = min((1.0 - _LIVE_LOBE ** (1.0 / self.n)) / self.scale, self.u_max)
        dense = 0.5 * live * (1.0 - np.cos(np.pi * k / (points - 1)))
        return np.unique(np.concatenate([dense, np.linspace(0.0, self.u_max, points // 3)]))

    def target(self, u):
        return (1.0 - self.scale * u) ** self.n

    def cut_u(self, a) -> float:
        x_cut = cut_point(self.family, self.degrees, self.in_x(a), 1.0)
        return x_cut / self.scale

    def in_x(self, a) -> tuple:
        """Scaled coefficients back in $x$."""
        return _rescaled(self.family, self.degrees, a, self.scale, into_x=True)

    def error(self, a, u, with_jacobian: bool = False, cut=None):
        """The error under the criterion at ``u`` (and its Jacobian in ``a``); ``cut`` is
        :meth:`cut_u` of ``a`` where the caller has it."""
        b, gradient = _base_and_gradient(self.family, self.degrees, a, u)
        live = (u < (self.cut_u(a) if cut is None else cut)) & (b > 0.0)
        b = np.where(live, b, 0.0)
        f = b**self.m
        y = self.target(u)
        if self.criterion == "relative":
            e = f / y - 1.0
        else:
            e = f - y
        if not with_jacobian:
            return e
        d = (self.m * b ** (self.m - 1))[:, None] * gradient * live[:, None]
        if self.criterion == "relative":
            d = d / y[:, None]
        return e, d

    def monotone_rows(self, a, u):
        """Linear constraints ``A d <= c`` keeping the base decreasing (and positive on the
        epicenter, for the relative criterion) at the points ``u`` after a step ``d``."""
        if self.family == "spherical-gaussian":
            # 2^(-s u) decreases for s > 0: -(s + d) <= -tiny.
            return np.array([[-1.0]]), np.array([a[0] - 1e-9])
        if self.criterion == "absolute":  # decreasing up to the cut, free past it
            u = u[u < self.cut_u(a)]
        rows, limits = [], []
        if self.family == "pow2-poly":
            d = self.degrees[0]
            derivative = np.stack([k * u ** (k - 1) for k in range(1, d + 1)], axis=1)
            rows.append(derivative)
            limits.append(-(derivative @ a))
            if self.criterion == "relative":
                values = _power_rows(u, d)
                rows.append(-values)
                limits.append(1.0 + values @ a)  # 1 + sum (a + d) u^k >= 0
        else:
            dp, dq = self.degrees
            p, q = _polynomial(u, a[:dp]), _polynomial(u, a[dp:])
            dp_rows = np.stack([k * u ** (k - 1) for k in range(1, dp + 1)], axis=1)
            dq_rows = np.stack([k * u ** (k - 1) for k in range(1, dq + 1)], axis=1)
            p_prime, q_prime = dp_rows @ a[:dp], dq_rows @ a[dp:]
            # N = p' q - p q' <= 0, linearized in (dp, dq).
            value = p_prime * q - p * q_prime
            gradient = np.concatenate(
                [
                    dp_rows * q[:, None] - _power_rows(u, dp) * q_prime[:, None],
                    p_prime[:, None] * _power_rows(u, dq) - p[:, None] * dq_rows,
                ],
                axis=1,
            )
            rows.append(gradient)
            limits.append(-value)
            # q >= DENOMINATOR_MIN on all of [0, 1] (linear in the denominator).
            everywhere = np.linspace(0.0, self.u_max, 64)
            q_rows = _power_rows(everywhere, dq)
            q_now = _polynomial(everywhere, a[dp:])
            rows.append(np.concatenate([np.zeros((everywhere.size, dp)), -q_rows], axis=1))
            limits.append(q_now - DENOMINATOR_MIN)
            if self.criterion == "relative":
                p_rows = _power_rows(u, dp)
                rows.append(np.concatenate([-p_rows, np.zeros((u.size, dq))], axis=1))
                limits.append(p)
        return np.concatenate(rows), np.concatenate(limits)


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
    mono_a, mono_b = problem.monotone_rows(zero, u)  # on the points kept
    # At a = 0 the linearized constraints are exact for polynomials; for rationals they
    # are a first approximation, enforced exactly by the next stage.
    a_ub = np.concatenate([a_ub, np.concatenate([mono_a, np.zeros((mono_a.shape[0], 1))], 1)])
    b_ub = np.concatenate([b_ub, mono_b])
    cost = np.zeros(size + 1)
    cost[-1] = 1.0
    bounds = [(None, None)] * size + [(0.0, None)]
    result = optimize.linprog(cost, A_ub=a_ub, b_ub=b_ub, bounds=bounds, method="highs")
    if result.status != 0:
        return _taylor_start(problem)
    return np.asarray(result.x[:size])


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


def _max_error(problem, a, u) -> float:
    with np.errstate(all="ignore"):
        e = problem.error(a, u)
    return float(np.max(np.abs(e))) if np.all(np.isfinite(e)) else math.inf


def _feasible(problem, a, u) -> bool:
    rows, limits = problem.monotone_rows(np.asarray(a, float), u)
    # The constraints of a zero step: the current point itself.
    return bool(np.all(limits >= -1e-12))


def _slp(
    problem: _Problem, a: np.ndarray, u: np.ndarray, iterations: int = 40, radius: float = 0.25
):
    """Sequential linear programming with a trust region (``radius``, relative to each
    coefficient), from ``a``, on the points ``u``."""
    best = _max_error(problem, a, u)
    size = a.size
    stalls = 0
    for _ in range(iterations):
        with np.errstate(all="ignore"):
            e, jacobian = problem.error(a, u, with_jacobian=True)
        mono_a, mono_b = problem.monotone_rows(a, u)
        # In units of the current error, so that HiGHS's tolerances (1e-7) stay far below
        # the errors it weighs, which reach 1e-8 and less.
        unit = best if best > 0.0 else 1.0
        e, jacobian = e / unit, jacobian / unit
        a_ub = np.block(
            [
                [jacobian, -np.ones((u.size, 1))],
                [-jacobian, -np.ones((u.size, 1))],
                [mono_a, np.zeros((mono_a.shape[0], 1))],
            ]
        )
        b_ub = np.concatenate([-e, e, mono_b])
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
        if error < best:
            gain = (best - error) / best if best > 0 else 0.0
            a, best = candidate, error
            if np.max(np.abs(step) / scale) > 0.5 * radius:
                radius = min(radius * 2.0, 4.0)
            stalls = stalls + 1 if gain < 1e-9 else 0
            if stalls >= 2:
                break
        else:
            radius *= 0.25
            if radius < 1e-12:
                break
    return a, best


def _local_extrema(problem, a, points: int = 4001) -> np.ndarray:
    """The local extrema of the error, on a fine grid, refined by a bounded scalar search."""
    u = problem.grid(points)
    cut = problem.cut_u(a)
    e = np.abs(problem.error(a, u, cut=cut))
    inner = np.flatnonzero((e[1:-1] >= e[:-2]) & (e[1:-1] >= e[2:])) + 1
    indices = np.unique(np.concatenate([inner, [0, u.size - 1]]))
    top = indices[np.argsort(e[indices])[::-1][: 3 * (problem.size + 2)]]
    found = [u[i] for i in top]
    for i in top:
        low, high = u[max(i - 1, 0)], u[min(i + 1, u.size - 1)]
        if high <= low:
            continue
        result = optimize.minimize_scalar(
            lambda v: -abs(float(problem.error(a, np.array([v]), cut=cut)[0])),
            bounds=(low, high),
            method="bounded",
            options={"xatol": 1e-13 * (high - low)},
        )
        found.append(float(result.x))
    return np.array(found)


def _solve(problem: _Problem, start=None) -> tuple[np.ndarray, float]:
    u = problem.grid(257)
    a = _linear_start(problem, u) if start is None else np.asarray(start, dtype=float)
    if not _feasible(problem, a, u) or not math.isfinite(_max_error(problem, a, u)):
        a = _taylor_start(problem) if problem.family != "spherical-gaussian" else a
    # A start from a neighbouring fit is close: a small trust region first.
    radius = 0.25 if start is None else 0.02
    a, _ = _slp(problem, a, u, radius=radius)
    for _ in range(2):
        u = np.unique(np.concatenate([u, _local_extrema(problem, a)]))
        a, _ = _slp(problem, a, u, radius=0.02)
    return a, _max_error(problem, a, u)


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
    """The largest absolute error on ``u`` and at the cut itself, past which the error is
    $t^n$ (largest at the cut, which a grid only brackets); ``inf`` where not finite."""
    if problem.family == "pow2-rational" and not _denominator_holds(problem, a):
        return math.inf
    cut = problem.cut_u(a)
    with np.errstate(all="ignore"):
        e = problem.error(a, u, cut=cut)
    if not np.all(np.isfinite(e)):
        return math.inf
    at_cut = problem.target(np.array([cut]))[0] if cut < problem.u_max else 0.0
    return max(float(np.max(np.abs(e))), float(at_cut))


def _polish(problem: _Problem, a: np.ndarray, fine: np.ndarray) -> np.ndarray:
    """A derivative-free search for a lower absolute error near ``a``, then the exchange.

    Under the absolute criterion the error jumps where the cut moves, which the linearized
    steps of :func:`_slp` do not see, so they can stop short of the nearest minimum (see
    step 4 of the module notes for what this gains).
    Nelder-Mead on :func:`_absolute_error` (the cut included) on a grid of
    :data:`POLISH_POINTS`, restarted while it gains, walks past that; :func:`_slp` on the
    new extrema finishes. The result is kept only where it is better on ``fine``.
    """
    grid = problem.grid(POLISH_POINTS)
    best_a, best = a, _absolute_error(problem, a, grid)
    if not math.isfinite(best) or best <= POLISH_FLOOR:
        return a
    for _ in range(POLISH_RESTARTS):
        result = optimize.minimize(
            lambda c: _absolute_error(problem, c, grid),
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
    polished = min((finished, best_a), key=lambda c: _absolute_error(problem, c, fine))
    if _absolute_error(problem, polished, fine) < _absolute_error(problem, a, fine):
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

    Returns
    -------
    FamilyFit
        Coefficients in $x = 1 - t$, the cut, and the error measured on the lobe's own
        formula (:func:`measure_lobe`). Fits are cached.

    Raises
    ------
    ValueError
        For an unknown family or criterion, or degrees, squarings, ``n`` or ``epicenter``
        outside their ranges.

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
    return _fit_cached(family, n, degrees, int(squarings), criterion, epicenter)


@lru_cache(maxsize=4096)
def _fit_cached(family, n, degrees, squarings, criterion, epicenter) -> FamilyFit:
    return fit_from_starts(family, n, degrees, squarings, criterion, epicenter)[0]


def fit_from_starts(
    family, n, degrees, squarings, criterion, epicenter, starts=(), relative_start: bool = True
):
    """``(FamilyFit, scaled coefficients, scaled relative coefficients)``: the best of the
    fits from the linear start and from each of ``starts`` (scaled coefficients of a
    neighbouring fit, as :func:`specshade.fitting.family_tables` chains them).

    Under the absolute criterion the cut makes the problem non-smooth, with local minima;
    the relative fit (smooth, in the same scaled variable) is one more start (unless
    ``relative_start`` is false), and the best of all is kept and polished (step 4 of the
    module notes, for four coefficients or more).
    """
    problem = _Problem(family, degrees, squarings, n, criterion, epicenter)
    relative_a = None
    candidates = [_solve(problem)] if not any(s is not None for s in starts) else []
    for start in starts:
        if start is not None:
            candidates.append(_solve(problem, start))
    if criterion == "absolute" and relative_start:
        relative = _Problem(family, degrees, squarings, n, "relative", SCALE_EPICENTER)
        relative_a = _solve(relative, starts[1] if len(starts) > 1 else None)[0]
        candidates.append(_solve(problem, relative_a))
    fine = problem.grid(4001)
    a = min((c[0] for c in candidates), key=lambda c: _max_error(problem, c, fine))
    if criterion == "absolute" and problem.size >= POLISH_SIZE:
        a = _polish(problem, a, fine)
    coefficients = problem.in_x(a)
    cut = cut_point(family, degrees, coefficients, 1.0)
    error = measure_lobe(
        lambda t: family_lobe(family, degrees, squarings, coefficients, cut, 1.0 - t),
        n,
        criterion,
        epicenter,
    )
    return (
        FamilyFit(family, n, degrees, squarings, criterion, epicenter, coefficients, cut, error),
        a,
        relative_a,
    )
