r"""Expression graphs of lobe formulas, recorded by running them on a traced number.

A lobe formula (:mod:`specshade.lobes`) is a plain Python function of a clamped cosine ``t``
and per-``n`` constants; :mod:`specshade._ops` lists what it may use. Evaluated on a
:class:`Traced` number instead of a numpy array, the same function records each operation
it performs as a :class:`Node` of a directed acyclic graph: values a formula reuses
(a Python variable read twice) are one node with several consumers.

The graph is the numpy float32 path, operation for operation:

* **order and association** are those the formula executes; nothing is reassociated or
  simplified;
* **constants** are float32 values, exactly as numpy sees them next to a float32 array
  (NEP 50: a Python float or int meeting the array is rounded to float32 first). Arithmetic
  between two Python numbers never reaches the tracer: Python does it in float64 and the
  result is rounded once, when it meets ``t``, as in numpy;
* **selects** (:func:`specshade._ops.where_less`) record the comparison and both branches,
  which are evaluated in any case, as numpy does;
* **table reads** (:func:`specshade._ops.gather`) record the table itself, a read-only
  float32 array, and the index;
* **the guards** of :func:`specshade.specular` around the formula are part of the graph:
  the clamp of ``t`` is traced from :func:`specshade._validation.clamp_cosine` itself, and
  the output step (``clip`` to [0, 1], then 0 where ``t`` is not ``>= 0``) is recorded as
  :func:`~specshade.lobes.specular` performs it.

What numpy would compute in float64 (a float64 or int64 numpy scalar meeting ``t``, a select
of two constants, ``numpy.float_power``) and what no graph can hold (a Python ``if`` on a
traced value, ``math`` functions, numpy functions that are not ufuncs) raise
:class:`TraceError`, which names the operation and the way to write it.

Examples
--------
>>> from specshade.lobes import prepare
>>> graph = trace(prepare("schlick", 8))
>>> [node.op for node in graph.formula_nodes()]
['subtract', 'multiply', 'add', 'divide']
>>> float(graph.formula_nodes()[1].inputs[0].value)
7.0
"""

from __future__ import annotations

import numbers
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from .._ops import UFUNC_KINDS
from .._validation import clamp_cosine

__all__ = [
    "COMPARISONS",
    "Graph",
    "Node",
    "OPERATIONS",
    "TraceError",
    "Traced",
    "trace",
]

# The ufuncs of specshade._ops.UFUNC_KINDS a graph can hold, by numpy's name. float_power
# is left out: numpy computes it in float64 whatever its arguments.
UNARY_UFUNCS = (
    "negative",
    "square",
    "reciprocal",
    "arccos",
    "cos",
    "sin",
    "arctan",
    "sqrt",
    "exp",
    "exp2",
    "log",
    "log2",
    "floor",
    "rint",
)
BINARY_UFUNCS = (
    "add",
    "subtract",
    "multiply",
    "divide",
    "power",
    "maximum",
    "minimum",
    "fmax",
    "fmin",
)
assert set(UNARY_UFUNCS + BINARY_UFUNCS) <= set(UFUNC_KINDS)

TRANSCENDENTAL = ("arccos", "cos", "sin", "arctan", "exp", "exp2", "log", "log2", "power")

# Every operation a node may have: the ufuncs above, and
#   input     an argument of the function as the caller passes it (``Node.value`` is its
#             name: "t", the cosine, before the clamp; "n", a run-time exponent)
#   constant  a float32 value (``Node.value``)
#   table     a read-only 1-D float32 array (``Node.value``)
#   select    inputs (a, b, if_true, if_false): if_true where ``a <cmp> b`` (``Node.value``)
#   gather    inputs (table, index): table[int(index)], index integral and in range
#   clip      inputs (y, low, high): numpy.clip's min(high, max(low, y)), NaN kept
#   fma       inputs (a, b, c): a * b + c rounded once (made by fuse_multiply_add only)
OPERATIONS = (
    ("input", "constant", "table", "select", "gather", "clip", "fma")
    + UNARY_UFUNCS
    + (BINARY_UFUNCS)
)
COMPARISONS = ("<", "<=", ">", ">=")

_ALLOWED = (
    "+ - * / with Python numbers, the ufuncs "
    + ", ".join(f"numpy.{name}" for name in UNARY_UFUNCS + BINARY_UFUNCS)
    + ", loops over Python ranges or tuples, specshade._ops.where_less, gather and literal"
)


class TraceError(ValueError):
    """A formula did something that has no place in an expression graph of float32 values."""


@dataclass(frozen=True, eq=False)
class Node:
    """One value of the graph: an operation and its operands (compared by identity).

    ``value`` is the float32 number of a ``constant``, the array of a ``table``, the
    comparison (one of :data:`COMPARISONS`) of a ``select`` and the name of an ``input``;
    ``None`` otherwise.
    """

    op: str
    inputs: tuple = ()
    value: Any = None

    def __repr__(self) -> str:
        if self.op == "constant":
            return f"Node(constant {float(self.value)!r})"
        if self.op == "table":
            return f"Node(table of {self.value.size})"
        if self.op == "input":
            return f"Node(input {self.value})"
        return f"Node({self.op}, {len(self.inputs)} operands)"


@dataclass(frozen=True)
class Graph:
    """The expression graph of one lobe method at one ``n``, guards included.

    Attributes
    ----------
    nodes
        Every node the output depends on, operands before their consumers, in the order the
        numpy path evaluates them (constants and tables where first used).
    input
        The cosine ``t`` as the caller passes it.
    clamped
        ``t`` clamped to [0, 1], NaN to 0: what the formula receives.
    result
        The formula's value, before the output guard.
    output
        The lobe as :func:`specshade.specular` returns it.
    method, n, params, formula
        What was traced: the method's name, the exponent (``None`` where it is a run-time
        input), its public parameters and the formula in the method's notation (empty for a
        bare :class:`Prepared`).
    inputs
        The function's arguments in order: ``(input,)``, or ``(input, n)`` for a run-time
        exponent (an ``input`` node named ``"n"``).
    notes
        Lines on how the constants follow a run-time ``n`` and what that costs.
    """

    nodes: tuple
    input: Node
    clamped: Node
    result: Node
    output: Node
    method: str = ""
    n: float | None = None
    params: dict = field(default_factory=dict)
    formula: str = ""
    inputs: tuple = ()
    notes: tuple = ()

    def __post_init__(self):
        if not self.inputs:
            object.__setattr__(self, "inputs", (self.input,))

    @property
    def runtime(self) -> bool:
        """Whether the exponent is a run-time input."""
        return any(node.value == "n" for node in self.inputs)

    def uses(self) -> dict:
        """How many times each node is an operand (a node used twice counts twice)."""
        counts = {node: 0 for node in self.nodes}
        for node in self.nodes:
            for operand in node.inputs:
                counts[operand] += 1
        return counts

    def tables(self) -> list:
        """The ``table`` nodes, in order of first use."""
        return [node for node in self.nodes if node.op == "table"]

    def formula_nodes(self) -> list:
        """The operations of the formula alone (after the clamp, up to the result)."""
        inside = _ancestors(self.result) - _ancestors(self.clamped)
        return [
            node for node in self.nodes if node in inside and node.op not in ("constant", "table")
        ]

    def count(self, op: str) -> int:
        """How many nodes perform ``op``."""
        return sum(node.op == op for node in self.nodes)


def _ancestors(node: Node) -> set:
    seen = set()
    stack = [node]
    while stack:
        current = stack.pop()
        if current in seen:
            continue
        seen.add(current)
        stack.extend(current.inputs)
    return seen


class _Recorder:
    """Creates the nodes of one trace, in order, sharing equal constants and tables."""

    def __init__(self):
        self.nodes: list[Node] = []
        self._constants: dict = {}
        self._tables: dict = {}

    def add(self, op: str, inputs=(), value=None) -> Node:
        node = Node(op, tuple(inputs), value)
        self.nodes.append(node)
        return node

    def constant(self, value) -> Node:
        single = np.float32(value)
        key = single.view(np.uint32).item()
        node = self._constants.get(key)
        if node is None:
            node = self._constants[key] = self.add("constant", (), single)
        return node

    def table(self, array: np.ndarray) -> Node:
        entry = self._tables.get(id(array))
        if entry is not None and entry[0] is array:
            return entry[1]
        frozen = array
        if array.flags.writeable:
            frozen = array.copy()
            frozen.setflags(write=False)
        node = self.add("table", (), frozen)
        self._tables[id(array)] = (array, node)  # the array is kept, so its id stays its own
        return node


def _describe(value) -> str:
    return f"{type(value).__module__}.{type(value).__qualname__}"


class Traced:
    """A float32 value that records the operations applied to it (see the module notes).

    It is the fourth kind of argument a formula runs on, beside numpy arrays, numba scalars
    and :class:`specshade._ops.OpCounter`.
    """

    __slots__ = ("node", "recorder")
    __array_priority__ = 1000

    def __init__(self, node: Node, recorder: _Recorder):
        self.node = node
        self.recorder = recorder

    # -- operands ------------------------------------------------------------------------

    def _operand(self, value) -> Node:
        """``value`` as a node, rounded to float32 as numpy rounds it next to ``t``."""
        if isinstance(value, Traced):
            if value.recorder is not self.recorder:
                raise TraceError("values of two different traces cannot be combined")
            return value.node
        if isinstance(value, (bool, np.bool_)):
            raise TraceError(f"a boolean ({value!r}) in arithmetic: formulas compute floats")
        if isinstance(value, np.floating):
            if value.dtype.itemsize > 4:
                raise TraceError(
                    f"a {value.dtype} numpy scalar ({value!r}) meets the traced cosine: numpy "
                    f"would compute the rest in {value.dtype}, not float32; pass Python floats "
                    f"(or float32) as a formula's constants"
                )
            return self.recorder.constant(value)
        if isinstance(value, np.integer):
            raise TraceError(
                f"a numpy integer ({value!r}, {value.dtype}) meets the traced cosine: numpy "
                f"would promote float32 to float64; use a Python int or float"
            )
        if isinstance(value, (int, float)):  # Python numbers: weak, rounded to float32
            return self.recorder.constant(value)
        if isinstance(value, numbers.Complex):
            raise TraceError(f"a complex number ({value!r}) in a lobe formula")
        if isinstance(value, np.ndarray):
            raise TraceError(
                f"a numpy array of shape {value.shape} in arithmetic with the traced cosine: "
                f"tables are read with specshade._ops.gather"
            )
        raise TraceError(f"an operand of type {_describe(value)} in a lobe formula")

    def _derive(self, op: str, *operands, value=None) -> Traced:
        nodes = [self._operand(operand) for operand in operands]
        return Traced(self.recorder.add(op, nodes, value), self.recorder)

    # -- arithmetic ----------------------------------------------------------------------

    def __add__(self, other):
        return self._derive("add", self, other)

    def __radd__(self, other):
        return self._derive("add", other, self)

    def __sub__(self, other):
        return self._derive("subtract", self, other)

    def __rsub__(self, other):
        return self._derive("subtract", other, self)

    def __mul__(self, other):
        return self._derive("multiply", self, other)

    def __rmul__(self, other):
        return self._derive("multiply", other, self)

    def __truediv__(self, other):
        return self._derive("divide", self, other)

    def __rtruediv__(self, other):
        return self._derive("divide", other, self)

    def __neg__(self):
        return self._derive("negative", self)

    def __array_ufunc__(self, ufunc, method, *inputs, **kwargs):
        name = ufunc.__name__
        if method != "__call__":
            raise TraceError(f"numpy.{name}.{method} is not an operation a formula may use")
        if kwargs:
            raise TraceError(
                f"numpy.{name} with keyword(s) {', '.join(sorted(kwargs))}: a formula calls "
                f"ufuncs with their operands only"
            )
        if name == "float_power":
            raise TraceError(
                "numpy.float_power computes in float64 whatever its operands: use numpy.power"
            )
        if name not in UNARY_UFUNCS + BINARY_UFUNCS:
            raise TraceError(f"numpy.{name} is not an operation a formula may use ({_ALLOWED})")
        return self._derive(name, *inputs)

    def __array_function__(self, func, types, args, kwargs):
        raise TraceError(
            f"numpy.{func.__name__} is not an operation a formula may use ({_ALLOWED})"
        )

    # -- what a graph cannot hold ----------------------------------------------------------

    def _refuse_comparison(self, *_):
        raise TraceError(
            "a comparison of the traced cosine outside specshade._ops.where_less: a Python "
            "'if', 'and', 'or', min() or max() on a per-pixel value is a branch; write it "
            "as where_less(x, edge, if_less, otherwise), or numpy.minimum/maximum"
        )

    __lt__ = __le__ = __gt__ = __ge__ = _refuse_comparison
    # Identity comparison would silently compare nodes; refuse equality as well.
    __eq__ = __ne__ = _refuse_comparison
    __hash__ = None  # type: ignore[assignment]  # unhashable, as a value that refuses ==

    def __bool__(self):
        raise TraceError(
            "the truth value of the traced cosine was asked for (a Python 'if', 'while', "
            "'and' or 'or' on a per-pixel value): write the branch with "
            "specshade._ops.where_less"
        )

    def _refuse_conversion(self, *_):
        raise TraceError(
            "the traced cosine was converted to a Python number (math.* functions, int(), "
            "float(), range(), indexing): use the numpy ufuncs, and specshade._ops.gather for "
            "table reads"
        )

    __float__ = __int__ = __index__ = __complex__ = _refuse_conversion

    def __array__(self, *_, **__):
        raise TraceError(
            "the traced cosine was converted to a numpy array (numpy.asarray, a numpy "
            "function that is not a ufunc): use the operations of specshade._ops"
        )

    def _refuse_operator(self, *_):
        raise TraceError(
            "operators other than + - * / (such as **, %, //, abs()) are not formula "
            "operations: use numpy.power, numpy.floor, numpy.maximum"
        )

    __pow__ = __rpow__ = __mod__ = __rmod__ = __floordiv__ = __rfloordiv__ = _refuse_operator
    __abs__ = __pos__ = _refuse_operator

    # -- the protocol of specshade._ops -------------------------------------------------------

    @staticmethod
    def __specshade_where_less__(x, edge, if_less, otherwise):
        """``where_less`` on traced operands: a ``select`` node, as numpy's
        ``numpy.where(x < edge, if_less, otherwise)``."""
        return _select("<", x, edge, if_less, otherwise)

    @staticmethod
    def __specshade_gather__(table, index):
        """``gather`` with a traced index: a ``gather`` node reading the table as a constant."""
        if not isinstance(index, Traced):
            raise TraceError("gather's index must be the traced value")
        if not isinstance(table, np.ndarray) or table.ndim != 1:
            raise TraceError(f"gather reads a 1-D numpy array, not {_describe(table)}")
        if table.dtype != np.float32:
            raise TraceError(
                f"gather reads a {table.dtype} table: numpy would compute the rest in "
                f"{table.dtype}; tables of lobe formulas are float32"
            )
        return Traced(
            index.recorder.add("gather", (index.recorder.table(table), index.node)),
            index.recorder,
        )

    def __repr__(self) -> str:
        return f"Traced({self.node!r})"


def _select(comparison: str, a, b, if_true, if_false) -> Traced:
    """``if_true`` where ``a <comparison> b``, else ``if_false``, as ``numpy.where`` does."""
    traced = next(value for value in (a, b, if_true, if_false) if isinstance(value, Traced))
    if not any(isinstance(value, (Traced, np.float32)) for value in (if_true, if_false)):
        raise TraceError(
            "a select between two Python constants: numpy.where gives float64 there, and the "
            "rest of the formula would follow in float64; make one branch depend on t"
        )
    return traced._derive("select", a, b, if_true, if_false, value=comparison)


def trace(
    prepared, *, method: str = "", n: float | None = None, params=None, formula: str = ""
) -> Graph:
    """The :class:`Graph` of ``prepared.formula(t, *prepared.args)`` with the guards of
    :func:`specshade.specular` around it.

    Parameters
    ----------
    prepared
        A :class:`specshade.lobes.Prepared`, as :func:`specshade.lobes.prepare` returns it.
    method, n, params, formula
        Recorded on the graph for the emitted code's comments.

    Returns
    -------
    Graph
        From ``t`` through the clamp and the formula to the output, 0 where ``t`` is not >= 0.

    Raises
    ------
    TraceError
        Where the formula uses something a graph of float32 operations cannot hold; the
        message names it and how to write it instead.
    """
    recorder = _Recorder()
    t = Traced(recorder.add("input", value="t"), recorder)
    clamped = clamp_cosine(t)
    if not isinstance(clamped, Traced):  # pragma: no cover - clamp_cosine is numpy ufuncs
        raise TraceError("the clamp of t did not record")
    result = prepared.formula(clamped, *prepared.args)
    return _finish(
        recorder,
        (t,),
        clamped,
        result,
        method=method,
        n=n,
        params=dict(params or prepared.params),
        formula=formula,
    )


def _finish(recorder: _Recorder, inputs: tuple, clamped: Traced, result, **fields) -> Graph:
    """The graph of ``result`` with the output guard of :func:`specshade.specular`."""
    t = inputs[0]
    if not isinstance(result, Traced):
        # A formula that does not depend on t: numpy broadcasts the constant.
        value = np.float32(result)
        result = Traced(recorder.constant(value), recorder)
    # specular(): np.where(t >= 0.0, np.clip(result, 0.0, 1.0), 0.0)
    clipped = result._derive("clip", result, 0.0, 1.0)
    output = _select(">=", t, 0.0, clipped, np.float32(0.0))
    nodes = tuple(node for node in recorder.nodes if node in _ancestors(output.node))
    return Graph(
        nodes=nodes,
        input=t.node,
        clamped=clamped.node,
        result=result.node,
        output=output.node,
        inputs=tuple(value.node for value in inputs),
        **fields,
    )
