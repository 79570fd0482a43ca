r"""The inflection point of $\cos^n\theta$, which bounds the highlight's epicenter.

$(\cos^n\theta)'' = n\cos^{n-2}\theta\,((n-1)\sin^2\theta - \cos^2\theta)$ vanishes at
$\theta_i = \arctan(1/\sqrt{n-1})$, where the ordinate is
$y(n) = \cos^n\theta_i = ((n-1)/n)^{n/2}$, rising with $n$ towards $e^{-1/2} \approx 0.6065$.
"""

from __future__ import annotations

import math

import numpy as np

from .._validation import validate_exponent


def inflection_point(n) -> tuple[float, float]:
    r"""``(theta, ordinate)`` of the inflection point of $\cos^n\theta$ for $n \ge 1$.

    For $n = 1$ the inflection is at the end of the lobe, $\theta = \pi/2$, ordinate 0.

    Parameters
    ----------
    n : float
        The exponent, finite, in [1, 1024].

    Returns
    -------
    tuple of (float, float)
        $\theta = \arctan(1/\sqrt{n - 1})$ in radians, and the lobe's value there,
        $((n-1)/n)^{n/2}$.

    Raises
    ------
    ValueError
        For an ``n`` that is not a finite real number in [1, 1024].

    Examples
    --------
    >>> theta, y = inflection_point(2)
    >>> round(math.degrees(theta), 6), round(y, 6)
    (45.0, 0.5)
    """
    n = validate_exponent(n)
    if n == 1.0:
        return math.pi / 2.0, 0.0
    theta = math.atan(1.0 / math.sqrt(n - 1.0))
    return theta, ((n - 1.0) / n) ** (n / 2.0)


def inflection_ordinate(n) -> np.ndarray:
    r"""$((n-1)/n)^{n/2}$, vectorized over ``n``.

    Parameters
    ----------
    n : float or array_like
        Exponents, any shape, each finite and at least 1 (no upper bound here).

    Returns
    -------
    numpy.ndarray
        The inflection ordinate of each ``n`` in float64, ``n``'s shape; 0 where ``n = 1``.

    Raises
    ------
    ValueError
        If any ``n`` is not finite or is below 1.

    Examples
    --------
    >>> inflection_ordinate([1, 2, 4])
    array([0.    , 0.5   , 0.5625])
    """
    n = np.asarray(n, dtype=np.float64)
    if np.any(~np.isfinite(n)) or np.any(n < 1.0):
        raise ValueError("every n must be finite and at least 1")
    with np.errstate(divide="ignore"):
        return np.where(n > 1.0, ((n - 1.0) / n) ** (n / 2.0), 0.0)


def smallest_n_with_ordinate_at_least(level: float = 0.6, n_max: int = 1024) -> int | None:
    r"""The smallest integer ``n`` whose inflection ordinate is at least ``level``.

    Parameters
    ----------
    level : float, default 0.6
        The ordinate to reach; the ordinate rises with ``n`` towards $e^{-1/2} \approx 0.607$.
    n_max : int, default 1024
        The largest exponent tried.

    Returns
    -------
    int or None
        The smallest ``n`` in [1, ``n_max``] that reaches ``level``; ``None`` where none does.

    Examples
    --------
    >>> smallest_n_with_ordinate_at_least(0.6)
    24
    """
    n = np.arange(1, n_max + 1)
    hits = np.nonzero(inflection_ordinate(n) >= level)[0]
    return int(n[hits[0]]) if hits.size else None
