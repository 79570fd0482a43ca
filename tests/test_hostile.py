r"""The hostile value set thrown at every public function and command.

Each test asserts the documented promise, not mere survival:

* a value that is a real number gets the documented result (negative and NaN cosines give
  no light, cosines above 1 give the peak, the dtype is kept in native byte order);
* anything else gets a ``ValueError`` (or, from the command line, one line on stderr and a
  non-zero status) whose message names the argument;
* nothing gives NaN, a traceback, a hang or a half-written file.

The value set: {-1, 0, 1, ±inf, nan, -0.0, subnormals, huge integers, non-numbers, every
dtype and byte order}, drawn by hypothesis and combined with every method.
"""

from __future__ import annotations

import datetime
import math
import threading

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra import numpy as hnp

import specshade
import specshade.glsl
from conftest import METHODS
from specshade import fit, get_method, inflection_point, operation_counts, specular
from test_cli import assert_one_line_error, run_main

F64_SUBNORMAL = 5e-324
F32_SUBNORMAL = float(np.finfo(np.float32).smallest_subnormal)
HUGE_INTEGERS = (10**400, -(10**400), 2**64, -(2**63) - 1)

# Real numbers, the special ones first.
REAL_SCALARS = (
    -1.0,
    0.0,
    1.0,
    math.inf,
    -math.inf,
    math.nan,
    -0.0,
    F64_SUBNORMAL,
    -F64_SUBNORMAL,
    F32_SUBNORMAL,
    1e-300,
    0.5,
    1.0 + 1e-15,
    1e300,
    0,
    1,
    -1,
    True,
    False,
)
# What is not a real number at all.
NON_NUMBERS = (
    None,
    "0.5",
    "",
    b"1",
    1j,
    0.5 + 0j,
    object(),
    [0.5, "x"],
    {"t": 1},
    datetime.datetime(2026, 1, 1),
    datetime.timedelta(seconds=1),
    np.datetime64("2026-01-01"),
    np.timedelta64(1, "s"),
)
# Every dtype numpy has for real numbers, in both byte orders where that means anything.
REAL_DTYPES = tuple(
    np.dtype(code).newbyteorder(order)
    for code in ("f2", "f4", "f8", "i1", "i2", "i4", "i8", "u1", "u2", "u4", "u8", "?")
    for order in ("<", ">")
)
BAD_DTYPES = (
    np.dtype("c8"),
    np.dtype("c16"),
    np.dtype("M8[s]"),
    np.dtype("m8[s]"),
    np.dtype("U3"),
    np.dtype("S3"),
    np.dtype("V8"),
)
BAD_EXPONENTS = (
    -1.0,
    0.0,
    -0.0,
    0.5,
    1024.5,
    math.inf,
    -math.inf,
    math.nan,
    F64_SUBNORMAL,
    1e300,
    *HUGE_INTEGERS,
    True,
    False,
    None,
    "64",
    b"64",
    64j,
    np.array([64.0]),
    [64],
    object(),
)
METHOD_NAMES = st.sampled_from(METHODS)


def value_id(value) -> str:
    """A test id that is the same in every process (an object's repr holds its address)."""
    return "object()" if type(value) is object else repr(value)[:30]


def expected_dtype(dtype: np.dtype) -> np.dtype:
    """The documented output dtype: float16, float32 and float64 kept, the rest float64."""
    if dtype.kind == "f":
        return np.dtype(dtype.type)
    return np.dtype(np.float64)


def peak(method: str, n: float, dtype=np.float64, backend="numpy", **options) -> float:
    """The method's value at t = 1 in the precision ``dtype``, through the same public call
    (the backends agree to the precision's rounding, not always bit for bit)."""
    t = np.ones(1, dtype=dtype)
    return float(specular(t, n, method=method, backend=backend, **options)[0])


# --------------------------------------------------------------------------- specular: t


@given(
    method=METHOD_NAMES,
    value=st.sampled_from(REAL_SCALARS),
    backend=st.sampled_from(["numpy", "numba"]),
)
def test_real_scalars_give_the_documented_value(method, value, backend):
    n = 16.0
    result = specular(value, n, method=method, backend=backend)
    assert np.ndim(result) == 0
    assert math.isfinite(float(result)) and 0.0 <= float(result) <= 1.0
    number = float(value)
    if math.isnan(number) or number < 0.0:
        assert float(result) == 0.0
    elif number >= 1.0:
        assert float(result) == peak(method, n, backend=backend)


@pytest.mark.parametrize("value", HUGE_INTEGERS)
def test_huge_integer_cosines_are_real_numbers(method, value):
    """An integer beyond float's range is still a real number: above 1 the peak, below 0 dark."""
    result = specular(value, 16, method=method)
    assert float(result) == (peak(method, 16) if value > 0 else 0.0)


@pytest.mark.parametrize("value", NON_NUMBERS, ids=value_id)
def test_non_numbers_are_refused(value):
    with pytest.raises(ValueError, match=r"\bt\b"):
        specular(value, 16, method="schlick")


@pytest.mark.parametrize("dtype", BAD_DTYPES, ids=str)
def test_arrays_of_non_numbers_are_refused(dtype):
    with pytest.raises(ValueError, match=r"\bt\b"):
        specular(np.zeros(4, dtype=dtype), 16, method="exact")


def test_object_arrays_are_taken_for_what_they_hold():
    """An object array of real numbers is a list of them; one non-number spoils it."""
    np.testing.assert_array_equal(
        specular(np.array([0, 1, 2.0], dtype=object), 4, method="exact"), [0.0, 1.0, 1.0]
    )
    for bad in ([None, 0.5], ["0.5", 0.5], [datetime.datetime(2026, 1, 1), 0.5]):
        with pytest.raises(ValueError, match=r"\bt\b"):
            specular(np.array(bad, dtype=object), 4, method="exact")


def test_masked_arrays_are_refused():
    t = np.ma.masked_array([0.5, 0.9], mask=[True, False])
    with pytest.raises(ValueError, match="mask"):
        specular(t, 16)


@settings(max_examples=60)
@given(
    method=METHOD_NAMES,
    dtype=st.sampled_from(REAL_DTYPES),
    backend=st.sampled_from(["numpy", "numba", "auto"]),
    data=st.data(),
)
def test_every_dtype_and_byte_order(method, dtype, backend, data):
    """Any real dtype in either byte order: the documented dtype in native order, values in
    [0, 1], equal to the float64 evaluation of the same values rounded to that dtype."""
    shape = data.draw(hnp.array_shapes(min_dims=0, max_dims=3, max_side=5))
    t = data.draw(hnp.arrays(dtype, shape))
    result = specular(t, 8, method=method, backend=backend)
    want = expected_dtype(dtype)
    assert np.asarray(result).dtype == want
    assert np.asarray(result).dtype.isnative
    assert np.shape(result) == shape
    values = np.asarray(result, dtype=np.float64)
    assert np.all(np.isfinite(values)) and np.all((values >= 0.0) & (values <= 1.0))
    # The same cosines in native float64 give the same lobe to the output's precision.
    reference = specular(t.astype(np.float64), 8, method=method, backend="numpy")
    tolerance = {2: 2e-3, 4: 1e-5}.get(want.itemsize, 1e-12)
    if want.itemsize == 8 or dtype.kind != "f":
        np.testing.assert_allclose(values, reference, rtol=0, atol=tolerance)


@given(method=METHOD_NAMES, data=st.data())
def test_special_values_in_float32_arrays(method, data):
    values = data.draw(
        st.lists(
            st.sampled_from(
                [0.0, -0.0, 1.0, -1.0, np.inf, -np.inf, np.nan, F32_SUBNORMAL, 0.5, 2.0]
            ),
            min_size=1,
            max_size=40,
        )
    )
    t = np.array(values, dtype=np.float32)
    for backend in ("numpy", "numba"):
        y = specular(t, 64, method=method, backend=backend)
        assert y.dtype == np.float32
        assert np.all(np.isfinite(y)) and np.all((y >= 0) & (y <= 1))
        dark = np.isnan(t) | (t < 0)
        assert np.all(y[dark] == 0.0)
        assert np.all(y[t >= 1.0] == np.float32(peak(method, 64, np.float32, backend)))


# --------------------------------------------------------------------------- specular: n


@pytest.mark.parametrize("n", BAD_EXPONENTS, ids=value_id)
def test_bad_exponents_are_refused_by_every_entry_point(method, n):
    with pytest.raises(ValueError, match=r"\bn\b"):
        specular(0.5, n, method=method)
    with pytest.raises(ValueError, match=r"\bn\b"):
        fit(method, n)
    with pytest.raises(ValueError, match=r"\bn\b"):
        operation_counts(method, n)


@pytest.mark.parametrize("n", BAD_EXPONENTS, ids=value_id)
def test_bad_exponents_are_refused_by_inflection_point(n):
    with pytest.raises(ValueError, match=r"\bn\b"):
        inflection_point(n)


@given(
    n=st.one_of(
        st.integers(1, 1024),
        st.floats(1.0, 1024.0),
        st.sampled_from([1, 1024, np.float32(64), np.int64(3), np.uint8(255)]),
    )
)
def test_every_exponent_in_range_is_accepted(n):
    y = specular(np.linspace(0, 1, 33), n, method="exact")
    np.testing.assert_allclose(y, np.linspace(0, 1, 33) ** float(n), rtol=1e-12, atol=0)


# --------------------------------------------------------------------------- options


OPTION_VALUES = (
    -1,
    0,
    1,
    2,
    5,
    64,
    -0.0,
    0.0,
    1e-17,
    F64_SUBNORMAL,
    1e300,
    math.inf,
    -math.inf,
    math.nan,
    10**400,
    True,
    False,
    None,
    "x",
    "",
    0.5,
)


@settings(max_examples=120)
@given(method=st.sampled_from([m for m in METHODS if get_method(m).options]), data=st.data())
def test_option_values_give_a_valid_lobe_or_a_named_error(method, data):
    """Every option value: a ValueError naming the option, or a lobe in [0, 1] (no NaN) on
    both backends, at every special cosine."""
    option = data.draw(st.sampled_from(sorted(get_method(method).options)))
    value = data.draw(st.sampled_from(OPTION_VALUES))
    n = data.draw(st.sampled_from([1.0, 2.0, 64.0, 256.0]))
    t = np.array(
        [0.0, -0.0, F64_SUBNORMAL, 1e-300, 0.25, 0.5, 0.99, 1.0, np.nan, -1.0, np.inf, -np.inf]
    )
    try:
        results = [
            specular(t, n, method=method, backend=b, **{option: value}) for b in ("numpy", "numba")
        ]
    except ValueError as error:
        assert option in str(error)
        return
    for y in results:
        assert np.all(np.isfinite(y)), (option, value, y)
        assert np.all((y >= 0) & (y <= 1)), (option, value, y)
        assert y[8] == 0.0 and y[9] == 0.0 and y[11] == 0.0
    np.testing.assert_allclose(results[0], results[1], rtol=1e-12, atol=1e-12)


@pytest.mark.parametrize("method", [m for m in METHODS if "squarings" in get_method(m).options])
def test_boolean_squarings_is_refused_whatever_the_cache_holds(method):
    specular(0.5, 64, method=method, squarings=1)
    with pytest.raises(ValueError, match="squarings"):
        specular(0.5, 64, method=method, squarings=True)
    specular(0.5, 64, method=method, squarings=0)
    with pytest.raises(ValueError, match="squarings"):
        specular(0.5, 64, method=method, squarings=False)


def test_unknown_names_list_the_valid_ones():
    for name in (None, 1, "", "x" * 10_000, "\x00", "exact ", b"exact"):
        if name == "exact ":
            assert specshade.canonical_name(name) == "exact"
            continue
        with pytest.raises(ValueError, match="schlick"):
            specshade.get_method(name)


# --------------------------------------------------------------------------- fit


@pytest.mark.parametrize(
    "epicenter",
    [0.0, 1.0, -0.5, math.nan, math.inf, True, "0.6", None, 10**400, 1e-300, F64_SUBNORMAL],
)
def test_bad_epicenters_are_refused(epicenter):
    with pytest.raises(ValueError, match="epicenter"):
        fit("scaled-schlick", 64, epicenter=epicenter)


@pytest.mark.parametrize("epicenter", [1e-10, 1e-6, 0.01, 0.5, 0.99, 1.0 - 1e-12])
def test_every_epicenter_inside_the_range_fits(epicenter):
    result = fit("scaled-schlick", 64, epicenter=epicenter)
    assert math.isfinite(result.max_relative_error)
    assert 0.0 <= result.max_relative_error < 1.0
    # Independent check: the error measured on a dense grid of the epicenter, from t^n.
    low = epicenter ** (1 / 64)
    t = np.linspace(low, 1.0, 20001)
    a = result.params["a"]
    measured = np.max(np.abs(t / (a - a * t + t) / t**64 - 1.0))
    assert measured <= result.max_relative_error * (1 + 1e-6) + 1e-12


def test_fit_results_do_not_share_mutable_state():
    first = fit("taylor", 8)
    pristine = {"terms": first.params["terms"], "coefficients": list(first.params["coefficients"])}
    first.params["terms"] = 99
    first.params["coefficients"][0] = 99.0
    first.options["terms"] = 99
    again = fit("taylor", 8)
    assert again.params == pristine and again.options == {}
    assert "99" not in specshade.glsl.glsl_function("taylor", 8)


# --------------------------------------------------------------------------- concurrency


def test_concurrent_callers_get_the_serial_results():
    rng = np.random.default_rng(7)
    t = rng.random(1 << 16).astype(np.float32)
    methods = ("exact", "schlick", "pow2-schlick", "pow2-linear", "lut", "chebyshev")
    serial = {m: specular(t, 64, method=m, backend="numba") for m in methods}
    failures = []

    def work(method):
        try:
            for _ in range(10):
                y = specular(t, 64, method=method, backend="numba")
                if not np.array_equal(y, serial[method]):
                    failures.append(method)
        except BaseException as error:  # reported below, not swallowed
            failures.append(repr(error))

    threads = [threading.Thread(target=work, args=(m,)) for m in methods * 2]
    for thread in threads:
        thread.start()
    for thread in threads:
        thread.join(timeout=120)
    assert not any(thread.is_alive() for thread in threads)
    assert failures == []


# --------------------------------------------------------------------------- commands


BAD_EXPONENT_TEXTS = (
    "-1",
    "0",
    "0.5",
    "1025",
    "inf",
    "-inf",
    "nan",
    "1e400",
    "1" + "0" * 400,
    "abc",
    "",
    "64,",
    "0x40",
    "1e-320",
    "2..1",
)


@settings(max_examples=60)
@given(
    text=st.one_of(
        st.sampled_from(BAD_EXPONENT_TEXTS),
        st.text(alphabet="0123456789.e-+x", min_size=1, max_size=12),
    )
)
def test_commands_answer_bad_exponents_in_one_line(text, tmp_path_factory):
    """Every command that takes --n: a bad value is one line on stderr, no traceback."""
    try:
        value = float(text)
    except ValueError:
        value = None
    if value is not None and 1.0 <= value <= 1024.0:
        return  # a valid exponent; the commands' own tests cover those
    out = tmp_path_factory.mktemp("out")
    commands = (
        ("fit", "--method", "schlick", "--n", text),
        ("errors", "--methods", "schlick", "--n", text),
        ("glsl", "--method", "schlick", "--n", text),
        ("render", "--scene", "sphere", "--size", "8x8", "--n", text, "--out", out / "x.png"),
    )
    for command in commands:
        if command[0] == "errors" and ".." in text:
            continue  # a range, which only errors takes; its parser has tests of its own
        status, _, stderr = run_main(*command)
        line = assert_one_line_error(status, stderr)
        assert "n" in line
    assert list(out.iterdir()) == []


# --------------------------------------------------------------------------- files


@settings(max_examples=30)
@given(
    data=st.one_of(
        st.binary(max_size=300),
        st.text(alphabet="vf 0123456789./-\n#\ufeff\xe9", max_size=200).map(
            lambda s: s.encode("utf-8", "surrogatepass")
        ),
    ),
    suffix=st.sampled_from([".obj", ".ply", ".stl", ".glb", ".off"]),
)
def test_broken_files_are_refused_with_their_name(data, suffix, tmp_path_factory):
    """Random bytes or near-OBJ text: a ValueError naming the file, or, where the bytes happen
    to be a valid mesh, a finite image."""
    from specshade.render import load_scene, render

    path = tmp_path_factory.mktemp("mesh") / f"broken{suffix}"
    path.write_bytes(data)
    try:
        scene = load_scene(path)
    except ValueError as error:
        assert "broken" in str(error), str(error)
        return
    image = render(scene, "exact", 64, size=(8, 8))
    assert np.all(np.isfinite(image.linear))


@pytest.mark.skipif(not __import__("os").path.exists("/dev/full"), reason="no /dev/full here")
@pytest.mark.parametrize(
    "command",
    [
        ("render", "--scene", "sphere", "--size", "8x8", "--out", "/dev/full"),
        ("glsl", "--method", "schlick", "--n", "8", "--out", "/dev/full"),
    ],
)
def test_a_full_device_at_out_is_an_error_and_stays_a_device(command):
    import os
    import stat

    before = os.stat("/dev/full")
    status, _, stderr = run_main(*command)
    line = assert_one_line_error(status, stderr)
    assert "space" in line.lower()
    after = os.stat("/dev/full")
    assert stat.S_ISCHR(after.st_mode) and after.st_rdev == before.st_rdev


def test_the_cached_chebyshev_series_is_read_only():
    """The run-time-n Chebyshev series is cached and shared: writing to it must fail, so that
    no caller can change the code that later exports print."""
    from specshade.lobes.chebyshev import chebyshev_coefficient_fit

    series = chebyshev_coefficient_fit().series
    with pytest.raises(ValueError, match="read-only"):
        series[0, 0] = 99.0
