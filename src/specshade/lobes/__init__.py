"""The library of lobe approximations: a registry of methods and one dispatcher.

Every method is one module, named after its source; :data:`METHODS` maps canonical names to
:class:`LobeMethod` records and :func:`specular` evaluates any of them.

Examples
--------
>>> import numpy as np
>>> from specshade import specular
>>> specular(np.array([1.0, 0.9, 0.0]), 8, method="exact").round(6)
array([1.      , 0.430467, 0.      ])
>>> float(specular(1.0, 64, method="Pow2_Schlick"))
1.0
"""

from __future__ import annotations

import re
from functools import lru_cache

import numpy as np

from .. import compiled
from .._validation import as_cosine_array, clamp_cosine, short_repr, validate_exponent
from ..forms.base import LobeMethod, Prepared, RuntimeForm
from . import (
    chebyshev,
    exact,
    kuijk_blake1989,
    lut,
    lyon1993,
    pow2_linear,
    pow2_poly,
    pow2_rational,
    pow2_schlick,
    power_angle,
    scaled_schlick,
    schlick1994,
    spherical_gaussian,
    taylor,
)

__all__ = [
    "BACKENDS",
    "METHODS",
    "LobeMethod",
    "Prepared",
    "RuntimeForm",
    "canonical_name",
    "get_method",
    "method_names",
    "prepare",
    "specular",
]

METHODS: dict[str, LobeMethod] = {
    module.METHOD.name: module.METHOD
    for module in (
        exact,
        taylor,
        chebyshev,
        lyon1993,
        power_angle,
        lut,
        schlick1994,
        kuijk_blake1989,
        scaled_schlick,
        pow2_schlick,
        pow2_linear,
        pow2_poly,
        pow2_rational,
        spherical_gaussian,
    )
}

# Other spellings people use for the same methods.
_ALIASES = {
    "pow": "exact",
    "blinn": "exact",
    "formula3": "scaled-schlick",
    "formula4": "pow2-schlick",
}

BACKENDS = ("auto", "numpy", "numba")

# Below this many values the numpy path is used by ``backend="auto"``: a compiled kernel's
# fixed cost (thread start-up) outweighs its gain on small arrays.
AUTO_NUMBA_MIN_SIZE = 1 << 15


def _key(name: str) -> str:
    return re.sub(r"[^a-z0-9]", "", name.lower())


_LOOKUP = {_key(name): name for name in METHODS} | {_key(k): v for k, v in _ALIASES.items()}
# The canonical names and the aliases as written, looked up before any normalization.
_SPELLINGS = {name: name for name in METHODS} | _ALIASES


def method_names() -> list[str]:
    """The canonical method names, in registry order.

    Returns
    -------
    list of str
        A new list of the keys of :data:`METHODS`.

    Examples
    --------
    >>> method_names()[:2]
    ['exact', 'taylor']
    """
    return list(METHODS)


def canonical_name(method: str) -> str:
    """The canonical name of ``method``; case and separators are ignored.

    Parameters
    ----------
    method : str
        A canonical name, an alias (``"blinn"``, ``"formula4"``, ...) or either spelled with
        any case and any separators (``"Kuijk_Blake"``).

    Returns
    -------
    str
        The key of :data:`METHODS` that ``method`` names.

    Raises
    ------
    ValueError
        If ``method`` is not a string or names no method; the message lists the valid names.

    Examples
    --------
    >>> canonical_name("Kuijk_Blake")
    'kuijk-blake'
    """
    name = _SPELLINGS.get(method) if type(method) is str else None
    if name is not None:
        return name
    if not isinstance(method, str):
        raise ValueError(f"method must be a string, one of: {', '.join(METHODS)}")
    try:
        return _LOOKUP[_key(method)]
    except KeyError:
        raise ValueError(
            f"unknown method {method!r}; valid methods are: {', '.join(METHODS)}"
        ) from None


def get_method(method: str) -> LobeMethod:
    """The :class:`LobeMethod` record of ``method`` (any accepted spelling).

    Parameters
    ----------
    method : str
        A method name, in any spelling that :func:`canonical_name` accepts.

    Returns
    -------
    LobeMethod
        The registry's record (shared, immutable).

    Raises
    ------
    ValueError
        If ``method`` names no method.

    Examples
    --------
    >>> get_method("Pow2_Schlick").name
    'pow2-schlick'
    """
    return METHODS[canonical_name(method)]


# What an option's value may be before the method checks it: a number, a string, bytes, a
# boolean or None (numpy scalars included), all hashable. Anything else (lists, arrays,
# objects) is refused before the cache is consulted.
_OPTION_TYPES = (type(None), bool, int, float, str, bytes, np.bool_, np.number, np.str_)


def _frozen_options(record: LobeMethod, options: dict) -> tuple:
    """``options`` checked against the method's names and the accepted types, as a cache key.

    The key holds each value's type beside it: ``True == 1`` and ``1 == 1.0`` in Python, and
    a key without types would hand ``squarings=True`` the result cached for ``squarings=1``
    instead of the method's refusal.
    """
    record.check_option_names(options)
    for key, value in options.items():
        if not isinstance(value, _OPTION_TYPES):
            raise ValueError(
                f"option {key} = {short_repr(value)} of method {record.name!r} must be a "
                f"number, a string or None, not {type(value).__name__}"
            )
    return tuple(sorted((key, type(value), value) for key, value in options.items()))


@lru_cache(maxsize=4096)
def _prepare_cached(name: str, n: float, frozen_options: tuple) -> Prepared:
    return METHODS[name].prepare(n, **{key: value for key, _, value in frozen_options})


def prepare(method: str, n, **options) -> Prepared:
    """Validate ``method``, ``n`` and ``options`` and return the method made ready for ``n``.

    The result is cached: fitted parameters are looked up (or fitted) once per
    ``(method, n, options)``, the options keyed by value and type; the cached
    :class:`Prepared` is immutable, so no caller can change what the next one gets.

    Parameters
    ----------
    method : str
        A method name, in any spelling that :func:`canonical_name` accepts.
    n : float
        Specular exponent, finite, within the method's ``n_range`` (most: [1, 1024]).
    **options
        The method's own options (see ``get_method(method).options``): numbers, strings,
        booleans or ``None``.

    Returns
    -------
    Prepared
        The formula and its per-``n`` constants, shared by every caller with the same
        arguments.

    Raises
    ------
    ValueError
        For an unknown method or option, an option value that is not a number, string,
        boolean or ``None`` or that the method refuses, or an ``n`` that is not a finite real
        number within the method's range.

    Examples
    --------
    >>> prepare("exact", 8).args
    (8.0,)
    """
    record = METHODS[canonical_name(method)]
    low, high = record.n_range
    value = validate_exponent(n)
    if not low <= value <= high:
        raise ValueError(
            f"specular exponent n = {short_repr(n)} is outside the range [{low:g}, {high:g}] "
            f"of method {record.name!r}"
        )
    frozen = _frozen_options(record, options) if options else ()
    return _prepare_cached(record.name, value, frozen)


def specular(t, n, method: str = "pow2-schlick", *, backend: str = "auto", out=None, **options):
    r"""The specular lobe $\approx t^n$ of ``method``, for $t = N \cdot H$.

    Parameters
    ----------
    t
        Cosines, any shape: real numbers (booleans and integers included) or arrays of
        them. float32 and float64 keep their dtype whatever their byte order, and come back
        in native order; float16 is computed in float32 and returned as float16; integers,
        booleans and Python numbers become float64. A negative $N \cdot H$ gives 0 (the half
        vector is below the surface: no highlight), and so does NaN, so a bad normal never
        poisons an image; values above 1 (+inf included) give the peak. ``t = 0`` itself
        gives the method's value there, which is 0 for ``exact`` but not for lobes that have
        not ended by then at small ``n`` (``lyon``, ``kuijk-blake``, ``power-angle``,
        ``pow2-linear``) nor for ``taylor``, whose series has risen again.
    n
        Specular exponent, finite, in [1, 1024] (the ``lut`` method: [1, 256]).
    method
        A name from :func:`method_names` (case and separators ignored).
    backend
        ``"numpy"``, ``"numba"`` (a compiled, parallel kernel of the same formula) or
        ``"auto"``: numba when it is installed and ``t`` has at least 32768 values.
    out
        Optional array to write the lobe into, for callers that reuse a buffer: a writable,
        C-contiguous numpy array of ``t``'s shape and of the output dtype (see ``t``), which
        is returned. It may be ``t`` itself, but may not overlap it otherwise.
    **options
        The method's own options (see ``get_method(method).options``).

    Returns
    -------
    numpy.ndarray or numpy scalar
        The lobe, same shape and dtype as ``t``, in [0, 1]: a new array that owns its data,
        made by the kernel itself (no copy), or ``out``; a numpy scalar for a scalar ``t``
        without ``out``.

    Raises
    ------
    ValueError
        For an unknown method or option, an invalid option value, an ``n`` outside the
        range, a ``t`` that is not real (complex, ``None``, strings, bytes, datetimes,
        timedeltas, other objects, masked arrays), or an unsuitable ``out``.

    Notes
    -----
    Safe to call from several threads at once, whatever numba's threading layer (see
    :func:`specshade.compiled.run_parallel`). No accepted option value makes a NaN on either
    backend: each method's checks keep its constants where float32 stays finite.
    """
    if backend not in BACKENDS:
        raise ValueError(
            f"unknown backend {short_repr(backend)}; valid backends are: {', '.join(BACKENDS)}"
        )
    prepared = prepare(method, n, **options)
    array, out_dtype, scalar = as_cosine_array(t)
    if out is not None:
        _check_out(out, array, out_dtype)
    if backend == "auto":
        backend = (
            "numba"
            if array.size >= AUTO_NUMBA_MIN_SIZE and compiled.numba_available()
            else "numpy"
        )
    if backend == "numba":
        if out is not None and out.dtype == array.dtype:
            return compiled.evaluate(prepared, array, out)
        result = compiled.evaluate(prepared, array)
    else:
        result = _evaluate_numpy(
            prepared, array, out if out is not None and out.dtype == array.dtype else None
        )
        if result is out:
            return out
    if out is not None:  # float16: computed in float32, rounded into out
        np.copyto(out, result, casting="same_kind")
        return out
    if result.dtype != out_dtype:
        result = result.astype(out_dtype)
    if scalar:
        return result[()]
    return result


def _evaluate_numpy(prepared: Prepared, array: np.ndarray, out: np.ndarray | None):
    """The numpy path: the formula on the clamped cosines, clamped to [0, 1], 0 where ``t``
    is negative or NaN; written into ``out`` where given, else into a new array."""
    unlit = ~(array >= 0.0)  # negative or NaN; taken before out (which may be t) is written
    with np.errstate(all="ignore"):
        result = np.asarray(prepared.formula(clamp_cosine(array), *prepared.args))
    if out is None:
        if (
            result.shape != array.shape
            or not result.flags.writeable
            or (result.dtype != array.dtype)
        ):
            result = np.array(np.broadcast_to(result, array.shape), dtype=array.dtype)
        out = result
    # Rounding can put a quotient an ulp above 1; no accepted option makes a NaN (see the
    # ranges of each method's options).
    np.maximum(result, 0.0, out=out)
    np.minimum(out, 1.0, out=out)
    if unlit.any():
        out[unlit] = 0.0
    return out


def _check_out(out, array: np.ndarray, out_dtype: np.dtype) -> None:
    """Refuse an ``out`` that is not a writable, C-contiguous array of ``t``'s shape and of the
    output dtype, or that overlaps ``t`` without being it."""
    if type(out) is not np.ndarray:
        raise ValueError(f"out must be a numpy array, not {type(out).__name__}")
    if out.shape != array.shape:
        raise ValueError(f"out has shape {out.shape}; t has shape {array.shape}")
    if out.dtype != out_dtype:
        raise ValueError(
            f"out has dtype {out.dtype}; the lobe of this t is {out_dtype} (native byte order)"
        )
    if not out.flags.c_contiguous:
        raise ValueError("out must be C-contiguous")
    if not out.flags.writeable:
        raise ValueError("out is read-only")
    if out is not array and np.may_share_memory(out, array):
        same = (
            out.__array_interface__["data"][0] == array.__array_interface__["data"][0]
            and out.strides == array.strides
            and out.dtype == array.dtype
        )
        if not same:
            raise ValueError("out overlaps t without being it")
