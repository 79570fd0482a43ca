"""A pinhole camera: look-at placement, field of view, near plane and auto-framing."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

DEFAULT_FIELD_OF_VIEW = 35.0
# Automatic framing narrows the vertical field of view of wide images so that the horizontal
# one stays below this: wider angles stretch objects near the sides into ovals.
MAX_HORIZONTAL_FIELD_OF_VIEW = 50.0
# The near plane of an automatic camera, as a fraction of the scene's bounding radius: small
# enough to let a camera sit inside a mesh, and harmless since depth is 1/w in float64.
NEAR_FRACTION = 1e-3


def as_vector(value, what: str) -> np.ndarray:
    """A finite 3-vector, or ``ValueError`` naming ``what``."""
    try:
        vector = np.asarray(value, dtype=np.float64).reshape(-1)
    except (TypeError, ValueError):
        raise ValueError(f"{what} must be three numbers, got {value!r}") from None
    if vector.shape != (3,) or not np.all(np.isfinite(vector)):
        raise ValueError(f"{what} must be three finite numbers, got {value!r}")
    return vector


def unit(value, what: str) -> np.ndarray:
    """``value`` scaled to length 1, or ``ValueError`` for a zero vector."""
    vector = as_vector(value, what)
    length = float(np.linalg.norm(vector))
    if not length > 0.0:
        raise ValueError(f"{what} must not be the zero vector")
    return vector / length


@dataclass(frozen=True)
class Camera:
    """A perspective camera at ``eye`` looking at ``target``.

    Parameters
    ----------
    eye, target
        World coordinates; they must differ.
    up
        World direction that appears upwards; must not be parallel to ``target - eye``.
    field_of_view
        Vertical field of view in degrees, in (0, 179).
    near
        Distance of the near clipping plane (world units), or ``None``: one thousandth of the
        distance from ``eye`` to ``target``. Geometry nearer than it is clipped away.
    """

    eye: tuple = (0.0, 0.0, 5.0)
    target: tuple = (0.0, 0.0, 0.0)
    up: tuple = (0.0, 1.0, 0.0)
    field_of_view: float = DEFAULT_FIELD_OF_VIEW
    near: float | None = None

    def __post_init__(self):
        eye = as_vector(self.eye, "camera eye")
        target = as_vector(self.target, "camera target")
        if np.array_equal(eye, target):
            raise ValueError("camera eye and target must differ")
        forward = unit(target - eye, "camera direction")
        up = unit(self.up, "camera up")
        if np.linalg.norm(np.cross(forward, up)) < 1e-9:
            raise ValueError("camera up must not be parallel to the viewing direction")
        try:
            fov = float(self.field_of_view)
        except (TypeError, ValueError):
            raise ValueError(f"field_of_view = {self.field_of_view!r} must be degrees") from None
        if not (0.0 < fov < 179.0):
            raise ValueError(f"field_of_view = {self.field_of_view!r} must be in (0, 179) degrees")
        if self.near is not None:
            near = float(self.near)
            if not (math.isfinite(near) and near > 0.0):
                raise ValueError(f"near = {self.near!r} must be a positive distance")
        for name, value in (("eye", eye), ("target", target), ("up", up)):
            object.__setattr__(self, name, tuple(float(v) for v in value))
        object.__setattr__(self, "field_of_view", fov)

    @property
    def near_distance(self) -> float:
        """The near plane's distance, chosen automatically when ``near`` is ``None``."""
        if self.near is not None:
            return float(self.near)
        distance = float(np.linalg.norm(np.subtract(self.target, self.eye)))
        return NEAR_FRACTION * distance

    def view_matrix(self) -> np.ndarray:
        """4x4 world-to-eye matrix: the eye at the origin looking down its -z axis."""
        eye = np.asarray(self.eye)
        forward = unit(np.subtract(self.target, eye), "camera direction")
        right = np.cross(forward, self.up)
        right /= np.linalg.norm(right)
        true_up = np.cross(right, forward)
        view = np.eye(4)
        view[0, :3] = right
        view[1, :3] = true_up
        view[2, :3] = -forward
        view[:3, 3] = -view[:3, :3] @ eye
        return view

    def focal_lengths(self, aspect: float) -> tuple[float, float]:
        """``(s_x, s_y)``: clip-space scale of eye x and y for an image ``aspect`` = w / h."""
        s_y = 1.0 / math.tan(math.radians(self.field_of_view) / 2.0)
        return s_y / aspect, s_y

    def project(self, points, size) -> np.ndarray:
        """Pixel coordinates ``(N, 2)`` (x right, y down) of world ``points``; NaN behind."""
        width, height = size
        points = np.atleast_2d(np.asarray(points, dtype=np.float64))
        view = self.view_matrix()
        eye_space = points @ view[:3, :3].T + view[:3, 3]  # eye coordinates
        s_x, s_y = self.focal_lengths(width / height)
        depth = -eye_space[:, 2]
        with np.errstate(divide="ignore", invalid="ignore"):
            x = (s_x * eye_space[:, 0] / depth + 1.0) * 0.5 * width
            y = (1.0 - s_y * eye_space[:, 1] / depth) * 0.5 * height
        behind = ~(depth > 0.0)
        x[behind] = np.nan
        y[behind] = np.nan
        return np.stack([x, y], axis=1)


def frame_points(
    points,
    aspect: float,
    direction=(0.0, 0.0, 1.0),
    up=(0.0, 1.0, 0.0),
    field_of_view: float = DEFAULT_FIELD_OF_VIEW,
    margin: float = 1.06,
) -> Camera:
    """A camera from ``direction`` that sees every one of ``points`` (world coordinates).

    ``direction`` points from the scene towards the eye. The camera is moved back until every
    point projects inside the image shrunk by ``margin``, and aimed so that the points'
    projection is centred; two rounds of this are exact to a few per cent of the margin.
    For wide images the vertical ``field_of_view`` is narrowed so that the horizontal one is
    at most 50 degrees.

    Parameters
    ----------
    points : array_like, shape (m, 3)
        The points to frame, world coordinates (a single point is accepted).
    aspect : float
        The image's width over its height, positive.
    direction : tuple of 3 floats, default (0.0, 0.0, 1.0)
        From the scene towards the eye; normalized, not zero.
    up : tuple of 3 floats, default (0.0, 1.0, 0.0)
        The world direction that appears upwards; not parallel to ``direction``.
    field_of_view : float, default 35.0
        The vertical field of view in degrees (narrowed for wide images, see above).
    margin : float, default 1.06
        How much larger than the points' projection the image is, at least 1 to keep them
        all inside.

    Returns
    -------
    Camera
        The camera, its near plane a small fraction of the points' bounding radius.

    Raises
    ------
    ValueError
        Where ``direction`` or ``up`` is zero or not finite, or they are parallel.

    Examples
    --------
    >>> camera = frame_points([[-1.0, -1.0, 0.0], [1.0, 1.0, 0.0]], 1.0)
    >>> camera.target
    (0.0, 0.0, 0.0)
    """
    points = np.atleast_2d(np.asarray(points, dtype=np.float64))
    direction = unit(direction, "view direction")
    up = unit(up, "up direction")
    right = np.cross(up, direction)
    if not np.linalg.norm(right) > 1e-9:
        raise ValueError("the up direction must not be parallel to the view direction")
    right /= np.linalg.norm(right)
    true_up = np.cross(direction, right)
    low, high = points.min(axis=0), points.max(axis=0)
    target = 0.5 * (low + high)
    radius = 0.5 * float(np.linalg.norm(high - low)) or 1.0
    tan_y = min(
        math.tan(math.radians(field_of_view) / 2.0),
        math.tan(math.radians(MAX_HORIZONTAL_FIELD_OF_VIEW) / 2.0) / aspect,
    )
    field_of_view = math.degrees(2.0 * math.atan(tan_y))
    tan_x = tan_y * aspect
    for _ in range(2):
        relative = points - target
        x = relative @ right  # camera-aligned coordinates around the target
        y = relative @ true_up
        z = relative @ direction
        distance = float(
            np.max(np.maximum(z + np.abs(x) * margin / tan_x, z + np.abs(y) * margin / tan_y))
        )
        distance = max(distance, float(np.max(z)) + 1e-3 * radius, 1e-3 * radius)
        depth = distance - z
        x_screen = x / depth
        y_screen = y / depth
        shift_x = 0.5 * (x_screen.min() + x_screen.max())
        shift_y = 0.5 * (y_screen.min() + y_screen.max())
        target = target + distance * (shift_x * right + shift_y * true_up)
    relative = points - target
    z = relative @ direction
    x = relative @ right
    y = relative @ true_up
    distance = float(
        np.max(np.maximum(z + np.abs(x) * margin / tan_x, z + np.abs(y) * margin / tan_y))
    )
    distance = max(distance, float(np.max(z)) + 1e-3 * radius, 1e-3 * radius)
    return Camera(
        eye=tuple(target + distance * direction),
        target=tuple(target),
        up=tuple(up),
        field_of_view=field_of_view,
        near=NEAR_FRACTION * radius,
    )


def frame_bounds(bounds, aspect: float, **framing) -> Camera:
    """A camera from ``direction`` that sees the whole box ``bounds`` (``(2, 3)``: lowest and
    highest corner, world coordinates): :func:`frame_points` of its eight corners.

    Parameters
    ----------
    bounds : array_like, shape (2, 3)
        The box's lowest and highest corner, world coordinates.
    aspect, **framing
        As for :func:`frame_points`: the aspect ratio, and by name ``direction``, ``up``,
        ``field_of_view`` and ``margin``.

    Returns
    -------
    Camera
        The camera of :func:`frame_points`.

    Raises
    ------
    ValueError
        As :func:`frame_points` raises.
    """
    bounds = np.asarray(bounds, dtype=np.float64)
    corners = np.array(
        [
            [bounds[i, 0], bounds[j, 1], bounds[k, 2]]
            for i in (0, 1)
            for j in (0, 1)
            for k in (0, 1)
        ]
    )
    return frame_points(corners, aspect, **framing)
