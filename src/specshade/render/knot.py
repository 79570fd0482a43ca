r"""A tube around a torus knot: a heavy built-in mesh with exact normals.

The centre curve is the $(p, q)$ torus knot

$$C(t) = \big((R + a\cos qt)\cos pt,\ (R + a\cos qt)\sin pt,\ a\sin qt\big),
\qquad t \in [0, 2\pi),$$

which winds $p$ times around the z axis and $q$ times through the hole (the trefoil for
$(2, 3)$). The tube of radius $r$ around it is

$$S(t, \theta) = C(t) + r\,n(t, \theta), \qquad n = \cos\theta\,N(t) + \sin\theta\,B(t),$$

with $N$ and $B$ the principal normal and binormal of the Frenet frame (periodic, since the
curvature of a torus knot never vanishes). $n$ is exactly the surface's unit normal, in any
frame perpendicular to the curve: $\partial S/\partial\theta = r\,\partial n/\partial\theta$
is perpendicular to the unit vector $n$, and
$n \cdot \partial S/\partial t = n \cdot C' + r\, n \cdot \partial n/\partial t = 0$. So
every vertex carries its exact normal, nothing is estimated from triangles, and the surface
is the set of points at distance $r$ from the curve (while $r$ stays below the curve's
radius of curvature and half the distance between its strands: 0.77 and 0.4 for the
defaults, with $r = 0.3$).

The knot lies in the xy plane, seen from $+z$; its many bends give highlights of every
size, which is what a frame benchmark should shade.

Examples
--------
>>> mesh = knot_mesh(segments=64, sides=8)
>>> len(mesh.triangles) == 2 * 64 * 8
True
"""

from __future__ import annotations

import math
import numbers
from functools import lru_cache

import numpy as np

from .material import Material
from .mesh import Mesh, closed_grid_corners, make_mesh

KNOT_P = 2
KNOT_Q = 3
KNOT_MAJOR_RADIUS = 1.0  # R
KNOT_MINOR_RADIUS = 0.4  # a
KNOT_TUBE_RADIUS = 0.3  # r
DEFAULT_SEGMENTS = 1024
DEFAULT_SIDES = 64
MAX_VERTICES = 1 << 22


def knot_curve(
    t,
    p: int = KNOT_P,
    q: int = KNOT_Q,
    major: float = KNOT_MAJOR_RADIUS,
    minor: float = KNOT_MINOR_RADIUS,
):
    """$C(t)$, $C'(t)$ and $C''(t)$ of the torus knot, each ``(len(t), 3)``."""
    t = np.asarray(t, dtype=np.float64)
    cos_p, sin_p = np.cos(p * t), np.sin(p * t)
    cos_q, sin_q = np.cos(q * t), np.sin(q * t)
    rho = major + minor * cos_q
    rho_1 = -minor * q * sin_q
    rho_2 = -minor * q * q * cos_q
    point = np.stack([rho * cos_p, rho * sin_p, minor * sin_q], axis=-1)
    first = np.stack(
        [rho_1 * cos_p - p * rho * sin_p, rho_1 * sin_p + p * rho * cos_p, minor * q * cos_q],
        axis=-1,
    )
    second = np.stack(
        [
            rho_2 * cos_p - 2.0 * p * rho_1 * sin_p - p * p * rho * cos_p,
            rho_2 * sin_p + 2.0 * p * rho_1 * cos_p - p * p * rho * sin_p,
            -minor * q * q * sin_q,
        ],
        axis=-1,
    )
    return point, first, second


def _check_count(value, what: str, low: int) -> int:
    if isinstance(value, bool) or not isinstance(value, numbers.Integral) or value < low:
        raise ValueError(f"{what} = {value!r} must be an integer of at least {low}")
    return int(value)


def knot_mesh(
    segments: int = DEFAULT_SEGMENTS,
    sides: int = DEFAULT_SIDES,
    p: int = KNOT_P,
    q: int = KNOT_Q,
    material=None,
) -> Mesh:
    """The tube around the $(p, q)$ torus knot, ``segments`` rings of ``sides`` vertices.

    Parameters
    ----------
    segments : int, default 1024
        Rings along the curve, at least 3. The mesh has ``2 * segments * sides``
        triangles: 131072 by default.
    sides : int, default 64
        Vertices around each ring, at least 3.
    p, q : int, default 2 and 3
        Coprime positive integers: turns around the z axis and through the hole.
    material
        The mesh's :class:`~specshade.render.scene.Material` (the default one if ``None``).

    Returns
    -------
    Mesh
        The knot, named ``"knot"``, with exact normals; the arrays of the last four
        ``(segments, sides, p, q)`` asked for are cached.

    Raises
    ------
    ValueError
        For counts that are not integers of at least 3, more than 2**22 vertices, or ``p``
        and ``q`` that are not coprime positive integers (the curve would not be a knot).
    """

    segments = _check_count(segments, "segments", 3)
    sides = _check_count(sides, "sides", 3)
    p = _check_count(p, "p", 1)
    q = _check_count(q, "q", 1)
    if math.gcd(p, q) != 1:
        raise ValueError(f"p = {p} and q = {q} must be coprime")
    if segments * sides > MAX_VERTICES:
        raise ValueError(
            f"segments * sides = {segments * sides} is more than {MAX_VERTICES} vertices"
        )
    positions, triangles, normals = _knot_arrays(segments, sides, p, q)
    return make_mesh(positions, triangles, normals, material=material or Material(), name="knot")


@lru_cache(maxsize=4)
def _knot_arrays(segments: int, sides: int, p: int, q: int):
    t = np.arange(segments) * (2.0 * np.pi / segments)
    theta = np.arange(sides) * (2.0 * np.pi / sides)
    point, first, second = knot_curve(t, p, q)
    tangent = first / np.linalg.norm(first, axis=1, keepdims=True)
    binormal = np.cross(first, second)
    binormal /= np.linalg.norm(binormal, axis=1, keepdims=True)
    normal = np.cross(binormal, tangent)
    ring = (
        np.cos(theta)[None, :, None] * normal[:, None, :]
        + np.sin(theta)[None, :, None] * binormal[:, None, :]
    )  # (segments, sides, 3): the surface normals, world coordinates
    positions = point[:, None, :] + KNOT_TUBE_RADIUS * ring
    a, b, c, d = closed_grid_corners(segments, sides)
    # (T, N, B) is right-handed, so T x dn/dtheta = -n: the quad goes around theta first,
    # then along t, to be counter-clockwise seen from outside.
    triangles = np.stack([np.stack([a, d, c], -1), np.stack([a, c, b], -1)], axis=2)
    return positions.reshape(-1, 3), triangles.reshape(-1, 3), ring.reshape(-1, 3)
