"""Operations shared by every lobe formula, on four kinds of argument.

Each lobe formula in :mod:`specshade.lobes` is written once, as a plain Python function of a
clamped cosine ``t`` and of per-``n`` constants. The same function runs

* on numpy arrays (the vectorized path),
* inside a numba kernel (the compiled path: the overloads below give numba a scalar version),
* on an :class:`OpCounter` (the operation counts of :func:`specshade.operation_counts`),
* on a :class:`specshade.codegen.trace.Traced` number (the expression graph that
  :mod:`specshade.codegen` prints as shader code).

So a formula may use ``+ - * /`` with Python scalars, the numpy ufuncs listed in
:data:`UFUNC_KINDS`, loops over Python ranges or tuples, and the two helpers of this module,
:func:`where_less` (a branch-free select) and :func:`gather` (a table read).

An argument type that records operations rather than computing them takes these two helpers
over by defining the static methods ``__specshade_where_less__(x, edge, if_less, otherwise)``
and ``__specshade_gather__(table, index)``; this module needs no import of it.
"""

from __future__ import annotations

import numpy as np

__all__ = ["OpCounter", "UFUNC_KINDS", "gather", "jitable", "literal", "where_less"]


def jitable(function):
    """Mark a formula helper as callable from numba kernels; it stays a plain function."""
    try:
        from numba.extending import register_jitable
    except ImportError:  # without numba only the numpy path exists
        return function
    return register_jitable(function)


# The kind under which each numpy ufunc is counted.
UFUNC_KINDS = {
    "add": "additions",
    "subtract": "additions",
    "negative": "additions",
    "multiply": "multiplications",
    "square": "multiplications",
    "divide": "divisions",
    "true_divide": "divisions",
    "reciprocal": "divisions",
    "arccos": "transcendentals",
    "cos": "transcendentals",
    "sin": "transcendentals",
    "arctan": "transcendentals",
    "power": "transcendentals",
    "float_power": "transcendentals",
    "exp": "transcendentals",
    "exp2": "transcendentals",
    "log": "transcendentals",
    "log2": "transcendentals",
    "sqrt": "transcendentals",
    "maximum": "comparisons",
    "minimum": "comparisons",
    "fmax": "comparisons",
    "fmin": "comparisons",
    "floor": "conversions",
    "rint": "conversions",
}

COUNT_KEYS = (
    "multiplications",
    "divisions",
    "additions",
    "transcendentals",
    "comparisons",
    "conversions",
    "lookups",
)


class OpCounter:
    """A number that records every arithmetic operation applied to it.

    Values derived from one counter share its tally, so evaluating a formula on
    ``OpCounter()`` leaves the formula's operation counts in :attr:`tally`. Operations
    between two plain constants are not counted: they are per-``n`` set-up, not per-pixel
    work. The numeric value is carried along (in float64) so that formulas whose structure
    depends on it still evaluate.

    Examples
    --------
    >>> t = OpCounter(0.5)
    >>> y = t / (2.0 - 1.0 * t)
    >>> t.tally["divisions"], t.tally["multiplications"], t.tally["additions"]
    (1, 1, 1)
    """

    __slots__ = ("value", "tally")
    __array_priority__ = 1000

    def __init__(self, value: float = 0.5, tally: dict[str, int] | None = None):
        self.value = float(value)
        self.tally = tally if tally is not None else {key: 0 for key in COUNT_KEYS}

    def _derive(self, value, kind: str) -> OpCounter:
        self.tally[kind] += 1
        return OpCounter(value, self.tally)

    @staticmethod
    def _value(x):
        return x.value if isinstance(x, OpCounter) else float(x)

    def _binary(self, other, fn, kind):
        return self._derive(fn(self.value, OpCounter._value(other)), kind)

    def __add__(self, other):
        return self._binary(other, lambda a, b: a + b, "additions")

    def __radd__(self, other):
        return self._binary(other, lambda a, b: b + a, "additions")

    def __sub__(self, other):
        return self._binary(other, lambda a, b: a - b, "additions")

    def __rsub__(self, other):
        return self._binary(other, lambda a, b: b - a, "additions")

    def __mul__(self, other):
        return self._binary(other, lambda a, b: a * b, "multiplications")

    def __rmul__(self, other):
        return self._binary(other, lambda a, b: b * a, "multiplications")

    def __truediv__(self, other):
        return self._binary(other, _safe_divide, "divisions")

    def __rtruediv__(self, other):
        return self._binary(other, lambda a, b: _safe_divide(b, a), "divisions")

    def __neg__(self):
        return self._derive(-self.value, "additions")

    def __array_ufunc__(self, ufunc, method, *inputs, **kwargs):
        kind = UFUNC_KINDS.get(ufunc.__name__)
        if method != "__call__" or kind is None or kwargs:
            return NotImplemented
        values = [OpCounter._value(x) for x in inputs]
        with np.errstate(all="ignore"):
            result = float(ufunc(*values))
        tally = next(x.tally for x in inputs if isinstance(x, OpCounter))
        tally[kind] += 1
        return OpCounter(result, tally)

    def __repr__(self) -> str:
        return f"OpCounter({self.value!r})"


def _safe_divide(a: float, b: float) -> float:
    return a / b if b != 0.0 else float("inf")


def where_less(x, edge, if_less, otherwise):
    """``if_less`` where ``x < edge``, else ``otherwise``: a branch-free select.

    On an :class:`OpCounter` it counts one comparison; both branches have already been
    evaluated (and counted), as on a SIMD machine or a GPU.
    """
    if isinstance(x, OpCounter):
        chosen = if_less if x.value < OpCounter._value(edge) else otherwise
        return x._derive(OpCounter._value(chosen), "comparisons")
    for value in (x, edge, if_less, otherwise):
        hook = getattr(type(value), "__specshade_where_less__", None)
        if hook is not None:
            return hook(x, edge, if_less, otherwise)
    return np.where(x < edge, if_less, otherwise)


def gather(table, index):
    """``table[index]`` for an integral-valued float index (a table read)."""
    if isinstance(index, OpCounter):
        return index._derive(float(table[int(index.value)]), "lookups")
    hook = getattr(type(index), "__specshade_gather__", None)
    if hook is not None:
        return hook(table, index)
    return table[np.asarray(index).astype(np.intp)]


def literal(value, t):
    """The constant ``value`` in the precision of ``t``.

    numpy and Python treat a Python float next to a float32 array as float32 already
    (NEP 50), so here it is ``value`` itself; in a numba kernel a bare ``1.0`` is float64 and
    would promote a float32 formula to float64, halving its SIMD width, so there it is
    ``value`` converted to ``t``'s type.
    """
    return value


def _register_numba_overloads() -> None:
    """Give numba scalar versions of :func:`where_less` and :func:`gather`."""
    from numba.extending import overload

    # Not inline="always": numba's IR inliner warns (NumbaIRAssumptionWarning) on a
    # conditional expression inlined twice under Python 3.11; LLVM inlines the call anyway.
    @overload(where_less)
    def _where_less_numba(x, edge, if_less, otherwise):
        def impl(x, edge, if_less, otherwise):
            return if_less if x < edge else otherwise

        return impl

    @overload(literal, inline="always")
    def _literal_numba(value, t):
        from numba.core import types

        if isinstance(t, types.Float):
            kind = t

            def impl(value, t):
                return kind(value)

            return impl

        def impl(value, t):
            return value

        return impl

    @overload(gather, inline="always")
    def _gather_numba(table, index):
        def impl(table, index):
            return table[int(index)]

        return impl
