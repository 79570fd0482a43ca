r"""The exported GLSL, run by the OpenGL driver, against the numpy path of every method.

Each exported function is evaluated by the driver on a float32 grid of $t$ (a fullscreen pass
over a float texture, :func:`specshade.gl.evaluate_lobe`) and compared with
``specshade.specular(t, n, method, backend="numpy")`` on the same float32 values.

Tolerance, and why
------------------
Both sides run the same formula on the same float32 inputs with bit-identical float32
constants (the exporter prints each as the float32 it rounds to); they may still differ by
the rounding error of each, which is bounded here by a first-order running error analysis
(Higham, *Accuracy and Stability of Numerical Algorithms*, §3.3) of the formula itself: the
formula functions of :mod:`specshade.lobes` are evaluated on :class:`Bounded` numbers, which
carry an exact value and a bound on the absolute error of computing it, op by op, under
each side's allowances:

* GLSL (the specification, §4.7.1 of GLSL 4.50): ``+ - *`` correctly rounded ($u = 2^{-24}$
  of the result; fused multiply-adds round less, which the bound covers), ``/`` 2.5 ulp,
  ``pow`` as ``exp2(y log2 x)`` with ``log2``'s absolute error $< 2^{-21}$ on $[1/2, 2]$
  (3 ulp elsewhere) and ``exp2``'s $3 + 2|x|$ ulp. GLSL specifies no precision for ``acos``
  and ``cos``: their error is measured in the same driver, pointwise for the angle (the
  exporter's own polynomial or the driver's ``acos``), as the maximum for ``cos``, and fed
  into the analysis.
* numpy: every operation correctly rounded, ``arccos``, ``cos`` and ``power`` within 4 ulps.

The tolerance is twice the sum of the two bounds (the analysis is first order), plus
$8 \cdot 2^{-126}$ absolute, because llvmpipe flushes subnormal results to zero. Where a step
(Chebyshev's cut-off, Kuijk-Blake's switch of pieces) or a table index is decided within
the rounding of its argument, either side may take either branch, and the jump is allowed.
"""

from __future__ import annotations

import math
import os

import numpy as np
import pytest

from conftest import METHODS, RUNTIME_N_METHODS, describe_failures, exponents_for
from specshade import specular
from specshade.gl import evaluate_expression, evaluate_lobe, evaluate_lobe_vectors, gl_available
from specshade.glsl import export_lobe, glsl_arccos
from specshade.lobes import prepare

pytestmark = pytest.mark.slow  # the OpenGL driver (Mesa's llvmpipe)

UNIT_ROUNDOFF = 2.0**-24
FLUSHED = 8 * 2.0**-126
SAFETY = 2.0
NUMPY_TRANSCENDENTAL_ULPS = 4
GL_EXPONENTS = (1.0, 2.0, 7.0, 37.5, 64.0, 255.0, 256.0, 1000.0)
CASES = [(method, {}) for method in METHODS] + [
    ("taylor", {"terms": 6}),
    ("taylor", {"arccos": "builtin"}),
    ("chebyshev", {"degree": 10}),
    ("lyon", {"squarings": 5}),
    ("power-angle", {"squarings": 6}),
    ("power-angle", {"arccos": "builtin"}),
    ("lut", {"interpolation": "nearest"}),
    ("lut", {"samples": 8192}),
    ("lut", {"samples": 64, "lut_storage": "array"}),
    ("kuijk-blake", {"constants": "printed"}),
    ("kuijk-blake", {"arccos": "builtin"}),
    ("pow2-schlick", {"squarings": 0}),
    ("pow2-schlick", {"squarings": 5}),
    ("pow2-linear", {"squarings": 5}),
]
EXPORTER_OPTIONS = ("arccos", "lut_storage", "one_minus_t", "precision", "name")


def require_gl():
    """Skip where OpenGL is unavailable, except in CI, where the GL tests must run."""
    available, reason = gl_available()
    if not available:
        if os.environ.get("CI"):
            pytest.fail(f"OpenGL must be available in CI: {reason}")
        pytest.skip(reason)


@pytest.fixture(autouse=True)
def _gl():
    require_gl()


def _case_id(case):
    method, options = case
    return method + "".join(f"-{k}={v}" for k, v in options.items())


# ---------------------------------------------------------------------------------------------
# First-order running error analysis on the formula functions themselves.


class Decision(np.ndarray):
    """A comparison's outcome, with where it was within rounding of going the other way."""

    ambiguous: np.ndarray


class Bounded:
    """An exact value (float64, from float32 inputs and constants) and a bound on the absolute
    error an arithmetic with the allowances of ``rules`` commits in computing it."""

    __array_priority__ = 1000

    def __init__(self, value, error, rules):
        self.value = np.asarray(value, dtype=np.float64)
        self.error = np.broadcast_to(np.asarray(error, dtype=np.float64), self.value.shape)
        self.rules = rules

    def lift(self, other) -> Bounded:
        if isinstance(other, Bounded):
            return other
        # A constant: both sides use the float32 it rounds to (and tables are float32).
        value = np.asarray(other, dtype=np.float32).astype(np.float64)
        return Bounded(value, 0.0, self.rules)

    def __array__(self, dtype=None, copy=None):  # a table index: the value itself
        return self.value if dtype is None else self.value.astype(dtype)

    def __array_ufunc__(self, ufunc, method, *inputs, **kwargs):
        if method != "__call__" or kwargs:
            return NotImplemented
        r = self.rules
        args = [self.lift(x) for x in inputs]
        a = args[0]
        with np.errstate(all="ignore"):
            if ufunc in (np.add, np.subtract):
                b = args[1]
                v = ufunc(a.value, b.value)
                e = a.error + b.error + r.rounding * np.abs(v)
            elif ufunc is np.multiply:
                b = args[1]
                v = a.value * b.value
                e = (
                    np.abs(a.value) * b.error
                    + np.abs(b.value) * a.error
                    + a.error * b.error
                    + r.rounding * np.abs(v)
                )
            elif ufunc in (np.divide, np.true_divide):
                b = args[1]
                v = a.value / b.value
                margin = np.abs(b.value) - b.error
                e = np.where(margin > 0, (a.error + np.abs(v) * b.error) / margin, np.inf)
                e = e + r.division * np.abs(v)
            elif ufunc is np.negative:
                v, e = -a.value, a.error
            elif ufunc in (np.maximum, np.minimum, np.fmax, np.fmin):
                b = args[1]
                v = ufunc(a.value, b.value)
                e = np.maximum(a.error, b.error)
            elif ufunc is np.arccos:
                v = np.arccos(a.value)
                slope = 1.0 / np.sqrt(np.maximum(1.0 - a.value**2, 1e-300))
                e = slope * a.error + r.arccos(a.value, v)
            elif ufunc is np.cos:
                v = np.cos(a.value)
                e = np.abs(np.sin(a.value)) * a.error + 0.5 * a.error**2 + r.cos(v)
            elif ufunc is np.power:
                exponent = float(args[1].value)
                v = np.power(a.value, exponent)
                base = np.maximum(a.value, 0.0) + a.error
                e = exponent * base ** (exponent - 1.0) * a.error + r.power(a.value, exponent, v)
            elif ufunc is np.exp2:
                v = np.exp2(a.value)
                e = math.log(2.0) * v * a.error + r.exp2(a.value, v)
            elif ufunc is np.floor:
                v = np.floor(a.value)
                # Either integer where the argument is within its error of one: the linear
                # table is continuous there, so the index alone carries no error.
                e = np.zeros_like(v)
            else:
                return NotImplemented
        return Bounded(v, e, r)

    def __array_function__(self, func, types, args, kwargs):
        if func is not np.where:
            return NotImplemented
        condition, first, second = args
        first, second = self.lift(first), self.lift(second)
        chosen = np.asarray(condition, dtype=bool)
        v = np.where(chosen, first.value, second.value)
        e = np.where(chosen, first.error, second.error)
        ambiguous = getattr(condition, "ambiguous", None)
        if ambiguous is not None:
            jump = np.maximum(first.error, second.error) + np.abs(first.value - second.value)
            e = np.where(ambiguous, jump, e)
        return Bounded(v, e, self.rules)

    def _compare(self, other, op):
        other = self.lift(other)
        decision = op(self.value, other.value).view(Decision)
        decision.ambiguous = np.abs(self.value - other.value) <= self.error + other.error
        return decision

    def __lt__(self, other):
        return self._compare(other, np.less)

    def __add__(self, other):
        return np.add(self, other)

    def __radd__(self, other):
        return np.add(other, self)

    def __sub__(self, other):
        return np.subtract(self, other)

    def __rsub__(self, other):
        return np.subtract(other, self)

    def __mul__(self, other):
        return np.multiply(self, other)

    def __rmul__(self, other):
        return np.multiply(other, self)

    def __truediv__(self, other):
        return np.divide(self, other)

    def __rtruediv__(self, other):
        return np.divide(other, self)

    def __neg__(self):
        return np.negative(self)


class NumpyRules:
    """numpy in float32: correctly rounded arithmetic, library functions within 4 ulps."""

    rounding = UNIT_ROUNDOFF
    division = UNIT_ROUNDOFF
    _library = 2 * NUMPY_TRANSCENDENTAL_ULPS * UNIT_ROUNDOFF

    def arccos(self, x, v):
        return self._library * np.abs(v)

    def cos(self, v):
        return self._library * np.abs(v)

    def power(self, x, n, v):
        return self._library * np.abs(v)

    def exp2(self, x, v):
        return self._library * np.abs(v)


class GLRules:
    """GLSL's precision requirements, and the driver's measured error where there are none."""

    rounding = UNIT_ROUNDOFF
    division = 2.5 * 2 * UNIT_ROUNDOFF

    def __init__(self, arccos_error, cos_error):
        self._arccos_error = arccos_error  # a function of x: the measured |error|
        self._cos_error = cos_error

    def arccos(self, x, v):
        return self._arccos_error(x)

    def cos(self, v):
        return self._cos_error + UNIT_ROUNDOFF * np.abs(v)

    def exp2(self, x, v):
        # GLSL 4.60, 4.7.1: exp2 within (3 + 2 |x|) ulp.
        return (3 + 2 * np.abs(x)) * 2 * UNIT_ROUNDOFF * np.abs(v)

    def power(self, x, n, v):
        with np.errstate(divide="ignore", invalid="ignore"):
            log2 = np.log2(np.maximum(x, 1e-300))
            log_error = np.where(x >= 0.5, 2.0**-21, 3 * 2 * UNIT_ROUNDOFF * np.abs(log2))
            exp2_error = (3 + 2 * np.abs(n * log2)) * 2 * UNIT_ROUNDOFF
            relative = n * math.log(2.0) * log_error + exp2_error
        return np.where(x > 0, relative * np.abs(v), 0.0)


def running_bound(prepared, t32: np.ndarray, rules) -> np.ndarray:
    x = np.clip(t32.astype(np.float64), 0.0, 1.0)
    x = np.where(np.isnan(x), 0.0, x)
    result = prepared.formula(Bounded(x, 0.0, rules), *prepared.args)
    return np.asarray(result.error if isinstance(result, Bounded) else 0.0)


# ---------------------------------------------------------------------------------------------
# What the driver's own functions do, measured once per test process.


_MEASURED: dict = {}


def angle_error(mode: str):
    """``x -> |arccos_gl(x) - arccos(x)|`` on float32 ``x`` (the driver's angle, measured)."""
    if mode not in _MEASURED:
        code = glsl_arccos(mode, "measured_arccos")
        _MEASURED[mode] = code

    code = _MEASURED[mode]

    def error(x):
        x32 = x.astype(np.float32)
        driver = evaluate_expression("measured_arccos(x)", x32, code).astype(np.float64)
        return np.abs(driver - np.arccos(x32.astype(np.float64))) + UNIT_ROUNDOFF * np.abs(driver)

    return error


def cos_error() -> float:
    if "cos" not in _MEASURED:
        angles = np.linspace(0.0, math.pi / 2, 1 << 18).astype(np.float32)
        driver = evaluate_expression("cos(x)", angles).astype(np.float64)
        _MEASURED["cos"] = float(np.max(np.abs(driver - np.cos(angles.astype(np.float64)))))
    return _MEASURED["cos"]


def sweep(n: float) -> np.ndarray:
    """float32 cosines: all of [0, 1], dense where the lobe lives and near the peak."""
    rng = np.random.default_rng(int(n * 8) + 3)
    low = 1e-6 ** (1.0 / n)
    t = np.concatenate(
        [
            rng.random(20000),
            low + (1 - low) * rng.random(20000),
            1.0 - np.geomspace(1e-9, 1e-2, 400),
            np.linspace(0.0, 1.0, 1001),
        ]
    )
    return t.astype(np.float32)


def lut_nearest_jumps(prepared, t32):
    """Where ``t (S - 1) + 1/2`` is within rounding of an integer either neighbour may be read."""
    row, last = prepared.args
    row = row.astype(np.float64)
    x = t32.astype(np.float64) * last + 0.5
    boundary = np.rint(x).astype(np.intp)
    near = np.abs(x - boundary) <= 4 * UNIT_ROUNDOFF * x
    below = np.clip(boundary - 1, 0, len(row) - 1)
    above = np.clip(boundary, 0, len(row) - 1)
    return np.where(near, np.abs(row[above] - row[below]), 0.0)


def tolerance(prepared, t32, arccos_mode: str) -> np.ndarray:
    gl_rules = GLRules(angle_error(arccos_mode), cos_error())
    with np.errstate(all="ignore"):
        bound = running_bound(prepared, t32, gl_rules) + running_bound(prepared, t32, NumpyRules())
    allowed = SAFETY * bound + FLUSHED
    if prepared.formula.__name__ == "lut_nearest_formula":
        allowed = allowed + lut_nearest_jumps(prepared, t32)
    return allowed


# ---------------------------------------------------------------------------------------------


@pytest.mark.parametrize("case", CASES, ids=_case_id)
def test_driver_agrees_with_numpy(case):
    method, options = case
    method_options = {k: v for k, v in options.items() if k not in EXPORTER_OPTIONS}
    for n in exponents_for(method, GL_EXPONENTS):
        t = sweep(n)
        lobe = export_lobe(method, n, **options)
        driver = evaluate_lobe(lobe, t)
        reference = specular(t, n, method, backend="numpy", **method_options)
        assert driver.dtype == np.float32 and driver.shape == t.shape
        prepared = prepare(method, n, **method_options)
        allowed = tolerance(prepared, t, options.get("arccos", "polynomial"))
        difference = np.abs(driver.astype(np.float64) - reference.astype(np.float64))
        bad = ~(difference <= allowed)
        assert not bad.any(), (
            f"{method} {options} n = {n}: driver (fast) vs numpy (exact)\n"
            + describe_failures(t, driver, reference, bad)
            + f"\n  allowed there: {allowed[bad][:8]}"
        )


def test_the_bound_is_tight_where_the_driver_is_accurate():
    # The tolerance is not vacuous: for the rational forms it is a few ulps of the lobe.
    t = sweep(64.0)
    prepared = prepare("pow2-schlick", 64.0, squarings=3)
    allowed = tolerance(prepared, t, "polynomial")
    lobe = specular(t, 64.0, "pow2-schlick", squarings=3).astype(np.float64)
    assert np.max(allowed / np.maximum(lobe, 1e-30))[()] < 200 * UNIT_ROUNDOFF * 2**3


def test_polynomial_arccos_is_accurate_to_a_few_ulps():
    # The exporter's default angle: Cephes' asinf is accurate to about 2 ulps in float32
    # (its own error and the square root's); the driver adds nothing beyond that.
    x = np.unique(
        np.concatenate(
            [np.linspace(0.0, 1.0, 200001), 1.0 - np.geomspace(1e-8, 0.5, 20000)]
        ).astype(np.float32)
    )
    driver = evaluate_expression("spec_arccos(x)", x, glsl_arccos("polynomial"))
    exact = np.arccos(x.astype(np.float64))
    relative = np.abs(driver - exact)[exact > 0] / exact[exact > 0]
    assert relative.max() <= 4 * 2 * UNIT_ROUNDOFF


SPECIALS = np.array(
    [np.nan, -np.nan, -np.inf, -1.0, -1e-30, -0.0, 0.0, 0.5, 1.0, 1.5, np.inf], dtype=np.float32
)


@pytest.mark.parametrize("method", METHODS)
def test_special_values_as_numpy(method):
    # NaN and negative cosines give 0, above 1 the peak; -0.0 counts as 0 (it is >= 0).
    for uniform in (False, True) if method in RUNTIME_N_METHODS else (False,):
        lobe = export_lobe(method, None if uniform else 37.5, uniform=uniform)
        driver = evaluate_lobe(lobe, SPECIALS, n=37.5 if uniform else None)
        reference = specular(SPECIALS, 37.5, method, backend="numpy")
        assert np.all(np.isfinite(driver))
        np.testing.assert_allclose(driver[:5], 0.0, atol=0.0)
        np.testing.assert_allclose(driver, reference, rtol=1e-5, atol=1e-6)


@pytest.mark.parametrize("method", RUNTIME_N_METHODS)
def test_run_time_exponent_survives_bad_n(method):
    # n is clamped to the method's range (NaN to its low end): never a NaN, never pow(0, 0).
    lobe = export_lobe(method, uniform=True)
    t = np.array([0.0, 0.3, 0.9, 1.0] * 4, dtype=np.float32)
    n = np.repeat(np.array([np.nan, 0.0, -5.0, 1e9], dtype=np.float32), 4)
    driver = evaluate_lobe(lobe, t, n=n)
    assert np.all(np.isfinite(driver)) and np.all((driver >= 0.0) & (driver <= 1.0))
    low, high = (1.0, 256.0) if method == "lut" else (1.0, 1024.0)
    expected_low = evaluate_lobe(lobe, t[:4], n=low)
    expected_high = evaluate_lobe(lobe, t[:4], n=high)
    np.testing.assert_array_equal(driver[:4], expected_low)
    np.testing.assert_array_equal(driver[4:8], expected_low)
    np.testing.assert_array_equal(driver[12:], expected_high)


# ---------------------------------------------------------------------------------------------
# Run-time n: the shader computes the constants.

# Methods whose run-time constants are the numpy path's closed forms: only float32 rounding
# of those constants separates them from the baked ones. A relative change d of a constant
# moves the lobe, on the epicenter where n (1 - t) <= 0.51, by at most about d (Schlick's
# and the pow2 quotients, the slope of Lyon's base), or by n (1 - t) d for exact; 2^-18
# (32 ulps) covers the few roundings in computing each constant.
CLOSED_FORM_RELATIVE = {
    "exact": 2.0**-16,
    "schlick": 2.0**-18,
    "lyon": 2.0**-18,
    "power-angle": 2.0**-17,
    "kuijk-blake": 2.0**-16,
    "taylor": 2.0**-16,
    "lut": 2.0**-18,
}


def epicenter_grid(n: float) -> np.ndarray:
    low = 0.6 ** (1.0 / n)
    return (low + (1.0 - low) * np.linspace(0.0, 1.0, 4001)).astype(np.float32)


@pytest.mark.parametrize("method", sorted(CLOSED_FORM_RELATIVE))
def test_run_time_exponent_closed_forms_match_the_baked_lobe(method):
    lobe = export_lobe(method, uniform=True)
    for n in exponents_for(method, (1.0, 3.0, 37.5, 64.0, 200.5, 256.0, 1000.0)):
        t = epicenter_grid(n)
        driver = evaluate_lobe(lobe, t, n=n).astype(np.float64)
        baked = evaluate_lobe(export_lobe(method, n), t).astype(np.float64)
        relative = np.abs(driver / baked - 1.0)
        assert relative.max() <= CLOSED_FORM_RELATIVE[method], (method, n, relative.max())


@pytest.mark.parametrize(
    "method, squarings",
    [("scaled-schlick", None), ("pow2-schlick", 3), ("pow2-linear", 3), ("pow2-schlick", 5)],
)
def test_run_time_exponent_fitted_lobe_keeps_its_stated_error(method, squarings):
    # The comment states the lobe's max relative error on the epicenter over n in [1, 1024];
    # the driver's lobe must keep it (up to float32 rounding, 2^j * 16 ulps).
    from specshade.fitting import runtime as fits

    options = {} if squarings is None else {"squarings": squarings}
    lobe = export_lobe(method, uniform=True, **options)
    fit = fits.parameter_fit(method, squarings)
    assert f"{100 * fit.max_lobe_error:.3f} %" in lobe.code
    slack = 2 ** (squarings or 0) * 16 * UNIT_ROUNDOFF
    for n in (1.0, 2.0, 13.0, 64.0, 100.5, 256.0, 600.0, 1024.0):
        t = epicenter_grid(n)
        driver = evaluate_lobe(lobe, t, n=n).astype(np.float64)
        exact = t.astype(np.float64) ** n
        assert np.max(np.abs(driver / exact - 1.0)) <= fit.max_lobe_error + slack, n


def test_run_time_exponent_chebyshev_moves_the_lobe_as_stated():
    from specshade.lobes import chebyshev as chebyshev_runtime

    fit = chebyshev_runtime.chebyshev_coefficient_fit()
    lobe = export_lobe("chebyshev", uniform=True)
    for n in (1.0, 5.0, 64.0, 333.0, 1024.0):
        t = np.linspace(0.0, 1.0, 4001).astype(np.float32)
        driver = evaluate_lobe(lobe, t, n=n).astype(np.float64)
        baked = evaluate_lobe(export_lobe("chebyshev", n), t).astype(np.float64)
        # The stated deviation, plus float32 rounding of the Clenshaw sums (|c| < 1, 11
        # terms) and of the map onto [-1, 1], whose scale 2 / (1 - t_c) reaches 300. The
        # cut-off t_c = exp2(log2(cutoff) / n) may land a few ulps from the baked one: the
        # step of height ~cutoff moves with it.
        t_c = prepare("chebyshev", n).args[0]
        step = np.abs(t.astype(np.float64) - t_c) <= 2.0**-18 * t_c
        difference = np.where(step, 0.0, np.abs(driver - baked))
        assert np.max(difference) <= fit.max_lobe_deviation + 3e-5, n
        assert np.max(np.abs(driver - baked)) <= 1.01 * 1e-3 + 3e-5, n


# ---------------------------------------------------------------------------------------------
# The cross-product form of 1 - N.H.


def unit_pairs(theta, seed=5):
    rng = np.random.default_rng(seed)
    normals = rng.normal(size=(theta.size, 3))
    normals /= np.linalg.norm(normals, axis=1, keepdims=True)
    other = rng.normal(size=(theta.size, 3))
    other -= np.sum(other * normals, axis=1, keepdims=True) * normals
    other /= np.linalg.norm(other, axis=1, keepdims=True)
    return normals, np.cos(theta)[:, None] * normals + np.sin(theta)[:, None] * other


@pytest.mark.parametrize(
    "method",
    [
        "schlick",
        "scaled-schlick",
        "pow2-schlick",
        "pow2-linear",
        "lyon",
        "taylor",
        "kuijk-blake",
        "power-angle",
    ],
)
def test_cross_form_is_at_least_as_accurate_as_the_dot_product(method):
    # From float32 unit vectors: the cross form's error against the float64 lobe at the exact
    # angle is no larger than the dot product's (both see the same rounded vectors).
    n = 256.0 if method != "taylor" else 16.0
    theta = np.linspace(0.0, math.acos(0.6 ** (1.0 / n)), 4001)
    normals, halfways = unit_pairs(theta)
    lobe = export_lobe(method, n, one_minus_t="cross")
    cross = evaluate_lobe_vectors(lobe, normals, halfways).astype(np.float64)
    t = np.sum(normals.astype(np.float32) * halfways.astype(np.float32), axis=1)
    direct = evaluate_lobe(lobe, t).astype(np.float64)
    prepared = prepare(method, n)
    truth = np.asarray(prepared.formula(np.cos(theta), *prepared.args), dtype=np.float64)
    cross_error = np.max(np.abs(cross - truth) / truth)
    direct_error = np.max(np.abs(direct - truth) / truth)
    assert cross_error <= 1.05 * direct_error + 64 * UNIT_ROUNDOFF, (cross_error, direct_error)
    assert cross_error <= 2 ** prepared.params.get("squarings", 0) * 2e-5


def test_cross_form_of_a_method_without_one_minus_t_calls_the_scalar_function():
    for method in ("exact", "chebyshev", "lut"):
        lobe = export_lobe(method, 64, one_minus_t="cross")
        theta = np.linspace(0.0, 0.3, 257)
        normals, halfways = unit_pairs(theta)
        t = np.sum(normals.astype(np.float32) * halfways.astype(np.float32), axis=1)
        # The same lobe of dot(N, H); the driver may round the dot product differently
        # (fused multiply-adds): 3 ulps of t, which the lobe's slope n t^(n-1) amplifies.
        np.testing.assert_allclose(
            evaluate_lobe_vectors(lobe, normals, halfways),
            evaluate_lobe(lobe, t),
            rtol=64 * 3 * 2 * UNIT_ROUNDOFF,
            atol=1e-7,
        )


def test_run_time_cross_form_takes_n():
    lobe = export_lobe("pow2-schlick", uniform=True, one_minus_t="cross")
    theta = np.linspace(0.0, 0.2, 101)
    normals, halfways = unit_pairs(theta)
    values = evaluate_lobe_vectors(lobe, normals, halfways, n=64.0)
    baked = evaluate_lobe_vectors(
        export_lobe("pow2-schlick", 64, squarings=3, one_minus_t="cross"), normals, halfways
    )
    np.testing.assert_allclose(values, baked, rtol=2e-5, atol=1e-7)


# ---------------------------------------------------------------------------------------------
# Precision qualifiers: the mediump export is valid GLSL ES 3.00.


@pytest.mark.parametrize("method", METHODS)
def test_qualified_export_compiles_as_glsl_es(method):
    from specshade.gl import current_gl_context

    for precision in ("mediump", "highp"):
        lobe = export_lobe(method, 64, precision=precision, one_minus_t="cross")
        # Both functions are declared in the precision asked for ...
        assert f"{precision} float spec_lobe({precision} float t)" in lobe.code
        assert f"{precision} float spec_lobe_nh({precision} vec3 N, {precision} vec3 H)" in (
            lobe.code
        )
        # ... and the driver compiles and links them as GLSL ES 3.00 (or raises).
        source = (
            "#version 300 es\nprecision highp float;\n"
            + lobe.code
            + "out highp vec4 color;\nvoid main() { color = vec4(spec_lobe(0.9), "
            "spec_lobe_nh(vec3(0.0, 0.0, 1.0), vec3(0.0, 0.6, 0.8)), 0.0, 1.0); }\n"
        )
        vertex = "#version 300 es\nvoid main() { gl_Position = vec4(0.0, 0.0, 0.0, 1.0); }\n"
        with current_gl_context() as context:
            context.program(vertex_shader=vertex, fragment_shader=source).release()
