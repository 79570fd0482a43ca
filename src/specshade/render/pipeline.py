"""The renderer's entry point: validate, then vertex stage, rasterize, fragment stage."""

from __future__ import annotations

import time
from typing import NamedTuple

import numpy as np

from ..lobes import canonical_name, prepare
from .camera import Camera
from .frame import (  # noqa: F401 - part of the renderer's interface
    DEFAULT_SIZE,
    MAX_IMAGE_SIDE,
    FrameArguments,
    SceneGeometry,
    checked_choice,
    frame_record,
    material_exponents,
    resolve_frame,
    scene_geometry,
    validate_size,
)
from .gl_renderer import render as render_with_gl
from .image import RenderResult
from .lobe_choice import LobeChoice, lobes_per_exponent
from .parallel import run_in_parallel, thread_count
from .raster import clip_and_set_up, rasterize, vertex_stage
from .shading import (
    LIGHT_DIRECTIONAL,
    LIGHT_POINT,
    MeshArrays,
    ShadingModel,
    ShadingPoints,
    energy_normalization,
    interpolate_colors,
    kernels_for,
    stack_lobe_constants,
)

BACKENDS = ("software", "gl")


def band_height(height: int, threads: int) -> int:
    """Rows per band of the parallel rasterizer: about four bands per thread, so that a small
    object is still shared by every core, but 8 to 32 rows, so that a triangle rarely spans
    several bands (each band sets up every triangle it meets). The image does not depend on it.
    """
    return min(32, max(8, height // (4 * threads)))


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


def render(
    scene,
    method: str | LobeChoice = "exact",
    n: float | None = 64.0,
    size=DEFAULT_SIZE,
    shading: str = "phong",
    cosine: str = "half-vector",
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
        A lobe method of :func:`specshade.method_names` (any spelling it accepts), or a lobe
        choice: a callable that gives each material's exponent its own method name or
        ``(method, options)`` pair (:mod:`specshade.render.lobe_choice`; e.g.
        :func:`specshade.selection.best.best_choice`), with no ``**options`` beside it.
    n
        The exponent of every material that has none of its own (see the exponents note of
        :mod:`specshade.render.scene`); ``None`` to require materials' own.
    size
        ``(width, height)`` in pixels, each in [1, 8192].
    shading
        ``"phong"`` (per-pixel normals, the default), ``"gouraud"`` or ``"flat"``.
    cosine
        The cosine the lobe takes: ``"half-vector"`` ($t = N\cdot H$, Blinn's) or
        ``"reflected"`` ($t = R\cdot V$, Phong's).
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
        shading drawn by OpenGL with the method's exported GLSL
        (:func:`specshade.render.gl_renderer.render`).
    **options
        The lobe method's own options, as for :func:`specshade.specular`.

    Returns
    -------
    RenderResult
        ``.linear`` (float32 ``(H, W, 3)``), ``.srgb8`` (uint8), ``.save_png(path)``.

    Raises
    ------
    ValueError
        For an unknown method, option, shading or cosine; an exponent outside the method's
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
    backend = checked_choice(backend, BACKENDS, "backend")
    if backend == "gl":
        views = {"camera": camera, "lights": lights, "cull_back_faces": cull_back_faces}
        return render_with_gl(scene, method, n, size, shading, cosine, normalize=normalize,
                              **views, **options)  # fmt: skip
    started = time.perf_counter()
    frame = resolve_frame(scene, size, shading, cosine, camera, lights)
    geometry = scene_geometry(frame.scene)
    lobe_set_up = set_up_lobe(frame, geometry, method, n, normalize, options)
    prepared_at = time.perf_counter()
    screen = set_up_triangles(frame, geometry, cull_back_faces)
    set_up_at = time.perf_counter()
    triangle_id = rasterize_frame(frame, screen)
    rasterized_at = time.perf_counter()
    linear = shade(frame, geometry, lobe_set_up, screen, triangle_id)
    times = (started, prepared_at, set_up_at, rasterized_at, time.perf_counter())
    info = frame_info(frame, geometry, lobe_set_up, screen, triangle_id, times, normalize)
    return RenderResult(linear, frame.camera, frame.scene.labels, info)


# ---------------------------------------------------------------------------------------------
# The stages.


class LobeSetUp(NamedTuple):
    """The lobe made ready for a frame: the kernels, their constants and the model."""

    choices: list  # (method, options) of each material
    exponents: list
    shade_pixels: object
    shade_points: object
    constants: tuple
    model: ShadingModel


def set_up_lobe(frame, geometry, method, n, normalize, options) -> LobeSetUp:
    """Prepare ``method`` for each material's exponent, and the shading model's arrays."""
    single = None if callable(method) else canonical_name(method)
    exponents = material_exponents(geometry.materials, n, single)
    choices = lobes_per_exponent(method, exponents, options)
    prepared = [prepare(name, e, **chosen) for (name, chosen), e in zip(choices, exponents)]
    lobe_function, constants, literals = stack_lobe_constants(prepared)
    shade_pixels, shade_points = kernels_for(lobe_function, len(constants), literals)
    materials = geometry.materials
    light_kind, light_vector, light_strength = _light_arrays(frame.lights)
    model = ShadingModel(
        diffuse=np.array([m.diffuse for m in materials], dtype=np.float64),
        specular=np.array([np.multiply(m.specular, m.k_s) for m in materials], dtype=np.float64),
        normalization=np.array(
            [energy_normalization(e, frame.cosine) for e in exponents], dtype=np.float64
        ),
        ambient=np.asarray(frame.scene.ambient, dtype=np.float64),
        light_kind=light_kind,
        light_vector=light_vector,
        light_strength=light_strength,
        reflected_cosine=frame.cosine == "reflected",
        normalize=bool(normalize),
    )
    return LobeSetUp(choices, exponents, shade_pixels, shade_points, constants, model)


def set_up_triangles(frame, geometry, cull_back_faces: bool):
    """Vertex stage (world to clip coordinates), near-plane clipping and triangle set-up."""
    camera = frame.camera
    s_x, s_y = camera.focal_lengths(frame.width / frame.height)
    clip = vertex_stage(geometry.positions, camera.view_matrix(), (s_x, s_y))
    return clip_and_set_up(
        clip,
        geometry.triangles,
        frame.width,
        frame.height,
        camera.near_distance,
        bool(cull_back_faces),
    )


def rasterize_frame(frame, screen) -> np.ndarray:
    """The triangle that covers each pixel, nearest first (-1 for none)."""
    _, triangle_id, _ = rasterize(
        screen, frame.width, frame.height, band_height(frame.height, thread_count())
    )
    return triangle_id


def frame_info(frame, geometry, lobe: LobeSetUp, screen, triangle_id, times, normalize) -> dict:
    """What :func:`render` reports in ``RenderResult.info``; ``times`` are the clock at the
    start and after each stage."""
    started, prepared_at, set_up_at, rasterized_at, finished = times
    return {
        **frame_record(frame, geometry, lobe.choices, lobe.exponents, normalize),
        "screen_triangles": int(len(screen.source_face)),
        "covered_pixels": int(np.count_nonzero(triangle_id >= 0)),
        "seconds": {
            "prepare": prepared_at - started,
            "vertex_and_set_up": set_up_at - prepared_at,
            "rasterize": rasterized_at - set_up_at,
            "fragment": finished - rasterized_at,
            "total": finished - started,
        },
    }


def shade(frame, geometry, lobe: LobeSetUp, screen, triangle_id) -> np.ndarray:
    """The fragment stage: the frame's linear RGB, ``(H, W, 3)`` float32, from the set-up
    triangles ``screen`` and the rasterizer's ``triangle_id``."""
    linear = np.empty((frame.height, frame.width, 3), dtype=np.float32)
    eye = np.asarray(frame.camera.eye, dtype=np.float64)  # world coordinates
    background = np.asarray(frame.scene.background, dtype=np.float64)
    if frame.shading == "phong":  # the model at every pixel, with interpolated normals
        run_in_parallel(
            lobe.shade_pixels,
            frame.height,
            triangle_id,
            screen,
            MeshArrays(
                geometry.triangles,
                geometry.positions,
                geometry.normals,
                geometry.plane_normals,
                geometry.material_of_face,
            ),
            eye,
            background,
            lobe.model,
            linear,
            *lobe.constants,
            interleave=True,
        )
        return linear
    # The model at the vertices (Gouraud) or the centroids (flat), once for each side.
    per_vertex = frame.shading == "gouraud"
    if per_vertex:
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
        lobe.shade_points,
        len(points),
        ShadingPoints(np.ascontiguousarray(points), np.ascontiguousarray(normals), materials),
        eye,
        lobe.model,
        colors,
        *lobe.constants,
    )
    unused = np.zeros((2, 3))
    run_in_parallel(
        interpolate_colors,
        frame.height,
        triangle_id,
        screen,
        geometry.triangles,
        colors if per_vertex else unused,
        unused if per_vertex else colors,
        per_vertex,
        background,
        linear,
        interleave=True,
    )
    return linear
