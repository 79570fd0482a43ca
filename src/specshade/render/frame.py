"""What both renderers start from: a frame's checked arguments and a scene's geometry.

The software renderer (:mod:`specshade.render.pipeline`) and the OpenGL one
(:mod:`specshade.render.gl_renderer`) resolve a frame the same way here, so that they draw
the same picture: the size, the shading and cosine choices, the framed camera and the
scene's lights, every mesh in one set of arrays, and each material's exponent.
"""

from __future__ import annotations

import math
import numbers
import weakref
from dataclasses import dataclass

import numpy as np

from .._validation import validate_choice, validate_exponent
from ..lobes import get_method
from .camera import Camera
from .lobe_choice import lobe_record
from .material import Material
from .mesh import face_normals
from .scene import Light, Scene, load_scene
from .shading import COSINES, SHADINGS

MAX_IMAGE_SIDE = 8192
DEFAULT_SIZE = (640, 480)


@dataclass(frozen=True)
class FrameArguments:
    """A frame's arguments, checked and resolved (both renderers start from these)."""

    scene: Scene
    width: int
    height: int
    shading: str
    cosine: str
    camera: Camera
    lights: tuple


def resolve_frame(scene, size, shading, cosine, camera=None, lights=None) -> FrameArguments:
    """Check a frame's arguments; load the scene, frame its camera, light it as it says."""
    width, height = validate_size(size)
    shading = checked_choice(shading, SHADINGS, "shading")
    cosine = checked_choice(cosine, COSINES, "cosine")
    if not isinstance(scene, Scene):
        scene = load_scene(scene)
    if camera is None:
        camera = scene.framed_camera(width / height)
    elif not isinstance(camera, Camera):
        raise ValueError(f"camera must be a Camera, got {type(camera).__name__}")
    if lights is None:
        lights = scene.scene_lights(camera)
    lights = tuple(lights)
    for light in lights:
        if not isinstance(light, Light):
            raise ValueError(f"lights must be Light objects, got {type(light).__name__}")
    return FrameArguments(scene, width, height, shading, cosine, camera, lights)


def frame_record(frame: FrameArguments, geometry, choices, exponents, normalize) -> dict:
    """The entries of ``RenderResult.info`` that both renderers report alike: the scene, the
    method and its options (``"per-exponent"`` where the materials take different lobes),
    each material's lobe and exponent, the shading, cosine, normalization, size and the
    scene's number of triangles. ``choices`` are the materials' ``(method, options)``
    pairs (:func:`specshade.render.lobe_choice.lobes_per_exponent`)."""
    method, options = lobe_record(choices)
    return {
        "scene": frame.scene.name,
        "method": method,
        "options": options,
        "lobes": [{"method": name, "options": dict(chosen)} for name, chosen in choices],
        "exponents": exponents,
        "shading": frame.shading,
        "cosine": frame.cosine,
        "normalize": bool(normalize),
        "size": (frame.width, frame.height),
        "triangles": int(len(geometry.triangles)),
    }


def validate_size(size, minimum: int = 1) -> tuple[int, int]:
    """``(width, height)`` as two integers in [``minimum``, 8192], or ``ValueError``.

    Parameters
    ----------
    size : pair of int
        ``(width, height)`` in pixels; floats with an integer value are accepted, booleans
        are not.
    minimum : int, default 1
        The smallest width and height accepted.

    Returns
    -------
    tuple of (int, int)
        The width and the height, as Python integers.

    Raises
    ------
    ValueError
        Where ``size`` is not a pair, or either side is not an integer or lies outside
        [``minimum``, :data:`MAX_IMAGE_SIDE`].

    Examples
    --------
    >>> validate_size((640.0, 480))
    (640, 480)
    """
    try:
        width, height = size
    except (TypeError, ValueError):
        raise ValueError(f"size must be a pair (width, height), got {size!r}") from None
    values = []
    for name, value in (("width", width), ("height", height)):
        if isinstance(value, (bool, np.bool_)) or not isinstance(value, numbers.Integral):
            if isinstance(value, float) and value.is_integer():
                value = int(value)
            else:
                raise ValueError(f"image {name} must be an integer, got {value!r}")
        value = int(value)
        if not minimum <= value <= MAX_IMAGE_SIDE:
            raise ValueError(
                f"image {name} = {value} is outside [{minimum}, {MAX_IMAGE_SIDE}] pixels"
            )
        values.append(value)
    return values[0], values[1]


def checked_choice(value, choices, what: str) -> str:
    """One of ``choices``, whatever the case of ``value``."""
    return validate_choice(value, choices, what, ignore_case=True)


@dataclass(frozen=True)
class SceneGeometry:
    """Every mesh of a scene in one set of arrays (world coordinates)."""

    positions: np.ndarray
    triangles: np.ndarray
    normals: np.ndarray
    plane_normals: np.ndarray
    material_of_face: np.ndarray
    material_of_vertex: np.ndarray
    materials: tuple


_GEOMETRY_CACHE: dict = {}


def scene_geometry(scene: Scene) -> SceneGeometry:
    """Concatenate the scene's meshes (cached per scene object, which is immutable)."""
    cached = _GEOMETRY_CACHE.get(id(scene))
    if cached is not None and cached[0]() is scene:
        return cached[1]
    positions, triangles, normals, face_material, vertex_material = [], [], [], [], []
    offset = 0
    for index, mesh in enumerate(scene.meshes):
        positions.append(mesh.positions)
        normals.append(mesh.normals)
        triangles.append(mesh.triangles + offset)
        face_material.append(np.full(len(mesh.triangles), index, dtype=np.int64))
        vertex_material.append(np.full(len(mesh.positions), index, dtype=np.int64))
        offset += len(mesh.positions)
    all_positions = np.ascontiguousarray(np.concatenate(positions))  # world coordinates
    all_triangles = np.ascontiguousarray(np.concatenate(triangles))
    geometry = SceneGeometry(
        positions=all_positions,
        triangles=all_triangles,
        normals=np.ascontiguousarray(np.concatenate(normals)),
        plane_normals=np.ascontiguousarray(face_normals(all_positions, all_triangles)),
        material_of_face=np.concatenate(face_material),
        material_of_vertex=np.concatenate(vertex_material),
        materials=tuple(
            mesh.material if mesh.material is not None else Material() for mesh in scene.meshes
        ),
    )
    _GEOMETRY_CACHE[id(scene)] = (weakref.ref(scene), geometry)
    weakref.finalize(scene, _GEOMETRY_CACHE.pop, id(scene), None)
    return geometry


def material_exponents(materials, n, method: str | None = None) -> list[float]:
    """Each material's exponent: its own, else ``n``.

    With ``method``, a material's own exponent (an MTL ``Ns``, a glTF roughness) outside the
    method's range raises a ``ValueError`` naming the material, its exponent and the range.
    """
    default = None if n is None else validate_exponent(n)
    low, high = -math.inf, math.inf
    if method is not None:
        record = get_method(method)
        low, high = record.n_range
    exponents = []
    for material in materials:
        exponent = material.exponent if material.exponent is not None else default
        if exponent is None:
            raise ValueError(f"material {material.name!r} has no exponent of its own: give n")
        if material.exponent is not None and not low <= exponent <= high:
            raise ValueError(
                f"material {material.name!r} has its own exponent n = {exponent:g} (from an "
                f"MTL Ns, a glTF roughness or the scene), outside the range "
                f"[{low:g}, {high:g}] of method {record.name!r}"
            )
        exponents.append(float(exponent))
    return exponents
