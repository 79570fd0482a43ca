r"""How each shader language writes the pieces of a lobe function.

One :class:`Language` per target (C, GLSL, HLSL, the Metal Shading Language, WGSL): literals,
function names, selects, declarations, tables, signatures, and what a version cannot write.
:mod:`specshade.codegen.emit` walks the graph and asks the language; see its notes for what
each language's code promises.
"""

from __future__ import annotations

import numpy as np

from .trace import Graph

__all__ = [
    "DEFAULT_VERSIONS",
    "LANGUAGES",
    "LANGUAGE_ALIASES",
    "VERSIONS",
    "Language",
    "float32_literal",
    "language_for",
    "texture_width",
]

LANGUAGES = ("c", "glsl", "hlsl", "metal", "wgsl")
# Other names people use for the same languages.
LANGUAGE_ALIASES = {"msl": "metal", "c99": "c", "c++": "c", "cpp": "c"}
VERSIONS = {
    "c": ("c99",),
    "glsl": ("100", "300 es", "330", "450"),
    "hlsl": ("5_0", "6_0"),
    "metal": (None,),
    "wgsl": (None,),
}
DEFAULT_VERSIONS = {"c": "c99", "glsl": "330", "hlsl": "6_0", "metal": None, "wgsl": None}
FUNCTION_NAME = "spec_lobe"
VALUES_PER_LINE = 6
# Texels to a row of a table stored as a texture (GLSL's table_storage="texture").
TEXTURE_WIDTH = 4096


def texture_width(size: int) -> int:
    """The width of the texture that holds a table of ``size`` entries."""
    return min(TEXTURE_WIDTH, int(size))


def float32_literal(value) -> str:
    """``value`` rounded to float32, as ``%.9g`` with a point or an exponent: a literal that
    reads back as the same float32 in every language here (each adds its own suffix).

    Examples
    --------
    >>> float32_literal(64), float32_literal(0.1), float32_literal(-2.5e-7)
    ('64.0', '0.100000001', '-2.49999999e-07')
    """
    with np.errstate(over="ignore", invalid="ignore"):
        single = np.float32(value)
    if not np.isfinite(single):
        raise ValueError(
            f"constant {float(value)!r} is not a finite float32: it cannot be written"
        )
    text = f"{float(single):.9g}"
    if not any(c in text for c in ".e"):
        text += ".0"
    return text


class Language:
    """How one target language writes each piece (subclasses override what differs)."""

    name = ""
    suffix = ""
    functions = {
        "arccos": "acos",
        "cos": "cos",
        "sin": "sin",
        "arctan": "atan",
        "sqrt": "sqrt",
        "exp": "exp",
        "exp2": "exp2",
        "log": "log",
        "log2": "log2",
        "power": "pow",
        "floor": "floor",
        "rint": "roundEven",
        "fma": "fma",
        "maximum": "max",
        "minimum": "min",
        "clip": "clamp",
    }
    # Whether maximum and minimum are written as numpy's selects rather than max()/min()
    exact_extrema = False
    float_type = "float"

    def __init__(self, version, function_name: str = FUNCTION_NAME):
        self.version = version
        self.function_name = function_name

    @property
    def table_name(self) -> str:
        return f"{self.function_name}_table"

    # -- pieces ------------------------------------------------------------------------------

    def literal(self, value) -> str:
        return float32_literal(value) + self.suffix

    def function(self, op: str) -> str:
        return self.functions[op]

    def call(self, op: str, *arguments: str) -> str:
        return f"{self.function(op)}({', '.join(arguments)})"

    def select(self, condition: str, if_true: str, if_false: str) -> str:
        return f"{condition} ? {if_true} : {if_false}"

    def to_int(self, expression: str) -> str:
        return f"int({expression})"

    def declare(self, name: str, expression: str) -> str:
        return f"float {name} = {expression};"

    def table(self, name: str, values: list[str]) -> str:
        raise NotImplementedError

    def comment(self, line: str) -> str:
        return f"// {line}".rstrip()

    def parameter(self, name: str) -> str:
        return f"float {name}"

    def signature(self, parameters=("t",)) -> str:
        arguments = ", ".join(self.parameter(name) for name in parameters)
        return f"float {self.function_name}({arguments})"

    def read(self, table: str, index: str, size: int) -> str:
        """Entry ``index`` (an int expression) of the table named ``table``."""
        return f"{table}[{index}]"

    def notes(self) -> list[str]:
        return []

    def check(self, graph: Graph) -> None:
        """Refuse what this language or version cannot write."""

    def wrap(self, header: list[str], tables: list[str], function: str) -> str:
        parts = ["\n".join(header)]
        if tables:
            parts.append("\n".join(tables))
        parts.append(function)
        return "\n\n".join(parts) + "\n"


def _values_block(values: list[str], indent: str = "    ") -> str:
    lines = [
        indent + ", ".join(values[i : i + VALUES_PER_LINE])
        for i in range(0, len(values), VALUES_PER_LINE)
    ]
    return ",\n".join(lines)


def _c_cast(expression: str) -> str:
    return f"(int){expression}" if expression.isidentifier() else f"(int)({expression})"


class C(Language):
    name = "c"
    suffix = "f"
    functions = {
        "arccos": "acosf",
        "cos": "cosf",
        "sin": "sinf",
        "arctan": "atanf",
        "sqrt": "sqrtf",
        "exp": "expf",
        "exp2": "exp2f",
        "log": "logf",
        "log2": "log2f",
        "power": "powf",
        "floor": "floorf",
        "rint": "rintf",
        "fma": "fmaf",
    }
    exact_extrema = True

    def declare(self, name, expression):
        return f"const float {name} = {expression};"

    def to_int(self, expression):
        return _c_cast(expression)

    def table(self, name, values):
        return f"static const float {name}[{len(values)}] = {{\n{_values_block(values)}\n}};"

    def signature(self, parameters=("t",)):
        return "static inline " + super().signature(parameters)

    def notes(self):
        return [
            "C99 and C++: compile with -ffp-contract=off and without -ffast-math, so that",
            "a * b + c is not fused and NaN is not assumed away.",
        ]

    def wrap(self, header, tables, function):
        body = "\n\n".join(tables + [function])
        return (
            "\n".join(header) + '\n#include <math.h>\n\n#ifdef __cplusplus\nextern "C" {\n'
            f"#endif\n\n{body}\n\n#ifdef __cplusplus\n}}\n#endif\n"
        )


class GLSL(Language):
    """GLSL; ``precision`` (``None``, ``"highp"``, ``"mediump"``) qualifies the parameters,
    the result and the values, and ``table_storage`` is ``"array"`` (``const float[]``) or
    ``"texture"`` (an R32F ``sampler2D`` read with ``texelFetch``, :data:`TEXTURE_WIDTH`
    entries to a row: entry ``k`` at texel ``(k % W, k / W)``)."""

    name = "glsl"

    def __init__(
        self,
        version,
        function_name: str = FUNCTION_NAME,
        precision=None,
        table_storage: str = "array",
    ):
        super().__init__(version, function_name)
        self.precision = precision
        self.table_storage = table_storage

    @property
    def precise(self) -> bool:
        return self.version == "450"

    @property
    def qualifier(self) -> str:
        return f"{self.precision} " if self.precision else ""

    def parameter(self, name):
        return f"{self.qualifier}float {name}"

    def signature(self, parameters=("t",)):
        return self.qualifier + super().signature(parameters)

    def declare(self, name, expression):
        qualifier = "precise " if self.precise else ""
        return f"{qualifier}{self.qualifier}float {name} = {expression};"

    def table(self, name, values):
        size = len(values)
        if self.table_storage == "texture":
            width = texture_width(size)
            height = -(-size // width)
            sampler = "highp sampler2D" if self.precision else "sampler2D"
            return (
                f"// Bind an R32F texture of {width} x {height} texels (nearest filtering, no "
                f"mipmaps):\n// entry k at (k % {width}, k / {width}).\n"
                f"uniform {sampler} {name};"
            )
        return f"const float {name}[{size}] = float[{size}](\n{_values_block(values)}\n);"

    def read(self, table, index, size):
        if self.table_storage == "texture":
            width = texture_width(size)
            return f"texelFetch({table}, ivec2({index} % {width}, {index} / {width}), 0).r"
        return super().read(table, index, size)

    def check(self, graph):
        version = self.version
        if self.table_storage == "texture" and graph.tables() and version in ("100",):
            raise ValueError(
                "texelFetch needs GLSL ES 3.00 or GLSL 1.30: a table cannot be read from a "
                "texture in version '100'"
            )
        if version == "100" and graph.tables() and self.table_storage == "array":
            raise ValueError(
                "GLSL ES 1.00 (version '100') cannot index a constant array with a value "
                "computed at run time, so this method's table cannot be written for it; use "
                "version '300 es' (WebGL 2) or later"
            )
        if version == "100" and graph.count("rint"):
            raise ValueError("rint (roundEven) needs GLSL ES 3.00 or GLSL 1.30: not version '100'")
        if version != "450" and graph.count("fma"):
            raise ValueError(
                f"fma=True needs fma(), GLSL 4.00 or later: use version '450', not {version!r}"
            )

    def notes(self):
        if self.version == "100":
            return ["GLSL ES 1.00 (WebGL 1); declare 'precision highp float;' for float32."]
        if self.version == "300 es":
            return ["GLSL ES 3.00 (WebGL 2); declare 'precision highp float;' for float32."]
        if self.version == "330":
            return ["GLSL 3.30 core."]
        return ["GLSL 4.50; 'precise': the values are neither fused nor reordered."]


class HLSL(Language):
    name = "hlsl"
    suffix = "f"
    functions = dict(Language.functions, rint="round", fma="mad")

    def declare(self, name, expression):
        return f"precise float {name} = {expression};"

    def to_int(self, expression):
        return _c_cast(expression)

    def table(self, name, values):
        return f"static const float {name}[{len(values)}] = {{\n{_values_block(values)}\n}};"

    def notes(self):
        model = self.version.replace("_", ".")
        lines = [
            f"HLSL, shader model {model} (the same text serves 5.0 and 6.x); 'precise':",
            "the values are neither fused nor reordered.",
        ]
        return lines


class Metal(Language):
    name = "metal"
    suffix = "f"
    functions = {
        op: f"metal::{name}" for op, name in dict(Language.functions, rint="rint").items()
    }

    def declare(self, name, expression):
        return f"const float {name} = {expression};"

    def table(self, name, values):
        return f"constant float {name}[{len(values)}] = {{\n{_values_block(values)}\n}};"

    def signature(self, parameters=("t",)):
        return "inline " + super().signature(parameters)

    def notes(self):
        return [
            "Metal Shading Language: compile with fast math off (mathMode = .safe), which",
            "may otherwise fuse operations and assume that t is never NaN.",
        ]


class WGSL(Language):
    name = "wgsl"
    functions = dict(Language.functions, rint="round")

    def select(self, condition, if_true, if_false):
        return f"select({if_false}, {if_true}, {condition})"

    def to_int(self, expression):
        return f"i32({expression})"

    def declare(self, name, expression):
        return f"let {name}: f32 = {expression};"

    def table(self, name, values):
        # A module-scope private variable, never written: naga copies a `const` array into a
        # function-local one at every dynamic index, which Mesa's lavapipe took 292 s to
        # compile for a 1024-entry table (24 s for this form).
        size = len(values)
        kind = f"array<f32, {size}>"
        return f"var<private> {name}: {kind} = {kind}(\n{_values_block(values)}\n);"

    def parameter(self, name):
        return f"{name}: f32"

    def signature(self, parameters=("t",)):
        arguments = ", ".join(self.parameter(name) for name in parameters)
        return f"fn {self.function_name}({arguments}) -> f32"

    def notes(self):
        return ["WGSL lets an implementation assume no NaN: where it does, NaN t need not give 0."]


_LANGUAGE_CLASSES = {"c": C, "glsl": GLSL, "hlsl": HLSL, "metal": Metal, "wgsl": WGSL}


def language_for(language: str, version=None, **settings) -> Language:
    """The :class:`Language` for a name of :data:`LANGUAGES` (or an alias of
    :data:`LANGUAGE_ALIASES`; case is ignored) and one of its versions; ``settings`` go to
    the language (``function_name``; for GLSL ``precision`` and ``table_storage``)."""
    if isinstance(language, str):
        language = language.strip().lower()
        language = LANGUAGE_ALIASES.get(language, language)
    if not isinstance(language, str) or language not in LANGUAGES:
        raise ValueError(
            f"unknown language {language!r}; valid languages are: {', '.join(LANGUAGES)} "
            f"(aliases: {', '.join(f'{a} = {b}' for a, b in LANGUAGE_ALIASES.items())})"
        )
    valid = VERSIONS[language]
    if version is None:
        version = DEFAULT_VERSIONS[language]
    if version not in valid:
        if valid == (None,):
            raise ValueError(
                f"language {language!r} has no versions: pass version=None, not {version!r}"
            )
        shown = ", ".join(repr(v) for v in valid)
        raise ValueError(
            f"version {version!r} is not one of language {language!r}'s; valid versions are: "
            f"{shown}"
        )
    return _LANGUAGE_CLASSES[language](version, **settings)
