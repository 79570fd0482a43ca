r"""The OpenGL renderer against the software renderer, scene by scene, and its arguments.

Tolerance, and why
------------------
Both renderers draw the same triangles from the same camera with the same reflection model
and the same lobe formula; what differs is expected to be small and local:

* rasterization: both sample pixel centres after snapping vertices to 1/256 pixel, but
  the software renderer snaps float64 positions and the driver float32 ones, and their
  fill rules break exact ties differently (the driver's top-left rule is stated for y up).
  A pixel whose centre lies within that rounding of an edge may be owned by another
  triangle: harmless between neighbours of one smooth surface (their shading agrees), a
  full colour step at a silhouette, where one image shows the background or the surface
  behind and the other the surface in front. Depths within float32 rounding of each other
  (a lid resting on a rim) may also resolve differently.
* arithmetic: float32 in the driver against float64 in the software renderer, and the
  driver interpolates varyings from its own (unsnapped) vertex positions: a few units in the
  6th digit of the linear colour, up to $4 \cdot 10^{-3}$ in sRGB where a sharp highlight
  (n = 64 to 256 over a few pixels) turns that into a steep slope.

So: at least 99.9 % of the pixels within 2/255 in 8-bit sRGB (measured at 160 x 120 on
llvmpipe: 100 % for sphere, torus, spheres, bunny and spot, 99.995 % for teapot, knot and
teapot-mesh (1 pixel each) and 99.990 % for suzanne (2 pixels), within 1/255 elsewhere but
for one more teapot pixel), a mean difference in sRGB under $2 \cdot 10^{-4}$ (measured at
most $3 \cdot 10^{-5}$), and the same covered pixels to within 0.1 % (measured: identical).
"""

from __future__ import annotations

import os
import sys

import numpy as np
import pytest

from specshade import method_names
from specshade.gl import gl_available
from specshade.render import Camera, Light, Material, RenderResult, Scene, render, sphere_mesh
from specshade.render.scene import GENERATED_SCENES, SHARED_SCENES, shared_mesh_names

pytestmark = pytest.mark.slow  # the OpenGL driver (Mesa's llvmpipe)

SIZE = (160, 120)
WITHIN = 2  # 8-bit steps
MIN_SHARE_WITHIN = 0.999
MAX_MEAN_SRGB = 2e-4
MAX_COVERAGE_SHARE = 0.001


def require_gl():
    """Skip where OpenGL is unavailable, except in CI, where the GL tests must run."""
    available, reason = gl_available()
    if not available:
        if os.environ.get("CI"):
            pytest.fail(f"OpenGL must be available in CI: {reason}")
        pytest.skip(reason)


def gl_render(*args, **kwargs):
    require_gl()
    from specshade.render.gl_renderer import render as render_gl

    return render_gl(*args, **kwargs)


GL_ONLY = ("one_minus_t", "arccos")


def assert_matches_software(scene, method, n, **kwargs):
    software = render(
        scene, method, n, SIZE, **{k: v for k, v in kwargs.items() if k not in GL_ONLY}
    )
    kwargs.setdefault("camera", software.camera)
    image = gl_render(scene, method, n, SIZE, **kwargs)
    assert isinstance(image, RenderResult)
    assert image.linear.dtype == np.float32 and image.linear.shape == software.linear.shape
    assert np.all(np.isfinite(image.linear))
    steps = np.abs(image.srgb8.astype(int) - software.srgb8.astype(int)).max(axis=2)
    share_within = float(np.mean(steps <= WITHIN))
    mean_srgb = float(np.abs(image.srgb.astype(np.float64) - software.srgb).mean())
    coverage = abs(image.info["covered_pixels"] - software.info["covered_pixels"])
    where = np.argwhere(steps > WITHIN)[:5].tolist()
    assert share_within >= MIN_SHARE_WITHIN, (share_within, where)
    assert mean_srgb <= MAX_MEAN_SRGB, mean_srgb
    assert coverage <= MAX_COVERAGE_SHARE * SIZE[0] * SIZE[1], coverage
    return software, image


@pytest.mark.parametrize("name", GENERATED_SCENES + SHARED_SCENES)
def test_scene_matches_the_software_renderer(name):
    if name in SHARED_SCENES and name not in shared_mesh_names():
        pytest.skip(f"{name} needs the shared mesh folder, which is absent here")
    assert_matches_software(name, "pow2-schlick", None if name == "spheres" else 64)


@pytest.mark.parametrize("method", method_names())
def test_every_method_matches_the_software_renderer(method):
    assert_matches_software("sphere", method, 200)


@pytest.mark.parametrize("shading", ["flat", "gouraud", "phong"])
@pytest.mark.parametrize("cosine", ["half-vector", "reflected"])
def test_shading_and_lobes_match_the_software_renderer(shading, cosine):
    assert_matches_software("torus", "exact", 64, shading=shading, cosine=cosine)


def test_normalization_matches_the_software_renderer():
    assert_matches_software("spheres", "scaled-schlick", None, normalize=True)
    assert_matches_software("torus", "exact", 32, normalize=True, cosine="reflected")


def test_culling_matches_the_software_renderer():
    software, image = assert_matches_software("teapot", "exact", 64, cull_back_faces=True)
    assert image.info["cull_back_faces"] is True


def test_table_per_material_matches_the_software_renderer():
    # Five materials, five exponents: five programs, each with its own table texture.
    assert_matches_software("spheres", "lut", None, interpolation="nearest")


def test_camera_inside_a_mesh_matches_the_software_renderer():
    camera = Camera(eye=(0.1, 0.2, 0.3), target=(1.0, 0.5, -2.0), field_of_view=70.0)
    software, image = assert_matches_software("sphere", "exact", 8, camera=camera)
    assert image.info["covered_pixels"] == SIZE[0] * SIZE[1]


def test_cross_form_matches_the_software_renderer():
    assert_matches_software("torus", "pow2-schlick", 128, one_minus_t="cross")
    assert_matches_software("torus", "kuijk-blake", 16, one_minus_t="cross", cosine="reflected")


def test_lights_materials_and_orientation():
    # An object in the upper left only: the image must come back top row first.
    material = Material(diffuse=(0.2, 0.5, 0.3), specular=(1.0, 0.8, 0.6), k_s=0.9)
    lights = (
        Light.directional((0.3, 0.8, 0.6), color=(1.0, 0.9, 0.8), intensity=0.7),
        Light.point((-2.0, 3.0, 4.0), color=(0.6, 0.7, 1.0), intensity=20.0),
        Light.point((0.0, 0.0, 0.0), intensity=5.0),  # inside the sphere: lights nothing
    )
    scene = Scene(
        (sphere_mesh(4, (-1.2, 0.8, 0.0), 0.6, material),),
        lights=lights,
        camera=Camera(eye=(0.0, 0.0, 6.0), field_of_view=40.0),
        ambient=(0.05, 0.02, 0.01),
        background=(0.1, 0.2, 0.3),
    )
    software, image = assert_matches_software(scene, "pow2-linear", 48)
    height = SIZE[1]
    covered = np.any(image.linear != np.float32([0.1, 0.2, 0.3]), axis=2)
    assert covered[: height // 2].any() and not covered[height // 2 :].any()
    np.testing.assert_allclose(image.linear[-1, -1], [0.1, 0.2, 0.3], rtol=1e-6)


def test_labels_and_info():
    image = gl_render("spheres", "exact", None, SIZE)
    software = render("spheres", "exact", None, SIZE)
    assert image.labels == software.labels and image.labels
    assert image.srgb8.shape == (SIZE[1], SIZE[0], 3)
    info = image.info
    assert info["backend"] == "gl" and info["renderer"]
    assert info["exponents"] == [1.0, 4.0, 16.0, 64.0, 256.0]
    assert info["method"] == "exact" and info["size"] == SIZE
    assert set(info["seconds"]) >= {"prepare", "set_up", "draw", "read_back", "total"}


def test_png_is_written(tmp_path):
    image = gl_render("torus", "schlick", 16, (64, 48))
    path = image.save_png(tmp_path / "torus.png")
    from PIL import Image

    with Image.open(path) as png:
        assert png.size == (64, 48)


def test_frame_benchmark_returns_frame_times():
    require_gl()
    from specshade.render.gl_benchmark import gl_frame_benchmark

    for read_back in (False, True):
        times = gl_frame_benchmark(
            "sphere", "exact", 64, (64, 48), repeats=3, warmup=1, read_back=read_back
        )
        assert 0.0 < times["min"] <= times["median"] <= times["max"]
        assert times["repeats"] == 3 and times["read_back"] is read_back
        assert times["size"] == (64, 48) and times["set_up"] >= 0.0
    with pytest.raises(ValueError):
        gl_frame_benchmark("sphere", "exact", 64, (64, 48), repeats=0)


# ---------------------------------------------------------------------------------------------
# Bad arguments fail before any shader is compiled: these run without a GL driver.


BAD_RENDERS = [
    (("sphere", "nope", 64), {}),
    (("sphere", "exact", 0.5), {}),
    (("sphere", "exact", float("nan")), {}),
    (("sphere", "lut", 300), {}),
    (("sphere", "exact", 64, (0, 10)), {}),
    (("sphere", "exact", 64, (10.5, 10)), {}),
    (("sphere", "exact", 64, SIZE, "smooth"), {}),
    (("sphere", "exact", 64, SIZE, "phong", "ward"), {}),
    (("sphere", "schlick", 64), {"terms": 3}),
    (("sphere", "taylor", 64), {"terms": 0}),
    (("sphere", "taylor", 64), {"arccos": "fast"}),
    (("sphere", "exact", 64), {"one_minus_t": "sideways"}),
    (("no-such-scene", "exact", 64), {}),
    (("sphere", "exact", 64), {"camera": "front"}),
    (("sphere", "exact", 64), {"lights": ["sun"]}),
    (("sphere", "exact", 64), {"lights": [Light.directional((0, 0, 1))] * 17}),
    (("spheres", "exact", None), {"normalize": True, "k": 2}),
    ((Scene((sphere_mesh(1),)), "exact", None), {}),
]


@pytest.mark.parametrize("args, kwargs", BAD_RENDERS)
def test_bad_arguments_fail_before_any_shader(monkeypatch, args, kwargs):
    from specshade.render import gl_renderer as renderer

    def no_context():
        raise AssertionError("a GL context was requested before the arguments were checked")

    monkeypatch.setattr(renderer, "current_gl_context", no_context)
    with pytest.raises(ValueError):
        renderer.render(*args, **kwargs)


def test_missing_moderngl_is_named(monkeypatch):
    from specshade.gl import context

    monkeypatch.setitem(sys.modules, "moderngl", None)
    with pytest.raises(context.GLUnavailableError, match="moderngl"):
        context._create()


def test_missing_system_libraries_are_named(monkeypatch):
    from specshade.gl import context

    real = context.ctypes.CDLL

    def without_egl(name, *args, **kwargs):
        if "EGL" in name:
            raise OSError(f"{name}: cannot open shared object file")
        return real(name, *args, **kwargs)

    monkeypatch.setattr(context.ctypes, "CDLL", without_egl)
    message = context._diagnose(RuntimeError("eglGetDisplay failed"))
    assert "libEGL.so.1" in message and "libegl1" in message
    assert issubclass(context.GLUnavailableError, RuntimeError)


def test_failure_is_remembered_and_reported(monkeypatch):
    from specshade.gl import context

    monkeypatch.setitem(context._STATE, "context", None)
    monkeypatch.setitem(context._STATE, "error", None)
    monkeypatch.setitem(sys.modules, "moderngl", None)
    available, reason = context.gl_available()
    assert available is False and "moderngl" in reason
    monkeypatch.delitem(sys.modules, "moderngl")
    with pytest.raises(context.GLUnavailableError, match="moderngl"):
        context.gl_context()  # remembered: not retried


def test_a_materials_own_exponent_outside_the_methods_range_names_the_material(monkeypatch):
    """As in the software renderer: an exponent of the scene's own (here 300, above the
    table's range) is named with its material, before any GL context is asked for."""
    from specshade.render import gl_renderer as renderer

    def no_context():
        raise AssertionError("a GL context was requested before the arguments were checked")

    monkeypatch.setattr(renderer, "current_gl_context", no_context)
    scene = Scene((sphere_mesh(1),)).with_material(Material(exponent=300, name="varnish"))
    with pytest.raises(ValueError) as info:
        renderer.render(scene, "lut", 64, size=(16, 12))
    for fragment in ("'varnish'", "n = 300", "[1, 256]", "'lut'"):
        assert fragment in str(info.value), str(info.value)
