"""``specshade render`` and ``specshade compare``: happy paths checked against the library,
and every bad argument a one-line error."""

from __future__ import annotations

import json

import numpy as np
import pytest
from PIL import Image

from specshade.cli.common import parse_size
from specshade.render import compare, render
from test_cli import assert_one_line_error, invoke, run_main

SIZE = "64x48"


def test_parse_size():
    assert parse_size("1920x1080") == (1920, 1080)
    assert parse_size(" 8 X 6 ") == (8, 6)
    for bad in ("640", "640x", "x480", "-1x5", "1.5x2", "axb"):
        with pytest.raises(Exception, match="WxH"):
            parse_size(bad)
    assert parse_size("0008x0006") == (8, 6)
    # Sides of thousands of digits: named as out of range, not as int()'s digit limit.
    for bad, side in (("9" * 5000 + "x8", "width"), ("8x" + "1" * 10, "height")):
        with pytest.raises(Exception, match=rf"image {side} of \d+ digits is outside \[1, 8192\]"):
            parse_size(bad)


def test_render_writes_the_library_image(tmp_path):
    out = tmp_path / "sphere.png"
    result = invoke(
        "render",
        "--scene",
        "sphere",
        "--method",
        "schlick",
        "--n",
        "16",
        "--size",
        SIZE,
        "--out",
        out,
    )
    assert str(out) in result.output
    pixels = np.asarray(Image.open(out))
    expected = render("sphere", "schlick", 16, size=(64, 48)).srgb8
    np.testing.assert_array_equal(pixels, expected)


def test_render_passes_shading_cosine_and_options(tmp_path):
    out = tmp_path / "torus.png"
    invoke(
        "render",
        "--scene",
        "torus",
        "--method",
        "pow2-schlick",
        "--n",
        "100",
        "--size",
        SIZE,
        "--shading",
        "gouraud",
        "--cosine",
        "reflected",
        "--normalize",
        "--option",
        "squarings=2",
        "--out",
        out,
    )
    expected = render(
        "torus",
        "pow2-schlick",
        100,
        size=(64, 48),
        shading="gouraud",
        cosine="reflected",
        normalize=True,
        squarings=2,
    ).srgb8
    np.testing.assert_array_equal(np.asarray(Image.open(out)), expected)


@pytest.mark.parametrize(
    "args, needle",
    [
        (["--method", "nope"], "unknown method"),
        (["--n", "0"], "outside"),
        (["--n", "abc"], "abc"),
        (["--size", "10"], "WxH"),
        (["--size", "0x10"], "width"),
        (["--size", "100000x10"], "width"),
        (["--scene", "no-such-scene"], "no-such-scene"),
        (["--option", "k=3"], "k"),
        (["--shading", "toon"], "toon"),
        (["--method", "lut", "--n", "300"], "lut"),
    ],
)
def test_render_bad_arguments(tmp_path, args, needle):
    base = {"--scene": "sphere", "--size": SIZE, "--out": str(tmp_path / "x.png")}
    for flag, value in zip(args[::2], args[1::2]):
        base[flag] = value
    argv = ["render"] + [item for pair in base.items() for item in pair]
    status, _, stderr = run_main(*argv)
    line = assert_one_line_error(status, stderr)
    assert needle in line
    assert not (tmp_path / "x.png").exists()


def test_render_refuses_a_folder_as_output(tmp_path):
    status, _, stderr = run_main(
        "render", "--scene", "sphere", "--size", SIZE, "--out", str(tmp_path)
    )
    assert_one_line_error(status, stderr)


def test_compare_json_matches_the_library(tmp_path):
    out = tmp_path / "cmp"
    result = invoke(
        "compare",
        "--scene",
        "sphere",
        "--methods",
        "schlick,pow2-schlick",
        "--n",
        "32",
        "--size",
        SIZE,
        "--out",
        out,
        "--json",
    )
    printed = json.loads(result.output)
    assert json.loads((out / "metrics.json").read_text()) == printed
    assert (out / "contact_sheet.png").stat().st_size > 0
    library = compare("sphere", ["schlick", "pow2-schlick"], 32, tmp_path / "lib", size=(64, 48))
    assert printed["methods"] == json.loads(json.dumps(library["methods"]))
    # Schlick's lobe is wider than t^n at n = 32: more light, so a visible difference.
    assert (
        printed["methods"]["schlick"]["max_abs_error"]
        > printed["methods"]["pow2-schlick"]["max_abs_error"]
    )


def test_compare_table(tmp_path):
    result = invoke(
        "compare",
        "--scene",
        "sphere",
        "--methods",
        "exact,lyon",
        "--size",
        SIZE,
        "--out",
        tmp_path / "c",
    )
    assert "lyon" in result.output and "SSIM" in result.output


@pytest.mark.parametrize(
    "args, needle",
    [
        (["--methods", "exact,nope"], "unknown method"),
        (["--n", "2000"], "outside"),
        (["--size", "3x3"], "width"),
        (["--methods", "lut", "--n", "512"], "lut"),
    ],
)
def test_compare_bad_arguments(tmp_path, args, needle):
    base = {
        "--scene": "sphere",
        "--methods": "exact",
        "--size": SIZE,
        "--out": str(tmp_path / "c"),
    }
    for flag, value in zip(args[::2], args[1::2]):
        base[flag] = value
    argv = ["compare"] + [item for pair in base.items() for item in pair]
    status, _, stderr = run_main(*argv)
    assert needle in assert_one_line_error(status, stderr)


def test_compare_refuses_a_file_as_folder(tmp_path):
    existing = tmp_path / "file"
    existing.write_text("x")
    status, _, stderr = run_main(
        "compare",
        "--scene",
        "sphere",
        "--methods",
        "exact",
        "--size",
        SIZE,
        "--out",
        str(existing),
    )
    assert_one_line_error(status, stderr)
    assert existing.read_text() == "x"


# ------------------------------------------------------------ --view, --crease-angle, --light


def test_view_turns_the_camera(tmp_path):
    default, turned = tmp_path / "default.png", tmp_path / "turned.png"
    invoke("render", "--scene", "teapot", "--size", SIZE, "--out", default)
    invoke("render", "--scene", "teapot", "--size", SIZE, "--view", "-1,0.2,0.3", "--out", turned)
    from specshade.render import load_scene

    expected = render(
        load_scene("teapot", view_direction=(-1.0, 0.2, 0.3)), "pow2-schlick", 64, size=(64, 48)
    ).srgb8
    np.testing.assert_array_equal(np.asarray(Image.open(turned)), expected)
    assert not np.array_equal(np.asarray(Image.open(default)), expected)


def test_lights_replace_the_default_rig(tmp_path):
    from specshade.render import Light

    out = tmp_path / "lit.png"
    invoke(
        "render",
        "--scene",
        "torus",
        "--size",
        SIZE,
        "--light",
        "0,1,1",
        "--light",
        "-1,0,0.5",
        "--out",
        out,
    )
    lights = [Light.directional((0.0, 1.0, 1.0)), Light.directional((-1.0, 0.0, 0.5))]
    expected = render("torus", "pow2-schlick", 64, size=(64, 48), lights=lights).srgb8
    np.testing.assert_array_equal(np.asarray(Image.open(out)), expected)
    assert not np.array_equal(expected, render("torus", "pow2-schlick", 64, size=(64, 48)).srgb8)


def test_crease_angle_reaches_files_without_normals(tmp_path):
    import trimesh

    from specshade.render import load_scene

    cube = tmp_path / "cube.stl"
    trimesh.creation.box().export(cube)  # an STL file carries no vertex normals
    images = {}
    for angle in ("0", "180"):
        out = tmp_path / f"cube-{angle}.png"
        invoke("render", "--scene", cube, "--size", SIZE, "--crease-angle", angle, "--out", out)
        images[angle] = np.asarray(Image.open(out))
        expected = render(
            load_scene(cube, crease_angle=float(angle)), "pow2-schlick", 64, size=(64, 48)
        ).srgb8
        np.testing.assert_array_equal(images[angle], expected)
    # Sharp edges (0 degrees) against one averaged normal per corner (180 degrees).
    assert not np.array_equal(images["0"], images["180"])


def test_compare_takes_the_view_options(tmp_path):
    from specshade.render import Light, load_scene

    out = tmp_path / "cmp"
    result = invoke(
        "compare",
        "--scene",
        "teapot",
        "--methods",
        "schlick",
        "--size",
        SIZE,
        "--view",
        "0.2,0.3,1",
        "--light",
        "0,1,0.2",
        "--out",
        out,
        "--json",
    )
    scene = load_scene(
        "teapot", view_direction=(0.2, 0.3, 1.0), lights=[Light.directional((0.0, 1.0, 0.2))]
    )
    library = compare(scene, ["schlick"], 64, tmp_path / "lib", size=(64, 48))
    assert json.loads(result.output)["methods"] == json.loads(json.dumps(library["methods"]))


@pytest.mark.parametrize("command", ["render", "compare"])
@pytest.mark.parametrize(
    "args, needle",
    [
        (["--view", "1,2"], "--view '1,2' is not three numbers"),
        (["--view", "a,b,c"], "--view 'a,b,c' is not three numbers"),
        (["--view", "nan,1,1"], "--view 'nan,1,1' is not three numbers"),
        (["--view", "0,0,0"], "zero vector"),
        (["--view", "0,2,0"], "parallel to the scene's up direction"),
        (["--crease-angle", "-1"], "--crease-angle '-1' is outside [0, 180]"),
        (["--crease-angle", "181"], "outside [0, 180]"),
        (["--crease-angle", "nan"], "outside [0, 180]"),
        (["--crease-angle", "sharp"], "--crease-angle 'sharp' is not a number"),
        (["--light", "1,1"], "--light '1,1' is not three numbers"),
        (["--light", "0,0,0"], "--light '0,0,0' is the zero vector"),
    ],
)
def test_bad_view_options(tmp_path, command, args, needle):
    out = tmp_path / ("x.png" if command == "render" else "c")
    base = ["--scene", "teapot", "--size", SIZE, "--out", str(out)]
    if command == "compare":
        base += ["--methods", "exact"]
    status, _, stderr = run_main(command, *base, *args)
    assert needle in assert_one_line_error(status, stderr, expected_status=2)
    assert not out.exists()


def _require_gl():
    import os

    from specshade.gl import gl_available

    available, reason = gl_available()
    if not available:
        if os.environ.get("CI"):
            pytest.fail(f"OpenGL must run in CI: {reason}")
        pytest.skip(reason)


def test_render_with_the_gl_backend_matches_the_library(tmp_path):
    _require_gl()
    out = tmp_path / "gl.png"
    invoke(
        "render",
        "--scene",
        "sphere",
        "--backend",
        "gl",
        "--method",
        "schlick",
        "--size",
        SIZE,
        "--out",
        out,
    )
    expected = render("sphere", "schlick", 64, size=(64, 48), backend="gl").srgb8
    np.testing.assert_array_equal(np.asarray(Image.open(out)), expected)
    software = render("sphere", "schlick", 64, size=(64, 48)).srgb8.astype(int)
    # The two renderers check each other (the GL tests hold the tolerance's reasoning).
    assert np.mean(np.abs(expected.astype(int) - software) <= 2) >= 0.999


def test_render_rejects_an_unknown_backend():
    with pytest.raises(ValueError, match="backend"):
        render("sphere", "exact", 8, size=(8, 8), backend="vulkan")


def test_glsl_prints_the_exported_function():
    from specshade.glsl import glsl_function

    result = invoke("glsl", "--method", "pow2-schlick", "--n", "64", "--option", "squarings=5")
    assert result.output.strip() == glsl_function("pow2-schlick", 64, squarings=5).strip()
    assert "float spec_lobe(float t)" in result.output


def test_glsl_uniform_and_cross(tmp_path):
    from specshade.glsl import export_lobe

    result = invoke("glsl", "--method", "scaled-schlick", "--uniform", "--one-minus-t", "cross")
    lobe = export_lobe("scaled-schlick", None, uniform=True, one_minus_t="cross")
    assert result.output.strip() == lobe.code.strip()
    assert "spec_lobe_nh" in result.output


def test_glsl_lut_writes_its_table(tmp_path):
    from specshade.glsl import export_lobe

    out = tmp_path / "lut.glsl"
    invoke("glsl", "--method", "lut", "--n", "64", "--out", out)
    lobe = export_lobe("lut", 64)
    assert out.read_text() == lobe.code
    for sampler, table in lobe.textures.items():
        np.testing.assert_array_equal(np.load(tmp_path / f"lut.{sampler}.npy"), table)


@pytest.mark.parametrize(
    "args, needle",
    [
        (["--method", "nope", "--n", "8"], "unknown method"),
        (["--method", "schlick"], "--n"),
        (["--method", "schlick", "--n", "8", "--uniform"], "not both"),
        (["--method", "schlick", "--n", "0"], "outside"),
        (["--method", "lut", "--n", "8"], "--out"),
        (["--method", "lyon", "--n", "8", "--option", "q=1"], "q"),
    ],
)
def test_glsl_bad_arguments(args, needle):
    status, _, stderr = run_main("glsl", *args)
    assert needle in assert_one_line_error(status, stderr)
