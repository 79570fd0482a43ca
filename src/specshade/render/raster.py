r"""Vertex stage, clipping, triangle set-up, binning and rasterization.

The stages, in order:

1. :func:`vertex_stage` takes world positions to clip coordinates $(x_c, y_c, w_c)$ with
   $w_c = -z_{eye}$ (numpy, one matrix product).
2. :func:`clip_and_set_up` clips each triangle against the near plane $w_c \ge$ ``near`` and a
   guard band $|x_c|, |y_c| \le 2 w_c$ (Sutherland-Hodgman), fans the clipped polygon into
   triangles, projects and snaps their vertices to a fixed-point grid of 1/256 pixel, drops
   the ones of zero area and, optionally, the back faces. Each screen triangle keeps the
   barycentric coordinates of its corners in the original triangle, so varyings are always
   interpolated from the original vertices.
3. :func:`bin_triangles` lists, for each band of ``band_height`` rows, the triangles whose
   bounding box meets it, in triangle order.
4. :func:`rasterize` walks the bands in parallel
   (:func:`~specshade.render.parallel.run_in_parallel`).
   Each band owns its rows of the depth buffer and the triangle-id buffer, so there are no
   races and the result does not depend on the number of threads or their schedule.

Coverage uses integer edge functions on the snapped vertices, evaluated exactly, with the
top-left fill rule: a pixel centre exactly on an edge belongs to the triangle only if the
edge is a top edge (horizontal, interior below) or a left edge. Two triangles sharing an edge
therefore cover each pixel along it exactly once. Depth is $1/w_c$, interpolated linearly in
screen space (where it is exactly affine); the nearest fragment (largest $1/w_c$) wins and
ties go to the triangle listed first.

Front faces are counter-clockwise as the viewer sees them (in normalized device coordinates,
y up); in screen coordinates (y down) their signed area is negative. The set-up reorders every
screen triangle to positive area, the one orientation the rasterizer walks, and records
whether it was a front face.

A camera inside a mesh is handled by the near-plane clip: the parts of triangles behind the
near plane are cut away, never projected (no division by a $w_c \le 0$).
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np
from numba import njit

from .parallel import run_in_parallel

SUBPIXEL_BITS = 8
SUBPIXEL = 1 << SUBPIXEL_BITS
HALF_PIXEL = SUBPIXEL // 2
# Clip window in normalized device coordinates: the visible square is |x|, |y| <= 1; vertices
# beyond twice that are clipped, which bounds the fixed-point coordinates (and so keeps the
# 64-bit edge functions exact) however close to the eye a vertex lies.
GUARD_BAND = 2.0
# Polygon buffer size: a triangle clipped by 5 planes has at most 3 + 5 vertices.
_MAX_POLYGON = 16

STATE_HIDDEN = 0
STATE_FRONT = 1
STATE_BACK = 2


def vertex_stage(positions: np.ndarray, view: np.ndarray, projection) -> np.ndarray:
    """World positions ``(V, 3)`` to clip coordinates ``(V, 3)``: ``x_c, y_c, w_c``.

    ``view`` is the 4x4 world-to-eye matrix; ``projection`` is ``(s_x, s_y)``, the focal
    lengths: $x_c = s_x x_{eye}$, $y_c = s_y y_{eye}$, $w_c = -z_{eye}$.
    """
    eye = positions @ view[:3, :3].T + view[:3, 3]  # eye coordinates
    clip = np.empty_like(eye)  # clip coordinates
    clip[:, 0] = projection[0] * eye[:, 0]
    clip[:, 1] = projection[1] * eye[:, 1]
    clip[:, 2] = -eye[:, 2]
    return clip


@njit(cache=True, inline="always")
def _plane_distance(plane, x, y, w, near, guard):
    if plane == 0:
        return w - near
    if plane == 1:
        return guard * w - x
    if plane == 2:
        return guard * w + x
    if plane == 3:
        return guard * w - y
    return guard * w + y


@njit(cache=True)
def _all_inside(clip, i0, i1, i2, near, guard):
    for plane in range(5):
        for i in (i0, i1, i2):
            if _plane_distance(plane, clip[i, 0], clip[i, 1], clip[i, 2], near, guard) < 0.0:
                return False
    return True


@njit(cache=True)
def _clip_polygon(clip, i0, i1, i2, near, guard, poly, scratch):
    """Clip one triangle; fill ``poly[k] = (x_c, y_c, w_c, b0, b1, b2)``, return the count.

    The point on a crossing edge is always computed from its inside end towards its outside
    end, so the two triangles that share the edge compute the very same point.
    """
    count = 3
    corners = (i0, i1, i2)
    for k in range(3):
        index = corners[k]
        poly[k, 0] = clip[index, 0]
        poly[k, 1] = clip[index, 1]
        poly[k, 2] = clip[index, 2]
        for j in range(3):
            poly[k, 3 + j] = 1.0 if j == k else 0.0
    in_poly = True  # which buffer holds the current polygon
    for plane in range(5):
        source = poly if in_poly else scratch
        target = scratch if in_poly else poly
        out = 0
        for k in range(count):
            p = (k + count - 1) % count  # the previous vertex: edges run p -> k
            d_previous = _plane_distance(
                plane, source[p, 0], source[p, 1], source[p, 2], near, guard
            )
            d_current = _plane_distance(
                plane, source[k, 0], source[k, 1], source[k, 2], near, guard
            )
            if (d_current >= 0.0) != (d_previous >= 0.0):
                if d_current >= 0.0:
                    s = d_current / (d_current - d_previous)
                    for j in range(6):
                        target[out, j] = source[k, j] + s * (source[p, j] - source[k, j])
                else:
                    s = d_previous / (d_previous - d_current)
                    for j in range(6):
                        target[out, j] = source[p, j] + s * (source[k, j] - source[p, j])
                out += 1
            if d_current >= 0.0:
                for j in range(6):
                    target[out, j] = source[k, j]
                out += 1
        count = out
        in_poly = not in_poly
        if count < 3:
            return 0
    if not in_poly:
        for k in range(count):
            for j in range(6):
                poly[k, j] = scratch[k, j]
    return count


@njit(cache=True)
def _outside_one_plane(clip, i0, i1, i2, near, guard):
    for plane in range(5):
        outside = True
        for i in (i0, i1, i2):
            if _plane_distance(plane, clip[i, 0], clip[i, 1], clip[i, 2], near, guard) >= 0.0:
                outside = False
        if outside:
            return True
    return False


@njit(cache=True, nogil=True)
def _count_clipped(first, end, step, clip, triangles, near, guard, counts):
    for face in range(first, end, step):
        counts[face] = 0
        i0, i1, i2 = triangles[face, 0], triangles[face, 1], triangles[face, 2]
        if _all_inside(clip, i0, i1, i2, near, guard):
            counts[face] = 1
        elif not _outside_one_plane(clip, i0, i1, i2, near, guard):
            poly = np.empty((_MAX_POLYGON, 6))
            scratch = np.empty((_MAX_POLYGON, 6))
            vertices = _clip_polygon(clip, i0, i1, i2, near, guard, poly, scratch)
            counts[face] = max(vertices - 2, 0)


@njit(cache=True, inline="always")
def _snap(value):
    return np.int64(math.floor(value * SUBPIXEL + 0.5))


@njit(cache=True, nogil=True)
def _emit_clipped(
    first,
    end,
    step,
    clip,
    triangles,
    offsets,
    near,
    guard,
    width,
    height,
    cull_back,
    screen,
):
    half_width = 0.5 * width
    half_height = 0.5 * height
    for face in range(first, end, step):
        start = offsets[face]
        emitted = offsets[face + 1] - start
        if emitted == 0:
            continue
        i0, i1, i2 = triangles[face, 0], triangles[face, 1], triangles[face, 2]
        if emitted == 1 and _all_inside(clip, i0, i1, i2, near, guard):
            _emit_one(clip, i0, i1, i2, start, face, half_width, half_height, cull_back, screen)
            continue
        poly = np.empty((_MAX_POLYGON, 6))
        scratch = np.empty((_MAX_POLYGON, 6))
        _clip_polygon(clip, i0, i1, i2, near, guard, poly, scratch)
        for fan in range(emitted):
            slot = start + fan
            screen.source_face[slot] = face
            for k in range(3):
                vertex = 0 if k == 0 else fan + k
                corner = (poly[vertex, 0], poly[vertex, 1], poly[vertex, 2])
                _project_corner(screen, slot, k, corner, half_width, half_height)
                for j in range(3):
                    screen.corner_weights[slot, k, j] = poly[vertex, 3 + j]
            _orient(slot, cull_back, screen)


@njit(cache=True, inline="always")
def _emit_one(clip, i0, i1, i2, slot, face, half_width, half_height, cull_back, screen):
    """The common case: a triangle wholly inside the clip window, emitted as it is."""
    screen.source_face[slot] = face
    for k in range(3):
        index = (i0, i1, i2)[k]
        corner = (clip[index, 0], clip[index, 1], clip[index, 2])
        _project_corner(screen, slot, k, corner, half_width, half_height)
        for j in range(3):
            screen.corner_weights[slot, k, j] = 1.0 if j == k else 0.0
    _orient(slot, cull_back, screen)


@njit(cache=True, inline="always")
def _project_corner(screen, slot, k, corner, half_width, half_height):
    """Project, snap and store ``corner``, clip coordinates $(x_c, y_c, w_c)$, as corner ``k``
    of screen triangle ``slot``."""
    x_c, y_c, w_c = corner
    inverse = 1.0 / w_c
    # Screen coordinates, y down, in pixels: pixel (i, j) covers [i, i+1) x [j, j+1).
    screen.x[slot, k] = _snap((x_c * inverse + 1.0) * half_width)
    screen.y[slot, k] = _snap((1.0 - y_c * inverse) * half_height)
    screen.inverse_w[slot, k] = inverse


@njit(cache=True, inline="always")
def _orient(slot, cull_back, screen):
    """Record the facing, hide zero-area and culled triangles, reorder front faces."""
    x = screen.x
    y = screen.y
    doubled_area = (x[slot, 1] - x[slot, 0]) * (y[slot, 2] - y[slot, 0]) - (
        y[slot, 1] - y[slot, 0]
    ) * (x[slot, 2] - x[slot, 0])
    if doubled_area == 0:
        screen.state[slot] = STATE_HIDDEN
        return
    # Counter-clockwise with y up is a negative area with y down.
    front = doubled_area < 0
    if not front and cull_back:
        screen.state[slot] = STATE_HIDDEN
        return
    screen.state[slot] = STATE_FRONT if front else STATE_BACK
    if front:  # reorder to the one orientation the rasterizer walks
        _swap_corners(slot, screen)


@njit(cache=True, inline="always")
def _swap_corners(slot, screen):
    x, y, inverse_w, weights = screen.x, screen.y, screen.inverse_w, screen.corner_weights
    x[slot, 1], x[slot, 2] = x[slot, 2], x[slot, 1]
    y[slot, 1], y[slot, 2] = y[slot, 2], y[slot, 1]
    inverse_w[slot, 1], inverse_w[slot, 2] = inverse_w[slot, 2], inverse_w[slot, 1]
    for j in range(3):
        weights[slot, 1, j], weights[slot, 2, j] = weights[slot, 2, j], weights[slot, 1, j]


class ScreenTriangles(NamedTuple):
    """The set-up triangles: fixed-point corners and what the fragment stage needs.

    The compiled kernels take it whole and read its arrays by name.

    Attributes
    ----------
    x, y
        ``(T, 3)`` int64 corners in screen coordinates, units of 1/256 pixel, y down, ordered
        so that every edge function is positive inside.
    inverse_w
        ``(T, 3)`` float64, $1 / w_c$ at each corner.
    corner_weights
        ``(T, 3, 3)`` float64: row ``k`` gives corner ``k`` as barycentric coordinates of the
        original mesh triangle (the identity where nothing was clipped).
    source_face
        ``(T,)`` int64, the mesh triangle each came from.
    state
        ``(T,)`` int8: 0 hidden (zero area or culled), 1 front face, 2 back face.
    """

    x: np.ndarray
    y: np.ndarray
    inverse_w: np.ndarray
    corner_weights: np.ndarray
    source_face: np.ndarray
    state: np.ndarray


def clip_and_set_up(clip, triangles, width, height, near, cull_back=False) -> ScreenTriangles:
    """Clip, project, snap and orient every triangle (stage 2 of the module notes)."""
    counts = np.empty(len(triangles), dtype=np.int64)
    run_in_parallel(
        _count_clipped, len(triangles), clip, triangles, float(near), GUARD_BAND, counts
    )
    offsets = np.zeros(len(triangles) + 1, dtype=np.int64)
    np.cumsum(counts, out=offsets[1:])
    total = int(offsets[-1])
    screen = ScreenTriangles(
        x=np.empty((total, 3), dtype=np.int64),
        y=np.empty((total, 3), dtype=np.int64),
        inverse_w=np.empty((total, 3), dtype=np.float64),
        corner_weights=np.empty((total, 3, 3), dtype=np.float64),
        source_face=np.empty(total, dtype=np.int64),
        state=np.empty(total, dtype=np.int8),
    )
    run_in_parallel(
        _emit_clipped,
        len(triangles),
        clip,
        triangles,
        offsets,
        float(near),
        GUARD_BAND,
        int(width),
        int(height),
        bool(cull_back),
        screen,
    )
    return screen


def screen_triangles_from_pixels(points, triangles=None) -> ScreenTriangles:
    """Screen triangles from corners given directly in pixels (for tests and diagrams).

    ``points`` is ``(T, 3, 2)`` (or ``(P, 2)`` with ``triangles`` indexing it), y down, all at
    depth 1. A triangle is front-facing if it looks counter-clockwise (negative signed area
    in these y-down coordinates).
    """
    points = np.asarray(points, dtype=np.float64)
    if triangles is not None:
        points = points[np.asarray(triangles)]
    count = len(points)
    x = np.floor(points[..., 0] * SUBPIXEL + 0.5).astype(np.int64)
    y = np.floor(points[..., 1] * SUBPIXEL + 0.5).astype(np.int64)
    area = (x[:, 1] - x[:, 0]) * (y[:, 2] - y[:, 0]) - (y[:, 1] - y[:, 0]) * (x[:, 2] - x[:, 0])
    state = np.where(area == 0, STATE_HIDDEN, np.where(area < 0, STATE_FRONT, STATE_BACK))
    swap = area < 0
    x[swap] = x[swap][:, [0, 2, 1]]
    y[swap] = y[swap][:, [0, 2, 1]]
    weights = np.repeat(np.eye(3)[None], count, axis=0)
    return ScreenTriangles(
        x, y, np.ones((count, 3)), weights, np.arange(count, dtype=np.int64), state.astype(np.int8)
    )


class Bins(NamedTuple):
    """Which triangles each band of rows meets (:func:`bin_triangles`).

    Attributes
    ----------
    boxes
        ``(T, 4)`` int64 pixel bounding box of each screen triangle: first and last column,
        first and last row (-1 for a triangle that covers no pixel centre).
    offsets
        ``(B + 1,)`` int64: band ``b`` lists ``items[offsets[b]:offsets[b + 1]]``.
    items
        Triangle indices, band after band, in triangle order within each.
    """

    boxes: np.ndarray
    offsets: np.ndarray
    items: np.ndarray


@njit(cache=True)
def _bin(screen, width, height, band_height):
    screen_x, screen_y = screen.x, screen.y
    count = screen_x.shape[0]
    band_count = (height + band_height - 1) // band_height
    boxes = np.full((count, 4), -1, dtype=np.int64)  # first/last column, first/last row
    per_band = np.zeros(band_count + 1, dtype=np.int64)
    for t in range(count):
        if screen.state[t] == STATE_HIDDEN:
            continue
        low_x = min(screen_x[t, 0], screen_x[t, 1], screen_x[t, 2])
        high_x = max(screen_x[t, 0], screen_x[t, 1], screen_x[t, 2])
        low_y = min(screen_y[t, 0], screen_y[t, 1], screen_y[t, 2])
        high_y = max(screen_y[t, 0], screen_y[t, 1], screen_y[t, 2])
        # Pixels whose centre (i + 1/2) lies in the box: ceil and floor of (v - 1/2).
        first_column = max(-((HALF_PIXEL - low_x) // SUBPIXEL), 0)
        last_column = min((high_x - HALF_PIXEL) // SUBPIXEL, width - 1)
        first_row = max(-((HALF_PIXEL - low_y) // SUBPIXEL), 0)
        last_row = min((high_y - HALF_PIXEL) // SUBPIXEL, height - 1)
        if first_column > last_column or first_row > last_row:
            continue
        boxes[t, 0] = first_column
        boxes[t, 1] = last_column
        boxes[t, 2] = first_row
        boxes[t, 3] = last_row
        for band in range(first_row // band_height, last_row // band_height + 1):
            per_band[band + 1] += 1
    offsets = np.cumsum(per_band)
    fill = offsets[:-1].copy()
    items = np.empty(offsets[-1], dtype=np.int64)
    for t in range(count):
        if boxes[t, 0] < 0:
            continue
        for band in range(boxes[t, 2] // band_height, boxes[t, 3] // band_height + 1):
            items[fill[band]] = t
            fill[band] += 1
    return Bins(boxes, offsets, items)


def bin_triangles(screen: ScreenTriangles, width: int, height: int, band_height: int) -> Bins:
    """Pixel bounding boxes and, per band of ``band_height`` rows, the triangles it meets."""
    return _bin(screen, int(width), int(height), int(band_height))


@njit(cache=True, inline="always")
def _is_top_left(ax, ay, bx, by):
    # With the set-up's orientation the interior lies right of a -> b on screen (y down): a
    # top edge runs left to right, a left edge runs upwards.
    dy = by - ay
    return dy < 0 or (dy == 0 and bx > ax)


@njit(cache=True, nogil=True)
def _rasterize(
    first_band,
    end_band,
    step,
    screen,
    bins,
    band_height,
    depth,
    triangle_id,
    count_fragments,
    fragments,
):
    height, width = depth.shape
    screen_x, screen_y, inverse_w = screen.x, screen.y, screen.inverse_w
    boxes, offsets, items = bins
    for band in range(first_band, end_band, step):
        row_start = band * band_height
        row_end = min(row_start + band_height, height)
        for y in range(row_start, row_end):
            for x in range(width):
                depth[y, x] = 0.0  # 1/w of the far end of the world: every fragment is nearer
                triangle_id[y, x] = -1
                if count_fragments:
                    fragments[y, x] = 0
        for item in range(offsets[band], offsets[band + 1]):
            t = items[item]
            x0, x1, x2 = screen_x[t, 0], screen_x[t, 1], screen_x[t, 2]
            y0, y1, y2 = screen_y[t, 0], screen_y[t, 1], screen_y[t, 2]
            # Edge k is the edge opposite corner k; its function is that corner's weight.
            bias0 = 0 if _is_top_left(x1, y1, x2, y2) else 1
            bias1 = 0 if _is_top_left(x2, y2, x0, y0) else 1
            bias2 = 0 if _is_top_left(x0, y0, x1, y1) else 1
            first_row = max(boxes[t, 2], row_start)
            last_row = min(boxes[t, 3], row_end - 1)
            first_column = boxes[t, 0]
            last_column = boxes[t, 1]
            px = first_column * SUBPIXEL + HALF_PIXEL
            py = first_row * SUBPIXEL + HALF_PIXEL
            row0 = (x2 - x1) * (py - y1) - (y2 - y1) * (px - x1) - bias0
            row1 = (x0 - x2) * (py - y2) - (y0 - y2) * (px - x2) - bias1
            row2 = (x1 - x0) * (py - y0) - (y1 - y0) * (px - x0) - bias2
            step_x0 = -(y2 - y1) * SUBPIXEL
            step_x1 = -(y0 - y2) * SUBPIXEL
            step_x2 = -(y1 - y0) * SUBPIXEL
            step_y0 = (x2 - x1) * SUBPIXEL
            step_y1 = (x0 - x2) * SUBPIXEL
            step_y2 = (x1 - x0) * SUBPIXEL
            inverse_area = 1.0 / float((x1 - x0) * (y2 - y0) - (y1 - y0) * (x2 - x0))
            w0 = inverse_w[t, 0] * inverse_area
            w1 = inverse_w[t, 1] * inverse_area
            w2 = inverse_w[t, 2] * inverse_area
            for y in range(first_row, last_row + 1):
                e0 = row0
                e1 = row1
                e2 = row2
                for x in range(first_column, last_column + 1):
                    if (e0 | e1 | e2) >= 0:  # all three non-negative
                        if count_fragments:
                            fragments[y, x] += 1
                        z = (e0 + bias0) * w0 + (e1 + bias1) * w1 + (e2 + bias2) * w2
                        if z > depth[y, x]:
                            depth[y, x] = z
                            triangle_id[y, x] = t
                    e0 += step_x0
                    e1 += step_x1
                    e2 += step_x2
                row0 += step_y0
                row1 += step_y1
                row2 += step_y2


def rasterize(
    screen: ScreenTriangles,
    width: int,
    height: int,
    band_height: int = 16,
    count_fragments: bool = False,
):
    """Depth-test every screen triangle; return ``(depth, triangle_id, fragments)``.

    ``depth`` is ``(H, W)`` float64 $1/w_c$ of the visible surface (0 where none);
    ``triangle_id`` is ``(H, W)`` int32, the index into ``screen`` (-1 where none);
    ``fragments`` counts, per pixel, the triangles that covered it (``None`` unless asked).
    """
    bins = bin_triangles(screen, width, height, band_height)
    depth = np.empty((height, width), dtype=np.float64)
    triangle_id = np.empty((height, width), dtype=np.int32)
    fragments = np.empty((height, width) if count_fragments else (1, 1), dtype=np.int32)
    run_in_parallel(
        _rasterize,
        len(bins.offsets) - 1,
        screen,
        bins,
        int(band_height),
        depth,
        triangle_id,
        bool(count_fragments),
        fragments,
        interleave=True,
    )
    return depth, triangle_id, (fragments if count_fragments else None)


@njit(cache=True, inline="always", error_model="numpy")
def original_weights(t, px, py, screen):
    """Perspective-correct barycentric coordinates, in the original mesh triangle, of the
    point of :class:`ScreenTriangles` ``screen``'s triangle ``t`` under the pixel centre
    ``(px, py)`` (1/256-pixel units)."""
    screen_x, screen_y, inverse_w = screen.x, screen.y, screen.inverse_w
    x0 = float(screen_x[t, 0])
    x1 = float(screen_x[t, 1])
    x2 = float(screen_x[t, 2])
    y0 = float(screen_y[t, 0])
    y1 = float(screen_y[t, 1])
    y2 = float(screen_y[t, 2])
    # The same edge functions as the rasterizer (exact: integers well below 2**53).
    q0 = ((x2 - x1) * (py - y1) - (y2 - y1) * (px - x1)) * inverse_w[t, 0]
    q1 = ((x0 - x2) * (py - y2) - (y0 - y2) * (px - x2)) * inverse_w[t, 1]
    q2 = ((x1 - x0) * (py - y0) - (y1 - y0) * (px - x0)) * inverse_w[t, 2]
    total = q0 + q1 + q2
    if not total > 0.0:  # only for a degenerate sliver; any corner is as good as the centre
        q0 = 1.0
        q1 = 1.0
        q2 = 1.0
        total = 3.0
    inverse_total = 1.0 / total
    b0 = q0 * inverse_total
    b1 = q1 * inverse_total
    b2 = q2 * inverse_total
    c = screen.corner_weights
    return (
        b0 * c[t, 0, 0] + b1 * c[t, 1, 0] + b2 * c[t, 2, 0],
        b0 * c[t, 0, 1] + b1 * c[t, 1, 1] + b2 * c[t, 2, 1],
        b0 * c[t, 0, 2] + b1 * c[t, 1, 2] + b2 * c[t, 2, 2],
    )
