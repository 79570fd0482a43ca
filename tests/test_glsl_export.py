"""The GLSL exporter without a driver: text, constants, options, fits over n and fp16."""

from __future__ import annotations

import inspect
import math
import re
from fractions import Fraction

import numpy as np
import pytest

from conftest import METHODS
from specshade.fitting import runtime as fits
from specshade.glsl import export_lobe, glsl_float, glsl_function
from specshade.glsl.half import fp16_error_table, fp16_lobe, fp16_max_relative_error
from specshade.lobes import chebyshev as chebyshev_runtime
from specshade.lobes import get_method, prepare
from specshade.lobes.taylor import taylor_coefficients

FLOAT_LITERAL = re.compile(r"(?<![\w.])(\d+\.\d*(?:e[+-]?\d+)?|\d+e[+-]?\d+)")


def literals(code: str) -> list[str]:
    body = "\n".join(line.split("//")[0] for line in code.splitlines())
    return FLOAT_LITERAL.findall(body)


@pytest.mark.parametrize("method", METHODS)
@pytest.mark.parametrize("uniform", [False, True])
def test_every_method_exports_a_self_contained_function(method, uniform):
    if uniform and get_method(method).runtime is None:  # fitted for each n
        with pytest.raises(ValueError, match="has no form with a run-time n"):
            export_lobe(method, uniform=True)
        return
    lobe = export_lobe(method, None if uniform else 64, uniform=uniform, one_minus_t="cross")
    signature = "float spec_lobe(float t, float n)" if uniform else "float spec_lobe(float t)"
    assert signature in lobe.code
    assert "spec_lobe_nh(vec3 N, vec3 H" in lobe.code and lobe.vector_function == "spec_lobe_nh"
    assert "#version" not in lobe.code
    assert lobe.code.count("{") == lobe.code.count("}")
    # Every function guards t: NaN and negatives give 0, above 1 counts as 1.
    clamps = lobe.code.count("float v1 = t > 0.0 ? t : 0.0;")
    assert clamps == lobe.code.count("return t >= 0.0 ? clamp(y, 0.0, 1.0) : 0.0;") >= 1
    for text in literals(lobe.code):
        assert math.isfinite(float(text))
    # lut's table, and with a run-time n the fitted families' tables of shipped fits.
    tabled = method == "lut" or (
        uniform and method in ("pow2-poly", "pow2-rational", "spherical-gaussian")
    )
    assert tabled == bool(lobe.textures) == bool(lobe.graph.tables())


@pytest.mark.parametrize("method", METHODS)
def test_constants_are_the_float32_values_of_the_numpy_path(method):
    # Every constant the formula receives appears as the literal of its float32 value, and
    # every literal reads back as a float32 exactly.
    prepared = prepare(method, 37.5)
    code = glsl_function(method, 37.5)
    printed = set(literals(code))
    for text in printed:
        value = float(text)
        assert float(np.float32(value)) == value or np.float32(value) == np.float32(text)
    names = list(inspect.signature(prepared.formula).parameters)[1:]
    for name, value in zip(names, prepared.args, strict=True):
        values = value if isinstance(value, tuple) else (value,)
        for item in values:
            if isinstance(item, np.ndarray) or isinstance(item, (int, np.integer)):
                continue  # tables are textures; squarings are unrolled
            if float(item) == 0.0:
                continue
            assert glsl_float(abs(item)) in printed, (name, item)  # a sign is printed apart


def test_glsl_float_round_trips_float32():
    rng = np.random.default_rng(7)
    values = np.concatenate(
        [
            rng.normal(size=2000) * 10.0 ** rng.integers(-30, 30, 2000),
            [1.0, 0.1, 1 / 3, 2.0**-126, 3.4e38],
        ]
    )
    for value in values:
        text = glsl_float(value)
        assert np.float32(float(text)) == np.float32(value)
        assert "." in text or "e" in text
    for bad in (np.inf, -np.inf, np.nan, 1e39):
        with pytest.raises(ValueError):
            glsl_float(bad)


SQUARING = re.compile(r"float \w+ = (\w+) \* \1;")


def test_squarings_are_unrolled():
    assert len(SQUARING.findall(glsl_function("pow2-schlick", 200, squarings=5))) == 5
    assert len(SQUARING.findall(glsl_function("lyon", 64, squarings=3))) == 3


def test_exact_never_takes_pow_of_zero():
    assert "x > 0.0 ? pow(x, 8.0) : 0.0" in glsl_function("exact", 8)
    assert "x > 0.0 ? pow(x, exponent) : 0.0" in glsl_function("exact", uniform=True)


def test_arccos_choice():
    assert "acos(x)" in glsl_function("taylor", 16, arccos="builtin")
    polynomial = glsl_function("taylor", 16)
    assert "acos" not in polynomial.split("//")[0] and "sqrt(" in polynomial


def test_lut_storage():
    lobe = export_lobe("lut", 12.5, samples=512)
    (texture,) = lobe.textures.values()
    assert texture.dtype == np.float32 and texture.shape == (1, 512)
    np.testing.assert_array_equal(texture[0], prepare("lut", 12.5, samples=512).args[0])
    assert "uniform sampler2D spec_lobe_table;" in lobe.code
    wide = export_lobe("lut", 3, samples=10000)
    (texture,) = wide.textures.values()
    assert texture.shape == (3, 4096) and "% 4096" in wide.code
    baked = export_lobe("lut", 3, samples=16, lut_storage="array")
    assert not baked.textures and "const float spec_lobe_table[16]" in baked.code
    table = export_lobe("lut", uniform=True)
    (texture,) = table.textures.values()
    assert texture.shape == (64, 4096)


def test_name_prefixes_everything():
    lobe = export_lobe("lut", 8, name="brass_lobe", one_minus_t="cross")
    assert "float brass_lobe(float t)" in lobe.code and "brass_lobe_nh(" in lobe.code
    assert set(lobe.textures) == {"brass_lobe_table"}


def test_precision_qualifiers():
    code = glsl_function("pow2-schlick", 64, precision="mediump", one_minus_t="cross")
    assert "mediump float spec_lobe(mediump float t)" in code
    assert "mediump vec3 n_cross_h" in code
    body = [line for line in code.splitlines() if line.startswith("    float ")]
    assert not body  # every local carries the qualifier
    assert "highp float spec_lobe" in glsl_function("schlick", 4, precision="highp")


BAD_CALLS = [
    (("nope", 8), {}, "unknown method"),
    (("exact", 0.5), {}, "outside"),
    (("exact", float("nan")), {}, "outside"),
    (("exact", 2000), {}, "outside"),
    (("lut", 300), {}, "outside"),
    (("exact", True), {}, "not a real number"),
    (("exact", None), {}, "n is required"),
    (("schlick", 8), {"terms": 3}, "does not accept"),
    (("taylor", 8), {"terms": 99}, "outside"),
    (("exact", 8), {"precision": "lowp"}, "precision"),
    (("exact", 8), {"one_minus_t": "sideways"}, "one_minus_t"),
    (("taylor", 8), {"arccos": "fast"}, "arccos"),
    (("lut", 8), {"lut_storage": "disk"}, "lut_storage"),
    (("lut", 8), {"samples": 8192, "lut_storage": "array"}, "at most"),
    (("exact", 8), {"name": "gl_lobe"}, "identifier"),
    (("exact", 8), {"name": "2lobe"}, "identifier"),
    (("exact", 8), {"uniform": True}, "n=None"),
    (("pow2-schlick", None), {"uniform": True, "k": 3.0, "squarings": 2}, "depends on n"),
    (("scaled-schlick", None), {"uniform": True, "a": 3.0}, "depends on n"),
    (("pow2-linear", None), {"uniform": True, "squarings": 7}, "[0, 5]"),
    (("pow2-schlick", None), {"uniform": True, "epicenter": 0.5}, "epicenter"),
    (("lut", None), {"uniform": True, "lut_storage": "array"}, "at most 4096"),
    (("exact", 8), {"version": "310"}, "valid versions"),
    (("taylor", 1024), {"precision": "mediump"}, "fp16"),
    (("taylor", None), {"uniform": True, "precision": "mediump"}, "fp16"),
]


@pytest.mark.parametrize("args, kwargs, message", BAD_CALLS)
def test_bad_arguments_raise_value_error(args, kwargs, message):
    with pytest.raises(ValueError, match=re.escape(message)):
        export_lobe(*args, **kwargs)


# ---------------------------------------------------------------------------------------------
# Functions of n for the run-time variant.


@pytest.mark.parametrize(
    "method, squarings",
    [("scaled-schlick", None)]
    + [(m, j) for m in ("pow2-schlick", "pow2-linear") for j in range(6)],
)
def test_parameter_fits_reproduce_the_tables(method, squarings):
    from specshade.fitting.tables import fitted

    fit = fits.parameter_fit(method, squarings)
    assert len(fit.coefficients) == fits.PARAMETER_FIT_DEGREE + 1
    n = np.arange(1.0, 257.0)
    table = np.array([fitted(method, v, squarings)[0] for v in n])
    assert np.max(np.abs(fit.parameter(n) / table - 1.0)) <= 1e-6
    assert fit.max_parameter_error <= 1e-6 and fit.max_extrapolated_parameter_error <= 1e-6
    # The fitted parameter costs the lobe nothing visible: under 1e-6 above the minimax.
    assert fit.max_lobe_error_increase <= 1e-6


def test_fitted_parameter_errors_are_printed():
    code = glsl_function("pow2-schlick", uniform=True, squarings=4)
    fit = fits.parameter_fit("pow2-schlick", 4)
    assert f"{fit.max_parameter_error:.2g} on n = 1..256" in code
    assert f"{100 * fit.max_lobe_error:.3f} %" in code
    assert "j = 4 squarings for every n" in code


@pytest.mark.parametrize("terms", [2, 3, 6, 12])
def test_taylor_polynomials_are_the_recurrence_in_n(terms):
    from specshade.lobes.taylor import taylor_polynomials

    polynomials = taylor_polynomials(terms)
    # Exactly: cos^1 has g_m = (-1)^m / (2m)!, and cos^2 = (1 + cos 2 theta) / 2.
    for m, polynomial in enumerate(polynomials):
        at_one = sum(polynomial)
        at_two = sum(c * 2**i for i, c in enumerate(polynomial))
        assert at_one == Fraction((-1) ** m, math.factorial(2 * m))
        assert at_two == (1 if m == 0 else Fraction((-1) ** m * 4**m, 2 * math.factorial(2 * m)))
    for n in (7.0, 37.5, 1000.0):
        expected = taylor_coefficients(n, terms)
        exact_n = Fraction(n)
        for g, polynomial in zip(expected, polynomials, strict=True):
            value = float(sum(c * exact_n**i for i, c in enumerate(polynomial)))
            # The library's float64 recurrence rounds (and cancels at small n, where the
            # exact identities above are the check); the polynomials are exact.
            assert value == pytest.approx(g, rel=1e-12, abs=1e-300)


def test_chebyshev_coefficient_fit_stays_within_its_target():
    from specshade.lobes.chebyshev import chebyshev_power_coefficients

    fit = chebyshev_runtime.chebyshev_coefficient_fit()
    assert fit.max_lobe_deviation <= chebyshev_runtime.CHEBYSHEV_TARGET
    x = np.linspace(-1.0, 1.0, 501)
    for n in (1.0, 2.5, 17.0, 300.0, 1024.0):  # not the fit's check points
        truth = np.polynomial.polynomial.polyval(x, chebyshev_power_coefficients(n, 6, 1e-3)[3])
        fitted = np.polynomial.polynomial.polyval(x, fit.power_coefficients(n))
        assert np.max(np.abs(fitted - truth)) <= 2 * chebyshev_runtime.CHEBYSHEV_TARGET


# ---------------------------------------------------------------------------------------------
# fp16.


def _documented_table() -> list[list[str]]:
    from specshade.glsl import half

    rows = []
    for line in half.__doc__.splitlines():
        parts = line.split()
        if len(parts) == 7 and parts[0] in METHODS:
            rows.append(parts)
    return rows


def test_documented_fp16_table_is_what_the_emulation_measures():
    documented = _documented_table()
    vectors = fp16_error_table(inputs="vectors")
    cosines = fp16_error_table(inputs="cosine")
    assert len(documented) == len(vectors) == len(cosines)
    for row, v, c in zip(documented, vectors, cosines, strict=True):
        assert row[0] == v["method"] and float(row[1]) == v["n"]
        measured = (
            v["float64"],
            v["fp16_direct"],
            v["fp16_cross"],
            c["fp16_direct"],
            c["fp16_cross"],
        )
        for text, value in zip(row[2:], measured, strict=True):
            assert float(text) == pytest.approx(value, rel=0.06, abs=1e-9), (row, measured)


def test_fp16_cross_form_removes_the_cancellation():
    for method in ("pow2-schlick", "pow2-linear", "scaled-schlick"):
        direct = fp16_max_relative_error(method, 256)
        cross = fp16_max_relative_error(method, 256, one_minus_t="cross")
        assert cross < direct / 5, (method, direct, cross)


def test_fp16_lobe_guards_like_the_shader():
    theta = np.array([0.0, 0.1, 1.0, math.pi / 2, 2.0, np.nan])
    y = fp16_lobe("pow2-schlick", 64, theta, inputs="cosine")
    assert y.dtype == np.float16
    assert y[0] == 1.0 and y[-1] == 0.0 and y[-2] == 0.0
    assert np.all(np.isfinite(y))
