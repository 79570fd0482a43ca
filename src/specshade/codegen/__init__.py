"""One lobe formula, source code in every shader language.

The formula that :func:`specshade.specular` runs is traced once into an expression graph
(:mod:`specshade.codegen.trace`; :mod:`specshade.codegen.rewrite` makes new graphs from
old), its guards are proven on that graph (:mod:`specshade.codegen.ranges`), and the graph
is printed (:mod:`specshade.codegen.emit`) in C, GLSL, HLSL, the Metal Shading Language or
WGSL (:mod:`specshade.codegen.languages`). :mod:`specshade.codegen.evaluate`
runs the graph again in numpy: the reference that the emitted code is held to.

Examples
--------
>>> print(shader_source("schlick", 8, language="wgsl").splitlines()[-4])
    let x: f32 = select(1.0, v1, v1 < 1.0);
"""

from __future__ import annotations

from .emit import DEFAULT_VERSIONS, LANGUAGES, VERSIONS, emit, language_for
from .graphs import method_graph, trace_method, trace_runtime
from .rewrite import fuse_multiply_add, rewrite
from .trace import Graph, TraceError, trace

__all__ = [
    "DEFAULT_VERSIONS",
    "LANGUAGES",
    "VERSIONS",
    "Graph",
    "TraceError",
    "fuse_multiply_add",
    "method_graph",
    "rewrite",
    "shader_source",
    "trace",
    "trace_method",
    "trace_runtime",
]


def shader_source(
    method: str,
    n=None,
    *,
    language: str,
    version=None,
    uniform: bool = False,
    fma: bool = False,
    **options,
) -> str:
    """The lobe of ``method`` at exponent ``n`` as a function ``spec_lobe`` in ``language``.

    Parameters
    ----------
    method
        A name from :func:`specshade.method_names` (any spelling it accepts).
    n
        The exponent, written into the code (within the method's range); ``None`` with
        ``uniform=True``.
    language
        One of :data:`LANGUAGES`: ``"c"``, ``"glsl"``, ``"hlsl"``, ``"metal"``, ``"wgsl"``.
    version
        One of ``VERSIONS[language]``; ``None`` gives ``DEFAULT_VERSIONS[language]``
        (GLSL: ``"330"``, HLSL: ``"6_0"``, C: ``"c99"``; Metal and WGSL have none).
    uniform
        Take the exponent at run time: ``spec_lobe(t, n)`` computes the per-``n``
        constants as the method record's run-time form says (fitted parameters as
        functions of ``n``, with their measured error in the comment), with ``n`` clamped
        to the method's range.
    fma
        Fuse each ``a * b + c`` whose product has no other use into one ``fma``
        (``mad`` in HLSL), rounded once: faster where the hardware fuses, but no longer
        numpy's last bits. Off by default.
    **options
        The method's own options, as for :func:`specshade.specular`.

    Returns
    -------
    str
        Comments (method, parameters, how ``t`` is treated, how to compile), any constant
        table, and the function; no ``#version`` line and no ``main``. The function takes
        ``t = N.H`` and returns what ``specular(t, n, method, backend="numpy")`` returns in
        float32: the same operations in the same order (see :mod:`specshade.codegen.emit`
        for how far each language keeps to it).

    Raises
    ------
    ValueError
        For an unknown language, version, method or option, an invalid ``n``, and where the
        version cannot express the method (a table in GLSL ES 1.00, ``fma`` below GLSL 4.50).

    Examples
    --------
    >>> code = shader_source("pow2-schlick", 64, language="c", squarings=3)
    >>> "static inline float spec_lobe(float t)" in code
    True
    >>> shader_source("schlick", 8, language="cuda")
    Traceback (most recent call last):
    ...
    ValueError: unknown language 'cuda'; valid languages are: c, glsl, hlsl, metal, wgsl ...
    """
    target = language_for(language, version)
    if not isinstance(fma, bool):
        raise ValueError(f"fma = {fma!r} must be True or False")
    graph = method_graph(method, n, uniform=uniform, **options)
    if fma:
        graph = fuse_multiply_add(graph)
    return emit(graph, target)
