r"""The wording of the paper's claims: each measurement set beside the paper's facts.

One function per claim, ``describe_*``, takes what the matching ``measure_*`` of
:mod:`specshade.analysis.claims_measure` returned and gives ``verdict``, ``detail`` and
``summary``. The paper's numbers come from :mod:`specshade.analysis.paper`. The arithmetic
here only sets a measured number against one of them (how far above a bound, how many times
below it) or picks the extremes of a measured list. Nothing here calls the library, so every
verdict can be checked on numbers made up for the purpose.
"""

from __future__ import annotations

import math
from itertools import chain

from .claims_measure import MAX_SQUARINGS
from .lutsize import TABLE_ROWS
from .paper import (
    EPICENTER,
    FORMULA3_MAX_ERROR,
    FORMULA4_MAX_ERROR,
    INFLECTION_BANDS,
    INFLECTION_ORDINATES,
    INFLECTION_THRESHOLD_N,
    MAX_A,
    N_HIGH,
    N_LOW,
    PAPER_BOUND_BYTES,
    PAPER_BOUND_MIB,
    SCHLICK_RATIO_BAND,
    WORST_CASE_MULTIPLICATIONS,
)

__all__ = [
    "CANNOT_BE_CHECKED",
    "DIFFERS",
    "REPRODUCED",
    "VERDICTS",
    "describe_formula3_error",
    "describe_formula4_error",
    "describe_inflection",
    "describe_lyon_zones",
    "describe_max_a_and_operations",
    "describe_power_angle_functions",
    "describe_ratio_to_schlick",
    "describe_schlick_error_growth",
    "describe_table_size",
    "describe_taylor_rises",
]

REPRODUCED = "reproduced"
DIFFERS = "differs"
CANNOT_BE_CHECKED = "cannot be checked"
VERDICTS = (REPRODUCED, DIFFERS, CANNOT_BE_CHECKED)
# Formula (4)'s 3.2 % counts as reproduced within this much of it (specshade's tolerance).
NEAR_FORMULA4_BOUND = 0.002
TAYLOR_EXAMPLE_N = 16  # the exponent C2's summary names


def _percent(value: float, digits: int = 2) -> str:
    return f"{100.0 * value:.{digits}f} %"


def _bound(value: float) -> str:
    """A bound of the paper as the paper writes it: 0.032 is "3.2 %"."""
    return f"{100 * value:g} %"


def _target(target: float) -> str:
    return "1/255" if math.isclose(target, 1 / 255) else _percent(target, 0)


def _wording(verdict: str, detail: str, summary: str) -> dict:
    return {"verdict": verdict, "detail": detail, "summary": summary}


def describe_schlick_error_growth(measurement: dict) -> dict:
    """C1: Schlick's error grows with n."""
    recorded, supporting = measurement["recorded"], measurement["supporting"]
    at_n = recorded["max_relative_error_at_n"]
    grows = recorded["strictly_increasing_over_1_256"]
    smallest_step = recorded["smallest_step"]
    fall_from = supporting["smallest_step_from_n"]
    detail = (
        f"Schlick's max relative error on t^n in [{EPICENTER}, 1]: "
        + ", ".join(f"n = {n}: {_percent(error)}" for n, error in at_n.items())
        + (
            f"; it rises at every step from n = {N_LOW} ({_percent(supporting['first_error'])}) "
            f"to {N_HIGH} (smallest step {smallest_step:.2e})."
            if grows
            else f"; it is not monotone: it falls from n = {fall_from} to "
            f"{fall_from + 1} by {-smallest_step:.2e}."
        )
    )
    first, last = next(iter(at_n)), list(at_n)[-1]
    return _wording(
        REPRODUCED if grows else DIFFERS,
        detail,
        f"{_percent(at_n[first])} (n = {first}) to {_percent(at_n[last])} (n = {last}), "
        + ("increasing" if grows else "not monotone"),
    )


def describe_taylor_rises(measurement: dict) -> dict:
    """C2: the truncated Taylor series rises again past some angle."""
    rises = measurement["recorded"]["by_n"]
    rising_n = measurement["recorded"]["rising_n"]
    all_but_first = rising_n == [int(r["n"]) for r in rises[1:]]
    parts = [
        f"n = {int(r['n'])}: minimum {r['min_value']:.3f} at {r['min_angle_deg']:.1f} deg, "
        f"{r['value_at_90_deg']:.3f} at 90 deg"
        for r in rises
        if r["rises_after_minimum"]
    ]
    first = rises[0]
    detail = (
        "3-term series 1 - n u/2 + n(3n-2) u^2/24 in u = theta^2, minimum at "
        "theta* = sqrt(6/(3n-2)); past it the series rises (clamped at 1): "
        + "; ".join(parts)
        + f". For n = {int(first['n'])} the minimum lies at {first['min_angle_deg']:.0f} deg, "
        "beyond 90 deg, so there it does not rise inside the lobe."
    )
    example = next(r for r in rises if r["n"] == TAYLOR_EXAMPLE_N)
    return _wording(
        REPRODUCED if all_but_first else DIFFERS,
        detail,
        "rises past theta* = sqrt(6/(3n-2)) for n = "
        + ", ".join(map(str, rising_n))
        + f"; e.g. n = {TAYLOR_EXAMPLE_N}: minimum {example['min_value']:.3f} "
        f"at {example['min_angle_deg']:.1f} deg",
    )


def _agrees(holds: bool) -> str:
    return "agrees" if holds else "differs"


def _holds(holds: bool) -> str:
    return "holds" if holds else "fails"


def describe_inflection(measurement: dict) -> dict:
    """C3: the inflection point, and the paper's facts about its ordinate."""
    recorded, supporting = measurement["recorded"], measurement["supporting"]
    y = supporting["y"]
    threshold = INFLECTION_THRESHOLD_N
    first_above = recorded[f"smallest_n_with_y_at_least_{EPICENTER}"]
    increasing = recorded["ordinate_increasing_1_1024"]
    (n_a, y_a), (n_b, y_b) = INFLECTION_ORDINATES
    agrees_a, agrees_b = supporting["ordinate_holds"]
    (low_a, high_a, eps_a), (low_b, high_b, eps_b) = INFLECTION_BANDS
    band_a, band_b = supporting["bands"]
    holds_a, holds_b = supporting["band_holds"]
    threshold_text = f"y > {EPICENTER} first at n = {first_above}" + (
        ""
        if supporting["threshold_holds"]
        else f", not {threshold}: y({threshold}) = {y[threshold]:.5f} is "
        f"{EPICENTER - y[threshold]:.5f} short of {EPICENTER} "
        f"(y({threshold + 1}) = {y[threshold + 1]:.5f})"
    )
    detail = (
        f"theta_i = arctan(1/sqrt(n-1)) zeroes the second derivative (largest residue "
        f"{recorded['max_abs_second_derivative_at_theta_i']:.1e}); y(n) = ((n-1)/n)^(n/2) "
        + ("rises" if increasing else "does NOT rise everywhere")
        + f" with n towards e^(-1/2) = {recorded['limit_exp_minus_half']:.4f}. "
        f"{threshold_text}. "
        f"y({n_a}) = {y[n_a]:.4f} (paper {y_a}, {_agrees(agrees_a)}); "
        f"y({n_b}) = {y[n_b]:.4f} (paper {y_b}, {_agrees(agrees_b)}: {y[n_b] - y_b:+.4f}). "
        f"max |y - {EPICENTER}| is {band_a:.4f} for n in [{low_a}, {high_a}) "
        f"(paper's eps {eps_a} {_holds(holds_a)}) and {band_b:.4f} for n in [{low_b}, {high_b}) "
        f"(paper's eps {eps_b} {_holds(holds_b)})."
    )
    return _wording(
        REPRODUCED if all(recorded["facts"].values()) else DIFFERS,
        detail,
        f"y > {EPICENTER} from n = {first_above}; y({threshold}) = {y[threshold]:.4f}, "
        f"y({n_a}) = {y[n_a]:.4f}, y({n_b}) = {y[n_b]:.4f}; "
        f"band maxima {band_a:.4f}, {band_b:.4f}",
    )


def describe_formula3_error(measurement: dict) -> dict:
    """C4: formula (3) within the paper's 2 %."""
    recorded, supporting = measurement["recorded"], measurement["supporting"]
    worst, worst_n = recorded["max_relative_error"], recorded["at_n"]
    bound = FORMULA3_MAX_ERROR
    above = supporting["n_above_bound"]
    if worst <= bound:
        return _wording(
            REPRODUCED,
            f"largest error {_percent(worst, 3)} at n = {worst_n}, within {_bound(bound)}.",
            f"{_percent(worst, 3)} (n = {worst_n})",
        )
    detail = (
        f"reconstruction t/(a - a t + t) with the minimax a: largest error "
        f"{_percent(worst, 3)} at n = {worst_n}, {100 * (worst - bound):.3f} percentage "
        f"points ({100 * (worst / bound - 1):.1f} % relative) above {_bound(bound)}; it exceeds "
        f"{_bound(bound)} for n = {above[0]}..{above[-1]} and tends to about "
        f"{_percent(worst, 1)} for large n. Errors: "
        + ", ".join(
            f"n = {n}: {_percent(error, 3)}"
            for n, error in recorded["max_relative_error_at_n"].items()
        )
        + "."
    )
    return _wording(DIFFERS, detail, f"{_percent(worst, 3)} (n = {worst_n})")


def describe_formula4_error(measurement: dict) -> dict:
    """C5: formula (4) within the paper's 3.2 %."""
    recorded, supporting = measurement["recorded"], measurement["supporting"]
    worst = recorded["default_policy_max_relative_error"]
    fixed = recorded["fixed_squarings"]
    worst_fixed = supporting["worst_fixed"]
    bound = FORMULA4_MAX_ERROR
    near = abs(worst - bound) <= NEAR_FORMULA4_BOUND
    detail = (
        f"reconstruction (t/(k - k t + t))^(2^j), minimax k: with the default policy "
        f"(target {_target(supporting['target_error'])}, j <= {MAX_SQUARINGS}) the largest "
        f"error over n = {N_LOW}..{N_HIGH} is {_percent(worst, 3)} "
        f"(n = {recorded['default_policy_at_n']}), "
        + (
            f"about {bound / worst:.0f} times below {_bound(bound)}"
            if worst < bound
            else f"{100 * (worst - bound):.2f} percentage points above {_bound(bound)}"
        )
        + ". With j fixed: "
        + "; ".join(
            f"j = {j}: {_percent(v['max_over_1_256'], 2)} (at n = {v['at_n']}), "
            f"{_percent(v['max_over_n_at_least_a'], 2)} for n >= 2^j"
            for j, v in fixed.items()
        )
        + f". The largest error of any fixed j is {_percent(worst_fixed, 2)}"
        + (f", still below {_bound(bound)}" if worst_fixed < bound else "")
        + f"; the {_bound(bound)} figure is "
        + ("close to" if near else "not reproduced by")
        + " the reconstruction, whose rule for a is specshade's own."
    )
    return _wording(
        REPRODUCED if near else DIFFERS,
        detail,
        f"{_percent(worst, 3)} (default policy); fixed j: "
        + ", ".join(f"{_percent(v['max_over_1_256'], 2)}" for v in fixed.values()),
    )


def describe_max_a_and_operations(measurement: dict) -> dict:
    """C6: max(a) = 32, and six multiplications in the worst case."""
    recorded, supporting = measurement["recorded"], measurement["supporting"]
    worst = recorded[f"operation_counts_a_{MAX_A}"]
    policy = recorded["operation_counts_default_policy_n_256"]
    max_a_policy = recorded["default_policy_max_a"]
    max_a_least_error = recorded["least_error_policy_max_a"]
    target = _target(supporting["target_error"])
    # The reconstruction's one division is Schlick's quotient.
    six_multiplications = (
        worst["multiplications"] == WORST_CASE_MULTIPLICATIONS and worst["divisions"] == 1
    )
    detail = (
        f"operation counts at a = {MAX_A} ({MAX_SQUARINGS} squarings): "
        f"{worst['multiplications']} multiplications, {worst['divisions']} division, "
        f"{worst['additions']} addition: the paper's six multiplications "
        + ("reproduced" if six_multiplications else "NOT reproduced")
        + f". The default policy (smallest j whose error is <= {target}, j <= {MAX_SQUARINGS}) "
        f"takes at most a = {max_a_policy} (first at n = {supporting['first_n_at_max_a']})"
        + (
            f": the {target} target is met with at most "
            f"{supporting['default_policy_max_squarings']} squarings for every n <= {N_HIGH}"
            if supporting["default_policy_max_error"] <= supporting["target_error"]
            else f": some n miss the {target} target even with {MAX_SQUARINGS} squarings"
        )
        + f", so its worst case costs {policy['multiplications']} multiplications. "
        f"Choosing instead the most accurate j <= {MAX_SQUARINGS} gives max(a) = "
        f"{max_a_least_error} ({recorded[f'least_error_policy_n_with_a_{MAX_A}']} of "
        f"{supporting['exponents']} exponents take a = {MAX_A})."
    )
    return _wording(
        REPRODUCED if six_multiplications and max_a_policy == MAX_A else DIFFERS,
        detail,
        f"max(a) = {max_a_policy} (default policy), {max_a_least_error} (least error); "
        f"{worst['multiplications']} mult. + {worst['divisions']} div. at a = {MAX_A}",
    )


def describe_ratio_to_schlick(measurement: dict) -> dict:
    """C7: the new formula's error 7 to 8 times lower than Schlick's."""
    formula3 = measurement["recorded"]["scaled-schlick"]
    formula4 = measurement["recorded"]["pow2-schlick"]
    schlick = measurement["supporting"]["schlick_at_n_high"]
    low, high = SCHLICK_RATIO_BAND

    def in_band(ratios: dict) -> bool:
        return low <= ratios["min"] and ratios["max"] <= high

    either = in_band(formula3) or in_band(formula4)
    detail = (
        f"Schlick's error / formula (3)'s: {formula3['min']:.2f} to {formula3['max']:.2f} "
        f"over n = {N_LOW + 1}..{N_HIGH} (median {formula3['median']:.2f}); Schlick's / "
        f"formula (4)'s (default policy): {formula4['min']:.1f} (n = {formula4['min_at_n']}) "
        f"to {formula4['max']:.3g} (n = {formula4['max_at_n']}), median "
        f"{formula4['median']:.1f}"
        + (
            f", formula (4) being exact at n = {', '.join(map(str, formula4['exact_n']))}"
            if formula4["exact_n"]
            else ""
        )
        + f". Formula (3) gains {formula3['min']:.1f}-{formula3['max']:.1f}x and formula (4) "
        f"{formula4['min']:.0f}x or more: "
        + ("one of them" if either else "neither")
        + f" lies in {low}-{high}. "
        f"For comparison, the paper's own bounds set against Schlick's "
        f"{_percent(schlick)} at n = {N_HIGH} give ratios of "
        f"{schlick / FORMULA3_MAX_ERROR:.1f} ({_bound(FORMULA3_MAX_ERROR)}) "
        f"and {schlick / FORMULA4_MAX_ERROR:.1f} ({_bound(FORMULA4_MAX_ERROR)})."
    )
    return _wording(
        REPRODUCED if either else DIFFERS,
        detail,
        f"formula (3): {formula3['min']:.2f}-{formula3['max']:.2f}x; formula (4): "
        f"{formula4['min']:.1f}-{formula4['max']:.1f}x",
    )


def _requirement(r: dict) -> str:
    return (
        f"{r['interpolation']}, error <= {_target(r['target_error'])}: {r['samples']} samples "
        f"per row, {r['mebibytes']:.2f} MiB"
    )


def describe_table_size(measurement: dict) -> dict:
    """C8: 2-D tables for n in [1, 256] take more than 8 MB."""
    requirements = measurement["recorded"]["requirements"]
    at_bound = measurement["recorded"]["at_paper_bound"]
    nearest = [r for r in requirements if r["interpolation"] == "nearest"]
    linear = [r for r in requirements if r["interpolation"] == "linear"]
    nearest_exceeds = all(r["bytes"] > PAPER_BOUND_BYTES for r in nearest)
    linear_exceeds = all(r["bytes"] > PAPER_BOUND_BYTES for r in linear)
    detail = (
        f"float32 table, {TABLE_ROWS} rows (n = {N_LOW}..{N_HIGH}) by S uniformly spaced t, "
        f"worst row n = {N_HIGH}: "
        + "; ".join(_requirement(r) for r in requirements)
        + f". A table of exactly {PAPER_BOUND_MIB} MiB ({at_bound['samples']} samples) reaches "
        f"{_percent(at_bound['max_relative_error']['nearest'])} with the nearest sample and "
        f"{_percent(at_bound['max_relative_error']['linear'], 3)} with linear interpolation. "
        + (
            f"So the paper's {PAPER_BOUND_MIB} MB holds for tables read by nearest sample "
            "(values stored and read back as they are); with linear interpolation between "
            f"samples {min(r['mebibytes'] for r in linear):.2f}-"
            f"{max(r['mebibytes'] for r in linear):.2f} MiB suffice."
            if nearest_exceeds and not linear_exceeds
            else f"More than {PAPER_BOUND_MIB} MiB is needed with the nearest sample: "
            f"{nearest_exceeds}; with linear interpolation: {linear_exceeds}."
        )
    )
    return _wording(
        REPRODUCED if nearest_exceeds else DIFFERS,
        detail,
        ", ".join(
            f"{r['interpolation']} {_target(r['target_error'])}: {r['mebibytes']:.2f} MiB"
            for r in requirements
        ),
    )


def describe_power_angle_functions(measurement: dict) -> dict:
    """C9: the power-angle method needs an arccos."""
    counts = measurement["recorded"]["operation_counts"]
    names = measurement["recorded"]["transcendental_functions"]
    others = measurement["recorded"]["other_methods"]
    detail = (
        "power-angle cos^k(theta sqrt(n/k)) calls "
        + ", ".join(sorted(set(chain.from_iterable(names.values()))))
        + " per pixel ("
        + ", ".join(f"n = {n}: {c['transcendentals']}" for n, c in counts.items())
        + f" transcendentals, besides {counts['64']['multiplications']} multiplications at "
        "n = 64). Other methods that need the angle: "
        + ", ".join(f"{m} ({', '.join(v)})" for m, v in others.items() if "arccos" in v)
        + "; formulas (3) and (4) use none ("
        + ", ".join(f"{m}: {len(others[m])}" for m in ("scaled-schlick", "pow2-schlick"))
        + ")."
    )
    return _wording(
        REPRODUCED if all("arccos" in v for v in names.values()) else DIFFERS,
        detail,
        "power-angle calls " + ", ".join(names["64"]),
    )


def _zones(profile: dict) -> str:
    return (
        f"n = {int(profile['n'])}: {_percent(profile['inner_max_relative_error'])} / "
        f"{_percent(profile['edge_relative_error'])} / "
        f"{_percent(profile['periphery_max_relative_error'], 0)}"
    )


def describe_lyon_zones(measurement: dict) -> dict:
    """C10: Lyon's method accurate only near the peak."""
    profiles = measurement["recorded"]["profiles"]
    ordered = all(
        p["inner_max_relative_error"]
        < p["edge_relative_error"]
        < p["periphery_max_relative_error"]
        for p in profiles
    )
    detail = (
        "Lyon (2 squarings), max |relative error| near the peak (t^n >= 0.9) / at the epicenter's "
        f"edge (t^n = {EPICENTER}) / in the periphery (0.01 <= t^n < {EPICENTER}): "
        + "; ".join(
            _zones(p)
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
    return _wording(
        REPRODUCED if ordered else DIFFERS,
        detail,
        ", ".join(_zones(p) for p in profiles) + " (inner / edge / periphery)",
    )
