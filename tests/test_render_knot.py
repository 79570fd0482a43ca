"""The knotted tube: size, exact normals, a closed outward surface, arguments.

The references are closed forms written here: the trefoil's centre curve, the tube as the
set of points at distance r from it (so the normal at a point is the unit vector from its
nearest curve point), and the tube's volume, pi r^2 times the curve's length.
"""

from __future__ import annotations

import numpy as np
import pytest
import trimesh
from scipy.integrate import quad
from scipy.optimize import minimize_scalar
from scipy.spatial import cKDTree

from specshade.render import knot_mesh, load_scene
from specshade.render.knot import KNOT_MAJOR_RADIUS as R
from specshade.render.knot import KNOT_MINOR_RADIUS as A
from specshade.render.knot import KNOT_P as P
from specshade.render.knot import KNOT_Q as Q
from specshade.render.knot import KNOT_TUBE_RADIUS as TUBE
from specshade.render.mesh import face_normals


def centre_curve(t):
    t = np.asarray(t, dtype=np.float64)
    return np.stack(
        [
            (R + A * np.cos(Q * t)) * np.cos(P * t),
            (R + A * np.cos(Q * t)) * np.sin(P * t),
            A * np.sin(Q * t),
        ],
        axis=-1,
    )


def curve_speed(t):
    step = 1e-6  # central difference of the curve written above
    return float(np.linalg.norm(centre_curve(t + step) - centre_curve(t - step)) / (2 * step))


def nearest_curve_points(points):
    """The point of the centre curve nearest each of ``points``: a dense sample, refined."""
    samples_t = np.linspace(0.0, 2.0 * np.pi, 100_000, endpoint=False)
    _, nearest = cKDTree(centre_curve(samples_t)).query(points)
    spacing = samples_t[1]
    feet = np.empty_like(points)
    for index, (point, start) in enumerate(zip(points, samples_t[nearest])):
        found = minimize_scalar(
            lambda t: float(np.sum((centre_curve(t) - point) ** 2)),
            bounds=(start - 2 * spacing, start + 2 * spacing),
            method="bounded",
            options={"xatol": 1e-12},
        )
        feet[index] = centre_curve(found.x)
    return feet


def test_heavy_enough_for_frame_timings():
    mesh = knot_mesh()
    assert len(mesh.triangles) == 2 * 1024 * 64 >= 100_000
    assert len(mesh.positions) == 1024 * 64 and mesh.dropped_triangles == 0
    assert len(knot_mesh(segments=100, sides=12).triangles) == 2 * 100 * 12


def test_vertices_lie_at_the_tube_radius_with_the_exact_normal(rng):
    mesh = knot_mesh()
    chosen = rng.choice(len(mesh.positions), 2000, replace=False)
    points = mesh.positions[chosen]
    feet = nearest_curve_points(points)
    offsets = points - feet
    np.testing.assert_allclose(np.linalg.norm(offsets, axis=1), TUBE, rtol=1e-9)
    np.testing.assert_allclose(mesh.normals[chosen], offsets / TUBE, atol=1e-6)
    assert np.all(np.isfinite(mesh.normals))
    np.testing.assert_allclose(np.linalg.norm(mesh.normals, axis=1), 1.0, atol=1e-12)


def test_face_normals_agree_and_converge():
    def largest_angle(segments, sides):
        mesh = knot_mesh(segments, sides)
        faces = face_normals(mesh.positions, mesh.triangles)
        cosine = np.einsum("fk,fck->fc", faces, mesh.normals[mesh.triangles]).min()
        return float(np.arccos(min(cosine, 1.0)))

    # First order in the step: halving both steps halves the angle.
    coarse, fine = largest_angle(256, 16), largest_angle(512, 32)
    assert fine < 0.6 * coarse
    # A corner's normal and the triangle's (the normal near its centroid) differ by about
    # half the diagonal of a cell, whose longer side is the step around the tube.
    assert np.degrees(largest_angle(1024, 64)) < 0.75 * 360.0 / 64


def test_closed_outward_surface_with_the_tube_volume():
    mesh = knot_mesh()
    surface = trimesh.Trimesh(mesh.positions, mesh.triangles, process=False)
    assert surface.is_watertight and surface.is_winding_consistent
    # Pappus for tubes: a tube of radius r around a curve of length L, free of overlaps,
    # encloses pi r^2 L; positive since the triangles face outwards.
    length, _ = quad(curve_speed, 0.0, 2.0 * np.pi, limit=200)
    assert surface.volume == pytest.approx(np.pi * TUBE**2 * length, rel=5e-3)


def test_scene_needs_no_file(tmp_path, monkeypatch):
    monkeypatch.setenv("SPECSHADE_MESHES", str(tmp_path / "absent"))
    assert load_scene("knot").triangle_count == 2 * 1024 * 64


@pytest.mark.parametrize(
    "kwargs, needle",
    [
        ({"segments": 2}, "segments"),
        ({"sides": 0}, "sides"),
        ({"sides": True}, "sides"),
        ({"segments": 10.5}, "segments"),
        ({"p": 2, "q": 4}, "coprime"),
        ({"p": 0}, "p"),
        ({"segments": 1 << 16, "sides": 1 << 8}, "vertices"),
    ],
)
def test_bad_arguments_raise(kwargs, needle):
    with pytest.raises(ValueError, match=needle):
        knot_mesh(**kwargs)
