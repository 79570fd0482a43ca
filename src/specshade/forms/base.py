"""The description every lobe method carries: formula, source, options, promises."""

from __future__ import annotations

from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from types import MappingProxyType
from typing import Any

import numpy as np

from ..defaults import N_RANGE


def frozen_value(value):
    """``value`` made immutable: lists and tuples become tuples of frozen values, dicts
    read-only mappings, arrays read-only (a copy where the array may be written by its
    owner); scalars and strings as they are."""
    if isinstance(value, (list, tuple)):
        return tuple(frozen_value(item) for item in value)
    if isinstance(value, Mapping):
        return MappingProxyType({key: frozen_value(item) for key, item in value.items()})
    if isinstance(value, np.ndarray):
        if value.flags.writeable or (
            isinstance(value.base, np.ndarray) and value.base.flags.writeable
        ):
            value = value.copy()
            value.setflags(write=False)
        return value
    return value


def thawed_value(value):
    """A fresh, mutable copy of a :func:`frozen_value`: tuples become lists, read-only
    mappings dicts, arrays writable copies."""
    if isinstance(value, (list, tuple)):
        return [thawed_value(item) for item in value]
    if isinstance(value, Mapping):
        return {key: thawed_value(item) for key, item in value.items()}
    if isinstance(value, np.ndarray):
        return value.copy()
    return value


@dataclass(frozen=True)
class Prepared:
    """A lobe method made ready for one exponent ``n``.

    ``formula(t, *args)`` evaluates the lobe on a clamped cosine ``t`` (array, numba scalar
    or :class:`specshade._ops.OpCounter`); ``args`` are the per-``n`` constants, all Python
    scalars, tuples of them, or numpy arrays (tables); ``params`` is the public view of the
    parameters (what :func:`specshade.fit` reports).

    A prepared method is cached and shared by every caller, so it is immutable all the way
    down: ``args`` is a tuple of scalars, tuples and read-only arrays, ``params`` a read-only
    mapping whose lists are stored as tuples (:func:`specshade.fit` hands out a fresh,
    mutable copy).

    Parameters
    ----------
    formula : callable
        ``formula(t, *args)``: the lobe on a clamped cosine ``t`` in [0, 1].
    args : tuple
        The formula's per-``n`` constants after ``t``; frozen on construction (lists become
        tuples, writable arrays read-only copies).
    params : mapping
        The public view of the parameters, by name; frozen on construction into a read-only
        mapping.
    """

    formula: Callable[..., Any]
    args: tuple
    params: Mapping
    # The compiled kernel and its constants per dtype, made on first use by
    # :func:`specshade.compiled.kernel_call`; not part of the value.
    compiled_calls: dict = field(default_factory=dict, init=False, repr=False, compare=False)

    def __post_init__(self):
        object.__setattr__(self, "args", frozen_value(tuple(self.args)))
        object.__setattr__(self, "params", frozen_value(dict(self.params)))


@dataclass(frozen=True)
class RuntimeForm:
    r"""A lobe method with the exponent as a run-time value (a shader's ``uniform float n``).

    ``formula(t, *arguments(n))`` evaluates the lobe, with ``n`` already clamped to the
    method's range. ``arguments`` computes the per-``n`` constants from ``n`` with the
    operations a formula may use (:mod:`specshade._ops`), so it runs on numpy arrays of
    exponents and on a traced ``n`` alike: the shader computes them as written here.

    Attributes
    ----------
    formula
        The formula, often the fixed-``n`` one.
    arguments
        ``arguments(n) -> tuple`` of the formula's arguments after ``t``.
    params
        The options that shape the code (for comments and listings).
    notes
        How each constant follows ``n`` and what that costs (measured), one line each.
    """

    formula: Callable[..., Any]
    arguments: Callable[[Any], tuple]
    params: Mapping
    notes: tuple = ()

    def __post_init__(self):
        object.__setattr__(self, "params", frozen_value(dict(self.params)))
        object.__setattr__(self, "notes", tuple(self.notes))


@dataclass(frozen=True)
class LobeMethod:
    """One approximation of ``t**n``.

    Attributes
    ----------
    name
        Canonical name (``"pow2-schlick"``); the registry also accepts any spelling that
        differs only in case and separators.
    formula
        The formula in LaTeX-like text.
    reference
        Where the method comes from.
    monotonic
        Whether the method promises a lobe that never rises as ``t`` falls, on all of [0, 1].
    options
        Accepted options and their defaults.
    prepare
        ``prepare(n, **options) -> Prepared``; ``n`` is already validated.
    description
        One line for listings.
    free_parameter
        The name of the parameter the fitter adjusts (``None`` where there is none).
    n_range
        The exponents the method accepts, ``(low, high)``, both included.
    notes
        Further remarks on the method, free text; empty where there are none.
    runtime
        ``runtime(**options) -> RuntimeForm``: the method with ``n`` a run-time value
        (``None`` where it has no such form); it refuses options that depend on ``n``.
    """

    name: str
    formula: str
    reference: str
    monotonic: bool
    options: dict[str, Any]
    prepare: Callable[..., Prepared]
    description: str
    free_parameter: str | None = None
    n_range: tuple[float, float] = N_RANGE
    notes: str = field(default="")
    runtime: Callable[..., RuntimeForm] | None = None

    def check_option_names(self, options) -> None:
        """Refuse, with ``ValueError``, any name in ``options`` that the method does not take."""
        unknown = sorted(set(options) - set(self.options))
        if unknown:
            accepted = ", ".join(self.options) or "none"
            raise ValueError(
                f"method {self.name!r} does not accept option(s) {', '.join(unknown)}; "
                f"accepted options: {accepted}"
            )
