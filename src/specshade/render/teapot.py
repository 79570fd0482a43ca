r"""The Utah teapot, tessellated from Martin Newell's Bézier patches.

Newell's teapot is 32 bicubic Bézier patches over 306 control points: the rim (patches 1-4),
the body (5-12), the handle (13-16), the spout (17-20), the lid (21-28) and the bottom
(29-32), which Newell's first version lacked and the distributed data set added.
:data:`CONTROL_POINTS` and :data:`PATCHES` are that published data set, as it has been
passed around since the 1980s (indices 1-based as published, z up, the teapot's height
3.15); Crow tells its history.

A patch with control points $P_{rc}$ (row $r$, column $c$ of its 16 indices) is

$$S(u, v) = \sum_{r=0}^{3} \sum_{c=0}^{3} B_r(v) B_c(u) P_{rc}, \qquad
B_i(t) = \binom{3}{i} t^i (1 - t)^{3-i},$$

and its normal is $\partial S/\partial u \times \partial S/\partial v$. :func:`teapot_mesh`
samples every patch on a grid of ``subdivisions`` steps per edge and takes the normal there
from the derivatives, not from the triangles.

Poles
-----
The knob of the lid (patches 21-24) and the centre of the bottom (29-32) are poles: the
patch's first row of control points is one point, so $S(u, 0)$ does not depend on $u$ and
$\partial S/\partial u = 0$ there. Near the row $\partial S/\partial u \approx v\,
\partial^2 S/\partial u \partial v$, so the normal tends to
$\partial^2 S/\partial u \partial v \times \partial S/\partial v$, which the code takes at
the pole (the same for a collapsed column, with the roles of $u$ and $v$ swapped). On the
teapot it is exactly $+z$ on the lid and $-z$ under the bottom: both derivatives lie in the
plane of the collapsed row's neighbours.

Seams and creases
-----------------
Neighbouring patches share their edge's control points, so the surface is continuous
across seams, and Newell placed the control points on either side of each seam in line, so
it is smooth there too (tangent-plane continuous). Grid points that fall at the same
position are welded into one vertex whose normal is the mean of the patches' normals, which
agree to rounding. Where two points coincide but the surfaces meet at an angle (the lower
end of the handle touches the body at one control point), the vertices stay apart, each
with its own surface's normal: the handle and the spout are separate surfaces that pierce
the body, and the crease where they meet is kept.

Orientation
-----------
With $u$ along a patch's columns and $v$ along its rows, $\partial S/\partial u \times
\partial S/\partial v$ points out of the teapot on all 32 patches of this data set, the
bottom included (its normal at the centre is $-z$). The tests check it on the body, lid,
bottom, handle and spout, and that neighbouring triangles agree on their shared edges, which
carries it to the rim and the spout's lip. Triangles are counter-clockwise seen from
outside.

The mesh is converted to the renderer's y-up convention: data $(x, y, z)$ becomes
$(x, z, -y)$, a rotation, so the spout points along $+x$ and the lid along $+y$, as in the
usual OBJ files of the teapot.

References
----------
M. E. Newell, "The Utilization of Procedure Models in Digital Image Synthesis", PhD thesis,
University of Utah, 1975.

F. C. Crow, "The Origins of the Teapot", IEEE Computer Graphics and Applications 7(1),
1987, pp. 8-19.

Examples
--------
>>> mesh = teapot_mesh(4)
>>> len(mesh.triangles) == 64 * 4**2 - 8 * 4
True
"""

from __future__ import annotations

import numbers
from functools import lru_cache

import numpy as np

from .material import Material
from .mesh import Mesh, make_mesh

DEFAULT_SUBDIVISIONS = 12
MIN_SUBDIVISIONS = 2  # one quad per patch would leave triangles without area
MAX_SUBDIVISIONS = 128
# Welded grid points with normals closer than this share one vertex; the handle meets the
# body at about 80 degrees, smooth seams agree to rounding.
SEAM_ANGLE = 20.0
# Grid points closer than this (data units; the teapot is 6.4 long) are one position.
WELD_DISTANCE = 1e-9

# fmt: off
CONTROL_POINTS = (
    # rim
    (1.4, 0.0, 2.4), (1.4, -0.784, 2.4), (0.784, -1.4, 2.4), (0.0, -1.4, 2.4),
    (1.3375, 0.0, 2.53125), (1.3375, -0.749, 2.53125), (0.749, -1.3375, 2.53125),
    (0.0, -1.3375, 2.53125), (1.4375, 0.0, 2.53125), (1.4375, -0.805, 2.53125),
    (0.805, -1.4375, 2.53125), (0.0, -1.4375, 2.53125), (1.5, 0.0, 2.4), (1.5, -0.84, 2.4),
    (0.84, -1.5, 2.4), (0.0, -1.5, 2.4), (-0.784, -1.4, 2.4), (-1.4, -0.784, 2.4),
    (-1.4, 0.0, 2.4), (-0.749, -1.3375, 2.53125), (-1.3375, -0.749, 2.53125),
    (-1.3375, 0.0, 2.53125), (-0.805, -1.4375, 2.53125), (-1.4375, -0.805, 2.53125),
    (-1.4375, 0.0, 2.53125), (-0.84, -1.5, 2.4), (-1.5, -0.84, 2.4), (-1.5, 0.0, 2.4),
    (-1.4, 0.784, 2.4), (-0.784, 1.4, 2.4), (0.0, 1.4, 2.4), (-1.3375, 0.749, 2.53125),
    (-0.749, 1.3375, 2.53125), (0.0, 1.3375, 2.53125), (-1.4375, 0.805, 2.53125),
    (-0.805, 1.4375, 2.53125), (0.0, 1.4375, 2.53125), (-1.5, 0.84, 2.4), (-0.84, 1.5, 2.4),
    (0.0, 1.5, 2.4), (0.784, 1.4, 2.4), (1.4, 0.784, 2.4), (0.749, 1.3375, 2.53125),
    (1.3375, 0.749, 2.53125), (0.805, 1.4375, 2.53125), (1.4375, 0.805, 2.53125),
    (0.84, 1.5, 2.4), (1.5, 0.84, 2.4),
    # body
    (1.75, 0.0, 1.875), (1.75, -0.98, 1.875), (0.98, -1.75, 1.875), (0.0, -1.75, 1.875),
    (2.0, 0.0, 1.35), (2.0, -1.12, 1.35), (1.12, -2.0, 1.35), (0.0, -2.0, 1.35),
    (2.0, 0.0, 0.9), (2.0, -1.12, 0.9), (1.12, -2.0, 0.9), (0.0, -2.0, 0.9),
    (-0.98, -1.75, 1.875), (-1.75, -0.98, 1.875), (-1.75, 0.0, 1.875), (-1.12, -2.0, 1.35),
    (-2.0, -1.12, 1.35), (-2.0, 0.0, 1.35), (-1.12, -2.0, 0.9), (-2.0, -1.12, 0.9),
    (-2.0, 0.0, 0.9), (-1.75, 0.98, 1.875), (-0.98, 1.75, 1.875), (0.0, 1.75, 1.875),
    (-2.0, 1.12, 1.35), (-1.12, 2.0, 1.35), (0.0, 2.0, 1.35), (-2.0, 1.12, 0.9),
    (-1.12, 2.0, 0.9), (0.0, 2.0, 0.9), (0.98, 1.75, 1.875), (1.75, 0.98, 1.875),
    (1.12, 2.0, 1.35), (2.0, 1.12, 1.35), (1.12, 2.0, 0.9), (2.0, 1.12, 0.9),
    (2.0, 0.0, 0.45), (2.0, -1.12, 0.45), (1.12, -2.0, 0.45), (0.0, -2.0, 0.45),
    (1.5, 0.0, 0.225), (1.5, -0.84, 0.225), (0.84, -1.5, 0.225), (0.0, -1.5, 0.225),
    (1.5, 0.0, 0.15), (1.5, -0.84, 0.15), (0.84, -1.5, 0.15), (0.0, -1.5, 0.15),
    (-1.12, -2.0, 0.45), (-2.0, -1.12, 0.45), (-2.0, 0.0, 0.45), (-0.84, -1.5, 0.225),
    (-1.5, -0.84, 0.225), (-1.5, 0.0, 0.225), (-0.84, -1.5, 0.15), (-1.5, -0.84, 0.15),
    (-1.5, 0.0, 0.15), (-2.0, 1.12, 0.45), (-1.12, 2.0, 0.45), (0.0, 2.0, 0.45),
    (-1.5, 0.84, 0.225), (-0.84, 1.5, 0.225), (0.0, 1.5, 0.225), (-1.5, 0.84, 0.15),
    (-0.84, 1.5, 0.15), (0.0, 1.5, 0.15), (1.12, 2.0, 0.45), (2.0, 1.12, 0.45),
    (0.84, 1.5, 0.225), (1.5, 0.84, 0.225), (0.84, 1.5, 0.15), (1.5, 0.84, 0.15),
    # handle
    (-1.6, 0.0, 2.025), (-1.6, -0.3, 2.025), (-1.5, -0.3, 2.25), (-1.5, 0.0, 2.25),
    (-2.3, 0.0, 2.025), (-2.3, -0.3, 2.025), (-2.5, -0.3, 2.25), (-2.5, 0.0, 2.25),
    (-2.7, 0.0, 2.025), (-2.7, -0.3, 2.025), (-3.0, -0.3, 2.25), (-3.0, 0.0, 2.25),
    (-2.7, 0.0, 1.8), (-2.7, -0.3, 1.8), (-3.0, -0.3, 1.8), (-3.0, 0.0, 1.8),
    (-1.5, 0.3, 2.25), (-1.6, 0.3, 2.025), (-2.5, 0.3, 2.25), (-2.3, 0.3, 2.025),
    (-3.0, 0.3, 2.25), (-2.7, 0.3, 2.025), (-3.0, 0.3, 1.8), (-2.7, 0.3, 1.8),
    (-2.7, 0.0, 1.575), (-2.7, -0.3, 1.575), (-3.0, -0.3, 1.35), (-3.0, 0.0, 1.35),
    (-2.5, 0.0, 1.125), (-2.5, -0.3, 1.125), (-2.65, -0.3, 0.9375), (-2.65, 0.0, 0.9375),
    (-2.0, -0.3, 0.9), (-1.9, -0.3, 0.6), (-1.9, 0.0, 0.6), (-3.0, 0.3, 1.35),
    (-2.7, 0.3, 1.575), (-2.65, 0.3, 0.9375), (-2.5, 0.3, 1.125), (-1.9, 0.3, 0.6),
    (-2.0, 0.3, 0.9),
    # spout
    (1.7, 0.0, 1.425), (1.7, -0.66, 1.425), (1.7, -0.66, 0.6), (1.7, 0.0, 0.6),
    (2.6, 0.0, 1.425), (2.6, -0.66, 1.425), (3.1, -0.66, 0.825), (3.1, 0.0, 0.825),
    (2.3, 0.0, 2.1), (2.3, -0.25, 2.1), (2.4, -0.25, 2.025), (2.4, 0.0, 2.025),
    (2.7, 0.0, 2.4), (2.7, -0.25, 2.4), (3.3, -0.25, 2.4), (3.3, 0.0, 2.4),
    (1.7, 0.66, 0.6), (1.7, 0.66, 1.425), (3.1, 0.66, 0.825), (2.6, 0.66, 1.425),
    (2.4, 0.25, 2.025), (2.3, 0.25, 2.1), (3.3, 0.25, 2.4), (2.7, 0.25, 2.4),
    (2.8, 0.0, 2.475), (2.8, -0.25, 2.475), (3.525, -0.25, 2.49375), (3.525, 0.0, 2.49375),
    (2.9, 0.0, 2.475), (2.9, -0.15, 2.475), (3.45, -0.15, 2.5125), (3.45, 0.0, 2.5125),
    (2.8, 0.0, 2.4), (2.8, -0.15, 2.4), (3.2, -0.15, 2.4), (3.2, 0.0, 2.4),
    (3.525, 0.25, 2.49375), (2.8, 0.25, 2.475), (3.45, 0.15, 2.5125), (2.9, 0.15, 2.475),
    (3.2, 0.15, 2.4), (2.8, 0.15, 2.4),
    # lid (points 205, 206, 216 and 223 belong to no patch)
    (0.0, 0.0, 3.15), (0.0, -0.002, 3.15), (0.002, 0.0, 3.15), (0.8, 0.0, 3.15),
    (0.8, -0.45, 3.15), (0.45, -0.8, 3.15), (0.0, -0.8, 3.15), (0.0, 0.0, 2.85),
    (0.2, 0.0, 2.7), (0.2, -0.112, 2.7), (0.112, -0.2, 2.7), (0.0, -0.2, 2.7),
    (-0.002, 0.0, 3.15), (-0.45, -0.8, 3.15), (-0.8, -0.45, 3.15), (-0.8, 0.0, 3.15),
    (-0.112, -0.2, 2.7), (-0.2, -0.112, 2.7), (-0.2, 0.0, 2.7), (0.0, 0.002, 3.15),
    (-0.8, 0.45, 3.15), (-0.45, 0.8, 3.15), (0.0, 0.8, 3.15), (-0.2, 0.112, 2.7),
    (-0.112, 0.2, 2.7), (0.0, 0.2, 2.7), (0.45, 0.8, 3.15), (0.8, 0.45, 3.15),
    (0.112, 0.2, 2.7), (0.2, 0.112, 2.7), (0.4, 0.0, 2.55), (0.4, -0.224, 2.55),
    (0.224, -0.4, 2.55), (0.0, -0.4, 2.55), (1.3, 0.0, 2.55), (1.3, -0.728, 2.55),
    (0.728, -1.3, 2.55), (0.0, -1.3, 2.55), (1.3, 0.0, 2.4), (1.3, -0.728, 2.4),
    (0.728, -1.3, 2.4), (0.0, -1.3, 2.4), (-0.224, -0.4, 2.55), (-0.4, -0.224, 2.55),
    (-0.4, 0.0, 2.55), (-0.728, -1.3, 2.55), (-1.3, -0.728, 2.55), (-1.3, 0.0, 2.55),
    (-0.728, -1.3, 2.4), (-1.3, -0.728, 2.4), (-1.3, 0.0, 2.4), (-0.4, 0.224, 2.55),
    (-0.224, 0.4, 2.55), (0.0, 0.4, 2.55), (-1.3, 0.728, 2.55), (-0.728, 1.3, 2.55),
    (0.0, 1.3, 2.55), (-1.3, 0.728, 2.4), (-0.728, 1.3, 2.4), (0.0, 1.3, 2.4),
    (0.224, 0.4, 2.55), (0.4, 0.224, 2.55), (0.728, 1.3, 2.55), (1.3, 0.728, 2.55),
    (0.728, 1.3, 2.4), (1.3, 0.728, 2.4),
    # bottom
    (0.0, 0.0, 0.0), (1.5, 0.0, 0.15), (1.5, 0.84, 0.15), (0.84, 1.5, 0.15),
    (0.0, 1.5, 0.15), (1.5, 0.0, 0.075), (1.5, 0.84, 0.075), (0.84, 1.5, 0.075),
    (0.0, 1.5, 0.075), (1.425, 0.0, 0.0), (1.425, 0.798, 0.0), (0.798, 1.425, 0.0),
    (0.0, 1.425, 0.0), (-0.84, 1.5, 0.15), (-1.5, 0.84, 0.15), (-1.5, 0.0, 0.15),
    (-0.84, 1.5, 0.075), (-1.5, 0.84, 0.075), (-1.5, 0.0, 0.075), (-0.798, 1.425, 0.0),
    (-1.425, 0.798, 0.0), (-1.425, 0.0, 0.0), (-1.5, -0.84, 0.15), (-0.84, -1.5, 0.15),
    (0.0, -1.5, 0.15), (-1.5, -0.84, 0.075), (-0.84, -1.5, 0.075), (0.0, -1.5, 0.075),
    (-1.425, -0.798, 0.0), (-0.798, -1.425, 0.0), (0.0, -1.425, 0.0), (0.84, -1.5, 0.15),
    (1.5, -0.84, 0.15), (0.84, -1.5, 0.075), (1.5, -0.84, 0.075), (0.798, -1.425, 0.0),
    (1.425, -0.798, 0.0),
)

PATCHES = (
    # rim
    (1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 13, 14, 15, 16),
    (4, 17, 18, 19, 8, 20, 21, 22, 12, 23, 24, 25, 16, 26, 27, 28),
    (19, 29, 30, 31, 22, 32, 33, 34, 25, 35, 36, 37, 28, 38, 39, 40),
    (31, 41, 42, 1, 34, 43, 44, 5, 37, 45, 46, 9, 40, 47, 48, 13),
    # body
    (13, 14, 15, 16, 49, 50, 51, 52, 53, 54, 55, 56, 57, 58, 59, 60),
    (16, 26, 27, 28, 52, 61, 62, 63, 56, 64, 65, 66, 60, 67, 68, 69),
    (28, 38, 39, 40, 63, 70, 71, 72, 66, 73, 74, 75, 69, 76, 77, 78),
    (40, 47, 48, 13, 72, 79, 80, 49, 75, 81, 82, 53, 78, 83, 84, 57),
    (57, 58, 59, 60, 85, 86, 87, 88, 89, 90, 91, 92, 93, 94, 95, 96),
    (60, 67, 68, 69, 88, 97, 98, 99, 92, 100, 101, 102, 96, 103, 104, 105),
    (69, 76, 77, 78, 99, 106, 107, 108, 102, 109, 110, 111, 105, 112, 113, 114),
    (78, 83, 84, 57, 108, 115, 116, 85, 111, 117, 118, 89, 114, 119, 120, 93),
    # handle
    (121, 122, 123, 124, 125, 126, 127, 128, 129, 130, 131, 132, 133, 134, 135, 136),
    (124, 137, 138, 121, 128, 139, 140, 125, 132, 141, 142, 129, 136, 143, 144, 133),
    (133, 134, 135, 136, 145, 146, 147, 148, 149, 150, 151, 152, 69, 153, 154, 155),
    (136, 143, 144, 133, 148, 156, 157, 145, 152, 158, 159, 149, 155, 160, 161, 69),
    # spout
    (162, 163, 164, 165, 166, 167, 168, 169, 170, 171, 172, 173, 174, 175, 176, 177),
    (165, 178, 179, 162, 169, 180, 181, 166, 173, 182, 183, 170, 177, 184, 185, 174),
    (174, 175, 176, 177, 186, 187, 188, 189, 190, 191, 192, 193, 194, 195, 196, 197),
    (177, 184, 185, 174, 189, 198, 199, 186, 193, 200, 201, 190, 197, 202, 203, 194),
    # lid
    (204, 204, 204, 204, 207, 208, 209, 210, 211, 211, 211, 211, 212, 213, 214, 215),
    (204, 204, 204, 204, 210, 217, 218, 219, 211, 211, 211, 211, 215, 220, 221, 222),
    (204, 204, 204, 204, 219, 224, 225, 226, 211, 211, 211, 211, 222, 227, 228, 229),
    (204, 204, 204, 204, 226, 230, 231, 207, 211, 211, 211, 211, 229, 232, 233, 212),
    (212, 213, 214, 215, 234, 235, 236, 237, 238, 239, 240, 241, 242, 243, 244, 245),
    (215, 220, 221, 222, 237, 246, 247, 248, 241, 249, 250, 251, 245, 252, 253, 254),
    (222, 227, 228, 229, 248, 255, 256, 257, 251, 258, 259, 260, 254, 261, 262, 263),
    (229, 232, 233, 212, 257, 264, 265, 234, 260, 266, 267, 238, 263, 268, 269, 242),
    # bottom
    (270, 270, 270, 270, 279, 280, 281, 282, 275, 276, 277, 278, 271, 272, 273, 274),
    (270, 270, 270, 270, 282, 289, 290, 291, 278, 286, 287, 288, 274, 283, 284, 285),
    (270, 270, 270, 270, 291, 298, 299, 300, 288, 295, 296, 297, 285, 292, 293, 294),
    (270, 270, 270, 270, 300, 305, 306, 279, 297, 303, 304, 275, 294, 301, 302, 271),
)
# fmt: on

# 0-based ranges of the parts in PATCHES.
PARTS = {
    "rim": range(0, 4),
    "body": range(4, 12),
    "handle": range(12, 16),
    "spout": range(16, 20),
    "lid": range(20, 28),
    "bottom": range(28, 32),
}
# Data (x, y, z), z up, to the renderer's (x, y, z), y up: (x, z, -y).
Z_UP_TO_Y_UP = np.array([[1.0, 0.0, 0.0], [0.0, 0.0, 1.0], [0.0, -1.0, 0.0]])


def patch_control_points() -> np.ndarray:
    """``(32, 4, 4, 3)``: each patch's control points by row and column, data coordinates."""
    points = np.asarray(CONTROL_POINTS, dtype=np.float64)
    indices = np.asarray(PATCHES, dtype=np.int64) - 1
    return points[indices].reshape(len(PATCHES), 4, 4, 3)


def _bernstein(t: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The cubic Bernstein polynomials at ``t`` and their derivatives, ``(len(t), 4)`` each."""
    s = 1.0 - t
    values = np.stack([s**3, 3.0 * t * s**2, 3.0 * t**2 * s, t**3], axis=-1)
    slopes = np.stack(
        [-3.0 * s**2, 3.0 * s**2 - 6.0 * t * s, 6.0 * t * s - 3.0 * t**2, 3.0 * t**2], axis=-1
    )
    return values, slopes


def evaluate_patches(control_points: np.ndarray, u, v):
    r"""Points, $\partial S/\partial u$, $\partial S/\partial v$ and
    $\partial^2 S/\partial u \partial v$ of patches on the grid ``u`` x ``v``.

    ``control_points`` is ``(P, 4, 4, 3)`` (row, column); each result is
    ``(P, len(v), len(u), 3)``, indexed ``[patch, j, i]`` for ``v[j]``, ``u[i]``.
    """
    bu, du = _bernstein(np.asarray(u, dtype=np.float64))
    bv, dv = _bernstein(np.asarray(v, dtype=np.float64))
    points = np.einsum("jr,ic,prcx->pjix", bv, bu, control_points)
    d_du = np.einsum("jr,ic,prcx->pjix", bv, du, control_points)
    d_dv = np.einsum("jr,ic,prcx->pjix", dv, bu, control_points)
    d_dudv = np.einsum("jr,ic,prcx->pjix", dv, du, control_points)
    return points, d_du, d_dv, d_dudv


def patch_normals(control_points: np.ndarray, u, v) -> np.ndarray:
    r"""Unit normals $\partial S/\partial u \times \partial S/\partial v$ on the grid, with
    the limit normal where one derivative vanishes (a collapsed row or column of control
    points, see the module notes); ``(P, len(v), len(u), 3)``, unflipped."""
    u = np.asarray(u, dtype=np.float64)
    v = np.asarray(v, dtype=np.float64)
    _, d_du, d_dv, d_dudv = evaluate_patches(control_points, u, v)
    normals = np.cross(d_du, d_dv)
    extent = np.ptp(control_points.reshape(len(control_points), -1, 3), axis=1).max(axis=1)
    tiny = 1e-9 * extent[:, None, None]
    # A collapsed row at v = v0: dS/du ~ (v - v0) d2S/dudv, so the normal's direction is
    # sign(v - v0) * d2S/dudv x dS/dv, with v0 = 0 or 1 on a patch's edge.
    row_sign = np.where(v < 0.5, 1.0, -1.0)[None, :, None, None]
    column_sign = np.where(u < 0.5, 1.0, -1.0)[None, None, :, None]
    flat_u = np.linalg.norm(d_du, axis=-1) <= tiny
    flat_v = np.linalg.norm(d_dv, axis=-1) <= tiny
    normals = np.where(flat_u[..., None], row_sign * np.cross(d_dudv, d_dv), normals)
    normals = np.where(flat_v[..., None], column_sign * np.cross(d_du, d_dudv), normals)
    length = np.linalg.norm(normals, axis=-1, keepdims=True)
    if not np.all(length > 0.0):
        raise ValueError("a teapot patch has a point without a normal")
    return normals / length


def _check_subdivisions(subdivisions) -> int:
    if isinstance(subdivisions, bool) or not isinstance(subdivisions, numbers.Integral):
        raise ValueError(
            f"subdivisions = {subdivisions!r} must be an integer in "
            f"[{MIN_SUBDIVISIONS}, {MAX_SUBDIVISIONS}]"
        )
    value = int(subdivisions)
    if not MIN_SUBDIVISIONS <= value <= MAX_SUBDIVISIONS:
        raise ValueError(
            f"subdivisions = {subdivisions!r} is outside [{MIN_SUBDIVISIONS}, "
            f"{MAX_SUBDIVISIONS}] (steps per patch edge)"
        )
    return value


def teapot_mesh(subdivisions: int = DEFAULT_SUBDIVISIONS, material=None) -> Mesh:
    """The Utah teapot, every patch cut into ``subdivisions`` x ``subdivisions`` quads.

    Parameters
    ----------
    subdivisions
        Steps per patch edge, an integer in [2, 128]. The mesh has
        ``64 s**2 - 8 s`` triangles (the triangles at the two poles that would have no area
        are left out): 9120 at the default 12.
    material
        The mesh's :class:`~specshade.render.scene.Material` (the default one if ``None``).

    Returns
    -------
    Mesh
        World coordinates with y up (the data's z), the teapot's own scale (height 3.15),
        normals from the patches' derivatives, welded along smooth seams.

    Raises
    ------
    ValueError
        For ``subdivisions`` that is not an integer in [2, 128].
    """

    steps = _check_subdivisions(subdivisions)
    positions, triangles, normals = _teapot_arrays(steps)
    return make_mesh(positions, triangles, normals, material=material or Material(), name="teapot")


@lru_cache(maxsize=4)
def _teapot_arrays(steps: int):
    control = patch_control_points()
    count = len(control)
    grid = np.arange(steps + 1) / steps
    points, _, _, _ = evaluate_patches(control, grid, grid)
    normals = patch_normals(control, grid, grid)
    side = steps + 1
    j, i = np.meshgrid(np.arange(steps), np.arange(steps), indexing="ij")
    corner = (j * side + i).reshape(-1)
    a, b, c, d = corner, corner + 1, corner + side + 1, corner + side  # (v, u) grid quad
    # dS/du x dS/dv points along the normal, so (u, then v) is counter-clockwise.
    quads = np.stack([np.stack([a, b, c], -1), np.stack([a, c, d], -1)], axis=1).reshape(-1, 3)
    offsets = (np.arange(count) * side * side)[:, None, None]
    triangles = (quads[None] + offsets).reshape(-1, 3)

    points = points.reshape(-1, 3) @ Z_UP_TO_Y_UP.T
    normals = normals.reshape(-1, 3) @ Z_UP_TO_Y_UP.T
    positions, index, normals = weld_seams(points, normals)
    triangles = index[triangles]
    distinct = (
        (triangles[:, 0] != triangles[:, 1])
        & (triangles[:, 1] != triangles[:, 2])
        & (triangles[:, 0] != triangles[:, 2])
    )
    return positions, triangles[distinct], normals


def weld_seams(
    points: np.ndarray,
    normals: np.ndarray,
    distance: float = WELD_DISTANCE,
    seam_angle: float = SEAM_ANGLE,
):
    """One vertex per position and smooth surface: ``(positions, index_of_each, normals)``.

    Points within ``distance`` of each other are one position; at a position, points whose
    unit normals lie within ``seam_angle`` degrees of the first normal of a group join that
    group, whose normal is their mean. Points of surfaces that meet at a sharper angle keep
    vertices of their own, so the crease stays.
    """
    from scipy.sparse import coo_matrix
    from scipy.sparse.csgraph import connected_components
    from scipy.spatial import cKDTree

    pairs = cKDTree(points).query_pairs(distance, output_type="ndarray")
    graph = coo_matrix(
        (np.ones(len(pairs)), (pairs[:, 0], pairs[:, 1])), shape=(len(points), len(points))
    )
    _, position_of = connected_components(graph, directed=False)
    cos_seam = np.cos(np.radians(seam_angle))
    group_of = np.empty(len(points), dtype=np.int64)
    order = np.argsort(position_of, kind="stable")
    starts = np.flatnonzero(np.r_[True, np.diff(position_of[order]) != 0])
    ends = np.r_[starts[1:], len(order)]
    groups = 0
    for start, end in zip(starts, ends):
        members = order[start:end]
        if len(members) == 1:
            group_of[members[0]] = groups
            groups += 1
            continue
        leaders: list[int] = []
        for member in members:
            for slot, leader in enumerate(leaders):
                if float(normals[member] @ normals[leader]) >= cos_seam:
                    group_of[member] = groups - len(leaders) + slot
                    break
            else:
                leaders.append(member)
                group_of[member] = groups
                groups += 1
    summed = np.zeros((groups, 3))
    np.add.at(summed, group_of, normals)
    welded_normals = summed / np.linalg.norm(summed, axis=1, keepdims=True)
    positions = np.zeros((groups, 3))
    positions[group_of] = points  # any member: they agree to ``distance``
    return positions, group_of, welded_normals
