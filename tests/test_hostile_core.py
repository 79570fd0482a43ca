r"""Hostile input to the core (options, exponents, cosines, caches, epicenters) gets a clear
answer: a ``ValueError`` naming the argument and its range, or a finite lobe in [0, 1].

* Every option of every method, swept over extreme values (tiny, huge, subnormal, ±0, ±inf,
  NaN, booleans, strings, bytes, huge integers), is refused with a message that names the
  option and its range, or gives a lobe that is finite and in [0, 1] for every special
  cosine, on the numpy and numba backends in float32 and float64, and in the exported GLSL
  run by the driver.
* Integers too large for a float (``10**400``) are out of range, never an
  ``OverflowError``; on the command line, one line on stderr.
* Cached results are immutable or the caller's own copy, and the cache tells ``True`` from
  ``1``.
* The GLSL of every method compiles as GLSL ES 1.00 (``glslangValidator``, where installed).
"""

from __future__ import annotations

import datetime
import decimal
import fractions
import os
import re
import shutil
import subprocess
from types import MappingProxyType

import numpy as np
import pytest

import specshade
from conftest import RUNTIME_N_METHODS
from specshade import fit, get_method, method_names, specular
from specshade._validation import EPICENTER_MIN
from specshade.cli import main
from specshade.codegen import trace_runtime
from specshade.forms.primitives import PARAMETER_MAX, PARAMETER_MIN
from specshade.glsl import export_lobe, glsl_function
from specshade.lobes import _prepare_cached, prepare

HUGE = 10**400
HUGER = 10**5000  # past Python's 4300-digit limit on int <-> str
# Values no option range is written for: every one must be refused or give a valid lobe.
EXTREME_VALUES = (
    0.0,
    -0.0,
    5e-324,
    1e-300,
    1e-17,
    1e-7,
    -1.0,
    1e31,
    1e300,
    3.4e38,
    np.inf,
    -np.inf,
    np.nan,
    True,
    False,
    np.True_,
    np.float32(1e-30),
    np.int64(2**62),
    HUGE,
    -HUGE,
    "0.5",
    "abc",
    b"1",
    None,
)
# Cosines that every accepted option must survive: ±0, subnormals (float64's and float32's),
# the middle, the peak, NaN and both infinities.
SPECIAL_COSINES = (0.0, -0.0, 5e-324, 1e-45, 1e-40, 0.5, 1.0, np.nan, np.inf, -np.inf)
UNLIT = (np.nan, -np.inf)  # documented to give exactly 0
EXPONENTS = (1.0, 64.0, 1024.0)
RANGE_WORDS = re.compile(r"[\[(].*[\])]|one of")
# An option that is only accepted together with another.
COMPANIONS = {("pow2-schlick", "k"): {"squarings": 2}, ("pow2-linear", "k"): {"squarings": 2}}


def _sweep_cases():
    for method in method_names():
        for option in get_method(method).options:
            for value in EXTREME_VALUES:
                yield method, option, value


def _case_id(case):
    method, option, value = case
    text = repr(value)
    return f"{method}-{option}-{text if len(text) < 20 else text[:8] + '...'}"


def _assert_valid_lobe(y, t, label):
    y = np.asarray(y, dtype=np.float64)
    bad = ~(np.isfinite(y) & (y >= 0.0) & (y <= 1.0))
    assert not bad.any(), f"{label}: t = {t[bad]} gives {y[bad]}"
    unlit = np.isnan(t) | (t < 0)
    assert np.all(y[unlit] == 0.0), f"{label}: negative or NaN t must give 0, got {y[unlit]}"


def _gl_available() -> bool:
    from specshade.gl import gl_available

    available, reason = gl_available()
    if not available and os.environ.get("CI"):
        pytest.fail(f"OpenGL must run in CI: {reason}")
    return available


_SWEEP = list(_sweep_cases())


@pytest.mark.parametrize("case", _SWEEP, ids=[_case_id(c) for c in _SWEEP])
def test_extreme_option_values_are_refused_or_give_a_valid_lobe(case):
    method, option, value = case
    options = {**COMPANIONS.get((method, option), {}), option: value}
    high = get_method(method).n_range[1]
    exponents = [n for n in EXPONENTS if n <= high] + ([high] if high not in EXPONENTS else [])
    try:
        prepare(method, exponents[0], **options)
    except ValueError as error:
        message = str(error)
        assert option in message, message
        assert RANGE_WORDS.search(message), f"no range in: {message}"
        return
    for n in exponents:
        for dtype in (np.float32, np.float64):
            t = np.array(SPECIAL_COSINES, dtype=dtype)
            for backend in ("numpy", "numba"):
                y = specular(t, n, method, backend=backend, **options)
                assert y.dtype == dtype
                _assert_valid_lobe(y, t, f"{method} n={n} {options} {backend} {dtype.__name__}")


GLSL_CASES = [
    (method, option, value)
    for method, option, value in _SWEEP
    if not isinstance(value, (str, bytes)) and value is not None
]


def _glsl_options(case):
    method, option, value = case
    return {**COMPANIONS.get((method, option), {}), option: value}


def _refusal(case):
    """The library's own refusal of a case at n = 64 (``prepare``'s message), or None."""
    try:
        prepare(case[0], 64.0, **_glsl_options(case))
    except ValueError as error:
        return str(error)
    return None


# Decided at collection by the library's own validation: the accepted cases are run by the
# driver, the refused ones must be refused by the exporter too, with prepare's message.
_GLSL_REFUSALS = [(case, _refusal(case)) for case in GLSL_CASES]
GLSL_ACCEPTED = [case for case, refusal in _GLSL_REFUSALS if refusal is None]
GLSL_REFUSED = [(case, refusal) for case, refusal in _GLSL_REFUSALS if refusal is not None]


@pytest.mark.parametrize("case", GLSL_ACCEPTED, ids=[_case_id(c) for c in GLSL_ACCEPTED])
def test_accepted_extreme_option_values_give_a_valid_lobe_in_glsl(case):
    method = case[0]
    options = _glsl_options(case)
    if not _gl_available():
        pytest.skip("no OpenGL here")
    from specshade.gl import evaluate_lobe

    t = np.array(SPECIAL_COSINES, dtype=np.float32)
    high = get_method(method).n_range[1]
    for n in (1.0, 64.0, high):
        y = evaluate_lobe(export_lobe(method, n, **options), t)
        _assert_valid_lobe(y, t, f"GLSL {method} n={n} {options}")


@pytest.mark.parametrize("case, message", GLSL_REFUSED, ids=[_case_id(c) for c, _ in GLSL_REFUSED])
def test_refused_extreme_option_values_are_refused_by_the_glsl_exporter(case, message):
    method, option, _ = case
    assert option in message, message
    assert RANGE_WORDS.search(message), f"no range in: {message}"
    with pytest.raises(ValueError) as refusal:
        export_lobe(method, 64.0, **_glsl_options(case))
    assert str(refusal.value) == message


class TestParameterRange:
    """``a`` and ``k`` of the Schlick and pow2 forms: the range that keeps float32 finite."""

    def test_the_reported_instance(self):
        # k = 1e-17 made float32's k - 1 exactly -1: 0/0 at t = 0.
        with pytest.raises(ValueError, match=r"option k = 1e-17 .*\[1e-06, 1e\+30\]"):
            specular([0.0, 0.5], 64, squarings=2, k=1e-17)

    @pytest.mark.parametrize(
        "method, name",
        [
            ("scaled-schlick", "a"),
            ("pow2-schlick", "k"),
            ("pow2-linear", "k"),
        ],
    )
    @pytest.mark.parametrize("value", [PARAMETER_MIN, 1.0, PARAMETER_MAX])
    def test_the_bounds_give_finite_lobes(self, method, name, value):
        options = {name: value} if method == "scaled-schlick" else {name: value, "squarings": 3}
        t = np.array(SPECIAL_COSINES, dtype=np.float32)
        for backend in ("numpy", "numba"):
            for dtype in (np.float32, np.float64):
                y = specular(t.astype(dtype), 64, method, backend=backend, **options)
                _assert_valid_lobe(y, t, f"{method} {name}={value} {backend}")
                assert y[6] == 1.0  # the peak, t = 1

    @pytest.mark.parametrize(
        "method, name",
        [
            ("scaled-schlick", "a"),
            ("pow2-schlick", "k"),
            ("pow2-linear", "k"),
        ],
    )
    @pytest.mark.parametrize("value", [PARAMETER_MIN / 2, PARAMETER_MAX * 2, 1e-17, 3.5e38])
    def test_outside_the_bounds_is_refused(self, method, name, value):
        options = {name: value} if method == "scaled-schlick" else {name: value, "squarings": 3}
        with pytest.raises(ValueError, match=rf"option {name} = .*\[1e-06, 1e\+30\]"):
            specular(0.5, 64, method, **options)

    def test_mediump_glsl_refuses_what_fp16_cannot_hold(self):
        # fp16 rounds k - 1 to -1 below k = 2^-12: the denominator would vanish at t = 0.
        with pytest.raises(ValueError, match=r"mediump"):
            glsl_function("pow2-schlick", 64, squarings=2, k=1e-4, precision="mediump")
        assert "spec_lobe" in glsl_function("pow2-schlick", 64, squarings=2, k=1e-4)


class TestHugeIntegers:
    """Integers beyond a float: out of range, never OverflowError."""

    @pytest.mark.parametrize(
        "n", [HUGE, -HUGE, HUGER, 2**1024], ids=["10**400", "-10**400", "10**5000", "2**1024"]
    )
    def test_exponent(self, n):
        for call in (
            lambda: specular(0.5, n),
            lambda: prepare("exact", n),
            lambda: fit("schlick", n),
            lambda: glsl_function("schlick", n),
            lambda: specshade.operation_counts("schlick", n),
        ):
            with pytest.raises(
                ValueError, match=r"n = .*integer of about \d+ digits.*\[1, 1024\]"
            ):
                call()

    @pytest.mark.parametrize(
        "method, option",
        [
            ("taylor", "terms"),
            ("chebyshev", "degree"),
            ("chebyshev", "cutoff"),
            ("lyon", "squarings"),
            ("power-angle", "squarings"),
            ("lut", "samples"),
            ("scaled-schlick", "a"),
            ("scaled-schlick", "epicenter"),
            ("pow2-schlick", "squarings"),
            ("pow2-schlick", "target_error"),
            ("pow2-schlick", "max_squarings"),
            ("pow2-linear", "epicenter"),
        ],
    )
    @pytest.mark.parametrize(
        "value", [HUGE, -HUGE, HUGER], ids=["10**400", "-10**400", "10**5000"]
    )
    def test_options(self, method, option, value):
        with pytest.raises(ValueError, match=rf"{option} = .*integer of about \d+ digits"):
            specular(0.5, 8, method, **{option: value})

    def test_epicenter_of_fit(self):
        with pytest.raises(ValueError, match=r"epicenter = .*integer of about 401 digits"):
            fit("scaled-schlick", 8, HUGE)


def _one_line_error(capsys, argv) -> str:
    status = main(argv)
    captured = capsys.readouterr()
    lines = captured.err.strip().splitlines()
    assert status != 0, captured.out
    assert len(lines) == 1 and lines[0].startswith("specshade: error:"), captured.err
    return lines[0]


class TestCommandLineNumbers:
    """Every command that takes --n, --epicenter or an option value: one line for any number."""

    TEXTS = ("1e400", str(HUGE), "-" + str(HUGE), "1" + "0" * 5000, "nan", "-inf")

    @pytest.mark.parametrize("text", TEXTS)
    @pytest.mark.parametrize(
        "command",
        [
            ["fit", "--method", "schlick", "--n"],
            ["errors", "--methods", "schlick", "--n"],
            ["render", "--scene", "sphere", "--out", "{tmp}/x.png", "--n"],
            ["compare", "--scene", "sphere", "--methods", "schlick", "--out", "{tmp}/c", "--n"],
            ["glsl", "--method", "schlick", "--n"],
        ],
    )
    def test_n(self, capsys, tmp_path, command, text):
        argv = [part.format(tmp=tmp_path) for part in command] + [text]
        line = _one_line_error(capsys, argv)
        assert "n = " in line and "[1, 1024]" in line
        assert not any(tmp_path.iterdir())

    @pytest.mark.parametrize("text", [str(HUGE), "1" + "0" * 5000])
    def test_n_in_a_range(self, capsys, text):
        line = _one_line_error(capsys, ["errors", "--methods", "schlick", "--n", f"1..{text}"])
        assert "[1, 1024]" in line

    @pytest.mark.parametrize("text", ["1e400", str(HUGE), "1e-300", "0", "1"])
    @pytest.mark.parametrize(
        "command",
        [
            ["fit", "--method", "scaled-schlick", "--n", "8"],
            ["errors", "--methods", "scaled-schlick", "--n", "8"],
        ],
    )
    def test_epicenter(self, capsys, command, text):
        line = _one_line_error(capsys, command + ["--epicenter", text])
        assert "epicenter = " in line and "[1e-10, 1)" in line

    @pytest.mark.parametrize("option", ["squarings", "k", "target_error", "max_squarings"])
    @pytest.mark.parametrize("text", [str(HUGE), "1" + "0" * 5000, "1e400"])
    def test_option_values(self, capsys, option, text):
        argv = ["fit", "--method", "pow2-schlick", "--n", "8", "--option", f"{option}={text}"]
        if option == "k":
            argv += ["--option", "squarings=2"]
        line = _one_line_error(capsys, argv)
        assert f"option {option} = " in line


class TestCachedResultsAreNotShared:
    def test_fit_params_are_the_callers_own(self):
        result = fit("taylor", 8)
        expected = list(result.params["coefficients"])
        code_before = glsl_function("taylor", 8)
        result.params["coefficients"][1] = 1e6
        result.params["terms"] = 99
        result.params["new"] = "x"
        again = fit("taylor", 8)
        assert again.params["coefficients"] == expected
        assert again.params["terms"] == 3 and "new" not in again.params
        assert glsl_function("taylor", 8) == code_before
        np.testing.assert_array_equal(
            specular(np.linspace(0, 1, 11), 8, "taylor"),
            specular(np.linspace(0, 1, 11), 8, "taylor", terms=3),
        )

    @pytest.mark.parametrize(
        "method, options",
        [
            ("taylor", {}),
            ("chebyshev", {}),
            ("lut", {}),
            ("pow2-schlick", {}),
            ("scaled-schlick", {}),
            ("kuijk-blake", {}),
        ],
    )
    def test_prepared_methods_are_immutable(self, method, options):
        prepared = prepare(method, 8, **options)
        assert isinstance(prepared.params, MappingProxyType)
        with pytest.raises(TypeError):
            prepared.params["x"] = 1
        for value in prepared.params.values():
            assert not isinstance(value, (list, dict))
        for value in prepared.args:
            assert not isinstance(value, (list, dict))
            if isinstance(value, np.ndarray):
                assert not value.flags.writeable
                with pytest.raises(ValueError):
                    value[0] = 2.0

    def test_fit_params_stay_plain_dictionaries(self):
        result = fit("chebyshev", 8)
        assert type(result.params) is dict and type(result.params["interval"]) is list
        assert result.to_dict()["params"] == result.params

    def test_shipped_tables_are_the_callers_own(self):
        from specshade.fitting.tables import fitted, load_tables

        before = fitted("scaled-schlick", 64, None)
        tables = load_tables()
        tables["scaled-schlick"]["parameter"][63] = -1.0
        tables["n"].clear()
        assert fitted("scaled-schlick", 64, None) == before
        assert load_tables()["n"] == list(range(1, 257))

    @pytest.mark.parametrize(
        "method, option, valid, boolean",
        [
            ("pow2-schlick", "squarings", 1, True),
            ("pow2-schlick", "squarings", 0, False),
            ("pow2-linear", "squarings", 1, True),
            ("pow2-schlick", "max_squarings", 1, True),
            ("chebyshev", "degree", 1, True),
            ("lyon", "squarings", 1, True),
            ("lyon", "squarings", 0, False),
            ("power-angle", "squarings", 1, True),
        ],
    )
    @pytest.mark.parametrize("valid_first", [False, True])
    def test_the_cache_tells_booleans_from_integers(
        self, method, option, valid, boolean, valid_first
    ):
        _prepare_cached.cache_clear()
        if valid_first:
            specular(0.5, 64, method, **{option: valid})
        with pytest.raises(ValueError, match=rf"option {option} = {boolean}"):
            specular(0.5, 64, method, **{option: boolean})

    @pytest.mark.parametrize("value", [[1], (1,), {"a": 1}, np.array([2]), object()])
    def test_option_values_that_are_not_scalars_are_refused_before_the_cache(self, value):
        with pytest.raises(ValueError, match=r"option squarings = .* must be a number"):
            specular(0.5, 64, squarings=value)


class TestCosineTypes:
    @pytest.mark.parametrize("order", ["<", ">", "="])
    @pytest.mark.parametrize(
        "kind, expected",
        [("f4", np.float32), ("f8", np.float64), ("f2", np.float16), ("i4", np.float64)],
    )
    @pytest.mark.parametrize("backend", ["numpy", "numba"])
    def test_any_byte_order_keeps_the_dtype_in_native_order(self, order, kind, expected, backend):
        values = [0.0, 0.25, 0.5, 0.9, 1.0] if kind != "i4" else [0, 1, 0, 1, 1]
        t = np.array(values, dtype=order + kind)
        native = np.array(values, dtype="=" + kind)
        y = specular(t, 16, "exact", backend=backend)
        assert y.dtype == np.dtype(expected) and y.dtype.isnative
        reference = np.power(native.astype(np.float64), 16.0).astype(expected)
        np.testing.assert_allclose(y, reference, rtol=1e-6 if expected != np.float16 else 1e-3)

    @pytest.mark.parametrize("backend", ["numpy", "numba"])
    def test_big_endian_scalar_and_strided(self, backend):
        assert specular(np.array(0.5, dtype=">f4"), 2, "exact").dtype == np.float32
        t = np.linspace(0, 1, 20, dtype=">f4")[::3]
        y = specular(t, 2, "exact", backend=backend)
        assert y.dtype == np.float32
        np.testing.assert_allclose(y, np.power(t.astype(np.float64), 2), rtol=1e-6)

    @pytest.mark.parametrize(
        "t, name",
        [
            (None, "NoneType"),
            ("0.5", "str"),
            (b"1", "bytes"),
            (np.datetime64("2020-01-01"), "datetime64"),
            (np.timedelta64(1, "s"), "timedelta64"),
            (datetime.datetime(2020, 1, 1), "datetime"),
            (datetime.timedelta(1), "timedelta"),
            (object(), "object"),
            (decimal.Decimal("0.5"), "Decimal"),
            ([0.5, None], "NoneType"),
            (np.array(["0.5"]), "strings"),
            (np.array([b"1"]), "bytes"),
            (np.array(["2020"], dtype="datetime64[D]"), "datetimes"),
            (np.array([1], dtype="timedelta64[s]"), "timedeltas"),
            (np.array([0.5, object()], dtype=object), "object"),
        ],
    )
    def test_what_is_not_a_real_number_is_refused_naming_its_type(self, t, name):
        for backend in ("numpy", "numba", "auto"):
            with pytest.raises(ValueError, match=rf"t must be a real number.*{name}"):
                specular(t, 8, backend=backend)

    def test_masked_arrays_are_refused(self):
        t = np.ma.masked_array([0.5, 0.2], mask=[False, True])
        with pytest.raises(ValueError, match=r"masked array"):
            specular(t, 8)

    @pytest.mark.parametrize(
        "t, expected",
        [
            (True, 1.0),
            (False, 0.0),
            (1, 1.0),
            (np.array([0, 1], dtype=np.uint8), [0.0, 1.0]),
            (fractions.Fraction(1, 2), 0.5**8),
            ([0.5, 1], [0.5**8, 1.0]),
            (np.array([0.5, 1], dtype=object), [0.5**8, 1.0]),
            (HUGE, 1.0),
            (-HUGE, 0.0),
        ],
    )
    def test_booleans_integers_and_other_reals_are_accepted(self, t, expected):
        y = specular(t, 8, "exact")
        assert np.asarray(y).dtype == np.float64
        np.testing.assert_allclose(y, expected, rtol=1e-15)


FITTED = [
    ("scaled-schlick", {}),
    ("pow2-schlick", {}),
    ("pow2-schlick", {"squarings": 5}),
    ("pow2-linear", {"squarings": 2}),
]


class TestEpicenter:
    @pytest.mark.parametrize("epicenter", [EPICENTER_MIN, 1e-10, 0.01, 0.5, 0.99, 1 - 1e-12])
    @pytest.mark.parametrize("method, options", FITTED)
    @pytest.mark.parametrize("n", [1.0, 64.0, 1024.0])
    def test_every_accepted_epicenter_fits(self, method, options, epicenter, n):
        result = fit(method, n, epicenter, **options)
        assert np.isfinite(result.max_relative_error) and result.max_relative_error >= 0.0
        parameter = result.params[get_method(method).free_parameter]
        assert PARAMETER_MIN <= parameter <= PARAMETER_MAX
        assert result.epicenter == epicenter

    @pytest.mark.parametrize("epicenter", [1e-300, 1e-11, 5e-324, 0.0, -0.0, 1.0, np.nan])
    @pytest.mark.parametrize("method, options", FITTED[:2])
    def test_outside_the_range_is_refused_naming_it(self, method, options, epicenter):
        with pytest.raises(ValueError, match=r"epicenter = .* \[1e-10, 1\)"):
            fit(method, 64, epicenter, **options)
        with pytest.raises(ValueError, match=r"epicenter = .* \[1e-10, 1\)"):
            specular(0.5, 64, method, epicenter=epicenter, **options)


GLSL_ES_100_HEADER = "#version 100\nprecision highp float;\n"


@pytest.mark.skipif(shutil.which("glslangValidator") is None, reason="no glslangValidator")
@pytest.mark.parametrize("method", [m for m in method_names() if m != "lut"])  # ES 3.00
@pytest.mark.parametrize("uniform", [False, True])
def test_glsl_compiles_as_glsl_es_100(tmp_path, method, uniform):
    if uniform and method not in RUNTIME_N_METHODS:
        pytest.skip("fitted per n: no run-time-n form (test_glsl_export checks the refusal)")
    if uniform and trace_runtime(method).tables():
        pytest.skip("reads a table at run time: ES 3.00 (test_codegen_runtime checks the refusal)")
    code = glsl_function(method, None if uniform else 64, uniform=uniform)
    call = "spec_lobe(0.5, 64.0)" if uniform else "spec_lobe(0.5)"
    shader = tmp_path / "lobe.frag"
    shader.write_text(
        f"{GLSL_ES_100_HEADER}{code}\nvoid main() {{ gl_FragColor = vec4({call}); }}\n"
    )
    result = subprocess.run(["glslangValidator", str(shader)], capture_output=True, text=True)
    assert result.returncode == 0, result.stdout + result.stderr


@pytest.mark.parametrize("method", [m for m in method_names() if m != "lut"])
@pytest.mark.parametrize("uniform", [False, True])
def test_glsl_uses_no_integer_shifts(method, uniform):
    if uniform and method not in RUNTIME_N_METHODS:
        pytest.skip("fitted per n: no run-time-n form (test_glsl_export checks the refusal)")
    # GLSL ES 1.00 has no << or >>; lut's texelFetch needs ES 3.00 anyway.
    code = glsl_function(method, None if uniform else 64, uniform=uniform, one_minus_t="cross")
    body = "\n".join(line.split("//")[0] for line in code.splitlines())
    assert "<<" not in body and ">>" not in body
