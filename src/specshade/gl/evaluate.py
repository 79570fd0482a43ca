"""The exported GLSL run by the driver on arrays: one fullscreen pass into a float texture.

Each input value is one texel of a one-channel float32 texture (``R32F``); a fragment shader
reads its texel with ``texelFetch``, calls the exported function and writes the result to a
float32 framebuffer of the same size, which is read back. Nothing is filtered, blended or
converted on the way, so the values are exactly what the shader computed.
"""

from __future__ import annotations

import numpy as np

from ..glsl import GLSLLobe, export_lobe
from .context import ProgramCache, current_gl_context

__all__ = ["evaluate_lobe", "evaluate_lobe_vectors", "evaluate_expression", "lobe_textures"]

PASS_WIDTH = 4096
GLSL_VERSION = "#version 330 core"
FULLSCREEN_VERTEX_SHADER = f"""{GLSL_VERSION}
void main()
{{
    // One triangle that covers the viewport: (-1, -1), (3, -1), (-1, 3).
    vec2 corner = vec2(float((gl_VertexID << 1) & 2), float(gl_VertexID & 2));
    gl_Position = vec4(2.0 * corner - 1.0, 0.0, 1.0);
}}
"""

_PROGRAMS = ProgramCache()


def _program(context, fragment_source: str):
    return _PROGRAMS.get(context, fragment_source, FULLSCREEN_VERTEX_SHADER, fragment_source)


def lobe_textures(context, lobe: GLSLLobe, program, first_unit: int = 0) -> list:
    """Upload ``lobe``'s tables, bind them from texture unit ``first_unit`` on and point the
    program's samplers at them; return the textures (release them after the draw)."""
    textures = []
    for offset, (name, values) in enumerate(sorted(lobe.textures.items())):
        height, width = values.shape
        texture = context.texture((width, height), 1, values.tobytes(), dtype="f4")
        texture.filter = (context.NEAREST, context.NEAREST)
        texture.repeat_x = texture.repeat_y = False
        texture.use(first_unit + offset)
        if name in program:
            program[name].value = first_unit + offset
        textures.append(texture)
    return textures


def _as_texture_rows(values: np.ndarray, components: int) -> tuple[np.ndarray, int, int]:
    count = values.shape[0]
    width = min(PASS_WIDTH, max(count, 1))
    height = -(-max(count, 1) // width)
    padded = np.zeros((width * height, components), dtype=np.float32)
    padded[:count] = values.reshape(count, components)
    return padded, width, height


def _run(
    declarations: str, expression: str, inputs: dict, count: int, lobe: GLSLLobe | None
) -> np.ndarray:
    """Evaluate ``expression`` per texel; ``inputs`` maps a name to ``(count, c)`` float32."""
    with current_gl_context() as context:
        return _run_current(context, declarations, expression, inputs, count, lobe)


def _run_current(context, declarations, expression, inputs, count, lobe):
    fetch_lines = []
    sampler_lines = []
    for name, values in inputs.items():
        components = values.shape[1]
        kind = "float" if components == 1 else f"vec{components}"
        swizzle = "rgba"[:components]
        sampler_lines.append(f"uniform sampler2D input_{name};")
        fetch_lines.append(
            f"    {kind} {name} = texelFetch(input_{name}, ivec2(gl_FragCoord.xy), 0).{swizzle};"
        )
    source = "\n".join(
        [
            GLSL_VERSION,
            *sampler_lines,
            declarations,
            "layout(location = 0) out float result;",
            "void main()",
            "{",
            *fetch_lines,
            f"    result = {expression};",
            "}",
            "",
        ]
    )
    program = _program(context, source)
    created = []
    try:
        width = height = None
        for unit, (name, values) in enumerate(inputs.items()):
            padded, width, height = _as_texture_rows(values, values.shape[1])
            texture = context.texture(
                (width, height), values.shape[1], padded.tobytes(), dtype="f4"
            )
            texture.filter = (context.NEAREST, context.NEAREST)
            texture.use(unit)
            if f"input_{name}" in program:  # an input the function ignores is optimized away
                program[f"input_{name}"].value = unit
            created.append(texture)
        if lobe is not None:
            created += lobe_textures(context, lobe, program, first_unit=len(inputs))
        target = context.texture((width, height), 1, dtype="f4")
        created.append(target)
        framebuffer = context.framebuffer(color_attachments=[target])
        created.append(framebuffer)
        framebuffer.use()
        context.viewport = (0, 0, width, height)
        context.disable(context.DEPTH_TEST | context.BLEND | context.CULL_FACE)
        vertex_array = context.vertex_array(program, [])
        created.append(vertex_array)
        vertex_array.render(context.TRIANGLES, vertices=3)
        data = framebuffer.read(components=1, dtype="f4", alignment=1)
    finally:
        for item in created:
            item.release()
    return np.frombuffer(data, dtype=np.float32)[:count].copy()


def evaluate_lobe(lobe, t, n=None, **options) -> np.ndarray:
    """The exported function evaluated by the driver on every value of ``t``.

    Parameters
    ----------
    lobe
        A :class:`~specshade.glsl.GLSLLobe`, or a method name (then ``n`` and ``options``
        go to :func:`~specshade.glsl.export_lobe`).
    t
        Cosines, any shape; sent to the shader as float32.
    n
        For a method name: the exponent. For a run-time-``n`` lobe (``uniform=True``): the
        value passed to it, a scalar or an array of ``t``'s shape.
    **options
        For a method name: ``uniform`` and the other arguments of
        :func:`~specshade.glsl.export_lobe`, and the method's own options; ignored with a
        :class:`~specshade.glsl.GLSLLobe`.

    Returns
    -------
    numpy.ndarray
        float32, the shape of ``t``.

    Raises
    ------
    GLUnavailableError
        Where no OpenGL context can be created.
    ValueError
        For a run-time-``n`` lobe without ``n``, and as
        :func:`~specshade.glsl.export_lobe` raises for a method name.
    """
    if not isinstance(lobe, GLSLLobe):
        uniform = bool(options.pop("uniform", False))
        lobe = export_lobe(lobe, None if uniform else n, uniform=uniform, **options)
        if not uniform:
            n = None
    values = np.asarray(t, dtype=np.float32)
    inputs = {"t": values.reshape(-1, 1)}
    if lobe.uniform:
        if n is None:
            raise ValueError("a run-time-n lobe needs n")
        exponents = np.broadcast_to(np.asarray(n, dtype=np.float32), values.shape)
        inputs["n"] = np.ascontiguousarray(exponents).reshape(-1, 1)
        call = f"{lobe.function}(t, n)"
    else:
        call = f"{lobe.function}(t)"
    result = _run(lobe.code, call, inputs, values.size, lobe)
    return result.reshape(values.shape)


def evaluate_lobe_vectors(lobe: GLSLLobe, normals, halfways, n=None) -> np.ndarray:
    """``spec_lobe_nh(N, H)`` by the driver, for ``(..., 3)`` arrays of unit vectors.

    Parameters
    ----------
    lobe : GLSLLobe
        A lobe exported with ``one_minus_t="cross"``.
    normals : array_like, shape (..., 3)
        Unit surface normals $N$; sent as float32.
    halfways : array_like, shape (..., 3)
        Unit half vectors $H$, of ``normals``' shape.
    n : float or array_like, optional
        For a run-time-``n`` lobe: the exponent, a scalar or an array of shape ``(...)``;
        required there, ignored otherwise.

    Returns
    -------
    numpy.ndarray
        float32, of shape ``(...)``: the lobe at each pair.

    Raises
    ------
    ValueError
        For a lobe without the vector function, arrays of different or wrong shapes, or a
        run-time-``n`` lobe without ``n``.
    GLUnavailableError
        Where no OpenGL context can be created.
    """
    if lobe.vector_function is None:
        raise ValueError("the lobe was exported without one_minus_t='cross'")
    normals = np.asarray(normals, dtype=np.float32)
    halfways = np.asarray(halfways, dtype=np.float32)
    if normals.shape != halfways.shape or normals.shape[-1] != 3:
        raise ValueError("normals and halfways must be arrays of the same shape (..., 3)")
    shape = normals.shape[:-1]
    inputs = {"N": normals.reshape(-1, 3), "H": halfways.reshape(-1, 3)}
    call = f"{lobe.vector_function}(N, H)"
    if lobe.uniform:
        if n is None:
            raise ValueError("a run-time-n lobe needs n")
        inputs["n"] = np.ascontiguousarray(
            np.broadcast_to(np.asarray(n, dtype=np.float32), shape)
        ).reshape(-1, 1)
        call = f"{lobe.vector_function}(N, H, n)"
    count = int(np.prod(shape)) if shape else 1
    return _run(lobe.code, call, inputs, count, lobe).reshape(shape)


def evaluate_expression(expression: str, x, declarations: str = "") -> np.ndarray:
    """A GLSL ``float`` expression of ``x`` by the driver, on every value of ``x``
    (to measure the driver's own functions: ``acos(x)``, ``cos(x)``, ``pow(x, 64.0)``).

    Parameters
    ----------
    expression : str
        A GLSL expression of type ``float`` in the variable ``float x``.
    x : array_like
        The values, any shape; sent as float32.
    declarations : str, default ""
        GLSL placed before the shader's ``main`` (functions, constants) that the expression
        may use.

    Returns
    -------
    numpy.ndarray
        float32, the shape of ``x``: the expression at each value.

    Raises
    ------
    GLUnavailableError
        Where no OpenGL context can be created.
    """
    values = np.asarray(x, dtype=np.float32)
    return _run(declarations, expression, {"x": values.reshape(-1, 1)}, values.size, None).reshape(
        values.shape
    )
