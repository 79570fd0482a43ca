r"""The graph run again in numpy float32: the reference that emitted code is held to.

:func:`evaluate` replays a :class:`~specshade.codegen.trace.Graph` node by node with the
numpy float32 operations the formula performed, so on any float32 input it returns, bit for
bit, what :func:`specshade.specular` returns with ``backend="numpy"`` (the test suite checks
it). It also evaluates ``fma`` nodes, which numpy lacks, with one rounding, and it can move
chosen nodes by a given error, which gives :func:`envelope`: the range the lobe can take when
each transcendental function is off by at most a stated amount, as another library's is.
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Callable

import numpy as np

from .trace import COMPARISONS, TRANSCENDENTAL, Graph, Node

__all__ = [
    "envelope",
    "evaluate",
    "evaluate_all",
    "fma_float32",
    "move_by_ulps",
    "ulp_distance",
    "ulp_envelope",
]

_COMPARE = {"<": np.less, "<=": np.less_equal, ">": np.greater, ">=": np.greater_equal}
assert set(_COMPARE) == set(COMPARISONS)


def fma_float32(a, b, c) -> np.ndarray:
    r"""$a b + c$ rounded once to float32, for float32 ``a``, ``b``, ``c``.

    The product is exact in float64 (24 + 24 bits); the sum is rounded to float64 *to odd*
    (Boldo & Melquiond, "Emulation of FMA and correctly rounded sums", IEEE TC 57(4), 2008):
    the exact error of the float64 sum (Knuth's TwoSum) decides the last bit, and a value
    rounded to odd with 53 bits rounds correctly to 24.
    """
    a, b, c = (np.asarray(v, dtype=np.float32).astype(np.float64) for v in (a, b, c))
    with np.errstate(all="ignore"):
        product = a * b
        total = product + c
        virtual = total - product
        error = (product - (total - virtual)) + (c - virtual)
        bits = total.view(np.int64)
        inexact = (error != 0.0) & np.isfinite(total) & ((bits & 1) == 0)
        toward = np.where(error > 0.0, np.inf, -np.inf)
        odd = np.where(inexact, np.nextafter(total, toward), total)
        return odd.astype(np.float32)


def _apply(node: Node, operands: list, dtype):
    op = node.op
    if op == "select":
        a, b, if_true, if_false = operands
        return np.where(_COMPARE[node.value](a, b), if_true, if_false).astype(dtype)
    if op == "gather":
        table, index = operands
        return table[np.asarray(index).astype(np.intp)]
    if op == "clip":
        y, low, high = operands
        return np.clip(y, low, high)
    if op == "fma":
        if dtype == np.float16:
            return (operands[0] * operands[1] + operands[2]).astype(dtype)
        return fma_float32(*operands)
    return getattr(np, op)(*operands)


def evaluate_all(
    graph: Graph, t, *, n=None, errors: dict | None = None, dtype=np.float32, **inputs
) -> dict:
    """Every node's value: ``{node: array}`` (arguments as for :func:`evaluate`)."""
    return _values(graph, t, n, errors, dtype, inputs, None)


def evaluate(
    graph: Graph, t, *, n=None, errors: dict | None = None, dtype=np.float32, node=None, **inputs
) -> np.ndarray:
    """The graph's output on the array ``t`` (and ``n``, for a run-time exponent).

    Parameters
    ----------
    graph
        A traced graph (possibly with ``fma`` nodes).
    t
        Cosines; converted to a contiguous array of ``dtype``.
    n
        The run-time exponent, where ``graph`` takes one: a number or an array that
        broadcasts against ``t``.
    errors
        Optional ``{node: function}``: after ``node`` is computed, its value ``v`` is moved
        to ``v + function(v, operands)`` (a float64 array or scalar), rounded to ``dtype``.
    dtype
        ``numpy.float32`` (the shader's highp, numpy's float32 path) or ``numpy.float16``
        (mediump on hardware that computes it in half precision: every constant, table and
        operation rounded to fp16; ``fma`` is then two roundings).
    node
        Return this node's value instead of the output (``graph.result``: the formula's
        value before the output guard).
    **inputs
        Values of the graph's other inputs by name (``s`` of a cross form).
    """
    target = graph.output if node is None else node
    return _values(graph, t, n, errors, dtype, inputs, target)[target]


def _values(graph, t, n, errors, dtype, inputs, target) -> dict:
    dtype = np.dtype(dtype)
    if dtype not in (np.float32, np.float16):
        raise ValueError(f"dtype {dtype} must be float32 or float16")
    if graph.runtime and n is None:
        raise ValueError("this graph takes a run-time n: pass n")
    if not graph.runtime and n is not None:
        raise ValueError("this graph has its n written in: it takes no n")
    given = {"t": t, **({"n": n} if n is not None else {}), **inputs}
    names = [node.value for node in graph.inputs]
    missing = [name for name in names if name not in given]
    unknown = [name for name in given if name not in names]
    if missing or unknown:
        raise ValueError(
            f"the graph's inputs are {', '.join(names)}; missing: "
            f"{', '.join(missing) or 'none'}, unknown: {', '.join(unknown) or 'none'}"
        )
    arrays = np.broadcast_arrays(*(np.asarray(given[name], dtype=dtype) for name in names))
    by_name = {name: np.ascontiguousarray(a) for name, a in zip(names, arrays)}
    shape = arrays[0].shape
    values: dict = {}
    with np.errstate(all="ignore"):
        for current in graph.nodes:
            if current.op == "input":
                value = by_name[current.value]
            elif current.op in ("constant", "table"):
                value = np.asarray(current.value).astype(dtype)
            else:
                operands = [values[operand] for operand in current.inputs]
                value = _apply(current, operands, dtype)
                if errors and current in errors:
                    moved = value.astype(np.float64) + errors[current](value, operands)
                    value = np.where(np.isfinite(value), moved, value).astype(dtype)
                value = np.broadcast_to(np.asarray(value, dtype=dtype), shape)
            values[current] = (
                np.array(np.broadcast_to(value, shape), dtype=dtype)
                if (current is target)
                else value
            )
            if current is target:
                break
    return values


def envelope(
    graph: Graph,
    t,
    error_of: Callable[[Node, np.ndarray, list], np.ndarray],
    nodes=None,
    *,
    n=None,
) -> tuple[np.ndarray, np.ndarray]:
    """The smallest and largest output when each of ``nodes`` is off by up to its error.

    ``error_of(node, value, operands)`` is the largest absolute error (float64, >= 0) that
    the node's value may carry. Each node is moved by ``-error`` and ``+error`` in every
    combination (``2**len(nodes)`` evaluations, at most 2**6); the lobe changes monotonically
    with a small change of one value except at its rare turning points, so these corners
    bound it, up to the last rounding.
    """
    if nodes is None:
        nodes = [node for node in graph.nodes if node.op in TRANSCENDENTAL]
    nodes = list(nodes)
    if len(nodes) > 6:
        raise ValueError(f"{len(nodes)} uncertain nodes: at most 6 combinations are tried")
    low = high = evaluate(graph, t, n=n)
    for signs in itertools.product((-1.0, 1.0), repeat=len(nodes)):
        errors = {
            node: (
                lambda value, operands, node=node, sign=sign: (
                    sign * np.asarray(error_of(node, value, operands), dtype=np.float64)
                )
            )
            for node, sign in zip(nodes, signs)
        }
        moved = evaluate(graph, t, n=n, errors=errors)
        low = np.fmin(low, moved)
        high = np.fmax(high, moved)
    return low, high


def _ordered(x: np.ndarray) -> np.ndarray:
    """float32 as integers in the order of their values (-0.0 and +0.0 both 0)."""
    bits = np.ascontiguousarray(x, dtype=np.float32).view(np.int32).astype(np.int64)
    return np.where(bits < 0, -(bits & 0x7FFFFFFF), bits)


def move_by_ulps(x, steps: int) -> np.ndarray:
    """``x`` moved by ``steps`` float32 numbers (up for positive ``steps``); infinities and
    NaN stay where they are."""
    x = np.ascontiguousarray(x, dtype=np.float32)
    moved = _ordered(x) + int(steps)
    bits = np.where(moved < 0, (-moved) | 0x80000000, moved).astype(np.uint32)
    return np.where(np.isfinite(x), bits.view(np.float32), x)


def ulp_envelope(graph: Graph, t, ulps: dict, *, n=None) -> tuple[np.ndarray, np.ndarray]:
    """The smallest and largest output when each node of ``ulps`` may be off by any whole
    number of float32 steps up to ``ulps[node]``, every combination tried.

    Where another implementation computes those nodes within that many ulps of numpy's and
    every other node with the same correctly rounded operations, its output is one of the
    values tried: the bound is exact, whatever rounding does downstream.
    """
    nodes = list(ulps)
    ranges = [range(-int(ulps[node]), int(ulps[node]) + 1) for node in nodes]
    if math.prod(len(r) for r in ranges) > 512:
        raise ValueError("more than 512 combinations of ulp steps")
    low = high = None
    for steps in itertools.product(*ranges):
        errors = {
            node: (
                lambda value, operands, step=step: (
                    move_by_ulps(value, step).astype(np.float64) - value.astype(np.float64)
                )
            )
            for node, step in zip(nodes, steps)
        }
        moved = evaluate(graph, t, n=n, errors=errors)
        low = moved if low is None else np.fmin(low, moved)
        high = moved if high is None else np.fmax(high, moved)
    assert low is not None and high is not None  # at least one combination: no steps at all
    return low, high


def ulp_distance(a, b) -> np.ndarray:
    """How many float32 numbers lie between ``a`` and ``b`` (0 where they are equal, -0.0 and
    +0.0 included; NaN against NaN is 0, NaN against a number is 2**32)."""
    a = np.ascontiguousarray(a, dtype=np.float32)
    b = np.ascontiguousarray(b, dtype=np.float32)

    def ordered(x):
        bits = x.view(np.int32).astype(np.int64)
        return np.where(bits < 0, -(bits & 0x7FFFFFFF), bits)

    distance = np.abs(ordered(a) - ordered(b))
    nan_a, nan_b = np.isnan(a), np.isnan(b)
    distance = np.where(nan_a | nan_b, np.where(nan_a & nan_b, 0, 1 << 32), distance)
    return distance
