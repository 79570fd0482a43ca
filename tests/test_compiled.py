r"""The compiled path: ``backend="numba"`` against the numpy path, for every method.

Tolerance, and why. The two paths run the same formula but not in the same arithmetic:

* on float64 input both work in float64, but with different ``arccos``/``cos``/``pow``
  implementations;
* on float32 input the numpy path rounds every operation to float32, the per-``n`` constants
  included (``k`` and ``1 - k`` separately), while the numba kernel promotes to float64 as
  soon as a float64 constant enters (``arccos`` of a float32 stays float32 there) and rounds
  once, at the end.

So the two may differ by the forward rounding error of the formula in float32. That error is
bounded below, form by form, to first order (Higham's running error analysis): each
rounding contributes its unit roundoff $u$ times the magnitude it rounds, amplified by the
formula's condition, notably by cancellation (``1 - s(1 - t)`` with a large slope ``s``,
``k + (1 - k) t`` with a large ``k``, the map onto Chebyshev's $[-1, 1]$), and each of the
$j$ squarings doubles a relative error, hence the factor $2^j$. Library functions are
budgeted at ``TRANSCENDENTAL_ULPS`` ulps. The tolerance is ``SAFETY`` times the sum of both
paths' bounds (float32 and float64), plus the final rounding of the kernel's result.
Where a step or a table index decides between two values (Chebyshev's cut-off, the nearest
table sample) and ``t`` lies within rounding of the decision point, the step itself is
allowed. Below the smallest normal number (float32 results under about 1e-38) rounding is
absolute, and a few units of the smallest subnormal are allowed.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from conftest import METHODS, describe_failures, exponents_for, special_value_arrays
from specshade import compiled, get_method, specular
from specshade.lobes import AUTO_NUMBA_MIN_SIZE, prepare

SAFETY = 2.0
TRANSCENDENTAL_ULPS = 4
UNIT_ROUNDOFF = {np.dtype(np.float32): 2.0**-24, np.dtype(np.float64): 2.0**-53}
COMPILED_EXPONENTS = (1.0, 2.0, 7.0, 37.5, 64.0, 255.0, 256.0, 1000.0)

CASES = [(method, {}) for method in METHODS] + [
    ("taylor", {"terms": 6}),
    ("chebyshev", {"degree": 10}),
    ("chebyshev", {"degree": 2, "cutoff": 0.1}),
    ("lyon", {"squarings": 0}),
    ("lyon", {"squarings": 5}),
    ("power-angle", {"squarings": 0}),
    ("power-angle", {"squarings": 6}),
    ("lut", {"interpolation": "nearest"}),
    ("lut", {"samples": 4096}),
    ("kuijk-blake", {"constants": "printed"}),
    ("scaled-schlick", {"epicenter": 0.5}),
    ("pow2-schlick", {"squarings": 0}),
    ("pow2-schlick", {"squarings": 5}),
    ("pow2-linear", {"squarings": 5}),
]


def _case_id(case):
    method, options = case
    return method + "".join(f"-{k}={v}" for k, v in options.items())


# ---------------------------------------------------------------------------------------------
# First-order forward error bounds, one per formula. ``t`` is float64 (the exact input),
# ``u`` the unit roundoff of the arithmetic; each returns a bound on |computed - exact|.


def _powered(base, base_error, squarings, u, result):
    """Error of ``max(base, 0)^(2^j)`` given the base's error, squarings' roundings included."""
    m = 2**squarings
    base = np.maximum(base, 0.0)
    return m * (base + base_error) ** (m - 1) * base_error + m * u * result


def _exact_bound(t, u, tau, n):
    return tau * t**n


def _taylor_bound(t, u, tau, coefficients_high_first):
    g = np.array(coefficients_high_first[::-1])  # lowest degree first
    d = len(g) - 1
    theta_squared = np.arccos(t) ** 2
    total = np.zeros_like(t)
    for m, c in enumerate(g):
        # theta carries tau, its square 2 tau + u; the coefficient u; Horner 2d roundings.
        total += abs(c) * theta_squared**m * (m * (2 * tau + u) + (2 * d + 1) * u)
    return total


def _chebyshev_bound(t, u, tau, t_c, scale, offset, coefficients_high_first):
    c = np.array(coefficients_high_first)
    x = scale * t + offset
    dx = u * (2 * np.abs(scale * t) + np.abs(offset) + np.abs(x))
    d = len(c) - 1
    size = sum(abs(ck) * np.abs(x) ** (d - i) for i, ck in enumerate(c))
    slope = np.abs(np.polyval(np.polyder(c), x))
    bound = (2 * d + 1) * u * size + slope * dx
    step = np.abs(t - t_c) <= 2 * u * t_c
    return np.where(step, bound + np.abs(np.polyval(c, x)), bound)


def _one_minus_t_times(t, u, factor):
    """``factor (1 - t)`` and its rounding error (1 - t itself is exact for t >= 1/2)."""
    w = 1.0 - t
    product = factor * w
    return product, abs(factor) * u * w + u * np.abs(product)


def _flushed(value, error, floor):
    """Where rounding can move a base across the flush floor, the two paths may differ by
    the whole (tiny) powered value: allow it there."""
    return np.abs(value - floor) <= error


def _pow2_linear_bound(t, u, tau, slope, squarings, floor):
    product, product_error = _one_minus_t_times(t, u, slope)
    base = 1.0 - product
    base_error = product_error + u * np.abs(base)
    result = np.where(base < floor, 0.0, base) ** (2**squarings)
    bound = _powered(base, base_error, squarings, u, result)
    return np.where(
        _flushed(base, base_error, floor), bound + (floor + base_error) ** (2**squarings), bound
    )


def _quotient(t, u, c):
    product, product_error = _one_minus_t_times(t, u, c)
    denominator = 1.0 + product
    q = t / denominator
    q_error = q * ((product_error + u * np.abs(denominator)) / denominator + u)
    return q, q_error


def _schlick_bound(t, u, tau, c):
    return _quotient(t, u, c)[1]


def _pow2_schlick_bound(t, u, tau, c, squarings, floor):
    q, q_error = _quotient(t, u, c)
    bound = _powered(q, q_error, squarings, u, np.where(q < floor, 0.0, q) ** (2**squarings))
    return np.where(
        _flushed(q, q_error, floor), bound + (floor + q_error) ** (2**squarings), bound
    )


def _power_angle_bound(t, u, tau, scale, squarings, floor):
    angle = np.minimum(scale * np.arccos(t), math.pi / 2)
    angle_error = angle * (tau + 2 * u) + u * math.pi / 2  # pi/2 itself is rounded
    c = np.cos(angle)
    c_error = np.sin(angle) * angle_error + tau * np.abs(c) + tau
    bound = _powered(c, c_error, squarings, u, np.where(c < floor, 0.0, c) ** (2**squarings))
    return np.where(
        _flushed(c, c_error, floor), bound + (floor + c_error) ** (2**squarings), bound
    )


def _kuijk_blake_bound(t, u, tau, a, inner, outer, b):
    alpha = np.arccos(t)
    alpha_error = tau * alpha
    near = 1.0 - inner * alpha**2
    near_error = u * (1 + np.abs(near)) + inner * alpha**2 * (2 * tau + 3 * u)
    gap = b - np.minimum(alpha, b)
    gap_error = alpha_error + u * (b + gap)
    far = outer * gap**2
    far_error = outer * (2 * gap * gap_error + 3 * u * gap**2)
    bound = np.maximum(near_error, far_error)
    # At alpha = a the pieces meet with equal value and slope: either side is fine there.
    boundary = np.abs(alpha - a) <= alpha_error + u * a
    return np.where(boundary, bound + np.abs(near - far), bound)


def _lut_linear_bound(t, u, tau, row, last):
    row = row.astype(np.float64)
    x = t * last
    i = np.minimum(np.floor(x), last - 1).astype(np.intp)
    # The slope of the cell, or of a neighbour where rounding moves x across a cell's end.
    steps = np.abs(np.diff(row))
    neighbours = (steps[i], steps[np.maximum(i - 1, 0)], steps[np.minimum(i + 1, len(steps) - 1)])
    step = np.maximum.reduce(neighbours)
    y = row[i] + (x - i) * (row[i + 1] - row[i])
    return step * u * x + u * (2 * step + np.abs(y))


def _lut_nearest_bound(t, u, tau, row, last):
    # The same sample, exactly, unless t (S - 1) + 1/2 lies within rounding of an integer:
    # then the two paths may read the samples on either side of it.
    row = row.astype(np.float64)
    x = t * last + 0.5
    boundary = np.rint(x).astype(np.intp)
    near_boundary = np.abs(x - boundary) <= 2 * u * x
    below = np.clip(boundary - 1, 0, len(row) - 1)
    above = np.clip(boundary, 0, len(row) - 1)
    return np.where(near_boundary, np.abs(row[above] - row[below]), 0.0)


def _horner_value_and_error(x, x_error, u, coefficients_high_first):
    """A Horner polynomial at ``x``, its rounding error (constants rounded too) and the
    error carried from ``x``."""
    c = np.array(coefficients_high_first)
    d = len(c) - 1
    value = np.polyval(c, x)
    size = sum(abs(ck) * np.abs(x) ** (d - i) for i, ck in enumerate(c))
    slope = np.abs(np.polyval(np.polyder(c), x)) if d else 0.0
    return value, (2 * d + 2) * u * size + slope * x_error


def _cut_and_flush(x, u, cut, base, base_error, squarings, floor):
    """The families' base, 0 from ``cut`` on and flushed under ``floor``, then squared: where
    rounding can move ``x`` across the cut or the base across the floor, the two paths may
    differ by the whole powered value."""
    live = np.where(x < cut, base, 0.0)
    result = np.where(live < floor, 0.0, live) ** (2**squarings)
    bound = _powered(live, base_error, squarings, u, result)
    near_cut = np.abs(x - cut) <= 4 * u * (cut + x)
    whole = (np.abs(base) + base_error) ** (2**squarings)
    bound = np.where(near_cut, bound + whole, bound)
    return np.where(
        _flushed(live, base_error, floor), bound + (floor + base_error) ** (2**squarings), bound
    )


def _pow2_poly_bound(t, u, tau, coefficients, cut, squarings, floor):
    x = 1.0 - t
    x_error = u * x
    base, base_error = _horner_value_and_error(x, x_error, u, coefficients)
    return _cut_and_flush(x, u, cut, base, base_error, squarings, floor)


def _pow2_rational_bound(t, u, tau, numerator, denominator, cut, squarings, floor):
    x = 1.0 - t
    x_error = u * x
    p, p_error = _horner_value_and_error(x, x_error, u, numerator)
    q, q_error = _horner_value_and_error(x, x_error, u, denominator)
    r = p / q
    r_error = (p_error + np.abs(r) * q_error) / np.abs(q) + u * np.abs(r)
    return _cut_and_flush(x, u, cut, r, r_error, squarings, floor)


def _spherical_gaussian_bound(t, u, tau, rate):
    argument = rate * (t - 1.0)
    argument_error = 3 * u * np.abs(argument)  # the constant, t - 1 and the product
    y = np.exp2(argument)
    return y * (math.log(2.0) * argument_error + tau)


BOUNDS = {
    "pow2_poly_form": _pow2_poly_bound,
    "pow2_rational_form": _pow2_rational_bound,
    "spherical_gaussian_form": _spherical_gaussian_bound,
    "exact_formula": _exact_bound,
    "taylor_formula": _taylor_bound,
    "chebyshev_formula": _chebyshev_bound,
    "pow2_linear_form": _pow2_linear_bound,
    "schlick_quotient": _schlick_bound,
    "pow2_schlick_form": _pow2_schlick_bound,
    "power_angle_formula": _power_angle_bound,
    "kuijk_blake_formula": _kuijk_blake_bound,
    "lut_linear_formula": _lut_linear_bound,
    "lut_nearest_formula": _lut_nearest_bound,
}


def rounding_bound(prepared, t: np.ndarray, u: float) -> np.ndarray:
    """First-order bound on the rounding error of ``prepared`` at ``t`` with unit roundoff u."""
    bound = BOUNDS[prepared.formula.__name__]
    tau = 2 * TRANSCENDENTAL_ULPS * u
    with np.errstate(all="ignore"):
        return bound(np.clip(t, 0.0, 1.0), u, tau, *prepared.args)


def tolerance(prepared, t: np.ndarray, dtype) -> np.ndarray:
    u = UNIT_ROUNDOFF[np.dtype(dtype)]
    u64 = UNIT_ROUNDOFF[np.dtype(np.float64)]
    with np.errstate(all="ignore"):
        reference = np.asarray(prepared.formula(np.clip(t, 0.0, 1.0), *prepared.args), np.float64)
    return (
        SAFETY * (rounding_bound(prepared, t, u) + rounding_bound(prepared, t, u64))
        + u * np.abs(reference)
        + underflow(dtype)
    )


def underflow(dtype) -> float:
    """Below the smallest normal number rounding is absolute: half a unit of the smallest
    subnormal per operation, a few operations deep."""
    return 8 * float(np.finfo(dtype).smallest_subnormal)


def sweep(n: float, dtype) -> np.ndarray:
    rng = np.random.default_rng(int(n * 8) + 1)
    low = 1e-6 ** (1.0 / n)
    t = np.concatenate(
        [
            rng.random(20000),
            low + (1 - low) * rng.random(20000),
            1.0 - np.geomspace(1e-9, 1e-2, 400),
            np.linspace(0.0, 1.0, 1001),
        ]
    )
    return t.astype(dtype)


# ---------------------------------------------------------------------------------------------


def test_every_formula_has_a_bound():
    formulas = {prepare(m, 8, **o).formula.__name__ for m, o in CASES}
    assert formulas == set(BOUNDS)


def test_numba_is_available():
    assert compiled.numba_available()


@pytest.mark.slow
@pytest.mark.parametrize("case", CASES, ids=_case_id)
@pytest.mark.parametrize("dtype", [np.float32, np.float64])
def test_numba_agrees_with_numpy(case, dtype):
    method, options = case
    for n in exponents_for(method, COMPILED_EXPONENTS):
        t = sweep(n, dtype)
        fast = specular(t, n, method, backend="numba", **options)
        slow = specular(t, n, method, backend="numpy", **options)
        assert fast.dtype == slow.dtype == dtype
        prepared = prepare(method, n, **options)
        t64 = t.astype(np.float64)
        allowed = tolerance(prepared, t64, dtype)
        bad = ~(np.abs(fast.astype(np.float64) - slow.astype(np.float64)) <= allowed)
        assert not bad.any(), (
            f"{method} {options} n = {n}, {np.dtype(dtype).name}: numba (fast) vs numpy (exact)\n"
            + describe_failures(t, fast, slow, bad)
            + f"\n  allowed there: {allowed[bad][:8]}"
        )


# These formulas are written in the working precision (specshade._ops.literal): on float32
# the kernel runs the very float32 operations of the numpy path, in the same order (the
# coefficients of a polynomial too: the kernel takes them as a float32 array).
WORKING_PRECISION = (
    "schlick",
    "scaled-schlick",
    "pow2-schlick",
    "pow2-linear",
    "lyon",
    "chebyshev",
)


@pytest.mark.parametrize("method", WORKING_PRECISION)
def test_float32_numba_is_numpy_float32_bit_for_bit(method):
    for n in exponents_for(method, (2.0, 64.0, 255.0, 1000.0)):
        t = sweep(n, np.float32)
        fast = specular(t, n, method, backend="numba")
        slow = specular(t, n, method, backend="numpy")
        assert fast.dtype == np.float32
        bad = fast != slow
        assert not bad.any(), describe_failures(t, fast, slow, bad)


def test_float32_kernel_computes_in_float32():
    # The compiled kernel's signature shows the working precision of its constants.
    prepared = prepare("pow2-schlick", 64, squarings=3)
    specular(
        np.linspace(0, 1, 16, dtype=np.float32), 64, "pow2-schlick", backend="numba", squarings=3
    )
    kernel = compiled.kernel_for(prepared.formula, 3, compiled.integer_literals(prepared.args))
    signatures = [str(signature) for signature in kernel.signatures]
    assert any("float32, float32, float32, int64, float32" in s for s in signatures), signatures


def test_coefficients_reach_the_kernel_as_a_float32_tuple():
    # A tuple of known length lets the Horner loop unroll; an array kept it a scalar loop.
    prepared = prepare("chebyshev", 64)
    specular(np.linspace(0, 1, 16, dtype=np.float32), 64, "chebyshev", backend="numba")
    kernel = compiled.kernel_for(prepared.formula, 4, compiled.integer_literals(prepared.args))
    signatures = [str(signature) for signature in kernel.signatures]
    assert any("UniTuple(float32, 7)" in s for s in signatures), signatures


def test_numba_float64_is_close_to_numpy_float64():
    # On float64 input both paths are float64: the agreement is at the level of ulps.
    for method in ("exact", "schlick", "scaled-schlick", "pow2-schlick", "lut", "lyon"):
        t = sweep(64.0, np.float64)
        fast = specular(t, 64, method, backend="numba")
        slow = specular(t, 64, method, backend="numpy")
        np.testing.assert_allclose(fast, slow, rtol=1e-12, atol=1e-15, err_msg=method)


def test_special_values_clamp_as_in_numpy():
    cases = special_value_arrays(2).ravel()
    for method in METHODS:
        for dtype in (np.float32, np.float64):
            t = cases.astype(dtype)
            fast = specular(t, 64, method, backend="numba")
            slow = specular(t, 64, method, backend="numpy")
            prepared = prepare(method, 64)
            allowed = tolerance(prepared, np.nan_to_num(t.astype(np.float64), nan=0.0), dtype)
            assert np.all(np.abs(fast.astype(float) - slow.astype(float)) <= allowed), method


def test_evaluate_clamps_unclamped_input():
    prepared = prepare("schlick", 8)
    t = np.array([-1.0, np.nan, 2.0, np.inf, 0.5])
    np.testing.assert_array_equal(
        compiled.evaluate(prepared, t), [0.0, 0.0, 1.0, 1.0, 0.5 / (8 - 4 + 0.5)]
    )


def test_evaluate_keeps_shape_and_dtype():
    prepared = prepare("pow2-schlick", 64)
    t = np.linspace(0, 1, 24, dtype=np.float32).reshape(2, 3, 4)[:, ::2, :]
    y = compiled.evaluate(prepared, t)
    assert y.shape == t.shape and y.dtype == np.float32


def test_one_kernel_per_formula():
    prepared = prepare("schlick", 8)
    first = compiled.kernel_for(prepared.formula, len(prepared.args))
    assert compiled.kernel_for(prepared.formula, len(prepared.args)) is first
    # scaled-schlick runs the very same formula, so the very same kernel.
    other = prepare("scaled-schlick", 8)
    assert other.formula is prepared.formula
    assert compiled.kernel_for(other.formula, len(other.args)) is first


def test_one_kernel_per_number_of_squarings():
    # The number of squarings is written into the kernel as a constant (so that the squaring
    # loop unrolls): one kernel per j, shared by every n and k with that j.
    three = prepare("pow2-schlick", 100, squarings=3)
    assert compiled.integer_literals(three.args) == ((1, 3),)
    also_three = prepare("pow2-schlick", 37, squarings=3)
    five = prepare("pow2-schlick", 100, squarings=5)
    kernel = compiled.kernel_for(three.formula, 2, compiled.integer_literals(three.args))
    assert compiled.kernel_for(also_three.formula, 2, ((1, 3),)) is kernel
    assert compiled.kernel_for(five.formula, 2, compiled.integer_literals(five.args)) is not kernel
    t = np.linspace(0.0, 1.0, 1001)
    for prepared, _ in ((three, 100), (also_three, 37), (five, 100)):
        np.testing.assert_allclose(
            compiled.evaluate(prepared, t),
            prepared.formula(t, *prepared.args),
            rtol=1e-13,
            atol=1e-300,
        )


def test_integer_literals_ignore_floats_bools_and_arrays():
    assert compiled.integer_literals((1.5, 2, True, np.int64(4), np.zeros(2), (1, 2))) == (
        (1, 2),
        (3, 4),
    )


def test_auto_picks_numba_for_large_arrays():
    t = np.linspace(0.0, 1.0, AUTO_NUMBA_MIN_SIZE, dtype=np.float32)
    for method in ("pow2-schlick", "power-angle", "lut"):
        np.testing.assert_array_equal(
            specular(t, 100, method, backend="auto"), specular(t, 100, method, backend="numba")
        )
        small = t[:-1]
        np.testing.assert_array_equal(
            specular(small, 100, method, backend="auto"),
            specular(small, 100, method, backend="numpy"),
        )


def test_auto_is_the_default():
    t = np.linspace(0.0, 1.0, AUTO_NUMBA_MIN_SIZE + 5)
    np.testing.assert_array_equal(specular(t, 64), specular(t, 64, backend="numba"))


def test_unknown_backend():
    with pytest.raises(ValueError, match="unknown backend 'gpu'"):
        specular(np.linspace(0, 1, 4), 8, backend="gpu")


def test_unavailable_numba_is_reported(monkeypatch):
    monkeypatch.setitem(compiled._STATE, "checked", True)
    monkeypatch.setitem(compiled._STATE, "available", False)
    monkeypatch.setitem(compiled._STATE, "error", "ImportError: no numba here")
    with pytest.raises(RuntimeError, match="no numba here"):
        specular(np.linspace(0, 1, 4), 8, backend="numba")
    # backend="auto" falls back to numpy.
    t = np.linspace(0, 1, AUTO_NUMBA_MIN_SIZE)
    np.testing.assert_array_equal(specular(t, 8, backend="auto"), specular(t, 8, backend="numpy"))


@pytest.mark.parametrize("method", METHODS)
def test_every_method_promises_the_same_on_both_paths(method):
    # The compiled path keeps the record's promises: monotone where promised, in [0, 1].
    n = exponents_for(method)[-2]
    t = np.linspace(0.0, 1.0, 100001)
    y = specular(t, n, method, backend="numba")
    assert np.all((y >= 0) & (y <= 1))
    if get_method(method).monotonic:
        assert np.all(np.diff(y) >= -1e-12)


# --------------------------------------------------------------------------------------------
# Concurrent calls, whatever numba's threading layer.

_CONCURRENT_SCRIPT = r"""
import sys, threading
import numpy as np
import numba
import specshade
from specshade import compiled
from specshade.render import render

layer = sys.argv[1]
t = np.random.default_rng(7).random(65536).astype(np.float32)
methods = ("pow2-schlick", "schlick", "exact", "lut")
# From the numpy path, so that the threads below make the very first parallel launches.
expected = {m: specshade.specular(t, 64, m, backend="numpy") for m in methods}
failures = []

def calls(index):
    try:
        for call in range(20):
            method = methods[(index + call) % len(methods)]
            y = specshade.specular(t, 64, method, backend="numba")
            # The two paths agree to float32 rounding (see the module's tolerances).
            if not np.allclose(y, expected[method], rtol=1e-5, atol=1e-6):
                failures.append((index, call, method))
    except BaseException as error:  # noqa: BLE001 - reported below
        failures.append(repr(error))

threads = [threading.Thread(target=calls, args=(i,)) for i in range(4)]
for thread in threads:
    thread.start()
for thread in threads:
    thread.join()
assert compiled.threading_layer() == numba.threading_layer() == layer, numba.threading_layer()
assert not failures, failures

# A small render from threads, beside specular calls from others.
reference = render("sphere", "pow2-schlick", 64, size=(48, 32)).linear
images = []

def draw():
    images.append(render("sphere", "pow2-schlick", 64, size=(48, 32)).linear)

threads = [threading.Thread(target=draw) for _ in range(2)]
threads += [threading.Thread(target=calls, args=(i,)) for i in range(2)]
for thread in threads:
    thread.start()
for thread in threads:
    thread.join()
assert not failures, failures
assert len(images) == 2 and all(np.array_equal(image, reference) for image in images)
print("ok", numba.threading_layer())
"""


def _threading_layers() -> list[str]:
    """The layers numba can load here: workqueue always, omp and tbb where their libraries
    are installed."""
    import importlib

    layers = ["workqueue"]
    for layer, module in (("omp", "numba.np.ufunc.omppool"), ("tbb", "numba.np.ufunc.tbbpool")):
        try:
            importlib.import_module(module)
        except ImportError:
            continue
        layers.append(layer)
    return layers


@pytest.mark.slow
@pytest.mark.parametrize("layer", _threading_layers())
def test_concurrent_calls_are_safe_on_every_threading_layer(layer, tmp_path):
    import os
    import subprocess
    import sys

    script = tmp_path / "threads_calling_specular.py"
    script.write_text(_CONCURRENT_SCRIPT)
    environment = {**os.environ, "NUMBA_THREADING_LAYER": layer, "NUMBA_NUM_THREADS": "4"}
    result = subprocess.run(
        [sys.executable, str(script), layer],
        capture_output=True,
        text=True,
        timeout=900,
        env=environment,
    )
    assert result.returncode == 0, (result.returncode, result.stdout, result.stderr[-3000:])
    assert result.stdout.strip() == f"ok {layer}"


def test_launches_are_serialized_where_the_layer_is_not_threadsafe(monkeypatch):
    held = []

    def kernel(value):
        held.append(compiled._LAUNCH_LOCK.locked())
        return value

    monkeypatch.setitem(compiled._LAYER, "name", "workqueue")
    monkeypatch.setitem(compiled._LAYER, "threadsafe", False)
    assert compiled.run_parallel(kernel, 3) == 3
    monkeypatch.setitem(compiled._LAYER, "name", "omp")
    monkeypatch.setitem(compiled._LAYER, "threadsafe", True)
    assert compiled.run_parallel(kernel, 4) == 4
    assert held == [True, False]
    assert set(compiled.THREADSAFE_LAYERS) == {"tbb", "omp"}


def test_every_parallel_kernel_is_launched_through_the_guard():
    # A numba kernel compiled with parallel=True anywhere in the package must be launched by
    # compiled.run_parallel, the one place that knows whether the threading layer is safe.
    import pathlib
    import re

    import specshade

    root = pathlib.Path(specshade.__file__).parent
    pattern = re.compile(r"njit\([^)]*parallel\s*=\s*True")
    users = [path for path in root.rglob("*.py") if pattern.search(path.read_text())]
    assert users, "no parallel kernel found: the pattern is out of date"
    for path in users:
        text = path.read_text()
        assert "run_parallel" in text, f"{path} compiles a parallel kernel without the guard"
