r"""Triangle meshes: validation, welding and smooth normals.

A :class:`Mesh` is what the renderer draws: world-space positions, triangles indexing them,
one unit normal per vertex and a :class:`~specshade.render.material.Material`. Files in any
format trimesh reads (OBJ, PLY, STL, GLB, ...) become meshes with
:func:`specshade.render.mesh_files.load_mesh_file`.

Normals
-------
A file's own vertex normals are used when it has them (``normals="auto"``). Otherwise, or
with ``normals="compute"``, :func:`smooth_normals` computes them: vertices are first welded
by position (meshes such as the Utah teapot repeat positions along patch seams, and normals
averaged per vertex index would show those seams), then each corner of each triangle gets
the weighted mean of the normals of the triangles around its vertex whose normal lies
within ``crease_angle`` of its own. Edges sharper than the crease angle so stay sharp, and
the vertex is split there.

Welding is local: two positions are one vertex when they are equal, or closer than
``weld_tolerance`` times the shortest edge at either of them, so a part far away or much
larger than the rest changes nothing about how the rest is welded. After welding, the
winding of each edge-connected part is made consistent (each part keeps the orientation most
of its triangles had): a triangle wound the other way round would otherwise face away from
its neighbours, count as a crease and show as a faceted patch.

Weights are the corner angles (``weighting="angle"``, :cite:`Thurmer1998`: the result does
not depend on how a surface is cut into triangles) or the triangle areas
(``weighting="area"``).

References
----------
G. Thürmer and C. A. Wüthrich, "Computing vertex normals from polygonal facets",
Journal of Graphics Tools 3(1), 1998, pp. 43-46.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace
from functools import cached_property

import numpy as np
from numba import njit

from .._validation import validate_choice
from .parallel import run_in_parallel
from .winding import consistent_winding

NORMAL_SOURCES = ("auto", "file", "compute")
WEIGHTINGS = ("angle", "area")
DEFAULT_CREASE_ANGLE = 60.0
# Positions closer than this fraction of the shortest edge at either of them are one vertex.
DEFAULT_WELD_TOLERANCE = 1e-4
MAX_COORDINATE = 1e150
MESH_EXTENSIONS = (".obj", ".ply", ".stl", ".glb", ".gltf", ".off")
FORMAT_NAMES = {
    "obj": "OBJ",
    "ply": "PLY",
    "stl": "STL",
    "glb": "GLB",
    "gltf": "glTF",
    "off": "OFF",
}


@dataclass(frozen=True)
class Mesh:
    """A triangle mesh ready to draw.

    Attributes
    ----------
    positions
        ``(V, 3)`` float64 vertex positions, in world coordinates.
    triangles
        ``(F, 3)`` int64 vertex indices, counter-clockwise seen from the front.
    normals
        ``(V, 3)`` float64 unit vertex normals, in world coordinates.
    material
        The mesh's :class:`~specshade.render.scene.Material`.
    name
        For messages and listings.
    dropped_triangles
        How many zero-area triangles were removed while building the mesh.
    """

    positions: np.ndarray
    triangles: np.ndarray
    normals: np.ndarray
    material: object = None
    name: str = "mesh"
    dropped_triangles: int = 0

    @cached_property
    def bounds(self) -> np.ndarray:
        """``(2, 3)``: the lowest and highest corner of the bounding box, world coordinates."""
        bounds = np.stack([self.positions.min(axis=0), self.positions.max(axis=0)])
        bounds.setflags(write=False)
        return bounds

    def with_material(self, material) -> Mesh:
        """The same mesh with another material."""
        return replace(self, material=material)


def make_mesh(
    positions,
    triangles,
    normals=None,
    *,
    material=None,
    name: str = "mesh",
    crease_angle: float = DEFAULT_CREASE_ANGLE,
    weighting: str = "angle",
    weld_tolerance: float = DEFAULT_WELD_TOLERANCE,
) -> Mesh:
    """Validate arrays and build a :class:`Mesh`, computing normals where none are given.

    Parameters
    ----------
    positions
        ``(V, 3)`` vertex positions, finite.
    triangles
        ``(F, 3)`` integer indices into ``positions`` (a list of polygons of any size is also
        accepted and fan-triangulated).
    normals
        ``(V, 3)`` vertex normals, or ``None`` to compute smooth ones (see the module notes).
    material, name
        Stored on the mesh.
    crease_angle
        Degrees, in [0, 180]: edges between triangles whose normals differ by more stay sharp.
    weighting
        ``"angle"`` or ``"area"``: the weight of each triangle's normal in a vertex normal.
    weld_tolerance
        In [0, 1): before smooth normals are computed, positions closer than this fraction
        of the shortest edge at either of them are welded (equal positions always are).

    Returns
    -------
    Mesh
        Its arrays are read-only copies: the caller's arrays are never modified nor shared.

    Raises
    ------
    ValueError
        For non-finite positions or normals, indices out of range, wrong shapes, or a mesh
        with no triangle of nonzero area.
    """
    positions = as_positions(positions, name)
    triangles = _as_triangles(triangles, len(positions), name)
    crease_angle = check_crease_angle(crease_angle)
    weld_tolerance = check_weld_tolerance(weld_tolerance)
    validate_choice(weighting, WEIGHTINGS, "weighting")
    if normals is not None:
        try:
            normals = np.array(normals, dtype=np.float64)  # a copy: the caller's stays as it is
        except (TypeError, ValueError) as error:
            raise ValueError(f"mesh {name!r}: normals are not numbers: {error}") from None
        if normals.shape != positions.shape:
            raise ValueError(
                f"mesh {name!r}: normals have shape {normals.shape}, positions {positions.shape}"
            )
        if not np.all(np.isfinite(normals)):
            raise ValueError(f"mesh {name!r}: normals contain NaN or infinite values")
    keep = nonzero_area(positions, triangles)
    dropped = int(len(triangles) - keep.sum())
    triangles = triangles[keep]
    if normals is None:
        positions, triangles, normals, collapsed = smooth_normals(
            positions, triangles, crease_angle, weighting, weld_tolerance
        )
        dropped += collapsed
    else:
        normals = _unit_or_face_normals(positions, triangles, normals)
    if len(triangles) == 0:
        raise ValueError(f"mesh {name!r} has no triangle of nonzero area")
    positions, triangles, normals = _referenced_only(positions, triangles, normals)
    for array in (positions, triangles, normals):
        array.setflags(write=False)
    return Mesh(positions, triangles, normals, material, name, dropped)


def as_positions(positions, name: str) -> np.ndarray:
    try:
        positions = np.array(positions, dtype=np.float64)  # a copy: the caller's stays as it is
    except (TypeError, ValueError) as error:
        raise ValueError(f"mesh {name!r}: positions are not numbers: {error}") from None
    if positions.ndim != 2 or positions.shape[1] != 3:
        raise ValueError(f"mesh {name!r}: positions must have shape (V, 3), got {positions.shape}")
    if len(positions) < 3:
        raise ValueError(f"mesh {name!r} is empty: it has {len(positions)} vertices")
    bad = ~np.all(np.isfinite(positions), axis=1)
    if bad.any():
        count = int(bad.sum())
        raise ValueError(
            f"mesh {name!r}: {count} {'vertex has' if count == 1 else 'vertices have'} NaN or "
            f"infinite coordinates (first at index {int(np.argmax(bad))})"
        )
    largest = float(np.max(np.abs(positions)))
    if largest > MAX_COORDINATE:
        # Squares and cross products of such coordinates overflow float64.
        raise ValueError(
            f"mesh {name!r}: coordinates up to {largest:g} are too large "
            f"(at most {MAX_COORDINATE:g})"
        )
    return np.ascontiguousarray(positions)


def _as_triangles(triangles, vertex_count: int, name: str) -> np.ndarray:
    if isinstance(triangles, (list, tuple)) and triangles and not _is_rectangular(triangles):
        triangles = fan_triangulate(triangles)
    array = np.array(triangles)  # a copy: the caller's stays as it is
    if array.size == 0:
        raise ValueError(f"mesh {name!r} is empty: it has no faces")
    if array.ndim != 2 or array.shape[1] < 3:
        raise ValueError(f"mesh {name!r}: faces must have shape (F, k >= 3), got {array.shape}")
    if array.dtype.kind not in "iu":
        if array.dtype.kind != "f" or not np.all(np.isfinite(array)) or np.any(array % 1):
            raise ValueError(f"mesh {name!r}: face indices must be integers")
    # Checked before the cast, which would wrap a huge index (uint64, float) into range.
    low, high = int(array.min()), int(array.max())
    if low < 0 or high >= vertex_count:
        raise ValueError(
            f"mesh {name!r}: face indices must lie in [0, {vertex_count - 1}], "
            f"found {low if low < 0 else high}"
        )
    array = array.astype(np.int64)
    if array.shape[1] > 3:
        array = fan_triangulate(array)
    return np.ascontiguousarray(array)


def _is_rectangular(faces) -> bool:
    return len({len(face) for face in faces}) == 1


def fan_triangulate(polygons) -> np.ndarray:
    """Triangles ``(p0, p_i, p_{i+1})`` of each convex polygon, in order.

    Examples
    --------
    >>> fan_triangulate([[0, 1, 2, 3], [3, 2, 4]]).tolist()
    [[0, 1, 2], [0, 2, 3], [3, 2, 4]]
    """
    triangles: list[tuple[int, int, int]] = []
    for polygon in polygons:
        polygon = [int(i) for i in polygon]
        if len(polygon) < 3:
            raise ValueError(f"a face needs at least 3 vertices, got {polygon}")
        triangles.extend(
            (polygon[0], polygon[i], polygon[i + 1]) for i in range(1, len(polygon) - 1)
        )
    return np.asarray(triangles, dtype=np.int64).reshape(-1, 3)


def closed_grid_corners(segments: int, sides: int) -> tuple[np.ndarray, ...]:
    """``(a, b, c, d)``: the vertex indices of each quad of a grid closed in both directions
    (a torus's or a tube's), vertex ``(i, j)`` stored at ``i * sides + j``.

    ``a = (i, j)``, ``b = (i + 1, j)``, ``c = (i + 1, j + 1)``, ``d = (i, j + 1)``, each index
    wrapping around; arrays of shape ``(segments, sides)``.

    Examples
    --------
    >>> [int(corner[1, 2]) for corner in closed_grid_corners(2, 3)]
    [5, 2, 0, 3]
    """
    i, j = np.meshgrid(np.arange(segments), np.arange(sides), indexing="ij")
    following_i, following_j = (i + 1) % segments, (j + 1) % sides
    return (
        i * sides + j,
        following_i * sides + j,
        following_i * sides + following_j,
        i * sides + following_j,
    )


def check_weld_tolerance(weld_tolerance) -> float:
    try:
        value = float(weld_tolerance)
    except (TypeError, ValueError):
        raise ValueError(f"weld_tolerance = {weld_tolerance!r} must be a number") from None
    if not (0.0 <= value < 1.0):
        # From 1 up, the two ends of an edge could be welded into one vertex.
        raise ValueError(f"weld_tolerance = {weld_tolerance!r} must be in [0, 1)")
    return value


def check_crease_angle(crease_angle) -> float:
    try:
        value = float(crease_angle)
    except (TypeError, ValueError):
        raise ValueError(f"crease_angle = {crease_angle!r} must be a number of degrees") from None
    if not (0.0 <= value <= 180.0):
        raise ValueError(f"crease_angle = {crease_angle!r} must be in [0, 180] degrees")
    return value


def nonzero_area(positions: np.ndarray, triangles: np.ndarray) -> np.ndarray:
    """Boolean mask of the triangles with three distinct vertices and a nonzero area."""
    a, b, c = (positions[triangles[:, i]] for i in range(3))
    doubled_area = np.linalg.norm(np.cross(b - a, c - a), axis=1)
    distinct = (
        (triangles[:, 0] != triangles[:, 1])
        & (triangles[:, 1] != triangles[:, 2])
        & (triangles[:, 0] != triangles[:, 2])
    )
    return distinct & (doubled_area > 0.0)


def face_normals(positions: np.ndarray, triangles: np.ndarray) -> np.ndarray:
    """Unit normals of the triangles (counter-clockwise front), world coordinates."""
    a, b, c = (positions[triangles[:, i]] for i in range(3))
    cross = np.cross(b - a, c - a)
    length = np.linalg.norm(cross, axis=1, keepdims=True)
    return cross / np.where(length > 0.0, length, 1.0)


def _unit_or_face_normals(positions, triangles, normals) -> np.ndarray:
    """Normalize given normals; a zero normal takes the mean of its triangles' normals."""
    length = np.linalg.norm(normals, axis=1)
    unit = normals / np.where(length > 0.0, length, 1.0)[:, None]
    zero = length == 0.0
    if zero.any():
        fallback = np.zeros_like(unit)
        per_face = face_normals(positions, triangles)
        for corner in range(3):
            np.add.at(fallback, triangles[:, corner], per_face)
        fallback_length = np.linalg.norm(fallback, axis=1)
        fallback /= np.where(fallback_length > 0.0, fallback_length, 1.0)[:, None]
        fallback[fallback_length == 0.0] = (0.0, 0.0, 1.0)
        unit[zero] = fallback[zero]
    return unit


def _referenced_only(positions, triangles, normals):
    """Drop vertices that no triangle uses (they would only widen the bounds)."""
    used = np.zeros(len(positions), dtype=bool)
    used[triangles] = True
    if used.all():
        return positions, triangles, normals
    remap = np.cumsum(used) - 1
    return positions[used].copy(), remap[triangles], normals[used].copy()


def weld(positions: np.ndarray, tolerance: float = DEFAULT_WELD_TOLERANCE, triangles=None):
    """Merge vertices at the same position: return ``(unique_positions, index_of_each)``.

    Equal positions always merge. Given ``triangles``, two positions also merge when they are
    at most ``tolerance`` times the shortest edge at either of them apart: the tolerance
    follows the local size of the surface, never the extent of the whole mesh, so a part far
    away or much larger than the rest changes nothing about how the rest is welded.
    Unique positions come in lexicographic order; a merged group takes its first member's.

    Examples
    --------
    >>> positions = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0], [1e-6, 0, 0], [0, -1, 0.0]])
    >>> unique, index = weld(positions, 1e-4, np.array([[0, 1, 2], [3, 4, 1]]))
    >>> len(unique), index.tolist()
    (4, [1, 3, 2, 1, 0])
    """
    positions = np.asarray(positions, dtype=np.float64)
    unique, inverse = np.unique(positions, axis=0, return_inverse=True)
    inverse = inverse.reshape(-1)
    if triangles is None or tolerance <= 0.0 or len(unique) < 2:
        return unique, inverse
    triangles = inverse[np.asarray(triangles, dtype=np.int64)]
    radius = tolerance * _shortest_edges(unique, triangles)
    pairs = _pairs_within(unique, radius)
    if len(pairs) == 0:
        return unique, inverse
    from scipy.sparse import coo_matrix
    from scipy.sparse.csgraph import connected_components

    count = len(unique)
    graph = coo_matrix((np.ones(len(pairs)), (pairs[:, 0], pairs[:, 1])), shape=(count, count))
    _, group = connected_components(graph, directed=False)
    first = np.full(group.max() + 1, count, dtype=np.int64)
    np.minimum.at(first, group, np.arange(count))
    # Groups in the order of their first members, which keeps the lexicographic order.
    rank = np.empty(len(first), dtype=np.int64)
    rank[np.argsort(first)] = np.arange(len(first))
    return unique[np.sort(first)], rank[group][inverse]


def _shortest_edges(positions: np.ndarray, triangles: np.ndarray) -> np.ndarray:
    """The length of the shortest edge of nonzero length at each vertex, 0 where it has none."""
    shortest = np.full(len(positions), np.inf)
    for corner in range(3):
        start, end = triangles[:, corner], triangles[:, (corner + 1) % 3]
        length = np.linalg.norm(positions[end] - positions[start], axis=1)
        length = np.where(length > 0.0, length, np.inf)
        np.minimum.at(shortest, start, length)
        np.minimum.at(shortest, end, length)
    shortest[np.isinf(shortest)] = 0.0
    return shortest


def _pairs_within(positions: np.ndarray, radius: np.ndarray) -> np.ndarray:
    """``(P, 2)`` pairs ``i < j`` of vertices at most ``min(radius[i], radius[j])`` apart."""
    from scipy.spatial import cKDTree

    tree = cKDTree(positions)
    # Most vertices have no other within their radius: find those that do first.
    distance, _ = tree.query(positions, k=2)
    near = np.flatnonzero((distance[:, 1] <= radius) & (radius > 0.0))
    if len(near) == 0:
        return np.zeros((0, 2), dtype=np.int64)
    found = tree.query_ball_point(positions[near], radius[near], return_sorted=False)
    first = np.repeat(near, [len(neighbours) for neighbours in found])
    second = np.fromiter(
        (j for neighbours in found for j in neighbours), dtype=np.int64, count=len(first)
    )
    apart = np.linalg.norm(positions[first] - positions[second], axis=1)
    keep = (first < second) & (apart <= np.minimum(radius[first], radius[second]))
    return np.stack([first[keep], second[keep]], axis=1)


def smooth_normals(
    positions: np.ndarray,
    triangles: np.ndarray,
    crease_angle: float = DEFAULT_CREASE_ANGLE,
    weighting: str = "angle",
    weld_tolerance: float = DEFAULT_WELD_TOLERANCE,
):
    """Weld by position, then compute per-corner normals that keep creases sharp.

    The winding of each edge-connected part is made consistent after welding and before
    the normals are computed (:func:`consistent_winding`); the returned triangles carry it.

    Parameters
    ----------
    positions : numpy.ndarray, shape (V, 3)
        Vertex positions, finite (not checked here: :func:`make_mesh` checks them).
    triangles : numpy.ndarray, shape (F, 3)
        Integer indices into ``positions``.
    crease_angle : float, default 60.0
        Degrees, in [0, 180]: edges between triangles whose normals differ by more stay sharp.
    weighting : {"angle", "area"}, default "angle"
        The weight of each triangle's normal in a vertex normal.
    weld_tolerance : float, default 1e-4
        In [0, 1): positions closer than this fraction of the shortest edge at either of
        them are welded (equal positions always are).

    Returns
    -------
    positions, triangles, normals, collapsed
        The new vertex arrays (a welded vertex is split once per distinct corner normal
        around it) and the number of triangles that welding collapsed to zero area.
    """
    welded, index = weld(positions, weld_tolerance, triangles)
    triangles = index[triangles]
    keep = nonzero_area(welded, triangles)
    collapsed = int(len(triangles) - keep.sum())
    triangles = np.ascontiguousarray(triangles[keep])
    if len(triangles) == 0:
        return welded, triangles, np.zeros_like(welded), collapsed
    triangles, _ = consistent_winding(triangles)
    unit_face = face_normals(welded, triangles)
    weights = _corner_weights(welded, triangles, weighting)
    order, offsets = _vertex_corners(triangles, len(welded))
    cos_crease = math.cos(math.radians(crease_angle))
    corner_normals = np.empty((len(triangles), 3, 3))
    run_in_parallel(
        _corner_normals,
        len(triangles),
        triangles,
        unit_face,
        weights,
        order,
        offsets,
        cos_crease,
        corner_normals,
    )
    # One output vertex per distinct (welded vertex, corner normal): corners of the same
    # smoothing group sum the same terms in the same order, so their normals are bit-equal.
    keys = np.concatenate(
        [triangles.reshape(-1, 1).astype(np.float64), corner_normals.reshape(-1, 3)], axis=1
    )
    unique, inverse = np.unique(keys, axis=0, return_inverse=True)
    new_positions = welded[unique[:, 0].astype(np.int64)]
    return new_positions, inverse.reshape(-1, 3).astype(np.int64), unique[:, 1:].copy(), collapsed


def _corner_weights(positions, triangles, weighting: str) -> np.ndarray:
    corners = positions[triangles]  # (F, 3, 3), world coordinates
    if weighting == "area":
        cross = np.cross(corners[:, 1] - corners[:, 0], corners[:, 2] - corners[:, 0])
        area = 0.5 * np.linalg.norm(cross, axis=1)
        return np.repeat(area[:, None], 3, axis=1)
    weights = np.empty(triangles.shape, dtype=np.float64)
    for corner in range(3):
        u = corners[:, (corner + 1) % 3] - corners[:, corner]
        v = corners[:, (corner + 2) % 3] - corners[:, corner]
        # atan2 of |u x v| and u . v: accurate for tiny and near-flat angles alike.
        weights[:, corner] = np.arctan2(
            np.linalg.norm(np.cross(u, v), axis=1), np.einsum("ij,ij->i", u, v)
        )
    return weights


def _vertex_corners(triangles: np.ndarray, vertex_count: int):
    """CSR lists of the corners (``3 * face + corner``) around each vertex, in corner order."""
    flat = triangles.reshape(-1)
    order = np.argsort(flat, kind="stable")
    counts = np.bincount(flat, minlength=vertex_count)
    offsets = np.zeros(vertex_count + 1, dtype=np.int64)
    np.cumsum(counts, out=offsets[1:])
    return order.astype(np.int64), offsets


@njit(cache=True, nogil=True)
def _corner_normals(
    first, end, step, triangles, unit_face, weights, order, offsets, cos_crease, out
):
    for face in range(first, end, step):
        for corner in range(3):
            vertex = triangles[face, corner]
            sx = 0.0
            sy = 0.0
            sz = 0.0
            for slot in range(offsets[vertex], offsets[vertex + 1]):
                other = order[slot] // 3
                other_corner = order[slot] % 3
                cosine = (
                    unit_face[face, 0] * unit_face[other, 0]
                    + unit_face[face, 1] * unit_face[other, 1]
                    + unit_face[face, 2] * unit_face[other, 2]
                )
                if other == face or cosine >= cos_crease:
                    w = weights[other, other_corner]
                    sx += w * unit_face[other, 0]
                    sy += w * unit_face[other, 1]
                    sz += w * unit_face[other, 2]
            length = math.sqrt(sx * sx + sy * sy + sz * sz)
            if length > 0.0:
                out[face, corner, 0] = sx / length
                out[face, corner, 1] = sy / length
                out[face, corner, 2] = sz / length
            else:  # opposite triangles cancel: fall back to the triangle's own normal
                out[face, corner, 0] = unit_face[face, 0]
                out[face, corner, 1] = unit_face[face, 1]
                out[face, corner, 2] = unit_face[face, 2]
