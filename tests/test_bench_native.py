"""The native anchor of the benchmark: the C export compiled with OpenMP and called through
ctypes gives numpy's result, a missing compiler is a stated reason, and the kernel
benchmark's records carry the native throughput and ratio (no timing is asserted)."""

from __future__ import annotations

import numpy as np
import pytest

from specshade import specular
from specshade.bench import kernel_benchmark, native
from specshade.cli.report import _bench_table

pytestmark = pytest.mark.slow  # the C compiler

BIT_IDENTICAL = ("schlick", "pow2-schlick", "pow2-linear", "lut", "chebyshev")
TRANSCENDENTAL = ("exact", "taylor", "power-angle", "kuijk-blake")
EXPONENTS = (1, 7.5, 64, 256)

needs_native = pytest.mark.skipif(
    native.availability() is not None, reason=f"no native build: {native.availability()}"
)


@pytest.fixture(scope="module")
def cosines():
    """4096 float32 cosines: the special values, then uniform ones in [-0.1, 1.1]."""
    special = np.array(
        [
            np.nan,
            -1.0,
            2.0,
            0.0,
            1.0,
            -0.0,
            np.inf,
            -np.inf,
            1e-40,
            np.nextafter(np.float32(1), np.float32(0)),
        ],
        dtype=np.float32,
    )
    rest = np.random.default_rng(7).uniform(-0.1, 1.1, 4096 - special.size)
    t = np.concatenate([special, rest.astype(np.float32)])
    assert t.size == 4096 and t.dtype == np.float32
    return t


def _native(method, n, t):
    out = np.full_like(t, -7.0)
    return native.native_lobe(method, n).evaluate(t, out)


@needs_native
@pytest.mark.parametrize("n", EXPONENTS)
@pytest.mark.parametrize("method", BIT_IDENTICAL)
def test_bit_for_bit_numpy_without_transcendentals(method, n, cosines):
    expected = specular(cosines, n, method, backend="numpy")
    got = _native(method, n, cosines)
    differs = np.flatnonzero(got.view(np.uint32) != expected.view(np.uint32))
    assert differs.size == 0, (
        f"{method} n={n}: t={cosines[differs[:5]]} C={got[differs[:5]]} "
        f"numpy={expected[differs[:5]]}"
    )


@needs_native
@pytest.mark.parametrize("n", EXPONENTS)
@pytest.mark.parametrize("method", TRANSCENDENTAL)
def test_transcendental_methods_within_the_bound(method, n, cosines):
    expected = specular(cosines, n, method, backend="numpy")
    got = _native(method, n, cosines)
    assert not np.any(np.isnan(got))
    difference = native.max_abs_difference(got, expected)
    assert difference < native.TRANSCENDENTAL_BOUND, (method, n, difference)


@needs_native
def test_libraries_are_cached_per_method_n_and_options():
    first = native.native_lobe("pow2-schlick", 64, squarings=3)
    assert native.native_lobe("pow2-schlick", 64, squarings=3) is first
    assert native.native_lobe("pow2-schlick", 64, squarings=4) is not first


def test_missing_compiler_gives_a_reason(monkeypatch):
    monkeypatch.setenv("CC", "/nonexistent/specshade-cc")
    reason = native.availability()
    assert reason is not None and "no C compiler" in reason and "specshade-cc" in reason
    with pytest.raises(native.NativeUnavailable, match="no C compiler"):
        native.native_lobe("schlick", 8)
    result = kernel_benchmark(methods=["schlick"], exponents=(8,), size=4096, repeats=1)
    assert result["native"]["reason"] == reason
    (record,) = result["methods"]
    assert record["native"] is None and record["compiled_vs_native"] is None
    table = _bench_table(result)
    assert "numba/C" in [column.header for column in table.columns]
    assert "no C compiler" in table.caption


def test_evaluate_refuses_other_arrays():
    lobe = native.NativeLobe("schlick", 8, "cc", "", library=None)
    with pytest.raises(ValueError, match="float32"):
        lobe.evaluate(np.zeros(4), np.zeros(4, np.float32))
    with pytest.raises(ValueError, match="size"):
        lobe.evaluate(np.zeros(4, np.float32), np.zeros(3, np.float32))


@needs_native
def test_kernel_benchmark_records_carry_the_native_anchor():
    result = kernel_benchmark(methods=["pow2-schlick"], exponents=(64,), size=4096, repeats=1)
    assert result["native"]["reason"] is None
    assert "-fopenmp" in result["native"]["flags"]
    (record,) = result["methods"]
    assert record["native"]["mvalues_per_s"] > 0
    assert record["compiled_vs_native"] > 0
    assert record["native_max_abs_difference"] == 0.0
    assert record["native_matches"] is True
    assert record["native_vs_compiled_max_abs_difference"] >= 0.0
    table = _bench_table(result)
    assert "numba/C" in [column.header for column in table.columns]
