r"""From which budget is a float32 formula closer to $t^n$ than the GL driver's ``pow``?

:func:`driver_pow_error` runs ``pow(t, n)`` in a GLSL fragment shader of the OpenGL driver
at hand (:func:`specshade.gl.evaluate_expression`, as ``t > 0 ? pow(t, n) : 0``);
:func:`float32_formula_error` evaluates the formula that
``specshade.best(n, max_multiplications=M, criterion="absolute")`` picks, by
:func:`specshade.specular` in float32. Both are the largest $|f - t^n|$ against float64
$t^n$ on the same float32 cosines (:func:`driver_inputs`): 65,536 evenly spaced in [0, 1]
and the 4,096 float32 values just below 1, where a lobe of high $n$ lives.
"""

from __future__ import annotations

import numpy as np

from ..gl import GLUnavailableError, evaluate_expression, gl_available
from ..lobes import specular
from ..selection.best import best
from .measure_cache import measure_all

__all__ = [
    "DRIVER_BUDGETS",
    "DRIVER_EXPONENTS",
    "driver_comparison",
    "driver_inputs",
    "driver_pow_error",
    "driver_pow_values",
    "float32_formula_error",
]

DRIVER_EXPONENTS = (16, 64, 256, 1000)
DRIVER_BUDGETS = (4, 5, 6)


def driver_inputs() -> np.ndarray:
    """The float32 cosines of the comparison, sorted: 65,536 evenly spaced in [0, 1] and the
    4,096 float32 values just below 1.

    Examples
    --------
    >>> t = driver_inputs()
    >>> t.dtype.name, float(t.max()), int(np.count_nonzero(t > 0.999))
    ('float32', 1.0, 4146)
    """
    even = np.linspace(0.0, 1.0, 65536, dtype=np.float64).astype(np.float32)
    below_one = (1.0 - np.arange(1, 4097, dtype=np.float64) * 2.0**-24).astype(np.float32)
    return np.unique(np.concatenate([even, below_one]))


def _max_absolute_error(values: np.ndarray, t: np.ndarray, n: float) -> float:
    exact = t.astype(np.float64) ** float(n)
    return float(np.max(np.abs(np.asarray(values, dtype=np.float64) - exact)))


def driver_pow_values(n: float, t: np.ndarray) -> np.ndarray:
    """``pow(t, n)`` (0 for ``t <= 0``) computed by the OpenGL driver, float32.

    Raises
    ------
    GLUnavailableError
        Where no OpenGL context can be created.
    """
    return evaluate_expression(f"x > 0.0 ? pow(x, {float(n)!r}) : 0.0", t)


def driver_pow_error(n: float, t: np.ndarray | None = None) -> float:
    """The largest $|$``pow(t, n)`` $- t^n|$ of the driver's ``pow`` on ``t`` (by default
    :func:`driver_inputs`).

    Raises
    ------
    GLUnavailableError
        Where no OpenGL context can be created.
    """
    t = driver_inputs() if t is None else np.asarray(t, dtype=np.float32)
    return _max_absolute_error(driver_pow_values(n, t), t, n)


def float32_formula_error(n: float, max_multiplications: int) -> dict:
    """The formula ``best(n, max_multiplications=M, criterion="absolute")`` picks, and its
    largest absolute error evaluated in float32 on :func:`driver_inputs`.

    Returns
    -------
    dict
        ``method``, ``options``, ``multiplications`` (measured), ``float64_error`` (on the
        formula, as :func:`specshade.best` measures it) and ``float32_error``.

    Examples
    --------
    >>> row = float32_formula_error(16.0, 5)
    >>> row["method"], row["float32_error"] < 1e-6
    ('pow2-poly', True)
    """
    result = best(n, max_multiplications=max_multiplications, criterion="absolute")
    t = driver_inputs()
    values = specular(t, n, result.method, backend="numpy", **result.options)
    return {
        "method": result.method,
        "options": dict(result.options),
        "multiplications": result.operation_counts["multiplications"],
        "float64_error": result.max_absolute_error,
        "float32_error": _max_absolute_error(values, t, n),
    }


def driver_comparison(
    exponents=DRIVER_EXPONENTS, budgets=DRIVER_BUDGETS, cache=None, jobs: int | None = 1
) -> dict:
    """The driver's ``pow`` beside the best float32 formula of each budget, per exponent.

    Parameters
    ----------
    exponents, budgets
        The exponents $n$ and the budgets $M$ (multiplications).
    cache, jobs
        As for :func:`specshade.analysis.measure_cache.measure_all` (the formulas' fits).

    Returns
    -------
    dict
        ``renderer`` (the driver's ``GL_RENDERER`` and version, or ``None``), ``reason``
        (why no GL context could be made, or ``None``) and ``rows``: per exponent ``n``,
        ``driver`` (the error of its ``pow``, or ``None``), ``numpy_pow`` (numpy's float32
        ``t ** n``, for scale) and ``formulas`` (per budget, as
        :func:`float32_formula_error` gives it, with ``closer``: the formula is closer to
        $t^n$ than the driver's ``pow``).
    """
    tasks = [(float(n), int(m)) for n in exponents for m in budgets]
    formulas = iter(measure_all(float32_formula_error, tasks, cache=cache, jobs=jobs))
    available, renderer = gl_available()
    reason = None if available else renderer
    t = driver_inputs()
    rows = []
    for n in exponents:
        driver = None
        if available:
            try:
                driver = driver_pow_error(n, t)
            except GLUnavailableError as error:
                available, reason = False, str(error)
        exact32 = (t.astype(np.float32) ** np.float32(n)).astype(np.float32)
        row = {"n": n, "driver": driver, "numpy_pow": _max_absolute_error(exact32, t, n)}
        row["formulas"] = []
        for m in budgets:
            formula = dict(next(formulas), budget=m)
            formula["closer"] = None if driver is None else formula["float32_error"] < driver
            row["formulas"].append(formula)
        rows.append(row)
    return {"renderer": renderer if available else None, "reason": reason, "rows": rows}
