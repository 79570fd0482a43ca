"""The graphs of registered methods: at a fixed ``n``, with a run-time ``n``, or either.

These are the entry points that know the registry (:mod:`specshade.lobes`); the tracer
itself (:mod:`specshade.codegen.trace`) traces any prepared formula.
"""

from __future__ import annotations

import numpy as np

from .._validation import clamp_cosine
from ..lobes import _frozen_options, get_method, prepare
from .trace import Graph, Traced, _finish, _Recorder, trace

__all__ = ["method_graph", "trace_method", "trace_runtime"]


def trace_method(method: str, n, **options) -> Graph:
    """:func:`trace` of ``method`` prepared for ``n`` (options as for ``specular``).

    Parameters
    ----------
    method, n, **options
        As for :func:`specshade.specular`.

    Returns
    -------
    Graph
        With the method's canonical name, ``n``, parameters and formula recorded.
    """
    record = get_method(method)
    prepared = prepare(method, n, **options)
    return trace(
        prepared, method=record.name, n=float(n), params=prepared.params, formula=record.formula
    )


def trace_runtime(method: str, **options) -> Graph:
    r"""The graph of ``method`` with the exponent a run-time input ``n``.

    The method record's :class:`~specshade.lobes.RuntimeForm` computes the per-``n``
    constants from ``n``, which is first clamped to the method's range (NaN to its lower
    end): ``min(max(n, low), high)``, written as ``fmin(fmax(n, low), high)``.

    Parameters
    ----------
    method, **options
        As for :func:`specshade.specular`; no option may depend on ``n``.

    Returns
    -------
    Graph
        With the inputs ``t`` and ``n``, and the run-time form's parameters and notes.

    Raises
    ------
    ValueError
        For an unknown method or option, an option that depends on ``n``, or a method
        without a run-time form.

    Examples
    --------
    >>> graph = trace_runtime("schlick")
    >>> [node.value for node in graph.inputs], graph.n is None
    (['t', 'n'], True)
    """
    record = get_method(method)
    if record.runtime is None:
        raise ValueError(f"method {record.name!r} has no form with a run-time n")
    _frozen_options(record, options)  # names and value types, as for a fixed n
    form = record.runtime(**options)
    recorder = _Recorder()
    t = Traced(recorder.add("input", value="t"), recorder)
    n = Traced(recorder.add("input", value="n"), recorder)
    clamped = clamp_cosine(t)
    low, high = record.n_range
    exponent = np.fmin(np.fmax(n, float(low)), float(high))
    result = form.formula(clamped, *form.arguments(exponent))
    return _finish(
        recorder,
        (t, n),
        clamped,
        result,
        method=record.name,
        n=None,
        params=dict(form.params),
        formula=record.formula,
        notes=form.notes,
    )


def method_graph(method: str, n=None, *, uniform: bool = False, **options) -> Graph:
    """:func:`trace_method` at ``n``, or with ``uniform=True`` (and ``n=None``)
    :func:`trace_runtime`: the graph that the shader exports print.

    Parameters
    ----------
    method, n, uniform, **options
        As for :func:`specshade.shader_source`; ``ValueError`` where they do not agree.

    Returns
    -------
    Graph
        The graph of :func:`trace_method` or :func:`trace_runtime`.
    """
    if not isinstance(uniform, bool):
        raise ValueError(f"uniform = {uniform!r} must be True or False")
    if uniform:
        if n is not None:
            raise ValueError("n is the shader's run-time argument with uniform=True: pass n=None")
        return trace_runtime(method, **options)
    if n is None:
        raise ValueError("n is required unless uniform=True")
    return trace_method(method, n, **options)
