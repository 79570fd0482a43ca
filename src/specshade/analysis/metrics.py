r"""Accuracy measures of a lobe method against $t^n$.

* the maximum relative error on the epicenter $t^n \ge y_e$ (the minimax objective),
* the maximum absolute error on all of [0, 1],
* monotonicity on [0, 1],
* behaviour past the epicenter (the periphery $t^n < y_e$): largest absolute error there,
  whether the lobe rises again as $t$ falls, and where it reaches 0,
* continuity: the largest step between neighbouring values of the lobe on $2^{20} + 1$
  evenly spaced cosines, against the exact lobe's own (:func:`largest_step`).
"""

from __future__ import annotations

import numpy as np

from .._json import jsonable
from .._validation import validate_epicenter, validate_exponent
from ..defaults import EPICENTER, STEP_ALLOWANCE, STEP_POINTS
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


def largest_step(method: str, n, points: int = STEP_POINTS, **options) -> dict:
    r"""The largest difference between neighbouring values of the lobe, as a picture shows it.

    The lobe (float64, clamped to [0, 1] as the renderers clamp it) is evaluated on
    ``points`` evenly spaced cosines of [0, 1]; so is $t^n$. A continuous lobe steps by
    about as much as $t^n$ does between two neighbours (at most $n/(\text{points} - 1)$,
    at $t = 1$); a lobe that jumps, for example one cut to 0 where its base turns, steps by
    the height of the jump wherever the grid falls.

    Parameters
    ----------
    method, n, **options
        As for :func:`specshade.prepare`.
    points : int, default 2^20 + 1
        The number of cosines, at least 2.

    Returns
    -------
    dict
        ``largest_step`` (the lobe's), ``exact_step`` ($t^n$'s), ``at_t`` (the cosine at
        the upper end of the lobe's largest step), ``excess`` (``largest_step -
        exact_step``) and ``jumps`` (whether the excess passes half an 8-bit step,
        :data:`specshade.defaults.STEP_ALLOWANCE`).

    Raises
    ------
    ValueError
        As :func:`specshade.prepare` raises it, and for fewer than 2 points.

    Examples
    --------
    >>> step = largest_step("exact", 8, points=1025)
    >>> step["excess"], step["jumps"], step["at_t"]
    (0.0, False, 1.0)
    >>> round(step["exact_step"], 6)  # 1 - (1023/1024)^8, the last step below t = 1
    0.007786
    """
    n = validate_exponent(n)
    if isinstance(points, bool) or not isinstance(points, (int, np.integer)) or points < 2:
        raise ValueError(f"points must be an integer of at least 2, got {points!r}")
    prepared = prepare(method, n, **options)
    t = np.linspace(0.0, 1.0, int(points))
    f = np.clip(_lobe(prepared, t), 0.0, 1.0)
    steps = np.abs(np.diff(f))
    if not np.all(np.isfinite(steps)):
        raise ValueError(f"{method} is not finite on [0, 1] at n = {n}")
    exact = float(np.max(np.abs(np.diff(t**n))))
    index = int(np.argmax(steps))
    largest = float(steps[index])
    excess = max(largest - exact, 0.0)
    return {
        "largest_step": largest,
        "exact_step": exact,
        "at_t": float(t[index + 1]),
        "excess": excess,
        "jumps": bool(excess > STEP_ALLOWANCE),
    }
