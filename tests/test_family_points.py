"""The shipped fits at the report's exponents (``data/points.json``): they cover what the
report measures, each is what a fit on demand gives, and each one's errors, measured here
on its stored coefficients with the formulas written out below, are the errors it states."""

from __future__ import annotations

import json

import numpy as np
import pytest

from specshade import best
from specshade.analysis.frontier import FAMILY_GROUPS, FRONTIER_CRITERIA, FRONTIER_EXPONENTS
from specshade.analysis.frontier import FRONTIER_MULTIPLICATIONS as FRONTIER_M
from specshade.analysis.lossless import (
    LOSSLESS_SCENES,
    SWEEP_BUDGETS,
    SWEEP_CRITERIA,
    _scene_exponents,
    worst_case_scene,
)
from specshade.fitting import family_points
from specshade.fitting.families import fit_from_starts
from specshade.fitting.family_points import (
    POINT_EXPONENTS,
    fit_points,
    generate_points,
    point_forms,
    point_path,
    shipped_point,
    write_points,
)
from specshade.fitting.family_tables import column_key, fitted_family, table_columns
from specshade.lobes import prepare
from specshade.render import load_scene
from specshade.selection.best import candidates

BOUND = 1.0 / 255.0


@pytest.fixture(scope="module")
def shipped() -> dict:
    return json.loads(point_path().read_text(encoding="utf-8"))


def _form(method: str, options: dict) -> tuple:
    criterion = options.get("criterion", "relative")
    if method == "pow2-poly":
        return method, (options["degree"],), options["squarings"], criterion
    if method == "pow2-rational":
        degrees = (options["numerator_degree"], options["denominator_degree"])
        return method, degrees, options["squarings"], criterion
    return method, (), 0, criterion


# --- what the report asks for is shipped -----------------------------------------------------


def test_the_points_cover_every_family_fit_of_the_frontier_and_the_sweep(shipped):
    """Every family formula that the frontier measures at its exponents, and every one that
    ``best`` weighs for the worst-case sweep's scenes and budgets, is a shipped column or a
    shipped point."""
    columns = set(table_columns())
    points = {key for key in shipped["fits"]}
    scene_n = {
        n
        for name, _ in LOSSLESS_SCENES
        for n in _scene_exponents(worst_case_scene(load_scene(name)))
    }
    assert set(FRONTIER_EXPONENTS) | scene_n <= set(POINT_EXPONENTS)
    assert shipped["exponents"] == [float(n) for n in POINT_EXPONENTS]
    wanted = set()
    for _, method, make, takes_criterion, _ in FAMILY_GROUPS:
        if not takes_criterion:
            continue
        for criterion in FRONTIER_CRITERIA:
            wanted |= {_form(method, options) for options in make(criterion, FRONTIER_M)}
    for criterion in SWEEP_CRITERIA:
        for m in SWEEP_BUDGETS:
            wanted |= {
                _form(method, options)
                for method, options in candidates(m, criterion=criterion)
                if method in ("pow2-poly", "pow2-rational", "spherical-gaussian")
            }
    assert len(wanted) > 60
    for form in wanted:
        assert form in columns or column_key(*form) in points, form
    for key in points:
        assert set(shipped["fits"][key]) == {f"{n:g}" for n in POINT_EXPONENTS}, key
    assert len(points) == len(point_forms())


# --- each point's errors, measured here -------------------------------------------------------


def _lobe(family: str, degrees: tuple, squarings: int, record: dict, t: np.ndarray):
    """The lobe from the stored coefficients, written out: in x = 1 - t, lowest degree
    first, without the constant 1; 0 from the cut on."""
    x = 1.0 - t
    c = np.asarray(record["coefficients"], dtype=np.float64)
    if family == "spherical-gaussian":
        return np.exp2(c[0] * (t - 1.0))
    if family == "pow2-poly":
        base = 1.0 + sum(c[k] * x ** (k + 1) for k in range(c.size))
    else:
        p = degrees[0]
        numerator = 1.0 + sum(c[k] * x ** (k + 1) for k in range(p))
        denominator = 1.0 + sum(c[p + k] * x ** (k + 1) for k in range(c.size - p))
        base = numerator / denominator
    base = np.where(x < record["cut"], base, 0.0)
    return base ** (2.0**squarings)


def _srgb_steps(v: np.ndarray) -> np.ndarray:
    """IEC 61966-2-1, in 8-bit steps."""
    v = np.clip(v, 0.0, 1.0)
    encoded = np.where(v <= 0.0031308, 12.92 * v, 1.055 * v ** (1.0 / 2.4) - 0.055)
    return 255.0 * encoded


def _errors(family, degrees, squarings, record, n) -> dict:
    t = np.unique(
        np.concatenate([np.linspace(0.0, 1.0, 2**17 + 1), 1.0 - np.geomspace(1e-9, 1.0, 2**16)])
    )
    f = np.clip(_lobe(family, degrees, squarings, record, t), 0.0, 1.0)
    y = t**n
    epicenter = y >= 0.6
    return {
        "relative": float(np.max(np.abs(f[epicenter] / y[epicenter] - 1.0))),
        "absolute": float(np.max(np.abs(f - y))),
        "display": float(np.max(np.abs(_srgb_steps(f) - _srgb_steps(y)))),
    }


@pytest.mark.parametrize("n", POINT_EXPONENTS)
def test_every_points_errors_are_what_its_coefficients_give(shipped, n):
    """On a dense grid, each point's largest error under its criterion and its absolute
    error agree with the stored ones (the grid finds at most the true maxima, so a little
    less), and a relative fit holds its bound on all of [0, 1]."""
    for form in point_forms():
        family, degrees, squarings, criterion = form
        record = shipped["fits"][column_key(*form)][f"{n:g}"]
        measured = _errors(family, degrees, squarings, record, float(n))
        where = f"{column_key(*form)} at n = {n}"
        for name, stated in ((criterion, record["error"]), ("absolute", record["absolute_error"])):
            assert measured[name] <= stated * (1 + 1e-6) + 1e-12, where
            assert measured[name] >= stated * (1 - 2e-2) - 1e-9, where
        if criterion == "relative":
            assert record["bound"] is not None, where
            assert measured["absolute"] <= record["bound"] * (1 + 1e-4), where
            if record["least_bound"] is None:
                assert record["bound"] == BOUND, where
            else:
                assert record["least_bound"] > BOUND, where
        else:
            assert record["bound"] is None, where


# --- each point is a fit on demand ------------------------------------------------------------

# Cheap forms, one of each family and criterion, fitted afresh in the test.
REFITTED = (
    (("pow2-poly", (2,), 3, "relative"), 64),
    (("pow2-poly", (1,), 4, "absolute"), 256),
    (("pow2-rational", (1, 1), 2, "display"), 16),
    (("spherical-gaussian", (), 0, "display"), 1024),
)


@pytest.mark.parametrize(("form", "n"), REFITTED, ids=lambda value: str(value))
def test_a_point_is_the_fit_on_demand_bit_for_bit(shipped, form, n):
    family, degrees, squarings, criterion = form
    bound = BOUND if criterion == "relative" else None
    fresh = fit_from_starts(family, float(n), degrees, squarings, criterion, 0.6, bound=bound)[0]
    record = shipped["fits"][column_key(*form)][f"{n:g}"]
    assert list(fresh.coefficients) == record["coefficients"]
    assert fresh.cut == record["cut"]
    assert fresh.error == record["error"]
    assert fresh.absolute_error == record["absolute_error"]
    point = shipped_point(family, float(n), degrees, squarings, criterion)
    assert point == fresh


def test_fitted_family_and_prepare_read_the_points(shipped):
    record = shipped["fits"]["pow2-poly/2/3/relative"]["64"]
    fit = fitted_family("pow2-poly", 64, (2,), 3, "relative")
    assert list(fit.coefficients) == record["coefficients"]
    lobe = prepare("pow2-poly", 64.0, degree=2, squarings=3)
    assert lobe.params["absolute_error"] == record["absolute_error"]
    # Not at the defaults, or not at a shipped exponent: fitted on demand.
    assert shipped_point("pow2-poly", 65.0, (2,), 3, "relative") is None
    assert shipped_point("pow2-poly", 64.5, (2,), 3, "relative") is None
    assert shipped_point("pow2-poly", 64.0, (4,), 9, "relative") is None
    loose = fitted_family("pow2-poly", 64, (2,), 3, "relative", bound=None)
    # Lifting the bound can only lower the error (the bounded fit is one of its starts).
    assert loose.bound is None and loose.error <= fit.error


def test_best_at_a_shipped_exponent_names_the_points_formula():
    result = best(64.0, max_multiplications=6, criterion="display")
    options = result.options
    assert result.method == "pow2-poly"
    form = ("pow2-poly", (options["degree"],), options["squarings"], "display")
    record = shipped_point(*form[:1], 64.0, *form[1:])
    if record is None:  # a shipped column's form
        assert form in table_columns()
    else:
        assert result.max_display_error == pytest.approx(record.error, rel=1e-6)


# --- regenerating them ------------------------------------------------------------------------


def test_generate_points_fits_the_forms_asked_for(tmp_path):
    form = ("pow2-poly", (1,), 2, "absolute")
    points = generate_points(exponents=(16, 64), n_jobs=1, forms=[form])
    assert points["exponents"] == [16.0, 64.0]
    assert set(points["fits"]) == {"pow2-poly/1/2/absolute"}
    assert points["fits"]["pow2-poly/1/2/absolute"] == fit_points(form, (16.0, 64.0))
    written = write_points(points, tmp_path / "points.json")
    assert json.loads(written.read_text(encoding="utf-8"))["fits"] == json.loads(
        json.dumps(points["fits"])
    )
    assert point_path().exists()


def test_tables_points_writes_a_file_and_leaves_the_shipped_one(tmp_path, monkeypatch):
    from test_cli import invoke

    shipped = point_path().read_bytes()
    monkeypatch.setattr(family_points, "point_forms", lambda: [("pow2-poly", (1,), 0, "absolute")])
    out = tmp_path / "points.json"
    stdout = invoke("tables", "--points", "--out", str(out), "--jobs", "1").stdout
    assert str(out) in stdout and "n = 1, 4, 16, 64, 256, 1024" in stdout
    written = json.loads(out.read_text(encoding="utf-8"))
    assert list(written["fits"]) == ["pow2-poly/1/0/absolute"]
    assert point_path().read_bytes() == shipped
