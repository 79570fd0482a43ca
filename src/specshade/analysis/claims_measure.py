r"""The measurements behind the paper's claims, each computed by calling the library.

One function per claim, ``measure_*``, returns a plain dict with two entries:

``recorded``
    The claim record's ``measured_value``: what goes into ``claims.json``.
``supporting``
    Further measured numbers that the claim's wording cites but the record does not keep.

Nothing here decides a verdict or writes a sentence; :mod:`specshade.analysis.claims_wording`
sets these numbers beside the paper's (:mod:`specshade.analysis.paper`) and words them, and
:mod:`specshade.analysis.claims` puts the two together. Measuring, wording and the paper's
facts are three flat modules beside the others of :mod:`specshade.analysis`, rather than a
``claims`` package, so that ``specshade.analysis.claims`` stays the one module to import,
with the path and names it always had.

Error figures and references are those of :mod:`specshade.analysis.claims`. A claim checks
the paper's range of exponents where it is cheap (the error sweeps) and a few exponents where
it is not (``*_N`` below, specshade's choice).
"""

from __future__ import annotations

import math
from functools import cache

import numpy as np

from .._ops import UFUNC_KINDS, OpCounter
from ..lobes import method_names, prepare, specular
from ..lobes.pow2_schlick import DEFAULT_TARGET_ERROR
from ..selection.fit import fit
from .inflection import (
    inflection_ordinate,
    inflection_point,
    smallest_n_with_ordinate_at_least,
)
from .lutsize import lut_size_analysis
from .metrics import periphery
from .opcount import operation_counts
from .paper import (
    EPICENTER,
    FORMULA3_MAX_ERROR,
    INFLECTION_BANDS,
    INFLECTION_ORDINATES,
    INFLECTION_THRESHOLD_N,
    MAX_A,
    PAPER_N,
)

__all__ = [
    "MAX_SQUARINGS",
    "REPORTED_N",
    "clear_sweeps",
    "lyon_error_profile",
    "measure_formula3_error",
    "measure_formula4_error",
    "measure_inflection",
    "measure_lyon_zones",
    "measure_max_a_and_operations",
    "measure_power_angle_functions",
    "measure_ratio_to_schlick",
    "measure_schlick_error_growth",
    "measure_table_size",
    "measure_taylor_rises",
    "taylor_rise",
    "transcendental_functions",
]

# The exponents whose errors the records list (specshade's choice, not the paper's).
REPORTED_N = (2, 8, 32, 128, 256)
# The paper's max(a) = 32 is a = 2^5: five squarings.
MAX_SQUARINGS = MAX_A.bit_length() - 1
# Below this a fitted error is float rounding: the method is exact at that n (n = 2^j).
EXACT_ERROR = 1e-12
TAYLOR_N = (1, 2, 4, 8, 16, 64, 256)
SECOND_DERIVATIVE_N = (2, 6, 10, 23, 64, 256)
POWER_ANGLE_N = (2, 16, 64, 256)
LYON_N = (8, 16, 64, 256)  # n = 4 is exact with k = 2


def _measurement(recorded: dict, **supporting) -> dict:
    return {"recorded": recorded, "supporting": supporting}


@cache
def _error_sweep(method: str, squarings: int | None = None) -> tuple[float, ...]:
    """Max relative error on the epicenter of ``method`` for every n in 1..256."""
    options = {} if squarings is None else {"squarings": squarings}
    return tuple(fit(method, n, EPICENTER, **options).max_relative_error for n in PAPER_N)


@cache
def _policy_squarings(target_error: float) -> tuple[int, ...]:
    """The ``j`` that ``pow2-schlick``'s policy picks for every n in 1..256."""
    return tuple(
        int(
            prepare(
                "pow2-schlick",
                n,
                target_error=target_error,
                max_squarings=MAX_SQUARINGS,
                epicenter=EPICENTER,
            ).params["squarings"]
        )
        for n in PAPER_N
    )


def clear_sweeps() -> None:
    """Forget the sweeps: several claims share them within one evaluation, never across two."""
    _error_sweep.cache_clear()
    _policy_squarings.cache_clear()


def _at(sweep, n_values=REPORTED_N) -> dict:
    return {str(n): sweep[n - 1] for n in n_values}


def measure_schlick_error_growth() -> dict:
    """C1: Schlick's maximum relative error on the epicenter for every n in 1..256."""
    errors = np.array(_error_sweep("schlick"))
    steps = np.diff(errors)
    recorded = {
        "max_relative_error_at_n": _at(errors),
        "strictly_increasing_over_1_256": bool(np.all(steps > 0.0)),
        "smallest_step": float(steps.min()),
    }
    return _measurement(
        recorded, first_error=errors[0], smallest_step_from_n=int(np.argmin(steps)) + 1
    )


def taylor_rise(n: float, terms: int = 3) -> dict:
    r"""Where the ``terms``-term Taylor series of $\cos^n\theta$ turns and rises again.

    For 3 terms, $G(u) = 1 + c_1 u + c_2 u^2$ in $u = \theta^2$ with $c_1 = -n/2$,
    $c_2 = n(3n-2)/24$ has its minimum at $u^* = -c_1/(2 c_2)$; past it the series grows.
    The minimum is also located on the library's lobe, on a dense grid of angles.
    """
    coefficients = fit("taylor", n, EPICENTER, terms=terms).params["coefficients"]
    theta = np.linspace(0.0, 0.5 * math.pi, 20001)
    lobe = specular(np.cos(theta), n, method="taylor", terms=terms)
    index = int(np.argmin(lobe))
    record = {
        "n": float(n),
        "grid_min_angle_deg": math.degrees(theta[index]),
        "grid_min_value": float(lobe[index]),
        "value_at_90_deg": float(lobe[-1]),
        "rises_after_minimum": bool(lobe[-1] > lobe[index] + 1e-9),
    }
    if terms == 3:
        u_star = -coefficients[1] / (2.0 * coefficients[2])
        record["min_angle_deg"] = math.degrees(math.sqrt(u_star))
        record["min_value"] = 1.0 + coefficients[1] * u_star + coefficients[2] * u_star**2
    return record


def measure_taylor_rises() -> dict:
    """C2: where the 3-term Taylor series turns, for a few n."""
    rises = [taylor_rise(n) for n in TAYLOR_N]
    rising_n = [int(r["n"]) for r in rises if r["rises_after_minimum"]]
    return _measurement({"by_n": rises, "rising_n": rising_n})


def _second_derivative_residue() -> float:
    r"""Largest $|(\cos^n\theta)''| = |n\cos^{n-2}\theta((n-1)\sin^2\theta - \cos^2\theta)|$
    at $\theta_i$, where it should vanish."""
    worst = 0.0
    for n in SECOND_DERIVATIVE_N:
        theta, _ = inflection_point(n)
        value = (
            n
            * math.cos(theta) ** (n - 2)
            * ((n - 1) * math.sin(theta) ** 2 - math.cos(theta) ** 2)
        )
        worst = max(worst, abs(value))
    return worst


def measure_inflection() -> dict:
    """C3: the inflection ordinate y(n) set against each of the paper's facts about it.

    The record's keys name the paper's numbers, e.g. ``y10_is_0.59``.
    """
    increasing = bool(np.all(np.diff(inflection_ordinate(np.arange(1, 1025))) > 0.0))
    first_above = smallest_n_with_ordinate_at_least(EPICENTER)
    threshold = INFLECTION_THRESHOLD_N
    y_n = sorted({n for n, _ in INFLECTION_ORDINATES} | {threshold, threshold + 1})
    y = {n: float(inflection_ordinate(n)) for n in y_n}
    bands = {}  # max |y(n) - 0.6| over each band of n
    for low, high, _ in INFLECTION_BANDS:
        distance = np.abs(inflection_ordinate(np.arange(low, high)) - EPICENTER)
        bands[low, high] = float(np.max(distance))
    threshold_holds = first_above == threshold
    ordinate_holds = tuple(round(y[n], 2) == value for n, value in INFLECTION_ORDINATES)
    band_holds = tuple(bands[low, high] <= eps for low, high, eps in INFLECTION_BANDS)
    facts = {"ordinate_increasing": increasing, f"threshold_{threshold}": threshold_holds}
    for (n, value), holds in zip(INFLECTION_ORDINATES, ordinate_holds):
        facts[f"y{n}_is_{value}"] = holds
    for (low, high, eps), holds in zip(INFLECTION_BANDS, band_holds):
        facts[f"band_{low}_{high}_within_{eps}"] = holds
    recorded: dict[str, object] = {
        f"smallest_n_with_y_at_least_{EPICENTER}": first_above,
        "y": {str(n): v for n, v in y.items()},
    }
    for (low, high), band in bands.items():
        recorded[f"max_abs_y_minus_{EPICENTER}_for_n_in_{low}_{high}"] = band
    recorded.update(
        {
            "ordinate_increasing_1_1024": increasing,
            "limit_exp_minus_half": math.exp(-0.5),
            "max_abs_second_derivative_at_theta_i": _second_derivative_residue(),
            "facts": facts,
        }
    )
    return _measurement(
        recorded,
        y=y,
        bands=tuple(bands.values()),
        threshold_holds=threshold_holds,
        ordinate_holds=ordinate_holds,
        band_holds=band_holds,
    )


def measure_formula3_error() -> dict:
    """C4: formula (3)'s (scaled-schlick's) error for every n in 1..256."""
    errors = np.array(_error_sweep("scaled-schlick"))
    above = [n for n, e in zip(PAPER_N, errors) if e > FORMULA3_MAX_ERROR]
    recorded = {
        "max_relative_error": float(errors.max()),
        "at_n": int(np.argmax(errors)) + 1,
        "max_relative_error_at_n": _at(errors),
        f"n_above_{100 * FORMULA3_MAX_ERROR:g}_percent": [above[0], above[-1]] if above else [],
    }
    return _measurement(recorded, n_above_bound=above)


def measure_formula4_error() -> dict:
    """C5: formula (4)'s (pow2-schlick's) error, by the default policy and with j fixed."""
    policy = np.array(_error_sweep("pow2-schlick"))
    n_array = np.array(PAPER_N)
    fixed = {}
    for j in range(MAX_SQUARINGS + 1):
        errors = np.array(_error_sweep("pow2-schlick", j))
        with_a_at_most_n = n_array >= 2**j
        fixed[str(j)] = {
            "max_over_1_256": float(errors.max()),
            "at_n": int(n_array[np.argmax(errors)]),
            "max_over_n_at_least_a": float(errors[with_a_at_most_n].max()),
            "at_256": float(errors[-1]),
        }
    recorded = {
        "default_policy_max_relative_error": float(policy.max()),
        "default_policy_at_n": int(np.argmax(policy)) + 1,
        "fixed_squarings": fixed,
    }
    return _measurement(
        recorded,
        worst_fixed=max(v["max_over_1_256"] for v in fixed.values()),
        target_error=DEFAULT_TARGET_ERROR,
    )


def measure_max_a_and_operations() -> dict:
    """C6: the largest a each policy picks, and the operations at a = 32."""
    policy = _policy_squarings(DEFAULT_TARGET_ERROR)
    # The rule that always takes the most accurate j <= 5 (a target no fit can meet).
    least_error = _policy_squarings(1e-300)
    recorded = {
        "default_policy_max_a": 2 ** max(policy),
        "default_policy_a_counts": {str(2**j): policy.count(j) for j in sorted(set(policy))},
        "least_error_policy_max_a": 2 ** max(least_error),
        f"least_error_policy_n_with_a_{MAX_A}": sum(1 for j in least_error if j == MAX_SQUARINGS),
        f"operation_counts_a_{MAX_A}": operation_counts(
            "pow2-schlick", 256, squarings=MAX_SQUARINGS
        ),
        "operation_counts_default_policy_n_256": operation_counts("pow2-schlick", 256),
    }
    return _measurement(
        recorded,
        default_policy_max_squarings=max(policy),
        first_n_at_max_a=next(n for n, j in zip(PAPER_N, policy) if j == max(policy)),
        default_policy_max_error=max(_error_sweep("pow2-schlick")),
        target_error=DEFAULT_TARGET_ERROR,
        exponents=len(PAPER_N),
    )


def _ratio_range(numerator, denominator) -> dict:
    """Ratios where the denominator is not an exact fit; the exact n are listed apart."""
    ratios, exact_n = {}, []
    for n, top, bottom in zip(PAPER_N, numerator, denominator):
        if n == 1:
            continue  # Schlick is exact at n = 1 too: 0 / 0
        if bottom <= EXACT_ERROR:
            exact_n.append(n)
            continue
        ratios[n] = top / bottom
    values = np.array(list(ratios.values()))
    keys = list(ratios)
    return {
        "min": float(values.min()),
        "min_at_n": int(keys[int(np.argmin(values))]),
        "max": float(values.max()),
        "max_at_n": int(keys[int(np.argmax(values))]),
        "median": float(np.median(values)),
        "at_n": {str(n): ratios[n] for n in REPORTED_N if n in ratios},
        "exact_n": exact_n,
    }


def measure_ratio_to_schlick() -> dict:
    """C7: Schlick's error over formula (3)'s and over formula (4)'s, for n in 2..256."""
    schlick = _error_sweep("schlick")
    recorded = {
        "scaled-schlick": _ratio_range(schlick, _error_sweep("scaled-schlick")),
        "pow2-schlick": _ratio_range(schlick, _error_sweep("pow2-schlick")),
    }
    return _measurement(recorded, schlick_at_n_high=schlick[-1])


def measure_table_size() -> dict:
    """C8: the table sizes of :func:`specshade.analysis.lutsize.lut_size_analysis`."""
    analysis = lut_size_analysis()
    by_key = {(r["interpolation"], r["target_error"]): r for r in analysis["requirements"]}
    recorded = {
        "requirements": analysis["requirements"],
        "at_paper_bound": analysis["at_paper_bound"],
        "bytes_nearest_1_255": by_key[("nearest", DEFAULT_TARGET_ERROR)]["bytes"],
        "bytes_linear_1_255": by_key[("linear", DEFAULT_TARGET_ERROR)]["bytes"],
    }
    return _measurement(recorded, target_error=DEFAULT_TARGET_ERROR)


class _NamedOpCounter(OpCounter):
    """An :class:`OpCounter` that also keeps the names of the transcendental functions."""

    __slots__ = ("names",)

    def __init__(self, value: float = 0.5, tally=None, names=None):
        super().__init__(value, tally)
        self.names = names if names is not None else []

    def _derive(self, value, kind):
        self.tally[kind] += 1
        return _NamedOpCounter(value, self.tally, self.names)

    def __array_ufunc__(self, ufunc, method, *inputs, **kwargs):
        result = super().__array_ufunc__(ufunc, method, *inputs, **kwargs)
        if result is NotImplemented:
            return result
        if UFUNC_KINDS.get(ufunc.__name__) == "transcendentals":
            self.names.append(ufunc.__name__)
        return _NamedOpCounter(result.value, result.tally, self.names)


def transcendental_functions(method: str, n, t: float = 0.9, **options) -> list[str]:
    """Names of the transcendental functions one evaluation of ``method`` calls, in order.

    Examples
    --------
    >>> transcendental_functions("power-angle", 64)
    ['arccos', 'cos']
    >>> transcendental_functions("pow2-schlick", 64)
    []
    """
    prepared = prepare(method, n, **options)
    counter = _NamedOpCounter(t)
    prepared.formula(counter, *prepared.args)
    return list(counter.names)


def measure_power_angle_functions() -> dict:
    """C9: the operations and transcendental functions of power-angle, and of the others."""
    recorded = {
        "operation_counts": {str(n): operation_counts("power-angle", n) for n in POWER_ANGLE_N},
        "transcendental_functions": {
            str(n): transcendental_functions("power-angle", n) for n in POWER_ANGLE_N
        },
        "other_methods": {
            method: transcendental_functions(method, 64)
            for method in method_names()
            if method != "power-angle"
        },
    }
    return _measurement(recorded)


def lyon_error_profile(n: float, k: int = 2, inner: float = 0.9, floor: float = 0.01) -> dict:
    r"""Lyon's relative error in three zones of the lobe.

    ``inner``: $t^n \in [0.9, 1]$ (near the peak); ``edge``: at $t^n = 0.6$, the
    epicenter's edge; ``periphery``: $t^n \in [0.01, 0.6)$, where the lobe still shows.
    """
    levels = {
        "inner": np.linspace(inner, 1.0, 2001),
        "epicenter": np.linspace(EPICENTER, 1.0, 4001),
        "periphery": np.linspace(floor, EPICENTER, 4001)[:-1],
    }
    errors = {}
    for zone, lobe_levels in levels.items():
        t = lobe_levels ** (1.0 / n)
        errors[zone] = float(
            np.max(np.abs(specular(t, n, method="lyon", squarings=k) / t**n - 1.0))
        )
    t_edge = np.array(EPICENTER ** (1.0 / n))
    edge = float(abs(specular(t_edge, n, method="lyon", squarings=k) / EPICENTER - 1.0))
    outside = periphery("lyon", n, EPICENTER, squarings=k)
    zero_at = outside["zero_at_t"]
    return {
        "n": float(n),
        "inner_max_relative_error": errors["inner"],
        "epicenter_max_relative_error": errors["epicenter"],
        "edge_relative_error": edge,
        "periphery_max_relative_error": errors["periphery"],
        "periphery_max_abs_error": outside["max_abs_error"],
        "zero_where_exact_is": None if zero_at is None else float(zero_at**n),
    }


def measure_lyon_zones() -> dict:
    """C10: Lyon's error near the peak, at the epicenter's edge and in the periphery."""
    return _measurement({"profiles": [lyon_error_profile(n) for n in LYON_N]})
