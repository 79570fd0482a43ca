"""The renderer's entry point: validate, then vertex stage, rasterize, fragment stage."""

from __future__ import annotations

import math
import numbers
import time
import weakref
from dataclasses import dataclass

import numpy as np

from .camera import Camera
from .image import RenderResult
from .mesh import face_normals
from .parallel import run_in_parallel, thread_count
from .raster import clip_and_set_up, rasterize, vertex_stage
from .scene import Light, Material, Scene, load_scene
from .shading import (
    LIGHT_DIRECTIONAL,
    LIGHT_POINT,
    LOBES,
    SHADINGS,
    energy_normalization,
    interpolate_colors,
    kernels_for,
    stack_lobe_constants,
)

MAX_IMAGE_SIDE = 8192
DEFAULT_SIZE = (640, 480)


BACKENDS = ("software", "gl")


@dataclass(frozen=True)
class FrameArguments:
    """A frame's arguments, checked and resolved (both renderers start from these)."""

    scene: Scene
    width: int
    height: int
    shading: str
    lobe: str
    camera: Camera
    lights: tuple


def resolve_frame(scene, size, shading, lobe, camera=None, lights=None) -> FrameArguments:
    """Check a frame's arguments; load the scene, frame its camera, light it as it says."""
    width, height = validate_size(size)
    shading = _choice(shading, SHADINGS, "shading")
    lobe = _choice(lobe, LOBES, "lobe")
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
    return FrameArguments(scene, width, height, shading, lobe, camera, lights)


def band_height(height: int, threads: int) -> int:
    """Rows per band of the parallel rasterizer: about four bands per thread, so that a small
    object is still shared by every core, but 8 to 32 rows, so that a triangle rarely spans
    several bands (each band sets up every triangle it meets). The image does not depend on it.
    """
    return min(32, max(8, height // (4 * threads)))


def validate_size(size, minimum: int = 1) -> tuple[int, int]:
    """``(width, height)`` as two integers in [``minimum``, 8192], or ``ValueError``."""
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


def _choice(value, choices, what: str) -> str:
    if not isinstance(value, str) or value.lower() not in choices:
        raise ValueError(f"{what} = {value!r} must be one of {', '.join(choices)}")
    return value.lower()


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


def _light_arrays(lights) -> tuple:
    kinds = np.array(
        [LIGHT_DIRECTIONAL if light.kind == "directional" else LIGHT_POINT for light in lights],
        dtype=np.int64,
    )
    vectors = np.array([light.vector for light in lights], dtype=np.float64).reshape(-1, 3)
    strengths = np.array(
        [np.multiply(light.color, light.intensity) for light in lights], dtype=np.float64
    ).reshape(-1, 3)
    return kinds, vectors, strengths


def material_exponents(materials, n, method: str | None = None) -> list[float]:
    """Each material's exponent: its own, else ``n``.

    With ``method``, a material's own exponent (an MTL ``Ns``, a glTF roughness) outside the
    method's range raises a ``ValueError`` naming the material, its exponent and the range.
    """
    from .._validation import validate_exponent

    default = None if n is None else validate_exponent(n)
    low, high = -math.inf, math.inf
    if method is not None:
        from ..lobes import get_method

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


def render(
    scene,
    method: str = "exact",
    n: float | None = 64.0,
    size=DEFAULT_SIZE,
    shading: str = "phong",
    lobe: str = "blinn",
    *,
    normalize: bool = False,
    cull_back_faces: bool = False,
    camera: Camera | None = None,
    lights=None,
    backend: str = "software",
    **options,
) -> RenderResult:
    r"""Render ``scene`` with the specular lobe of ``method``.

    Parameters
    ----------
    scene
        A :class:`~specshade.render.scene.Scene`, or a name or path for
        :func:`~specshade.render.scene.load_scene`.
    method
        A lobe method of :func:`specshade.method_names` (any spelling it accepts).
    n
        The exponent of every material that has none of its own (see the exponents note of
        :mod:`specshade.render.scene`); ``None`` to require materials' own.
    size
        ``(width, height)`` in pixels, each in [1, 8192].
    shading
        ``"phong"`` (per-pixel normals, the default), ``"gouraud"`` or ``"flat"``.
    lobe
        ``"blinn"`` ($t = N\cdot H$) or ``"phong"`` ($t = R\cdot V$).
    normalize
        Energy normalization of the highlight: $(n+8)/(8\pi)$ for Blinn, $(n+2)/(2\pi)$ for
        Phong (see :mod:`specshade.render.shading`).
    cull_back_faces
        Skip triangles that face away from the camera (off by default: meshes that are not
        closed, such as the teapot, show their inside, lit as two-sided).
    camera
        Overrides the scene's camera (and its automatic framing).
    lights
        Overrides the scene's lights: a sequence of :class:`~specshade.render.scene.Light`.
    backend
        ``"software"`` (this rasterizer) or ``"gl"``: the same scene, camera, lights and
        shading drawn by OpenGL with the method's exported GLSL (:func:`specshade.gl.render`).
    **options
        The lobe method's own options, as for :func:`specshade.specular`.

    Returns
    -------
    RenderResult
        ``.linear`` (float32 ``(H, W, 3)``), ``.srgb8`` (uint8), ``.save_png(path)``.

    Raises
    ------
    ValueError
        For an unknown method, option, shading or lobe; an exponent outside the method's
        range; a bad size; and every bad-scene case of :func:`load_scene`.

    Notes
    -----
    A camera inside a mesh, or close enough that triangles cross its near plane, is handled by
    clipping: the parts of triangles nearer than the near plane are cut away before projection
    (:mod:`specshade.render.raster`), so the image shows the inside of the surface, lit as
    two-sided, and never a NaN. The output is deterministic: the same bytes for the same
    arguments, whatever the number of threads (``NUMBA_NUM_THREADS``, all cores by default).
    ``info["seconds"]`` holds the time of each stage.
    """
    backend = _choice(backend, BACKENDS, "backend")
    if backend == "gl":
        from ..gl import render as render_with_gl

        return render_with_gl(
            scene, method, n, size, shading, lobe, normalize=normalize,
            cull_back_faces=cull_back_faces, camera=camera, lights=lights, **options,
        )
    started = time.perf_counter()
    frame = resolve_frame(scene, size, shading, lobe, camera, lights)
    scene, shading, lobe, camera, lights = (
        frame.scene, frame.shading, frame.lobe, frame.camera, frame.lights
    )
    width, height = frame.width, frame.height

    from ..lobes import canonical_name, prepare

    method = canonical_name(method)
    geometry = scene_geometry(scene)
    exponents = material_exponents(geometry.materials, n, method)
    prepared = [prepare(method, exponent, **options) for exponent in exponents]
    lobe_function, constants, literals = stack_lobe_constants(prepared)
    shade_pixels, shade_points = kernels_for(lobe_function, len(constants), literals)
    diffuse = np.array([m.diffuse for m in geometry.materials], dtype=np.float64)
    specular = np.array(
        [np.multiply(m.specular, m.k_s) for m in geometry.materials], dtype=np.float64
    )
    normalization = np.array([energy_normalization(e, lobe) for e in exponents], dtype=np.float64)
    ambient = np.asarray(scene.ambient, dtype=np.float64)
    background = np.asarray(scene.background, dtype=np.float64)
    light_kind, light_vector, light_strength = _light_arrays(lights)
    eye = np.asarray(camera.eye, dtype=np.float64)  # world coordinates
    model = (
        diffuse,
        specular,
        normalization,
        ambient,
        light_kind,
        light_vector,
        light_strength,
        lobe == "phong",
        bool(normalize),
    )
    prepared_at = time.perf_counter()

    # Vertex stage and set-up.
    s_x, s_y = camera.focal_lengths(width / height)
    clip = vertex_stage(geometry.positions, camera.view_matrix(), (s_x, s_y))
    screen = clip_and_set_up(
        clip, geometry.triangles, width, height, camera.near_distance, bool(cull_back_faces)
    )
    set_up_at = time.perf_counter()

    # Rasterize.
    _, triangle_id, _ = rasterize(screen, width, height, band_height(height, thread_count()))
    rasterized_at = time.perf_counter()

    # Fragment stage.
    linear = np.empty((height, width, 3), dtype=np.float32)
    raster_outputs = (
        triangle_id,
        screen.x,
        screen.y,
        screen.inverse_w,
        screen.corner_weights,
        screen.source_face,
        screen.state,
        geometry.triangles,
    )
    if shading == "phong":
        run_in_parallel(
            shade_pixels,
            height,
            *raster_outputs,
            geometry.positions,
            geometry.normals,
            geometry.plane_normals,
            geometry.material_of_face,
            eye,
            background,
            *model,
            linear,
            *constants,
            interleave=True,
        )
    else:
        # The model at the vertices (Gouraud) or the centroids (flat), once for each side.
        if shading == "gouraud":
            points = np.concatenate([geometry.positions, geometry.positions])
            normals = np.concatenate([geometry.normals, -geometry.normals])
            materials = np.concatenate([geometry.material_of_vertex] * 2)
        else:
            centroids = geometry.positions[geometry.triangles].mean(axis=1)
            points = np.concatenate([centroids, centroids])
            normals = np.concatenate([geometry.plane_normals, -geometry.plane_normals])
            materials = np.concatenate([geometry.material_of_face] * 2)
        colors = np.empty((len(points), 3), dtype=np.float64)
        run_in_parallel(
            shade_points,
            len(points),
            np.ascontiguousarray(points),
            np.ascontiguousarray(normals),
            materials,
            eye,
            *model,
            colors,
            *constants,
        )
        unused = np.zeros((2, 3))
        per_vertex = shading == "gouraud"
        run_in_parallel(
            interpolate_colors,
            height,
            *raster_outputs,
            colors if per_vertex else unused,
            unused if per_vertex else colors,
            per_vertex,
            background,
            linear,
            interleave=True,
        )
    finished = time.perf_counter()

    info = {
        "scene": scene.name,
        "method": method,
        "options": dict(options),
        "exponents": exponents,
        "shading": shading,
        "lobe": lobe,
        "normalize": bool(normalize),
        "size": (width, height),
        "triangles": int(len(geometry.triangles)),
        "screen_triangles": int(len(screen)),
        "covered_pixels": int(np.count_nonzero(triangle_id >= 0)),
        "seconds": {
            "prepare": prepared_at - started,
            "vertex_and_set_up": set_up_at - prepared_at,
            "rasterize": rasterized_at - set_up_at,
            "fragment": finished - rasterized_at,
            "total": finished - started,
        },
    }
    return RenderResult(linear, camera, scene.labels, info)
