"""The paper's claims: every measured value recomputed here, independently of the library.

References are closed forms, mpmath scans of the formulas written out again, or minimax fits
done here with a dense float64 grid and scipy, never the library's fitter.
"""

from __future__ import annotations

import json
import math

import mpmath as mp
import numpy as np
import pytest
from scipy import optimize

from conftest import epicenter_low
from specshade.analysis import claims_wording, paper
from specshade.analysis.claims import (
    CLAIM_IDS,
    evaluate_claims,
    transcendental_functions,
    write_claims_json,
)

pytestmark = pytest.mark.slow  # every claim measured

VERDICTS = {"reproduced", "differs", "cannot be checked"}
REQUIRED_KEYS = {"id", "claim", "paper_value", "measured_value", "verdict", "detail"}
EPICENTER = 0.6


@pytest.fixture(scope="module")
def claims() -> dict:
    return {claim["id"]: claim for claim in evaluate_claims()}


def mp_schlick_max_error(n: int, points: int = 4001) -> float:
    r"""Schlick's max $|t/(n - n t + t) / t^n - 1|$ on the epicenter, a dense mpmath scan."""
    with mp.workdps(30):
        low = mp.mpf(EPICENTER) ** (mp.mpf(1) / n)
        worst = mp.mpf(0)
        for i in range(points):
            t = low + (1 - low) * mp.mpf(i) / (points - 1)
            worst = max(worst, abs(t / (n - n * t + t) / t**n - 1))
        return float(worst)


def dense_epicenter(n: float, points: int = 20001) -> np.ndarray:
    return np.linspace(epicenter_low(n), 1.0, points)


def independent_minimax(lobe, n: float, bracket) -> tuple[float, float]:
    """``(p, error)``: the p minimizing max |lobe(t, p)/t^n - 1| on a dense epicenter grid."""
    t = dense_epicenter(n)
    exact = t**n

    def worst(p):
        return float(np.max(np.abs(lobe(t, p) / exact - 1.0)))

    result = optimize.minimize_scalar(
        worst, bounds=bracket, method="bounded", options={"xatol": 1e-12 * bracket[1]}
    )
    return float(result.x), float(result.fun)


def scaled_schlick(t, a):
    return t / (a - a * t + t)


def pow2_schlick(j):
    return lambda t, k: (t / (k - k * t + t)) ** (2**j)


def inflection_ordinate_mp(n: int):
    return (mp.mpf(n - 1) / n) ** (mp.mpf(n) / 2)


# --------------------------------------------------------------------------- the records


def test_every_claim_has_a_record_with_a_verdict(claims):
    assert tuple(claims) == CLAIM_IDS
    for claim_id, claim in claims.items():
        assert REQUIRED_KEYS <= set(claim), claim_id
        assert claim["verdict"] in VERDICTS, claim_id
        assert claim["detail"], claim_id
        json.dumps(claim, allow_nan=False)  # every record is plain JSON


def test_claims_json_is_written_atomically(tmp_path, claims):
    path = write_claims_json(tmp_path / "out" / "claims.json", list(claims.values()))
    written = json.loads(path.read_text(encoding="utf-8"))
    assert [c["id"] for c in written] == list(CLAIM_IDS)
    assert [c["verdict"] for c in written] == [c["verdict"] for c in claims.values()]
    assert sorted(p.name for p in path.parent.iterdir()) == ["claims.json"]  # no temporary left


# --------------------------------------------------------------------------- C1


def test_c1_schlick_error_at_n2_closed_form_and_mpmath(claims):
    measured = claims["C1"]["measured_value"]["max_relative_error_at_n"]
    # For n = 2, 1/(t(2 - t)) - 1 falls with t, so the maximum is at the epicenter's edge.
    low = math.sqrt(0.6)
    closed_form = 1.0 / (low * (2.0 - low)) - 1.0
    assert measured["2"] == pytest.approx(closed_form, rel=1e-9)
    assert measured["2"] == pytest.approx(mp_schlick_max_error(2), rel=1e-9)


@pytest.mark.parametrize("n", [8, 32, 256])
def test_c1_schlick_error_matches_an_mpmath_scan(claims, n):
    measured = claims["C1"]["measured_value"]["max_relative_error_at_n"][str(n)]
    assert measured == pytest.approx(mp_schlick_max_error(n), rel=1e-7)


def test_c1_grows_with_n(claims):
    claim = claims["C1"]
    values = [mp_schlick_max_error(n, 801) for n in (1, 2, 8, 32, 128, 256)]
    assert values == sorted(values) and values[0] == 0.0
    assert claim["measured_value"]["strictly_increasing_over_1_256"] is True
    assert claim["verdict"] == "reproduced"


# --------------------------------------------------------------------------- C2


@pytest.mark.parametrize("n", [2, 16, 256])
def test_c2_taylor_minimum_is_where_the_closed_form_says(claims, n):
    record = next(r for r in claims["C2"]["measured_value"]["by_n"] if r["n"] == n)
    # 1 - n u/2 + n(3n - 2) u^2/24 in u = theta^2 is least at u = 6/(3n - 2).
    u_star = 6.0 / (3.0 * n - 2.0)
    assert record["min_angle_deg"] == pytest.approx(math.degrees(math.sqrt(u_star)), rel=1e-12)
    assert record["min_value"] == pytest.approx(1.0 - 1.5 * n / (3.0 * n - 2.0), rel=1e-12)
    assert record["grid_min_angle_deg"] == pytest.approx(record["min_angle_deg"], abs=0.01)
    assert record["rises_after_minimum"] and record["value_at_90_deg"] > record["min_value"]


def test_c2_verdict_and_n1_exception(claims):
    n1 = next(r for r in claims["C2"]["measured_value"]["by_n"] if r["n"] == 1)
    assert n1["min_angle_deg"] == pytest.approx(math.degrees(math.sqrt(6.0)))  # beyond 90 deg
    assert not n1["rises_after_minimum"]
    assert claims["C2"]["verdict"] == "reproduced"


# --------------------------------------------------------------------------- C3


def test_c3_inflection_facts_against_closed_forms(claims):
    measured = claims["C3"]["measured_value"]
    first = next(n for n in range(2, 100) if inflection_ordinate_mp(n) >= mp.mpf("0.6"))
    assert first == 24 == measured["smallest_n_with_y_at_least_0.6"]
    for n in (6, 10, 23, 24):
        assert measured["y"][str(n)] == pytest.approx(float(inflection_ordinate_mp(n)), rel=1e-13)
    assert measured["y"]["23"] == pytest.approx(0.59978, abs=1e-5)
    assert measured["y"]["6"] == pytest.approx(125.0 / 216.0, rel=1e-13)  # (5/6)^3 = 0.5787
    band_10 = max(abs(float(inflection_ordinate_mp(n)) - 0.6) for n in range(10, 23))
    band_6 = max(abs(float(inflection_ordinate_mp(n)) - 0.6) for n in range(6, 10))
    assert measured["max_abs_y_minus_0.6_for_n_in_10_23"] == pytest.approx(band_10, rel=1e-12)
    assert measured["max_abs_y_minus_0.6_for_n_in_6_10"] == pytest.approx(band_6, rel=1e-12)
    assert band_10 <= 0.01 and band_6 <= 0.03
    assert measured["max_abs_second_derivative_at_theta_i"] < 1e-9
    # The threshold (24, not 23) and y(6) (0.579, not 0.57) differ slightly from the paper.
    assert claims["C3"]["verdict"] == "differs"
    assert "24" in claims["C3"]["detail"] and "0.5787" in claims["C3"]["detail"]


# --------------------------------------------------------------------------- C4, C5, C7


def test_c4_formula3_error_at_256_matches_an_independent_fit(claims):
    measured = claims["C4"]["measured_value"]
    _, error = independent_minimax(scaled_schlick, 256.0, (256.0, 1.5 * 256.0))
    assert measured["at_n"] == 256
    assert measured["max_relative_error"] == pytest.approx(error, rel=1e-5)
    assert 0.0209 < error < 0.0210
    assert claims["C4"]["verdict"] == "differs"


def test_c5_fixed_j_errors_match_independent_fits(claims):
    fixed = claims["C5"]["measured_value"]["fixed_squarings"]
    for j in (2, 5):
        guess = 256.0 / 2**j
        _, error = independent_minimax(pow2_schlick(j), 256.0, (0.5 * guess, 2.0 * guess))
        assert fixed[str(j)]["at_256"] == pytest.approx(error, rel=1e-4)
    default = claims["C5"]["measured_value"]["default_policy_max_relative_error"]
    assert default <= 1.0 / 255.0  # the policy's target is met for every n in 1..256
    assert claims["C5"]["verdict"] == "differs"


def test_c6_counts_and_the_policy_max_a(claims):
    measured = claims["C6"]["measured_value"]
    counts = measured["operation_counts_a_32"]
    assert (counts["multiplications"], counts["divisions"]) == (6, 1)
    # Independently: at n = 256 three squarings reach 1/255 and two do not, so a = 8 suffices.
    _, error_j3 = independent_minimax(pow2_schlick(3), 256.0, (16.0, 64.0))
    _, error_j2 = independent_minimax(pow2_schlick(2), 256.0, (32.0, 128.0))
    assert error_j3 <= 1.0 / 255.0 < error_j2
    assert measured["default_policy_max_a"] == 8
    assert measured["least_error_policy_max_a"] == 32
    assert claims["C6"]["verdict"] == "differs"


def test_c7_ratio_at_256(claims):
    formula3 = claims["C7"]["measured_value"]["scaled-schlick"]
    _, error3 = independent_minimax(scaled_schlick, 256.0, (256.0, 1.5 * 256.0))
    assert formula3["at_n"]["256"] == pytest.approx(mp_schlick_max_error(256) / error3, rel=1e-4)
    assert formula3["min"] > 4.5 and formula3["max"] < 5.5
    assert claims["C7"]["measured_value"]["pow2-schlick"]["min"] > 8.0
    assert claims["C7"]["verdict"] == "differs"


# --------------------------------------------------------------------------- C8, C9, C10


def test_c8_nearest_tables_exceed_8_mib(claims):
    measured = claims["C8"]["measured_value"]
    assert measured["bytes_nearest_1_255"] > 8 * 2**20 > measured["bytes_linear_1_255"]
    # About n / (2 eps) samples for the nearest sample: 256 * 255 / 2 = 32640.
    samples = measured["bytes_nearest_1_255"] // (256 * 4)
    assert samples == pytest.approx(256 * 255 / 2, rel=0.01)
    assert claims["C8"]["verdict"] == "reproduced"


def test_c9_power_angle_calls_arccos_and_cos(claims):
    names = claims["C9"]["measured_value"]["transcendental_functions"]
    assert all(v == ["arccos", "cos"] for v in names.values())
    assert transcendental_functions("scaled-schlick", 64) == []
    assert transcendental_functions("taylor", 64) == ["arccos"]
    assert transcendental_functions("exact", 64) == ["power"]
    assert claims["C9"]["verdict"] == "reproduced"


def test_c10_lyon_edge_error_by_mpmath(claims):
    profile = next(p for p in claims["C10"]["measured_value"]["profiles"] if p["n"] == 64)
    with mp.workdps(30):
        t = mp.mpf(EPICENTER) ** (mp.mpf(1) / 64)
        lyon = (1 - 64 * (1 - t) / 4) ** 4
        edge = abs(lyon / mp.mpf(EPICENTER) - 1)
    assert profile["edge_relative_error"] == pytest.approx(float(edge), rel=1e-8)
    assert profile["inner_max_relative_error"] < profile["edge_relative_error"]
    assert profile["periphery_max_relative_error"] > 0.9  # the lobe is 0 where t^n is 0.016
    assert claims["C10"]["verdict"] == "reproduced"


# --------------------------------------------------------------------------- the paper's facts


def test_every_record_states_the_claim_as_the_paper_module_does(claims):
    assert list(claims) == list(paper.CLAIM_STATEMENTS)
    for claim_id, statement in paper.CLAIM_STATEMENTS.items():
        assert claims[claim_id]["claim"] == statement.claim, claim_id
        assert claims[claim_id]["paper_value"] == statement.paper_value, claim_id


def test_the_statements_say_the_numbers_the_measurements_use():
    # The claims' texts repeat the paper's numbers in words: they must say the same.
    text = {i: s.claim + " " + str(s.paper_value) for i, s in paper.CLAIM_STATEMENTS.items()}
    assert f"[{paper.N_LOW}, {paper.N_HIGH}]" in text["C1"]
    assert f"n >= {paper.INFLECTION_THRESHOLD_N}" in text["C3"]
    for n, value in paper.INFLECTION_ORDINATES:
        assert f"y({n}) ~ {value}" in text["C3"]
    for low, high, eps in paper.INFLECTION_BANDS:
        assert f"{eps} for n in [{low}, {high})" in text["C3"].replace("<= ", "")
    assert f"y > {paper.EPICENTER}" in text["C3"]
    assert f"{100 * paper.FORMULA3_MAX_ERROR:g} %" in text["C4"]
    assert f"{100 * paper.FORMULA4_MAX_ERROR:g} %" in text["C5"]
    assert f"max(a) = {paper.MAX_A}" in text["C6"]
    assert f"{paper.WORST_CASE_MULTIPLICATIONS} multiplications" in text["C6"]
    low, high = paper.SCHLICK_RATIO_BAND
    assert f"{low} to {high} times" in text["C7"] and f"{low}-{high} times" in text["C7"]
    assert f"{paper.PAPER_BOUND_MIB} MB" in text["C8"]


def _formula3(error: float) -> dict:
    above = [256] if error > 0.02 else []
    return {
        "recorded": {
            "max_relative_error": error,
            "at_n": 256,
            "max_relative_error_at_n": {"256": error},
        },
        "supporting": {"n_above_bound": above},
    }


def test_formula3_verdict_turns_at_the_papers_bound():
    bound = paper.FORMULA3_MAX_ERROR
    at_bound = claims_wording.describe_formula3_error(_formula3(bound))
    assert at_bound["verdict"] == "reproduced"
    assert f"within {100 * bound:g} %" in at_bound["detail"]
    above = claims_wording.describe_formula3_error(_formula3(math.nextafter(bound, 1.0)))
    assert above["verdict"] == "differs"


def _ratio_measurement(low: float, high: float) -> dict:
    ratios = {
        "min": low,
        "min_at_n": 2,
        "max": high,
        "max_at_n": 256,
        "median": low,
        "at_n": {},
        "exact_n": [],
    }
    far = {**ratios, "min": 20.0, "max": 80.0}
    return {
        "recorded": {"scaled-schlick": ratios, "pow2-schlick": far},
        "supporting": {"schlick_at_n_high": 0.1},
    }


def test_ratio_verdict_follows_the_papers_band():
    low, high = paper.SCHLICK_RATIO_BAND
    inside = claims_wording.describe_ratio_to_schlick(_ratio_measurement(low, high))
    assert inside["verdict"] == "reproduced" and f"lies in {low}-{high}" in inside["detail"]
    for ratios in ((low - 0.01, high), (low, high + 0.01)):
        outside = claims_wording.describe_ratio_to_schlick(_ratio_measurement(*ratios))
        assert outside["verdict"] == "differs", ratios


def test_max_a_verdict_follows_the_papers_max_a_and_multiplications():
    def measurement(max_a: int, multiplications: int) -> dict:
        counts = {"multiplications": multiplications, "divisions": 1, "additions": 2}
        return {
            "recorded": {
                "default_policy_max_a": max_a,
                "least_error_policy_max_a": paper.MAX_A,
                f"least_error_policy_n_with_a_{paper.MAX_A}": 1,
                f"operation_counts_a_{paper.MAX_A}": counts,
                "operation_counts_default_policy_n_256": counts,
            },
            "supporting": {
                "default_policy_max_squarings": 5,
                "first_n_at_max_a": 100,
                "default_policy_max_error": 0.001,
                "target_error": 1 / 255,
                "exponents": len(paper.PAPER_N),
            },
        }

    six = paper.WORST_CASE_MULTIPLICATIONS
    describe = claims_wording.describe_max_a_and_operations
    assert describe(measurement(paper.MAX_A, six))["verdict"] == "reproduced"
    assert describe(measurement(paper.MAX_A // 2, six))["verdict"] == "differs"
    assert describe(measurement(paper.MAX_A, six + 1))["verdict"] == "differs"
