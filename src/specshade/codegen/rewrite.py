"""New graphs from old: a graph replayed with replacements, and fused multiply-adds.

:func:`rewrite` replays a :class:`~specshade.codegen.trace.Graph` on traced values and lets a
rule replace chosen nodes with values written as formula code (the GLSL export's angle
polynomial and cross-product form of $1 - t$ are such rules); :func:`fuse_multiply_add`
turns each ``a * b + c`` whose product has no other use into one ``fma``.
"""

from __future__ import annotations

import numpy as np

from .trace import Graph, Node, Traced, _ancestors, _Recorder, _select

__all__ = ["fuse_multiply_add", "rebuilt", "rewrite"]


def _replay(node: Node, operands: list) -> Traced:
    """``node``'s operation on traced operands."""
    op = node.op
    if op == "select":
        return _select(node.value, *operands)
    if op == "gather":
        table, index = operands
        return Traced(index.recorder.add("gather", (table.node, index.node)), index.recorder)
    if op in ("clip", "fma"):
        return operands[0]._derive(op, *operands)
    return getattr(np, op)(*operands)


def rewrite(graph: Graph, rule, extra_inputs=()) -> Graph:
    """``graph`` replayed node by node, with ``rule`` deciding replacements.

    ``rule(node, operands, inputs)`` gets each operation node of ``graph``, its operands
    already replayed (:class:`Traced` values) and the new inputs by name (``extra_inputs``,
    added after the graph's own); it returns a :class:`Traced` value to stand for the node
    (written with the operations of a formula), or ``None`` to keep the operation.

    Parameters
    ----------
    graph : Graph
        The graph to replay; it is not changed.
    rule : callable
        ``rule(node, operands, inputs) -> Traced or None``, called once per operation node
        in the graph's order (inputs, constants and tables are copied as they are).
    extra_inputs : sequence of str, default ()
        Names of inputs to add to the new graph, handed to ``rule`` in ``inputs``.

    Returns
    -------
    Graph
        The new graph: the same fields (method, ``n``, parameters, notes), only the nodes
        the output depends on, and the graph's inputs followed by ``extra_inputs``.

    Examples
    --------
    >>> from specshade.codegen.trace import trace
    >>> from specshade.lobes import prepare
    >>> graph = trace(prepare("schlick", 8))
    >>> rewrite(graph, lambda node, operands, inputs: None).count("divide")
    1
    """
    recorder = _Recorder()
    values: dict = {}
    for node in graph.inputs:
        values[node] = Traced(recorder.add("input", value=node.value), recorder)
    inputs = {name: Traced(recorder.add("input", value=name), recorder) for name in extra_inputs}
    for node in graph.nodes:
        if node in values:
            continue
        if node.op == "constant":
            values[node] = Traced(recorder.constant(node.value), recorder)
        elif node.op == "table":
            values[node] = Traced(recorder.table(node.value), recorder)
        else:
            operands = [values[operand] for operand in node.inputs]
            replaced = rule(node, operands, inputs)
            values[node] = replaced if replaced is not None else _replay(node, operands)
    copies = {node: value.node for node, value in values.items()}
    rewritten = rebuilt(graph, recorder, copies, copies[graph.output])
    added = tuple(value.node for value in inputs.values())
    object.__setattr__(rewritten, "inputs", rewritten.inputs + added)
    return rewritten


# ---------------------------------------------------------------------------------------------
# Fused multiply-adds, only where asked.


def fuse_multiply_add(graph: Graph) -> Graph:
    """A copy of ``graph`` with each ``a * b + c`` (and ``a * b - c``, ``c - a * b``) whose
    product has no other use turned into one ``fma`` node: rounded once instead of twice.

    Where both operands of an addition are such products, the left one is fused.

    Parameters
    ----------
    graph : Graph
        The graph to copy; it is not changed.

    Returns
    -------
    Graph
        The fused copy, with the same fields and inputs.

    Examples
    --------
    >>> from specshade.lobes import prepare
    >>> from specshade.codegen.trace import trace
    >>> fused = fuse_multiply_add(trace(prepare("chebyshev", 64)))
    >>> fused.count("fma"), fused.count("multiply")
    (7, 0)
    """
    uses = graph.uses()
    recorder = _Recorder()
    copies: dict = {}

    def copy(node: Node) -> Node:
        return copies[node]

    def negated(node: Node) -> Node:
        if node.op == "constant":
            return recorder.constant(-node.value)
        return recorder.add("negative", (node,))

    def fusable(node: Node) -> bool:
        return node.op == "multiply" and uses[node] == 1 and node is not graph.output

    for node in graph.nodes:
        if node.op == "constant":
            copies[node] = recorder.constant(node.value)
            continue
        if node.op == "table":
            copies[node] = recorder.table(node.value)
            continue
        fused = None
        if node.op in ("add", "subtract") and len(node.inputs) == 2:
            left, right = node.inputs
            if fusable(left) and left is not right:
                a, b = (copy(operand) for operand in left.inputs)
                c = copy(right) if node.op == "add" else negated(copy(right))
                fused = recorder.add("fma", (a, b, c))
            elif fusable(right):
                a, b = (copy(operand) for operand in right.inputs)
                if node.op == "subtract":
                    a = negated(a)
                fused = recorder.add("fma", (a, b, copy(left)))
        if fused is None:
            fused = recorder.add(
                node.op, tuple(copy(operand) for operand in node.inputs), node.value
            )
        copies[node] = fused
    output = copies[graph.output]
    return rebuilt(graph, recorder, copies, output)


def rebuilt(graph: Graph, recorder: _Recorder, copies: dict, output: Node) -> Graph:
    """A copy of ``graph`` made of ``recorder``'s nodes (``copies`` maps old to new)."""
    kept = _ancestors(output)
    return Graph(
        nodes=tuple(node for node in recorder.nodes if node in kept),
        input=copies[graph.input],
        clamped=copies[graph.clamped],
        result=copies[graph.result],
        output=output,
        method=graph.method,
        n=graph.n,
        params=dict(graph.params),
        formula=graph.formula,
        inputs=tuple(copies[node] for node in graph.inputs),
        notes=graph.notes,
    )
