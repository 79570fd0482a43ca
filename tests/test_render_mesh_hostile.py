"""Mesh files and arrays that are broken, odd or hostile: each gets the right geometry or a
ValueError that names the file and the problem."""

from __future__ import annotations

import json
import os
import socket
import struct
import sys
import threading
import tomllib
from pathlib import Path

import numpy as np
import pytest
import trimesh

from specshade.render import load_mesh_file, make_mesh, render, smooth_normals
from specshade.render.mesh import MESH_EXTENSIONS, consistent_winding, weld
from specshade.render.scene import Scene, load_scene, mesh_folder

TRIANGLE = "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n"
SQUARE_POSITIONS = [(0.0, 0.0, 0.0), (1.0, 0.0, 0.0), (1.0, 1.0, 0.0), (0.0, 1.0, 0.0)]
SQUARE_OBJ = "".join(f"v {x} {y} {z}\n" for x, y, z in SQUARE_POSITIONS) + "f 1 2 3\nf 1 3 4\n"
REPOSITORY = Path(__file__).resolve().parents[1]


def write(path: Path, content) -> Path:
    path.write_bytes(content if isinstance(content, bytes) else content.encode())
    return path


def raises_naming(path: Path, *fragments):
    """``pytest.raises`` for a ValueError whose message names ``path`` and each fragment."""

    class Check:
        def __enter__(self):
            self.context = pytest.raises(ValueError)
            self.info = self.context.__enter__()
            return self.info

        def __exit__(self, *exc):
            handled = self.context.__exit__(*exc)
            message = str(self.info.value)
            assert str(path) in message, message
            for fragment in fragments:
                assert fragment in message, f"{fragment!r} not in {message!r}"
            return handled

    return Check()


def sorted_rows(*arrays):
    """Rows of the arrays side by side, in lexicographic order (compares meshes by position)."""
    rows = np.concatenate(arrays, axis=1)
    return rows[np.lexsort(rows.T[::-1])]


def glb_bytes(document: dict, binary: bytes = b"") -> bytes:
    """A GLB container around a glTF JSON document (and an optional binary chunk)."""
    text = json.dumps(document).encode()
    text += b" " * (-len(text) % 4)
    chunks = struct.pack("<I4s", len(text), b"JSON") + text
    if binary:
        binary += b"\0" * (-len(binary) % 4)
        chunks += struct.pack("<I4s", len(binary), b"BIN\0") + binary
    return struct.pack("<4sII", b"glTF", 2, 12 + len(chunks)) + chunks


def icosphere_obj(path: Path, triangles: np.ndarray, vertices: np.ndarray) -> Path:
    lines = [f"v {x:.17g} {y:.17g} {z:.17g}" for x, y, z in vertices]
    lines += [f"f {a + 1} {b + 1} {c + 1}" for a, b, c in triangles]
    return write(path, "\n".join(lines) + "\n")


# ---------------------------------------------------------------------------------------------
# Encodings


def test_the_loader_dependencies_are_declared():
    # trimesh decodes non-UTF-8 text through charset_normalizer, the loader decodes OBJ text
    # with it and welds with scipy: each must be a declared dependency, not a lucky install.
    declared = tomllib.loads((REPOSITORY / "pyproject.toml").read_text())["project"]
    names = {
        entry.split(">")[0].split("=")[0].split("<")[0].strip().lower()
        for entry in declared["dependencies"]
    }
    assert {"trimesh", "charset-normalizer", "scipy", "numpy"} <= names


@pytest.mark.parametrize(
    "encoding, comment",
    [
        ("latin-1", "# exporté par un modeleur, ©, ½\n"),
        ("cp1252", "# \u201cquoted\u201d \u2013 \u20ac\n"),
    ],
)
def test_a_non_utf8_comment_does_not_stop_a_file(tmp_path, encoding, comment):
    data = comment.encode(encoding)
    with pytest.raises(UnicodeDecodeError):
        data.decode("utf-8")  # the case at hand: not UTF-8
    path = write(tmp_path / "square.obj", data + SQUARE_OBJ.encode() + data)
    (mesh,) = load_mesh_file(path)
    np.testing.assert_array_equal(sorted_rows(mesh.positions), sorted_rows(SQUARE_POSITIONS))
    assert len(mesh.triangles) == 2


@pytest.mark.parametrize("encoding", ["utf-8-sig", "utf-16", "utf-16-be", "utf-32"])
def test_a_byte_order_mark_keeps_the_first_vertex(tmp_path, encoding):
    text = SQUARE_OBJ if encoding in ("utf-8-sig", "utf-16", "utf-32") else "\ufeff" + SQUARE_OBJ
    path = write(tmp_path / "square.obj", text.encode(encoding))
    assert path.read_bytes()[:2] in (b"\xef\xbb", b"\xff\xfe", b"\xfe\xff")
    (mesh,) = load_mesh_file(path)
    # All four vertices and both triangles: the mark did not swallow the first "v".
    np.testing.assert_array_equal(sorted_rows(mesh.positions), sorted_rows(SQUARE_POSITIONS))
    assert len(mesh.triangles) == 2


@pytest.mark.parametrize("extension", [e.lstrip(".") for e in MESH_EXTENSIONS])
@pytest.mark.parametrize("seed", [0, 1, 2])
def test_random_bytes_are_not_a_valid_file_of_their_extension(tmp_path, extension, seed):
    path = write(tmp_path / f"noise.{extension}", np.random.default_rng(seed).bytes(3000))
    label = {"gltf": "glTF"}.get(extension, extension.upper())
    with raises_naming(path, f"it is not a valid {label} file"):
        load_mesh_file(path)


@pytest.mark.parametrize(
    "content, problem",
    [
        (b"v 0 0 0\nv 1 0 0\x00\x01\nv 0 1 0\nf 1 2 3\n", "binary data (U+0000 on line 2)"),
        (b"<html><body>404 not found</body></html>\n", "line 1 starts with '<html><body>404'"),
        (b"ply\nformat ascii 1.0\nend_header\n", "line 1 starts with 'ply'"),
        (b"solid cube\nendsolid cube\n", "line 1 starts with 'solid'"),
    ],
)
def test_text_that_is_no_obj_is_refused(tmp_path, content, problem):
    path = write(tmp_path / "wrong.obj", content)
    with raises_naming(path, "it is not a valid OBJ file", problem):
        load_mesh_file(path)


# ---------------------------------------------------------------------------------------------
# The caller's arrays


@pytest.mark.parametrize("with_normals", [False, True])
@pytest.mark.parametrize("unused_vertex", [False, True])
@pytest.mark.parametrize(
    "position_dtype, index_dtype", [(np.float64, np.int64), (np.float32, np.int32)]
)
def test_make_mesh_never_modifies_the_callers_arrays(
    with_normals, unused_vertex, position_dtype, index_dtype
):
    extra = [(5.0, 5.0, 5.0)] if unused_vertex else []
    positions = np.array(SQUARE_POSITIONS + extra, dtype=position_dtype)
    triangles = np.array([[0, 1, 2], [0, 2, 3]], dtype=index_dtype)
    normals = np.array([(0, 0, 1.0)] * len(positions), dtype=position_dtype)
    normals = normals if with_normals else None
    originals = [a.copy() for a in (positions, triangles, normals) if a is not None]
    mesh = make_mesh(positions, triangles, normals)
    for array, original in zip(
        [a for a in (positions, triangles, normals) if a is not None], originals
    ):
        assert array.flags.writeable
        np.testing.assert_array_equal(array, original)
        assert not any(
            np.shares_memory(array, held)
            for held in (mesh.positions, mesh.triangles, mesh.normals)
        )
    for held in (mesh.positions, mesh.triangles, mesh.normals):
        assert not held.flags.writeable
    # Changing the caller's arrays afterwards changes nothing in the mesh.
    before = [held.copy() for held in (mesh.positions, mesh.triangles, mesh.normals)]
    positions[:] = 7
    triangles[:] = 0
    if normals is not None:
        normals[:] = 1
    for held, copy in zip((mesh.positions, mesh.triangles, mesh.normals), before):
        np.testing.assert_array_equal(held, copy)


def test_make_mesh_leaves_polygon_lists_and_smooth_normals_inputs_alone():
    faces = [[0, 1, 2, 3]]
    make_mesh(SQUARE_POSITIONS, faces)
    assert faces == [[0, 1, 2, 3]]
    positions = np.array(SQUARE_POSITIONS)
    triangles = np.array([[0, 1, 2], [0, 2, 3]])
    smooth_normals(positions, triangles)
    assert positions.flags.writeable and triangles.flags.writeable
    np.testing.assert_array_equal(positions, SQUARE_POSITIONS)


# ---------------------------------------------------------------------------------------------
# OBJ statements


@pytest.mark.parametrize(
    "body, problem",
    [
        ("f 0 1 2", "line 4: face index 0 is out of range: OBJ indices start at 1"),
        ("f 1 0 2", "line 4: face index 0 is out of range: OBJ indices start at 1"),
        ("f 1 2 -7", "line 4: face index -7 is out of range: only 3 vertices precede it"),
        ("f -4 -2 -1", "line 4: face index -4 is out of range: only 3 vertices precede it"),
        ("f 1 2 4", "line 4: face index 4 is out of range: the file has 3 vertices"),
        ("f 1 2 99999999999999999999", "face index 99999999999999999999 is out of range"),
        ("f 1 2 x", "line 4: face index 'x' is not an integer"),
        ("f 1 2 2.5", "line 4: face index '2.5' is not an integer"),
        ("f 1 2 3e0", "line 4: face index '3e0' is not an integer"),
        ("f 1 2", "line 4: a face needs 3 corners or more, this one has 2"),
        ("f 1/1 2/1 3/2\nvt 0 0", "line 4: face texture index 2 is out of range: the file has 1"),
        ("f 1//0 2//1 3//1\nvn 0 0 1", "line 4: face normal index 0 is out of range"),
        ("f 1//2 2//2 3//2\nvn 0 0 1", "face normal index 2 is out of range: the file has 1"),
        ("f 1/1 2 3\nvt 0 0", "line 4: face corner '2' is not of one form"),
        ("f //1 2 3", "line 4: face corner '//1' is not of one form"),
        ("f 1/1/1/1 2 3", "line 4: face corner '1/1/1/1' is not of one form"),
    ],
)
def test_bad_obj_faces_name_the_line_and_the_index(tmp_path, body, problem):
    path = write(tmp_path / "face.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\n" + body + "\n")
    with raises_naming(path, "it is not a valid OBJ file", problem):
        load_mesh_file(path)


@pytest.mark.parametrize(
    "line, problem",
    [
        ("v 0 a 0", "line 2: coordinate 'a' is not a number"),
        ("v 0 0", "line 2: 'v' needs 3 numbers, has 2"),
        ("vn 0 1", "line 2: 'vn' needs 3 numbers, has 2"),
        ("vt", "line 2: 'vt' needs 1 numbers, has 0"),
        ("v 1_000 0 0", "line 2: coordinate '1_000' is not a number"),
    ],
)
def test_bad_obj_coordinates_name_the_line(tmp_path, line, problem):
    path = write(tmp_path / "vertex.obj", "v 0 0 0\n" + line + "\nv 1 0 0\nv 0 1 0\nf 1 3 4\n")
    with raises_naming(path, "it is not a valid OBJ file", problem):
        load_mesh_file(path)


def test_relative_indices_count_back_from_their_own_line(tmp_path):
    # Each "f -3 -2 -1" means the three vertices just before it, not the file's last three.
    path = write(
        tmp_path / "relative.obj",
        "v 0 0 0\nv 1 0 0\nv 0 1 0\nf -3 -2 -1\nv 5 0 0\nv 6 0 0\nv 5 1 0\nf -3 -2 -1\n",
    )
    (mesh,) = load_mesh_file(path)
    corners = np.sort(mesh.positions[mesh.triangles][:, :, 0].min(axis=1))
    np.testing.assert_array_equal(corners, [0.0, 5.0])
    assert len(np.unique(mesh.positions, axis=0)) == 6


def test_obj_layout_variants_load_the_same_square(tmp_path):
    variants = {
        "tabs": "v\t0 0 0\nv\t1\t0\t0\nv 1 1 0\nv 0 1 0\nf\t1 2 3\nf 1 3 4\n",
        "crlf": SQUARE_OBJ.replace("\n", "\r\n"),
        "continued": "v 0 0 \\\n 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nf 1 2 \\\n3\nf 1 3 4\n",
        "comments": "# a mtllib in a comment\n" + SQUARE_OBJ.replace("\n", " # note\n", 2),
        "forms": "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nvt 0 0\nvn 0 0 1\n"
        "f 1/1 2/1 3/1\nf 1//1 3//1 4//1\n",
        "no final newline": SQUARE_OBJ.rstrip("\n"),
        "uppercase extension": SQUARE_OBJ,
    }
    for label, text in variants.items():
        name = "square.OBJ" if label == "uppercase extension" else "square.obj"
        (mesh,) = load_mesh_file(write(tmp_path / name, text))
        np.testing.assert_array_equal(
            sorted_rows(np.unique(mesh.positions, axis=0)),
            sorted_rows(SQUARE_POSITIONS),
            err_msg=label,
        )
        assert len(mesh.triangles) == 2, label


# ---------------------------------------------------------------------------------------------
# Materials outside a method's range


def test_an_mtl_exponent_outside_the_methods_range_names_the_material(tmp_path):
    (tmp_path / "glossy.mtl").write_text("newmtl varnish\nKd 0.8 0.1 0.1\nNs 300\n")
    write(tmp_path / "board.obj", "mtllib glossy.mtl\nusemtl varnish\n" + SQUARE_OBJ)
    scene = load_scene(tmp_path / "board.obj")
    with pytest.raises(ValueError) as info:
        render(scene, "lut", 64, size=(16, 12))
    message = str(info.value)
    for fragment in ("'varnish'", "n = 300", "Ns", "[1, 256]", "'lut'"):
        assert fragment in message, message
    # A method whose range holds it renders the same scene.
    assert np.all(np.isfinite(render(scene, "exact", 64, size=(16, 12)).linear))


def test_a_gltf_roughness_outside_the_methods_range_names_the_material(tmp_path):
    square = trimesh.Trimesh(SQUARE_POSITIONS, [[0, 1, 2], [0, 2, 3]], process=False)
    square.visual = trimesh.visual.TextureVisuals(
        material=trimesh.visual.material.PBRMaterial(name="mirror", roughnessFactor=0.05)
    )
    path = tmp_path / "mirror.glb"
    trimesh.Scene(square).export(path)
    with pytest.raises(ValueError) as info:
        render(load_scene(path), "lut", 64, size=(16, 12))
    message = str(info.value)
    for fragment in ("'mirror'", "n = 1024", "[1, 256]", "'lut'"):
        assert fragment in message, message


def test_the_renderers_own_n_outside_the_range_still_names_n():
    with pytest.raises(ValueError, match=r"n = 300(\.0)? is outside the range \[1, 256\]"):
        render("sphere", "lut", 300, size=(16, 12))


# ---------------------------------------------------------------------------------------------
# Welding


def unwelded(mesh: trimesh.Trimesh):
    """Each triangle with its own three vertices, as an STL file stores them."""
    return mesh.vertices[mesh.faces].reshape(-1, 3), np.arange(mesh.faces.size).reshape(-1, 3)


def far_triangle(offset: float, size: float = 1.0):
    return np.array([[0, 0, 0], [size, 0, 0], [0, size, 0]], dtype=np.float64) + offset


def test_a_far_triangle_does_not_weld_a_mesh_away():
    sphere = trimesh.creation.icosphere(subdivisions=3)
    positions, triangles = unwelded(sphere)
    alone = make_mesh(positions, triangles)
    assert len(alone.positions) == len(sphere.vertices)  # welded: one vertex per position
    both = make_mesh(
        np.vstack([positions, far_triangle(1e6)]),
        np.vstack([triangles, np.array([[0, 1, 2]]) + len(positions)]),
    )
    assert len(both.positions) == len(alone.positions) + 3
    assert len(both.triangles) == len(alone.triangles) + 1


@pytest.mark.skipif(
    not (mesh_folder() / "teapot.obj").is_file(), reason=f"teapot.obj is not in {mesh_folder()}"
)
def test_a_far_triangle_does_not_weld_the_teapot_away(tmp_path):
    text = (mesh_folder() / "teapot.obj").read_text()
    (teapot,) = load_mesh_file(write(tmp_path / "teapot.obj", text))
    count = sum(1 for line in text.splitlines() if line.startswith("v "))
    extra = "".join(f"v {x} {y} {z}\n" for x, y, z in far_triangle(1e6))
    extra += f"f {count + 1} {count + 2} {count + 3}\n"
    (with_far,) = load_mesh_file(write(tmp_path / "far.obj", text + extra))
    assert len(with_far.positions) == len(teapot.positions) + 3
    assert len(with_far.triangles) == len(teapot.triangles) + 1


def test_a_large_part_does_not_weld_a_small_part_away():
    small = trimesh.creation.icosphere(subdivisions=2, radius=1e-3)
    large = trimesh.creation.icosphere(subdivisions=2, radius=1e4)
    positions_small, triangles_small = unwelded(small)
    positions_large, triangles_large = unwelded(large)
    alone = make_mesh(positions_small, triangles_small)
    together = make_mesh(
        np.vstack([positions_small, positions_large + 3e4]),
        np.vstack([triangles_small, triangles_large + len(positions_small)]),
    )
    assert len(alone.positions) == len(small.vertices)
    assert len(together.positions) == len(small.vertices) + len(large.vertices)


@pytest.mark.parametrize("scale", [1e-6, 1.0, 1e6])
def test_near_duplicates_weld_relative_to_their_edges(scale):
    sphere = trimesh.creation.icosphere(subdivisions=2, radius=scale)
    positions, triangles = unwelded(sphere)
    shortest_edge = sphere.edges_unique_length.min()
    jitter = np.random.default_rng(3).uniform(-1.0, 1.0, positions.shape)
    # A seam written with a few digits too few: within 1e-6 of an edge, one vertex.
    close = make_mesh(positions + 1e-6 * shortest_edge * jitter, triangles)
    assert len(np.unique(close.positions, axis=0)) == len(sphere.vertices)
    # A tenth of an edge apart: separate vertices, never welded.
    apart = make_mesh(positions + 0.1 * shortest_edge * jitter, triangles)
    assert len(np.unique(apart.positions, axis=0)) == len(positions)


def test_weld_merges_equal_positions_without_triangles():
    unique, index = weld(np.array([[1.0, 0, 0], [0, 0, 0], [1.0, 0, 0]]))
    np.testing.assert_array_equal(unique, [[0, 0, 0], [1.0, 0, 0]])
    assert index.tolist() == [1, 0, 1]


@pytest.mark.parametrize("tolerance", [-1e-3, 1.0, 2.0, float("nan"), float("inf"), "x", None])
def test_bad_weld_tolerances_raise(tmp_path, tolerance):
    with pytest.raises(ValueError, match="weld_tolerance"):
        make_mesh(SQUARE_POSITIONS, [[0, 1, 2], [0, 2, 3]], weld_tolerance=tolerance)
    path = write(tmp_path / "square.obj", SQUARE_OBJ)
    with pytest.raises(ValueError, match="weld_tolerance"):
        load_mesh_file(path, weld_tolerance=tolerance)


# ---------------------------------------------------------------------------------------------
# Winding


def flipped(triangles: np.ndarray, share: float, seed: int = 5) -> np.ndarray:
    rng = np.random.default_rng(seed)
    chosen = rng.permutation(len(triangles))[: int(round(share * len(triangles)))]
    result = triangles.copy()
    result[chosen] = result[chosen][:, ::-1]
    return result


def normals_by_position(mesh) -> np.ndarray:
    return sorted_rows(mesh.positions, mesh.normals)


def assert_same_normals(mesh, reference, sign: float = 1.0, max_angle: float = 1e-7):
    # 1e-7 rad: a few float64 roundings (sums taken in another order), as arccos resolves.
    ours, theirs = normals_by_position(mesh), normals_by_position(reference)
    assert ours.shape == theirs.shape
    np.testing.assert_array_equal(ours[:, :3], theirs[:, :3])
    cosine = np.clip(np.sum(ours[:, 3:] * sign * theirs[:, 3:], axis=1), -1.0, 1.0)
    assert np.max(np.arccos(cosine)) < max_angle


def test_a_third_of_the_faces_flipped_gives_the_smooth_normals_back(tmp_path):
    sphere = trimesh.creation.icosphere(subdivisions=3)
    (reference,) = load_mesh_file(
        icosphere_obj(tmp_path / "ball.obj", sphere.faces, sphere.vertices)
    )
    scrambled = flipped(sphere.faces, 1 / 3)
    (mesh,) = load_mesh_file(icosphere_obj(tmp_path / "scrambled.obj", scrambled, sphere.vertices))
    assert len(mesh.positions) == len(sphere.vertices)  # no vertex split by a false crease
    assert_same_normals(mesh, reference)
    a, b, c = (mesh.positions[mesh.triangles[:, i]] for i in range(3))
    assert np.all(np.sum(np.cross(b - a, c - a) * a, axis=1) > 0.0)  # every front outward


def test_each_part_keeps_the_orientation_most_of_its_faces_had():
    sphere = trimesh.creation.icosphere(subdivisions=2)
    count = len(sphere.vertices)
    reference = make_mesh(sphere.vertices, sphere.faces)
    inward = make_mesh(sphere.vertices, flipped(sphere.faces, 2 / 3))
    assert_same_normals(inward, reference, sign=-1.0)
    # Two parts: one mostly outward, one wholly inward; each keeps its own majority.
    positions = np.vstack([sphere.vertices, sphere.vertices + 5.0])
    faces = np.vstack([flipped(sphere.faces, 0.3), sphere.faces[:, ::-1] + count])
    both = make_mesh(positions, faces)
    center = np.where(both.positions[:, :1] > 2.5, 5.0, 0.0)
    outward = np.sum(both.normals * (both.positions - center), axis=1)
    first = both.positions[:, 0] < 2.5
    assert np.all(outward[first] > 0.9) and np.all(outward[~first] < -0.9)


def test_an_open_surface_with_flipped_faces_is_rewound():
    # A hemisphere-like cap: open, so no inside or outside to go by, only its neighbours.
    sphere = trimesh.creation.icosphere(subdivisions=3)
    cap = sphere.faces[np.all(sphere.vertices[sphere.faces][:, :, 2] > 0.2, axis=1)]
    reference = make_mesh(sphere.vertices, cap)
    mesh = make_mesh(sphere.vertices, flipped(cap, 0.4, seed=8))
    assert_same_normals(mesh, reference)


def test_rewinding_keeps_creases_sharp():
    box = trimesh.creation.box()
    positions, triangles = (
        box.vertices[box.faces].reshape(-1, 3),
        flipped(np.arange(box.faces.size).reshape(-1, 3), 1 / 3),
    )
    mesh = make_mesh(positions, triangles)
    assert len(mesh.positions) == 24  # split once per face at each corner: the edges stay sharp
    a, b, c = (mesh.positions[mesh.triangles[:, i]] for i in range(3))
    face = np.cross(b - a, c - a)
    assert np.all(np.sum(face * (a + b + c), axis=1) > 0.0)  # outward, as most faces were
    for corner in range(3):
        np.testing.assert_allclose(
            mesh.normals[mesh.triangles[:, corner]],
            face / np.linalg.norm(face, axis=1, keepdims=True),
            atol=1e-12,
        )


def test_consistent_winding_leaves_a_consistent_mesh_alone():
    sphere = trimesh.creation.icosphere(subdivisions=2)
    fixed, count = consistent_winding(sphere.faces)
    assert count == 0
    np.testing.assert_array_equal(fixed, sphere.faces)
    # A non-manifold edge (three triangles on it) and a lone triangle change nothing either.
    fan = np.array([[0, 1, 2], [1, 0, 3], [1, 0, 4], [5, 6, 7]])
    fixed, count = consistent_winding(fan)
    assert count == 0
    np.testing.assert_array_equal(fixed, fan)


# ---------------------------------------------------------------------------------------------
# Normals from the file, or computed


def tilted_normals(positions: np.ndarray) -> np.ndarray:
    """Unit normals no smoothing would give: the radial direction turned about z."""
    radial = positions / np.linalg.norm(positions, axis=1, keepdims=True)
    angle = 0.3
    rotation = np.array(
        [[np.cos(angle), -np.sin(angle), 0], [np.sin(angle), np.cos(angle), 0], [0, 0, 1]]
    )
    return radial @ rotation.T


def ply_text(positions, faces, normals=None) -> str:
    header = [
        "ply",
        "format ascii 1.0",
        f"element vertex {len(positions)}",
        "property double x",
        "property double y",
        "property double z",
    ]
    if normals is not None:
        header += ["property double nx", "property double ny", "property double nz"]
    header += [
        f"element face {len(faces)}",
        "property list uchar int vertex_indices",
        "end_header",
    ]
    rows = [
        " ".join(f"{v:.17g}" for v in (list(p) + (list(n) if normals is not None else [])))
        for p, n in zip(positions, normals if normals is not None else positions)
    ]
    rows += ["3 " + " ".join(str(i) for i in face) for face in faces]
    return "\n".join(header + rows) + "\n"


def with_normals(extension: str, path: Path, sphere) -> Path:
    normals = tilted_normals(sphere.vertices)
    if extension == "obj":
        lines = [f"v {x:.17g} {y:.17g} {z:.17g}" for x, y, z in sphere.vertices]
        lines += [f"vn {x:.17g} {y:.17g} {z:.17g}" for x, y, z in normals]
        lines += ["f " + " ".join(f"{i + 1}//{i + 1}" for i in face) for face in sphere.faces]
        return write(path, "\n".join(lines) + "\n")
    if extension == "ply":
        return write(path, ply_text(sphere.vertices, sphere.faces, normals))
    mesh = trimesh.Trimesh(sphere.vertices, sphere.faces, vertex_normals=normals, process=False)
    trimesh.Scene(mesh).export(path, include_normals=True)
    return path


@pytest.mark.parametrize("extension", ["obj", "ply", "glb"])
def test_a_file_with_normals_keeps_exactly_its_normals(tmp_path, extension):
    sphere = trimesh.creation.icosphere(subdivisions=2)
    path = with_normals(extension, tmp_path / f"ball.{extension}", sphere)
    stored = sphere.vertices
    if extension == "glb":  # GLB stores float32
        stored = stored.astype(np.float32).astype(np.float64)
    expected = tilted_normals(sphere.vertices)
    tolerance = 1e-7 if extension == "glb" else 1e-15
    for source in ("auto", "file"):
        (mesh,) = load_mesh_file(path, normals=source)
        ours = sorted_rows(mesh.positions, mesh.normals)
        theirs = sorted_rows(stored, expected)
        np.testing.assert_array_equal(ours[:, :3], theirs[:, :3])
        np.testing.assert_allclose(ours[:, 3:], theirs[:, 3:], atol=tolerance)
    (computed,) = load_mesh_file(path, normals="compute")
    radial = computed.positions / np.linalg.norm(computed.positions, axis=1, keepdims=True)
    assert np.all(np.sum(computed.normals * radial, axis=1) > 0.99)


@pytest.mark.parametrize("extension", ["obj", "ply", "stl", "off", "glb"])
def test_a_file_without_normals_gets_computed_ones(tmp_path, extension):
    sphere = trimesh.creation.icosphere(subdivisions=2)
    path = tmp_path / f"ball.{extension}"
    if extension == "ply":
        write(path, ply_text(sphere.vertices, sphere.faces))
    else:
        trimesh.Trimesh(sphere.vertices, sphere.faces, process=False).export(path)
    (auto,) = load_mesh_file(path)
    (computed,) = load_mesh_file(path, normals="compute")
    np.testing.assert_array_equal(normals_by_position(auto), normals_by_position(computed))
    radial = auto.positions / np.linalg.norm(auto.positions, axis=1, keepdims=True)
    assert np.all(np.sum(auto.normals * radial, axis=1) > 0.99)
    with raises_naming(path, "carries no vertex normals"):
        load_mesh_file(path, normals="file")


def test_obj_normals_that_no_face_uses_are_not_the_files_normals(tmp_path):
    path = write(tmp_path / "square.obj", SQUARE_OBJ + "vn 1 0 0\nvn 1 0 0\nvn 1 0 0\nvn 1 0 0\n")
    (mesh,) = load_mesh_file(path)
    np.testing.assert_allclose(mesh.normals, np.tile([0.0, 0.0, 1.0], (len(mesh.normals), 1)))


def test_the_loader_does_not_read_trimesh_internals():
    source = (REPOSITORY / "src" / "specshade" / "render" / "mesh.py").read_text()
    assert "_cache" not in source


# ---------------------------------------------------------------------------------------------
# Paths and files that are not meshes


def test_an_empty_file_of_each_format_is_empty(tmp_path):
    for extension in MESH_EXTENSIONS:
        for content in (b"", b" \n\t\r\n"):
            path = write(tmp_path / f"empty{extension}", content)
            with raises_naming(path, "is empty"):
                load_mesh_file(path)


def test_a_directory_is_refused(tmp_path):
    folder = tmp_path / "folder.obj"
    folder.mkdir()
    with raises_naming(folder, "is a directory, not a regular file"):
        load_mesh_file(folder)


def finishes(function, seconds: float = 20.0):
    """Run ``function`` in a thread; return what it raised, failing if it does not finish."""
    outcome = {}

    def target():
        try:
            function()
        except BaseException as error:  # noqa: BLE001 - handed back to the test
            outcome["error"] = error

    thread = threading.Thread(target=target, daemon=True)
    thread.start()
    thread.join(seconds)
    assert not thread.is_alive(), "the call blocked"
    return outcome.get("error")


@pytest.mark.skipif(not hasattr(os, "mkfifo"), reason="no named pipes on this platform")
def test_a_named_pipe_is_refused_without_blocking(tmp_path):
    pipe = tmp_path / "pipe.obj"
    os.mkfifo(pipe)
    link = tmp_path / "link.obj"
    link.symlink_to(pipe)
    for path in (pipe, link):
        error = finishes(lambda: load_mesh_file(path))
        assert isinstance(error, ValueError)
        assert str(path) in str(error) and "named pipe (FIFO), not a regular file" in str(error)


@pytest.mark.skipif(sys.platform == "win32", reason="no Unix sockets or /dev/null")
def test_sockets_and_devices_are_refused(tmp_path):
    address = tmp_path / "socket.obj"
    server = socket.socket(socket.AF_UNIX)
    try:
        server.bind(str(address))
        error = finishes(lambda: load_mesh_file(address))
        assert isinstance(error, ValueError) and "is a socket" in str(error)
    finally:
        server.close()
    device = Path("/dev/null")
    if device.exists():
        with raises_naming(device, "is a device, not a regular file"):
            load_mesh_file(device)


def test_broken_and_looping_links_are_refused(tmp_path):
    broken = tmp_path / "broken.obj"
    broken.symlink_to(tmp_path / "nowhere.obj")
    with raises_naming(broken, "not found"):
        load_mesh_file(broken)
    loop = tmp_path / "loop.obj"
    loop.symlink_to(loop)
    with raises_naming(loop, "cannot read mesh file"):
        load_mesh_file(loop)


@pytest.mark.skipif(
    sys.platform == "win32" or os.geteuid() == 0, reason="file permissions do not bind here"
)
def test_an_unreadable_file_is_refused(tmp_path):
    path = write(tmp_path / "locked.obj", TRIANGLE)
    path.chmod(0)
    try:
        with raises_naming(path, "cannot read mesh file", "ermission"):
            load_mesh_file(path)
    finally:
        path.chmod(0o600)


@pytest.mark.parametrize("name", ["points.xyz", "notes.txt", "archive.zip", "scene.dae", "mesh"])
def test_an_unsupported_extension_names_the_formats(tmp_path, name):
    path = write(tmp_path / name, TRIANGLE)
    with raises_naming(path, "cannot read mesh file", ".obj, .ply, .stl, .glb, .gltf, .off"):
        load_mesh_file(path)


@pytest.mark.parametrize(
    "name, content, problem",
    [
        ("points.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\n", "holds no triangles"),
        ("lines.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nl 1 2 3\n", "holds no triangles"),
        ("comment.obj", "# nothing but a comment\n", "holds no triangles"),
        ("nan.obj", "v 0 0 0\nv 1 0 0\nv nan 1 0\nf 1 2 3\n", "1 vertex has NaN or infinite"),
        ("inf.obj", "v 0 0 0\nv 1e999 0 0\nv 0 1 0\nf 1 2 3\n", "NaN or infinite"),
        ("huge.obj", "v 0 0 0\nv 1e200 0 0\nv 0 1 0\nf 1 2 3\n", "too large"),
        ("flat.obj", "v 0 0 0\nv 1 0 0\nv 2 0 0\nf 1 2 3\nf 1 1 2\n", "no triangle of nonzero"),
        ("flat.off", "OFF\n3 1 0\n0 0 0\n1 0 0\n2 0 0\n3 0 1 2\n", "no triangle of nonzero"),
        ("far.off", "OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 5\n", "face index outside"),
        ("short.off", "OFF\n3 1 0\n0 0 0\n1 0 0\n", "not a valid OFF file"),
        ("empty.stl", "solid nothing\nendsolid nothing\n", "holds no triangles"),
    ],
)
def test_files_without_a_drawable_triangle_say_why(tmp_path, name, content, problem):
    path = write(tmp_path / name, content)
    with raises_naming(path, problem):
        load_mesh_file(path)


def ply_header(count_vertices: int, count_faces: int) -> str:
    return (
        f"ply\nformat ascii 1.0\nelement vertex {count_vertices}\nproperty float x\n"
        f"property float y\nproperty float z\nelement face {count_faces}\n"
        "property list uchar int vertex_indices\nend_header\n"
    )


@pytest.mark.parametrize(
    "body, problem",
    [
        ("0 0 0\n1 0 0\n0 1 0\n3 0 1 7\n", "face indices must lie in [0, 2], found 7"),
        ("0 0 0\n1 0 0\n0 1 0\n3 0 1 -1\n", "face indices must lie in [0, 2], found -1"),
        ("0 0 0\n1 0 0\nnan 1 0\n3 0 1 2\n", "NaN or infinite"),
    ],
)
def test_bad_ply_data_names_the_file(tmp_path, body, problem):
    path = write(tmp_path / "bad.ply", ply_header(3, 1) + body)
    with raises_naming(path, problem):
        load_mesh_file(path)


def test_stl_that_is_neither_binary_nor_ascii_is_refused(tmp_path):
    data = trimesh.creation.icosphere(subdivisions=1).export(file_type="stl")
    truncated = write(tmp_path / "truncated.stl", data[:-10])
    with raises_naming(truncated, "not a valid STL file", "80 triangles would take 4084 bytes"):
        load_mesh_file(truncated)
    claimed = write(tmp_path / "claimed.stl", bytes(80) + struct.pack("<I", 2**31) + bytes(100))
    with raises_naming(claimed, "not a valid STL file", "2147483648 triangles"):
        load_mesh_file(claimed)
    short = write(tmp_path / "short.stl", b"\x01" * 40)
    with raises_naming(short, "not a valid STL file", "fewer than the 84 of a header"):
        load_mesh_file(short)


@pytest.mark.parametrize(
    "document",
    [
        {"asset": {"version": "2.0"}},
        {"asset": {"version": "2.0"}, "scenes": [{"nodes": [0]}], "nodes": [{}], "scene": 0},
    ],
)
def test_a_glb_without_a_mesh_holds_no_triangles(tmp_path, document):
    path = write(tmp_path / "nothing.glb", glb_bytes(document))
    with raises_naming(path, "holds no triangles"):
        load_mesh_file(path)


def test_a_glb_of_points_or_cut_short_is_refused(tmp_path):
    cloud = trimesh.PointCloud(np.random.default_rng(0).random((10, 3)))
    points = write(tmp_path / "points.glb", trimesh.Scene(cloud).export(file_type="glb"))
    with raises_naming(points, "holds no triangles"):
        load_mesh_file(points)
    ball = trimesh.creation.icosphere(subdivisions=1).export(file_type="glb")
    cut = write(tmp_path / "cut.glb", ball[: len(ball) // 2])
    with raises_naming(cut, "not a valid GLB file"):
        load_mesh_file(cut)


@pytest.mark.parametrize(
    "positions, message",
    [
        (np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0]], dtype=np.uint64), None),
        (np.array([["0", "0", "0"], ["1", "x", "0"], ["0", "1", "0"]]), "not numbers"),
    ],
)
def test_odd_position_arrays(positions, message):
    if message is None:
        assert len(make_mesh(positions, [[0, 1, 2]]).triangles) == 1
    else:
        with pytest.raises(ValueError, match=message):
            make_mesh(positions, [[0, 1, 2]])


@pytest.mark.parametrize(
    "triangles, message",
    [
        (np.array([[0, 1, 2**63 + 1]], dtype=np.uint64), "must lie in"),
        (np.array([[0, 1, 1e30]]), "must lie in"),
        (np.array([[0, 1, np.nan]]), "integers"),
        (np.array([[True, False, True]]), "integers"),
        ([["a", "b", "c"]], "integers"),
    ],
)
def test_odd_face_arrays(triangles, message):
    with pytest.raises(ValueError, match=message):
        make_mesh(SQUARE_POSITIONS, triangles)


@pytest.mark.parametrize(
    "normals, message",
    [
        (np.full((4, 3), np.inf), "NaN or infinite"),
        ([["x"] * 3] * 4, "not numbers"),
        (np.zeros((3, 3)), "shape"),
    ],
)
def test_odd_normal_arrays(normals, message):
    with pytest.raises(ValueError, match=message):
        make_mesh(SQUARE_POSITIONS, [[0, 1, 2], [0, 2, 3]], normals)


def test_a_scene_of_a_hostile_file_is_refused_by_load_scene(tmp_path):
    path = write(tmp_path / "zero.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 0 1 2\n")
    with raises_naming(path, "OBJ indices start at 1"):
        load_scene(path)
    assert isinstance(load_scene(write(tmp_path / "fine.obj", TRIANGLE)), Scene)


def test_plain_files_and_files_checked_line_by_line_give_the_same_mesh(tmp_path):
    # Plain lines take a quick path; one tab sends the whole file through the line-by-line
    # checks. Both must give the same mesh, normals and texture-carrying corners included.
    sphere = trimesh.creation.icosphere(subdivisions=2)
    normals = tilted_normals(sphere.vertices)
    lines = [f"v {x:.17g} {y:.17g} {z:.17g}" for x, y, z in sphere.vertices]
    lines += [f"vt {x:.17g} {y:.17g}" for x, y, _ in sphere.vertices]
    lines += [f"vn {x:.17g} {y:.17g} {z:.17g}" for x, y, z in normals]
    lines += ["f " + " ".join(f"{i + 1}/{i + 1}/{i + 1}" for i in face) for face in sphere.faces]
    plain = write(tmp_path / "plain.obj", "\n".join(lines) + "\n")
    lines[0] = lines[0].replace(" ", "\t", 1)
    checked = write(tmp_path / "checked.obj", "\n".join(lines) + "\n")
    for source in ("auto", "compute"):
        (one,) = load_mesh_file(plain, normals=source)
        (other,) = load_mesh_file(checked, normals=source)
        for ours, theirs in zip(
            (one.positions, one.triangles, one.normals),
            (other.positions, other.triangles, other.normals),
        ):
            np.testing.assert_array_equal(ours, theirs)
