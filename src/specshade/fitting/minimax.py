r"""Minimax fitting of a lobe's free parameter on the highlight's epicenter.

The epicenter is where $t^n \ge y_e$ (``epicenter``, 0.6 by default), that is
$t \in [y_e^{1/n}, 1]$. The error measured there is the relative error
$e(t) = f(t)/t^n - 1$.

Every free parameter in specshade (``a`` of ``scaled-schlick``, ``k`` of ``pow2-schlick``
and ``pow2-linear``) lowers the lobe at every $t < 1$ as it grows, so $e(t; p)$ falls with
$p$ for each $t$. Hence $P(p) = \max_t e$ falls, $M(p) = -\min_t e$ rises, and the minimax
parameter is the root of $P(p) = M(p)$: the error equioscillates between its largest
overshoot and its largest undershoot. The root is found by Brent's method; each
$P$ and $M$ is found on a dense grid and refined by a bounded scalar search around the grid's
extremum, so the error is exact to far better than 4 significant digits.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import lru_cache

import numpy as np
from scipy import optimize

from ..defaults import EPICENTER
from ..forms.base import Prepared
from .family_forms import bracket_maximum, measure_lobe

GRID_POINTS = 2049


@dataclass(frozen=True)
class ErrorExtrema:
    r"""Largest over- and undershoot of the relative error on the epicenter.

    Attributes
    ----------
    overshoot : float
        $\max(\max_t e(t), 0)$: how far the lobe rises above $t^n$, relatively.
    overshoot_t : float
        The cosine where the overshoot is reached.
    undershoot : float
        $\max(-\min_t e(t), 0)$: how far the lobe falls below $t^n$, relatively.
    undershoot_t : float
        The cosine where the undershoot is reached.
    """

    overshoot: float  # max(e, 0)
    overshoot_t: float
    undershoot: float  # max(-e, 0)
    undershoot_t: float

    @property
    def max_relative_error(self) -> float:
        return max(self.overshoot, self.undershoot)

    @property
    def argmax_t(self) -> float:
        return self.overshoot_t if self.overshoot >= self.undershoot else self.undershoot_t


def epicenter_low(n: float, epicenter: float) -> float:
    r"""The lower end $y_e^{1/n}$ of the epicenter in $t$."""
    return epicenter ** (1.0 / n)


def relative_error(prepared: Prepared, n: float, t) -> np.ndarray:
    """$f(t)/t^n - 1$ in float64."""
    t = np.asarray(t, dtype=np.float64)
    with np.errstate(all="ignore"):
        f = np.asarray(prepared.formula(t, *prepared.args), dtype=np.float64)
        return f / np.power(t, n) - 1.0


def _refine(prepared, n, sign, t_grid, values, index):
    """Refine one grid extremum of ``sign * e`` by a bounded search between its neighbours."""
    low = t_grid[min(index + 1, len(t_grid) - 1)]
    high = t_grid[max(index - 1, 0)]
    best_t, best = float(t_grid[index]), float(sign * values[index])
    if high > low:
        t, value = bracket_maximum(
            lambda x: sign * float(relative_error(prepared, n, x)), float(low), float(high)
        )
        if value > best:
            best_t, best = t, value
    return max(best, 0.0) + 0.0, best_t  # + 0.0 turns -0.0 into 0.0


def error_extrema(prepared: Prepared, n: float, epicenter: float = EPICENTER) -> ErrorExtrema:
    """Largest over- and undershoot of the relative error on $t \\in [y_e^{1/n}, 1]$.

    Each is found on a grid of 2049 cosines and refined by a bounded search between the
    extremum's neighbours.

    Parameters
    ----------
    prepared : Prepared
        The method made ready for ``n`` (:func:`specshade.lobes.prepare`).
    n : float
        The exponent of the reference $t^n$; positive.
    epicenter : float, default 0.6
        The epicenter's lower bound $y_e$, in (0, 1) (not checked here).

    Returns
    -------
    ErrorExtrema
        Both extrema, each at least 0, and where they are reached.

    Examples
    --------
    >>> from specshade.lobes import prepare
    >>> error_extrema(prepare("exact", 8), 8).max_relative_error
    0.0
    """
    t_low = epicenter_low(n, epicenter)
    s = np.linspace(0.0, 1.0, GRID_POINTS)
    t_grid = 1.0 - (1.0 - t_low) * s
    t_grid[-1] = t_low
    values = relative_error(prepared, n, t_grid)
    values = np.where(np.isfinite(values), values, np.inf)
    over, over_t = _refine(prepared, n, 1.0, t_grid, values, int(np.argmax(values)))
    under, under_t = _refine(prepared, n, -1.0, t_grid, values, int(np.argmin(values)))
    return ErrorExtrema(over, over_t, under, under_t)


def max_absolute_error(prepared: Prepared, n: float) -> float:
    r"""The largest $|f(t) - t^n|$ on $t \in [0, 1]$, the lobe clamped to [0, 1].

    Measured by :func:`specshade.fitting.family_forms.measure_lobe` (a grid dense where the
    lobe lives, its largest values refined by a bounded search), as :func:`specshade.best`
    measures it.

    Parameters
    ----------
    prepared : Prepared
        The method made ready for ``n`` (:func:`specshade.lobes.prepare`).
    n : float
        The exponent of the reference $t^n$, in [1, 1024].

    Returns
    -------
    float
        The largest absolute error, in [0, 1] (``inf`` where the lobe is not finite).

    Examples
    --------
    >>> from specshade.lobes import prepare
    >>> max_absolute_error(prepare("exact", 8), 8)
    0.0
    >>> round(max_absolute_error(prepare("schlick", 2), 2), 4)
    0.0902
    """

    return measure_lobe(clamped_lobe(prepared), n, "absolute")


def max_display_error(prepared: Prepared, n: float) -> float:
    r"""The largest difference on a display, in 8-bit sRGB steps, between the lobe and
    $t^n$ on [0, 1]: $255 \max_t |S(f(t)) - S(t^n)|$, $S$ the sRGB encoding (IEC
    61966-2-1), the lobe clamped to [0, 1]. The highlight alone on a black surface, as a
    display shows it; half a step is lossless.

    Parameters
    ----------
    prepared : Prepared
        The method made ready for ``n`` (:func:`specshade.lobes.prepare`).
    n : float
        The exponent of the reference $t^n$, in [1, 1024].

    Returns
    -------
    float
        The largest display error in steps, in [0, 255] (``inf`` where not finite).

    Examples
    --------
    >>> from specshade.lobes import prepare
    >>> max_display_error(prepare("exact", 8), 8)
    0.0
    """

    return measure_lobe(clamped_lobe(prepared), n, "display")


def clamped_lobe(prepared: Prepared):
    """The prepared lobe as a float64 function of cosines, clamped to [0, 1] as
    :func:`specshade.specular` returns it: what the errors on [0, 1] are measured on."""

    def lobe(t):
        with np.errstate(all="ignore"):
            value = np.asarray(prepared.formula(t, *prepared.args), dtype=np.float64)
        return np.clip(value, 0.0, 1.0)

    return lobe


def monotonicity_grid(n: float, epicenter: float = EPICENTER) -> np.ndarray:
    """Cosines on which monotonicity is checked: all of [0, 1], dense where the lobe lives.

    The same array (read-only) for the same arguments: the metrics of one method and ``n``
    ask for it several times, and sorting its 45,000 points cost a fifth of the explorer's
    build."""
    return _monotonicity_grid(float(n), float(epicenter))


@lru_cache(maxsize=256)
def _monotonicity_grid(n: float, epicenter: float) -> np.ndarray:
    uniform = np.linspace(0.0, 1.0, 20001)
    lobe = 1.0 - np.geomspace(1e-9, 1.0, 20001) * (1.0 - 1e-6 ** (1.0 / n))
    center = np.linspace(epicenter_low(n, epicenter), 1.0, 4001)
    grid = np.unique(np.concatenate([uniform, lobe, center, [0.0, 1.0]]))
    grid.flags.writeable = False
    return grid


def is_monotonic(prepared: Prepared, n: float, tolerance: float = 1e-12) -> bool:
    """Whether the lobe never rises as $t$ falls on [0, 1] (checked on a dense grid).

    Parameters
    ----------
    prepared : Prepared
        The method made ready for ``n`` (:func:`specshade.lobes.prepare`).
    n : float
        The exponent; it places the grid's dense part where the lobe lives.
    tolerance : float, default 1e-12
        The largest rise between neighbouring grid points that still counts as not rising.

    Returns
    -------
    bool
        True where every value is finite and none rises by more than ``tolerance``.

    Examples
    --------
    >>> from specshade.lobes import prepare
    >>> is_monotonic(prepare("exact", 8), 8)
    True
    """
    t = monotonicity_grid(n)
    with np.errstate(all="ignore"):
        f = np.asarray(prepared.formula(t, *prepared.args), dtype=np.float64)
    return bool(np.all(np.isfinite(f)) and np.all(np.diff(f) >= -tolerance))


def solve_minimax(make_prepared, n: float, guess: float, epicenter: float = EPICENTER):
    """The minimax value of a free parameter that lowers the lobe as it grows.

    ``make_prepared(p)`` returns the method prepared with parameter ``p``. Returns
    ``(p, extrema)``.
    """

    def balance(p: float) -> float:
        extrema = error_extrema(make_prepared(p), n, epicenter)
        return extrema.overshoot - extrema.undershoot

    low, high = guess / 2.0, guess * 2.0
    f_low, f_high = balance(low), balance(high)
    for _ in range(60):
        if f_low >= 0.0:
            break
        high, f_high = low, f_low
        low /= 2.0
        f_low = balance(low)
    for _ in range(60):
        if f_high <= 0.0:
            break
        low, f_low = high, f_high
        high *= 2.0
        f_high = balance(high)
    if not (f_low >= 0.0 >= f_high):
        raise RuntimeError(
            f"could not bracket the minimax parameter for n = {n}, epicenter = {epicenter}"
        )
    if f_low == 0.0:
        p = low
    elif f_high == 0.0:
        p = high
    else:
        p = optimize.brentq(balance, low, high, xtol=1e-15 * guess, rtol=4 * np.finfo(float).eps)
    return float(p), error_extrema(make_prepared(p), n, epicenter)


def theta_of(t: float) -> float:
    """The angle (radians) of a cosine."""
    return math.acos(min(max(t, -1.0), 1.0))
