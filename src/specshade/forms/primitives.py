"""Formula pieces that several methods share (each a plain function, see :mod:`specshade._ops`)."""

from __future__ import annotations

import math
import numbers
from collections.abc import Callable
from typing import Any

import numpy as np

from .._ops import gather, jitable, literal, where_less
from .._validation import real_as_float, short_repr
from .base import Prepared, RuntimeForm


@jitable
def square_repeatedly(y, squarings):
    """$y^{2^j}$ by ``j`` squarings (``j`` multiplications), for ``j`` up to 10 (the options
    allow no more).

    Written as a chain of tests rather than a loop: with ``j`` a compile-time constant (as the
    compiled kernels make it) the tests fold away and the squarings vectorize; LLVM does not
    reliably unroll numba's range loop.
    """
    if squarings >= 1:
        y = y * y
    if squarings >= 2:
        y = y * y
    if squarings >= 3:
        y = y * y
    if squarings >= 4:
        y = y * y
    if squarings >= 5:
        y = y * y
    if squarings >= 6:
        y = y * y
    if squarings >= 7:
        y = y * y
    if squarings >= 8:
        y = y * y
    if squarings >= 9:
        y = y * y
    if squarings >= 10:
        y = y * y
    return y


@jitable
def schlick_quotient(t, c):
    r"""$t / (1 + c (1 - t))$ with $c = a - 1$: Schlick's $t / (a - a t + t)$.

    Written around $1 - t$ rather than as $t / (a + (1 - a) t)$: near the peak the latter
    subtracts two numbers close to $a$ and loses $\log_2 a$ bits (about 8 of float32's 24
    at $a = 300$); $1 - t$ is exact for $t \ge 1/2$ (Sterbenz), so this form keeps every
    bit, for one more addition. One multiplication, two additions, one division.
    """
    one = literal(1.0, t)
    return t / (one + c * (one - t))


def squaring_floor(squarings: int) -> float:
    r"""$2^{-126/2^j}$: below it, $j$ squarings would leave float32's normal range.

    Bases under this floor are flushed to 0 before squaring. The lobe then loses values under
    $2^{-126} \approx 1.2 \cdot 10^{-38}$, nothing visible, and the squarings never reach
    subnormal numbers, which cost a CPU about a hundred times a normal multiplication (GPUs
    flush them anyway). Lobes far from their peak, most of an image, have such bases.
    """
    return 2.0 ** (-126.0 / 2.0**squarings)


@jitable
def pow2_schlick_form(t, c, squarings, floor):
    r"""$(t / (1 + c (1 - t)))^{2^j}$, $c = k - 1$: the quotient, flushed to 0 under
    ``floor`` (see :func:`squaring_floor`), then ``j`` squarings."""
    q = schlick_quotient(t, c)
    return square_repeatedly(where_less(q, floor, literal(0.0, t), q), squarings)


@jitable
def pow2_linear_form(t, slope, squarings, floor):
    r"""$\max(0, 1 - s (1 - t))^{2^j}$ (around $1 - t$, exact near the peak, as above); the
    clamp at 0 is the flush under ``floor`` (see :func:`squaring_floor`)."""
    one = literal(1.0, t)
    base = one - slope * (one - t)
    return square_repeatedly(where_less(base, floor, literal(0.0, t), base), squarings)


@jitable
def horner(x, coefficients):
    """Polynomial in ``x`` with ``coefficients`` from the highest degree down (Horner)."""
    y = coefficients[0]
    for c in coefficients[1:]:
        y = y * x + c
    return y


# Cephes' asinf: asin(x) = x + x z P(z), z = x^2, |x| <= 1/2 (S. L. Moshier, Cephes Math
# Library, asinf.c), highest degree first.
ASIN_COEFFICIENTS = (
    4.2163199048e-2,
    2.4181311049e-2,
    4.5470025998e-2,
    7.4953002686e-2,
    1.6666752422e-1,
)
HALF_PI_FLOAT32 = float(np.float32(math.pi / 2))


def arccos_cephes(x, one_minus_x):
    r"""$\arccos x$ for $x \in [0, 1]$ with Cephes' single-precision ``asinf`` polynomial:
    $2 \arcsin\sqrt{(1 - x)/2}$ above 1/2 (from ``one_minus_x``, which a caller may compute
    without cancellation), $\pi/2 - \arcsin x$ below; about 2 ulps wherever ``sqrt`` and
    the arithmetic are accurate, for one square root and six multiply-adds.

    Shader languages give ``acos`` no precision requirement (Mesa's errs by up to
    $1.6 \cdot 10^{-4}$ rad), so the shader exports compute the angle with this.
    """
    z = where_less(0.5, x, 0.5 * one_minus_x, x * x)
    s = where_less(0.5, x, np.sqrt(z), x)
    a = horner(z, ASIN_COEFFICIENTS) * z * s + s
    return where_less(0.5, x, 2.0 * a, HALF_PI_FLOAT32 - a)


@jitable
def clip_unit(y):
    """Clamp to [0, 1] (two comparisons)."""
    return np.minimum(np.maximum(y, literal(0.0, y)), literal(1.0, y))


def check_integer_option(name: str, value, low: int, high: int) -> int:
    """Validate an integer option such as a number of squarings; a float of integral value
    counts as that integer, a boolean does not."""
    if isinstance(value, (int, np.integer)) and not isinstance(value, (bool, np.bool_)):
        value = int(value)
    elif (
        isinstance(value, (float, np.floating))
        and math.isfinite(value)
        and (float(value).is_integer())
    ):
        value = int(value)
    else:
        raise ValueError(
            f"option {name} = {short_repr(value)} must be an integer in [{low}, {high}]"
        )
    if not low <= value <= high:
        raise ValueError(f"option {name} = {short_repr(value)} is outside [{low}, {high}]")
    return value


def check_real_option(name: str, value, low: float, high: float, low_open: bool = False) -> float:
    """Validate a real option in ``[low, high]`` (``(low, high]`` with ``low_open``).

    Booleans, strings and other non-numbers are refused, and so are NaN and infinities; an
    integer too large for a float is out of range, not an ``OverflowError``.
    """
    interval = f"{'(' if low_open else '['}{low:g}, {high:g}]"
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, numbers.Real):
        raise ValueError(
            f"option {name} = {short_repr(value)} must be a real number in {interval}"
        )
    result = real_as_float(value)
    inside = (low < result if low_open else low <= result) and result <= high
    if not inside:  # NaN is never inside
        raise ValueError(f"option {name} = {short_repr(value)} must be finite and in {interval}")
    return result


def check_positive_float(name: str, value, low: float = 0.0, high: float = float("inf")) -> float:
    """Validate a real option strictly above ``low`` and at most ``high`` (finite)."""
    result = check_real_option(name, value, low, high, low_open=True)
    if not math.isfinite(result):
        raise ValueError(
            f"option {name} = {short_repr(value)} must be finite and in ({low:g}, {high:g}]"
        )
    return result


# The range of a fitted or given lobe parameter (``a`` of ``scaled-schlick``, ``k`` of
# ``pow2-schlick`` and ``pow2-linear``). Every backend evaluates these forms in float32 on
# float32 input, with the constant rounded to float32:
# - above 2^-23 (1.2e-7), float32's ``k - 1`` is above -1, so Schlick's denominator
#   ``1 + (k - 1)(1 - t)`` stays at or above 2^-23 and ``t = 0`` gives 0, never 0/0;
# - below float32's largest number (3.4e38), ``k (1 - t)`` stays finite, so ``t = 1`` gives 1,
#   never inf * 0.
# The bounds keep a margin from both; fitted values lie far inside (about 1e-4 to 1e12 for
# every n, j and accepted epicenter).
PARAMETER_MIN = 1e-6
PARAMETER_MAX = 1e30


def check_lobe_parameter(name: str, value) -> float:
    """Validate ``a`` or ``k`` of the Schlick and pow2 forms: a real in
    [:data:`PARAMETER_MIN`, :data:`PARAMETER_MAX`]."""
    return check_real_option(name, value, PARAMETER_MIN, PARAMETER_MAX)


# ---------------------------------------------------------------------------------------------
# The methods with a fitted parameter, as their formula and its arguments: what prepare()
# builds for a fitted value, what the fitter tries, and what a run-time n computes.


def scaled_schlick_arguments(a, squarings=None) -> tuple:
    """``scaled-schlick``'s arguments for parameter ``a``: Schlick's $c = a - 1$."""
    return (a - 1.0,)


def pow2_schlick_arguments(k, squarings: int) -> tuple:
    """``pow2-schlick``'s arguments for ``k`` and ``j`` squarings."""
    return (k - 1.0, squarings, squaring_floor(squarings))


def pow2_linear_arguments(k, squarings: int) -> tuple:
    """``pow2-linear``'s arguments for slope ``k`` and ``j`` squarings."""
    return (k, squarings, squaring_floor(squarings))


FITTED_FORMS: dict[str, tuple[Callable[..., Any], Callable[..., tuple]]] = {
    "scaled-schlick": (schlick_quotient, scaled_schlick_arguments),
    "pow2-schlick": (pow2_schlick_form, pow2_schlick_arguments),
    "pow2-linear": (pow2_linear_form, pow2_linear_arguments),
}


def fitted_form(method: str, parameter: float, squarings: int | None) -> Prepared:
    """``method`` (one of :data:`FITTED_FORMS`) with its parameter (``a`` or ``k``) given."""
    formula, arguments = FITTED_FORMS[method]
    if squarings is None:
        return Prepared(formula, arguments(parameter), {"a": parameter})
    return Prepared(
        formula,
        arguments(parameter, squarings),
        {"k": parameter, "squarings": squarings, "power": 2**squarings},
    )


def forms_of_n(formula, arguments, notes: tuple):
    """``(prepare, runtime)`` of a method without options whose constants are
    ``arguments(n)`` alone; ``notes`` describe them for the run-time form."""

    def prepare(n: float) -> Prepared:
        return Prepared(formula, arguments(n), {})

    def runtime() -> RuntimeForm:
        return RuntimeForm(formula, arguments, {}, notes)

    return prepare, runtime


def interpolated_row(table, n, first_n: float = 1.0) -> tuple:
    r"""Row ``n`` of a table of per-exponent constants, for a run-time ``n``.

    ``table`` is a read-only float32 array of shape ``(rows, columns)`` whose row ``r``
    holds the constants of exponent ``first_n + r``; the row of a fractional ``n`` is the
    linear blend of the rows of $\lfloor n \rfloor$ and $\lfloor n \rfloor + 1$ (the last
    row for the largest ``n``). Written with the operations of a formula (table reads by
    :func:`~specshade._ops.gather`), so a shader computes it from the same table.
    Returns one value per column.

    Examples
    --------
    >>> table = np.array([[1.0, 10.0], [2.0, 20.0], [4.0, 40.0]], dtype=np.float32)
    >>> [float(v) for v in interpolated_row(table, np.float32(2.5))]
    [3.0, 30.0]
    """
    rows, columns = table.shape
    flat = table.reshape(-1)
    lower = np.minimum(np.floor(n), first_n + (rows - 2))
    weight = n - lower
    start = (lower - first_n) * float(columns)
    return tuple(
        (1.0 - weight) * gather(flat, start + float(k))
        + weight * gather(flat, start + float(k + columns))
        for k in range(columns)
    )
