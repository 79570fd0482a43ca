r"""Bounds on every value of a graph: the proof behind the guards of the emitted code.

Shader languages leave ``pow(x, y)`` undefined for $x < 0$, and for $x = 0$ with $y \le 0$;
a table read out of range is undefined in C and clamped or zero in shaders. The emitted code
guards ``pow`` as ``x > 0 ? pow(x, y) : 0``, which is numpy's value only where $x \ge 0$
and $y > 0$, and reads tables with ``int(index)``, numpy's value only for an index in range.
:func:`bounds` proves both, for every input ``t`` (NaN and infinities included), before a
line is printed.

Each node gets an interval of float32 values and a flag for whether it may be NaN. For the
correctly rounded operations (``+ - * /``, ``sqrt``, the selects and comparisons) the
interval's ends are computed in float32 from the operands' ends, which is exact, since
rounding is monotone; ``floor`` and ``rint`` are exact. Transcendental functions are bounded
from their float64 values at the ends, widened by a relative $2^{-10}$, which covers the
accuracy that the shader languages allow (the loosest, ``acos`` in WGSL and Vulkan: 4096 ulps
of float32, about $2^{-11}$ relative).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .trace import Graph, Node

__all__ = ["Bounds", "bounds"]

WIDENING = 2.0**-10
_F32 = np.float32


@dataclass(frozen=True)
class Bounds:
    """``low <= value <= high`` for every non-NaN value; ``nan``: whether NaN may occur."""

    low: float
    high: float
    nan: bool = False

    def contains_negative(self) -> bool:
        return self.low < 0.0 or self.nan

    def __str__(self) -> str:
        return f"[{self.low:.9g}, {self.high:.9g}]" + (" or NaN" if self.nan else "")


def _round(value) -> float:
    with np.errstate(all="ignore"):
        return float(_F32(value))


def _corners(op, a: Bounds, b: Bounds) -> tuple[float, float, bool]:
    with np.errstate(all="ignore"):
        values = [float(op(_F32(x), _F32(y))) for x in (a.low, a.high) for y in (b.low, b.high)]
    nan = any(math.isnan(v) for v in values)
    finite = [v for v in values if not math.isnan(v)]
    if not finite:
        return -math.inf, math.inf, True
    return min(finite), max(finite), nan


def _widened(low: float, high: float) -> tuple[float, float]:
    return (low - abs(low) * WIDENING - 1e-38, high + abs(high) * WIDENING + 1e-38)


def _monotone(function, x: Bounds, domain=(-math.inf, math.inf)) -> Bounds:
    low, high = max(x.low, domain[0]), min(x.high, domain[1])
    nan = x.nan or x.low < domain[0] or x.high > domain[1]
    if low > high:
        return Bounds(0.0, 0.0, True)
    ends = sorted((function(low), function(high)))
    return Bounds(*_widened(*ends), nan)


def _safe(function):
    def wrapped(x):
        try:
            return function(x)
        except (OverflowError, ValueError):
            return math.inf if x > 0 else -math.inf

    return wrapped


def _exp2(x):
    return 2.0**x if x < 1024 else math.inf


def _log(base):
    def log(x):
        if x <= 0.0:
            return -math.inf
        if math.isinf(x):
            return math.inf
        return math.log(x) / math.log(base) if base else math.log(x)

    return log


def _node_bounds(node: Node, operands: list, is_input: bool) -> Bounds:
    op = node.op
    if is_input:
        return Bounds(-math.inf, math.inf, True)
    if op == "constant":
        value = float(node.value)
        return Bounds(value, value, math.isnan(value))
    if op == "table":
        return Bounds(
            float(np.min(node.value)), float(np.max(node.value)), bool(np.isnan(node.value).any())
        )
    if op in ("add", "subtract", "multiply", "divide"):
        a, b = operands
        function = {
            "add": np.add,
            "subtract": np.subtract,
            "multiply": np.multiply,
            "divide": np.divide,
        }[op]
        if op == "divide" and b.low <= 0.0 <= b.high:
            return Bounds(-math.inf, math.inf, True)
        low, high, nan = _corners(function, a, b)
        return Bounds(low, high, nan or a.nan or b.nan)
    if op == "fma":
        a, b, c = operands
        low, high, nan = _corners(np.multiply, a, b)
        with np.errstate(all="ignore"):
            ends = (low + c.low, high + c.high)
        low, high = _widened(*ends)
        return Bounds(low, high, nan or a.nan or b.nan or c.nan)
    if op == "negative":
        (a,) = operands
        return Bounds(-a.high, -a.low, a.nan)
    if op == "square":
        (a,) = operands
        squares = [_round(a.low * a.low), _round(a.high * a.high)]
        low = 0.0 if a.low <= 0.0 <= a.high else min(squares)
        return Bounds(low, max(squares), a.nan)
    if op == "reciprocal":
        (a,) = operands
        return _node_bounds(Node("divide"), [Bounds(1.0, 1.0), a], False)
    if op in ("maximum", "minimum", "fmax", "fmin"):
        a, b = operands
        pick = max if op in ("maximum", "fmax") else min
        low, high = pick(a.low, b.low), pick(a.high, b.high)
        if op in ("fmax", "fmin"):  # a NaN operand is ignored: the other one decides
            if a.nan:
                low, high = min(low, b.low), max(high, b.high)
            if b.nan:
                low, high = min(low, a.low), max(high, a.high)
            return Bounds(low, high, a.nan and b.nan)
        return Bounds(low, high, a.nan or b.nan)
    if op in ("floor", "rint"):
        (a,) = operands
        rounding = math.floor if op == "floor" else round
        rounded = [float(rounding(v)) if math.isfinite(v) else v for v in (a.low, a.high)]
        return Bounds(rounded[0], rounded[1], a.nan)
    if op in _FUNCTIONS:
        return _function_bounds(op, operands)
    if op == "select":
        _, _, if_true, if_false = operands
        return Bounds(
            min(if_true.low, if_false.low),
            max(if_true.high, if_false.high),
            if_true.nan or if_false.nan,
        )
    if op == "gather":
        table, _ = operands
        return table
    if op == "clip":
        y, low, high = operands
        return Bounds(
            min(max(y.low, low.low), high.high), min(max(y.high, low.low), high.high), y.nan
        )
    raise ValueError(f"no bounds for operation {op!r}")


_FUNCTIONS = ("sqrt", "arccos", "cos", "sin", "arctan", "exp", "exp2", "log", "log2", "power")


def _function_bounds(op: str, operands: list) -> Bounds:
    """The bounds of a square root, a transcendental function or a power."""
    if op == "sqrt":
        (a,) = operands
        low = (
            _round(math.sqrt(max(a.low, 0.0)))
            if math.isfinite(a.low)
            else (0.0 if a.low < 0 else math.inf)
        )
        high = _round(math.sqrt(a.high)) if a.high >= 0 else 0.0
        return Bounds(low, high, a.nan or a.low < 0.0)
    if op == "arccos":
        (a,) = operands
        result = _monotone(math.acos, a, domain=(-1.0, 1.0))
        return Bounds(max(result.low, 0.0), min(result.high, 3.1415929), result.nan)
    if op == "cos":
        (a,) = operands
        if 0.0 <= a.low and a.high <= math.pi and not a.nan:
            result = _monotone(math.cos, a)
            return Bounds(max(result.low, -1.0), min(result.high, 1.0), False)
        return Bounds(-1.0, 1.0, a.nan or math.isinf(a.low) or math.isinf(a.high))
    if op == "sin":
        (a,) = operands
        return Bounds(-1.0, 1.0, a.nan or math.isinf(a.low) or math.isinf(a.high))
    if op == "arctan":
        (a,) = operands
        return _monotone(math.atan, a)
    if op in ("exp", "exp2"):
        (a,) = operands
        function = _safe(math.exp) if op == "exp" else _exp2
        result = _monotone(function, a)
        return Bounds(max(result.low, 0.0), result.high, result.nan)
    if op in ("log", "log2"):
        (a,) = operands
        return _monotone(_log(0 if op == "log" else 2.0), a, domain=(0.0, math.inf))
    if op == "power":
        base, exponent = operands
        if base.low >= 0.0 and exponent.low > 0.0 and not (base.nan or exponent.nan):
            ends = []
            for b in (base.low, base.high):
                for e in (exponent.low, exponent.high):
                    try:
                        ends.append(b**e)
                    except OverflowError:
                        ends.append(math.inf)
            low, high = _widened(min(ends), max(ends))
            return Bounds(max(low, 0.0), high, False)
        return Bounds(-math.inf, math.inf, True)
    raise ValueError(f"no bounds for operation {op!r}")


def bounds(graph: Graph) -> dict:
    """``{node: Bounds}`` for every node of ``graph`` (each input, ``t`` and a run-time ``n``:
    any float32, or NaN).

    Examples
    --------
    >>> from specshade.codegen.graphs import trace_method
    >>> graph = trace_method("exact", 64)
    >>> found = bounds(graph)
    >>> str(found[graph.clamped]), found[graph.output].nan
    ('[0, 1]', False)
    """
    found: dict = {}
    for node in graph.nodes:
        operands = [found[operand] for operand in node.inputs]
        found[node] = _node_bounds(node, operands, node.op == "input")
    return found
