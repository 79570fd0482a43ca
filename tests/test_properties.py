"""Properties every method promises, checked by hypothesis on random exponents and cosines.

* the peak: $f(1) = 1$ (a polynomial to a stated number of ulps);
* the range: $0 \\le f \\le 1$ on [0, 1];
* monotonicity wherever ``get_method(m).monotonic`` promises it;
* the fitted error bound, ``fit(m, n).max_relative_error``, on random cosines of the
  epicenter (pbrt's ``FastExp.Accuracy`` sweep, with input, fast and exact value printed on
  failure);
* the same result for any array shape.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra import numpy as hnp

from conftest import (
    METHODS,
    describe_failures,
    epicenter_low,
    exponent_upper_bound,
    slow_families,
)
from specshade import fit, get_method, specular
from specshade.fitting.families import FAMILIES
from specshade.lobes import prepare

EPS = np.finfo(np.float64).eps
# Slack on a relative error for the rounding of the measurement itself (f/t^n - 1 in float64).
BOUND_SLACK = 1e-9
# A monotone formula evaluated in float64 may still step back by a few rounding errors.
MONOTONE_ULPS = 8

MONOTONE_METHODS = tuple(m for m in METHODS if get_method(m).monotonic)
SEEDS = st.integers(min_value=0, max_value=2**32 - 1)


# The fitted families fit on demand at every new exponent (seconds each, under the relative
# criterion's bound): they draw from these, the shipped integers and a few between them.
FAMILY_EXPONENTS = (1.0, 1.5, 2.0, 3.7, 8.0, 16.5, 37.0, 64.0, 255.0, 300.5, 777.0, 1024.0)


def exponents(method: str, low: float = 1.0, high: float | None = None):
    high = (
        exponent_upper_bound(method) if high is None else min(high, exponent_upper_bound(method))
    )
    if method in FAMILIES:
        return st.sampled_from([n for n in FAMILY_EXPONENTS if low <= n <= high])
    return st.floats(min_value=low, max_value=high, allow_nan=False, allow_infinity=False)


def lobe_cosines(seed: int, n: float, size: int = 400) -> np.ndarray:
    """Sorted random cosines on [0, 1], most of them where the lobe is not negligible."""
    rng = np.random.default_rng(seed)
    low = 1e-8 ** (1.0 / n)
    t = np.concatenate([rng.random(size // 4), low + (1 - low) * rng.random(size - size // 4)])
    return np.sort(np.concatenate([t, [0.0, 1.0]]))


def peak_tolerance(method: str, n: float, **options) -> float:
    """How far $f(1)$ may sit from 1.

    Chebyshev: the map $x = s t + o$ cancels at $t = 1$ ($s \\approx 2/(1 - t_c)$), and the
    interpolant's slope there is $p'(1) = n (1 - t_c)/2$, so the map's rounding reaches the
    value amplified about $2n$ times; Horner adds about two ulps per degree. Everything else
    is exact at the peak: $\\arccos 1 = 0$, $k + (1 - k) = 1$ exactly for $k \\ge 1/2$, and the
    table holds $1^n = 1$.
    """
    if method == "chebyshev":
        degree = options.get("degree", get_method("chebyshev").options["degree"])
        return 4 * (n + degree) * EPS
    return 0.0


@pytest.mark.parametrize("method", slow_families())
@settings(deadline=None, max_examples=30)
@given(data=st.data())
def test_peak_is_one(method, data):
    n = data.draw(exponents(method), label="n")
    y = float(specular(1.0, n, method))
    assert abs(y - 1.0) <= peak_tolerance(method, n), (n, y)


@pytest.mark.parametrize("method", ["pow2-schlick", "pow2-linear"])
@settings(deadline=None, max_examples=30)
@given(n=st.floats(1.0, 1024.0), squarings=st.integers(0, 10))
def test_peak_with_any_number_of_squarings(method, n, squarings):
    # For k < 1/2 the sum k + (1 - k) may round once; j squarings double that error j times.
    y = float(specular(1.0, n, method, squarings=squarings))
    assert abs(y - 1.0) <= 2.0 ** (squarings + 1) * EPS, (n, squarings, y)


@pytest.mark.parametrize("method", slow_families())
@pytest.mark.parametrize("dtype", [np.float32, np.float64])
@settings(deadline=None, max_examples=25)
@given(data=st.data(), seed=SEEDS)
def test_range_is_zero_to_one(method, dtype, data, seed):
    n = data.draw(exponents(method), label="n")
    t = lobe_cosines(seed, n).astype(dtype)
    y = specular(t, n, method)
    bad = ~((y >= 0) & (y <= 1))
    assert not bad.any(), describe_failures(t, y, t.astype(np.float64) ** n, bad)


@pytest.mark.parametrize("method", slow_families(MONOTONE_METHODS))
@settings(deadline=None, max_examples=30)
@given(data=st.data(), seed=SEEDS)
def test_monotone_where_promised(method, data, seed):
    n = data.draw(exponents(method), label="n")
    t = lobe_cosines(seed, n)
    y = specular(t, n, method)
    step = np.diff(y)
    bad = step < -MONOTONE_ULPS * EPS * np.maximum(y[1:], y[:-1])
    assert not bad.any(), describe_failures(t[1:], y[1:], y[:-1], bad)


@pytest.mark.parametrize(
    "method, options",
    [
        ("lyon", {"squarings": 0}),
        ("lyon", {"squarings": 5}),
        ("power-angle", {"squarings": 0}),
        ("power-angle", {"squarings": 6}),
        ("lut", {"interpolation": "nearest"}),
        ("lut", {"samples": 64}),
        ("kuijk-blake", {"constants": "printed"}),
        ("pow2-schlick", {"squarings": 0}),
        ("pow2-schlick", {"squarings": 5}),
        ("pow2-linear", {"squarings": 5}),
    ],
)
@settings(deadline=None, max_examples=20)
@given(data=st.data(), seed=SEEDS)
def test_monotone_with_options(method, options, data, seed):
    n = data.draw(exponents(method), label="n")
    t = lobe_cosines(seed, n)
    y = specular(t, n, method, **options)
    bad = np.diff(y) < -MONOTONE_ULPS * EPS * np.maximum(y[1:], y[:-1])
    assert not bad.any(), describe_failures(t[1:], y[1:], y[:-1], bad)


def assert_within_fitted_bound(method: str, n: float, seed: int, **options):
    if "max_absolute_error" in get_method(method).options:
        # The epicenter alone: the families at every n, the relative criterion's bound lifted.
        options = {"max_absolute_error": None, **options}
    result = fit(method, n, **options)
    rng = np.random.default_rng(seed)
    low = epicenter_low(n)
    t = np.concatenate([low + (1 - low) * rng.random(300), [low, 1.0, result.argmax_t]])
    t = t[t >= low]
    fast = specular(t, n, method, **options)
    exact = t**n
    error = np.abs(fast / exact - 1)
    bad = error > result.max_relative_error + BOUND_SLACK
    assert not bad.any(), (
        f"{method} n = {n!r}: documented bound {result.max_relative_error!r}\n"
        + describe_failures(t, fast, exact, bad)
    )


@pytest.mark.parametrize("method", slow_families())
@settings(deadline=None, max_examples=25)
@given(n=st.floats(1.0, 256.0), seed=SEEDS)
def test_fitted_error_bound_holds_on_the_epicenter(method, n, seed):
    assert_within_fitted_bound(method, n, seed)


@pytest.mark.parametrize(
    "method, options",
    [
        ("taylor", {"terms": 5}),
        ("chebyshev", {"degree": 3}),
        ("lyon", {"squarings": 4}),
        ("pow2-schlick", {"squarings": 5}),
        ("pow2-linear", {"squarings": 1}),
        ("scaled-schlick", {"a": 1.5}),
    ],
)
@settings(deadline=None, max_examples=15)
@given(n=st.floats(1.0, 256.0), seed=SEEDS)
def test_fitted_error_bound_holds_with_options(method, options, n, seed):
    if "a" in options:
        options = {"a": options["a"] * n}
    assert_within_fitted_bound(method, n, seed, **options)


@settings(deadline=None, max_examples=15)
@given(n=st.floats(256.0, 1024.0), seed=SEEDS)
def test_fitted_error_bound_holds_beyond_the_tables(n, seed):
    for method in ("scaled-schlick", "pow2-schlick", "pow2-linear"):
        assert_within_fitted_bound(method, n, seed)


# ---------------------------------------------------------------------------------------------
# Inequalities that follow from the formulas, each with its one-line proof.


@settings(deadline=None, max_examples=30)
@given(n=st.floats(1.0, 1024.0), seed=SEEDS)
def test_schlick_lies_above_the_exact_lobe(n, seed):
    # t/(n - n t + t) >= t^n  <=>  (1 - s)^-(n-1) >= 1 + (n - 1) s with s = 1 - t (Bernoulli).
    t = lobe_cosines(seed, n)
    fast, exact = specular(t, n, "schlick"), t**n
    bad = fast < exact * (1 - 4 * EPS)
    assert not bad.any(), describe_failures(t, fast, exact, bad)


@settings(deadline=None, max_examples=30)
@given(n=st.floats(1.0, 1024.0), k=st.integers(0, 10), seed=SEEDS)
def test_lyon_side_of_the_exact_lobe(n, k, seed):
    # With r = n / 2^k: t^r >= 1 - r (1 - t) for r >= 1 and <= for r <= 1 (Bernoulli), so the
    # lobe is too narrow for 2^k < n and too wide for 2^k > n.
    t = lobe_cosines(seed, n)
    fast, exact = specular(t, n, "lyon", squarings=k), t**n
    slack = 8 * (n + 1) * EPS  # 1 - s (1 - t) rounds by about 2 s ulps; ^2^k: about 2 n ulps
    bad = fast > exact + slack if 2**k <= n else fast < exact - slack
    assert not bad.any(), describe_failures(t, fast, exact, bad)


@settings(deadline=None, max_examples=30)
@given(
    n=st.floats(1.0, 256.0),
    ratio=st.floats(1.0001, 4.0),
    squarings=st.integers(0, 5),
    seed=SEEDS,
)
def test_free_parameters_lower_the_lobe(n, ratio, squarings, seed):
    # The fitter's premise: a larger a (or k) gives a lower lobe at every t < 1.
    t = lobe_cosines(seed, n)[:-1]
    t = t[t < 1.0]
    a = 1.2 * n
    assert np.all(
        specular(t, n, "scaled-schlick", a=a) >= specular(t, n, "scaled-schlick", a=a * ratio)
    )
    k = n / 2.0**squarings
    for method in ("pow2-schlick", "pow2-linear"):
        low = specular(t, n, method, squarings=squarings, k=k * ratio)
        high = specular(t, n, method, squarings=squarings, k=k)
        assert np.all(high >= low - 2.0 ** (squarings + 3) * EPS)


# ---------------------------------------------------------------------------------------------
# The source paper's Fig. 1: a truncated Taylor series rises again.


@pytest.mark.parametrize("n", [8.0, 16.0, 64.0, 256.0])
def test_taylor_rises_again_past_some_angle(n):
    # 1 - n u/2 + n(3n - 2) u^2/24, u = theta^2, has its minimum at u* = 6/(3n - 2), inside
    # the lobe's quarter turn for n >= 2, and grows from there on.
    theta_min = math.sqrt(6 / (3 * n - 2))
    assert theta_min < math.pi / 2
    theta = np.linspace(0.0, math.pi / 2, 20001)
    y = specular(np.cos(theta), n, "taylor")
    turn = int(np.argmin(y))
    assert theta[turn] == pytest.approx(theta_min, abs=2 * theta[1])
    assert y[turn] < y[-1] and np.all(np.diff(y[turn:]) >= -4 * EPS)
    assert y[-1] > 0.4 > np.cos(theta[-1]) ** n  # where the exact lobe is 0
    assert not fit("taylor", n).monotonic
    assert not get_method("taylor").monotonic


def test_taylor_with_an_even_number_of_terms_falls_below_zero_instead():
    # 1 - n u/2 with a negative leading coefficient goes negative; the clamp holds it at 0.
    theta = np.linspace(0.0, math.pi / 2, 2001)
    y = specular(np.cos(theta), 64, "taylor", terms=2)
    assert y.min() == 0.0
    assert np.all(np.diff(y) <= 0)  # as a function of the angle it only falls


# ---------------------------------------------------------------------------------------------
# Shape independence for random arrays


@pytest.mark.parametrize("method", slow_families())
@settings(deadline=None, max_examples=15)
@given(
    t=hnp.arrays(
        dtype=st.sampled_from([np.float32, np.float64]),
        shape=hnp.array_shapes(min_dims=0, max_dims=3, min_side=0, max_side=4),
        elements=st.floats(-2.0, 2.0, width=32) | st.sampled_from([np.nan, np.inf, -np.inf]),
    ),
    data=st.data(),
)
def test_any_shape_equals_elementwise(method, t, data):
    n = data.draw(exponents(method), label="n")
    y = specular(t, n, method)
    assert np.shape(y) == t.shape and y.dtype == t.dtype
    elementwise = np.array([specular(x, n, method) for x in t.ravel()], dtype=t.dtype)
    np.testing.assert_array_equal(np.ravel(y), elementwise)


def test_prepared_parameters_do_not_depend_on_the_cosines():
    first = prepare("pow2-schlick", 37.5).params
    specular(np.linspace(0, 1, 11), 37.5, "pow2-schlick")
    assert prepare("pow2-schlick", 37.5).params == first
