"""The inflection point of cos^n(theta), found here independently with mpmath.findroot."""

from __future__ import annotations

import math

import mpmath as mp
import numpy as np
import pytest

from conftest import SPECIAL_VALUES
from specshade import inflection_point
from specshade.analysis import inflection_ordinate, smallest_n_with_ordinate_at_least

TOLERANCE = 1e-13
DIGITS = 30


def inflection_mp(n: float):
    """The zero of (cos^n)'' on (0, pi/2): bracketed by bisection on its sign (for large n it
    is tiny near pi/2, which misleads a solver that watches |f|), then found by findroot."""
    with mp.workdps(DIGITS):
        nn = mp.mpf(n)

        def second(theta):
            return mp.diff(lambda x: mp.cos(x) ** nn, theta, 2)

        # (cos^n)'' = -n at theta = 0 and is positive just before pi/2: one sign change.
        low, high = mp.mpf(10) ** -6, mp.pi / 2 - mp.mpf(10) ** -6
        assert second(low) < 0 < second(high)
        for _ in range(60):
            middle = (low + high) / 2
            low, high = (middle, high) if second(middle) < 0 else (low, middle)
        theta = mp.findroot(second, (low, high))
        assert abs(theta - (low + high) / 2) <= high - low
        return theta, mp.cos(theta) ** nn


@pytest.mark.parametrize(
    "n", [1.5, 2.0, 3.0, 6.0, 10.0, 22.0, 23.0, 24.0, 37.5, 64.0, 256.0, 1024.0]
)
def test_matches_mpmath(n):
    theta, ordinate = inflection_mp(n)
    got_theta, got_ordinate = inflection_point(n)
    assert got_theta == pytest.approx(float(theta), rel=TOLERANCE)
    assert got_ordinate == pytest.approx(float(ordinate), rel=TOLERANCE)


def test_n_equal_one_inflects_at_the_end_of_the_lobe():
    # (cos)'' = -cos: zero only at pi/2, where the lobe is 0.
    theta, ordinate = inflection_point(1)
    assert theta == pytest.approx(math.pi / 2, rel=1e-15)
    assert ordinate == 0.0


def test_literal_values():
    # n = 2: tan theta = 1, cos^2 = 1/2. n = 5: tan theta = 1/2, cos^5 = (4/5)^(5/2).
    assert inflection_point(2) == pytest.approx((math.pi / 4, 0.5), rel=1e-15)
    assert inflection_point(5) == pytest.approx((math.atan(0.5), 0.8**2.5), rel=1e-15)


def test_ordinate_rises_towards_e_to_the_minus_half():
    n = np.arange(1, 5001, dtype=np.float64)
    y = inflection_ordinate(n)
    assert y[0] == 0.0
    assert np.all(np.diff(y) > 0)
    assert np.all(y < math.exp(-0.5))
    # ln y = (n/2) ln(1 - 1/n) = -1/2 - 1/(4n) - 1/(6n^2) - ...
    assert y[-1] == pytest.approx(math.exp(-0.5 - 1 / (4 * n[-1])), rel=1e-7)


def test_vectorized_ordinate_agrees_with_the_scalar_one():
    n = np.array([1.0, 2.0, 37.5, 1024.0])
    np.testing.assert_allclose(
        inflection_ordinate(n), [inflection_point(x)[1] for x in n], rtol=1e-15
    )
    assert inflection_ordinate(64.0).shape == ()
    assert inflection_ordinate([[2.0, 4.0]]).shape == (1, 2)


def test_smallest_n_with_ordinate_at_least_0_6():
    # Walk up from n = 2 (n = 1 has ordinate 0) with the mpmath ordinate.
    expected = next(n for n in range(2, 200) if inflection_mp(float(n))[1] >= mp.mpf("0.6"))
    assert smallest_n_with_ordinate_at_least(0.6) == expected
    # y(23) = (22/23)^11.5 = 0.599778..., y(24) = (23/24)^12 = 0.600066...
    assert expected == 24
    assert inflection_point(23)[1] == pytest.approx(0.59977825350719556, rel=TOLERANCE)
    assert inflection_point(24)[1] == pytest.approx(0.60006615409096547, rel=TOLERANCE)
    below = float(inflection_mp(float(expected - 1))[1])
    assert below < 0.6 <= float(inflection_mp(float(expected))[1])


@pytest.mark.parametrize("level", [0.0, 0.3, 0.5, 0.59, 0.605])
def test_smallest_n_for_other_levels(level):
    n = smallest_n_with_ordinate_at_least(level)
    assert inflection_point(n)[1] >= level
    if n > 1:
        assert inflection_point(n - 1)[1] < level


def test_unreachable_levels():
    assert smallest_n_with_ordinate_at_least(0.61) is None  # above e^(-1/2)
    assert smallest_n_with_ordinate_at_least(0.6065, n_max=100) is None
    assert smallest_n_with_ordinate_at_least(np.nan) is None
    assert smallest_n_with_ordinate_at_least(-1.0) == 1


@pytest.mark.parametrize("n", SPECIAL_VALUES)
def test_special_values(n):
    if n == 1.0:
        assert inflection_point(n) == (math.pi / 2, 0.0)
        assert inflection_ordinate(n) == 0.0
    else:
        with pytest.raises(ValueError):
            inflection_point(n)
        with pytest.raises(ValueError):
            inflection_ordinate(n)


@pytest.mark.parametrize("n", [0.5, 1025, "2", None])
def test_invalid_exponents(n):
    with pytest.raises(ValueError):
        inflection_point(n)


def test_vectorized_refuses_bad_values():
    with pytest.raises(ValueError, match="at least 1"):
        inflection_ordinate([2.0, 0.5])
