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
    Its coefficients as Chebyshev series in $1/n$:
    :func:`specshade.lobes.chebyshev.chebyshev_coefficient_fit`.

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

from ..defaults import TABLE_N
from ..forms.primitives import fitted_form, horner
from .minimax import error_extrema
from .tables import fitted

PARAMETER_FIT_DEGREE = 3
TABLE_EXPONENTS = np.asarray(TABLE_N, dtype=np.float64)
# Exponents past the tables where the cubic in 1/n is checked against fits made on demand.
EXTRAPOLATION_EXPONENTS = (300.0, 384.0, 512.0, 640.0, 768.0, 896.0, 1024.0)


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
    return np.array([fitted(method, float(n), squarings)[0] for n in n_values])


def _first_order(method: str, squarings: int | None, n) -> np.ndarray:
    """The parameter's first-order value: $n$, or $n / 2^j$."""
    return np.asarray(n, dtype=np.float64) / (1.0 if squarings is None else 2.0**squarings)


def _lobe_errors(method: str, squarings: int | None, n_values, parameters):
    """``(errors, minimax_errors)`` of the lobe on the epicenter at each ``n``."""
    errors, best = [], []
    for n, p in zip(n_values, parameters, strict=True):
        prepared = fitted_form(method, float(p), squarings)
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


def is_power_of_two(value: float) -> bool:
    return value > 0 and math.frexp(value)[0] == 0.5
