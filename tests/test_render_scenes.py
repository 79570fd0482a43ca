"""Built-in scenes, the public arguments of render(), cameras, lights, images and PNG files."""

from __future__ import annotations

import numpy as np
import pytest
from PIL import Image

from specshade import method_names
from specshade.render import (
    MAX_IMAGE_SIDE,
    Camera,
    Light,
    Material,
    Scene,
    energy_normalization,
    load_scene,
    render,
    scene_names,
    sphere_mesh,
    to_srgb8,
    validate_size,
)
from specshade.render.scene import GENERATED_SCENES, SHARED_SCENES, mesh_folder, shared_mesh_names

SMALL = (96, 72)


def assert_sensible(image, min_coverage=0.03):
    linear = image.linear
    assert linear.dtype == np.float32 and linear.shape == (SMALL[1], SMALL[0], 3)
    assert np.all(np.isfinite(linear)) and linear.min() >= 0.0
    assert image.srgb8.dtype == np.uint8 and image.srgb8.shape == linear.shape
    covered = image.info["covered_pixels"] / (SMALL[0] * SMALL[1])
    assert min_coverage < covered < 0.95  # framed: visible, and not cut off
    assert linear.max() > 0.3


@pytest.mark.parametrize("name", GENERATED_SCENES)
def test_generated_scenes_render(name):
    assert_sensible(render(name, "exact", None if name == "spheres" else 32, size=SMALL))


@pytest.mark.parametrize("name", SHARED_SCENES)
def test_shared_mesh_scenes_render(name):
    if name not in shared_mesh_names():
        pytest.skip(
            f"{name} needs the shared mesh folder {mesh_folder()}, which is absent or lacks it"
        )
    assert_sensible(render(name, "pow2-schlick", 64, size=SMALL))


def test_scene_names_list_the_generated_and_shared_scenes():
    names = scene_names()
    assert names[: len(GENERATED_SCENES)] == list(GENERATED_SCENES)
    assert {"teapot", "knot"} <= set(GENERATED_SCENES)
    for name in shared_mesh_names():
        assert name in names


def test_shared_teapot_file_is_teapot_mesh():
    if "teapot-mesh" not in shared_mesh_names():
        pytest.skip(f"teapot.obj is not in the shared mesh folder {mesh_folder()} (absent here)")
    assert shared_mesh_names()["teapot-mesh"].name == "teapot.obj"
    # The file's teapot is cut into 10 x 10 quads per patch; the built-in one into 12 x 12.
    assert load_scene("teapot-mesh").triangle_count == 6320
    assert load_scene("teapot").triangle_count == 9120


def test_view_direction_reframes_a_scene():
    default = load_scene("teapot")
    turned = load_scene("teapot", view_direction=(-1.0, 0.2, 0.3))
    assert default.view_direction == pytest.approx((0.45, 0.45, 1.0))
    np.testing.assert_allclose(turned.view_direction, np.array([-1.0, 0.2, 0.3]) / np.sqrt(1.13))
    eye = np.asarray(turned.framed_camera(4 / 3).eye) - np.asarray(
        turned.framed_camera(4 / 3).target
    )
    np.testing.assert_allclose(eye / np.linalg.norm(eye), turned.view_direction, atol=1e-12)
    first = render(default, "exact", 32, size=SMALL).linear
    second = render(turned, "exact", 32, size=SMALL).linear
    assert not np.array_equal(first, second)
    with pytest.raises(ValueError, match="view direction"):
        load_scene("teapot", view_direction=(0.0, 0.0, 0.0))


PLANE_MATERIAL = Material(diffuse=(0.3, 0.2, 0.1), specular=(1.0, 1.0, 1.0), k_s=0.7)
PLANE_LIGHT = Light.point((0.3, 0.4, 1.2), intensity=1.5)
PLANE_CAMERA = Camera(
    eye=(0.0, -1.5, 2.0), target=(0.0, 0.0, 0.0), up=(0.0, 0.0, 1.0), field_of_view=50.0
)


def plane_scene():
    from specshade.render import make_mesh

    positions = [[-4.0, -4.0, 0.0], [4.0, -4.0, 0.0], [4.0, 4.0, 0.0], [-4.0, 4.0, 0.0]]
    mesh = make_mesh(
        positions, [[0, 1, 2, 3]], normals=[[0.0, 0.0, 1.0]] * 4, material=PLANE_MATERIAL
    )
    return Scene((mesh,), lights=(PLANE_LIGHT,), camera=PLANE_CAMERA, ambient=(0.0, 0.0, 0.0))


def analytic_plane(method, n, size, lobe, **options):
    """The reflection model on the plane z = 0 under each pixel centre, with numpy."""
    from specshade import specular

    width, height = size
    view = PLANE_CAMERA.view_matrix()
    s_x, s_y = PLANE_CAMERA.focal_lengths(width / height)
    x = ((np.arange(width) + 0.5) / width) * 2.0 - 1.0
    y = 1.0 - ((np.arange(height) + 0.5) / height) * 2.0
    xx, yy = np.meshgrid(x, y)
    direction = np.stack([xx / s_x, yy / s_y, -np.ones_like(xx)], axis=-1) @ view[:3, :3]
    direction /= np.linalg.norm(direction, axis=-1, keepdims=True)  # world coordinates
    eye = np.asarray(PLANE_CAMERA.eye)
    point = eye + (-eye[2] / direction[..., 2])[..., None] * direction
    normal = np.array([0.0, 0.0, 1.0])
    to_light = np.asarray(PLANE_LIGHT.vector) - point
    squared = np.sum(to_light**2, axis=-1)
    to_light /= np.sqrt(squared)[..., None]
    to_eye = -direction
    n_dot_l = to_light @ normal
    if lobe == "half-vector":
        half = to_light + to_eye
        t = (half / np.linalg.norm(half, axis=-1, keepdims=True)) @ normal
    else:
        t = np.sum((2.0 * n_dot_l[..., None] * normal - to_light) * to_eye, axis=-1)
    highlight = specular(t, n, method, backend="numpy", **options)
    term = (
        np.asarray(PLANE_MATERIAL.diffuse) * n_dot_l[..., None]
        + PLANE_MATERIAL.k_s * highlight[..., None]
    )
    return PLANE_LIGHT.intensity * term / squared[..., None]


@pytest.mark.parametrize("method", method_names())
@pytest.mark.parametrize("lobe", ["half-vector", "reflected"])
def test_every_method_is_evaluated_inside_the_pixel_loop_as_specular_evaluates_it(method, lobe):
    # On a plane the interpolated normal is exact and the point lies on the plane, off only
    # by the snapping of vertices to 1/256 pixel: the renderer's image and the numpy
    # evaluation of the same lobe agree closely everywhere (lobes with steps, such as the
    # Chebyshev cut-off, may differ on the few pixels sitting on a step).
    size = (64, 48)
    rendered = render(plane_scene(), method, 40, size=size, cosine=lobe).linear.astype(np.float64)
    reference = analytic_plane(method, 40, size, lobe)
    error = np.abs(rendered - reference).max(axis=-1)
    assert np.mean(error > 1e-3) <= 0.002, method
    assert np.median(error) < 2e-5


def test_every_method_renders_a_sphere():
    scene = Scene((sphere_mesh(2),))
    for method in method_names():
        image = render(scene, method, 16, size=(32, 24)).linear
        assert np.all(np.isfinite(image)) and image.max() > 0.3, method


def test_spheres_scene_keeps_its_own_exponents_and_draws_labels():
    image = render("spheres", "exact", None, size=(240, 72))
    assert image.info["exponents"] == [1.0, 4.0, 16.0, 64.0, 256.0]
    # Labels are drawn on the 8-bit image only.
    assert not np.array_equal(image.srgb8, to_srgb8(image.linear))
    forced = render("spheres", "exact", 8, size=(240, 72))
    assert forced.info["exponents"] == image.info["exponents"]


def test_material_without_exponent_needs_n():
    with pytest.raises(ValueError, match="give n"):
        render("sphere", "exact", None, size=SMALL)


def test_unknown_scene_lists_valid_names():
    with pytest.raises(ValueError, match="valid names are: sphere, torus, spheres"):
        load_scene("dodecahedron")


def test_shared_scene_without_folder_names_the_folder(tmp_path, monkeypatch):
    missing = tmp_path / "no-meshes-here"
    monkeypatch.setenv("SPECSHADE_MESHES", str(missing))
    for name in SHARED_SCENES:
        with pytest.raises(ValueError, match="no-meshes-here"):
            load_scene(name)
    assert scene_names() == list(GENERATED_SCENES)
    # The built-in scenes need no folder.
    for name in GENERATED_SCENES:
        assert load_scene(name).triangle_count > 0


def test_a_shared_file_named_like_a_built_in_scene_gets_a_suffix(tmp_path, monkeypatch):
    import trimesh

    trimesh.creation.box().export(tmp_path / "knot.stl")
    monkeypatch.setenv("SPECSHADE_MESHES", str(tmp_path))
    assert "knot-mesh" in scene_names() and scene_names().count("knot") == 1
    assert load_scene("knot-mesh").triangle_count == 12
    assert load_scene("knot").triangle_count == 2 * 1024 * 64


def test_mesh_folder_override_finds_meshes_by_name(tmp_path, monkeypatch):
    import trimesh

    trimesh.creation.box().export(tmp_path / "crate.stl")
    monkeypatch.setenv("SPECSHADE_MESHES", str(tmp_path))
    assert "crate" in scene_names()
    assert load_scene("CRATE").triangle_count == 12


@pytest.mark.parametrize(
    "size",
    [
        (0, 10),
        (10, 0),
        (-4, 10),
        (MAX_IMAGE_SIDE + 1, 10),
        (10, 10**9),
        (10.5, 10),
        ("96", 72),
        (96,),
        None,
        (True, 10),
    ],
)
def test_bad_sizes_raise(size):
    with pytest.raises(ValueError, match="image|size"):
        render("sphere", "exact", 32, size=size)


def test_size_limits_are_inclusive():
    assert validate_size((MAX_IMAGE_SIDE, 1)) == (MAX_IMAGE_SIDE, 1)
    assert validate_size((1.0, 2)) == (1, 2)
    image = render(Scene((sphere_mesh(1),)), "exact", 8, size=(1, 1))
    assert image.linear.shape == (1, 1, 3) and np.all(np.isfinite(image.linear))


@pytest.mark.parametrize(
    "arguments, message",
    [
        ({"method": "phong-ish"}, "unknown method"),
        ({"shading": "toon"}, "shading"),
        ({"cosine": "ward"}, "cosine"),
        ({"method": "lut", "n": 512}, "outside"),
        ({"method": "exact", "n": 0.5}, "outside"),
        ({"method": "exact", "n": float("nan")}, "outside"),
        ({"method": "exact", "squarings": 2}, "does not accept"),
        ({"method": "pow2-schlick", "squarings": 99}, "squarings"),
        ({"camera": "front"}, "Camera"),
        ({"lights": ["sun"]}, "Light"),
    ],
)
def test_bad_render_arguments_raise(arguments, message):
    arguments = {"method": "exact", "n": 32, **arguments}
    with pytest.raises(ValueError, match=message):
        render(Scene((sphere_mesh(1),)), size=(16, 12), **arguments)


@pytest.mark.parametrize(
    "build, message",
    [
        (lambda: Camera(eye=(0, 0, 1), target=(0, 0, 1)), "differ"),
        (lambda: Camera(eye=(0, 0, 1), target=(0, 0, 0), up=(0, 0, 1)), "parallel"),
        (lambda: Camera(field_of_view=0), "field_of_view"),
        (lambda: Camera(field_of_view=180), "field_of_view"),
        (lambda: Camera(eye=(np.nan, 0, 1)), "finite"),
        (lambda: Camera(near=-1), "near"),
        (lambda: Light.directional((0, 0, 0)), "zero vector"),
        (lambda: Light.point((0, 0, 1), intensity=-1), "intensity"),
        (lambda: Light("spot", (0, 0, 1)), "kind"),
        (lambda: Material(diffuse=(1, -1, 0)), "negative"),
        (lambda: Material(exponent=2000), "outside"),
        (lambda: Scene(()), "at least one mesh"),
    ],
)
def test_bad_scene_parts_raise(build, message):
    with pytest.raises(ValueError, match=message):
        build()


@pytest.mark.parametrize("eye", [(0.0, 0.0, 0.0), (0.3, -0.2, 0.5), (0.0, 0.0, 0.9995)])
def test_camera_inside_a_mesh_is_clipped_not_broken(eye):
    scene = Scene((sphere_mesh(3),))
    camera = Camera(eye=eye, target=(0.0, 0.0, -1.0), field_of_view=90.0)
    image = render(scene, "exact", 32, size=SMALL, camera=camera)
    assert np.all(np.isfinite(image.linear))
    # From inside, the two-sided sphere's inner surface fills the view.
    assert image.info["covered_pixels"] == SMALL[0] * SMALL[1]


def test_camera_looking_away_gives_the_background():
    scene = Scene((sphere_mesh(2),), background=(0.1, 0.2, 0.3))
    camera = Camera(eye=(0.0, 0.0, 5.0), target=(0.0, 0.0, 10.0))
    image = render(scene, "exact", 32, size=SMALL, camera=camera)
    assert image.info["screen_triangles"] == 0 and image.info["covered_pixels"] == 0
    np.testing.assert_allclose(
        image.linear, np.broadcast_to([0.1, 0.2, 0.3], image.linear.shape), rtol=1e-6
    )


@pytest.mark.parametrize("name", ["teapot", "knot", "bunny"])
def test_camera_inside_a_mesh_scene(name):
    if name not in GENERATED_SCENES and name not in shared_mesh_names():
        pytest.skip(f"{name} needs the shared mesh folder {mesh_folder()}, which is absent")
    scene = load_scene(name)
    low, high = scene.bounds
    center = 0.5 * (low + high)
    camera = Camera(
        eye=tuple(center), target=tuple(center + [0.0, 0.0, -1.0]), field_of_view=100.0
    )
    image = render(scene, "exact", 32, size=SMALL, camera=camera)
    assert np.all(np.isfinite(image.linear))


def test_energy_normalization_scales_the_highlight():
    assert energy_normalization(64.0, "half-vector") == pytest.approx(72.0 / 8.0)
    assert energy_normalization(64.0, "reflected") == pytest.approx(66.0 / 2.0)
    # A sphere lit and seen head-on: at the centre N.L = N.H = 1, so the normalized highlight
    # is (n + 8)/8 times the plain one.
    scene = Scene(
        (sphere_mesh(4, material=Material(diffuse=(0.0, 0.0, 0.0), k_s=1.0)),),
        lights=(Light.directional((0.0, 0.0, 1.0)),),
        camera=Camera(eye=(0.0, 0.0, 1000.0), field_of_view=0.2),
        ambient=(0.0, 0.0, 0.0),
    )
    plain = render(scene, "exact", 24, size=(9, 9)).linear[4, 4, 0]
    normalized = render(scene, "exact", 24, size=(9, 9), normalize=True).linear[4, 4, 0]
    assert plain == pytest.approx(1.0, abs=1e-4)
    assert normalized == pytest.approx(32.0 / 8.0, rel=1e-3)


def test_no_specular_where_the_light_is_behind_the_surface():
    # A light from behind: N.L <= 0 everywhere visible, so only the ambient term is left.
    material = Material(diffuse=(0.5, 0.5, 0.5), k_s=1.0)
    scene = Scene(
        (sphere_mesh(3, material=material),),
        lights=(Light.directional((0.0, 0.0, -1.0)),),
        camera=Camera(eye=(0.0, 0.0, 50.0), field_of_view=3.0),
        ambient=(0.1, 0.1, 0.1),
    )
    for lobe in ("half-vector", "reflected"):
        image = render(scene, "exact", 1, size=SMALL, cosine=lobe).linear
        covered = image.sum(axis=-1) > 0.0
        assert covered.sum() > 1000
        # The rim (N.L > 0 just past the outline) is not visible from the front.
        np.testing.assert_allclose(image[covered], 0.05, atol=1e-6)


def test_shading_modes_differ_and_agree_in_the_mean():
    scene = Scene((sphere_mesh(2),))
    images = {
        mode: render(scene, "exact", 16, size=SMALL, shading=mode).linear
        for mode in ("flat", "gouraud", "phong")
    }
    assert not np.array_equal(images["flat"], images["phong"])
    assert not np.array_equal(images["gouraud"], images["phong"])
    means = [float(image.mean()) for image in images.values()]
    assert max(means) - min(means) < 0.1 * max(means)


def test_png_is_written_atomically_and_reads_back(tmp_path):
    image = render("sphere", "exact", 32, size=SMALL)
    path = image.save_png(tmp_path / "out" / "sphere.png")
    assert path.exists()
    assert [p.name for p in path.parent.iterdir()] == ["sphere.png"]  # no temporary left
    np.testing.assert_array_equal(np.asarray(Image.open(path)), image.srgb8)


def test_srgb_encoding():
    linear = np.array(
        [[[0.0, 0.0031308, 1.0], [0.5, -1.0, np.nan], [2.0, 0.18, 1e-9]]], dtype=np.float32
    )
    encoded = to_srgb8(linear)
    assert encoded.tolist() == [[[0, 10, 255], [188, 0, 0], [255, 118, 0]]]


def test_explicit_lights_override_the_default_rig():
    scene = load_scene(
        "sphere", lights=[Light.point((0.0, 3.0, 3.0), color=(1.0, 0.0, 0.0), intensity=18.0)]
    )
    image = render(scene, "exact", 32, size=SMALL).linear
    lit = image[..., 0] > 0.2
    assert lit.any()
    assert image[..., 1][lit].max() < 0.2  # only red light, and the material's green is ambient


def test_shared_integer_lobe_constants_are_written_into_the_kernel():
    from specshade.lobes import prepare
    from specshade.render.shading import stack_lobe_constants

    same = [prepare("pow2-schlick", n, squarings=3) for n in (16.0, 64.0, 256.0)]
    function, arrays, literals = stack_lobe_constants(same)
    assert literals == ((1, 3),)
    np.testing.assert_array_equal(arrays[1], [3, 3, 3])
    np.testing.assert_allclose(arrays[0], [p.args[0] for p in same])
    # The policy picks different j for n = 1, 4 and 64: no literal, one array per material.
    mixed = [prepare("pow2-schlick", n) for n in (1.0, 4.0, 64.0)]
    _, arrays, literals = stack_lobe_constants(mixed)
    assert literals == ()
    np.testing.assert_array_equal(arrays[1], [p.args[1] for p in mixed])
