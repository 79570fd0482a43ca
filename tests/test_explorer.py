"""The explorer page's data and the three.js module, without a browser (``test_browser.py``
draws both in Chromium): what the page embeds is the library's, and bad input is refused."""

from __future__ import annotations

import base64
import json
import re

import numpy as np
import pytest

import specshade
from specshade import method_names
from specshade.analysis.explorer import (
    EXPLORER_N,
    VARIANT_OPTIONS,
    explorer_data,
    explorer_html,
    explorer_lobe,
    frame_data,
    method_data,
    shader_parts,
    write_explorer,
)
from specshade.analysis.metrics import measure
from specshade.codegen import shader_source
from specshade.codegen.three import THREE_INCLUDE, three_patch
from specshade.glsl import export_lobe
from test_cli import assert_one_line_error, run_main

pytestmark = pytest.mark.slow  # the explorer page and the report


@pytest.fixture(scope="module")
def data():
    return explorer_data(methods=["schlick", "pow2-schlick", "lut"], scenes=("teapot",))


def embedded(page: str) -> dict:
    match = re.search(
        r'<script id="specshade-data" type="application/json">(.*?)</script>', page, re.S
    )
    return json.loads(match.group(1))


def test_every_method_and_option_value_carries_the_library_export(data):
    for name in ("schlick", "pow2-schlick", "lut"):
        method = data["methods"][name]
        option, values = VARIANT_OPTIONS.get(name, (None, (None,)))
        assert method["option"] == option
        assert sorted(method["variants"]) == sorted("" if v is None else str(v) for v in values)
        for key, variant in method["variants"].items():
            options = {option: int(key)} if option else {}
            expected = export_lobe(name, uniform=True, version="300 es", **options)
            assert variant["lobe"]["code"] == expected.code
    exact = export_lobe("exact", uniform=True, name="spec_exact", version="300 es")
    assert data["exact"]["code"] == exact.code


def test_the_lut_table_is_embedded_as_float32_bit_for_bit(data):
    ((sampler, table),) = data["methods"]["lut"]["variants"][""]["lobe"]["textures"].items()
    expected = export_lobe("lut", uniform=True, version="300 es").textures[sampler]
    values = np.frombuffer(base64.b64decode(table["base64"]), dtype="<f4")
    assert (table["height"], table["width"]) == expected.shape
    np.testing.assert_array_equal(values.reshape(expected.shape), expected)


def test_every_table_of_a_lobe_is_embedded_not_only_luts():
    families = explorer_data(methods=["pow2-poly", "spherical-gaussian"], scenes=())
    for method, variant in (("pow2-poly", "3"), ("spherical-gaussian", "")):
        lobe = families["methods"][method]["variants"][variant]["lobe"]
        options = {"degree": int(variant)} if variant else {}
        expected = export_lobe(method, uniform=True, version="300 es", **options).textures
        assert expected and set(lobe["textures"]) == set(expected)
        for sampler, table in lobe["textures"].items():
            values = np.frombuffer(base64.b64decode(table["base64"]), dtype="<f4")
            np.testing.assert_array_equal(
                values.reshape(expected[sampler].shape), expected[sampler]
            )
    assert families["methods"]["pow2-poly"]["default_option"] == 3


def test_the_readout_records_are_the_library_measurements(data):
    records = data["methods"]["pow2-schlick"]["variants"]["2"]["records"]
    assert [r["n"] for r in records] == list(EXPLORER_N)
    for record in records[::5]:
        expected = measure("pow2-schlick", record["n"], squarings=2)
        assert record["max_rel_error"] == expected["max_rel_error"]
        assert record["params"] == expected["params"]
        assert record["multiplications"] == expected["multiplications"]
    lut = data["methods"]["lut"]["variants"][""]["records"]
    assert max(r["n"] for r in lut) == 256  # the table's range


def test_the_frame_is_the_software_renderers(data):
    from specshade.render.frame import resolve_frame, scene_geometry
    from specshade.render.gl_renderer import depth_range, world_to_clip

    scene = data["scenes"]["teapot"]
    frame = resolve_frame("teapot", (scene["width"], scene["height"]), "phong", "half-vector")
    near, far = depth_range(frame.camera, frame.scene.bounds)
    matrix = world_to_clip(frame.camera, frame.width / frame.height, near, far)
    np.testing.assert_allclose(np.reshape(scene["world_to_clip"], (4, 4)).T, matrix)
    assert scene["eye"] == list(frame.camera.eye)
    assert len(scene["lights"]) == len(frame.lights)
    geometry = scene_geometry(frame.scene)
    positions = np.frombuffer(base64.b64decode(scene["geometry"]["positions"]), "<f4")
    np.testing.assert_array_equal(positions.reshape(-1, 3), geometry.positions.astype("f4"))
    index_type = "<u2" if scene["geometry"]["index_bytes"] == 2 else "<u4"
    triangles = np.frombuffer(base64.b64decode(scene["geometry"]["triangles"]), index_type)
    np.testing.assert_array_equal(triangles.reshape(-1, 3), geometry.triangles)


def test_the_spheres_keep_their_own_exponents_and_labels():
    spheres = frame_data("spheres")
    assert [m["exponent"] for m in spheres["geometry"]["materials"]] == [1, 4, 16, 64, 256]
    assert [label["text"] for label in spheres["labels"]] == [
        f"n = {n}" for n in (1, 4, 16, 64, 256)
    ]
    assert all(0 <= label["x"] <= spheres["width"] for label in spheres["labels"])


def test_the_page_shaders_are_the_gl_renderers_reflection_model():
    from specshade.render import gl_renderer as renderer

    parts = shader_parts()
    fragment = parts["frame"]["fragment_prefix"] + parts["frame"]["fragment_suffix"]
    assert fragment.startswith("#version 300 es")
    body = renderer.REFLECTION_GLSL.replace("{blinn_call}", "explorer_lobe(t)").replace(
        "{phong_call}", "explorer_lobe(t)"
    )
    assert body in fragment
    assert "spec_lobe(" not in fragment.replace("spec_lobe(t, lobe_n)", "")  # no lobe of its own


def test_the_page_inlines_everything_and_escapes_script_ends(data, tmp_path):
    tricky = json.loads(json.dumps(data))
    tricky["methods"]["schlick"]["reference"] = "</script><b>not markup</b>"
    page = explorer_html(tricky)
    assert "{{" not in page
    assert embedded(page)["methods"]["schlick"]["reference"] == "</script><b>not markup</b>"
    assert "src=" not in page and "http" not in page.split("<script", 1)[1]  # no network
    path = write_explorer(tmp_path, data)
    assert path.name == "explorer.html" and embedded(path.read_text())["method_names"] == [
        "schlick",
        "pow2-schlick",
        "lut",
    ]


def test_the_default_page_offers_every_registered_method_with_a_runtime_n(tmp_path):
    page = explorer_html()
    expected = [m for m in method_names() if specshade.get_method(m).runtime is not None]
    assert embedded(page)["method_names"] == expected
    # Every registered method has one.
    assert expected == method_names()


def test_explorer_lobe_refuses_bad_methods_and_options():
    with pytest.raises(ValueError, match="valid methods are"):
        explorer_lobe("nope")
    with pytest.raises(ValueError, match="squarings"):
        explorer_lobe("pow2-schlick", squarings=9)
    with pytest.raises(ValueError, match="valid methods are"):
        method_data("nope")
    with pytest.raises(ValueError, match="unknown scene"):
        frame_data("moon")


def test_the_report_links_the_explorer(tmp_path, monkeypatch):
    from specshade.analysis import report

    monkeypatch.setattr(
        report, "STANDARD_SECTIONS", (report.SectionBuilder("explorer", 1, report.build_explorer),)
    )
    index = report.write_report(tmp_path / "out")
    page = index.read_text(encoding="utf-8")
    assert 'href="explorer.html"' in page
    assert embedded((index.parent / "explorer.html").read_text())["method_names"] == [
        m for m in method_names() if specshade.get_method(m).runtime is not None
    ]


# --------------------------------------------------------------------------- three.js


def test_the_three_module_carries_the_library_lobe():
    module = three_patch("pow2-schlick", 64, squarings=4)
    code = json.loads(re.search(r"export const SPECSHADE_LOBE_GLSL = (.*);\n", module).group(1))
    assert code == shader_source(
        "pow2-schlick", 64, language="glsl", version="300 es", squarings=4
    )
    assert "export const SPECSHADE_N = 64;" in module
    assert json.dumps(THREE_INCLUDE) in module
    assert "customProgramCacheKey" in module  # one three.js program per method and n


@pytest.mark.parametrize(
    "args, options, match",
    [
        (("nope", 8), {}, "valid methods are"),
        (("lut", 600), {}, "n = 600"),
        (("schlick", 0), {}, "n = 0"),
        (("pow2-schlick", 8), {"colour": 2}, "colour"),
    ],
)
def test_three_patch_refuses_what_shader_source_refuses(args, options, match):
    with pytest.raises(ValueError, match=match):
        shader_source(*args, language="glsl", version="300 es", **options)
    with pytest.raises(ValueError, match=match):
        three_patch(*args, **options)


def test_the_command_writes_the_three_module(tmp_path):
    status, stdout, stderr = run_main(
        "shader", "--target", "three", "--method", "pow2-schlick", "--n", "64"
    )
    assert status == 0, stderr
    assert stdout == three_patch("pow2-schlick", 64.0)
    out = tmp_path / "lobe.js"
    status, stdout, _ = run_main(
        "shader", "--target", "THREE", "--method", "lut", "--n", "32", "--out", out
    )
    assert status == 0 and str(out) in stdout
    assert out.read_text() == three_patch("lut", 32.0)


@pytest.mark.parametrize(
    "args, fragment",
    [
        (
            ("--target", "babylon", "--method", "schlick", "--n", "8"),
            "--target = 'babylon' must be one of 'three'",
        ),
        (
            ("--target", "three", "--lang", "glsl", "--method", "schlick", "--n", "8"),
            "without --lang",
        ),
        (("--target", "three", "--fma", "--method", "schlick", "--n", "8"), "--fma"),
        (("--method", "schlick", "--n", "8"), "give --lang"),
        (("--target", "three", "--method", "schlick", "--uniform"), "not --uniform"),
        (("--target", "three", "--method", "nope", "--n", "8"), "valid methods are"),
        (("--target", "three", "--method", "lut", "--n", "600"), "n = 600"),
        (
            ("--target", "three", "--method", "schlick", "--n", "8", "--option", "k=2"),
            "accepted options",
        ),
    ],
)
def test_bad_three_arguments_get_one_line_and_write_nothing(args, fragment, tmp_path):
    out = tmp_path / "lobe.js"
    status, _, stderr = run_main("shader", *args, "--out", out)
    line = assert_one_line_error(status, stderr)
    assert fragment in line, line
    assert not out.exists()
