"""Operation counts (:func:`specshade.operation_counts`) and the counter behind them.

Expected counts are read off each formula as written in its docstring, operation by
operation, not taken from the code's output.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

import specshade
from conftest import METHODS, SPECIAL_VALUES
from specshade import operation_counts
from specshade._ops import COUNT_KEYS, UFUNC_KINDS, OpCounter, gather, where_less

REQUIRED = ("multiplications", "divisions", "additions", "transcendentals")
# A value traced through the counter against the same formula on numpy.
TOLERANCE = 1e-12


def test_keys(method):
    counts = operation_counts(method, 64)
    assert set(REQUIRED) <= set(counts)
    assert set(counts) == set(COUNT_KEYS)
    assert all(isinstance(v, int) and v >= 0 for v in counts.values())


def test_schlick():
    # t / (1 + (n - 1)(1 - t)): (n - 1) is per-material; 1 - t, one multiplication, 1 + .,
    # one division.
    assert operation_counts("schlick", 64) == {
        "multiplications": 1,
        "divisions": 1,
        "additions": 2,
        "transcendentals": 0,
        "comparisons": 0,
        "conversions": 0,
        "lookups": 0,
    }
    assert operation_counts("scaled-schlick", 64) == operation_counts("schlick", 64)


def test_exact_is_one_pow():
    counts = operation_counts("exact", 37.5)
    assert counts["transcendentals"] == 1
    assert counts["multiplications"] == counts["divisions"] == counts["additions"] == 0


@pytest.mark.parametrize("squarings", range(0, 11))
def test_pow2_schlick_grows_with_squarings(squarings):
    # 1 - t, c (1 - t), 1 + ., t / (...), then j squarings.
    counts = operation_counts("pow2-schlick", 256, squarings=squarings)
    assert counts["multiplications"] == squarings + 1
    assert counts["divisions"] == 1
    assert counts["additions"] == 2
    assert counts["transcendentals"] == 0


def test_six_multiplications_in_the_worst_case():
    # The paper's "six multiplications": j = 5 (a = 32).
    assert operation_counts("pow2-schlick", 256, squarings=5)["multiplications"] == 6
    assert operation_counts("Formula4", 256, squarings=5)["multiplications"] == 6


@pytest.mark.parametrize("squarings", range(0, 6))
def test_pow2_linear_has_no_division(squarings):
    # 1 - t, s (1 - t), 1 - ., max(., 0), then j squarings.
    counts = operation_counts("pow2-linear", 100, squarings=squarings)
    assert counts["divisions"] == 0
    assert counts["multiplications"] == squarings + 1
    assert counts["additions"] == 2
    assert counts["comparisons"] == 1


def test_default_pow2_counts_follow_the_chosen_squarings():
    for n in (2, 37.5, 255, 1000):
        for method in ("pow2-schlick", "pow2-linear"):
            j = specshade.fit(method, n).params["squarings"]
            assert operation_counts(method, n)["multiplications"] == j + 1


@pytest.mark.parametrize("k", range(0, 6))
def test_lyon(k):
    counts = operation_counts("lyon", 64, squarings=k)
    assert counts["multiplications"] == k + 1
    assert counts["divisions"] == counts["transcendentals"] == 0


@pytest.mark.parametrize("method", ["power-angle", "taylor", "kuijk-blake"])
def test_angle_methods_need_a_transcendental(method):
    assert operation_counts(method, 64)["transcendentals"] >= 1


def test_power_angle():
    # arccos, s * angle, min(., pi/2), cos, max(., 0), log2 k squarings.
    for n, k in ((64, 8), (1000, 32), (2, 2)):
        counts = operation_counts("power-angle", n)
        assert counts["transcendentals"] == 2
        assert counts["multiplications"] == 1 + int(math.log2(k))
        assert counts["comparisons"] == 2
    assert operation_counts("power-angle", 64, squarings=0)["multiplications"] == 1


@pytest.mark.parametrize("terms", [2, 3, 6, 12])
def test_taylor(terms):
    # arccos, theta^2, Horner of terms - 1 steps, clamp to [0, 1].
    counts = operation_counts("taylor", 64, terms=terms)
    assert counts["transcendentals"] == 1
    assert counts["multiplications"] == 1 + (terms - 1)
    assert counts["additions"] == terms - 1
    assert counts["comparisons"] == 2


@pytest.mark.parametrize("degree", [1, 6, 16])
def test_chebyshev(degree):
    # x = s t + o, Horner of degree steps, the cut-off select, clamp to [0, 1]: no angle.
    counts = operation_counts("chebyshev", 64, degree=degree)
    assert counts["multiplications"] == degree + 1
    assert counts["additions"] == degree + 1
    assert counts["transcendentals"] == counts["divisions"] == 0
    assert counts["comparisons"] == 3


@pytest.mark.parametrize("constants", ["corrected", "printed"])
def test_kuijk_blake(constants):
    # arccos, alpha^2, inner alpha^2, 1 - ., min(alpha, b), b - ., gap^2, outer gap^2,
    # the select and max(., 0): both pieces are evaluated.
    counts = operation_counts("kuijk-blake", 64, constants=constants)
    assert counts == {
        "multiplications": 4,
        "divisions": 0,
        "additions": 2,
        "transcendentals": 1,
        "comparisons": 3,
        "conversions": 0,
        "lookups": 0,
    }


def test_lut():
    # x = t (S - 1), floor, min, f = x - i, two reads, i + 1, y1 - y0, f (.), y0 + .
    linear = operation_counts("lut", 64)
    assert linear["lookups"] == 2 and linear["conversions"] == 1
    assert linear["multiplications"] == 2 and linear["additions"] == 4
    assert linear["transcendentals"] == linear["divisions"] == 0
    nearest = operation_counts("lut", 64, interpolation="nearest")
    assert (
        nearest["lookups"] == 1 and nearest["multiplications"] == 1 and nearest["additions"] == 1
    )


@pytest.mark.parametrize("t", [0.0, 0.3, 0.9, 0.999999, 1.0, *SPECIAL_VALUES])
def test_counts_do_not_depend_on_the_traced_cosine(method, t):
    assert operation_counts(method, 64, t=t) == operation_counts(method, 64)


@pytest.mark.parametrize("n", [-1.0, 0.0, np.inf, -np.inf, np.nan, 2000.0])
def test_invalid_exponent(n):
    with pytest.raises(ValueError):
        operation_counts("schlick", n)


def test_invalid_method_and_option():
    with pytest.raises(ValueError, match="valid methods"):
        operation_counts("phong", 8)
    with pytest.raises(ValueError, match="accepted options"):
        operation_counts("schlick", 8, k=2)


def test_readme_example():
    counts = operation_counts("pow2-schlick", 256, squarings=5)
    assert (
        counts["multiplications"],
        counts["divisions"],
        counts["additions"],
        counts["transcendentals"],
    ) == (6, 1, 2, 0)


# ---------------------------------------------------------------------------------------------
# The counter itself


def test_counter_arithmetic_and_tally():
    t = OpCounter(0.5)
    y = (2.0 * t + 1.0) / (3.0 - t) - t * t
    assert y.value == pytest.approx((2.0 * 0.5 + 1.0) / (3.0 - 0.5) - 0.25)
    assert t.tally is y.tally
    assert t.tally["multiplications"] == 2
    assert t.tally["additions"] == 3
    assert t.tally["divisions"] == 1


def test_reverse_operations():
    t = OpCounter(4.0)
    assert (1.0 - t).value == -3.0
    assert (8.0 / t).value == 2.0
    assert (3.0 + t).value == 7.0
    assert (3.0 * t).value == 12.0
    assert (-t).value == -4.0
    assert t.tally["additions"] == 3 and t.tally["divisions"] == 1


def test_constants_are_not_counted():
    t = OpCounter(0.5)
    scale = 2.0 * 3.0 + 1.0  # per-material set-up: plain floats
    _ = scale * t
    assert t.tally["multiplications"] == 1 and t.tally["additions"] == 0


def test_operations_on_two_counters():
    a = OpCounter(2.0)
    b = OpCounter(3.0, a.tally)
    c = a * b + a / b
    assert c.value == pytest.approx(6.0 + 2.0 / 3.0)
    assert a.tally == {
        **{k: 0 for k in COUNT_KEYS},
        "multiplications": 1,
        "divisions": 1,
        "additions": 1,
    }


def test_division_by_zero_is_infinite():
    t = OpCounter(0.0)
    assert (1.0 / t).value == math.inf
    assert (t / 0.0).value == math.inf


@pytest.mark.parametrize(
    "ufunc, kind",
    [
        (np.arccos, "transcendentals"),
        (np.cos, "transcendentals"),
        (np.sqrt, "transcendentals"),
        (np.exp, "transcendentals"),
        (np.square, "multiplications"),
        (np.reciprocal, "divisions"),
        (np.negative, "additions"),
        (np.floor, "conversions"),
        (np.rint, "conversions"),
    ],
)
def test_unary_ufuncs(ufunc, kind):
    t = OpCounter(0.25)
    y = ufunc(t)
    assert isinstance(y, OpCounter)
    with np.errstate(all="ignore"):
        assert y.value == pytest.approx(float(ufunc(0.25)))
    assert t.tally[kind] == 1
    assert sum(t.tally.values()) == 1


@pytest.mark.parametrize(
    "ufunc, kind",
    [
        (np.maximum, "comparisons"),
        (np.minimum, "comparisons"),
        (np.fmax, "comparisons"),
        (np.power, "transcendentals"),
        (np.add, "additions"),
        (np.multiply, "multiplications"),
        (np.divide, "divisions"),
    ],
)
def test_binary_ufuncs(ufunc, kind):
    t = OpCounter(0.25)
    assert ufunc(t, 2.0).value == pytest.approx(float(ufunc(0.25, 2.0)))
    assert ufunc(2.0, t).value == pytest.approx(float(ufunc(2.0, 0.25)))
    assert t.tally[kind] == 2


def test_every_ufunc_kind_is_a_count_key():
    assert set(UFUNC_KINDS.values()) <= set(COUNT_KEYS)


def test_unknown_ufunc_is_refused():
    with pytest.raises(TypeError):
        np.tanh(OpCounter(0.5))


def test_where_less_counts_one_comparison_and_picks_a_side():
    t = OpCounter(0.3)
    assert where_less(t, 0.5, 1.0, 2.0).value == 1.0
    assert where_less(t, 0.2, 1.0, 2.0).value == 2.0
    assert t.tally["comparisons"] == 2
    # On arrays it is numpy's select.
    np.testing.assert_array_equal(where_less(np.array([0.1, 0.9]), 0.5, 1.0, 2.0), [1.0, 2.0])


def test_gather_counts_one_lookup():
    table = np.array([10.0, 20.0, 30.0])
    i = OpCounter(2.0)
    assert gather(table, i).value == 30.0
    assert i.tally["lookups"] == 1
    np.testing.assert_array_equal(gather(table, np.array([0.0, 1.0])), [10.0, 20.0])


def test_counter_repr_and_default():
    assert repr(OpCounter(0.25)) == "OpCounter(0.25)"
    assert OpCounter().value == 0.5
    assert set(OpCounter().tally) == set(COUNT_KEYS)


@pytest.mark.parametrize("method", METHODS)
def test_counting_follows_the_formula_that_runs(method):
    # The counter's value is the lobe itself: the traced formula is the one evaluated.
    from specshade.lobes import prepare

    prepared = prepare(method, 64)
    for t in (0.2, 0.95, 0.999):
        traced = prepared.formula(OpCounter(t), *prepared.args)
        assert float(getattr(traced, "value", traced)) == pytest.approx(
            float(specshade.specular(t, 64, method)), rel=TOLERANCE, abs=1e-300
        )
