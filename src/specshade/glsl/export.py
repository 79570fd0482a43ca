r"""GLSL for every lobe method, printed from the traced formula (:mod:`specshade.codegen`).

This module holds no formula. It traces the method (:func:`specshade.codegen.trace_method`,
or :func:`~specshade.codegen.trace_runtime` for a run-time exponent), applies the GLSL
choices below to the graph, and prints it with :mod:`specshade.codegen.emit`; a method added
to the registry exports as it is.

The function
------------
``float spec_lobe(float t)`` takes $t = N\cdot H$ (or $R\cdot V$) and treats it as
:func:`specshade.specular` does: a negative or NaN $t$ gives 0 and $t > 1$ counts as 1; no
``pow`` of 0, of a negative base, or of exponent 0 is ever evaluated (the emitter proves it
on the graph), and the constants are the float32 values of the numpy path, printed so that
they read back exactly.

Run-time exponent (``uniform=True``)
------------------------------------
``float spec_lobe(float t, float n)`` computes the per-``n`` constants in the shader, as the
method record's run-time form (:class:`specshade.lobes.RuntimeForm`) says, with ``n``
clamped to the method's range ([1, 1024], [1, 256] for ``lut``); the comment states how each
constant follows ``n`` and its measured error. ``pow2-schlick`` and ``pow2-linear`` keep the
number of squarings of their ``squarings`` option (default
:data:`specshade.lobes.pow2_schlick.RUNTIME_SQUARINGS`, 3): it is the shape of the code, and
a branch on ``n`` would diverge between pixels of different materials.

Tables
------
``lut`` reads its table from a float32 texture (``lut_storage="texture"``, the default):
``uniform sampler2D spec_lobe_table``, one channel (``R32F``), read with ``texelFetch``;
entry ``k`` lies at texel ``(k % W, k / W)`` with ``W`` the width printed in the code (at
most 4096). For a fixed ``n`` the texture holds that ``n``'s row (``samples`` entries); with
``uniform=True`` the whole $256 \times$ ``samples`` table, row ``e - 1`` for exponent ``e``.
Bind it with nearest filtering and no mipmaps; :attr:`GLSLLobe.textures` holds the arrays to
upload. ``lut_storage="array"`` bakes the table into the code as a ``const float[]``
(at most :data:`MAX_BAKED_SAMPLES` entries).

``1 - t`` without cancellation (``one_minus_t="cross"``)
--------------------------------------------------------
A second function, ``float spec_lobe_nh(vec3 N, vec3 H)``, takes the unit vectors and
replaces, in the graph, each $1 - x$ of the clamped cosine by

.. math:: 1 - N\cdot H = \frac{\lVert N \times H\rVert^2}{1 + N\cdot H},

with no subtraction of nearly equal numbers. Near the peak $N\cdot H$ is within a few ulps
of 1 and $1 - N\cdot H$ computed from it keeps only the bits below that ulp: in float32
that is an absolute error of $2^{-25}$, harmless, but in mediump (fp16) it is $2^{-12}$,
which at $n = 256$ moves the lobe by 6 %, while the cross product's magnitude keeps its
relative precision (:mod:`specshade.glsl.half` measures both). The angle methods take
$\theta = 2\arcsin\sqrt{(1 - t)/2}$ from it (with ``arccos="polynomial"``). Methods with no
$1 - t$ in their formula (``exact``, ``chebyshev``, ``lut``) get a ``spec_lobe_nh`` that
calls ``spec_lobe(dot(N, H))``.

The angle
---------
GLSL gives ``acos`` no precision requirement, and Mesa's errs by up to $1.6\cdot10^{-4}$
rad (measured on llvmpipe), which moves the Taylor lobe by up to $5\cdot10^{-4}$ at
$n = 64$. By default (``arccos="polynomial"``) each $\arccos$ of the clamped cosine is
replaced in the graph by :func:`specshade.forms.primitives.arccos_cephes`, Cephes'
single-precision polynomial: about 2 ulps on any driver whose ``sqrt`` and arithmetic are
accurate. ``arccos="builtin"`` keeps ``acos``, the numpy path's operation.

Precision qualifiers
--------------------
``precision="mediump"`` or ``"highp"`` qualifies the parameters, the result and the values
(for GLSL ES; desktop GLSL ignores them). Under mediump the graph is also evaluated in fp16
(:func:`specshade.codegen.evaluate.evaluate` with ``dtype=numpy.float16``) over $t$ in
[0, 1] (and ``n`` over its range): a constant beyond fp16's range (65504), or a lobe that
is finite in float32 but not in fp16 (an overflow, or a 0/0 where a constant rounds badly;
a branch that a select discards may overflow, as on the hardware), is refused with
``precision='highp'`` as the way out.

Versions: ``version="330"`` (the default, the GL renderer's), ``"300 es"``, ``"100"``
(no tables: ES 1.00 cannot read them) and ``"450"``, as :mod:`specshade.codegen.emit`.

Examples
--------
>>> lobe = export_lobe("lut", 64, samples=256)
>>> lobe.textures["spec_lobe_table"].shape, lobe.vector_function
((1, 256), None)
"""

from __future__ import annotations

import re
from dataclasses import dataclass, field

import numpy as np

from .._validation import validate_choice
from ..codegen.emit import float32_literal, header_lines, language_for, texture_width, writer
from ..codegen.evaluate import evaluate
from ..codegen.graphs import method_graph
from ..codegen.rewrite import rewrite
from ..codegen.trace import Graph, Node, trace
from ..defaults import EPICENTER
from ..fitting.minimax import error_extrema, is_monotonic
from ..forms.primitives import arccos_cephes
from ..lobes import Prepared, canonical_name, get_method, prepare
from ..lobes.pow2_schlick import RUNTIME_SQUARINGS

__all__ = [
    "ARCCOS_MODES",
    "GLSLLobe",
    "LUT_STORAGES",
    "MAX_BAKED_SAMPLES",
    "ONE_MINUS_T_FORMS",
    "PRECISIONS",
    "UNIFORM_SQUARINGS",
    "cross_form",
    "export_lobe",
    "glsl_arccos",
    "glsl_float",
    "glsl_function",
    "glsl_graph",
]

PRECISIONS = (None, "highp", "mediump")
ONE_MINUS_T_FORMS = ("direct", "cross")
ARCCOS_MODES = ("polynomial", "builtin")
LUT_STORAGES = ("texture", "array")
MAX_BAKED_SAMPLES = 4096
UNIFORM_SQUARINGS = RUNTIME_SQUARINGS
FP16_MAX = 65504.0
_IDENTIFIER = re.compile(r"[A-Za-z_][A-Za-z0-9_]*\Z")


@dataclass(frozen=True)
class GLSLLobe:
    """A lobe method exported as GLSL.

    Attributes
    ----------
    code
        The GLSL text: comments, any table declaration, then the function(s).
    function
        The name of ``float f(float t)`` (or ``float f(float t, float n)`` in uniform mode).
    vector_function
        The name of ``float f(vec3 N, vec3 H)`` where ``one_minus_t="cross"``, else ``None``.
    uniform
        Whether ``n`` is a run-time argument.
    textures
        For a table stored as a texture: sampler name to the ``(H, W)`` float32 array to
        upload as a one-channel float texture (``R32F``), nearest filtering.
    method, n, params
        The canonical method name, the exponent (``None`` in uniform mode) and the baked
        parameters (or, in uniform mode, the options that shape the code).
    graph
        The traced graph the function prints (after the GLSL choices).
    """

    code: str
    function: str
    vector_function: str | None
    uniform: bool
    method: str
    n: float | None
    params: dict = field(default_factory=dict)
    textures: dict = field(default_factory=dict)
    graph: Graph | None = field(default=None, repr=False, compare=False)


def glsl_float(value) -> str:
    """``value`` rounded to float32, as a GLSL float literal that reads back exactly (the one
    literal writer, :func:`specshade.codegen.emit.float32_literal`).

    Parameters
    ----------
    value : float
        A real number (or anything ``float()`` accepts) whose float32 rounding is finite.

    Returns
    -------
    str
        A decimal that reads back as the same float32, with a ``.`` or an exponent so that
        GLSL reads it as a float.

    Raises
    ------
    ValueError
        Where ``value`` is not a number or rounds to an infinite or NaN float32.

    Examples
    --------
    >>> glsl_float(64), glsl_float(0.1), glsl_float(-2.5e-7)
    ('64.0', '0.100000001', '-2.49999999e-07')
    """
    return float32_literal(value)


def _check_choice(value, choices, what: str):
    return validate_choice(value, choices, what)


# ---------------------------------------------------------------------------------------------
# The GLSL choices, as rewrites of the graph.


def _is_one_minus_x(graph: Graph, node: Node) -> bool:
    left, right = node.inputs
    return (
        node.op == "subtract"
        and right is graph.clamped
        and left.op == "constant"
        and float(left.value) == 1.0
    )


def polynomial_arccos(graph: Graph) -> Graph:
    """``graph`` with each $\\arccos$ of the clamped cosine computed by
    :func:`~specshade.forms.primitives.arccos_cephes` (from the graph's own $1 - x$ where it
    has one)."""

    def rule(node, operands, inputs):
        if node.op == "arccos" and node.inputs[0] is graph.clamped:
            x = operands[0]
            return arccos_cephes(x, 1.0 - x)
        return None

    return rewrite(graph, rule)


def cross_form(graph: Graph) -> Graph | None:
    r"""``graph`` with $1 - x$ taken from a new input ``s`` $= \lVert N\times H\rVert^2$ as
    $\min(s/(1 + x), 1)$ (see the module notes); ``None`` where the graph has no $1 - x$.

    The angle's polynomial is applied first where it should use it
    (:func:`polynomial_arccos`)."""
    if not any(node.op == "subtract" and _is_one_minus_x(graph, node) for node in graph.nodes):
        return None
    found = {}

    def rule(node, operands, inputs):
        if node.op == "subtract" and _is_one_minus_x(graph, node):
            if "u" not in found:
                x = operands[1]
                found["u"] = np.fmin(inputs["s"] / (1.0 + x), 1.0)
            return found["u"]
        return None

    return rewrite(graph, rule, extra_inputs=("s",))


def glsl_graph(
    method: str, n=None, *, uniform: bool = False, arccos: str = "polynomial", **options
) -> Graph:
    """The graph that :func:`export_lobe` prints for ``spec_lobe`` (before the cross form)."""
    _check_choice(arccos, ARCCOS_MODES, "arccos")
    graph = method_graph(method, n, uniform=uniform, **options)
    if arccos == "polynomial" and graph.count("arccos"):
        graph = polynomial_arccos(graph)
    return graph


# ---------------------------------------------------------------------------------------------
# mediump


def _check_fp16(graph: Graph, low: float, high: float) -> None:
    """Refuse a graph that mediump (fp16) cannot hold: see the module notes."""
    for node in graph.nodes:
        if node.op == "constant" and abs(float(node.value)) > FP16_MAX:
            raise ValueError(
                f"constant {float(node.value):.6g} overflows mediump (fp16 holds at most "
                f"{FP16_MAX:g}); use precision='highp'"
            )
    t = np.linspace(0.0, 1.0, 257)
    extra = {}
    if graph.runtime:
        exponents = np.unique(np.concatenate([np.geomspace(low, high, 33), [low, high]]))
        t, exponent = (a.ravel() for a in np.meshgrid(t, exponents))
        extra["n"] = exponent
    if any(node.op == "input" and node.value == "s" for node in graph.inputs):
        extra["s"] = np.sin(np.arccos(t)) ** 2
    single = evaluate(graph, t, dtype=np.float32, node=graph.result, **extra)
    half = evaluate(graph, t, dtype=np.float16, node=graph.result, **extra)
    lost = np.isfinite(single) & ~np.isfinite(half)
    if lost.any():
        raise ValueError(
            f"the lobe is finite in float32 but not in mediump (fp16 overflows, or a "
            f"constant rounds to a 0/0) at t = "
            f"{float(np.broadcast_to(t, lost.shape)[lost][0]):.4g}; use precision='highp'"
        )


# ---------------------------------------------------------------------------------------------
# Assembly.


def _table_texture(values: np.ndarray) -> np.ndarray:
    """The flat float32 ``values`` laid out as the shader reads them, zero padded."""
    flat = np.ascontiguousarray(values, dtype=np.float32).reshape(-1)
    width = texture_width(flat.size)
    height = -(-flat.size // width)
    padded = np.zeros(width * height, dtype=np.float32)
    padded[: flat.size] = flat
    return padded.reshape(height, width)


def _measured_lines(method: str, n: float, options: dict) -> list[str]:
    # The lobe exported, measured as it is (a fitted family that cannot hold the relative
    # criterion's bound at this n holds the smallest bound it meets, and is measured so).
    epicenter = options.get("epicenter", EPICENTER)
    takes = get_method(method).options
    prepared = prepare(method, n, **{k: v for k, v in options.items() if k in takes})
    error = error_extrema(prepared, n, epicenter).max_relative_error
    return [
        f"max relative error {100 * error:.3g} % on the epicenter t^n >= {epicenter:g}"
        + ("" if is_monotonic(prepared, n) else "; not monotone")
    ]


def _exporter_choices(precision, one_minus_t, arccos, lut_storage, name, uniform, version):
    _check_choice(precision, PRECISIONS, "precision")
    _check_choice(one_minus_t, ONE_MINUS_T_FORMS, "one_minus_t")
    _check_choice(arccos, ARCCOS_MODES, "arccos")
    _check_choice(lut_storage, LUT_STORAGES, "lut_storage")
    if (
        not isinstance(name, str)
        or not _IDENTIFIER.match(name)
        or name.startswith("gl_")
        or ("__" in name)
    ):
        raise ValueError(f"name = {name!r} must be a GLSL identifier (no gl_ prefix, no __)")
    if not isinstance(uniform, bool):
        raise ValueError(f"uniform = {uniform!r} must be True or False")
    language_for("glsl", version)  # refuses an unknown version with the valid ones


def export_lobe(
    method: str,
    n=None,
    *,
    uniform: bool = False,
    precision: str | None = None,
    one_minus_t: str = "direct",
    arccos: str = "polynomial",
    lut_storage: str = "texture",
    name: str = "spec_lobe",
    version: str = "330",
    **options,
) -> GLSLLobe:
    """Export ``method`` as GLSL; see :func:`glsl_function` for the arguments.

    Parameters
    ----------
    method, n, uniform, precision, one_minus_t, arccos, lut_storage, name, version, **options
        As for :func:`glsl_function`, whose ``**options`` lists the exporter's choices.

    Returns
    -------
    GLSLLobe
        The code, the function names and what must be bound (textures) to run it.
    """
    record = get_method(method)
    method = canonical_name(method)
    _exporter_choices(precision, one_minus_t, arccos, lut_storage, name, uniform, version)
    graph = glsl_graph(method, n, uniform=uniform, arccos=arccos, **options)
    tables = graph.tables()
    if tables and lut_storage == "array":
        size = max(table.value.size for table in tables)
        if size > MAX_BAKED_SAMPLES:
            raise ValueError(
                f"lut_storage='array' holds at most {MAX_BAKED_SAMPLES} samples, not {size}: "
                f"use lut_storage='texture'"
            )
    language = language_for(
        "glsl", version, function_name=name, precision=precision, table_storage=lut_storage
    )
    low, high = record.n_range
    if precision == "mediump":
        _check_fp16(graph, low, high)
    scalar = writer(graph, language)
    header = header_lines(graph, language)
    if not uniform:
        header += [language.comment(line) for line in _measured_lines(method, float(n), options)]
    functions = [scalar.function()]

    vector_name = None
    if one_minus_t == "cross":
        vector_name = f"{name}_nh"
        q = f"{precision} " if precision else ""
        parameters = f"{q}vec3 N, {q}vec3 H" + (f", {q}float n" if uniform else "")
        crossed = cross_form(graph)
        if crossed is None:
            call = f"{name}(dot(N, H){', n' if uniform else ''})"
            functions.append(
                f"// {method} has no 1 - t to protect: the cross product gains nothing.\n"
                f"{q}float {vector_name}({parameters})\n{{\n    return {call};\n}}"
            )
        else:
            if precision == "mediump":
                _check_fp16(crossed, low, high)
            prologue = [
                f"{q}float t = dot(N, H);",
                f"{q}vec3 n_cross_h = cross(N, H);",
                f"{q}float s = dot(n_cross_h, n_cross_h);  // 1 - t = s / (1 + t), no "
                "cancellation",
            ]
            functions.append(
                writer(crossed, language).function(
                    signature=f"{q}float {vector_name}({parameters})", prologue=prologue
                )
            )

    textures = {}
    if tables and lut_storage == "texture":
        textures = {scalar.table_names[table]: _table_texture(table.value) for table in tables}
    parts = ["\n".join(header)] + scalar.tables() + functions
    code = "\n\n".join(parts) + "\n"
    if uniform:
        params = dict(graph.params)
    else:
        params = {key: value for key, value in graph.params.items()}
    return GLSLLobe(
        code=code,
        function=name,
        vector_function=vector_name,
        uniform=uniform,
        method=method,
        n=None if uniform else float(n),
        params=params,
        textures=textures,
        graph=graph,
    )


def glsl_function(
    method: str,
    n=None,
    uniform: bool = False,
    precision: str | None = None,
    **options,
) -> str:
    r"""A self-contained GLSL function ``float spec_lobe(float t)`` for ``method`` and ``n``.

    Parameters
    ----------
    method
        A name from :func:`specshade.method_names` (any spelling it accepts).
    n
        The exponent, baked in; ``None`` with ``uniform=True``.
    uniform
        Print ``float spec_lobe(float t, float n)`` instead, with ``n`` a run-time argument
        (see the module notes: how each constant follows ``n``, and the fits' errors).
    precision
        ``None`` (no qualifiers), ``"highp"`` or ``"mediump"`` (refused where fp16 cannot
        hold the lobe's values).
    **options
        The method's own options (as for :func:`specshade.specular`), and the exporter's:

        ``one_minus_t``
            ``"direct"`` (default) or ``"cross"``: also print
            ``float spec_lobe_nh(vec3 N, vec3 H)``, which takes $1 - N\cdot H$ as
            $\lVert N\times H\rVert^2/(1 + N\cdot H)$ (module notes).
        ``arccos``
            ``"polynomial"`` (default: Cephes' float32 polynomial, a few ulps) or
            ``"builtin"`` (GLSL's ``acos``, of driver-defined precision).
        ``lut_storage``
            ``"texture"`` (default: a ``sampler2D`` named ``spec_lobe_table``) or
            ``"array"`` (the table baked in as a ``const float[]``).
        ``name``
            The function's name (default ``"spec_lobe"``); the sampler and the vector
            variant are named after it.
        ``version``
            The GLSL version the code is written for: ``"330"`` (default), ``"300 es"``,
            ``"100"`` or ``"450"``.

    Returns
    -------
    str
        GLSL: comments (formula, parameters, measured error), any uniform declaration, the
        function(s). No ``#version`` line: paste it into any shader.

    Raises
    ------
    ValueError
        For an unknown method or option, an invalid ``n``, option or exporter choice.

    Examples
    --------
    >>> code = glsl_function("pow2-schlick", 64, squarings=3)
    >>> "float v2 = x / (1.0 + (7.18765688 * (1.0 - x)));" in code
    True
    >>> "float spec_lobe(float t, float n)" in glsl_function("schlick", uniform=True)
    True
    """
    return export_lobe(method, n, uniform=uniform, precision=precision, **options).code


def glsl_arccos(mode: str = "polynomial", name: str = "spec_arccos") -> str:
    """``float name(float t)``: $\\arccos t$ for $t \\in [0, 1]$ (clamped there) exactly as
    the angle methods compute it (``mode`` as their ``arccos`` option), to measure it in a
    driver.

    Parameters
    ----------
    mode : {"polynomial", "builtin"}, default "polynomial"
        Cephes' float32 polynomial, or GLSL's ``acos``.
    name : str, default "spec_arccos"
        The function's name, a GLSL identifier.

    Returns
    -------
    str
        The GLSL function, ending in a newline.

    Raises
    ------
    ValueError
        For an unknown ``mode`` or a ``name`` that is not an identifier.

    Examples
    --------
    >>> "acos(x)" in glsl_arccos("builtin")
    True
    """
    _check_choice(mode, ARCCOS_MODES, "arccos")
    if not isinstance(name, str) or not _IDENTIFIER.match(name):
        raise ValueError(f"name = {name!r} must be a GLSL identifier")
    graph = trace(Prepared(np.arccos, (), {}))
    if mode == "polynomial":
        graph = polynomial_arccos(graph)
    angle = graph.result
    bare = Graph(
        nodes=tuple(node for node in graph.nodes if node in _ancestors(angle)),
        input=graph.input,
        clamped=graph.clamped,
        result=angle,
        output=angle,
    )
    language = language_for("glsl", "330", function_name=name)
    return writer(bare, language).function() + "\n"


def _ancestors(node: Node) -> set:
    seen, stack = set(), [node]
    while stack:
        current = stack.pop()
        if current not in seen:
            seen.add(current)
            stack.extend(current.inputs)
    return seen
