r"""A Chebyshev polynomial fit of $t^n$ on $[t_c, 1]$, zero below $t_c$.

The interval starts where the lobe has fallen to ``cutoff``: $t_c = \mathrm{cutoff}^{1/n}$.
On it, $t^n$ is interpolated at the ``degree + 1`` Chebyshev-Lobatto points (which include
both ends, so the fit is exact at the peak $t = 1$) with :mod:`numpy.polynomial.chebyshev`,
and the series is converted to the power basis of the mapped variable
$x = (2t - 1 - t_c)/(1 - t_c) \in [-1, 1]$ and evaluated by Horner. Below $t_c$ the lobe is 0,
which leaves a step of height about ``cutoff`` there.

Warnings
--------
A polynomial is not monotone in general: ripples of the size of the fit error appear, and
the step at $t_c$ is a discontinuity. The result is clamped to [0, 1].

References
----------
J. C. Mason and D. C. Handscomb, Chebyshev Polynomials, Chapman & Hall, 2003, ch. 6.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import lru_cache

import numpy as np
from numpy.polynomial import chebyshev as cheb

from .._ops import where_less
from ..defaults import N_RANGE
from ..forms.base import LobeMethod, Prepared, RuntimeForm
from ..forms.primitives import check_integer_option, check_positive_float, clip_unit, horner

MAX_DEGREE = 16


def chebyshev_power_coefficients(n: float, degree: int, cutoff: float):
    """Return ``(t_c, scale, offset, coefficients)``: $x = \\mathrm{scale}\\,t + \\mathrm{offset}$
    and the power-basis coefficients in $x$, lowest degree first."""
    t_c = cutoff ** (1.0 / n)
    nodes_x = np.cos(np.pi * np.arange(degree + 1) / degree)  # Chebyshev-Lobatto points
    nodes_t = 0.5 * (nodes_x + 1.0) * (1.0 - t_c) + t_c
    series = cheb.chebfit(nodes_x, nodes_t**n, degree)
    power = cheb.cheb2poly(series)
    scale = 2.0 / (1.0 - t_c)
    offset = -(1.0 + t_c) / (1.0 - t_c)
    return t_c, scale, offset, power


def chebyshev_formula(t, t_c, scale, offset, coefficients_high_first):
    r"""$p(x)$ with $x = \mathrm{scale}\,t + \mathrm{offset}$ where $t \ge t_c$, else 0."""
    x = scale * t + offset
    y = horner(x, coefficients_high_first)
    return clip_unit(where_less(t, t_c, 0.0, y))


def clenshaw(x, coefficients_low_first):
    r"""$\sum_k c_k T_k(x)$ by Clenshaw's recurrence, with the operations of a formula."""
    c = [float(v) for v in coefficients_low_first]
    if len(c) == 1:
        return c[0]
    b1, b2 = c[-1], None
    for ck in reversed(c[1:-1]):
        b = 2.0 * x * b1 + ck if b2 is None else 2.0 * x * b1 - b2 + ck
        b2, b1 = b1, b
    return x * b1 + c[0] if b2 is None else x * b1 - b2 + c[0]


def chebyshev_runtime_arguments(n, cutoff: float, fit) -> tuple:
    r"""The formula's arguments from a run-time ``n``: $t_c = 2^{\log_2(\mathrm{cutoff})/n}$,
    the map onto [-1, 1], and each power coefficient as a Chebyshev series in $1/n$ (``fit``,
    a :class:`CoefficientFit`)."""
    t_c = np.exp2(math.log2(cutoff) / n)
    scale = 2.0 / (1.0 - t_c)
    offset = -(1.0 + t_c) / (1.0 - t_c)
    s_low, s_high = fit.domain
    sigma = (2.0 / (s_high - s_low)) * (1.0 / n) + (-2.0 * s_low / (s_high - s_low) - 1.0)
    coefficients = tuple(clenshaw(sigma, row) for row in fit.series)
    return (t_c, scale, offset, tuple(reversed(coefficients)))


def _checked(degree, cutoff) -> tuple:
    degree = check_integer_option("degree", degree, 1, MAX_DEGREE)
    cutoff = check_positive_float("cutoff", cutoff, 0.0, 0.5)
    return degree, cutoff


# Run-time n: the coefficients as Chebyshev series in 1/n.
RUNTIME_N_RANGE = N_RANGE
CHEBYSHEV_TARGET = 1e-5
CHEBYSHEV_MAX_FIT_DEGREE = 16
# The lobe is compared on this many exponents (log-spaced over [1, 1024]) and cosines.
CHEBYSHEV_CHECK_EXPONENTS = 97
CHEBYSHEV_CHECK_POINTS = 1025


@dataclass(frozen=True)
class CoefficientFit:
    r"""The ``chebyshev`` method's power-basis coefficients as Chebyshev series in $1/n$.

    Attributes
    ----------
    degree, cutoff
        The method's options.
    fit_degree
        Degree of each series in $s = 1/n$.
    domain
        ``(s_low, s_high)``: the series' variable is $\sigma = 2(s - s_{low})/(s_{high} -
        s_{low}) - 1$.
    series
        ``(degree + 1, fit_degree + 1)``: row ``k`` holds the Chebyshev coefficients (lowest
        first) of the power coefficient of $x^k$.
    max_lobe_deviation
        Largest absolute difference between the lobe with fitted coefficients and the
        fixed-``n`` lobe, over n in [1, 1024] (log-spaced) and t in [t_c, 1].
    """

    degree: int
    cutoff: float
    fit_degree: int
    domain: tuple
    series: np.ndarray
    max_lobe_deviation: float

    def __post_init__(self):
        # Results are cached and shared: the caller gets a read-only copy of the series.
        series = np.array(self.series, dtype=np.float64)
        series.setflags(write=False)
        object.__setattr__(self, "series", series)

    def power_coefficients(self, n: float) -> np.ndarray:
        """Power-basis coefficients in $x$, lowest degree first, at ``n``."""
        s_low, s_high = self.domain
        sigma = 2.0 * (1.0 / n - s_low) / (s_high - s_low) - 1.0
        return np.array([cheb.chebval(sigma, row) for row in self.series])


@lru_cache(maxsize=16)
def chebyshev_coefficient_fit(degree: int = 6, cutoff: float = 1e-3) -> CoefficientFit:
    """The smallest-degree series in $1/n$ whose lobe stays within :data:`CHEBYSHEV_TARGET`.

    Examples
    --------
    >>> fit = chebyshev_coefficient_fit()
    >>> fit.max_lobe_deviation <= 1e-5
    True
    """
    low, high = RUNTIME_N_RANGE
    domain = (1.0 / high, 1.0 / low)
    sample_n = np.geomspace(low, high, 600)
    samples = np.array([chebyshev_power_coefficients(n, degree, cutoff)[3] for n in sample_n])
    check_n = np.geomspace(low, high, CHEBYSHEV_CHECK_EXPONENTS)
    check_x = np.linspace(-1.0, 1.0, CHEBYSHEV_CHECK_POINTS)
    truth = np.array(
        [
            np.polynomial.polynomial.polyval(
                check_x, chebyshev_power_coefficients(n, degree, cutoff)[3]
            )
            for n in check_n
        ]
    )
    best = None
    for fit_degree in range(4, CHEBYSHEV_MAX_FIT_DEGREE + 1):
        series = np.array(
            [
                cheb.Chebyshev.fit(1.0 / sample_n, samples[:, k], fit_degree, domain=domain).coef
                for k in range(degree + 1)
            ]
        )
        candidate = CoefficientFit(degree, cutoff, fit_degree, domain, series, 0.0)
        values = np.array(
            [
                np.polynomial.polynomial.polyval(check_x, candidate.power_coefficients(n))
                for n in check_n
            ]
        )
        deviation = float(np.abs(values - truth).max())
        best = CoefficientFit(degree, cutoff, fit_degree, domain, series, deviation)
        if deviation <= CHEBYSHEV_TARGET:
            break
    assert best is not None  # the loop ran at least once
    return best


def _runtime(degree: int = 6, cutoff: float = 1e-3) -> RuntimeForm:
    degree, cutoff = _checked(degree, cutoff)
    fit = chebyshev_coefficient_fit(degree, cutoff)
    return RuntimeForm(
        chebyshev_formula,
        lambda n: chebyshev_runtime_arguments(n, cutoff, fit),
        {"degree": degree, "cutoff": cutoff},
        (
            f"Coefficients: Chebyshev series of degree {fit.fit_degree} in 1/n; the lobe moves "
            f"by at most {fit.max_lobe_deviation:.2g} from the fixed-n one over n in [1, 1024].",
        ),
    )


def _prepare(n: float, degree: int = 6, cutoff: float = 1e-3) -> Prepared:
    degree, cutoff = _checked(degree, cutoff)
    t_c, scale, offset, power = chebyshev_power_coefficients(n, degree, cutoff)
    coefficients = tuple(float(c) for c in power[::-1])
    return Prepared(
        chebyshev_formula,
        (t_c, scale, offset, coefficients),
        {"degree": degree, "cutoff": cutoff, "interval": [t_c, 1.0]},
    )


METHOD = LobeMethod(
    name="chebyshev",
    formula=r"\sum_{k \le d} c_k T_k(x),\ x = (2t - 1 - t_c)/(1 - t_c),\ t \ge t_c = cutoff^{1/n}",
    reference="Chebyshev interpolation (Mason & Handscomb 2003); numpy.polynomial.chebyshev",
    monotonic=False,
    options={"degree": 6, "cutoff": 1e-3},
    prepare=_prepare,
    description="Chebyshev fit of t**n on [cutoff**(1/n), 1], Horner-evaluated, 0 below",
    runtime=_runtime,
)
