"""Meshes: formats, polygons, normals with creases, welding, materials, and bad files."""

from __future__ import annotations

import numpy as np
import pytest

from specshade.render import load_mesh_file, load_scene, make_mesh, render, smooth_normals
from specshade.render.scene import mesh_folder

CUBE_POSITIONS = np.array(
    [[0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0], [0, 0, 1], [1, 0, 1], [1, 1, 1], [0, 1, 1]],
    dtype=np.float64,
)
# Quads, counter-clockwise seen from outside.
CUBE_QUADS = [
    [0, 3, 2, 1],
    [4, 5, 6, 7],
    [0, 1, 5, 4],
    [2, 3, 7, 6],
    [1, 2, 6, 5],
    [0, 4, 7, 3],
]


def cube_triangles():
    return np.array([[q[0], q[i], q[i + 1]] for q in CUBE_QUADS for i in (1, 2)])


def write_obj(path, positions, faces, normals=None, extra=""):
    lines = [extra] if extra else []
    lines += [f"v {x:.17g} {y:.17g} {z:.17g}" for x, y, z in positions]
    if normals is not None:
        lines += [f"vn {x:.17g} {y:.17g} {z:.17g}" for x, y, z in normals]
        lines += ["f " + " ".join(f"{i + 1}//{i + 1}" for i in face) for face in faces]
    else:
        lines += ["f " + " ".join(str(i + 1) for i in face) for face in faces]
    path.write_text("\n".join(lines) + "\n")
    return path


def unwelded_cube():
    """Each triangle with its own three vertices, as an STL file stores them."""
    triangles = cube_triangles()
    return CUBE_POSITIONS[triangles].reshape(-1, 3), np.arange(triangles.size).reshape(-1, 3)


# ---------------------------------------------------------------------------------------------
# Normals


def test_crease_angle_keeps_cube_edges_sharp():
    positions, triangles = unwelded_cube()
    welded_positions, welded_triangles, normals, collapsed = smooth_normals(
        positions, triangles, 60.0
    )
    assert collapsed == 0
    # Welded to 8 corners, then split once per face around each corner: 8 x 3 vertices.
    assert len(welded_positions) == 24
    np.testing.assert_allclose(np.abs(normals).max(axis=1), 1.0)
    np.testing.assert_allclose(np.sort(np.abs(normals), axis=1)[:, :2], 0.0, atol=1e-15)
    # Every vertex normal is its triangle's face normal.
    a, b, c = (welded_positions[welded_triangles[:, i]] for i in range(3))
    face = np.cross(b - a, c - a)
    face /= np.linalg.norm(face, axis=1, keepdims=True)
    for corner in range(3):
        np.testing.assert_allclose(normals[welded_triangles[:, corner]], face, atol=1e-12)


def test_crease_angle_180_smooths_everything():
    positions, triangles = unwelded_cube()
    welded_positions, _, normals, _ = smooth_normals(positions, triangles, 180.0)
    assert len(welded_positions) == 8
    # Angle weighting gives each corner of a cube the diagonal direction.
    expected = (welded_positions - 0.5) / np.linalg.norm(
        welded_positions - 0.5, axis=1, keepdims=True
    )
    np.testing.assert_allclose(normals, expected, atol=1e-12)


def test_area_weighting_differs_from_angle_weighting_on_a_cube():
    positions, triangles = unwelded_cube()
    _, _, by_angle, _ = smooth_normals(positions, triangles, 180.0, "angle")
    _, _, by_area, _ = smooth_normals(positions, triangles, 180.0, "area")
    assert np.all(np.isfinite(by_area))
    np.testing.assert_allclose(np.linalg.norm(by_area, axis=1), 1.0)
    assert not np.allclose(by_angle, by_area)


def test_welding_removes_seams_of_duplicated_vertices():
    # A cylinder cut into two halves whose seam vertices are duplicated, like the teapot's
    # patches: after welding the seam has one normal per position, the radial one.
    segments, rings = 24, 6
    angle = np.linspace(0.0, 2.0 * np.pi, segments + 1)
    halves = [angle[: segments // 2 + 1], angle[segments // 2 :]]
    positions, triangles = [], []
    for half in halves:
        start = len(positions)
        for z in np.linspace(0.0, 1.0, rings):
            positions += [(np.cos(a), np.sin(a), z) for a in half]
        columns = len(half)
        for r in range(rings - 1):
            for c in range(columns - 1):
                i = start + r * columns + c
                triangles += [(i, i + 1, i + columns + 1), (i, i + columns + 1, i + columns)]
    positions = np.array(positions)
    triangles = np.array(triangles)
    mesh = make_mesh(positions, triangles)
    radial = mesh.positions[:, :2] / np.linalg.norm(mesh.positions[:, :2], axis=1, keepdims=True)
    # Interior rows: exactly radial by symmetry; the rims tilt a little (open ends).
    rows = (mesh.positions[:, 2] > 0.01) & (mesh.positions[:, 2] < 0.99)
    np.testing.assert_allclose(mesh.normals[rows, :2], radial[rows], atol=1e-12)
    assert len(mesh.positions) == segments * rings  # the duplicated seam vertices are merged


def test_file_normals_are_used_when_present(tmp_path):
    normals = CUBE_POSITIONS - 0.5
    path = write_obj(tmp_path / "cube.obj", CUBE_POSITIONS, CUBE_QUADS, normals=normals)
    (mesh,) = load_mesh_file(path)
    expected = (mesh.positions - 0.5) / np.linalg.norm(mesh.positions - 0.5, axis=1, keepdims=True)
    np.testing.assert_allclose(mesh.normals, expected, atol=1e-12)
    (computed,) = load_mesh_file(path, normals="compute")
    assert len(computed.positions) == 24  # crease at every cube edge
    with pytest.raises(ValueError, match="no vertex normals"):
        load_mesh_file(
            write_obj(tmp_path / "plain.obj", CUBE_POSITIONS, CUBE_QUADS), normals="file"
        )


# ---------------------------------------------------------------------------------------------
# Formats and polygons


def test_quads_and_ngons_are_triangulated(tmp_path):
    positions = [
        [0, 0, 0],
        [1, 0, 0],
        [1.5, 0.8, 0],
        [0.5, 1.4, 0],
        [-0.5, 0.8, 0],
        [2, 0, 0],
        [2, 1, 0],
    ]
    faces = [[0, 1, 2, 3, 4], [1, 5, 6, 2]]
    (mesh,) = load_mesh_file(write_obj(tmp_path / "polygons.obj", positions, faces))
    assert len(mesh.triangles) == 3 + 2
    area = (
        0.5
        * np.linalg.norm(
            np.cross(
                mesh.positions[mesh.triangles[:, 1]] - mesh.positions[mesh.triangles[:, 0]],
                mesh.positions[mesh.triangles[:, 2]] - mesh.positions[mesh.triangles[:, 0]],
            ),
            axis=1,
        ).sum()
    )

    def shoelace(face):
        xy = np.asarray(positions, dtype=np.float64)[face, :2]
        return 0.5 * abs(
            np.sum(xy[:, 0] * np.roll(xy[:, 1], -1) - np.roll(xy[:, 0], -1) * xy[:, 1])
        )

    assert area == pytest.approx(shoelace(faces[0]) + shoelace(faces[1]))
    np.testing.assert_allclose(mesh.normals, np.tile([0.0, 0.0, 1.0], (len(mesh.normals), 1)))
    # make_mesh takes polygon lists directly, too.
    assert len(make_mesh(positions, faces).triangles) == 5


@pytest.mark.parametrize("extension", ["ply", "stl", "glb", "obj"])
def test_formats_load_and_render(tmp_path, extension):
    import trimesh

    source = trimesh.creation.icosphere(subdivisions=2)
    path = tmp_path / f"ball.{extension}"
    source.export(path)
    scene = load_scene(path)
    assert scene.triangle_count == len(source.faces)
    mesh = scene.meshes[0]
    # Computed or stored, the normals of a sphere point outwards.
    assert np.all(np.sum(mesh.normals * mesh.positions, axis=1) > 0.9)
    image = render(scene, "exact", 32, size=(48, 36))
    assert np.all(np.isfinite(image.linear)) and image.linear.max() > 0.2


def test_mtl_material_and_exponent_mapping(tmp_path):
    (tmp_path / "shiny.mtl").write_text(
        "newmtl red\nKd 0.8 0.1 0.1\nKs 0.5 0.5 0.5\nNs 250\n"
        "newmtl blue\nKd 0.1 0.1 0.8\nNs 5000\n"
        "newmtl dull\nKd 0.5 0.5 0.5\nNs 0\n"
    )
    lines = ["mtllib shiny.mtl"]
    lines += [f"v {x} {y} {z}" for x, y, z in CUBE_POSITIONS]
    for name, quads in (
        ("red", CUBE_QUADS[:2]),
        ("blue", CUBE_QUADS[2:4]),
        ("dull", CUBE_QUADS[4:]),
    ):
        lines.append(f"usemtl {name}")
        lines += ["f " + " ".join(str(i + 1) for i in q) for q in quads]
    (tmp_path / "cube.obj").write_text("\n".join(lines) + "\n")
    meshes = {mesh.material.name: mesh.material for mesh in load_mesh_file(tmp_path / "cube.obj")}
    assert set(meshes) == {"red", "blue", "dull"}
    assert meshes["red"].diffuse == pytest.approx((0.8, 0.1, 0.1))
    assert meshes["red"].specular == pytest.approx((0.5, 0.5, 0.5)) and meshes["red"].k_s == 1.0
    assert meshes["red"].exponent == 250.0
    assert meshes["blue"].exponent == 1024.0  # clamped to the lobe library's range
    assert meshes["dull"].exponent == 1.0
    image = render(load_scene(tmp_path / "cube.obj"), "exact", None, size=(48, 36))
    assert np.all(np.isfinite(image.linear))


def test_zero_area_triangles_are_dropped():
    positions = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0], [2, 0, 0]], dtype=np.float64)
    triangles = np.array([[0, 1, 2], [0, 0, 1], [0, 1, 3], [1, 2, 2]])
    mesh = make_mesh(positions, triangles, normals=np.tile([0.0, 0.0, 1.0], (4, 1)))
    assert len(mesh.triangles) == 1 and mesh.dropped_triangles == 3
    computed = make_mesh(positions, triangles)
    assert len(computed.triangles) == 1 and computed.dropped_triangles == 3


# ---------------------------------------------------------------------------------------------
# Bad input


@pytest.mark.parametrize(
    "positions, triangles, message",
    [
        ([[0, 0, 0], [1, 0, 0], [np.nan, 1, 0]], [[0, 1, 2]], "NaN or infinite"),
        ([[0, 0, 0], [1, 0, 0], [0, np.inf, 0]], [[0, 1, 2]], "NaN or infinite"),
        ([[0, 0, 0], [1, 0, 0], [0, 1, 0]], [[0, 1, 3]], "face indices must lie in"),
        ([[0, 0, 0], [1, 0, 0], [0, 1, 0]], [[0, -1, 2]], "face indices must lie in"),
        ([[0, 0, 0], [1, 0, 0], [0, 1, 0]], np.zeros((0, 3), dtype=int), "no faces"),
        ([[0, 0, 0], [1, 0, 0]], [[0, 1, 1]], "empty"),
        ([[0, 0, 0], [1, 0, 0], [2, 0, 0]], [[0, 1, 2]], "no triangle of nonzero area"),
        ([[0, 0], [1, 0], [0, 1]], [[0, 1, 2]], "shape"),
        ([[0, 0, 0], [1, 0, 0], [0, 1, 0]], [[0.5, 1, 2]], "integers"),
        ([[0, 0, 0], [1e200, 0, 0], [0, 1, 0]], [[0, 1, 2]], "too large"),
    ],
)
def test_bad_arrays_raise(positions, triangles, message):
    with pytest.raises(ValueError, match=message):
        make_mesh(positions, triangles)


def test_non_finite_normals_raise():
    with pytest.raises(ValueError, match="normals"):
        make_mesh(CUBE_POSITIONS, cube_triangles(), normals=np.full((8, 3), np.nan))


@pytest.mark.parametrize(
    "name, content, message",
    [
        ("nan.obj", "v 0 0 0\nv 1 0 0\nv nan 1 0\nf 1 2 3\n", "NaN or infinite"),
        ("inf.obj", "v 0 0 0\nv 1 0 0\nv inf 1 0\nf 1 2 3\n", "NaN or infinite"),
        ("range.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 9\n", "face index 9 is out of range"),
        ("points.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\n", "holds no triangles"),
        ("flat.obj", "v 0 0 0\nv 1 0 0\nv 2 0 0\nf 1 2 3\n", "no triangle of nonzero area"),
        ("empty.obj", "", "is empty"),
        ("empty.stl", "solid nothing\nendsolid nothing\n", "holds no triangles"),
        ("junk.ply", "this is not a ply file\n\x00\x01", "cannot read mesh file"),
    ],
)
def test_bad_files_raise(tmp_path, name, content, message):
    path = tmp_path / name
    path.write_text(content)
    with pytest.raises(ValueError, match=message):
        load_scene(path)


def test_missing_and_unreadable_paths_raise(tmp_path):
    with pytest.raises(ValueError, match="not found"):
        load_scene(tmp_path / "nowhere.obj")
    folder = tmp_path / "folder.obj"
    folder.mkdir()
    with pytest.raises(ValueError, match="directory"):
        load_scene(folder)
    binary = tmp_path / "noise.glb"
    binary.write_bytes(bytes(range(256)) * 4)
    with pytest.raises(ValueError, match="cannot read mesh file"):
        load_scene(binary)


@pytest.mark.skipif(
    not (mesh_folder() / "teapot.obj").is_file(), reason=f"teapot.obj is not in {mesh_folder()}"
)
def test_teapot_is_welded_before_its_normals_are_computed():
    (teapot,) = load_mesh_file(mesh_folder() / "teapot.obj")
    # 3644 vertices in the file, 3241 distinct positions; creases split only a few.
    unique_positions = len(np.unique(teapot.positions, axis=0))
    assert unique_positions <= 3241
    assert len(teapot.positions) < 3644
    # Where the body's seam vertices were merged, one position carries one smooth normal
    # unless a crease runs through it: most positions have exactly one normal.
    _, counts = np.unique(teapot.positions, axis=0, return_counts=True)
    assert np.mean(counts == 1) > 0.9


def test_glb_nodes_are_placed_and_mirrored_nodes_keep_their_fronts(tmp_path):
    import trimesh

    ball = trimesh.creation.icosphere(subdivisions=1)
    ball.visual = trimesh.visual.TextureVisuals(
        material=trimesh.visual.material.PBRMaterial(
            baseColorFactor=[200, 50, 50, 255], roughnessFactor=0.5
        )
    )
    scene = trimesh.Scene()
    scene.add_geometry(
        ball, node_name="left", transform=trimesh.transformations.translation_matrix([-2, 0, 0])
    )
    mirror = np.diag([-1.0, 1.0, 1.0, 1.0])
    mirror[0, 3] = 2.0
    scene.add_geometry(ball.copy(), node_name="right", transform=mirror)
    scene.export(tmp_path / "two.glb")
    meshes = load_mesh_file(tmp_path / "two.glb")
    centers = sorted(round(float(mesh.positions[:, 0].mean()), 6) for mesh in meshes)
    assert centers == [-2.0, 2.0]
    for mesh in meshes:
        center = mesh.positions.mean(axis=0)
        a, b, c = (mesh.positions[mesh.triangles[:, i]] for i in range(3))
        assert np.all(np.sum(np.cross(b - a, c - a) * (a - center), axis=1) > 0)  # outward fronts
        assert np.all(np.sum(mesh.normals * (mesh.positions - center), axis=1) > 0)
        # Roughness 0.5: alpha = 0.25, n = 2 / alpha**2 - 2 = 30.
        assert mesh.material.exponent == pytest.approx(30.0)
        assert mesh.material.diffuse == pytest.approx((200 / 255, 50 / 255, 50 / 255))
