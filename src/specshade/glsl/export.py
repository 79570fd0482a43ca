r"""GLSL source for every lobe method: the numpy formula, line for line, with its constants.

Each method's formula (:mod:`specshade.lobes`) is printed as a GLSL function in the same
operations and the same order, so that a shader computes what :func:`specshade.specular`
computes in float32, and the errors the report measures hold for the shader too.

The function
------------
``float spec_lobe(float t)`` takes $t = N\cdot H$ (or $R\cdot V$) and treats it as
:func:`specshade.specular` does::

    bool lit = t >= 0.0;                  // false for NaN as well
    float x = lit ? min(t, 1.0) : 0.0;    // the formula only ever sees [0, 1]
    ...
    return lit ? clamp(y, 0.0, 1.0) : 0.0;

so a negative or NaN $t$ gives 0 and $t > 1$ counts as 1; no ``pow`` of 0 (``exact`` selects
0 there), of a negative base, or of exponent 0 is ever evaluated, and no NaN can come out.

Constants
---------
Constants are rounded to float32 first and printed with 9 significant digits (``%.9g``),
which reads back as that very float32: the shader's constants are bit for bit those of the
numpy path on float32 input.

Run-time exponent (``uniform=True``)
------------------------------------
``float spec_lobe(float t, float n)`` computes the per-``n`` constants in the shader, from
the functions of :mod:`specshade.glsl.fits` (a cubic in $1/n$ for fitted parameters, with
its measured error in a comment; Chebyshev series in $1/n$ for ``chebyshev``; exact
polynomials in $n$ for ``taylor``; the closed forms elsewhere). ``n`` is clamped to the
method's range, [1, 1024] ([1, 256] for ``lut``), so no input can make ``pow(0, 0)``.
The number of squarings of ``pow2-schlick`` and ``pow2-linear`` is fixed by their
``squarings`` option (default :data:`UNIFORM_SQUARINGS`): it is the loop structure of the
shader, and a branch on ``n`` would diverge between pixels of different materials. 3 is the
largest $j$ that the default policy picks for $n \le 256$ (every larger $n$ meets the 1/255
target with it); its cost is a larger error at small $n$ (2.0 % at $n = 1$, where $j = 0$
would be exact), stated in the function's comment.

The lookup table
----------------
``lut`` reads a float32 texture, ``uniform sampler2D spec_lobe_table``, one channel
(``R32F``), with ``texelFetch``: entry ``k`` of the table lies at texel
``(k % W, k / W)`` with ``W`` the width printed in the code (at most 4096). For a fixed
``n`` the texture holds the row of that ``n`` (``samples`` entries); with ``uniform=True``
it holds the whole $256 \times$ ``samples`` table, row ``e - 1`` for exponent ``e``, and the
shader interpolates between the rows of $\lfloor n \rfloor$ and $\lfloor n \rfloor + 1$.
Bind it with nearest filtering and no mipmaps; :attr:`GLSLLobe.textures` holds the arrays to
upload. Interpolation between samples is done in the shader, not by the texture unit,
whose filtering weights have only 8 fractional bits on many GPUs. ``lut_storage="array"``
bakes a fixed-``n`` row into the code as a ``const float[]`` instead (up to 4096 samples;
GLSL 1.20 / ES 3.00).

``1 - t`` without cancellation (``one_minus_t="cross"``)
--------------------------------------------------------
Methods written around $1 - t$ (``schlick``, ``scaled-schlick``, ``pow2-schlick``,
``pow2-linear``, ``lyon``) and those that need the angle (``taylor``, ``kuijk-blake``,
``power-angle``) get a second function, ``float spec_lobe_nh(vec3 N, vec3 H)``, that takes
the unit vectors and computes

.. math:: 1 - N\cdot H = \frac{\lVert N \times H\rVert^2}{1 + N\cdot H},

with no subtraction of nearly equal numbers. Near the peak $N\cdot H$ is within a few ulps
of 1 and $1 - N\cdot H$ computed from it keeps only the bits below that ulp: in float32
that is an absolute error of $2^{-25}$, harmless, but in mediump (fp16) it is $2^{-12}$,
which at $n = 256$ moves the lobe by 6 %, and vectors that are of unit length only to
mediump's precision shift $N\cdot H$ by several times that, while the cross product's
magnitude keeps its relative precision (:mod:`specshade.glsl.half` measures both: the pow2
methods come back to within about 1 % of their float64 error). The angle
methods take $\theta = 2\arcsin\sqrt{(1 - t)/2}$ from it. ``exact``, ``chebyshev`` and
``lut`` use $t$ itself (there is no $1 - t$ to protect), and their ``spec_lobe_nh``
just calls ``spec_lobe(dot(N, H))``.

The angle
---------
GLSL gives ``acos`` no precision requirement, and Mesa's is a short polynomial whose error
reaches $1.6\cdot10^{-4}$ rad (measured on llvmpipe), which moves the Taylor lobe by up to
$5\cdot10^{-4}$ at $n = 64$ ($8\cdot10^{-4}$ at $n = 256$; Kuijk-Blake and power-angle
$1.4\cdot10^{-4}$), against $5\cdot10^{-7}$ with the polynomial. By default
(``arccos="polynomial"``) the angle methods therefore compute $\arccos$ with Cephes'
single-precision ``asinf`` polynomial: for $x > 1/2$, $\theta = 2 \arcsin\sqrt{(1 - x)/2}$
(exact $1 - x$, no cancellation), else $\pi/2 - \arcsin x$: about 2 ulps on llvmpipe, and
on any driver whose ``sqrt`` and arithmetic are accurate, for one square root and six
multiply-adds.
``arccos="builtin"`` prints ``acos(x)``.

Precision qualifiers
--------------------
``precision="mediump"`` or ``"highp"`` qualifies the function's parameters, result and
locals (for GLSL ES; desktop GLSL ignores them). Constants beyond fp16's range (65504)
are refused under mediump. Desktop drivers, llvmpipe included, evaluate mediump in fp32;
:mod:`specshade.glsl.half` measures what a true fp16 evaluation does.

Compatibility: GLSL 1.30 / GLSL ES 3.00 and later (``texelFetch`` and integer arithmetic
for ``lut``; the other methods need only GLSL 1.10 / ES 1.00 constructs).
"""

from __future__ import annotations

import inspect
import math
import re
from dataclasses import dataclass, field

import numpy as np

from ..codegen.emit import float32_literal
from ..lobes import canonical_name, get_method, prepare
from ..lobes.chebyshev import chebyshev_formula
from ..lobes.exact import exact_formula
from ..lobes.kuijk_blake1989 import kuijk_blake_formula
from ..lobes.lut import N_HIGH as LUT_N_HIGH, lookup_table, lut_linear_formula, lut_nearest_formula
from ..lobes._families import pow2_poly_form, pow2_rational_form, spherical_gaussian_form
from ..lobes._forms import pow2_linear_form, pow2_schlick_form, schlick_quotient
from ..lobes.power_angle import power_angle_formula
from ..lobes.taylor import taylor_formula
from . import fits

__all__ = [
    "ARCCOS_MODES",
    "GLSLLobe",
    "LUT_STORAGES",
    "ONE_MINUS_T_FORMS",
    "PRECISIONS",
    "TABLE_WIDTH",
    "UNIFORM_SQUARINGS",
    "export_lobe",
    "glsl_arccos",
    "glsl_float",
    "glsl_function",
]

PRECISIONS = (None, "highp", "mediump")
ONE_MINUS_T_FORMS = ("direct", "cross")
ARCCOS_MODES = ("polynomial", "builtin")
LUT_STORAGES = ("texture", "array")
TABLE_WIDTH = 4096
MAX_BAKED_SAMPLES = 4096
UNIFORM_SQUARINGS = 3
FP16_MAX = 65504.0
HALF_PI_FLOAT32 = float(np.float32(math.pi / 2))

# Cephes' asinf: asin(x) = x + x z P(z), z = x^2, |x| <= 1/2 (S. L. Moshier, Cephes Math
# Library, asinf.c), highest degree first.
ASIN_COEFFICIENTS = (4.2163199048e-2, 2.4181311049e-2, 4.5470025998e-2, 7.4953002686e-2,
                     1.6666752422e-1)

_ANGLE_FORMULAS = (taylor_formula, kuijk_blake_formula, power_angle_formula)
_ONE_MINUS_T_FORMULAS = (schlick_quotient, pow2_schlick_form, pow2_linear_form,
                         pow2_poly_form, pow2_rational_form)
# Methods whose constants are fitted per n with no run-time-n form here.
FIXED_N_ONLY = ("pow2-poly", "pow2-rational", "spherical-gaussian")
_IDENTIFIER = re.compile(r"[A-Za-z_][A-Za-z0-9_]*\Z")


@dataclass(frozen=True)
class GLSLLobe:
    """A lobe method exported as GLSL.

    Attributes
    ----------
    code
        The GLSL text: comments, then the function(s).
    function
        The name of ``float f(float t)`` (or ``float f(float t, float n)`` in uniform mode).
    vector_function
        The name of ``float f(vec3 N, vec3 H)`` where ``one_minus_t="cross"``, else ``None``.
    uniform
        Whether ``n`` is a run-time argument.
    textures
        For ``lut`` stored as a texture: sampler name to the ``(H, W)`` float32 array to
        upload as a one-channel float texture (``R32F``), nearest filtering.
    method, n, params
        The canonical method name, the exponent (``None`` in uniform mode) and the baked
        parameters (or, in uniform mode, how they are computed).
    """

    code: str
    function: str
    vector_function: str | None
    uniform: bool
    method: str
    n: float | None
    params: dict = field(default_factory=dict)
    textures: dict = field(default_factory=dict)


def glsl_float(value) -> str:
    """``value`` rounded to float32, as a GLSL float literal that reads back exactly (the one
    literal writer of :func:`specshade.codegen.emit.float32_literal`).

    Examples
    --------
    >>> glsl_float(64), glsl_float(0.1), glsl_float(-2.5e-7)
    ('64.0', '0.100000001', '-2.49999999e-07')
    """
    return float32_literal(value)


class _Writer:
    """Collects the statements of one function body, with the chosen precision qualifier."""

    def __init__(self, precision: str | None, check_fp16: bool):
        self.qualifier = f"{precision} " if precision else ""
        self.check_fp16 = check_fp16
        self.lines: list[str] = []

    def constant(self, value) -> str:
        if self.check_fp16 and abs(float(value)) > FP16_MAX:
            raise ValueError(
                f"constant {float(value):.6g} overflows mediump (fp16 holds at most "
                f"{FP16_MAX:g}); use precision='highp'"
            )
        text = glsl_float(value)
        return f"({text})" if text.startswith("-") else text

    def declare(self, name: str, expression: str, kind: str = "float", comment: str = ""):
        tail = f"  // {comment}" if comment else ""
        qualifier = self.qualifier if kind != "bool" and kind != "int" else ""
        self.lines.append(f"{qualifier}{kind} {name} = {expression};{tail}")

    def assign(self, name: str, expression: str, comment: str = ""):
        tail = f"  // {comment}" if comment else ""
        self.lines.append(f"{name} = {expression};{tail}")

    def raw(self, line: str):
        self.lines.append(line)

    def horner(self, variable: str, coefficients_high_first) -> str:
        """The same Horner order as :func:`specshade.lobes._forms.horner`."""
        expression = self.constant(coefficients_high_first[0])
        for c in coefficients_high_first[1:]:
            expression = f"{expression} * {variable} + {self.constant(c)}"
            expression = f"({expression})"
        return expression

    def squarings(self, name: str, count: int):
        for _ in range(int(count)):
            self.assign(name, f"{name} * {name}")


# ---------------------------------------------------------------------------------------------
# The angle, and the inputs of a body: x (the clamped cosine), one_minus_x (an expression).


def _write_angle(w: _Writer, name: str, one_minus_x: str, mode: str):
    """Declare ``name`` = arccos(x) for x in [0, 1]."""
    if mode == "builtin":
        w.declare(name, "acos(x)")
        return
    far = "x > 0.5"
    w.declare(f"{name}_z", f"{far} ? 0.5 * {one_minus_x} : x * x",
              comment="Cephes asinf: 2 asin(sqrt((1 - x)/2)) above 1/2, no cancellation")
    w.declare(f"{name}_s", f"{far} ? sqrt({name}_z) : x")
    polynomial = w.horner(f"{name}_z", ASIN_COEFFICIENTS)
    w.declare(f"{name}_a", f"{polynomial} * {name}_z * {name}_s + {name}_s")
    w.declare(name, f"{far} ? 2.0 * {name}_a : {w.constant(HALF_PI_FLOAT32)} - {name}_a")


def glsl_arccos(mode: str = "polynomial", name: str = "spec_arccos") -> str:
    """``float name(float x)``: $\\arccos x$ for $x \\in [0, 1]$ exactly as the angle methods
    print it (``mode`` as their ``arccos`` option), to measure it in a driver.

    Examples
    --------
    >>> "acos(x)" in glsl_arccos("builtin")
    True
    """
    _check_choice(mode, ARCCOS_MODES, "arccos")
    w = _Writer(None, check_fp16=False)
    _write_angle(w, "theta", "(1.0 - x)", mode)
    body = "\n".join(f"    {line}" for line in w.lines)
    return f"float {name}(float x)\n{{\n{body}\n    return theta;\n}}\n"


def formula_arguments(prepared) -> dict:
    """The prepared constants by the formula's parameter names (``t`` left out)."""
    names = list(inspect.signature(prepared.formula).parameters)[1:]
    return dict(zip(names, prepared.args, strict=True))


def _write_flush(w: _Writer, name: str, value: str, floor, clamp_negative: bool):
    """``name`` = ``value``, flushed to 0 under ``floor`` as numpy's ``where_less`` does
    (no floor: the formula's clamp at 0, where it has one)."""
    if floor is not None:
        w.declare(name, f"{value} < {w.constant(floor)} ? 0.0 : {value}",
                  comment="flushed to 0 where the squarings would leave the normal range")
    elif clamp_negative:
        w.declare(name, f"max({value}, 0.0)")
    else:
        w.declare(name, value)


def _check_denominator(w: _Writer, c: float):
    """Refuse, under mediump, a Schlick constant ``c = a - 1`` that fp16 rounds to -1: the
    denominator ``1 + c (1 - x)`` would be 0 at ``x = 0`` and the lobe 0/0 there. (float32,
    highp, holds every accepted ``a``: see ``PARAMETER_MIN`` in :mod:`specshade.lobes._forms`.)
    """
    if w.check_fp16 and float(np.float16(c)) <= -1.0:
        raise ValueError(
            f"parameter {c + 1.0:.6g} is too small for mediump: fp16 rounds {c:.9g} to -1, so "
            "1 + c (1 - t) would vanish at t = 0; use precision='highp'"
        )


def _write_fixed_body(w: _Writer, prepared, one_minus_x: str, arccos: str, lut_access):
    """Statements computing ``y`` from ``x`` for one fixed ``n`` (numpy's formula, in order)."""
    formula = prepared.formula
    a = formula_arguments(prepared)
    if formula is exact_formula:
        w.declare("y", f"x > 0.0 ? pow(x, {w.constant(a['n'])}) : 0.0", comment="no pow(0, n)")
    elif formula is schlick_quotient:
        _check_denominator(w, a["c"])
        w.declare("y", f"x / (1.0 + {w.constant(a['c'])} * {one_minus_x})")
    elif formula is pow2_schlick_form:
        _check_denominator(w, a["c"])
        w.declare("q", f"x / (1.0 + {w.constant(a['c'])} * {one_minus_x})")
        _write_flush(w, "y", "q", a.get("floor"), clamp_negative=False)
        w.squarings("y", a["squarings"])
    elif formula is pow2_linear_form:
        w.declare("base", f"1.0 - {w.constant(a['slope'])} * {one_minus_x}")
        _write_flush(w, "y", "base", a.get("floor"), clamp_negative=True)
        w.squarings("y", a["squarings"])
    elif formula is taylor_formula:
        _write_angle(w, "theta", one_minus_x, arccos)
        w.declare("theta2", "theta * theta")
        coefficients = a["coefficients_high_first"]
        w.declare("y", f"clamp({w.horner('theta2', coefficients)}, 0.0, 1.0)")
    elif formula is chebyshev_formula:
        w.declare("s", f"{w.constant(a['scale'])} * x + {w.constant(a['offset'])}",
                  comment="[t_c, 1] mapped onto [-1, 1]")
        w.declare("p", w.horner("s", a["coefficients_high_first"]))
        w.declare("y", f"clamp(x < {w.constant(a['t_c'])} ? 0.0 : p, 0.0, 1.0)")
    elif formula is power_angle_formula:
        _write_angle(w, "theta", one_minus_x, arccos)
        w.declare("angle", f"min({w.constant(a['scale'])} * theta, "
                  f"{w.constant(HALF_PI_FLOAT32)})")
        w.declare("cosine", "cos(angle)")
        _write_flush(w, "y", "cosine", a.get("floor"), clamp_negative=True)
        w.squarings("y", a["squarings"])
    elif formula is kuijk_blake_formula:
        _write_angle(w, "alpha", one_minus_x, arccos)
        w.declare("near_piece", f"1.0 - {w.constant(a['inner'])} * (alpha * alpha)")
        w.declare("gap", f"{w.constant(a['b'])} - min(alpha, {w.constant(a['b'])})")
        w.declare("far_piece", f"{w.constant(a['outer'])} * (gap * gap)")
        w.declare("y", f"max(alpha < {w.constant(a['a'])} ? near_piece : far_piece, 0.0)")
    elif formula in (lut_linear_formula, lut_nearest_formula):
        _write_lut_lookup(w, formula is lut_linear_formula, a["last"], "0", lut_access, "y")
    elif formula in (pow2_poly_form, pow2_rational_form):
        w.declare("s", one_minus_x)
        if formula is pow2_poly_form:
            base = w.horner("s", a["coefficients"])
        else:
            base = f"{w.horner('s', a['numerator'])} / {w.horner('s', a['denominator'])}"
        w.declare("base", f"s < {w.constant(a['cut'])} ? {base} : 0.0",
                  comment="0 from the base's first zero or turn on")
        _write_flush(w, "y", "base", a["floor"], clamp_negative=False)
        w.squarings("y", a["squarings"])
    elif formula is spherical_gaussian_form:
        w.declare("y", f"exp2({w.constant(a['rate'])} * (x - 1.0))")
    else:  # a new formula in the registry needs its GLSL here
        raise NotImplementedError(f"no GLSL for formula {formula.__name__}")


def _write_lut_lookup(w: _Writer, linear: bool, last: float, offset: str, access, out: str,
                      suffix: str = ""):
    """``out`` = the row at ``offset`` (an int expression) read at ``x``, as numpy does."""
    last_but_one = w.constant(last - 1.0)
    last = w.constant(last)
    start = "" if offset == "0" else f"{offset} + "
    if linear:
        w.declare(f"position{suffix}", f"x * {last}")
        w.declare(f"cell{suffix}", f"min(floor(position{suffix}), {last_but_one})")
        w.declare(f"fraction{suffix}", f"position{suffix} - cell{suffix}")
        w.declare(f"index{suffix}", f"{start}int(cell{suffix})", kind="int")
        w.declare(f"y0{suffix}", access(f"index{suffix}"))
        w.declare(f"y1{suffix}", access(f"index{suffix} + 1"))
        w.declare(out, f"y0{suffix} + fraction{suffix} * (y1{suffix} - y0{suffix})")
    else:
        w.declare(f"index{suffix}", f"{start}int(floor(x * {last} + 0.5))", kind="int")
        w.declare(out, access(f"index{suffix}"))


def _texture_access(sampler: str, width: int):
    def access(index: str) -> str:
        return f"texelFetch({sampler}, ivec2(({index}) % {width}, ({index}) / {width}), 0).r"

    return access


def _array_access(array: str):
    return lambda index: f"{array}[{index}]"


def _table_texture(values: np.ndarray) -> tuple[np.ndarray, int]:
    """The flat float32 ``values`` laid out ``TABLE_WIDTH`` to a row, zero padded."""
    flat = np.ascontiguousarray(values, dtype=np.float32).reshape(-1)
    width = min(TABLE_WIDTH, flat.size)
    height = -(-flat.size // width)
    padded = np.zeros(width * height, dtype=np.float32)
    padded[: flat.size] = flat
    return padded.reshape(height, width), width


# ---------------------------------------------------------------------------------------------
# Run-time n.


def _write_parameter(w: _Writer, fit: fits.ParameterFit, name: str):
    w.declare("inverse_n", "1.0 / n")
    w.declare(name, f"n * {w.horner('inverse_n', fit.coefficients)}",
              comment="n times a cubic in 1/n, fitted to the minimax tables")


def _write_uniform_body(w: _Writer, record, options, one_minus_x: str, arccos: str, access):
    """Statements computing ``y`` from ``x`` and the run-time ``n``; returns comment lines."""
    name = record.name
    notes: list[str] = []
    if name == "exact":
        w.declare("y", "x > 0.0 ? pow(x, n) : 0.0", comment="no pow(0, n)")
    elif name == "schlick":
        w.declare("y", f"x / (1.0 + (n - 1.0) * {one_minus_x})")
    elif name == "scaled-schlick":
        fit = fits.parameter_fit(name, None)
        _write_parameter(w, fit, "a")
        w.declare("y", f"x / (1.0 + (a - 1.0) * {one_minus_x})")
        notes += _fit_notes(fit, "a")
    elif name in ("pow2-schlick", "pow2-linear"):
        squarings = options["squarings"]
        fit = fits.parameter_fit(name, squarings)
        _write_parameter(w, fit, "k")
        floor = formula_arguments(prepare(name, 64.0, squarings=squarings)).get("floor")
        if name == "pow2-schlick":
            w.declare("q", f"x / (1.0 + (k - 1.0) * {one_minus_x})")
            _write_flush(w, "y", "q", floor, clamp_negative=False)
        else:
            w.declare("base", f"1.0 - k * {one_minus_x}")
            _write_flush(w, "y", "base", floor, clamp_negative=True)
        w.squarings("y", squarings)
        notes += [f"j = {squarings} squarings for every n (option squarings)."]
        notes += _fit_notes(fit, "k")
    elif name == "lyon":
        k = options["k"]
        floor = formula_arguments(prepare(name, 64.0, k=k)).get("floor")
        w.declare("base", f"1.0 - n * {w.constant(2.0 ** -k)} * {one_minus_x}")
        _write_flush(w, "y", "base", floor, clamp_negative=True)
        w.squarings("y", k)
    elif name == "power-angle":
        _write_angle(w, "theta", one_minus_x, arccos)
        k = options.get("k")
        if k is None:
            w.declare("k", "1.0", comment="the power of two at or above sqrt(n)")
            w.raw("for (int i = 0; i < 5; ++i) { if (k * k < n) { k = 2.0 * k; } }")
        else:
            w.declare("k", w.constant(k))
        w.declare("angle", f"min(sqrt(n / k) * theta, {w.constant(HALF_PI_FLOAT32)})")
        w.declare("cosine", "cos(angle)")
        has_floor = "floor" in formula_arguments(prepare(name, 64.0))
        if has_floor and k is None:
            # 2^(-126 / k), as squaring_floor(j) for k = 2^j.
            w.declare("y", "cosine < exp2(-126.0 / k) ? 0.0 : cosine",
                      comment="flushed to 0 where the squarings would leave the normal range")
        else:
            floor = formula_arguments(prepare(name, 64.0, k=k)).get("floor") if k else None
            _write_flush(w, "y", "cosine", floor, clamp_negative=True)
        if k is None:
            # One squaring per power of two below k; float arithmetic, since GLSL ES 1.00 has
            # no integer shifts.
            w.declare("below_k", "1.0", comment="2^i")
            w.raw("for (int i = 0; i < 5; ++i) { if (below_k < k) { y = y * y; } "
                  "below_k = 2.0 * below_k; }")
        else:
            w.squarings("y", int(k).bit_length() - 1)
    elif name == "kuijk-blake":
        _write_angle(w, "alpha", one_minus_x, arccos)
        first = "(n + 5.6) / (n * (0.09 * n + 5.2))"
        second = "(n + 65.0) / (5.0 * n + 31.7)"
        if options["constants"] == "printed":
            first, second = second, first
        w.declare("a", first)
        w.declare("b", second)
        w.declare("near_piece", "1.0 - (1.0 / (a * b)) * (alpha * alpha)")
        w.declare("gap", "b - min(alpha, b)")
        w.declare("far_piece", "(b > a ? 1.0 / (b * (b - a)) : 0.0) * (gap * gap)")
        w.declare("y", "max(alpha < a ? near_piece : far_piece, 0.0)")
    elif name == "taylor":
        polynomials = fits.taylor_polynomials(options["terms"])
        _write_angle(w, "theta", one_minus_x, arccos)
        w.declare("theta2", "theta * theta")
        names = []
        for m, polynomial in enumerate(polynomials):
            w.declare(f"g{m}", w.horner("n", [float(c) for c in reversed(polynomial)]))
            names.append(f"g{m}")
        expression = names[-1]
        for g in reversed(names[:-1]):
            expression = f"({expression} * theta2 + {g})"
        w.declare("y", f"clamp({expression}, 0.0, 1.0)")
        notes.append("g_m(n): Miller's recurrence as exact polynomials in n.")
    elif name == "chebyshev":
        fit = fits.chebyshev_coefficient_fit(options["degree"], options["cutoff"])
        s_low, s_high = fit.domain
        w.declare("t_c", f"exp2({w.constant(math.log2(options['cutoff']))} / n)",
                  comment="cutoff^(1/n)")
        w.declare("scale", "2.0 / (1.0 - t_c)")
        w.declare("offset", "-(1.0 + t_c) / (1.0 - t_c)")
        w.declare("sigma", f"{w.constant(2.0 / (s_high - s_low))} * (1.0 / n) + "
                  f"{w.constant(-2.0 * s_low / (s_high - s_low) - 1.0)}")
        for k, row in enumerate(fit.series):
            _write_clenshaw(w, f"c{k}", "sigma", row)
        w.declare("s", "scale * x + offset")
        w.declare("p", _horner_names("s", [f"c{k}" for k in reversed(range(len(fit.series)))]))
        w.declare("y", "clamp(x < t_c ? 0.0 : p, 0.0, 1.0)")
        notes.append(
            f"Coefficients: Chebyshev series of degree {fit.fit_degree} in 1/n; the lobe moves "
            f"by at most {fit.max_lobe_deviation:.2g} from the fixed-n one over n in [1, 1024]."
        )
    elif name == "lut":
        samples = options["samples"]
        last = float(samples - 1)
        w.declare("lower", f"min(floor(n), {w.constant(LUT_N_HIGH - 1)})",
                  comment="rows of floor(n) and floor(n) + 1")
        w.declare("weight", "n - lower")
        linear = options["interpolation"] == "linear"
        w.declare("row", f"(int(lower) - 1) * {samples}", kind="int")
        _write_lut_lookup(w, linear, last, "row", access, "y_low", "_low")
        _write_lut_lookup(w, linear, last, f"row + {samples}", access, "y_high", "_high")
        w.declare("y", "(1.0 - weight) * y_low + weight * y_high")
    else:
        raise NotImplementedError(f"no run-time-n GLSL for method {name!r}")
    return notes


def _horner_names(variable: str, names_high_first) -> str:
    expression = names_high_first[0]
    for name in names_high_first[1:]:
        expression = f"({expression} * {variable} + {name})"
    return expression


def _write_clenshaw(w: _Writer, name: str, variable: str, coefficients_low_first):
    r"""``name`` = $\sum_k c_k T_k(\sigma)$ by Clenshaw's recurrence."""
    c = [float(v) for v in coefficients_low_first]
    w.declare(f"{name}_b1", "0.0")
    w.declare(f"{name}_b2", "0.0")
    for ck in reversed(c[1:]):
        w.raw(f"{{ {w.qualifier}float b = 2.0 * {variable} * {name}_b1 - {name}_b2 + "
              f"{w.constant(ck)}; {name}_b2 = {name}_b1; {name}_b1 = b; }}")
    w.declare(name, f"{variable} * {name}_b1 - {name}_b2 + {w.constant(c[0])}")


def _fit_notes(fit: fits.ParameterFit, symbol: str) -> list[str]:
    return [
        f"{symbol}(n): cubic in 1/n fitted to the minimax tables (n = 1..256, epicenter 0.6):",
        f"  max relative error of {symbol}: {fit.max_parameter_error:.2g} on n = 1..256, "
        f"{fit.max_extrapolated_parameter_error:.2g} on n in (256, 1024];",
        f"  lobe's max relative error on the epicenter over n in [1, 1024]: "
        f"{100 * fit.max_lobe_error:.3f} % (at most {fit.max_lobe_error_increase:.2g} above "
        f"the minimax value at each n).",
    ]


# ---------------------------------------------------------------------------------------------
# Assembly.


def _check_choice(value, choices, what: str):
    if value not in choices:
        shown = ", ".join("None" if c is None else repr(c) for c in choices)
        raise ValueError(f"{what} = {value!r} must be one of {shown}")
    return value


def _uses_one_minus_t(formula) -> bool:
    return formula in _ONE_MINUS_T_FORMULAS or formula in _ANGLE_FORMULAS


def _uniform_options(record, options: dict) -> dict:
    """The options of a run-time-``n`` export, validated; fixed-``n``-only ones refused."""
    refused = {"scaled-schlick": ("a",), "pow2-schlick": ("k",), "pow2-linear": ("k",)}
    for option in refused.get(record.name, ()):
        if options.get(option) is not None:
            raise ValueError(
                f"option {option} of {record.name!r} depends on n: it cannot be fixed when n is "
                f"a run-time argument"
            )
    if record.name in ("scaled-schlick", "pow2-schlick", "pow2-linear"):
        epicenter = options.get("epicenter", 0.6)
        if epicenter != 0.6:
            raise ValueError(
                f"a run-time n uses the shipped tables, fitted for epicenter 0.6, not {epicenter!r}"
            )
    full = {**record.options, **options}
    if record.name in ("pow2-schlick", "pow2-linear"):
        if full["squarings"] is None:
            full["squarings"] = UNIFORM_SQUARINGS
        if not 0 <= int(full["squarings"]) <= 5:  # the shipped tables hold j = 0..5
            raise ValueError(
                f"option squarings = {full['squarings']!r} must be in [0, 5] for a run-time n"
            )
        full["squarings"] = int(full["squarings"])
        # The checks of the method itself, at one exponent.
        prepare(record.name, 64.0, squarings=full["squarings"])
        return full
    probe = dict(options)
    prepared = prepare(record.name, 64.0, **probe)  # validates names and values
    if record.name == "power-angle" and options.get("k") is not None:
        full["k"] = prepared.params["k"]
    if record.name == "lut":
        full["samples"] = prepared.params["samples"]
    if record.name in ("taylor", "lyon"):
        full.update({k: prepared.params[k] for k in ("terms", "k") if k in prepared.params})
    if record.name == "chebyshev":
        full["degree"] = prepared.params["degree"]
        full["cutoff"] = prepared.params["cutoff"]
    return full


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
    **options,
) -> GLSLLobe:
    """Export ``method`` as GLSL; see :func:`glsl_function` for the arguments.

    Returns
    -------
    GLSLLobe
        The code, the function names and what must be bound (textures) to run it.
    """
    record = get_method(method)
    method = canonical_name(method)
    _check_choice(precision, PRECISIONS, "precision")
    _check_choice(one_minus_t, ONE_MINUS_T_FORMS, "one_minus_t")
    _check_choice(arccos, ARCCOS_MODES, "arccos")
    _check_choice(lut_storage, LUT_STORAGES, "lut_storage")
    if not isinstance(name, str) or not _IDENTIFIER.match(name) or name.startswith("gl_") or (
        "__" in name
    ):
        raise ValueError(f"name = {name!r} must be a GLSL identifier (no gl_ prefix, no __)")
    if not isinstance(uniform, bool):
        raise ValueError(f"uniform = {uniform!r} must be True or False")
    w = _Writer(precision, check_fp16=precision == "mediump")
    textures: dict = {}
    sampler = f"{name}_table"
    header = [f"// specshade {method}: {record.formula}"]
    low, high = record.n_range

    if uniform:
        if n is not None:
            raise ValueError("n is the shader's run-time argument when uniform=True: pass n=None")
        if method in FIXED_N_ONLY:
            raise ValueError(f"method {method!r} has no run-time-n form: its constants are "
                             "fitted for each n; export it for a fixed n")
        if method == "lut" and lut_storage == "array":
            raise ValueError("lut_storage='array' bakes one row: it needs a fixed n")
        full = _uniform_options(record, options)
        access = None
        if method == "lut":
            texture, width = _table_texture(lookup_table(full["samples"]))
            textures[sampler] = texture
            access = _texture_access(sampler, width)
        if method == "taylor" and w.check_fp16:
            largest = fits.taylor_polynomial_bound(full["terms"], high)
            w.constant(largest)  # raises where the coefficients overflow fp16
        prepared_probe = prepare(method, 64.0, **options) if method not in (
            "pow2-schlick", "pow2-linear") else prepare(method, 64.0, squarings=full["squarings"])
        formula = prepared_probe.formula
        parameters = _shown_options(record, full)
        header.append(
            f"// n is a run-time argument, clamped to [{low:g}, {high:g}]"
            + (f"; options {parameters}" if parameters else "") + "."
        )
    else:
        if n is None:
            raise ValueError("n is required unless uniform=True")
        prepared = prepare(method, n, **options)
        formula = prepared.formula
        value = float(n)
        if formula in (lut_linear_formula, lut_nearest_formula):
            row = prepared.args[0]
            if lut_storage == "array":
                if row.size > MAX_BAKED_SAMPLES:
                    raise ValueError(
                        f"lut_storage='array' holds at most {MAX_BAKED_SAMPLES} samples, "
                        f"not {row.size}: use lut_storage='texture'"
                    )
                access = _array_access(f"{name.upper()}_TABLE")
            else:
                texture, width = _table_texture(row)
                textures[sampler] = texture
                access = _texture_access(sampler, width)
        else:
            access = None
        from ..fitting import fit as measure

        measured = measure(method, value, **options)
        shown = {k: v for k, v in prepared.params.items() if k != "coefficients"}
        header.append(f"// n = {value:g}" + (f"; {_format_params(shown)}" if shown else ""))
        header.append(
            f"// max relative error {100 * measured.max_relative_error:.3g} % on the epicenter "
            f"t^n >= {measured.epicenter:g}" + ("" if measured.monotonic else "; not monotone")
        )

    header.append("// t = N.H: negative or NaN gives 0 (no highlight), above 1 counts as 1.")
    function_notes: list[str] = []

    def body(one_minus_x: str):
        if uniform:
            return _write_uniform_body(w, record, full, one_minus_x, arccos, access)
        _write_fixed_body(w, prepared, one_minus_x, arccos, access)
        return []

    q = w.qualifier
    signature_args = f"{q}float t" + (f", {q}float n" if uniform else "")
    w.lines = []
    w.declare("lit", "t >= 0.0", kind="bool", comment="false for NaN too")
    w.declare("x", "lit ? min(t, 1.0) : 0.0", comment="the formula only sees [0, 1]")
    if uniform:
        w.assign("n", f"n >= {w.constant(low)} ? min(n, {w.constant(high)}) : {w.constant(low)}",
                 comment="NaN n too")
    function_notes = body("(1.0 - x)")
    scalar_lines = list(w.lines)
    functions = [_function(f"{q}float {name}({signature_args})", scalar_lines, q)]

    vector_name = None
    if one_minus_t == "cross":
        vector_name = f"{name}_nh"
        vector_args = f"{q}vec3 N, {q}vec3 H" + (f", {q}float n" if uniform else "")
        if _uses_one_minus_t(formula):
            w.lines = []
            w.declare("t", "dot(N, H)")
            w.declare("lit", "t >= 0.0", kind="bool", comment="false for NaN too")
            w.declare("x", "lit ? min(t, 1.0) : 0.0")
            w.declare("n_cross_h", "cross(N, H)", kind="vec3")
            w.declare("u", "min(dot(n_cross_h, n_cross_h) / (1.0 + x), 1.0)",
                      comment="1 - t = |N x H|^2 / (1 + t): no cancellation near the peak")
            if uniform:
                w.assign("n", f"n >= {w.constant(low)} ? min(n, {w.constant(high)}) : "
                         f"{w.constant(low)}")
            body("u")
            functions.append(_function(f"{q}float {vector_name}({vector_args})", w.lines, q))
        else:
            call = f"{name}(dot(N, H){', n' if uniform else ''})"
            functions.append(
                f"// {method} has no 1 - t to protect: the cross product gains nothing.\n"
                f"{q}float {vector_name}({vector_args})\n{{\n    return {call};\n}}\n"
            )

    prelude = []
    if textures:
        (texture,) = textures.values()
        prelude.append(
            f"// Bind an R32F texture of {texture.shape[1]} x {texture.shape[0]} texels (nearest "
            f"filtering): entry k at (k % {texture.shape[1]}, k / {texture.shape[1]})."
        )
        prelude.append(f"uniform {'highp ' if precision else ''}sampler2D {sampler};")
    if not uniform and formula in (lut_linear_formula, lut_nearest_formula) and (
        lut_storage == "array"
    ):
        row = prepared.args[0]
        values = ", ".join(glsl_float(v) for v in row)
        declaration = f"const {q}float {name.upper()}_TABLE[{row.size}]"
        prelude.append(f"{declaration} = float[{row.size}]({values});")
    notes = [f"// {line}" for line in function_notes]
    code = "\n".join(header + notes + prelude) + "\n" + "\n".join(functions).rstrip() + "\n"
    params = (
        _shown_options(record, full) if uniform else dict(prepared.params)
    )
    return GLSLLobe(
        code=code,
        function=name,
        vector_function=vector_name,
        uniform=uniform,
        method=method,
        n=None if uniform else float(n),
        params=params,
        textures=textures,
    )


def _shown_options(record, full: dict) -> dict:
    """The options that shape a run-time-``n`` export (not the fixed-``n`` policy's)."""
    policy = ("k", "a", "target_error", "max_squarings")
    fitted = record.name in ("scaled-schlick", "pow2-schlick", "pow2-linear")
    return {
        key: value
        for key, value in full.items()
        if key in record.options and value is not None and not (fitted and key in policy)
    }


def _function(signature: str, lines, qualifier: str) -> str:
    body = "\n".join(f"    {line}" for line in lines)
    return f"{signature}\n{{\n{body}\n    return lit ? clamp(y, 0.0, 1.0) : 0.0;\n}}\n"


def _format_params(params: dict) -> str:
    parts = []
    for key, value in params.items():
        if isinstance(value, float):
            parts.append(f"{key} = {value:.9g}")
        elif isinstance(value, (list, tuple)):
            parts.append(f"{key} = [{', '.join(f'{v:.6g}' for v in value)}]")
        else:
            parts.append(f"{key} = {value}")
    return ", ".join(parts)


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
        ``None`` (no qualifiers), ``"highp"`` or ``"mediump"`` (refused where a constant
        exceeds fp16's range).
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
            ``"array"`` (a fixed-``n`` row baked in as a ``const float[]``).
        ``name``
            The function's name (default ``"spec_lobe"``); the sampler and the vector
            variant are named after it.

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
    >>> print(code.splitlines()[8])
        float q = x / (1.0 + 7.18765688 * (1.0 - x));
    >>> "float spec_lobe(float t, float n)" in glsl_function("schlick", uniform=True)
    True
    """
    return export_lobe(method, n, uniform=uniform, precision=precision, **options).code
