"""Beyond the paper: the frontier, the lossless pictures, the driver's pow and the cache.

Each value is checked against one computed another way: the frontier against a direct
evaluation of the fitted formula on a dense grid and against :func:`specshade.best`; the
share of pixels off from the two images themselves; the driver's error against numpy on
the same inputs.
"""

from __future__ import annotations

import json

import numpy as np
import pytest

from specshade import best, specular
from specshade.analysis import driver_pow, measure_cache
from specshade.analysis.frontier import best_per_budget, extra_cost, frontier, measure_candidate
from specshade.analysis.lossless import (
    difference_steps,
    lossless_comparison,
    mesh_masks,
    share_off,
    worst_case_scene,
)
from specshade.gl import gl_available
from specshade.render import load_scene, render
from specshade.selection.best import best_choice

pytestmark = pytest.mark.slow  # the frontier fits and the lossless pictures

# A dense grid finds the largest error to within this share of the refined measurement.
GRID_SHARE = 1e-3


def _dense_relative_error(method, n, options) -> float:
    """max |f/t^n - 1| on t^n >= 0.6, on a dense grid, by numpy alone."""
    low = 0.6 ** (1.0 / n)
    t = np.linspace(low, 1.0, 200001)
    value = specular(t, n, method, backend="numpy", **options)
    return float(np.max(np.abs(value / t**n - 1.0)))


def _record(*arguments):
    _record.calls.append(arguments)
    return sum(arguments)


_record.calls = []


@pytest.fixture(scope="module")
def rows_64():
    return frontier(64.0, "relative", 4)


def test_frontier_rows_agree_with_a_direct_evaluation(rows_64):
    for row in rows_64:
        if row["method"] in ("pow2-poly", "pow2-linear") and row["multiplications"] == 4:
            direct = _dense_relative_error(row["method"], 64.0, row["options"])
            assert direct <= row["error"] * (1 + 1e-9)
            assert direct >= row["error"] * (1 - GRID_SHARE)


def test_frontier_is_the_best_of_each_budget_within_its_multiplications(rows_64):
    for row in rows_64:
        assert row["used_multiplications"] <= row["multiplications"]
        assert row["counts"]["multiplications"] == row["used_multiplications"]
    chosen = best_per_budget(rows_64)
    # At two multiplications no formula holds |f - t^n| <= 1/255 at n = 64: best refuses.
    assert 2 not in chosen
    with pytest.raises(ValueError, match="smallest bound one meets"):
        best(64, max_multiplications=2)
    # Nor at three (t^64 needs six squarings); at four the cubic with one squaring does.
    assert 3 not in chosen
    with pytest.raises(ValueError, match="smallest bound one meets"):
        best(64, max_multiplications=3)
    for m in (4,):
        assert chosen[m]["error"] == pytest.approx(
            best(64, max_multiplications=m).max_relative_error, rel=1e-9
        )
    # Each method's error never rises with the budget.
    for method in {row["method"] for row in rows_64}:
        errors = [row["error"] for row in rows_64 if row["method"] == method]
        assert errors == sorted(errors, reverse=True)


def test_frontier_names_what_a_formula_needs_besides_multiplications(rows_64):
    families = {row["family"] for row in rows_64}
    assert "pow2-rational (1 div)" in families
    assert "spherical-gaussian (1 transc.)" in families
    assert "pow2-poly" in families
    assert extra_cost({"lookups": 2}) == " (2 lookup)"


def test_a_refused_candidate_is_left_out():
    assert measure_candidate("lut", 1024.0, {}) is None  # the table stops at n = 256


def test_measure_all_keeps_results_and_forgets_them_when_the_code_changes(tmp_path, monkeypatch):
    cache = tmp_path / "cache" / "results.json"
    _record.calls.clear()
    assert measure_cache.measure_all(_record, [(1, 2), (3, 4)], cache=cache, jobs=1) == [3, 7]
    assert measure_cache.measure_all(_record, [(3, 4), (5, 6)], cache=cache, jobs=1) == [7, 11]
    assert _record.calls == [(1, 2), (3, 4), (5, 6)]
    stored = json.loads(cache.read_text(encoding="utf-8"))
    assert stored["fingerprint"] == measure_cache.code_fingerprint(_record)
    assert measure_cache.code_fingerprint(_record) != measure_cache.code_fingerprint()
    monkeypatch.setattr(measure_cache, "code_fingerprint", lambda function=None: "other code")
    assert measure_cache.measure_all(_record, [(1, 2)], cache=cache, jobs=1) == [3]
    assert _record.calls[-1] == (1, 2)


def test_measure_all_in_worker_processes_gives_the_same_results():
    assert measure_cache.measure_all(pow, [(2, 5), (3, 3)], jobs=2) == [32, 27]


# --- The renderer's lobe choice -------------------------------------------------------------

SPHERES_SIZE = (320, 80)


def _spheres_views():
    scene = load_scene("spheres")
    camera = scene.framed_camera(SPHERES_SIZE[0] / SPHERES_SIZE[1])
    return scene, {"size": SPHERES_SIZE, "camera": camera, "lights": scene.scene_lights(camera)}


def test_a_lobe_choice_gives_each_sphere_its_own_formula():
    scene, views = _spheres_views()

    def choose(n):
        return "exact" if n < 8 else ("pow2-schlick", {"squarings": 3})

    chosen = render(scene, choose, None, **views)
    assert chosen.info["method"] == "per-exponent"
    assert [lobe["method"] for lobe in chosen.info["lobes"]] == ["exact", "exact"] + [
        "pow2-schlick"
    ] * 3
    exact = render(scene, "exact", None, **views)
    schlick = render(scene, "pow2-schlick", None, squarings=3, **views)
    masks = mesh_masks(scene, views["size"], views["camera"], views["lights"])
    for mask, n in zip(masks, (1, 4, 16, 64, 256), strict=True):
        expected = exact if n < 8 else schlick
        np.testing.assert_array_equal(chosen.linear[mask], expected.linear[mask])


def test_one_method_through_a_lobe_choice_draws_the_same_picture():
    scene, views = _spheres_views()
    plain = render(scene, "pow2-poly", None, criterion="absolute", **views)
    chosen = render(scene, lambda n: ("pow2-poly", {"criterion": "absolute"}), None, **views)
    np.testing.assert_array_equal(plain.linear, chosen.linear)
    assert chosen.info["method"] == "pow2-poly"


@pytest.mark.parametrize(
    ("choice", "options", "match"),
    [
        (lambda n: 3, {}, "must give a method name or a pair"),
        (lambda n: ("exact", 3), {}, "must give a method name or a pair"),
        (lambda n: "no-such-method", {}, "no-such-method"),
        (lambda n: "exact", {"squarings": 2}, "beside a lobe choice"),
    ],
)
def test_a_bad_lobe_choice_is_refused(choice, options, match):
    with pytest.raises(ValueError, match=match):
        render("spheres", choice, None, size=(32, 8), **options)


def test_the_gl_renderer_takes_a_lobe_choice():
    available, reason = gl_available()
    if not available:
        pytest.skip(reason)
    from specshade.render.gl_renderer import prepare_frame
    from specshade.render.gl_renderer import render as render_gl

    def choose(n):
        return "exact" if n < 8 else ("pow2-schlick", {"squarings": 3})

    frame = prepare_frame("spheres", choose, None, size=(64, 16))
    assert [lobe["method"] for lobe in frame.info["lobes"]][:3] == [
        "exact",
        "exact",
        "pow2-schlick",
    ]
    image = render_gl("spheres", choose, None, size=(64, 16))
    assert image.linear.shape == (16, 64, 3)


# --- The lossless budget --------------------------------------------------------------------


@pytest.fixture(scope="module")
def spheres_lossless():
    return lossless_comparison("spheres", SPHERES_SIZE)


@pytest.fixture(scope="module")
def spheres_fixed():
    return lossless_comparison("spheres", SPHERES_SIZE, "pow2-poly", criterion="absolute")


def _independent_share(first, second) -> float:
    steps = np.abs(first.astype(np.int16) - second.astype(np.int16)).max(axis=2)
    return float(np.count_nonzero(steps > 1)) / steps.size


def test_the_share_off_is_recomputed_from_the_two_images(spheres_lossless, spheres_fixed):
    for result in (spheres_lossless, spheres_fixed):
        first, second = result["approximation"].srgb8, result["exact"].srgb8
        assert result["share"] == _independent_share(first, second)
        assert result["largest_step"] == int(
            np.abs(first.astype(np.int16) - second.astype(np.int16)).max()
        )


def test_each_spheres_best_formula_is_lossless(spheres_lossless):
    assert spheres_lossless["share"] == 0.0
    assert spheres_lossless["mesh_shares"] == [0.0] * 5
    for n, lobe in zip(spheres_lossless["exponents"], spheres_lossless["lobes"], strict=True):
        chosen = best(n, max_multiplications=5, criterion="absolute")
        assert (lobe["method"], lobe["options"]) == (chosen.method, chosen.options)


def test_the_fixed_column_differs_on_the_first_sphere_only(spheres_fixed):
    counts = spheres_fixed["mesh_counts"]
    assert counts[0] > 0
    assert counts[1:] == [0, 0, 0, 0]  # n = 4: the lobe is exact there
    assert sum(counts) == sum(spheres_fixed["column_counts"])


def test_the_worst_case_draws_the_highlight_alone_on_black():
    scene = load_scene("spheres")
    worst = worst_case_scene(scene)
    assert tuple(worst.ambient) == (0.0, 0.0, 0.0)
    for mesh, original in zip(worst.meshes, scene.meshes, strict=True):
        assert tuple(mesh.material.diffuse) == (0.0, 0.0, 0.0) and mesh.material.k_s == 1.0
        assert mesh.material.exponent == original.material.exponent
    # With the exact lobe, a pixel lit only by the highlight: where the half-vector cosine
    # of every light is at most 0 nothing is left, so most of each sphere is black, and the
    # brightest pixels are the highlights' centres at k_s = 1.
    image = render(worst, "exact", None, size=SPHERES_SIZE).linear
    lit = render(scene, "exact", None, size=SPHERES_SIZE).linear
    assert np.count_nonzero(image.max(axis=-1) > 0.0) < np.count_nonzero(lit.max(axis=-1) > 0.0)
    assert image.max() > 0.9


@pytest.mark.parametrize("bad", ["spheres", None, 3])
def test_the_worst_case_takes_a_scene_only(bad):
    with pytest.raises(ValueError, match="worst_case_scene takes a Scene, got"):
        worst_case_scene(bad)


@pytest.mark.parametrize("scene, size", [("spheres", SPHERES_SIZE), ("teapot", (240, 180))])
def test_six_multiplications_leave_no_pixel_off_by_more_than_one_step_on_black(scene, size):
    """The budget the report may call lossless on screen: counted here on the two pictures
    themselves."""
    choose = best_choice(max_multiplications=6, criterion="absolute")
    result = lossless_comparison(scene, size, choose, worst_case=True)
    approximation, exact = result["approximation"].srgb8, result["exact"].srgb8
    steps = np.abs(approximation.astype(np.int16) - exact.astype(np.int16)).max(axis=2)
    assert result["pixels_off"] == np.count_nonzero(steps > 1) == 0
    assert result["share"] == _independent_share(approximation, exact)


def test_share_off_and_steps_of_small_images():
    a = np.zeros((2, 2, 3), dtype=np.uint8)
    b = a.copy()
    b[0, 0, 2] = 2
    b[1, 1, 0] = 1
    assert difference_steps(a, b).tolist() == [[2, 0], [0, 1]]
    assert share_off(a, b) == 0.25
    assert share_off(a, b, np.array([[True, False], [False, False]])) == 1.0


# --- The driver's pow -----------------------------------------------------------------------


def test_driver_inputs_hold_the_even_grid_and_the_values_below_one():
    t = driver_pow.driver_inputs()
    assert t.dtype == np.float32
    assert np.all(np.diff(t) > 0)
    below = np.float32(1.0) - np.arange(1, 4097, dtype=np.float32) * np.float32(2.0**-24)
    assert np.isin(below, t).all()
    assert t[0] == 0.0 and t[-1] == 1.0


def test_the_drivers_pow_error_is_measured_against_numpy():
    available, reason = gl_available()
    if not available:
        pytest.skip(reason)
    from specshade.gl import evaluate_expression

    t = driver_pow.driver_inputs()
    values = evaluate_expression("pow(x, 64.0)", t).astype(np.float64)
    exact = t.astype(np.float64) ** 64
    expected = float(np.max(np.abs(np.where(t > 0, values, 0.0) - exact)))
    assert driver_pow.driver_pow_error(64.0, t) == pytest.approx(expected, rel=1e-12, abs=1e-12)
    assert 0.0 < expected < 1e-3


def test_the_float32_formula_error_is_close_to_its_float64_error():
    row = driver_pow.float32_formula_error(64.0, 5)
    chosen = best(64, max_multiplications=5, criterion="absolute")
    assert (row["method"], row["options"]) == (chosen.method, chosen.options)
    assert row["multiplications"] <= 5
    # float32 rounding adds little to the fit's own error.
    assert row["float32_error"] == pytest.approx(row["float64_error"], rel=0.05)


def test_without_gl_the_comparison_says_so(monkeypatch):
    monkeypatch.setattr(driver_pow, "gl_available", lambda: (False, "no EGL here"))
    result = driver_pow.driver_comparison(exponents=(16,), budgets=(5,), jobs=1)
    assert result["renderer"] is None and result["reason"] == "no EGL here"
    (row,) = result["rows"]
    assert row["driver"] is None
    assert row["formulas"][0]["closer"] is None
    assert row["formulas"][0]["float32_error"] < 1e-6


# --- The worst case at every budget, and the Pareto front ------------------------------------


def test_the_worst_case_sweep_counts_pixels_on_the_pictures_themselves():
    """Two budgets of one criterion on a small spheres row: each row's pixels off is counted
    here again from a picture drawn with the formulas the row names."""
    from specshade.analysis.lossless import lossless_budgets, worst_case_sweep

    size = (320, 80)
    rows = worst_case_sweep(scenes=(("spheres", size),), criteria=("display",), budgets=(4, 6))
    assert [(r["criterion"], r["multiplications"]) for r in rows] == [
        ("display", 4),
        ("display", 6),
    ]
    scene = worst_case_scene(load_scene("spheres"))
    camera = scene.framed_camera(size[0] / size[1])
    views = {"size": size, "camera": camera, "lights": scene.scene_lights(camera)}
    exact = render(scene, "exact", 64.0, **views).srgb8.astype(np.int16)
    for row in rows:
        lobes = {lobe["n"]: (lobe["method"], lobe["options"]) for lobe in row["lobes"]}
        assert sorted(lobes) == [1.0, 4.0, 16.0, 64.0, 256.0]
        holds = {lobe["n"]: lobe["holds_bound"] for lobe in row["lobes"]}
        for n, (method, options) in lobes.items():
            budget = {"max_multiplications": row["multiplications"], "criterion": "display"}
            try:
                chosen = best(n, **budget)
            except ValueError as refused:
                # No formula of the budget holds the bound: the row draws it lifted.
                assert "the smallest bound one meets" in str(refused)
                assert holds[n] is False
                chosen = best(n, **budget, max_absolute_error=None)
            else:
                assert holds[n] is True
            assert (chosen.method, chosen.options) == (method, options)
        assert row["holds_bound"] == all(holds.values())
        image = render(scene, lambda n: lobes[float(n)], 64.0, **views).srgb8.astype(np.int16)
        steps = np.abs(image - exact).max(axis=2)
        assert row["pixels_off"] == int(np.count_nonzero(steps > 1))
        assert row["largest_step"] == int(steps.max())
    expected = 6 if rows[1]["pixels_off"] == 0 else None
    if rows[0]["pixels_off"] == 0 and expected == 6:
        expected = 4
    assert lossless_budgets(rows) == {"display": expected}


def test_the_pareto_front_keeps_exactly_the_unbeaten_points():
    from specshade.analysis.frontier import pareto_front

    rng = np.random.default_rng(7)
    points = [
        {"relative": float(a), "absolute": float(b), "display": float(c)}
        for a, b, c in rng.integers(0, 6, size=(60, 3))
    ]
    front = pareto_front(points)
    keys = ("relative", "absolute", "display")

    def beats(q, p):
        return all(q[k] <= p[k] for k in keys) and any(q[k] < p[k] for k in keys)

    unbeaten = [p for p in points if not any(beats(q, p) for q in points)]
    distinct = {tuple(p[k] for k in keys) for p in unbeaten}
    assert {tuple(p[k] for k in keys) for p in front} == distinct
    assert len(front) == len(distinct)  # each tie kept once


def test_best_takes_a_point_of_the_pareto_front():
    """At n = 64 and five multiplications, each criterion's choice is not beaten on all
    three figures by any formula of the frontier's."""
    from specshade.analysis.frontier import FIGURES, pareto_fronts

    (front,) = [f for f in pareto_fronts((64,), (5,)) if f["multiplications"] == 5]
    for criterion in ("relative", "absolute", "display"):
        result = best(64, max_multiplications=5, criterion=criterion)
        mine = {
            "relative": result.max_relative_error,
            "absolute": result.max_absolute_error,
            "display": result.max_display_error,
        }
        for point in front["front"]:
            strictly = [point[k] < mine[k] * (1 - 1e-6) for k in FIGURES]
            assert not (all(point[k] <= mine[k] * (1 + 1e-6) for k in FIGURES) and any(strictly))


def test_the_sweep_draws_a_budget_beyond_the_bound_with_the_bound_lifted():
    """At three multiplications no formula holds 1/255 at n = 16 (t^16 needs four
    squarings): ``best`` refuses it, and the sweep's task takes the budget's best formula
    with the bound lifted, marked as beyond it."""
    from specshade.analysis.beyond_paper import _beyond_bound_note
    from specshade.analysis.lossless import best_formula

    with pytest.raises(ValueError, match="the smallest bound one meets is"):
        best(16.0, max_multiplications=3)
    method, options, holds = best_formula(16.0, 3, "relative")
    lifted = best(16.0, max_multiplications=3, max_absolute_error=None)
    assert (method, options, holds) == (lifted.method, lifted.options, False)
    assert lifted.max_absolute_error > 1 / 255
    method, options, holds = best_formula(16.0, 5, "absolute")
    assert holds is True
    assert (method, options) == (
        best(16.0, max_multiplications=5, criterion="absolute").method,
        best(16.0, max_multiplications=5, criterion="absolute").options,
    )
    rows = [
        {
            "criterion": "relative",
            "multiplications": 3,
            "lobes": [{"n": 16.0, "holds_bound": False}, {"n": 4.0, "holds_bound": True}],
        },
        {
            "criterion": "absolute",
            "multiplications": 3,
            "lobes": [{"n": 16.0, "holds_bound": True}],
        },
    ]
    note = _beyond_bound_note(rows)
    assert "<code>relative</code> at 3 multiplications: n = 16." in note
    assert "<code>absolute</code>" not in note
    assert _beyond_bound_note(rows[1:]) == ""


def test_a_formula_exact_to_rounding_is_drawn_a_decade_below_the_rest():
    from specshade.analysis.frontier import figure_pareto

    fronts = [
        {
            "n": 16,
            "multiplications": 4,
            "front": [
                {"relative": 1e-3, "absolute": 1e-3, "display": 2.0},
                {"relative": 1e-4, "absolute": 1e-3, "display": 8.0},
            ],
        },
        {
            "n": 16,
            "multiplications": 5,
            "front": [{"relative": 1e-15, "absolute": 1e-16, "display": 1e-13}],
        },
    ]
    figure, (axis,) = figure_pareto(fronts)
    exact = axis.get_lines()[1]
    assert list(exact.get_xdata()) == [pytest.approx(0.2)]
    assert list(exact.get_ydata()) == [pytest.approx(0.1 * 100 * 1e-4)]
    assert any(text.get_text() == "exact to rounding" for text in axis.texts)
