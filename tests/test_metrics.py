"""The accuracy measures of :mod:`specshade.analysis.metrics`, against values computed here."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest
from scipy import optimize

from conftest import METHODS, SPECIAL_VALUES, epicenter_low, exponents_for
from specshade import fit, get_method, operation_counts
from specshade.analysis import largest_step, max_absolute_error, measure, periphery
from specshade.lobes import prepare

# A maximum over a dense grid, refined, against the library's grid maximum.
TOLERANCE = 1e-6


def dense_max(function, low: float, high: float, points: int = 400001) -> float:
    """max |function| on [low, high]: a dense grid, the best point refined by scipy."""
    t = np.linspace(low, high, points)
    values = np.abs(function(t))
    i = int(np.argmax(values))
    best = float(values[i])
    bounds = (t[max(i - 1, 0)], t[min(i + 1, points - 1)])
    if bounds[1] > bounds[0]:
        r = optimize.minimize_scalar(
            lambda x: -abs(float(function(np.float64(x)))), bounds=bounds, method="bounded"
        )
        best = max(best, -float(r.fun))
    return best


def schlick(n):
    return lambda t: t / (n - n * t + t) - t**n


def lyon(n, k=2):
    return lambda t: np.maximum(1 - n * (1 - t) / 2**k, 0.0) ** (2**k) - t**n


# ---------------------------------------------------------------------------------------------
# max_absolute_error


@pytest.mark.parametrize("n", [1.0, 2.0, 7.0, 64.0, 256.0, 1000.0])
def test_max_absolute_error_of_schlick(n):
    expected = dense_max(schlick(n), 0.0, 1.0)
    assert max_absolute_error("schlick", n) == pytest.approx(expected, rel=TOLERANCE, abs=1e-15)


@pytest.mark.parametrize("n", [3.0, 64.0, 255.0])
def test_max_absolute_error_of_lyon(n):
    expected = dense_max(lyon(n), 0.0, 1.0)
    assert max_absolute_error("lyon", n) == pytest.approx(expected, rel=TOLERANCE)


def test_max_absolute_error_of_fitted_forms():
    n = 100.0
    a = prepare("scaled-schlick", n).params["a"]
    expected = dense_max(lambda t: t / (a - a * t + t) - t**n, 0.0, 1.0)
    assert max_absolute_error("scaled-schlick", n) == pytest.approx(expected, rel=TOLERANCE)
    k = prepare("pow2-schlick", n, squarings=4).params["k"]
    expected = dense_max(lambda t: (t / (k - k * t + t)) ** 16 - t**n, 0.0, 1.0)
    assert max_absolute_error("pow2-schlick", n, squarings=4) == pytest.approx(
        expected, rel=TOLERANCE
    )


def test_max_absolute_error_limits():
    assert max_absolute_error("exact", 64) == 0.0
    assert max_absolute_error("lyon", 16, squarings=4) < 1e-14  # 2^j = n: exact
    # The 3-term Taylor series is clamped at 1 where the exact lobe is 0 (Fig. 1).
    assert max_absolute_error("taylor", 64) == 1.0


# ---------------------------------------------------------------------------------------------
# periphery


@pytest.mark.parametrize("n", [2.0, 64.0, 256.0])
def test_periphery_of_schlick(n):
    result = periphery("schlick", n)
    expected = dense_max(schlick(n), 0.0, epicenter_low(n))
    assert result["max_abs_error"] == pytest.approx(expected, rel=TOLERANCE)
    assert result["rises"] is False
    assert result["zero_at_t"] is None  # only t = 0, where t^n is 0 too


def test_periphery_of_taylor_rises():
    result = periphery("taylor", 64)
    assert result["rises"] is True
    assert result["max_abs_error"] == 1.0


@pytest.mark.parametrize("n, k", [(64.0, 2), (64.0, 3), (200.0, 2)])
def test_periphery_of_lyon_ends_where_the_base_reaches_zero(n, k):
    # The base 1 - n(1 - t)/2^k is flushed to 0 under 2^(-126/2^k) (so that its squarings
    # stay out of float32's subnormal range): the lobe ends at t = 1 - (1 - floor) 2^k/n,
    # a hair above the zero of the base, 1 - 2^k/n.
    result = periphery("lyon", n, squarings=k)
    floor = 2.0 ** (-126.0 / 2**k)
    end = 1 - (1 - floor) * 2**k / n
    assert end - 1e-4 <= result["zero_at_t"] <= end + 1e-12
    assert result["rises"] is False


def test_periphery_of_kuijk_blake_ends_at_b():
    n = 64.0
    b = (n + 65.0) / (5.0 * n + 31.7)
    result = periphery("kuijk-blake", n)
    assert math.cos(b) - 1e-4 <= result["zero_at_t"] <= math.cos(b) + 1e-12


def test_periphery_of_chebyshev_ends_at_its_cutoff():
    n = 64.0
    t_c = 1e-3 ** (1 / n)
    result = periphery("chebyshev", n)
    assert t_c - 1e-4 <= result["zero_at_t"] < t_c


def test_periphery_of_pow2_linear_ends_where_its_base_does():
    n = 64.0
    params = prepare("pow2-linear", n).params
    end = 1 - 1 / params["k"]
    assert end - 1e-4 <= periphery("pow2-linear", n)["zero_at_t"] <= end + 1e-12


def test_periphery_follows_the_epicenter():
    # The periphery t^n < y_e shrinks as y_e falls.
    for epicenter in (0.9, 0.6, 0.1, 1e-3):
        expected = dense_max(schlick(64.0), 0.0, epicenter_low(64.0, epicenter))
        result = periphery("schlick", 64, epicenter=epicenter)
        assert result["max_abs_error"] == pytest.approx(expected, rel=TOLERANCE), epicenter
    assert (
        periphery("schlick", 64, epicenter=1e-3)["max_abs_error"]
        < periphery("schlick", 64)["max_abs_error"]
    )


def test_periphery_with_fitted_methods_refits_on_the_epicenter():
    a_default = prepare("scaled-schlick", 64).params["a"]
    a_wide = prepare("scaled-schlick", 64, epicenter=0.3).params["a"]
    assert a_wide != a_default
    t_low = epicenter_low(64.0, 0.3)
    expected = dense_max(lambda t: t / (a_wide - a_wide * t + t) - t**64, 0.0, t_low)
    assert periphery("scaled-schlick", 64, epicenter=0.3)["max_abs_error"] == pytest.approx(
        expected, rel=TOLERANCE
    )


# ---------------------------------------------------------------------------------------------
# measure


def test_measure_record(method):
    for n in exponents_for(method, (1.0, 37.5, 256.0)):
        record = measure(method, n)
        try:
            result = fit(method, n)
        except ValueError as refused:
            # A fitted family that cannot hold the relative criterion's bound at this n:
            # fit refuses, and the record measures the lobe as prepared (the least bound).
            assert "smallest bound it meets" in str(refused)
            from specshade.fitting.minimax import error_extrema
            from specshade.lobes import prepare

            extrema = error_extrema(prepare(method, n), n)
            assert record["max_rel_error"] == extrema.max_relative_error
            continue
        assert record["method"] == method and record["n"] == n
        assert record["max_rel_error"] == result.max_relative_error
        assert record["argmax_t"] == result.argmax_t
        assert record["monotonic"] == result.monotonic
        assert record["promised_monotonic"] == get_method(method).monotonic
        assert record["max_abs_error"] == max_absolute_error(method, n)
        assert record["periphery"] == periphery(method, n)
        for key, value in operation_counts(method, n).items():
            assert record[key] == value
        json.dumps(record)  # plain data throughout


def test_measure_passes_options_and_epicenter():
    record = measure("pow2-schlick", 64, epicenter=0.5, squarings=5)
    result = fit("pow2-schlick", 64, epicenter=0.5, squarings=5)
    assert record["params"]["squarings"] == 5
    assert record["params"]["k"] == result.params["k"]
    assert record["max_rel_error"] == result.max_relative_error
    assert record["multiplications"] == 6


def test_measure_doc_example():
    record = measure("schlick", 1)
    assert (record["max_rel_error"], record["multiplications"]) == (0.0, 1)


def test_measure_monotonicity_against_promises():
    assert measure("taylor", 64)["monotonic"] is False
    assert measure("schlick", 64)["monotonic"] is True
    for method in METHODS:
        record = measure(method, 16)
        if record["promised_monotonic"]:
            assert record["monotonic"], method


@pytest.mark.parametrize("n", SPECIAL_VALUES)
def test_special_exponents(n):
    if n == 1.0:
        # The one special value in range: Schlick's t / (n - n t + t) is t = t^1 there, so
        # every measure is the rounding error of a few float64 operations.
        expected = dense_max(schlick(n), 0.0, 1.0)
        assert max_absolute_error("schlick", n) == pytest.approx(expected, abs=1e-15)
        assert measure("schlick", n)["max_abs_error"] == pytest.approx(expected, abs=1e-15)
        expected = dense_max(schlick(n), 0.0, epicenter_low(n))
        assert periphery("schlick", n)["max_abs_error"] == pytest.approx(expected, abs=1e-15)
        return
    for function in (measure, periphery, max_absolute_error):
        with pytest.raises(ValueError):
            function("schlick", n)


@pytest.mark.parametrize("epicenter", [0.0, 1.0, -1.0, np.inf, np.nan, "0.6"])
def test_bad_epicenter(epicenter):
    with pytest.raises(ValueError):
        measure("schlick", 8, epicenter=epicenter)
    with pytest.raises(ValueError):
        periphery("schlick", 8, epicenter=epicenter)


def test_bad_method_and_options():
    with pytest.raises(ValueError, match="valid methods"):
        measure("phong", 8)
    with pytest.raises(ValueError):
        max_absolute_error("schlick", 8, squarings=2)
    with pytest.raises(ValueError):
        periphery("lut", 300)


# --------------------------------------------------------------------------- largest_step


@pytest.mark.parametrize("n", [1.0, 7.5, 64.0, 1024.0])
def test_the_exact_lobe_steps_as_t_to_the_n_does(n):
    points = 4097
    step = largest_step("exact", n, points=points)
    # t^n is convex and rising: its largest step is the last, from 1 - h to 1.
    assert step["exact_step"] == pytest.approx(1.0 - (1.0 - 1.0 / (points - 1)) ** n, rel=1e-12)
    assert step["largest_step"] == pytest.approx(step["exact_step"], rel=1e-12)
    assert step["excess"] == 0.0 and step["jumps"] is False
    if n > 1.0:  # at n = 1 every step is h, up to rounding
        assert step["at_t"] == 1.0


def test_a_continuous_method_steps_by_its_slope_at_the_peak():
    # Schlick's t / (n - n t + t) has slope n at t = 1 and is convex: its largest step on
    # a grid of spacing h is the last one, 1 - f(1 - h), written out here.
    n, points = 16.0, 2049
    h = 1.0 / (points - 1)
    t = 1.0 - h
    expected = 1.0 - t / (n - n * t + t)
    step = largest_step("schlick", n, points=points)
    assert step["largest_step"] == pytest.approx(expected, rel=1e-9)
    assert step["jumps"] is False


@pytest.mark.parametrize("points", [1, 0, -5, 2.5, True, "9"])
def test_largest_step_refuses_a_grid_that_is_not_one(points):
    with pytest.raises(ValueError, match="points must be an integer of at least 2"):
        largest_step("exact", 8, points=points)


def test_largest_step_refuses_what_prepare_refuses():
    with pytest.raises(ValueError, match="valid methods are"):
        largest_step("nope", 8)
    with pytest.raises(ValueError, match="squarings"):
        largest_step("pow2-schlick", 8, squarings=99)


@pytest.mark.parametrize("n", [8, 37, 300, 1000])
def test_the_cut_height_of_a_shipped_column_says_what_the_dense_step_says(n):
    """``target_sweep`` passes over columns by the closed form ``cut_height``, ``best`` by
    ``largest_step`` on 2^20 + 1 cosines: both call the same columns jumps."""
    from specshade.defaults import STEP_ALLOWANCE
    from specshade.fitting.family_forms import cut_height
    from specshade.fitting.family_tables import table_columns, tabulated

    verdicts = []
    for family, degrees, squarings, criterion in table_columns():
        if family != "pow2-poly":
            continue
        fit = tabulated(family, n, degrees, squarings, criterion)
        height = cut_height(family, degrees, squarings, fit.coefficients, fit.cut)
        step = largest_step(family, n, degree=degrees[0], squarings=squarings, criterion=criterion)
        assert (height > STEP_ALLOWANCE) == step["jumps"], (degrees, squarings, criterion)
        if step["jumps"]:  # the jump is the lobe's height at the cut
            assert step["largest_step"] == pytest.approx(height, abs=2e-3)
        verdicts.append(step["jumps"])
    # The fitter holds every column continuous: none jumps, by either measure.
    assert verdicts and not any(verdicts)
