r"""The software renderer's scenes drawn by OpenGL, with the exported GLSL lobe.

:func:`render` takes the arguments of :func:`specshade.render.render` and returns the same
:class:`~specshade.render.RenderResult`; what differs is who rasterizes and shades: the
driver, in float32, with the lobe that :func:`specshade.glsl.export_lobe` prints for each
material's exponent (one program per distinct lobe).

How each stage matches the software renderer
--------------------------------------------
Camera
    The same view matrix and focal lengths: $x_c = s_x x_{eye}$, $y_c = s_y y_{eye}$,
    $w_c = -z_{eye}$. Depth is a standard perspective depth between planes fitted around the
    scene's bounding sphere, so it resolves $1/w$ as finely as 24 bits allow over the scene
    only; the near plane is never nearer than the camera's, and no geometry lies between the
    two, so nothing else is clipped. The nearer fragment wins (``LESS``), ties go to the
    triangle drawn first, as in the software rasterizer; meshes are drawn in scene order.
Rasterization
    The driver's: pixel centres sampled, counter-clockwise front faces (the software
    renderer's convention), optional back-face culling. The image is read back bottom row
    first and flipped to the software renderer's orientation (row 0 at the top).
Shading
    The reflection model of :mod:`specshade.render.shading`, line for line, in GLSL:
    ``"phong"`` interpolates position and normal (perspective-correct), renormalizes, falls
    back to the triangle's plane where the normals cancel, and turns the normal towards
    the viewer on back faces; ``"gouraud"`` evaluates the model at the vertices for both sides
    and interpolates the colours; ``"flat"`` evaluates it at the triangle's centroid with its
    plane's normal. The Gouraud and flat models run in the vertex shader, with the same
    exported lobe.

Expected differences (the GL tests measure them): pixels whose centre lies within about
1/256 pixel of a silhouette edge (the two rasterizers snap float32 and float64 vertices to
the 1/256-pixel grid), where one image shows the background and the other the surface;
float32 rather than float64 arithmetic everywhere else, a few units in the 7th digit.
"""

from __future__ import annotations

import inspect
import time
import weakref
from dataclasses import dataclass

import numpy as np

from ..gl.context import ProgramCache, current_gl_context, release_later
from ..gl.evaluate import lobe_textures
from ..glsl import export_lobe
from ..lobes import canonical_name
from .camera import Camera
from .frame import (
    DEFAULT_SIZE,
    frame_record,
    material_exponents,
    resolve_frame,
    scene_geometry,
)
from .gl_shaders import (  # noqa: F401 - the shader texts are part of this module's interface
    COLOR_FRAGMENT,
    FLAT_VERTEX,
    FRAGMENT_SHADER,
    GLSL_VERSION,
    GOURAUD_VERTEX,
    MAX_LIGHTS,
    PHONG_FRAGMENT,
    REFLECTION_GLSL,
    VERTEX_SHADER,
)
from .image import RenderResult
from .lobe_choice import LobeChoice, lobes_per_exponent
from .scene import Scene
from .shading import energy_normalization

__all__ = ["MAX_LIGHTS", "GLFrame", "prepare_frame", "render"]


def _shader_sources(lobe, shading: str) -> tuple[str, str]:
    if lobe.vector_function is not None:
        blinn_call = f"{lobe.vector_function}(N, H / length_h)"
        phong_call = f"{lobe.vector_function}(R, V)"
        # H/length_h is undefined for length_h = 0; the scalar path gives 0 there.
        blinn_call = f"(length_h > 0.0 ? {blinn_call} : 0.0)"
    else:
        blinn_call = f"{lobe.function}(t)"
        phong_call = f"{lobe.function}(t)"
    reflection = REFLECTION_GLSL.replace("{blinn_call}", blinn_call).replace(
        "{phong_call}", phong_call
    )
    common = dict(version=GLSL_VERSION, max_lights=MAX_LIGHTS)
    if shading == "phong":
        vertex = VERTEX_SHADER.format(
            **common, color_outputs="", lobe="", reflection="", vertex_shading=""
        )
        fragment = FRAGMENT_SHADER.format(
            **common,
            color_inputs="",
            lobe=lobe.code,
            reflection=reflection,
            fragment_shading=PHONG_FRAGMENT,
        )
    else:
        interpolation = "flat " if shading == "flat" else ""
        vertex = VERTEX_SHADER.format(
            **common,
            color_outputs=(
                f"{interpolation}out vec3 front_color;\n{interpolation}out vec3 back_color;"
            ),
            lobe=lobe.code,
            reflection=reflection,
            vertex_shading=GOURAUD_VERTEX if shading == "gouraud" else FLAT_VERTEX,
        )
        fragment = FRAGMENT_SHADER.format(
            **common,
            color_inputs=(
                f"{interpolation}in vec3 front_color;\n{interpolation}in vec3 back_color;"
            ),
            lobe="",
            reflection="",
            fragment_shading=COLOR_FRAGMENT,
        )
    return vertex, fragment


# Room for every exponent of one frame (a program per material exponent and shading mode):
# an evicted program would be released under a frame still drawing with it.
_PROGRAMS = ProgramCache(capacity=1024)
_BUFFERS: dict = {}


def _program(context, lobe, shading: str):
    vertex, fragment = _shader_sources(lobe, shading)
    return _PROGRAMS.get(context, (vertex, fragment), vertex, fragment)


def _vertex_buffer(context, scene: Scene, geometry):
    """Every triangle's three corners, each with position, normal, plane normal and centroid
    (float32, world coordinates): un-indexed, so that per-triangle values reach the shaders."""
    cached = _BUFFERS.get(id(scene))
    if cached is not None and cached[0]() is scene:
        return cached[1]
    corners = geometry.triangles.reshape(-1)
    per_face = np.repeat(np.arange(len(geometry.triangles)), 3)
    centroids = geometry.positions[geometry.triangles].mean(axis=1)
    interleaved = np.concatenate(
        [
            geometry.positions[corners],
            geometry.normals[corners],
            geometry.plane_normals[per_face],
            centroids[per_face],
        ],
        axis=1,
    ).astype(np.float32)
    buffer = context.buffer(np.ascontiguousarray(interleaved).tobytes())
    _BUFFERS[id(scene)] = (weakref.ref(scene), buffer)
    weakref.finalize(scene, _release_buffer, id(scene))
    return buffer


def _release_buffer(key):
    entry = _BUFFERS.pop(key, None)
    if entry is not None:
        release_later(entry[1])


def depth_range(camera: Camera, bounds) -> tuple[float, float]:
    """``(near, far)`` planes around the bounding sphere of ``bounds`` (world coordinates):
    every vertex lies between them, and ``near`` is never nearer than the camera's."""
    bounds = np.asarray(bounds, dtype=np.float64)
    center = 0.5 * (bounds[0] + bounds[1])
    radius = max(0.5 * float(np.linalg.norm(bounds[1] - bounds[0])), 1e-12)
    view = camera.view_matrix()
    distance = -float(view[2, :3] @ center + view[2, 3])  # along the view axis
    near = max(camera.near_distance, 0.999 * (distance - radius))
    far = max(1.001 * (distance + radius), 2.0 * near)
    return near, far


def world_to_clip(camera: Camera, aspect: float, near: float, far: float) -> np.ndarray:
    """4x4 matrix, world to clip coordinates, the software renderer's projection plus depth."""
    s_x, s_y = camera.focal_lengths(aspect)
    projection = np.zeros((4, 4))
    projection[0, 0] = s_x
    projection[1, 1] = s_y
    projection[2, 2] = -(far + near) / (far - near)
    projection[2, 3] = -2.0 * far * near / (far - near)
    projection[3, 2] = -1.0  # w_c = -z_eye
    return projection @ camera.view_matrix()


def _light_uniforms(lights) -> dict:
    kinds = np.zeros(MAX_LIGHTS, dtype=np.int32)
    vectors = np.zeros((MAX_LIGHTS, 3), dtype=np.float32)
    strengths = np.zeros((MAX_LIGHTS, 3), dtype=np.float32)
    for i, light in enumerate(lights):
        kinds[i] = 0 if light.kind == "directional" else 1
        vectors[i] = light.vector
        strengths[i] = np.multiply(light.color, light.intensity)
    return {
        "light_count": len(lights),
        "light_kind": kinds,
        "light_vector": vectors,
        "light_strength": strengths,
    }


@dataclass
class _Draw:
    program: object
    vertex_array: object
    first: int
    count: int
    uniforms: dict
    lobe: object


class GLFrame:
    """A scene set up for drawing: programs, buffers and a float framebuffer.

    Made by :func:`prepare_frame`; :meth:`draw` renders into the framebuffer,
    :meth:`finish` waits for the driver, :meth:`read` returns the linear image. Keeping the
    set-up apart is what lets :func:`~specshade.render.gl_benchmark.gl_frame_benchmark` time frames
    alone. Call :meth:`release` when done.

    Parameters
    ----------
    context : moderngl.Context
        The context of :func:`~specshade.gl.context.gl_context` the frame lives in.
    scene : Scene
        The scene, validated.
    camera : Camera
        The camera, given or framed.
    lights : tuple of Light
        The lights, given or the default rig.
    draws : list
        One draw per material: its program (the lobe of its exponent), vertex array, range
        of vertices and uniforms.
    size : tuple of (int, int)
        ``(width, height)`` of the framebuffer in pixels.
    background : tuple of 3 floats
        Linear RGB of pixels that no triangle covers.
    near_far : tuple of (float, float)
        The depth range of the projection, eye coordinates.
    info : dict
        The render record that :func:`render` reports (method, options, timings, ...).
    """

    def __init__(self, context, scene, camera, lights, draws, size, background, near_far, info):
        self.context = context
        self.scene = scene
        self.camera = camera
        self.lights = lights
        self.draws = draws
        self.size = size
        self.background = background
        self.near_far = near_far
        self.info = info
        width, height = size
        with current_gl_context():
            self._color = context.texture((width, height), 4, dtype="f4")
            self._depth = context.depth_renderbuffer((width, height))
            self.framebuffer = context.framebuffer(
                color_attachments=[self._color], depth_attachment=self._depth
            )
        self._textures: list = []

    def draw(self, cull_back_faces: bool = False) -> None:
        """Clear to the background and draw every mesh (no wait for the driver)."""
        with current_gl_context():
            self._draw(bool(cull_back_faces))

    def _draw(self, cull_back_faces: bool) -> None:
        context = self.context
        self.framebuffer.use()
        width, height = self.size
        context.viewport = (0, 0, width, height)
        context.disable(context.BLEND)
        context.enable(context.DEPTH_TEST)
        context.depth_func = "<"
        context.front_face = "ccw"
        if cull_back_faces:
            context.enable(context.CULL_FACE)
            context.cull_face = "back"
        else:
            context.disable(context.CULL_FACE)
        red, green, blue = self.background
        self.framebuffer.clear(red, green, blue, 0.0, depth=1.0)
        for textures in self._textures:
            for texture in textures:
                texture.release()
        self._textures = []
        for draw in self.draws:
            for name, value in draw.uniforms.items():
                if name in draw.program:
                    member = draw.program[name]
                    if isinstance(value, np.ndarray):
                        member.write(np.ascontiguousarray(value).tobytes())
                    else:
                        member.value = value
            self._textures.append(lobe_textures(context, draw.lobe, draw.program))
            draw.vertex_array.render(context.TRIANGLES, vertices=draw.count, first=draw.first)

    def finish(self) -> None:
        """Wait until the driver has drawn everything (``glFinish``)."""
        with current_gl_context():
            self.context.finish()

    def read(self) -> tuple[np.ndarray, np.ndarray]:
        """``(linear, covered)``: ``(H, W, 3)`` float32 in image orientation (row 0 at the
        top) and the ``(H, W)`` mask of pixels a triangle covered."""
        width, height = self.size
        with current_gl_context():
            data = self.framebuffer.read(components=4, dtype="f4", alignment=1)
        rgba = np.frombuffer(data, dtype=np.float32).reshape(height, width, 4)[::-1]
        return np.ascontiguousarray(rgba[:, :, :3]), rgba[:, :, 3] > 0.0

    def release(self) -> None:
        """Release the framebuffer, vertex arrays and textures (programs stay cached)."""
        with current_gl_context():
            for textures in self._textures:
                for texture in textures:
                    texture.release()
            self._textures = []
            for draw in self.draws:
                draw.vertex_array.release()
            self.draws = []
            self.framebuffer.release()
            self._color.release()
            self._depth.release()


def _set_up_draws(context, scene, geometry, exponents, exported, shading, cosine, common):
    """One draw per mesh: its program (its exponent's lobe), vertex array and uniforms."""
    buffer = _vertex_buffer(context, scene, geometry)
    draws = []
    faces = geometry.material_of_face
    for index, material in enumerate(geometry.materials):
        members = np.flatnonzero(faces == index)
        if members.size == 0:
            continue
        exponent = exponents[index]
        lobe_source = exported[exponent]
        program = _program(context, lobe_source, shading)
        attributes = ["position", "normal", "plane_normal", "face_center"]
        present = [name for name in attributes if name in program]
        layout = " ".join("3f" if name in present else "12x" for name in attributes)
        vertex_array = context.vertex_array(program, [(buffer, layout, *present)])
        uniforms = dict(common)
        uniforms.update(
            diffuse=tuple(float(v) for v in material.diffuse),
            specular=tuple(float(v) for v in np.multiply(material.specular, material.k_s)),
            normalization=float(energy_normalization(exponent, cosine)),
        )
        # Faces of one mesh are contiguous in the scene's arrays.
        draws.append(
            _Draw(
                program,
                vertex_array,
                int(members[0]) * 3,
                int(members.size) * 3,
                uniforms,
                lobe_source,
            )
        )
    return draws


def _export_lobes(geometry, method, n, options, **export_options) -> tuple:
    """Each material's exponent, its ``(method, options)`` and the exported lobe of each
    distinct exponent."""
    single = None if callable(method) else canonical_name(method)
    exponents = material_exponents(geometry.materials, n, single)
    choices = lobes_per_exponent(method, exponents, options)
    exported = {}
    for exponent, (name, chosen) in zip(exponents, choices, strict=True):
        if exponent not in exported:
            exported[exponent] = export_lobe(name, exponent, **export_options, **chosen)
    return exponents, choices, exported


def prepare_frame(
    scene,
    method: str | LobeChoice = "exact",
    n: float | None = 64.0,
    size=DEFAULT_SIZE,
    shading: str = "phong",
    cosine: str = "half-vector",
    *,
    normalize: bool = False,
    camera: Camera | None = None,
    lights=None,
    one_minus_t: str = "direct",
    arccos: str = "polynomial",
    **options,
) -> GLFrame:
    r"""Validate everything, then set up a :class:`GLFrame` for :func:`render` to draw.

    Every argument is checked, and every lobe exported, before the GL context is touched:
    a bad method, option, exponent, size, shading, cosine or scene raises ``ValueError``
    without a shader being compiled.

    Parameters
    ----------
    scene, method, n, size, shading, cosine, normalize, camera, lights
        As for :func:`specshade.render.render`.
    one_minus_t, arccos
        How the lobe is exported (:func:`specshade.glsl.glsl_function`):
        ``one_minus_t="cross"`` evaluates the lobe from the vectors, with
        $1 - N\cdot H = \lVert N\times H\rVert^2/(1 + N\cdot H)$.
    **options
        The lobe method's own options.

    Returns
    -------
    GLFrame
        The frame, ready to draw; its ``info`` holds the render record, with the seconds
        spent validating (``"prepare"``) and setting up GL objects (``"set_up"``).

    Raises
    ------
    GLUnavailableError
        Where no OpenGL context can be created (after every check above).
    """
    started = time.perf_counter()
    frame = resolve_frame(scene, size, shading, cosine, camera, lights)
    scene, shading, cosine, camera, lights = (
        frame.scene,
        frame.shading,
        frame.cosine,
        frame.camera,
        frame.lights,
    )
    width, height = frame.width, frame.height
    if len(lights) > MAX_LIGHTS:
        raise ValueError(f"the GL renderer takes at most {MAX_LIGHTS} lights, got {len(lights)}")

    geometry = scene_geometry(scene)
    exponents, choices, exported = _export_lobes(
        geometry, method, n, options, one_minus_t=one_minus_t, arccos=arccos
    )
    near, far = depth_range(camera, scene.bounds)
    matrix = world_to_clip(camera, width / height, near, far)
    common = {
        "world_to_clip": np.ascontiguousarray(matrix.T, dtype=np.float32),  # column-major
        "eye": tuple(float(v) for v in camera.eye),
        "ambient": tuple(float(v) for v in scene.ambient),
        "phong_lobe": cosine == "reflected",
        "normalize_energy": bool(normalize),
        **_light_uniforms(lights),
    }
    prepared_at = time.perf_counter()

    with current_gl_context() as context:
        draws = _set_up_draws(
            context, scene, geometry, exponents, exported, shading, cosine, common
        )
        renderer_name = str(context.info["GL_RENDERER"])
    info = {
        **frame_record(frame, geometry, choices, exponents, normalize),
        "backend": "gl",
        "renderer": renderer_name,
        "one_minus_t": one_minus_t,
        "arccos": arccos,
        "depth_range": (near, far),
        "seconds": {"prepare": prepared_at - started, "set_up": time.perf_counter() - prepared_at},
    }
    return GLFrame(
        context, scene, camera, lights, draws, (width, height), scene.background, (near, far), info
    )


def render(scene, *arguments, cull_back_faces: bool = False, **keywords) -> RenderResult:
    r"""Render ``scene`` with OpenGL and the exported GLSL lobe of ``method``.

    Parameters
    ----------
    scene, method, n, size, shading, cosine, normalize, camera, lights, one_minus_t, arccos
        As for :func:`prepare_frame`, to which they are passed on: the scene, then
        ``method`` (a name or a lobe choice), ``n``, ``size``, ``shading`` and ``cosine`` (in
        that order, or by name), and by name the rest.
    **options
        The method's own options, as for :func:`prepare_frame`.
    cull_back_faces : bool, default False
        As for :func:`specshade.render.render`.

    Returns
    -------
    RenderResult
        As the software renderer's: ``.linear`` (float32 ``(H, W, 3)``, row 0 at the top),
        ``.srgb8``, ``.save_png(path)``; ``info`` adds ``"backend": "gl"`` and the driver's
        ``"renderer"``.

    Raises
    ------
    ValueError
        For every bad argument, before any shader is compiled.
    GLUnavailableError
        Where no OpenGL context can be created (the message names the missing piece).
    """
    frame = prepare_frame(scene, *arguments, **keywords)
    try:
        drawn_at = time.perf_counter()
        frame.draw(cull_back_faces=bool(cull_back_faces))
        frame.finish()
        finished_at = time.perf_counter()
        linear, covered = frame.read()
        read_at = time.perf_counter()
    finally:
        frame.release()
    info = dict(frame.info)
    seconds = dict(info["seconds"])
    seconds.update(draw=finished_at - drawn_at, read_back=read_at - finished_at)
    seconds["total"] = sum(seconds.values())
    info.update(
        seconds=seconds,
        covered_pixels=int(np.count_nonzero(covered)),
        cull_back_faces=bool(cull_back_faces),
    )
    return RenderResult(linear, frame.camera, frame.scene.labels, info)


def _signature_with_culling(signature: inspect.Signature) -> inspect.Signature:
    """``prepare_frame``'s signature with ``cull_back_faces`` before its ``**options``."""
    parameters = list(signature.parameters.values())
    cull = inspect.Parameter(
        "cull_back_faces", inspect.Parameter.KEYWORD_ONLY, default=False, annotation="bool"
    )
    return signature.replace(
        parameters=[*parameters[:-1], cull, parameters[-1]], return_annotation="RenderResult"
    )


# help() and the documentation show render's parameters, which it passes on to prepare_frame.
render.__signature__ = _signature_with_culling(inspect.signature(prepare_frame))  # type: ignore[attr-defined]
