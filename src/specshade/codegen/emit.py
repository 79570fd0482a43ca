r"""Source code of a traced graph in C, GLSL, HLSL, the Metal Shading Language and WGSL.

One emitter walks the graph (:mod:`specshade.codegen.trace`) and asks a small
:class:`Language` object how each operation is written; nothing here knows any lobe method,
so a formula added to the registry prints in every language as it is.

The code
--------
Each value used more than once, and the operands that an operation's text names twice, get
a local variable; the clamped cosine is ``x`` and the formula's value ``y``. Everything else
is written inline, fully parenthesized, so the operations keep the order and association of
the numpy path; constants are float32 numbers printed with nine significant digits, which
read back as the same float32 in every language.

The guards are the graph's own (see :func:`specshade.codegen.trace.trace`), written with
selects that give numpy's answer for every input: ``fmax(t, 0)`` as ``t > 0 ? t : 0`` (NaN
gives 0), ``fmin(v, 1)`` as ``v < 1 ? v : 1``, and the output ``t >= 0 ? clip(y, 0, 1) : 0``.
Before printing, :func:`specshade.codegen.ranges.bounds` proves that every ``pow`` has a
base $\ge 0$ and an exponent $> 0$ (it is then written ``b > 0 ? pow(b, e) : 0``: no
``pow(0, e)``, no negative base) and that every table index is in range; a graph for which
this cannot be shown is refused.

Per language
------------
``c``
    C99, usable from C++: ``static inline float spec_lobe(float t)`` after
    ``#include <math.h>``, inside ``extern "C"`` when compiled as C++. ``maximum`` and
    ``minimum`` are written as the selects that give numpy's signed zeros, so the function
    is bit for bit numpy's wherever the C library's ``acosf``, ``cosf``, ``powf``, ...
    agree with numpy's; compile with ``-ffp-contract=off`` and without ``-ffast-math``.
``glsl``
    ``"100"`` (ES 1.00, WebGL 1), ``"300 es"`` (WebGL 2), ``"330"`` (core) and ``"450"``
    (Vulkan and OpenGL 4.5). Every literal is a float literal (ES 1.00 converts no ints).
    450 declares its values ``precise``, so the compiler neither fuses nor reorders them.
    Tables are ``const float[]`` arrays, which ES 1.00 cannot index at run time: ``lut`` is
    refused for ``"100"``. So is ``rint`` (``roundEven`` is GLSL 1.30 / ES 3.00) and
    ``fma=True`` below 450 (``fma`` is GLSL 4.00).
``hlsl``
    ``"5_0"`` and ``"6_0"`` (the same text, valid for FXC's shader model 5 and DXC's 6):
    ``float spec_lobe(float t)`` with ``precise`` values, ``static const`` tables;
    ``fma=True`` writes ``mad``, which the compiler may fuse (HLSL's ``fma`` is for double).
``metal``
    ``inline float spec_lobe(float t)`` with ``metal::`` functions and ``constant``
    tables; compile with fast math off (``MTLCompileOptions.mathMode = .safe``), which
    may otherwise assume that ``t`` is never NaN.
``wgsl``
    ``fn spec_lobe(t: f32) -> f32`` with ``select`` and module-scope ``const`` tables. WGSL
    lets an implementation assume no NaN, so NaN ``t`` gives 0 only where it does not.
"""

from __future__ import annotations

import math

from .languages import (  # noqa: F401 - the languages are part of this module's interface
    DEFAULT_VERSIONS,
    FUNCTION_NAME,
    LANGUAGE_ALIASES,
    LANGUAGES,
    TEXTURE_WIDTH,
    VERSIONS,
    Language,
    float32_literal,
    language_for,
    texture_width,
)
from .ranges import bounds as value_bounds
from .trace import UNARY_UFUNCS, Graph, Node

__all__ = ["DEFAULT_VERSIONS", "LANGUAGES", "VERSIONS", "emit", "language_for"]

_SYMBOLS = {"add": "+", "subtract": "-", "multiply": "*", "divide": "/"}
# Operations written as a function call (where the language has the function): the unary
# ufuncs but those written with operators, and fma and clip.
_CALLS = tuple(op for op in UNARY_UFUNCS if op not in ("negative", "square", "reciprocal")) + (
    "fma",
    "clip",
)
# Operations whose text names an operand twice: that operand gets a variable.
# The branches of a select get one too, for readability.
_NAMED_OPERANDS = {
    "fmax": (0, 1),
    "fmin": (0, 1),
    "maximum": (0, 1),
    "minimum": (0, 1),
    "power": (0,),
    "square": (0,),
    "clip": (0,),
    "select": (2, 3),
    "gather": (1,),
}


# ---------------------------------------------------------------------------------------------
# The walk.


def _check_bounds(graph: Graph, found: dict) -> None:
    for node in graph.nodes:
        if node.op == "power":
            base, exponent = (found[operand] for operand in node.inputs)
            if base.contains_negative():
                raise ValueError(
                    f"a power's base may be negative or NaN (it lies in {base}): numpy's value "
                    f"there is not what the languages' pow gives; clamp the base first"
                )
            if exponent.low <= 0.0 or exponent.nan:
                raise ValueError(
                    f"a power's exponent may be 0 or below (it lies in {exponent}): pow(0, e) "
                    f"is undefined in the shader languages"
                )
        elif node.op == "gather":
            table, index = node.inputs
            size = table.value.size
            at = found[index]
            if (
                at.nan
                or at.low < 0.0
                or at.high > size - 1
                or (not math.isfinite(at.low) or not math.isfinite(at.high))
            ):
                raise ValueError(
                    f"a table index may fall outside the {size} entries (it lies in {at})"
                )


class _Writer:
    def __init__(self, graph: Graph, language: Language):
        self.graph = graph
        self.language = language
        self.bounds = value_bounds(graph)
        _check_bounds(graph, self.bounds)
        language.check(graph)
        self.names: dict = {node: node.value for node in graph.inputs}
        self.table_names: dict = {}
        base = language.table_name
        for number, table in enumerate(graph.tables()):
            self.table_names[table] = base if number == 0 else f"{base}_{number + 1}"
        self._plan()

    def _plan(self) -> None:
        graph = self.graph
        uses = graph.uses()
        named = set()
        for node in graph.nodes:
            if node.op in ("input", "constant", "table"):
                continue
            if uses[node] > 1:
                named.add(node)
            positions = _NAMED_OPERANDS.get(node.op, ())
            if node is graph.output and node.op == "select":
                positions = ()  # the output guard reads well inline
            for position in positions:
                operand = node.inputs[position]
                if operand.op not in ("input", "constant", "table"):
                    named.add(operand)
        specials = [(graph.clamped, "x"), (graph.result, "y")]
        for node in graph.nodes:  # the run-time exponent, clamped to the method's range
            if (
                node.op == "fmin"
                and node.inputs[0].op == "fmax"
                and (
                    node.inputs[0].inputs[0].op == "input"
                    and node.inputs[0].inputs[0].value == "n"
                )
            ):
                specials.append((node, "exponent"))
        for special, name in specials:
            if special.op not in ("input", "constant") and special not in self.names:
                named.add(special)
                self.names[special] = name
        named.discard(graph.output)
        number = 0
        self.order = []
        for node in graph.nodes:
            if node in named:
                if node not in self.names:
                    number += 1
                    self.names[node] = f"v{number}"
                self.order.append(node)

    # -- expressions ---------------------------------------------------------------------------

    def operand(self, node: Node, bare: bool = False) -> str:
        """``node`` as an operand: a name, a literal (parenthesized when negative) or an
        inline expression in parentheses; ``bare``: as a function's argument, which needs
        no parentheses."""
        if node in self.names:
            return self.names[node]
        if node.op == "table":
            return self.table_names[node]
        if node.op == "constant":
            text = self.language.literal(node.value)
            return f"({text})" if text.startswith("-") and not bare else text
        text, compound = self.expression(node)
        return f"({text})" if compound and not bare else text

    def _may_be_nan(self, node: Node) -> bool:
        return self.bounds[node].nan

    def expression(self, node: Node) -> tuple[str, bool]:
        """The text of ``node``'s operation and whether it needs parentheses as an operand."""
        language = self.language
        op = node.op
        if op == "constant":
            return language.literal(node.value), False
        if op in _CALLS:
            bare = [self.operand(operand, bare=True) for operand in node.inputs]
            if op == "fma":
                return language.call("fma", *bare), False
            if op == "clip" and not language.exact_extrema:
                return language.call("clip", *bare), False
            if op in language.functions and op not in ("maximum", "minimum", "clip"):
                return language.call(op, *bare), False
        args = [self.operand(operand) for operand in node.inputs]
        if op in _SYMBOLS:
            return f"{args[0]} {_SYMBOLS[op]} {args[1]}", True
        if op == "negative":
            return f"-{args[0]}", True
        if op == "square":
            return f"{args[0]} * {args[0]}", True
        if op == "reciprocal":
            return f"{language.literal(1.0)} / {args[0]}", True
        if op in ("fmax", "fmin"):
            # numpy: the larger (smaller) one, the second on a tie, the other one beside NaN.
            a, b = args
            sign = ">" if op == "fmax" else "<"
            condition = f"{a} {sign} {b}"
            if self._may_be_nan(node.inputs[1]):
                condition = f"{condition} || {b} != {b}"
            return language.select(condition, a, b), True
        if op in ("maximum", "minimum"):
            a, b = args
            nan = self._may_be_nan(node.inputs[0]) or self._may_be_nan(node.inputs[1])
            if language.exact_extrema or nan:
                # numpy: the larger (smaller) one, the second on a tie, NaN beside NaN.
                sign = ">" if op == "maximum" else "<"
                condition = f"{a} {sign} {b}"
                if self._may_be_nan(node.inputs[0]):
                    condition = f"{condition} || {a} != {a}"
                return language.select(condition, a, b), True
            return language.call(op, *(self.operand(v, bare=True) for v in node.inputs)), False
        if op == "power":
            base, exponent = args
            zero = language.literal(0.0)
            power = language.call("power", base, self.operand(node.inputs[1], bare=True))
            return language.select(f"{base} > {zero}", power, zero), True
        if op == "select":
            a, b, if_true, if_false = args
            return language.select(f"{a} {node.value} {b}", if_true, if_false), True
        if op == "gather":
            table, index = node.inputs
            position = language.to_int(self.operand(index, bare=True))
            return language.read(self.table_names[table], position, table.value.size), False
        if op == "clip":
            y, low, high = args
            if language.exact_extrema:
                # numpy.clip: min(high, max(low, y)), keeping NaN and -0.0
                inner = language.select(f"{y} > {high}", high, y)
                return language.select(f"{y} < {low}", low, f"({inner})"), True
        raise ValueError(f"no {language.name} text for operation {op!r}")

    def statement(self, node: Node) -> str:
        text, _ = self.expression(node)
        return self.language.declare(self.names[node], text)

    # -- the whole -----------------------------------------------------------------------------

    def tables(self) -> list[str]:
        written = []
        for table, name in self.table_names.items():
            values = [self.language.literal(v) for v in table.value]
            written.append(self.language.table(name, values))
        return written

    def function(self, signature: str | None = None, prologue=()) -> str:
        """The function; ``signature`` and ``prologue`` (statements that declare the
        inputs) replace the plain ``float f(float t[, float n])``."""
        language = self.language
        if signature is None:
            signature = language.signature([node.value for node in self.graph.inputs])
        lines = [signature, "{"]
        lines += ["    " + line for line in prologue]
        for node in self.order:
            lines.append("    " + self.statement(node))
        output = self.graph.output
        result = (
            self.names[output]
            if output in self.order or output.op == "input"
            else (self.expression(output)[0])
        )
        lines.append(f"    return {result};")
        lines.append("}")
        return "\n".join(lines)


def _format_value(value) -> str:
    if isinstance(value, float):
        return f"{value:.9g}"
    if isinstance(value, (list, tuple)):
        if len(value) > 8:
            return f"({len(value)} values)"
        return "[" + ", ".join(_format_value(v) for v in value) + "]"
    return str(value)


def header_lines(graph: Graph, language: Language) -> list[str]:
    """The comment above the function: what it is, its parameters, how it treats ``t``."""
    lines = []
    n = "" if graph.n is None else f", n = {graph.n:g}"
    if graph.runtime:
        n = ", run-time n"
    title = f"specshade {graph.method or 'lobe'}{n}"
    lines.append(f"{title}: {graph.formula}" if graph.formula else title)
    params = {k: v for k, v in graph.params.items() if k != "coefficients"}
    if params:
        lines.append(", ".join(f"{k} = {_format_value(v)}" for k, v in params.items()))
    lines.append("float32 operations in the order of specshade.specular(..., backend='numpy').")
    lines.append("t = N.H: negative or NaN gives 0, above 1 counts as 1; the result is in [0, 1].")
    if graph.runtime:
        lines.append("n is clamped to the method's range (NaN to its lower end).")
        lines += list(graph.notes)
    if graph.count("fma"):
        lines.append("fma=True: each a * b + c whose product has no other use is fused.")
    lines += language.notes()
    return [language.comment(line) for line in lines]


def emit(graph: Graph, language: Language) -> str:
    """The source of ``spec_lobe`` for ``graph`` in ``language`` (see the module notes).

    Raises
    ------
    ValueError
        Where the language or version cannot express the graph, or the guards cannot be
        shown to hold.
    """
    writer = _Writer(graph, language)
    return language.wrap(header_lines(graph, language), writer.tables(), writer.function())


def writer(graph: Graph, language: Language) -> _Writer:
    """The checked writer of ``graph`` in ``language``: ``.tables()`` gives the table
    declarations and ``.function(signature, prologue)`` the function, for callers that
    assemble their own file (:mod:`specshade.glsl.export`)."""
    return _Writer(graph, language)
