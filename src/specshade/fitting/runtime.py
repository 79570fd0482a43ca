r"""Per-``n`` constants as functions of ``n``, for shaders that take the exponent at run time.

A fixed-``n`` export bakes each constant in. The run-time variant
(``glsl_function(..., uniform=True)``) needs every constant as a function of ``n`` that a
shader can evaluate; this module builds those functions and measures what they cost.

Fitted parameters (``scaled-schlick``, ``pow2-schlick``, ``pow2-linear``)
    The minimax parameter divided by its first-order value, $r(n) = a^*(n)/n$ or
    $r(n) = 2^j k^*(n, j)/n$, is a cubic polynomial in $s = 1/n$: $r$ approaches its limit
    like $1/n$ (each doubling of $n$ halves the distance, see the shipped tables), so the
    series in $1/n$ converges fast, while one in $\log n$ does not (degree 6 in $\log n$
    still errs by $3 \cdot 10^{-5}$, degree 3 in $1/n$ by $3 \cdot 10^{-7}$). The cubic is a
    least-squares fit of the relative error to the shipped tables (every integer
    $n \in [1, 256]$, epicenter 0.6); its error is measured on the parameter and on the lobe
    (:class:`ParameterFit`), over the tables and at exponents in $(256, 1024]$ fitted on
    demand, where the cubic extrapolates.

``chebyshev``
    The power-basis coefficients of the interpolant are smooth in $s = 1/n$ (the lobe, in
    the mapped variable $x$, tends to ``cutoff``$^{(1 - x)/2}$ as $n \to \infty$): each is a
    Chebyshev series in $s$ over $[1/1024, 1]$, of the smallest degree that moves the lobe by
    at most :data:`CHEBYSHEV_TARGET` (:class:`CoefficientFit`).

``taylor``
    Miller's recurrence makes each coefficient $g_m(n)$ a polynomial of degree $m$ in $n$ with
    rational coefficients, computed exactly
    (:func:`specshade.lobes.taylor.taylor_polynomials`): no fit, no error beyond float32
    rounding.

The others (``exact``, ``schlick``, ``lyon``, ``power-angle``, ``kuijk-blake``, ``lut``) have
closed forms in $n$ that the shader evaluates as the numpy path does.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import lru_cache

import numpy as np
from numpy.polynomial import chebyshev as cheb

PARAMETER_FIT_DEGREE = 3
TABLE_EXPONENTS = np.arange(1.0, 257.0)
# Exponents past the tables where the cubic in 1/n is checked against fits made on demand.
EXTRAPOLATION_EXPONENTS = (300.0, 384.0, 512.0, 640.0, 768.0, 896.0, 1024.0)
UNIFORM_N_RANGE = (1.0, 1024.0)

CHEBYSHEV_TARGET = 1e-5
CHEBYSHEV_MAX_FIT_DEGREE = 16
# The lobe is compared on this many exponents (log-spaced over [1, 1024]) and cosines.
CHEBYSHEV_CHECK_EXPONENTS = 97
CHEBYSHEV_CHECK_POINTS = 1025


@dataclass(frozen=True)
class ParameterFit:
    r"""A fitted parameter as a cubic in $1/n$, and what the fit costs.

    The parameter is ``n * polynomial(1 / n)``: $a^*(n)$ for ``scaled-schlick``, $k^*(n, j)$
    for the pow2 methods (whose $2^{-j}$ is folded into the coefficients).

    Attributes
    ----------
    method, squarings
        What was fitted (``squarings`` is ``None`` for ``scaled-schlick``).
    coefficients
        Power-basis coefficients in $s = 1/n$, highest degree first (for Horner).
    max_parameter_error
        Largest relative error of the fitted parameter over the shipped tables, n = 1..256.
    max_lobe_error
        Largest relative error of the lobe on the epicenter, with the fitted parameter, over
        n = 1..256 and :data:`EXTRAPOLATION_EXPONENTS`.
    max_lobe_error_increase
        Largest excess of that error over the lobe's minimax error at the same ``n``.
    max_extrapolated_parameter_error
        Largest relative parameter error at :data:`EXTRAPOLATION_EXPONENTS`.
    """

    method: str
    squarings: int | None
    coefficients: tuple
    max_parameter_error: float
    max_lobe_error: float
    max_lobe_error_increase: float
    max_extrapolated_parameter_error: float

    def parameter(self, n) -> np.ndarray:
        """The fitted parameter at ``n`` (float64)."""
        n = np.asarray(n, dtype=np.float64)
        return n * np.polyval(self.coefficients, 1.0 / n)


def runtime_parameter(fit: ParameterFit, n):
    r"""The fitted parameter at a run-time ``n``: $n\,p(1/n)$ by Horner, written with the
    operations of a formula, so that it runs on numpy arrays and on a traced ``n``."""
    from ..lobes._forms import horner

    return n * horner(1.0 / n, fit.coefficients)


def parameter_notes(fit: ParameterFit, symbol: str) -> tuple:
    """What the cubic of ``fit`` costs, in lines for a shader's comment."""
    return (
        f"{symbol}(n): n times a cubic in 1/n fitted to the minimax tables (n = 1..256, "
        f"epicenter 0.6);",
        f"  max relative error of {symbol}: {fit.max_parameter_error:.2g} on n = 1..256, "
        f"{fit.max_extrapolated_parameter_error:.2g} on n in (256, 1024];",
        f"  the lobe's max relative error on the epicenter over n in [1, 1024]: "
        f"{100 * fit.max_lobe_error:.3f} % (at most {fit.max_lobe_error_increase:.2g} above "
        f"the minimax value at each n).",
    )


def _tabulated(method: str, squarings: int | None, n_values) -> np.ndarray:
    from .tables import fitted

    return np.array([fitted(method, float(n), squarings)[0] for n in n_values])


def _first_order(method: str, squarings: int | None, n) -> np.ndarray:
    """The parameter's first-order value: $n$, or $n / 2^j$."""
    return np.asarray(n, dtype=np.float64) / (1.0 if squarings is None else 2.0**squarings)


def _lobe_errors(method: str, squarings: int | None, n_values, parameters):
    """``(errors, minimax_errors)`` of the lobe on the epicenter at each ``n``."""
    from .minimax import error_extrema
    from .tables import fitted
    from ..lobes import prepare

    errors, best = [], []
    for n, p in zip(n_values, parameters, strict=True):
        if method == "scaled-schlick":
            prepared = prepare(method, float(n), a=float(p))
        else:
            prepared = prepare(method, float(n), k=float(p), squarings=squarings)
        errors.append(error_extrema(prepared, float(n)).max_relative_error)
        best.append(fitted(method, float(n), squarings)[1])
    return np.array(errors), np.array(best)


@lru_cache(maxsize=64)
def parameter_fit(method: str, squarings: int | None = None) -> ParameterFit:
    """The cubic in $1/n$ of ``method``'s fitted parameter (epicenter 0.6), measured.

    Examples
    --------
    >>> fit = parameter_fit("pow2-schlick", 3)
    >>> fit.max_parameter_error < 1e-5, fit.max_lobe_error_increase < 1e-5
    (True, True)
    """
    if method not in ("scaled-schlick", "pow2-schlick", "pow2-linear"):
        raise ValueError(f"method {method!r} has no fitted parameter")
    n = TABLE_EXPONENTS
    ratio = _tabulated(method, squarings, n) / _first_order(method, squarings, n)
    s = 1.0 / n
    # Weights 1/r make the least squares fit the relative error.
    series = cheb.Chebyshev.fit(s, ratio, PARAMETER_FIT_DEGREE, w=1.0 / ratio)
    scale = 1.0 if squarings is None else 2.0**-squarings
    power_basis = series.convert(kind=np.polynomial.Polynomial).coef
    coefficients = tuple(float(c) * scale for c in power_basis[::-1])
    result = ParameterFit(method, squarings, coefficients, 0.0, 0.0, 0.0, 0.0)
    fitted_table = result.parameter(n)
    parameter_error = np.abs(fitted_table / (ratio * _first_order(method, squarings, n)) - 1.0)
    far = np.asarray(EXTRAPOLATION_EXPONENTS)
    far_tabulated = _tabulated(method, squarings, far)
    far_error = np.abs(result.parameter(far) / far_tabulated - 1.0)
    all_n = np.concatenate([n, far])
    errors, best = _lobe_errors(method, squarings, all_n, result.parameter(all_n))
    return ParameterFit(
        method,
        squarings,
        coefficients,
        max_parameter_error=float(parameter_error.max()),
        max_lobe_error=float(errors.max()),
        max_lobe_error_increase=float(max((errors - best).max(), 0.0)),
        max_extrapolated_parameter_error=float(far_error.max()),
    )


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
    from ..lobes.chebyshev import chebyshev_power_coefficients

    low, high = UNIFORM_N_RANGE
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


def is_power_of_two(value: float) -> bool:
    return value > 0 and math.frexp(value)[0] == 0.5
