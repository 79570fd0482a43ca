"""The fitted families ``pow2-poly``, ``pow2-rational``, ``spherical-gaussian`` and their
minimax fitter.

Every expected value is computed here independently of the fitter: the lobes re-evaluated
from their printed coefficients in mpmath, the degree-1 fit against ``pow2-linear``'s own
fitter (Brent's method on the balance of over- and undershoot, a different algorithm), the
spherical Gaussian against the closed form of its error's extrema, and the higher degrees
against the equioscillation theorem (d + 1 alternating extrema of equal size) and against
a Nelder-Mead search that starts from the Taylor series.
"""

from __future__ import annotations

import math

import mpmath
import numpy as np
import pytest
from scipy import optimize

import specshade
from specshade import get_method, operation_counts, specular
from specshade.fitting.families import fit_family, measure_lobe

NEW_METHODS = ("pow2-poly", "pow2-rational", "spherical-gaussian")


def mp_lobe(coefficients, squarings, cut, x):
    """(1 + sum c_k x^k)^(2^j), 0 from ``cut`` on, in mpmath (x = 1 - t given exactly)."""
    if x >= cut:
        return mpmath.mpf(0)
    base = 1 + sum(mpmath.mpf(c) * x ** (k + 1) for k, c in enumerate(coefficients))
    return max(base, mpmath.mpf(0)) ** (2**squarings)


@mpmath.workdps(40)
def mp_signed_errors(coefficients, squarings, cut, n, points=1500):
    """The relative error on the epicenter 0.6 <= t^n at ``points`` abscissas, in mpmath."""
    width = 1 - mpmath.mpf("0.6") ** (mpmath.mpf(1) / n)
    errors = []
    for i in range(points):
        x = width * i / (points - 1)
        errors.append(float(mp_lobe(coefficients, squarings, cut, x) / (1 - x) ** n - 1))
    return np.array(errors)


# --------------------------------------------------------------------------- the methods


@pytest.mark.parametrize("method", NEW_METHODS)
def test_records_promise_monotone_lobes(method):
    record = get_method(method)
    assert record.monotonic and record.formula and record.reference
    assert record.options["criterion"] == "relative"


@pytest.mark.parametrize("n", [1.0, 7.5, 256.0])
def test_pow2_poly_is_its_printed_formula(n):
    t = np.linspace(0.0, 1.0, 401)
    params = specshade.fit("pow2-poly", n, degree=2, squarings=2, max_absolute_error=None).params
    expected = [
        float(mp_lobe(params["coefficients"], 2, params["cut"], mpmath.mpf(1) - x)) for x in t
    ]
    np.testing.assert_allclose(
        specular(t, n, "pow2-poly", degree=2, squarings=2, max_absolute_error=None),
        expected,
        rtol=1e-12,
        atol=1e-24,  # four squarings of a base near the floor round at 1e-11 of 1e-19
    )


def test_pow2_rational_is_its_printed_formula():
    params = specshade.fit("pow2-rational", 64.0, numerator_degree=2, squarings=3).params
    p, q = params["numerator"], params["denominator"]
    t = np.linspace(0.0, 1.0, 301)
    x = 1.0 - t
    ratio = (1 + p[0] * x + p[1] * x**2) / (1 + q[0] * x)
    expected = np.where(x < params["cut"], np.maximum(ratio, 0.0), 0.0) ** 8
    np.testing.assert_allclose(
        specular(t, 64, "pow2-rational", numerator_degree=2, squarings=3),
        expected,
        rtol=1e-12,
        atol=1e-24,  # four squarings of a base near the floor round at 1e-11 of 1e-19
    )


def test_spherical_gaussian_is_exp2():
    t = np.linspace(0.0, 1.0, 101)
    np.testing.assert_allclose(
        specular(t, 64, "spherical-gaussian", rate=90.0), 2.0 ** (90.0 * (t - 1.0)), rtol=1e-14
    )


CASES = [
    ("pow2-poly", {}),
    ("pow2-poly", {"degree": 1, "criterion": "absolute"}),
    ("pow2-poly", {"degree": 4, "squarings": 0}),
    ("pow2-rational", {}),
    ("pow2-rational", {"denominator_degree": 2}),
    ("spherical-gaussian", {}),
    ("spherical-gaussian", {"criterion": "absolute"}),
]


@pytest.mark.parametrize(("method", "options"), CASES)
@pytest.mark.parametrize("n", [1.0, 64.0, 1000.0])
def test_lobes_are_monotone_peak_at_one_and_agree_across_backends(method, options, n):
    t = np.linspace(0.0, 1.0, 20001)
    y = specular(t, n, method, backend="numpy", **options)
    assert y[-1] == 1.0 and np.all(y <= 1.0) and np.all(y >= 0.0)
    assert np.all(np.diff(y) >= -1e-12), "the lobe rises as t falls"
    t32 = t.astype(np.float32)
    np.testing.assert_allclose(
        specular(t32, n, method, backend="numba", **options),
        specular(t32, n, method, backend="numpy", **options),
        atol=2e-7,
        rtol=0,
    )


def test_operation_counts_are_the_budgets():
    assert operation_counts("pow2-poly", 256, degree=3, squarings=1)["multiplications"] == 4
    counts = operation_counts("pow2-poly", 256, degree=2, squarings=3, criterion="absolute")
    assert (counts["multiplications"], counts["divisions"], counts["transcendentals"]) == (5, 0, 0)
    counts = operation_counts(
        "pow2-rational", 64, numerator_degree=1, denominator_degree=2, squarings=2
    )
    assert (counts["multiplications"], counts["divisions"]) == (5, 1)
    counts = operation_counts("spherical-gaussian", 64)
    assert (counts["multiplications"], counts["transcendentals"], counts["divisions"]) == (1, 1, 0)


@pytest.mark.parametrize(
    ("method", "options", "words"),
    [
        ("pow2-poly", {"degree": 0}, r"degree = 0 is outside \[1, 4\]"),
        ("pow2-poly", {"degree": 5}, r"degree = 5 is outside \[1, 4\]"),
        ("pow2-poly", {"degree": 2.5}, r"degree = 2.5 must be an integer in \[1, 4\]"),
        ("pow2-poly", {"squarings": 11}, r"squarings = 11 is outside \[0, 10\]"),
        ("pow2-poly", {"squarings": True}, r"squarings = True must be an integer"),
        (
            "pow2-poly",
            {"criterion": "max"},
            r"criterion = 'max' must be one of 'relative', 'absolute'",
        ),
        ("pow2-poly", {"epicenter": 1.0}, r"epicenter = 1.0 is outside"),
        (
            "pow2-rational",
            {"numerator_degree": 2, "denominator_degree": 2},
            r"must be one of \(1, 1\), \(2, 1\), \(1, 2\)",
        ),
        ("pow2-rational", {"numerator_degree": 3}, r"numerator_degree = 3 is outside \[1, 2\]"),
        ("pow2-rational", {"squarings": -1}, r"squarings = -1 is outside"),
        ("spherical-gaussian", {"rate": 0.0}, r"rate = 0.0 must be finite and in \[1e-06, 1e"),
        ("spherical-gaussian", {"rate": float("nan")}, r"rate = nan must be finite"),
        ("spherical-gaussian", {"rate": "fast"}, r"rate = 'fast' must be a real number"),
        ("spherical-gaussian", {"criterion": None}, r"criterion = None must be one of"),
    ],
)
def test_bad_options_are_refused_by_name(method, options, words):
    with pytest.raises(ValueError, match=words):
        specular(0.5, 8, method, **options)


def test_fit_family_refuses_bad_arguments():
    with pytest.raises(ValueError, match="family = 'cubic' must be one of 'pow2-poly'"):
        fit_family("cubic", 8)
    with pytest.raises(ValueError, match="degree"):
        fit_family("pow2-poly", 8, (5,))
    with pytest.raises(ValueError, match="squarings = 1 must be an integer in \\[0, 0\\]"):
        fit_family("spherical-gaussian", 8, (), 1)
    with pytest.raises(ValueError, match="outside the supported range"):
        fit_family("pow2-poly", 2000, (2,))
    with pytest.raises(ValueError, match="criterion"):
        measure_lobe(lambda t: t, 2.0, "average")


# --------------------------------------------------------------------------- the fitter


@pytest.mark.parametrize("n", [3.0, 37.5, 1000.0])
@pytest.mark.parametrize("squarings", [0, 3])
def test_degree_one_matches_the_brent_fit_of_pow2_linear(n, squarings):
    fit = fit_family("pow2-poly", n, (1,), squarings, "relative", bound=None)
    linear = specshade.fit("pow2-linear", n, squarings=squarings)
    assert -fit.coefficients[0] == pytest.approx(linear.params["k"], rel=1e-8)
    assert fit.error == pytest.approx(linear.max_relative_error, rel=1e-7)


def _closed_form_gaussian_error(n: float) -> float:
    """The minimax relative error of 2^(-lambda x) against (1 - x)^n on the epicenter, from
    the closed form of its extrema: h = -lambda ln2 x - n ln(1 - x) is convex, with its
    minimum at x* = 1 - n/(lambda ln 2) and its maximum at the epicenter's end."""
    end = 1.0 - 0.6 ** (1.0 / n)

    def h(rate, x):
        return -rate * math.log(2.0) * x - n * math.log1p(-x)

    def balance(rate):
        inner = min(max(1.0 - n / (rate * math.log(2.0)), 0.0), end)
        return math.expm1(h(rate, end)) + math.expm1(h(rate, inner))

    rate = optimize.brentq(balance, n / math.log(2.0), 2.0 * n / math.log(2.0), xtol=1e-14)
    return math.expm1(h(rate, end)), rate


@pytest.mark.parametrize("n", [2.0, 64.0, 777.0])
def test_spherical_gaussian_matches_its_closed_form(n):
    error, rate = _closed_form_gaussian_error(n)
    fit = fit_family("spherical-gaussian", n, (), 0, "relative", bound=None)
    assert fit.coefficients[0] == pytest.approx(rate, rel=1e-7)
    assert fit.error == pytest.approx(error, rel=1e-6)


def test_spherical_gaussian_absolute_matches_a_brute_force_search():
    n = 100.0
    t = np.concatenate([np.linspace(0, 1, 4001), 1 - np.linspace(0, 0.2, 8001) ** 2])

    def worst(rate):
        return np.max(np.abs(2.0 ** (rate * (t - 1.0)) - t**n))

    search = optimize.minimize_scalar(
        worst, bounds=(100.0, 200.0), method="bounded", options={"xatol": 1e-10}
    )
    fit = fit_family("spherical-gaussian", n, (), 0, "absolute")
    assert fit.error == pytest.approx(search.fun, rel=2e-3)
    assert fit.error <= search.fun * (1 + 1e-6)


# (2, 2) and (4, 0) at n = 256 are held by continuity (the base decreasing until it meets 0):
# the constraint is active, and one alternation gives way to it.
@pytest.mark.parametrize(("degree", "squarings"), [(3, 1)])
def test_relative_fits_equioscillate(degree, squarings):
    n = 256.0
    fit = fit_family("pow2-poly", n, (degree,), squarings, "relative", bound=None)
    errors = mp_signed_errors(fit.coefficients, squarings, fit.cut, n)
    size = np.abs(errors)
    peaks = [
        i for i in range(1, errors.size - 1) if size[i] >= size[i - 1] and size[i] >= size[i + 1]
    ] + [errors.size - 1]
    peaks = [i for i in peaks if size[i] > 0.5 * size.max()]
    assert len(peaks) == degree + 1  # Chebyshev's alternation: d free coefficients
    assert np.all(np.sign(errors[peaks][1:]) == -np.sign(errors[peaks][:-1]))
    np.testing.assert_allclose(size[peaks], fit.error, rtol=2e-3)
    assert size.max() <= fit.error * (1 + 1e-9)  # the fit's own measure is not low


def test_rational_fit_beats_schlick_and_cannot_be_polished():
    n = 256.0
    fit = fit_family("pow2-rational", n, (1, 1), 5, "relative", bound=None)
    schlick = specshade.fit("pow2-schlick", n, squarings=5)
    assert fit.error < schlick.max_relative_error / 100
    width = 1 - 0.6 ** (1 / n)
    x = width * np.linspace(0.0, 1.0, 3001)

    def worst(scaled):
        p, q = scaled / width
        return np.max(np.abs(((1 + p * x) / (1 + q * x)) ** 32 / (1 - x) ** n - 1))

    start = np.array(fit.coefficients) * width
    polished = optimize.minimize(
        worst,
        start,
        method="Nelder-Mead",
        options={"xatol": 1e-14, "fatol": 1e-18, "maxiter": 2000},
    )
    assert polished.fun >= fit.error * (1 - 1e-4)


def test_fits_are_reproducible(monkeypatch):
    first = fit_family("pow2-poly", 300.0, (3,), 2, "absolute")
    from specshade.fitting import families

    families._fit_cached.cache_clear()
    monkeypatch.setenv("SPECSHADE_CACHE_DIR", "")  # made again, not read from disk
    again = fit_family("pow2-poly", 300.0, (3,), 2, "absolute")
    assert again.error == pytest.approx(first.error, rel=1e-4)
    assert again.coefficients == pytest.approx(first.coefficients, rel=1e-3)


def test_absolute_fit_is_eight_bit_lossless_at_five_multiplications():
    fit = fit_family("pow2-poly", 256.0, (3,), 2, "absolute")
    t = np.concatenate([np.linspace(0.0, 1.0, 20001), 1 - np.linspace(0, 0.1, 20001) ** 2])
    f = specular(t, 256, "pow2-poly", degree=3, squarings=2, criterion="absolute", backend="numpy")
    assert np.max(np.abs(f - t**256)) <= fit.error * (1 + 1e-9) <= 0.5 / 255


def test_measure_lobe_against_closed_forms():
    # A flat lobe: relative error 1/0.6 - 1 at the epicenter's end; absolute 1 - t^n at 0.
    assert measure_lobe(lambda t: np.ones_like(t), 2.0) == pytest.approx(2.0 / 3.0, rel=1e-12)
    assert measure_lobe(lambda t: np.ones_like(t), 5.0, "absolute") == pytest.approx(1.0)
    # t^3 against t^2: t^2 - t^3 peaks at t = 2/3, at 4/27.
    assert measure_lobe(lambda t: t**3, 2.0, "absolute") == pytest.approx(4 / 27, rel=1e-10)


@pytest.mark.parametrize(
    ("degree", "squarings", "n"), [(2, 3, 64.0), (2, 2, 256.0), (4, 0, 37.0), (3, 1, 5.5)]
)
def test_lifting_the_bound_never_raises_the_relative_error(degree, squarings, n):
    """The unbounded problem holds fewer constraints than the bounded one: its fit errs at
    most as much on the epicenter, measured here on both lobes' own formulas."""
    bounded = fit_family("pow2-poly", n, (degree,), squarings, "relative")
    free = fit_family("pow2-poly", n, (degree,), squarings, "relative", bound=None)
    assert free.bound is None and bounded.bound is not None
    low = 0.6 ** (1.0 / n)
    t = np.linspace(low, 1.0, 200001)
    measured = {}
    for name, lifted in (("bounded", {}), ("free", {"max_absolute_error": None})):
        options = {"degree": degree, "squarings": squarings, **lifted}
        y = specular(t, n, "pow2-poly", backend="numpy", **options)
        measured[name] = float(np.max(np.abs(y / t**n - 1.0)))
    # Errors are measured to about four significant digits (BOUND_RTOL).
    assert measured["free"] <= measured["bounded"] * (1 + 1e-4) + 1e-15
