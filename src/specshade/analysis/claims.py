r"""The source paper's claims, each measured now and set beside what the paper says.

:func:`evaluate_claims` returns one record per claim, C1 to C10:

``id``, ``claim``
    The claim, in the paper's words as far as the extracted text allows.
``paper_value``
    What the paper says (text or number).
``measured_value``
    What specshade measures, computed by calling the library (never typed in).
``verdict``
    ``"reproduced"``, ``"differs"`` (``detail`` says by how much) or ``"cannot be checked"``.
``detail``
    The numbers behind the verdict.

Every error figure is the maximum relative error $\max |f(t)/t^n - 1|$ on the epicenter
$t^n \in [0.6, 1]$, as in the paper. Formulas (3) and (4) are specshade's reconstructions
(``scaled-schlick`` and ``pow2-schlick``), so a claim about them is checked against the
reconstruction, and says so.

References
----------
The source paper (see the project's notes on it); Schlick (1994); Lyon (1993).
"""

from __future__ import annotations

import math
from functools import lru_cache
from pathlib import Path

import numpy as np

from .._files import write_json
from .._ops import UFUNC_KINDS, OpCounter
from ..fitting import fit
from ..lobes import method_names, prepare, specular
from ..lobes.pow2_schlick import DEFAULT_TARGET_ERROR
from .inflection import inflection_ordinate, inflection_point, smallest_n_with_ordinate_at_least
from .lutsize import PAPER_BOUND_BYTES, lut_size_analysis
from .metrics import periphery
from .opcount import operation_counts

__all__ = [
    "CLAIM_IDS",
    "PAPER_N",
    "VERDICTS",
    "evaluate_claims",
    "transcendental_functions",
    "write_claims_json",
]

PAPER_N = tuple(range(1, 257))  # the paper's range of exponents
REPORTED_N = (2, 8, 32, 128, 256)
EPICENTER = 0.6
MAX_SQUARINGS = 5
CLAIM_IDS = tuple(f"C{i}" for i in range(1, 11))
# Below this a fitted error is float rounding: the method is exact at that n (n = 2^j).
EXACT_ERROR = 1e-12

REPRODUCED = "reproduced"
DIFFERS = "differs"
CANNOT_BE_CHECKED = "cannot be checked"
VERDICTS = (REPRODUCED, DIFFERS, CANNOT_BE_CHECKED)


def _percent(value: float, digits: int = 2) -> str:
    return f"{100.0 * value:.{digits}f} %"


def _record(claim_id, claim, paper_value, measured_value, verdict, detail, summary) -> dict:
    return {
        "id": claim_id,
        "claim": claim,
        "paper_value": paper_value,
        "measured_value": measured_value,
        "measured_summary": summary,
        "verdict": verdict,
        "detail": detail,
    }


@lru_cache(maxsize=None)
def _error_sweep(method: str, squarings: int | None = None) -> tuple[float, ...]:
    """Max relative error on the epicenter of ``method`` for every n in 1..256."""
    options = {} if squarings is None else {"squarings": squarings}
    return tuple(fit(method, n, EPICENTER, **options).max_relative_error for n in PAPER_N)


@lru_cache(maxsize=None)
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


def _at(sweep, n_values=REPORTED_N) -> dict:
    return {str(n): sweep[n - 1] for n in n_values}


def claim_schlick_error_grows() -> dict:
    """C1: Schlick's maximum relative error on the epicenter grows with n."""
    errors = np.array(_error_sweep("schlick"))
    steps = np.diff(errors)
    grows = bool(np.all(steps > 0.0))
    measured = {
        "max_relative_error_at_n": _at(errors),
        "strictly_increasing_over_1_256": grows,
        "smallest_step": float(steps.min()),
    }
    detail = (
        "Schlick's max relative error on t^n in [0.6, 1]: "
        + ", ".join(f"n = {n}: {_percent(errors[n - 1])}" for n in REPORTED_N)
        + (
            f"; it rises at every step from n = 1 ({_percent(errors[0])}) to 256 "
            f"(smallest step {steps.min():.2e})."
            if grows
            else f"; it is not monotone: it falls from n = {int(np.argmin(steps)) + 1} to "
            f"{int(np.argmin(steps)) + 2} by {-steps.min():.2e}."
        )
    )
    return _record(
        "C1",
        "Schlick's maximum relative error on the epicenter grows with n (Fig. 3).",
        "grows with n (Fig. 3, n in [1, 256])",
        measured,
        REPRODUCED if grows else DIFFERS,
        detail,
        summary=f"{_percent(errors[1])} (n = 2) to {_percent(errors[-1])} (n = 256), "
        + ("increasing" if grows else "not monotone"),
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


def claim_taylor_rises() -> dict:
    """C2: the truncated Taylor series rises again past some angle (Fig. 1)."""
    n_values = (1, 2, 4, 8, 16, 64, 256)
    rises = [taylor_rise(n) for n in n_values]
    rising_n = [int(r["n"]) for r in rises if r["rises_after_minimum"]]
    all_but_one = rising_n == list(n_values[1:])
    parts = [
        f"n = {int(r['n'])}: minimum {r['min_value']:.3f} at {r['min_angle_deg']:.1f} deg, "
        f"{r['value_at_90_deg']:.3f} at 90 deg"
        for r in rises
        if r["rises_after_minimum"]
    ]
    n1 = rises[0]
    detail = (
        "3-term series 1 - n u/2 + n(3n-2) u^2/24 in u = theta^2, minimum at "
        "theta* = sqrt(6/(3n-2)); past it the series rises (clamped at 1): "
        + "; ".join(parts)
        + f". For n = 1 the minimum lies at {n1['min_angle_deg']:.0f} deg, beyond 90 deg, "
        "so there it does not rise inside the lobe."
    )
    return _record(
        "C2",
        "The truncated Taylor series of cos^n in the angle rises again past some angle "
        "instead of decaying (Fig. 1).",
        "rises past some angle (Fig. 1)",
        {"by_n": rises, "rising_n": rising_n},
        REPRODUCED if all_but_one else DIFFERS,
        detail,
        summary="rises past theta* = sqrt(6/(3n-2)) for n = "
        + ", ".join(map(str, rising_n))
        + f"; e.g. n = 16: minimum {rises[4]['min_value']:.3f} "
        f"at {rises[4]['min_angle_deg']:.1f} deg",
    )


def claim_inflection() -> dict:
    """C3: the inflection point and the choice of 0.6 for the epicenter's edge."""
    n_all = np.arange(1, 1025)
    ordinate = inflection_ordinate(n_all)
    increasing = bool(np.all(np.diff(ordinate) > 0.0))
    # The second derivative n cos^(n-2) ((n-1) sin^2 - cos^2) must vanish at theta_i.
    worst_second_derivative = 0.0
    for n in (2, 6, 10, 23, 64, 256):
        theta, _ = inflection_point(n)
        value = n * math.cos(theta) ** (n - 2) * (
            (n - 1) * math.sin(theta) ** 2 - math.cos(theta) ** 2
        )
        worst_second_derivative = max(worst_second_derivative, abs(value))
    first_above = smallest_n_with_ordinate_at_least(0.6)
    y = {n: float(inflection_ordinate(n)) for n in (6, 10, 23, 24)}
    band_10_23 = float(np.max(np.abs(inflection_ordinate(np.arange(10, 23)) - 0.6)))
    band_6_10 = float(np.max(np.abs(inflection_ordinate(np.arange(6, 10)) - 0.6)))
    limit = math.exp(-0.5)
    facts = {
        "ordinate_increasing": increasing,
        "threshold_23": first_above == 23,
        "y10_is_0.59": round(y[10], 2) == 0.59,
        "y6_is_0.57": round(y[6], 2) == 0.57,
        "band_10_23_within_0.01": band_10_23 <= 0.01,
        "band_6_10_within_0.03": band_6_10 <= 0.03,
    }
    measured = {
        "smallest_n_with_y_at_least_0.6": first_above,
        "y": {str(n): v for n, v in y.items()},
        "max_abs_y_minus_0.6_for_n_in_10_23": band_10_23,
        "max_abs_y_minus_0.6_for_n_in_6_10": band_6_10,
        "ordinate_increasing_1_1024": increasing,
        "limit_exp_minus_half": limit,
        "max_abs_second_derivative_at_theta_i": worst_second_derivative,
        "facts": facts,
    }
    misses = [name for name, holds in facts.items() if not holds]

    def verdict_of(holds: bool) -> str:
        return "agrees" if holds else "differs"

    threshold = (
        f"y > 0.6 first at n = {first_above}"
        + (
            ""
            if facts["threshold_23"]
            else f", not 23: y(23) = {y[23]:.5f} is {0.6 - y[23]:.5f} short of 0.6 "
            f"(y(24) = {y[24]:.5f})"
        )
    )
    detail = (
        f"theta_i = arctan(1/sqrt(n-1)) zeroes the second derivative (largest residue "
        f"{worst_second_derivative:.1e}); y(n) = ((n-1)/n)^(n/2) "
        + ("rises" if increasing else "does NOT rise everywhere")
        + f" with n towards e^(-1/2) = {limit:.4f}. {threshold}. "
        f"y(10) = {y[10]:.4f} (paper 0.59, {verdict_of(facts['y10_is_0.59'])}); "
        f"y(6) = {y[6]:.4f} (paper 0.57, {verdict_of(facts['y6_is_0.57'])}: "
        f"{y[6] - 0.57:+.4f}). max |y - 0.6| is {band_10_23:.4f} for n in [10, 23) "
        f"(paper's eps 0.01 {'holds' if facts['band_10_23_within_0.01'] else 'fails'}) and "
        f"{band_6_10:.4f} for n in [6, 10) "
        f"(paper's eps 0.03 {'holds' if facts['band_6_10_within_0.03'] else 'fails'})."
    )
    return _record(
        "C3",
        "theta_i = arctan(1/sqrt(n-1)); y(n) = ((n-1)/n)^(n/2) increases with n; y > 0.6 "
        "for n >= 23, y(10) ~ 0.59, y(6) ~ 0.57; |y - 0.6| <= 0.01 for n in [10, 23) "
        "and <= 0.03 for n in [6, 10) (Fig. 4).",
        "y > 0.6 for n >= 23; y(10) ~ 0.59; y(6) ~ 0.57; eps 0.01 on [10, 23), 0.03 on [6, 10)",
        measured,
        REPRODUCED if not misses else DIFFERS,
        detail,
        summary=f"y > 0.6 from n = {first_above}; y(23) = {y[23]:.4f}, y(10) = {y[10]:.4f}, "
        f"y(6) = {y[6]:.4f}; band maxima {band_10_23:.4f}, {band_6_10:.4f}",
    )


def claim_formula3_bound() -> dict:
    """C4: formula (3) keeps the maximum relative error within 2 %."""
    errors = np.array(_error_sweep("scaled-schlick"))
    worst = float(errors.max())
    worst_n = int(np.argmax(errors)) + 1
    above = [n for n, e in zip(PAPER_N, errors) if e > 0.02]
    bound = 0.02
    measured = {
        "max_relative_error": worst,
        "at_n": worst_n,
        "max_relative_error_at_n": _at(errors),
        "n_above_2_percent": [above[0], above[-1]] if above else [],
    }
    if worst <= bound:
        verdict = REPRODUCED
        detail = f"largest error {_percent(worst, 3)} at n = {worst_n}, within 2 %."
    else:
        verdict = DIFFERS
        detail = (
            f"reconstruction t/(a - a t + t) with the minimax a: largest error "
            f"{_percent(worst, 3)} at n = {worst_n}, {100 * (worst - bound):.3f} percentage "
            f"points ({100 * (worst / bound - 1):.1f} % relative) above 2 %; it exceeds 2 % "
            f"for n = {above[0]}..{above[-1]} and tends to about {_percent(worst, 1)} for "
            f"large n. Errors: "
            + ", ".join(f"n = {n}: {_percent(errors[n - 1], 3)}" for n in REPORTED_N)
            + "."
        )
    return _record(
        "C4",
        "Formula (3) (reconstructed: scaled-schlick, t/(a - a t + t) with fitted a) has a "
        "maximum relative error of at most 2 % for n in [1, 256].",
        0.02,
        measured,
        verdict,
        detail,
        summary=f"{_percent(worst, 3)} (n = {worst_n})",
    )


def claim_formula4_bound() -> dict:
    """C5: formula (4) keeps the maximum relative error within 3.2 %."""
    policy = np.array(_error_sweep("pow2-schlick"))
    by_j = {j: np.array(_error_sweep("pow2-schlick", j)) for j in range(MAX_SQUARINGS + 1)}
    n_array = np.array(PAPER_N)
    fixed = {}
    for j, errors in by_j.items():
        with_a_at_most_n = n_array >= 2**j
        fixed[str(j)] = {
            "max_over_1_256": float(errors.max()),
            "at_n": int(n_array[np.argmax(errors)]),
            "max_over_n_at_least_a": float(errors[with_a_at_most_n].max()),
            "at_256": float(errors[-1]),
        }
    worst = float(policy.max())
    worst_fixed = max(v["max_over_1_256"] for v in fixed.values())
    bound = 0.032
    measured = {
        "default_policy_max_relative_error": worst,
        "default_policy_at_n": int(np.argmax(policy)) + 1,
        "fixed_squarings": fixed,
    }
    near = abs(worst - bound) <= 0.002
    detail = (
        f"reconstruction (t/(k - k t + t))^(2^j), minimax k: with the default policy "
        f"(target 1/255, j <= 5) the largest error over n = 1..256 is {_percent(worst, 3)} "
        f"(n = {measured['default_policy_at_n']}), "
        + (
            f"about {bound / worst:.0f} times below 3.2 %"
            if worst < bound
            else f"{100 * (worst - bound):.2f} percentage points above 3.2 %"
        )
        + ". With j fixed: "
        + "; ".join(
            f"j = {j}: {_percent(v['max_over_1_256'], 2)} (at n = {v['at_n']}), "
            f"{_percent(v['max_over_n_at_least_a'], 2)} for n >= 2^j"
            for j, v in fixed.items()
        )
        + f". The largest error of any fixed j is {_percent(worst_fixed, 2)}"
        + (", still below 3.2 %" if worst_fixed < bound else "")
        + "; the 3.2 % figure is "
        + ("close to" if near else "not reproduced by")
        + " the reconstruction, whose rule for a is specshade's own."
    )
    return _record(
        "C5",
        "Formula (4) (reconstructed: pow2-schlick, (t/(k - k t + t))^(2^j)) has a maximum "
        "relative error of at most 3.2 %.",
        bound,
        measured,
        REPRODUCED if near else DIFFERS,
        detail,
        summary=f"{_percent(worst, 3)} (default policy); fixed j: "
        + ", ".join(f"{_percent(v['max_over_1_256'], 2)}" for v in fixed.values()),
    )


def claim_max_a_and_multiplications() -> dict:
    """C6: max(a) = 32 for n <= 256, and six multiplications in the worst case."""
    policy = _policy_squarings(DEFAULT_TARGET_ERROR)
    # The rule that always takes the most accurate j <= 5 (a target no fit can meet).
    least_error = _policy_squarings(1e-300)
    max_a_policy = 2 ** max(policy)
    max_a_least_error = 2 ** max(least_error)
    counts_worst = operation_counts("pow2-schlick", 256, squarings=MAX_SQUARINGS)
    counts_policy = operation_counts("pow2-schlick", 256)
    six_multiplications = counts_worst["multiplications"] == 6 and counts_worst["divisions"] == 1
    measured = {
        "default_policy_max_a": max_a_policy,
        "default_policy_a_counts": {
            str(2**j): policy.count(j) for j in sorted(set(policy))
        },
        "least_error_policy_max_a": max_a_least_error,
        "least_error_policy_n_with_a_32": sum(1 for j in least_error if j == 5),
        "operation_counts_a_32": counts_worst,
        "operation_counts_default_policy_n_256": counts_policy,
    }
    first_needing = next(n for n, j in zip(PAPER_N, policy) if j == max(policy))
    target_met_everywhere = max(_error_sweep("pow2-schlick")) <= DEFAULT_TARGET_ERROR
    detail = (
        f"operation counts at a = 32 (5 squarings): {counts_worst['multiplications']} "
        f"multiplications, {counts_worst['divisions']} division, {counts_worst['additions']} "
        "addition: the paper's six multiplications "
        + ("reproduced" if six_multiplications else "NOT reproduced")
        + f". The default policy (smallest j whose error is <= 1/255, j <= 5) takes at most "
        f"a = {max_a_policy} (first at n = {first_needing})"
        + (
            f": the 1/255 target is met with at most {max(policy)} squarings for every "
            "n <= 256"
            if target_met_everywhere
            else ": some n miss the 1/255 target even with 5 squarings"
        )
        + f", so its worst case costs {counts_policy['multiplications']} multiplications. "
        f"Choosing instead the most accurate j <= 5 gives max(a) = {max_a_least_error} "
        f"({measured['least_error_policy_n_with_a_32']} of 256 exponents take a = 32)."
    )
    reproduced = six_multiplications and max_a_policy == 32
    return _record(
        "C6",
        "For n in [1, 256], max(a) = 32 (Fig. 7); formula (4) then needs six "
        "multiplications in the worst case.",
        "max(a) = 32; 6 multiplications",
        measured,
        REPRODUCED if reproduced else DIFFERS,
        detail,
        summary=f"max(a) = {max_a_policy} (default policy), {max_a_least_error} (least error); "
        f"{counts_worst['multiplications']} mult. + {counts_worst['divisions']} div. at a = 32",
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


def claim_lower_than_schlick() -> dict:
    """C7: the new formula's relative error is 7 to 8 times lower than Schlick's."""
    schlick = _error_sweep("schlick")
    formula3 = _ratio_range(schlick, _error_sweep("scaled-schlick"))
    formula4 = _ratio_range(schlick, _error_sweep("pow2-schlick"))

    def in_band(ratios: dict) -> bool:
        return 7.0 <= ratios["min"] and ratios["max"] <= 8.0

    measured = {"scaled-schlick": formula3, "pow2-schlick": formula4}
    schlick_256 = schlick[-1]
    detail = (
        f"Schlick's error / formula (3)'s: {formula3['min']:.2f} to {formula3['max']:.2f} "
        f"over n = 2..256 (median {formula3['median']:.2f}); Schlick's / formula (4)'s "
        f"(default policy): {formula4['min']:.1f} (n = {formula4['min_at_n']}) to "
        f"{formula4['max']:.3g} (n = {formula4['max_at_n']}), median "
        f"{formula4['median']:.1f}"
        + (
            f", formula (4) being exact at n = {', '.join(map(str, formula4['exact_n']))}"
            if formula4["exact_n"]
            else ""
        )
        + f". Formula (3) gains {formula3['min']:.1f}-{formula3['max']:.1f}x and formula (4) "
        f"{formula4['min']:.0f}x or more: "
        + ("one of them" if in_band(formula3) or in_band(formula4) else "neither")
        + " lies in 7-8. "
        f"For comparison, the paper's own bounds set against Schlick's "
        f"{_percent(schlick_256)} at n = 256 give ratios of {schlick_256 / 0.02:.1f} (2 %) "
        f"and {schlick_256 / 0.032:.1f} (3.2 %)."
    )
    return _record(
        "C7",
        "The new formula's relative error is 7 to 8 times lower than Schlick's.",
        "7-8 times lower",
        measured,
        REPRODUCED if in_band(formula3) or in_band(formula4) else DIFFERS,
        detail,
        summary=f"formula (3): {formula3['min']:.2f}-{formula3['max']:.2f}x; formula (4): "
        f"{formula4['min']:.1f}-{formula4['max']:.1f}x",
    )


def claim_lut_size() -> dict:
    """C8: 2-D tables of t^n for n in [1, 256] take more than 8 MB."""
    analysis = lut_size_analysis()
    by_key = {(r["interpolation"], r["target_error"]): r for r in analysis["requirements"]}
    nearest = [r for r in analysis["requirements"] if r["interpolation"] == "nearest"]
    linear = [r for r in analysis["requirements"] if r["interpolation"] == "linear"]
    nearest_exceeds = all(r["bytes"] > PAPER_BOUND_BYTES for r in nearest)
    linear_exceeds = all(r["bytes"] > PAPER_BOUND_BYTES for r in linear)

    def target_text(r) -> str:
        target = r["target_error"]
        return "1/255" if math.isclose(target, 1 / 255) else _percent(target, 0)

    def describe(r) -> str:
        return (
            f"{r['interpolation']}, error <= {target_text(r)}: {r['samples']} samples per row, "
            f"{r['mebibytes']:.2f} MiB"
        )

    at_bound = analysis["at_paper_bound"]
    detail = (
        "float32 table, 256 rows (n = 1..256) by S uniformly spaced t, worst row n = 256: "
        + "; ".join(describe(r) for r in analysis["requirements"])
        + f". A table of exactly 8 MiB ({at_bound['samples']} samples) reaches "
        f"{_percent(at_bound['max_relative_error']['nearest'])} with the nearest sample and "
        f"{_percent(at_bound['max_relative_error']['linear'], 3)} with linear interpolation. "
        + (
            "So the paper's 8 MB holds for tables read by nearest sample (values stored and "
            "read back as they are); with linear interpolation between samples "
            f"{min(r['mebibytes'] for r in linear):.2f}-{max(r['mebibytes'] for r in linear):.2f}"
            " MiB suffice."
            if nearest_exceeds and not linear_exceeds
            else f"More than 8 MiB is needed with the nearest sample: {nearest_exceeds}; "
            f"with linear interpolation: {linear_exceeds}."
        )
    )
    return _record(
        "C8",
        "A 2-D lookup table of the distribution function for n in [1, 256] needs more than "
        "8 MB.",
        "> 8 MB",
        {
            "requirements": analysis["requirements"],
            "at_paper_bound": at_bound,
            "bytes_nearest_1_255": by_key[("nearest", DEFAULT_TARGET_ERROR)]["bytes"],
            "bytes_linear_1_255": by_key[("linear", DEFAULT_TARGET_ERROR)]["bytes"],
        },
        REPRODUCED if nearest_exceeds else DIFFERS,
        detail,
        summary=", ".join(
            f"{r['interpolation']} {target_text(r)}: {r['mebibytes']:.2f} MiB"
            for r in analysis["requirements"]
        ),
    )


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


def claim_power_angle_needs_arccos() -> dict:
    """C9: the power-angle method of reference [4] needs the angle, an arccos."""
    n_values = (2, 16, 64, 256)
    counts = {str(n): operation_counts("power-angle", n) for n in n_values}
    names = {str(n): transcendental_functions("power-angle", n) for n in n_values}
    others = {
        method: transcendental_functions(method, 64)
        for method in method_names()
        if method != "power-angle"
    }
    needs_arccos = all("arccos" in v for v in names.values())
    detail = (
        "power-angle cos^k(theta sqrt(n/k)) calls "
        + ", ".join(sorted(set(sum(names.values(), []))))
        + " per pixel ("
        + ", ".join(f"n = {n}: {c['transcendentals']}" for n, c in counts.items())
        + f" transcendentals, besides {counts['64']['multiplications']} multiplications at "
        "n = 64). Other methods that need the angle: "
        + ", ".join(f"{m} ({', '.join(v)})" for m, v in others.items() if "arccos" in v)
        + "; formulas (3) and (4) use none ("
        + ", ".join(f"{m}: {len(others[m])}" for m in ("scaled-schlick", "pow2-schlick"))
        + ")."
    )
    return _record(
        "C9",
        "The power-angle method cos^k(theta sqrt(n/k)) of reference [4] needs the angle, "
        "that is an arccos.",
        "needs arccos",
        {"operation_counts": counts, "transcendental_functions": names, "other_methods": others},
        REPRODUCED if needs_arccos else DIFFERS,
        detail,
        summary="power-angle calls " + ", ".join(names["64"]),
    )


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
        errors[zone] = float(np.max(np.abs(specular(t, n, method="lyon", k=k) / t**n - 1.0)))
    t_edge = np.array(EPICENTER ** (1.0 / n))
    edge = float(abs(specular(t_edge, n, method="lyon", k=k) / EPICENTER - 1.0))
    outside = periphery("lyon", n, EPICENTER, k=k)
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


def claim_lyon_near_peak_only() -> dict:
    """C10: Lyon's method is accurate only for small angles."""
    n_values = (8, 16, 64, 256)  # n = 4 is exact with k = 2
    profiles = [lyon_error_profile(n) for n in n_values]
    ordered = all(
        p["inner_max_relative_error"]
        < p["edge_relative_error"]
        < p["periphery_max_relative_error"]
        for p in profiles
    )
    detail = (
        "Lyon (k = 2), max |relative error| near the peak (t^n >= 0.9) / at the epicenter's "
        "edge (t^n = 0.6) / in the periphery (0.01 <= t^n < 0.6): "
        + "; ".join(
            f"n = {int(p['n'])}: {_percent(p['inner_max_relative_error'])} / "
            f"{_percent(p['edge_relative_error'])} / "
            f"{_percent(p['periphery_max_relative_error'], 0)}"
            + (
                f" (0 where t^n = {p['zero_where_exact_is']:.3f})"
                if p["zero_where_exact_is"] is not None
                else ""
            )
            for p in profiles
        )
        + (
            ". The error grows away from the peak at every n checked."
            if ordered
            else ". The error does NOT grow away from the peak at every n checked."
        )
    )
    return _record(
        "C10",
        "Lyon's chord-length method is accurate only for small angles (near the peak).",
        "accurate only near the peak",
        {"profiles": profiles},
        REPRODUCED if ordered else DIFFERS,
        detail,
        summary=", ".join(
            f"n = {int(p['n'])}: {_percent(p['inner_max_relative_error'])} / "
            f"{_percent(p['edge_relative_error'])} / "
            f"{_percent(p['periphery_max_relative_error'], 0)}"
            for p in profiles
        ) + " (inner / edge / periphery)",
    )


CLAIMS = (
    claim_schlick_error_grows,
    claim_taylor_rises,
    claim_inflection,
    claim_formula3_bound,
    claim_formula4_bound,
    claim_max_a_and_multiplications,
    claim_lower_than_schlick,
    claim_lut_size,
    claim_power_angle_needs_arccos,
    claim_lyon_near_peak_only,
)


def evaluate_claims() -> list[dict]:
    """Measure every claim of the paper now.

    Returns
    -------
    list of dict
        One record per claim, C1 to C10, with the keys described in the module docstring,
        plus ``measured_summary``: our headline value in a few words.
    """
    # The sweeps are shared by several claims within one evaluation, never across two.
    _error_sweep.cache_clear()
    _policy_squarings.cache_clear()
    return [claim() for claim in CLAIMS]


def write_claims_json(path, claims: list[dict] | None = None) -> Path:
    """Write the claims as a JSON list, atomically (:mod:`specshade._files`).

    Parameters
    ----------
    path
        The JSON file; its directory is created if missing.
    claims
        Records from :func:`evaluate_claims`; measured now when not given.

    Returns
    -------
    pathlib.Path
        ``path``.
    """
    return write_json(path, claims if claims is not None else evaluate_claims())
