r"""The lobe families as the fitter sees them: their bases and gradients, where a base is
cut, the lobe on a grid, and how its error is measured under each criterion.

:mod:`specshade.fitting.families` fits them; the formulas that every backend runs are in
:mod:`specshade.forms.families`.
"""

from __future__ import annotations

import math

import numpy as np
from scipy import optimize

from .._srgb import display_steps
from .._validation import validate_exponent
from ..defaults import EPICENTER
from ..forms.families import check_criterion_option as check_criterion

_LIVE_LOBE = 1e-7
_NO_CUT = 2.0  # a cut past x = 1: the base is kept on all of [0, 1]


# --------------------------------------------------------------------------- the bases


def _power_rows(u: np.ndarray, degree: int) -> np.ndarray:
    """Columns $u, u^2, \\dots, u^d$."""
    return (
        np.stack([u**k for k in range(1, degree + 1)], axis=1) if degree else np.zeros((u.size, 0))
    )


def _polynomial(u, coefficients):
    """$1 + \\sum_k c_k u^k$ (coefficients lowest first)."""
    result = np.zeros_like(u)
    for c in reversed(tuple(coefficients)):
        result = (result + c) * u
    return result + 1.0


def _base_and_gradient(family, degrees, a, u):
    """The base $B(u)$ and $\\partial B/\\partial a$ (one column per coefficient)."""
    if family == "pow2-poly":
        return _polynomial(u, a), _power_rows(u, degrees[0])
    if family == "pow2-rational":
        dp, dq = degrees
        p = _polynomial(u, a[:dp])
        q = _polynomial(u, a[dp:])
        b = p / q
        gradient = np.concatenate(
            [_power_rows(u, dp) / q[:, None], -(b / q)[:, None] * _power_rows(u, dq)], axis=1
        )
        return b, gradient
    rate = a[0]
    b = np.exp2(-rate * u)
    return b, (-math.log(2.0) * u * b)[:, None]


def _roots_in(coefficients_low_first, high: float) -> list:
    """Real roots in $(0, high]$ of a polynomial given lowest degree first."""
    c = np.trim_zeros(np.asarray(coefficients_low_first, dtype=float), "b")
    if c.size <= 1:
        return []
    roots = np.roots(c[::-1])
    real = roots[np.abs(roots.imag) <= 1e-9 * np.maximum(1.0, np.abs(roots.real))].real
    return sorted(float(r) for r in real if 0.0 < r <= high)


def cut_point(family: str, degrees: tuple, coefficients, high: float = 1.0) -> float:
    r"""The first $x \in (0, high]$ where the base is 0 or turns, else 2.0 (no cut).

    ``coefficients`` as in :class:`FamilyFit` (in $x$). From there on the lobe is 0, so it
    never rises as $t$ falls.

    Parameters
    ----------
    family, degrees, coefficients
        As in :class:`FamilyFit`.
    high
        The largest $x$ looked at.

    Returns
    -------
    float
        The cut in $x$, or 2.0.

    Examples
    --------
    >>> cut_point("pow2-poly", (1,), (-4.0,))  # 1 - 4x is 0 at x = 1/4
    0.25
    >>> cut_point("pow2-poly", (2,), (-2.0, 2.0))  # 1 - 2x + 2x^2 turns at x = 1/2
    0.5
    """
    coefficients = [float(c) for c in coefficients]
    if family == "spherical-gaussian":
        return _NO_CUT
    if family == "pow2-poly":
        p = [1.0] + coefficients
        derivative = [k * p[k] for k in range(1, len(p))]
        candidates = _roots_in(p, high) + _roots_in(derivative, high)
    else:
        dp, dq = degrees
        p = np.array([1.0] + coefficients[:dp])
        q = np.array([1.0] + coefficients[dp:])
        dp_ = np.polynomial.polynomial.polyder(p)
        dq_ = np.polynomial.polynomial.polyder(q)
        numerator: np.ndarray = np.polynomial.polynomial.polysub(
            np.polynomial.polynomial.polymul(dp_, q), np.polynomial.polynomial.polymul(p, dq_)
        )
        candidates = _roots_in(p, high) + _roots_in(numerator, high) + _roots_in(q, high)
    return min(candidates) if candidates else _NO_CUT


def cut_height(family, degrees, squarings, coefficients, cut) -> float:
    r"""How far the lobe falls at its cut: $\max(B(x_c), 0)^{2^j}$ just before the cut
    $x_c$, 0 where there is none in $[0, 1]$. A cut at a zero of the base falls by 0 (the
    lobe is continuous); a cut where the base turns falls by what is left of the lobe there,
    a jump that a picture shows as a hard edge.

    Examples
    --------
    >>> cut_height("pow2-poly", (1,), 0, (-4.0,), 0.25)  # 1 - 4x meets 0 at its cut
    0.0
    >>> cut_height("pow2-poly", (2,), 0, (-2.0, 2.0), 0.5)  # 1 - 2x + 2x^2 turns at 1/2
    0.5
    """
    if cut > 1.0:
        return 0.0
    b, _ = _base_and_gradient(family, tuple(degrees), tuple(coefficients), np.array([cut]))
    return float(max(b[0], 0.0) ** (2**squarings))


def family_lobe(family, degrees, squarings, coefficients, cut, x):
    """The lobe $B(x)^{2^j}$, 0 from ``cut`` on, in float64 (the fitter's model)."""
    x = np.asarray(x, dtype=float)
    b, _ = _base_and_gradient(family, degrees, tuple(coefficients), x)
    b = np.where(x < cut, b, 0.0)
    return np.maximum(b, 0.0) ** (2**squarings)


# --------------------------------------------------------------------------- measurement


def measurement_grid(n: float, criterion: str, epicenter: float = EPICENTER, points: int = 8193):
    """Cosines on which :func:`measure_lobe` looks for the largest error: the epicenter
    (relative), or all of [0, 1] with most points where the lobe lives (absolute,
    display)."""
    if criterion == "relative":
        low = epicenter ** (1.0 / n)
        return 1.0 - (1.0 - low) * np.linspace(0.0, 1.0, points)
    live = 1.0 - _LIVE_LOBE ** (1.0 / n)
    dense = 1.0 - live * np.linspace(0.0, 1.0, points) ** 2
    return np.unique(np.concatenate([dense, np.linspace(0.0, 1.0, points // 4)]))


def measure_lobe(lobe, n, criterion: str = "relative", epicenter: float = EPICENTER) -> float:
    r"""The largest error of ``lobe(t)`` (float64 in, float64 out) against $t^n$.

    ``"relative"``: $\max |f/t^n - 1|$ on $t \in [y_e^{1/n}, 1]$; ``"absolute"``:
    $\max |f - t^n|$ on $[0, 1]$; ``"display"``: the largest difference in 8-bit sRGB steps,
    $255 \max |S(f) - S(t^n)|$ on $[0, 1]$ with $S$ the sRGB encoding (IEC 61966-2-1),
    the highlight alone on black as a display shows it. The largest values of a dense grid
    are refined by a bounded scalar search between their neighbours.

    Parameters
    ----------
    lobe
        A function of a float64 array of cosines in [0, 1].
    n
        The exponent, in [1, 1024].
    criterion
        ``"relative"`` or ``"absolute"``.
    epicenter
        The epicenter's lower bound (``"relative"`` only).

    Returns
    -------
    float
        The largest error (``inf`` where the lobe is not finite).

    Raises
    ------
    ValueError
        For an invalid ``n`` or criterion.

    Examples
    --------
    >>> round(measure_lobe(lambda t: t**2, 2.0), 12)
    0.0
    >>> round(measure_lobe(lambda t: t, 2.0, "absolute"), 6)  # t - t^2 peaks at 1/4
    0.25
    """
    n = validate_exponent(n)
    criterion = check_criterion(criterion)

    def error(t):
        t = np.asarray(t, dtype=float)
        with np.errstate(all="ignore"):
            f = np.asarray(lobe(t), dtype=float)
            y = t**n
            if criterion == "relative":
                return np.abs(f / y - 1.0)
            if criterion == "display":
                return np.where(np.isfinite(f), display_steps(f, y), np.inf)
            return np.abs(f - y)

    t = measurement_grid(n, criterion, epicenter)
    e = error(t)
    if not np.all(np.isfinite(e)):
        return math.inf
    best = float(np.max(e))
    # Every local maximum of the grid's error, largest first: a minimax fit's extrema are
    # all nearly as large, and the grid may sample any of them lowest.
    peaks = np.flatnonzero(
        np.concatenate([[True], e[1:] >= e[:-1]]) & np.concatenate([e[:-1] >= e[1:], [True]])
    )
    order = peaks[np.argsort(e[peaks])[::-1][:16]]
    for i in order:
        low, high = sorted((t[max(i - 1, 0)], t[min(i + 1, t.size - 1)]))
        if high > low:
            _, value = bracket_maximum(lambda v: float(error(np.array([v]))[0]), low, high)
            best = max(best, value)
    return best


def bracket_maximum(function, low: float, high: float) -> tuple[float, float]:
    r"""``(x, function(x))`` at the largest value of a scalar function on ``[low, high]``,
    found by a bounded search in $s = (x - low) / (high - low) \in [0, 1]$: in $x$ itself
    the search stops at $\sqrt{\epsilon}\,|x|$, which for a cosine near 1 is wider than
    the bracket.

    Examples
    --------
    >>> x, value = bracket_maximum(lambda x: -(x - 0.9999999) ** 2, 0.99999, 1.0)
    >>> round(x, 12), value
    (0.9999999, -0.0)
    """
    width = high - low
    result = optimize.minimize_scalar(
        lambda s: -function(low + s * width),
        bounds=(0.0, 1.0),
        method="bounded",
        options={"xatol": 1e-13},
    )
    return float(low + result.x * width), -float(result.fun)
