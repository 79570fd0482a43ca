"""The teapot generated from Newell's Bézier patches, checked against what is known of it.

References here are independent of :mod:`specshade.render.teapot`'s evaluation: the surface
is evaluated by de Casteljau's algorithm written below, normals by central differences of
that evaluation, and the positions are compared with ``teapot.obj`` of the shared mesh folder
(Newell's teapot tessellated by others, read by trimesh), where that folder is present.
"""

from __future__ import annotations

import numpy as np
import pytest
import trimesh
from scipy.spatial import cKDTree

from specshade.render import load_scene, teapot_mesh
from specshade.render.mesh import face_normals
from specshade.render.scene import mesh_folder
from specshade.render.teapot import CONTROL_POINTS, PARTS, PATCHES, patch_normals

# Data (x, y, z), z up, to the renderer's y up, written out here: (x, z, -y).
TO_Y_UP = np.array([[1.0, 0.0, 0.0], [0.0, 0.0, 1.0], [0.0, -1.0, 0.0]])
# teapot.obj prints 6 decimals: each coordinate is off by at most 5e-7.
OBJ_ROUNDING = np.sqrt(3.0) * 5e-7
# Points closer than this are one position (the teapot is 6.4 long).
SAME_POSITION = 1e-7
UNUSED_POINTS = {205, 206, 216, 223}  # 1-based, in no patch of the published data


def control_nets() -> np.ndarray:
    points = np.asarray(CONTROL_POINTS, dtype=np.float64)
    return np.stack([points[np.asarray(patch) - 1].reshape(4, 4, 3) for patch in PATCHES])


def de_casteljau(net: np.ndarray, u, v) -> np.ndarray:
    """Points of the bicubic patch ``net`` (row, column, xyz) at parameters ``u``, ``v``."""
    u = np.asarray(u, dtype=np.float64)[..., None]
    v = np.asarray(v, dtype=np.float64)[..., None]
    rows = []
    for row in net:  # along u, the columns
        points = [np.broadcast_to(p, u.shape[:-1] + (3,)) for p in row]
        while len(points) > 1:
            points = [(1.0 - u) * a + u * b for a, b in zip(points[:-1], points[1:])]
        rows.append(points[0])
    while len(rows) > 1:  # along v, the rows
        rows = [(1.0 - v) * a + v * b for a, b in zip(rows[:-1], rows[1:])]
    return rows[0]


def difference_normals(net, u, v, step=1e-5):
    """dS/du x dS/dv by central differences, unnormalized (data coordinates)."""
    d_du = (de_casteljau(net, u + step, v) - de_casteljau(net, u - step, v)) / (2 * step)
    d_dv = (de_casteljau(net, u, v + step) - de_casteljau(net, u, v - step)) / (2 * step)
    return np.cross(d_du, d_dv)


ALL_PATCHES = range(len(PATCHES))


def grid_samples(subdivisions: int, patches=ALL_PATCHES):
    """Grid points and difference normals of ``patches`` at (i/s, j/s), y up."""
    grid = np.arange(subdivisions + 1) / subdivisions
    v, u = np.meshgrid(grid, grid, indexing="ij")
    nets = control_nets()
    points, normals = [], []
    for patch in patches:
        points.append(de_casteljau(nets[patch], u, v).reshape(-1, 3))
        normals.append(difference_normals(nets[patch], u, v).reshape(-1, 3))
    return np.concatenate(points) @ TO_Y_UP.T, np.concatenate(normals) @ TO_Y_UP.T


def reference_teapot() -> trimesh.Trimesh:
    path = mesh_folder() / "teapot.obj"
    if not path.is_file():
        pytest.skip(f"teapot.obj is not in the shared mesh folder {mesh_folder()} (absent here)")
    return trimesh.load(path, process=False)


def distance_to_surface(points, vertices, faces, candidates=24) -> np.ndarray:
    """Distance from each point to the triangles ``faces``: the least over the triangles with
    the nearest centroids (an upper bound of the true distance, and equal to it where the
    nearest triangle is among them)."""
    triangles = vertices[faces]
    _, nearest = cKDTree(triangles.mean(axis=1)).query(points, k=candidates)
    repeated = np.repeat(points, candidates, axis=0)
    closest = trimesh.triangles.closest_point(triangles[nearest.reshape(-1)], repeated)
    return np.linalg.norm(closest - repeated, axis=1).reshape(-1, candidates).min(axis=1)


def mesh_vertices_of(mesh, points, normals):
    """For each grid point: the mesh vertex at its position whose normal is closest to its
    own (vertices at one position differ only across a crease)."""
    tree = cKDTree(mesh.positions)
    matches = tree.query_ball_point(points, SAME_POSITION)
    unit_normals = normals / np.linalg.norm(normals, axis=1, keepdims=True)
    found = np.empty(len(points), dtype=np.int64)
    for index, candidates in enumerate(matches):
        assert candidates, f"grid point {points[index]} has no vertex"
        agreement = mesh.normals[candidates] @ unit_normals[index]
        found[index] = candidates[int(np.argmax(agreement))]
    return found


# ------------------------------------------------------------------------------------ data


def test_published_data_set_shape_and_mirror_symmetry():
    points = np.asarray(CONTROL_POINTS)
    assert points.shape == (306, 3) and len(PATCHES) == 32
    assert all(len(patch) == 16 for patch in PATCHES)
    used = {index for patch in PATCHES for index in patch}
    assert used == set(range(1, 307)) - UNUSED_POINTS
    assert sorted(index for part in PARTS.values() for index in part) == list(range(32))
    # The teapot is symmetric about its y = 0 plane (data coordinates): so is its data.
    mirrored = points * [1.0, -1.0, 1.0]
    distance, _ = cKDTree(points).query(mirrored)
    assert distance.max() == 0.0


# ------------------------------------------------------------------ against teapot.obj


def test_vertices_match_the_reference_tessellation():
    # teapot.obj is Newell's teapot cut into 10 x 10 quads per patch: at 10 subdivisions
    # every vertex of one is a vertex of the other, to the OBJ's six printed decimals.
    reference = np.asarray(reference_teapot().vertices)
    mesh = teapot_mesh(10)
    to_reference, _ = cKDTree(reference).query(mesh.positions)
    to_generated, _ = cKDTree(mesh.positions).query(reference)
    assert to_reference.max() <= OBJ_ROUNDING
    assert to_generated.max() <= OBJ_ROUNDING


def test_default_surface_lies_on_the_reference_surface():
    reference = reference_teapot()
    ref_vertices, ref_faces = np.asarray(reference.vertices), np.asarray(reference.faces)
    mesh = teapot_mesh()

    # Each tessellation's chord error, measured at the centres of its own grid's cells on the
    # surface evaluated here, bounds how far the other's vertices (on the surface) can lie.
    def chord_error(subdivisions, vertices, faces):
        centres = (np.arange(subdivisions) + 0.5) / subdivisions
        v, u = np.meshgrid(centres, centres, indexing="ij")
        points = (
            np.concatenate([de_casteljau(net, u, v).reshape(-1, 3) for net in control_nets()])
            @ TO_Y_UP.T
        )
        return distance_to_surface(points, vertices, faces).max()

    reference_error = chord_error(10, ref_vertices, ref_faces)
    generated_error = chord_error(12, mesh.positions, mesh.triangles)
    to_reference = distance_to_surface(mesh.positions, ref_vertices, ref_faces)
    to_generated = distance_to_surface(ref_vertices, mesh.positions, mesh.triangles)
    assert reference_error < 0.05 and generated_error < reference_error
    assert to_reference.max() <= 1.1 * reference_error + OBJ_ROUNDING
    assert to_generated.max() <= 1.1 * generated_error + OBJ_ROUNDING
    # And the shapes are the same size: the same bounding box, to the chord error.
    np.testing.assert_allclose(mesh.bounds, reference.bounds, atol=reference_error)


def test_reference_welded_has_one_vertex_fewer_the_crease_point():
    # trimesh merges teapot.obj's positions; the generated mesh keeps two vertices where the
    # handle touches the body, one per surface.
    reference = reference_teapot().copy()
    reference.merge_vertices()
    assert len(teapot_mesh(10).positions) == len(reference.vertices) + 1


# ---------------------------------------------------------------------------- normals


def test_patch_normals_match_finite_differences(rng):
    u = rng.uniform(0.02, 0.98, 5)
    v = rng.uniform(0.02, 0.98, 5)
    normals = patch_normals(control_nets(), u, v)  # (patch, v, u, xyz)
    uu, vv = np.meshgrid(u, v)
    for patch, net in enumerate(control_nets()):
        expected = difference_normals(net, uu, vv)
        expected /= np.linalg.norm(expected, axis=-1, keepdims=True)
        cosine = np.sum(normals[patch] * expected, axis=-1)
        assert cosine.min() > 1.0 - 1e-9, patch


def test_mesh_normals_are_the_surface_normals_at_the_vertices():
    mesh = teapot_mesh()
    points, normals = grid_samples(12)
    length = np.linalg.norm(normals, axis=1)
    regular = length > 1e-6  # the poles have no difference normal, see the next test
    vertices = mesh_vertices_of(mesh, points[regular], normals[regular])
    cosine = np.sum(mesh.normals[vertices] * normals[regular], axis=1) / length[regular]
    assert cosine.min() > 1.0 - 1e-8
    assert np.all(np.isfinite(mesh.normals))
    np.testing.assert_allclose(np.linalg.norm(mesh.normals, axis=1), 1.0, atol=1e-12)


def test_poles_have_the_axis_normals():
    mesh = teapot_mesh()
    top = np.flatnonzero(np.linalg.norm(mesh.positions - [0.0, 3.15, 0.0], axis=1) < 1e-12)
    bottom = np.flatnonzero(np.linalg.norm(mesh.positions, axis=1) < 1e-12)
    assert len(top) == 1 and len(bottom) == 1  # one vertex for all the patches' grid points
    np.testing.assert_allclose(mesh.normals[top[0]], [0.0, 1.0, 0.0], atol=1e-12)
    np.testing.assert_allclose(mesh.normals[bottom[0]], [0.0, -1.0, 0.0], atol=1e-12)
    # Near the pole the difference normal tends to the same axis.
    nets = control_nets()
    for patch, sign in ((PARTS["lid"][0], 1.0), (PARTS["bottom"][0], -1.0)):
        near = difference_normals(nets[patch], np.array([0.3]), np.array([1e-3]))[0] @ TO_Y_UP.T
        near /= np.linalg.norm(near)
        assert near[1] * sign > 1.0 - 1e-4


def test_normals_point_outwards():
    mesh = teapot_mesh()

    def part_vertices(name):
        points, normals = grid_samples(12, PARTS[name])
        keep = np.linalg.norm(normals, axis=1) > 1e-6
        index = mesh_vertices_of(mesh, points[keep], normals[keep])
        return mesh.positions[index], mesh.normals[index]

    radial = lambda p: p * [1.0, 0.0, 1.0]  # away from the y axis
    positions, normals = part_vertices("body")
    assert np.all(np.sum(normals * radial(positions), axis=1) > 0.0)
    # The lid faces up, or out where its rim curves down; the bottom faces down, or out at
    # its rim.
    positions, normals = part_vertices("lid")
    assert np.all((normals[:, 1] > 0.0) | (np.sum(normals * radial(positions), axis=1) > 0.0))
    positions, normals = part_vertices("bottom")
    assert np.all((normals[:, 1] < 0.0) | (np.sum(normals * radial(positions), axis=1) > 0.0))
    # Handle and spout are tubes: outward is away from each cross-section's centre, the mean
    # of the ring of points at one parameter along the tube (two patches per ring).
    nets = control_nets()
    grid = np.arange(13) / 12  # the mesh's grid
    v, u = np.meshgrid(grid, grid, indexing="ij")
    for first in (PARTS["handle"][0], PARTS["handle"][2], PARTS["spout"][0]):
        ring = [de_casteljau(nets[p], u, v) @ TO_Y_UP.T for p in (first, first + 1)]
        centre = 0.5 * (ring[0].mean(axis=1) + ring[1].mean(axis=1))
        for patch, points in zip((first, first + 1), ring):
            normals = difference_normals(nets[patch], u, v) @ TO_Y_UP.T
            index = mesh_vertices_of(mesh, points.reshape(-1, 3), normals.reshape(-1, 3))
            outward = (points - centre[:, None, :]).reshape(-1, 3)
            assert np.all(np.sum(mesh.normals[index] * outward, axis=1) > 0.0), patch


def test_triangles_face_their_normals_and_agree_on_shared_edges():
    mesh = teapot_mesh()
    faces = face_normals(mesh.positions, mesh.triangles)
    corners = np.einsum("fk,fck->fc", faces, mesh.normals[mesh.triangles])
    assert corners.min() > 0.0
    merged = trimesh.Trimesh(mesh.positions, mesh.triangles, process=False)
    merged.merge_vertices()
    assert merged.is_winding_consistent


def test_face_normals_converge_to_the_vertex_normals():
    # The angle between a triangle's normal and its corners' normals is the surface's turn
    # across the triangle: first order in the step, so it halves as the step halves.
    def largest_angle(subdivisions):
        mesh = teapot_mesh(subdivisions)
        faces = face_normals(mesh.positions, mesh.triangles)
        cosine = np.einsum("fk,fck->fc", faces, mesh.normals[mesh.triangles]).min()
        return float(np.arccos(min(cosine, 1.0)))

    angles = [largest_angle(s) for s in (12, 24, 48)]
    assert angles[1] < 0.6 * angles[0] and angles[2] < 0.6 * angles[1]
    assert np.degrees(angles[2]) < 20.0


# ------------------------------------------------------------------------- seams, topology


def test_seams_are_welded_and_only_the_crease_point_is_doubled():
    mesh = teapot_mesh()
    pairs = cKDTree(mesh.positions).query_pairs(SAME_POSITION, output_type="ndarray")
    # The lower end of the handle touches the body at the data's (-2, 0, 0.9).
    assert len(pairs) == 1
    a, b = pairs[0]
    np.testing.assert_allclose(mesh.positions[a], [-2.0, 0.9, 0.0], atol=1e-12)
    assert np.degrees(np.arccos(mesh.normals[a] @ mesh.normals[b])) > 60.0
    # Every patch's grid point found a vertex: nothing was lost while welding.
    points, _ = grid_samples(12)
    distance, _ = cKDTree(mesh.positions).query(points)
    assert distance.max() < SAME_POSITION


def test_open_only_where_the_teapot_is():
    mesh = trimesh.Trimesh(teapot_mesh().positions, teapot_mesh().triangles, process=False)
    mesh.merge_vertices()
    edges = mesh.edges_sorted
    unique, counts = np.unique(edges, axis=0, return_counts=True)
    assert counts.max() == 2  # manifold: no edge shared by three triangles
    boundary = mesh.vertices[np.unique(unique[counts == 1])]
    # The openings: the rim's inner edge (radius 1.4) and the lid's edge (radius 1.3) at
    # height 2.4, the spout's tip (height 2.4) and base (x = 1.7), the handle's two ends.
    nets = control_nets()
    grid = np.arange(13) / 12  # the mesh's grid
    handle_ends = (
        np.concatenate(
            [de_casteljau(nets[p], grid, np.zeros_like(grid)) for p in PARTS["handle"][:2]]
            + [de_casteljau(nets[p], grid, np.ones_like(grid)) for p in PARTS["handle"][2:]]
        )
        @ TO_Y_UP.T
    )
    radius = np.hypot(boundary[:, 0], boundary[:, 2])
    at_rim_height = np.isclose(boundary[:, 1], 2.4, atol=1e-9)
    # (Newell's quarter circles are Bezier curves: radii within 0.5 % of the circle's)
    circle = lambda r: np.isclose(radius, r, rtol=5e-3)
    rim_or_lid = at_rim_height & (circle(1.4) | circle(1.3))
    spout = (at_rim_height & (boundary[:, 0] > 2.7)) | np.isclose(boundary[:, 0], 1.7)
    handle = cKDTree(handle_ends).query(boundary)[0] < SAME_POSITION
    assert np.all(rim_or_lid | spout | handle), boundary[~(rim_or_lid | spout | handle)]
    assert rim_or_lid.sum() == 2 * 4 * 12  # two circles, four patches of 12 steps each


# ------------------------------------------------------------------------------ arguments


@pytest.mark.parametrize("subdivisions", [2, 5, 12])
def test_triangle_count(subdivisions):
    # 2 s^2 triangles per patch, less s without area at each of the 8 pole patches.
    mesh = teapot_mesh(subdivisions)
    assert len(mesh.triangles) == 64 * subdivisions**2 - 8 * subdivisions
    assert mesh.dropped_triangles == 0


@pytest.mark.parametrize("subdivisions", [0, -1, 1, 1.5, True, 10**9, "12", None, np.nan])
def test_bad_subdivisions_raise(subdivisions):
    with pytest.raises(ValueError, match="subdivisions"):
        teapot_mesh(subdivisions)


def test_scene_needs_no_file(tmp_path, monkeypatch):
    monkeypatch.setenv("SPECSHADE_MESHES", str(tmp_path / "absent"))
    scene = load_scene("teapot")
    assert scene.triangle_count == 64 * 12**2 - 8 * 12
    assert load_scene("teapot", subdivisions=4).triangle_count == 64 * 16 - 32
    with pytest.raises(ValueError, match="subdivisions"):
        load_scene("teapot", subdivisions=0)
