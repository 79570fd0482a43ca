"""One orientation for each edge-connected part of a triangle mesh.

After welding, a triangle wound the other way round from its neighbours would face away
from them, count as a crease and show as a faceted patch; :func:`consistent_winding`
turns each part to the orientation most of its triangles have.
"""

from __future__ import annotations

import numpy as np
from numba import njit


def consistent_winding(triangles: np.ndarray):
    """Reverse triangles so that each edge-connected part is wound one way.

    Two triangles sharing an edge (an edge of exactly two triangles) are wound alike when
    they run along it in opposite directions. Each part keeps the orientation that most of its
    triangles had, so a part wound consistently is left as it is. Returns
    ``(triangles, reversed_count)``.

    Notes
    -----
    ``trimesh.repair.fix_winding`` walks the same graph pair by pair in Python (seconds for
    the Stanford bunny) and keeps the first triangle's orientation, not the majority's.

    Examples
    --------
    >>> fixed, count = consistent_winding(np.array([[0, 1, 2], [2, 1, 3], [3, 1, 4], [5, 4, 3]]))
    >>> fixed.tolist(), count
    ([[0, 1, 2], [2, 1, 3], [3, 1, 4], [3, 4, 5]], 1)
    """
    triangles = np.asarray(triangles, dtype=np.int64)
    face_count = len(triangles)
    if face_count < 2:
        return triangles.copy(), 0
    start = triangles.reshape(-1)
    end = triangles[:, [1, 2, 0]].reshape(-1)
    low, high = np.minimum(start, end), np.maximum(start, end)
    order = np.lexsort((high, low))
    low, high = low[order], high[order]
    new_edge = np.ones(len(order), dtype=bool)
    new_edge[1:] = (low[1:] != low[:-1]) | (high[1:] != high[:-1])
    edge_start = np.flatnonzero(new_edge)
    uses = np.diff(np.append(edge_start, len(order)))
    # Manifold edges only: where three or more triangles meet, no winding is the right one.
    shared = edge_start[uses == 2]
    one, two = order[shared], order[shared + 1]
    one_face, two_face = one // 3, two // 3
    # Both running low to high (or both high to low) means one of the two is reversed.
    differ = (start[one] < end[one]) == (start[two] < end[two])
    distinct = one_face != two_face
    one_face, two_face, differ = one_face[distinct], two_face[distinct], differ[distinct]
    neighbours_of = np.concatenate([one_face, two_face])
    neighbour = np.concatenate([two_face, one_face])
    relation = np.concatenate([differ, differ])
    by_face = np.argsort(neighbours_of, kind="stable")
    offsets = np.zeros(face_count + 1, dtype=np.int64)
    np.cumsum(np.bincount(neighbours_of, minlength=face_count), out=offsets[1:])
    reverse = np.zeros(face_count, dtype=np.bool_)
    part = np.full(face_count, -1, dtype=np.int64)
    _winding_walk(offsets, neighbour[by_face], relation[by_face], reverse, part)
    # Each part keeps its majority orientation.
    reversed_share = np.bincount(part, weights=reverse) / np.bincount(part)
    reverse ^= reversed_share[part] > 0.5
    fixed = triangles.copy()
    fixed[reverse] = fixed[reverse][:, ::-1]
    return fixed, int(reverse.sum())


@njit(cache=True, nogil=True)
def _winding_walk(offsets, neighbours, differ, reverse, part):
    """Breadth-first through each part: a neighbour wound differently gets the other state."""
    queue = np.empty(len(reverse), dtype=np.int64)
    parts = 0
    for seed in range(len(reverse)):
        if part[seed] >= 0:
            continue
        part[seed] = parts
        head, tail = 0, 1
        queue[0] = seed
        while head < tail:
            face = queue[head]
            head += 1
            for slot in range(offsets[face], offsets[face + 1]):
                other = neighbours[slot]
                if part[other] < 0:
                    part[other] = parts
                    reverse[other] = reverse[face] != differ[slot]
                    queue[tail] = other
                    tail += 1
        parts += 1
    return parts
