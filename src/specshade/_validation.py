"""Argument checks shared by the public functions."""

from __future__ import annotations

import math
import numbers

import numpy as np

from .defaults import N_RANGE

N_MIN, N_MAX = N_RANGE

# The epicenter's lower bound y_e lies in [EPICENTER_MIN, 1). Below 1e-10 the epicenter
# t^n >= y_e reaches so far into the lobe's tail that the relative error of every method on
# it is near 100 % or more, the fitted parameters grow past 1e20 (past float32 soon after),
# and from about 1e-25 down the fitter cannot bracket them at all.
EPICENTER_MIN = 1e-10


def real_as_float(value) -> float:
    """``float(value)``; an integer too large for a float gives ``inf`` (then out of range)."""
    try:
        return float(value)
    except OverflowError:
        return math.inf if value > 0 else -math.inf


def validate_exponent(n, low: float = N_MIN, high: float = N_MAX, what: str = "n") -> float:
    """Return ``n`` as a float, or raise ``ValueError`` naming the value and the range.

    Examples
    --------
    >>> validate_exponent(64)
    64.0
    >>> validate_exponent(0.5)
    Traceback (most recent call last):
    ...
    ValueError: specular exponent n = 0.5 is outside the supported range [1, 1024]
    """
    if type(n) is not float and type(n) is not int:  # the common cases need no more checks
        if isinstance(n, (bool, np.bool_)) or not isinstance(n, (numbers.Real, np.ndarray)):
            raise ValueError(
                f"specular exponent {what} = {short_repr(n)} is not a real number; "
                f"it must be finite and in [{low:g}, {high:g}]"
            )
        if isinstance(n, np.ndarray):
            if n.ndim != 0 or not np.issubdtype(n.dtype, np.number):
                raise ValueError(
                    f"specular exponent {what} must be a real scalar in [{low:g}, {high:g}], "
                    f"got an array of shape {n.shape}"
                )
            n = n.item()
            if isinstance(n, complex):
                raise ValueError(
                    f"specular exponent {what} = {n!r} is not a real number; "
                    f"it must be finite and in [{low:g}, {high:g}]"
                )
    value = real_as_float(n)
    if not (low <= value <= high):  # False for NaN too
        raise ValueError(
            f"specular exponent {what} = {short_repr(n)} is outside the supported range "
            f"[{low:g}, {high:g}]"
        )
    return value


def validate_epicenter(epicenter) -> float:
    """Return the epicenter's lower bound, a value in [:data:`EPICENTER_MIN`, 1).

    Examples
    --------
    >>> validate_epicenter(0.6)
    0.6
    >>> validate_epicenter(1e-300)
    Traceback (most recent call last):
    ...
    ValueError: epicenter = 1e-300 is outside [1e-10, 1): the epicenter t**n >= y_e needs ...
    """
    if isinstance(epicenter, (bool, np.bool_)) or not isinstance(epicenter, numbers.Real):
        raise ValueError(
            f"epicenter = {short_repr(epicenter)} is not a real number in [{EPICENTER_MIN:g}, 1)"
        )
    value = real_as_float(epicenter)
    if not (EPICENTER_MIN <= value < 1.0):
        raise ValueError(
            f"epicenter = {short_repr(epicenter)} is outside [{EPICENTER_MIN:g}, 1): the "
            f"epicenter t**n >= y_e needs {EPICENTER_MIN:g} <= y_e < 1"
        )
    return value


def validate_choice(value, choices, what: str, *, ignore_case: bool = False):
    """``value`` if it is one of ``choices``, else a ``ValueError`` that lists them.

    Every "must be one of" check of specshade goes through here, so that each gives its
    error in the same form. With ``ignore_case``, a string matches a choice whatever its
    case and the choice itself is returned.

    Examples
    --------
    >>> validate_choice("Phong", ("phong", "gouraud", "flat"), "shading", ignore_case=True)
    'phong'
    >>> validate_choice("cubic", ("linear", "nearest"), "option interpolation")
    Traceback (most recent call last):
    ...
    ValueError: option interpolation = 'cubic' must be one of 'linear', 'nearest'
    """
    for choice in choices:
        same_type = type(value) is type(choice) or (
            isinstance(value, str) and isinstance(choice, str)
        )
        if same_type and value == choice:
            return choice
        if (
            ignore_case
            and isinstance(value, str)
            and isinstance(choice, str)
            and (value.lower() == choice.lower())
        ):
            return choice
    shown = ", ".join(repr(choice) for choice in choices)
    raise ValueError(f"{what} = {short_repr(value)} must be one of {shown}")


def short_repr(value, limit: int = 60) -> str:
    """``repr(value)``, shortened (an integer of 400 digits is described, not printed)."""
    if isinstance(value, int) and not isinstance(value, bool) and abs(value) >= 10**limit:
        digits = int(abs(value).bit_length() * math.log10(2.0)) + 1  # within one
        return f"{'a negative' if value < 0 else 'an'} integer of about {digits} digits"
    text = repr(value)
    return text if len(text) <= limit else f"{text[: limit // 2]}...{text[-limit // 2 :]}"


# dtype kinds that are real numbers: booleans, signed and unsigned integers, floats.
_REAL_KINDS = frozenset("biuf")
_KIND_NAMES = {
    "U": "strings",
    "S": "bytes",
    "M": "datetimes",
    "m": "timedeltas",
    "V": "raw (void) records",
    "O": "Python objects",
    "T": "strings",
}


def as_cosine_array(t) -> tuple[np.ndarray, np.dtype, bool]:
    """Convert ``t`` to a floating array; return it, its output dtype and whether it was scalar.

    float32 and float64 keep their dtype, whatever their byte order (the result is in native
    order); float16 is computed in float32 and returned as float16; integers, booleans and
    Python numbers become float64 (longer floats too). Anything that is not a real number is
    refused with a ``ValueError`` naming its type: complex numbers, ``None``, strings, bytes,
    datetimes, timedeltas and other objects. Masked arrays are refused too: a cosine under a
    mask has no value to shade, and dropping the mask silently would shade it anyway.
    """
    if type(t) is np.ndarray:
        array = t
    else:
        if isinstance(t, np.ma.MaskedArray):
            raise ValueError(
                "t is a masked array: specular() does not honour masks; pass "
                "t.filled(0.0) (masked values unlit) or the data itself"
            )
        array = np.asarray(t)
    dtype = array.dtype
    kind = dtype.kind
    scalar = array.ndim == 0
    if kind == "f":
        if dtype.itemsize in (4, 8):
            if not dtype.isnative:
                native = dtype.newbyteorder("=")
                return array.astype(native), native, scalar
            return array, dtype, scalar
        if dtype.itemsize == 2:
            return array.astype(np.float32), np.dtype(np.float16), scalar
        return array.astype(np.float64), np.dtype(np.float64), scalar
    if kind in _REAL_KINDS:
        return array.astype(np.float64), np.dtype(np.float64), scalar
    if kind == "c":
        raise ValueError("t must be real: complex cosines have no meaning for a specular lobe")
    if kind == "O":
        return _object_array(t, array), np.dtype(np.float64), scalar
    raise _not_real(t, _KIND_NAMES.get(kind, f"values of dtype {dtype}"), dtype)


def _not_real(t, content: str, dtype=None) -> ValueError:
    """The refusal of a ``t`` that is not made of real numbers, naming what it is."""
    if np.ndim(t) == 0 and not isinstance(t, np.ndarray):
        what = type(t).__name__
    else:
        what = f"{type(t).__name__} of {content}" + (f" (dtype {dtype})" if dtype else "")
    return ValueError(f"t must be a real number or an array of real numbers; got {what}")


def _object_array(t, array: np.ndarray) -> np.ndarray:
    """An object array as float64, if every element is a real number (integers too large for
    a float become +-inf, that is 1 or 0 once clamped)."""
    values = []
    for item in array.flat:
        if isinstance(item, (bool, np.bool_)):
            values.append(float(item))
        elif isinstance(item, numbers.Real):
            values.append(real_as_float(item))
        elif np.ndim(t) == 0 and not isinstance(t, np.ndarray):
            raise _not_real(t, "")
        else:
            raise _not_real(t, f"objects, one a {type(item).__name__}")
    return np.array(values, dtype=np.float64).reshape(array.shape)


def clamp_cosine(t):
    """Clamp ``t`` to [0, 1]; NaN becomes 0 (no light), +inf becomes 1, -inf becomes 0."""
    return np.fmin(np.fmax(t, 0.0), 1.0)
