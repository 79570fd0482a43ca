r"""Accuracy measures of a lobe method against $t^n$.

* the maximum relative error on the epicenter $t^n \ge y_e$ (the minimax objective),
* the maximum absolute error on all of [0, 1],
* monotonicity on [0, 1],
* behaviour past the epicenter (the periphery $t^n < y_e$): largest absolute error there,
  whether the lobe rises again as $t$ falls, and where it reaches 0.
"""

from __future__ import annotations

import numpy as np

from .._json import jsonable
from .._validation import validate_epicenter, validate_exponent
from ..defaults import EPICENTER
from ..fitting.minimax import epicenter_low, error_extrema, is_monotonic, monotonicity_grid
from ..lobes import get_method, prepare
from .opcount import operation_counts


def _lobe(prepared, t):
    with np.errstate(all="ignore"):
        return np.asarray(prepared.formula(t, *prepared.args), dtype=np.float64)


def max_absolute_error(method: str, n, **options) -> float:
    """$\\max_{t \\in [0,1]} |f(t) - t^n|$ on a dense grid (float64).

    Parameters
    ----------
    method, n, **options
        As for :func:`specshade.prepare`.

    Returns
    -------
    float
        The largest absolute error, in [0, 1] for a lobe in [0, 1].

    Raises
    ------
    ValueError
        As :func:`specshade.prepare` raises it.

    Examples
    --------
    >>> max_absolute_error("exact", 8)
    0.0
    """
    n = validate_exponent(n)
    prepared = prepare(method, n, **options)
    t = monotonicity_grid(n)
    return float(np.max(np.abs(_lobe(prepared, t) - t**n)))


def periphery(method: str, n, epicenter: float = EPICENTER, **options) -> dict:
    """Behaviour past the epicenter, where $t^n < y_e$.

    Parameters
    ----------
    method, n, **options
        As for :func:`specshade.prepare`.
    epicenter : float, default 0.6
        The epicenter's lower bound $y_e$, in [1e-10, 1); the periphery is $t^n < y_e$.
        Methods that take an ``epicenter`` option are prepared with it.

    Returns
    -------
    dict
        ``max_abs_error`` there, ``rises`` (whether the lobe ever increases as ``t`` falls
        there), and ``zero_at_t`` (the largest ``t`` where the lobe is 0, or ``None``).

    Raises
    ------
    ValueError
        As :func:`specshade.prepare` raises it, and for an ``epicenter`` out of range.

    Examples
    --------
    >>> periphery("exact", 8)
    {'max_abs_error': 0.0, 'rises': False, 'zero_at_t': None}
    """
    n = validate_exponent(n)
    epicenter = validate_epicenter(epicenter)
    prepared = prepare(method, n, **_with_epicenter(method, options, epicenter))
    t = monotonicity_grid(n, epicenter)
    low = epicenter_low(n, epicenter)
    # The periphery's largest error is often at its edge: the last cosine below y_e^(1/n).
    t = np.append(t[t < low], np.nextafter(low, 0.0))
    f = _lobe(prepared, t)
    # Where t**n itself underflows, a zero lobe is float rounding, not the method's cut-off.
    zero = t[(f <= 0.0) & (t**n > 1e-300)]
    return {
        "max_abs_error": float(np.max(np.abs(f - t**n))) if t.size else 0.0,
        "rises": bool(np.any(np.diff(f) < -1e-12)),
        "zero_at_t": float(zero.max()) if zero.size else None,
    }


def measure(method: str, n, epicenter: float = EPICENTER, **options) -> dict:
    """One record of everything specshade measures for ``method`` at exponent ``n``.

    Keys: ``method``, ``n``, ``params``, ``max_rel_error`` (on the epicenter),
    ``argmax_t``, ``max_abs_error`` (on [0, 1]), ``monotonic`` (on [0, 1]),
    ``promised_monotonic``, the operation counts (``multiplications``, ``divisions``,
    ``additions``, ``transcendentals``, ``comparisons``, ``conversions``, ``lookups``), and
    ``periphery`` (see :func:`periphery`).

    Parameters
    ----------
    method, n, **options
        As for :func:`specshade.prepare`.
    epicenter : float, default 0.6
        The epicenter's lower bound $y_e$, in [1e-10, 1), on which ``max_rel_error`` is
        measured; methods that take an ``epicenter`` option are prepared with it.

    Returns
    -------
    dict
        The record, with the keys above.

    Raises
    ------
    ValueError
        As :func:`periphery` raises it.

    Examples
    --------
    >>> record = measure("schlick", 1)
    >>> record["max_rel_error"], record["multiplications"]
    (0.0, 1)
    """
    record = get_method(method)
    n = validate_exponent(n)
    epicenter = validate_epicenter(epicenter)
    prepared = prepare(record.name, n, **_with_epicenter(record.name, options, epicenter))
    extrema = error_extrema(prepared, n, epicenter)
    t = monotonicity_grid(n, epicenter)
    counts = operation_counts(record.name, n, **_with_epicenter(record.name, options, epicenter))
    return {
        "method": record.name,
        "n": n,
        "params": jsonable(prepared.params),
        "max_rel_error": extrema.max_relative_error,
        "argmax_t": extrema.argmax_t,
        "max_abs_error": float(np.max(np.abs(_lobe(prepared, t) - t**n))),
        "monotonic": is_monotonic(prepared, n),
        "promised_monotonic": record.monotonic,
        **counts,
        "periphery": periphery(record.name, n, epicenter, **options),
    }


def _with_epicenter(method: str, options: dict, epicenter: float) -> dict:
    """``options`` plus the epicenter, for methods that are fitted on it."""
    if "epicenter" in get_method(method).options:
        return {**options, "epicenter": epicenter}
    return dict(options)
