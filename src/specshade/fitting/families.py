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
from .family_problem import (  # noqa: F401 - the problem and its steps: this module's too
    DENOMINATOR_MIN,
    SCALE_EPICENTER,
    SLOPE_MARGIN,
    TURN_RETRIES,
    _denominator_holds,
    _feasible,
    _linear_start,
    _local_extrema,
    _max_error,
    _Problem,
    _rescaled,
    _slp,
    _taylor_start,
)
from .fit_files import load_fit, store_fit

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
    >>> fit = fit_family("pow2-poly", 256, (2,), 2, "relative", bound=None)
    >>> round(100 * fit.error, 4)  # percent, unbounded but continuous
    0.2102
    >>> fit_family("pow2-poly", 256, (2,), 2, "relative").error >= fit.error  # within 1/255
    True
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
    arguments = (family, n, degrees, squarings, criterion, epicenter, bound)
    kept = load_fit("fit_family", arguments, coefficient_count(family, degrees))
    if kept is not None:
        return fit_from_record(family, n, degrees, squarings, criterion, epicenter, kept)
    if bound is not None and bound < (floor := _bound_floor(family, n, degrees, squarings)):
        # Far out of the form's reach, every bound gives the same fit (the one that holds
        # the smallest bound it meets): fitted once, for the floor.
        fit = _fit_cached(family, n, degrees, squarings, criterion, epicenter, floor)
    else:
        fit = fit_from_starts(family, n, degrees, squarings, criterion, epicenter, bound=bound)[0]
    store_fit("fit_family", arguments, fit_record(fit))
    return fit


def _bound_floor(family, n, degrees, squarings) -> float:
    """Half the absolute error of the form's absolute fit: no relative fit comes near
    holding a bound under it."""
    return 0.5 * _absolute_fit(family, n, degrees, squarings)[0].error


def coefficient_count(family: str, degrees: tuple) -> int:
    """How many coefficients a fit of ``family`` and ``degrees`` has.

    Examples
    --------
    >>> coefficient_count("pow2-rational", (2, 1)), coefficient_count("spherical-gaussian", ())
    (3, 1)
    """
    return sum(degrees) if family != "spherical-gaussian" else 1


def fit_record(fit: FamilyFit) -> dict:
    """What a fit holds beyond its case, as JSON values (NaN as ``None``): the coefficients,
    cut, errors and bounds; :func:`fit_from_record` reads it back."""
    return {
        "coefficients": [float(c) for c in fit.coefficients],
        "cut": float(fit.cut),
        "error": float(fit.error),
        "absolute_error": float(fit.absolute_error),
        "bound": fit.bound,
        "least_bound": fit.least_bound,
        "display_error": None if math.isnan(fit.display_error) else float(fit.display_error),
    }


def fit_from_record(family, n, degrees, squarings, criterion, epicenter, record) -> FamilyFit:
    """The :class:`FamilyFit` of this case from a :func:`fit_record`."""
    display = record.get("display_error")
    return FamilyFit(
        family,
        float(n),
        tuple(degrees),
        int(squarings),
        criterion,
        float(epicenter),
        tuple(float(c) for c in record["coefficients"]),
        float(record["cut"]),
        float(record["error"]),
        float(record["absolute_error"]),
        None if record["bound"] is None else float(record["bound"]),
        None if record["least_bound"] is None else float(record["least_bound"]),
        math.nan if display is None else float(display),
    )


def _bounded_starts(problem: _Problem) -> list:
    """Under a bound the relative problem has local minima: two more starts, the fit
    without the bound (the answer itself where it holds the bound) and the absolute fit
    (which meets the smallest bound the form can)."""
    free = _Problem(
        problem.family,
        problem.degrees,
        problem.squarings,
        problem.n,
        "relative",
        problem.epicenter,
    )
    _, absolute_a, _ = _absolute_fit(problem.family, problem.n, problem.degrees, problem.squarings)
    return [_solve(problem, _solve(free)[0]), _solve(problem, absolute_a)]


def _unbounded_starts(problem: _Problem) -> list:
    """The bounded fit, as it is and as a start: the unbounded problem holds fewer
    constraints, so it can only do better (without it, the bounded fit's polish and extra
    starts could leave the unbounded one behind)."""
    family, degrees, n = problem.family, tuple(problem.degrees), float(problem.n)
    held = _fit_cached(
        family,
        n,
        degrees,
        int(problem.squarings),
        "relative",
        problem.epicenter,
        MAX_ABSOLUTE_ERROR,
    )
    start = np.asarray(scaled_coefficients(family, degrees, n, held.coefficients))
    return [(start, held.error), _solve(problem, start)]


@lru_cache(maxsize=256)
def _absolute_fit(family, n, degrees, squarings):
    """The absolute fit of the same form, once per form and ``n``: a bounded relative fit's
    start, and where the bound is out of reach the smallest bound it meets."""
    return fit_from_starts(family, n, degrees, squarings, "absolute", SCALE_EPICENTER)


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
    if bound is not None and relative_start:
        candidates += _bounded_starts(problem)
    elif criterion == "relative" and relative_start:
        candidates += _unbounded_starts(problem)
    fine = problem.grid(4001)
    held = [c[0] for c in candidates if math.isfinite(c[1]) and problem.admissible(c[0])]
    least_bound = None
    if not held and bound is not None:
        # No start meets the bound: start from the absolute fit, which holds the smallest
        # bound the form meets; where that is over the bound, hold it instead.
        absolute, absolute_a, _ = _absolute_fit(family, n, tuple(degrees), squarings)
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
        # itself): the best start is polished along the bound.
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
