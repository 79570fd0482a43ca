"""The fitted families with a run-time exponent: the shipped fits read as a table at ``n``.

tests/test_codegen_runtime.py holds every run-time form to its numpy replay and compiles it
in every language; here the families' own promises: at an integer ``n`` the lobe is the
fixed-``n`` one, and between integers it keeps the error its comment states.
"""

from __future__ import annotations

import numpy as np
import pytest

import specshade
from specshade import lobes, shader_source
from specshade.codegen import trace_runtime
from specshade.codegen.evaluate import evaluate
from specshade.fitting.families import FAMILIES, measurement_grid
from specshade.fitting.family_tables import (
    RUNTIME_FAR_N,
    column_notes,
    runtime_table,
    runtime_table_error,
    table_columns,
)

# Every shipped column, as the method's options.
COLUMNS = [
    (family, degrees, squarings, criterion)
    for family, degrees, squarings, criterion in table_columns()
]


def _options(family, degrees, squarings, criterion) -> dict:
    if family == "pow2-poly":
        return {"degree": degrees[0], "squarings": squarings, "criterion": criterion}
    if family == "pow2-rational":
        return {
            "numerator_degree": degrees[0],
            "denominator_degree": degrees[1],
            "squarings": squarings,
            "criterion": criterion,
        }
    return {"criterion": criterion}


def _error(lobe, t, n, criterion) -> float:
    lobe = lobe.astype(np.float64)
    exact = t.astype(np.float64) ** float(n)
    with np.errstate(divide="ignore", invalid="ignore"):
        error = np.abs(lobe / exact - 1.0) if criterion == "relative" else np.abs(lobe - exact)
    return float(error.max())


def test_every_shipped_column_has_a_runtime_form():
    assert {family for family, *_ in COLUMNS} == set(FAMILIES)
    for column in COLUMNS:
        graph = trace_runtime(column[0], **_options(*column))
        [table] = graph.tables()
        assert table.value.dtype == np.float32
        np.testing.assert_array_equal(table.value, runtime_table(*column).reshape(-1))
        assert runtime_table(*column).shape[0] == 1024


@pytest.mark.parametrize("column", COLUMNS, ids=lambda c: "/".join(map(str, c)))
def test_runtime_lobe_at_integer_n_is_the_fixed_n_lobe(column):
    family, _, _, criterion = column
    options = _options(*column)
    graph = trace_runtime(family, **options)
    t = np.linspace(0.0, 1.0, 4097, dtype=np.float32)
    for n in (1, 2, 3, 7, 16, 100, 255, 256, 777, 1023, 1024):
        got = evaluate(graph, t, n=float(n))
        prepared = lobes.prepare(family, n, **options)
        with np.errstate(all="ignore"):
            fixed = np.clip(prepared.formula(t, *prepared.args), 0.0, 1.0).astype(np.float32)
        # The same float32 constants in the same operations: bit for bit.
        np.testing.assert_array_equal(got.view(np.uint32), fixed.view(np.uint32), err_msg=n)
        # specular() runs a compiled kernel, which may round a little differently.
        library = specshade.specular(t, n, method=family, **options)
        assert np.max(np.abs(got.astype(np.float64) - library)) <= 64 * 2.0**-24, n


@pytest.mark.parametrize("column", COLUMNS, ids=lambda c: "/".join(map(str, c)))
def test_runtime_lobe_keeps_its_stated_error_between_integers(column):
    family, _, _, criterion = column
    error = runtime_table_error(*column)
    fitted = np.asarray(
        specshade.fitting.family_tables._shipped()["columns"][
            specshade.fitting.family_tables.column_key(*column)
        ]["error"]
    )
    graph = trace_runtime(family, **_options(*column))
    # The comment says what was measured, as computed.
    notes = "\n".join(column_notes(*column))
    assert notes == "\n".join(graph.notes)
    code = shader_source(family, language="c", uniform=True, **_options(*column))
    assert graph.notes[1].strip() in code
    assert error.integer_error <= error.fitted_error * 1.01 + 1e-6
    # Exponents off the measured k + 1/4, 1/2, 3/4, on a grid four times as fine.
    for n in (1.1, 1.9, 2.6, 5.05, 11.3, 16.2, 40.9, 99.99, 300.1, 700.6, 1023.4):
        t = measurement_grid(n, criterion, 0.6, 8193).astype(np.float32)
        measured = _error(evaluate(graph, t, n=n), t, n, criterion)
        k = int(np.floor(n))
        bound = (
            max(fitted[k - 1], fitted[k]) + error.far_excess
            if n >= RUNTIME_FAR_N
            else max(error.fractional_error, error.integer_error)
        )
        assert measured <= 1.02 * bound + 1e-7, (n, measured, bound)


# Between integers the blended cut may lie a little past the blended base's turning point,
# where the lobe rises again as t falls: by at most 3.7e-5 (the plain quartic, relative, n in
# (4, 5)), 3.2e-6 (the plain quartic, absolute) and 2e-7 for the others, measured on every
# n = k + 1/4; pow2-rational's never rose (every n = k + 1/4, 1/2, 3/4); the spherical
# Gaussian has no cut. At integer n the lobe is the fixed-n one.
MONOTONE_SLACK = 5e-5


@pytest.mark.parametrize("column", COLUMNS, ids=lambda c: "/".join(map(str, c)))
def test_runtime_lobe_is_nearly_monotone_between_integers(column):
    graph = trace_runtime(column[0], **_options(*column))
    t = np.linspace(0.0, 1.0, 1 << 14, dtype=np.float32)
    for n in (1.5, 2.25, 4.5, 9.5, 63.75, 500.5):
        lobe = evaluate(graph, t, n=n).astype(np.float64)
        assert lobe[-1] == 1.0
        assert np.all(np.diff(lobe) >= -MONOTONE_SLACK), n
    for n in (3, 4, 5, 64):
        assert np.all(np.diff(evaluate(graph, t, n=float(n)).astype(np.float64)) >= -1e-6), n


def test_runtime_refusals_name_the_option_and_what_is_accepted():
    with pytest.raises(
        ValueError,
        match=r"takes the tabulated columns: degree 3 with "
        r"squarings 1 \(relative\)",
    ):
        trace_runtime("pow2-poly", degree=2)
    with pytest.raises(ValueError, match="squarings = 3"):
        trace_runtime("pow2-poly", squarings=3)
    with pytest.raises(ValueError, match="epicenter 0.6"):
        trace_runtime("pow2-poly", epicenter=0.5)
    with pytest.raises(ValueError, match="option rate"):
        trace_runtime("spherical-gaussian", rate=100.0)
    with pytest.raises(ValueError, match="epicenter 0.6"):
        trace_runtime("spherical-gaussian", epicenter=0.9)
    with pytest.raises(ValueError, match="criterion"):
        trace_runtime("spherical-gaussian", criterion="peak")
    # The absolute fits do not depend on the epicenter, for a run-time n as for a fixed one.
    assert trace_runtime("spherical-gaussian", criterion="absolute", epicenter=0.9).tables()
    # pow2-rational's shipped columns are its default degrees (1, 1), four squarings.
    with pytest.raises(
        ValueError,
        match=r"numerator_degree = 2, denominator_degree = 1, squarings = 3, criterion = "
        r"relative: with a run-time n, pow2-rational takes the tabulated columns: degrees "
        r"\(1, 1\) with squarings 4 \(relative\); degrees \(1, 1\) with squarings 4 "
        r"\(absolute\)",
    ):
        trace_runtime("pow2-rational", numerator_degree=2)
    with pytest.raises(ValueError, match="squarings = 3"):
        trace_runtime("pow2-rational", squarings=3)
    with pytest.raises(ValueError, match="epicenter 0.6"):
        trace_runtime("pow2-rational", epicenter=0.5)
    with pytest.raises(ValueError, match="the degrees must be one of"):
        trace_runtime("pow2-rational", numerator_degree=2, denominator_degree=2)
    assert trace_runtime("pow2-rational", criterion="absolute", epicenter=0.9).tables()


def test_glsl_export_puts_the_families_tables_in_textures():
    from specshade.glsl import export_lobe

    for family, size in (
        ("pow2-poly", 1024 * 4),
        ("pow2-rational", 1024 * 3),
        ("spherical-gaussian", 1024),
    ):
        lobe = export_lobe(family, uniform=True)
        [array] = lobe.textures.values()
        assert array.dtype == np.float32 and array.size == size
        assert "texelFetch" in lobe.code
