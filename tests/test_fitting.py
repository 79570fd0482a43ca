"""The minimax fitter :func:`specshade.fit` and its pieces in :mod:`specshade.fitting.minimax`.

The fitted errors are checked against a brute-force minimax written here: a dense float64
grid with scipy's bounded refinement for the error of one parameter, and scipy's bounded
scalar minimization of that error over the parameter (a different algorithm from the
library's balance of overshoot and undershoot), and against an mpmath maximization.
"""

from __future__ import annotations

import math

import mpmath as mp
import numpy as np
import pytest
from scipy import optimize

from conftest import METHODS, epicenter_low, exponents_for
from specshade import FitResult, fit, get_method, specular
from specshade.fitting import error_extrema, is_monotonic
from specshade.fitting.minimax import relative_error, solve_minimax, theta_of
from specshade.lobes import Prepared, prepare

# "Right to 4 significant digits."
SIGNIFICANT = 5e-5
# Equioscillation: overshoot and undershoot agree to the solver's tolerance.
BALANCE = 1e-9
# One error measured two ways (the fitter's grid and refinement, and a computation here).
MEASURED = 1e-9


# ---------------------------------------------------------------------------------------------
# An independent brute-force minimax


def lobe_of(method: str, n: float, squarings: int | None):
    """The fitted form as a function of ``(t, p)``, written out here."""
    if method == "scaled-schlick":
        return lambda t, a: t / (a - a * t + t)
    if method == "pow2-schlick":
        return lambda t, k: (t / (k - k * t + t)) ** (2**squarings)
    if method == "pow2-linear":
        return lambda t, k: np.maximum(1.0 - k * (1.0 - t), 0.0) ** (2**squarings)
    raise AssertionError(method)


def brute_force_max_error(lobe, p: float, n: float, t_low: float, points: int = 20001):
    """Largest |f/t^n - 1| on [t_low, 1]: a dense grid, every local extremum refined."""

    def error(t):
        return lobe(t, p) / t**n - 1.0

    t = np.linspace(t_low, 1.0, points)
    e = error(t)
    best = float(np.max(np.abs(e)))
    for sign in (1.0, -1.0):
        v = sign * e
        interior = np.flatnonzero((v[1:-1] >= v[:-2]) & (v[1:-1] >= v[2:])) + 1
        for i in interior:
            r = optimize.minimize_scalar(
                lambda x: -sign * float(error(np.float64(x))),
                bounds=(t[i - 1], t[i + 1]),
                method="bounded",
                options={"xatol": 1e-15},
            )
            best = max(best, -float(r.fun))
    return best


def brute_force_minimax(method: str, n: float, squarings: int | None):
    """``(p, error)``: the parameter minimizing the largest error, by bounded Brent."""
    lobe = lobe_of(method, n, squarings)
    t_low = epicenter_low(n)
    guess = 1.2 * n if method == "scaled-schlick" else n / 2.0**squarings
    result = optimize.minimize_scalar(
        lambda p: brute_force_max_error(lobe, p, n, t_low),
        bounds=(guess / 3, guess * 3),
        method="bounded",
        options={"xatol": 1e-11 * guess, "maxiter": 500},
    )
    return float(result.x), float(result.fun)


@pytest.mark.parametrize(
    "method, n, squarings",
    [
        ("scaled-schlick", 2.0, None),
        ("scaled-schlick", 23.0, None),
        ("scaled-schlick", 200.0, None),
        ("pow2-schlick", 7.0, 2),
        ("pow2-schlick", 64.0, 3),
        ("pow2-schlick", 255.0, 5),
        ("pow2-linear", 37.5, 3),
        ("pow2-linear", 128.0, 1),
    ],
)
def test_fit_matches_brute_force_minimax(method, n, squarings):
    options = {} if squarings is None else {"squarings": squarings}
    result = fit(method, n, **options)
    p, error = brute_force_minimax(method, n, squarings)
    name = get_method(method).free_parameter
    assert result.params[name] == pytest.approx(p, rel=SIGNIFICANT)
    assert result.max_relative_error == pytest.approx(error, rel=SIGNIFICANT)
    # And the library's error at its own parameter, measured by the brute force.
    own = brute_force_max_error(
        lobe_of(method, n, squarings), result.params[name], n, epicenter_low(n)
    )
    assert result.max_relative_error == pytest.approx(own, rel=MEASURED)


@pytest.mark.parametrize("n", [8.0, 64.0, 256.0, 1000.0])
def test_fitted_error_against_mpmath(n):
    # e(t) = t^(1-n) / (a + (1 - a) t) - 1 at the fitted a. Its derivative vanishes where
    # (1 - n)(a + (1 - a) t) = (1 - a) t, at t* = a (n - 1) / (n (a - 1)); the other
    # candidates are the ends of the epicenter. Evaluated in 30 digits, and t* confirmed as
    # the root of e' by mpmath.findroot on a bracket.
    result = fit("scaled-schlick", n)
    with mp.workdps(30):
        a, nn = mp.mpf(result.params["a"]), mp.mpf(n)
        low = mp.mpf(0.6) ** (1 / nn)

        def e(t):
            return t ** (1 - nn) / (a + (1 - a) * t) - 1

        def slope(t):
            d = a + (1 - a) * t
            return ((1 - nn) * t ** (-nn) * d - t ** (1 - nn) * (1 - a)) / d**2

        critical = a * (nn - 1) / (nn * (a - 1))
        assert low < critical < 1
        root = mp.findroot(slope, (low, mp.mpf(1)), solver="anderson")
        assert abs(root - critical) < mp.mpf(10) ** -20
        expected = max(abs(e(low)), abs(e(critical)), abs(e(mp.mpf(1))))
    assert result.max_relative_error == pytest.approx(float(expected), rel=MEASURED)
    # At the optimum the two extrema are equal: argmax_t is one of them.
    assert min(abs(result.argmax_t - float(low)), abs(result.argmax_t - float(critical))) < 1e-6


# ---------------------------------------------------------------------------------------------
# What a fit reports


@pytest.mark.parametrize(
    "method, n, options",
    [
        ("scaled-schlick", 2.0, {}),
        ("scaled-schlick", 64.0, {}),
        ("scaled-schlick", 1024.0, {}),
        ("scaled-schlick", 37.5, {"epicenter": 0.5}),
        ("pow2-schlick", 64.0, {}),
        ("pow2-schlick", 200.0, {"squarings": 0}),
        ("pow2-schlick", 200.0, {"squarings": 5}),
        ("pow2-linear", 100.5, {}),
        ("pow2-linear", 16.0, {"squarings": 2}),
    ],
)
def test_equioscillation(method, n, options):
    result = fit(method, n, **options)
    assert result.overshoot > 0 and result.undershoot > 0
    assert abs(result.overshoot - result.undershoot) <= BALANCE * result.max_relative_error
    assert result.max_relative_error == max(result.overshoot, result.undershoot)


@pytest.mark.parametrize("method", METHODS)
def unbounded(method: str) -> dict:
    """The option that lifts the relative criterion's bound, for the methods that take it:
    these tests look at the epicenter alone, at every n."""
    return (
        {"max_absolute_error": None} if "max_absolute_error" in get_method(method).options else {}
    )


def test_argmax_lies_in_the_epicenter(method):
    for n in exponents_for(method, (2.0, 37.5, 64.0, 256.0, 1000.0)):
        result = fit(method, n, max_absolute_error=None)
        if result.max_relative_error == 0:
            # No error to place: then the lobe is t^n itself on the epicenter.
            t = np.linspace(epicenter_low(n), 1.0, 1001)
            np.testing.assert_allclose(
                specular(t, n, method, **unbounded(method)), t**n, rtol=1e-15, atol=0.0
            )
            continue
        assert epicenter_low(n) <= result.argmax_t <= 1.0
        assert result.argmax_theta == pytest.approx(math.acos(result.argmax_t), rel=1e-15)
        # The error is reached there.
        y = specular(result.argmax_t, n, method, **unbounded(method))
        reached = abs(y / result.argmax_t**n - 1)
        assert reached == pytest.approx(result.max_relative_error, rel=MEASURED, abs=1e-15)


def test_argmax_follows_the_epicenter_option():
    for epicenter in (0.3, 0.5, 0.8):
        result = fit("schlick", 64, epicenter=epicenter)
        # Schlick's error grows away from the peak: the largest is at the epicenter's end.
        assert result.argmax_t == pytest.approx(epicenter_low(64, epicenter), rel=MEASURED)
        t = result.argmax_t
        assert result.max_relative_error == pytest.approx(
            t / (64 - 64 * t + t) / t**64 - 1, rel=MEASURED
        )


def test_wider_epicenter_means_larger_minimax_error():
    errors = [fit("scaled-schlick", 64, epicenter=e).max_relative_error for e in (0.8, 0.6, 0.4)]
    assert errors[0] < errors[1] < errors[2]


@pytest.mark.parametrize("n", [1.0, 2.0, 64.0, 1024.0])
def test_schlick_is_monotonic(n):
    assert fit("schlick", n).monotonic


@pytest.mark.parametrize("n", [2.0, 8.0, 64.0, 256.0, 1024.0])
def test_taylor_is_not_monotonic(n):
    assert not fit("taylor", n).monotonic


@pytest.mark.parametrize("method", [m for m in METHODS if get_method(m).monotonic])
def test_monotonic_where_promised(method):
    for n in exponents_for(method):
        assert fit(method, n, max_absolute_error=None).monotonic, (method, n)


def test_chebyshev_is_not_monotonic_for_large_n():
    assert not fit("chebyshev", 64).monotonic


def test_exact_has_no_error():
    result = fit("exact", 64)
    assert result.max_relative_error == 0.0 and result.params == {}
    assert result.max_absolute_error == 0.0


def dense_absolute_error(method: str, n: float, **options) -> float:
    """Largest |f - t^n| on [0, 1], f from specular() (the compiled kernel), on about
    three million cosines: uniform on [0, 1], and uniform again on the part where
    t^n >= 1e-9, with a geometric run towards the peak."""
    live = 1.0 - 1e-9 ** (1.0 / n)
    t = np.unique(
        np.concatenate(
            [
                np.linspace(0.0, 1.0, 1 << 20),
                np.linspace(1.0 - live, 1.0, 1 << 21),
                1.0 - np.geomspace(1e-12, live, 1 << 14),
            ]
        )
    )
    f = np.clip(specular(t, n, method=method, **options), 0.0, 1.0)
    return float(np.max(np.abs(f - t**n)))


@pytest.mark.parametrize(
    ("method", "n", "options"),
    [
        ("schlick", 2.0, {}),
        ("scaled-schlick", 64.0, {}),
        ("pow2-schlick", 300.0, {"squarings": 4}),
        ("pow2-linear", 9.5, {}),
        ("lut", 8.0, {"samples": 64}),
        ("kuijk-blake", 50.0, {}),
        ("spherical-gaussian", 16.0, {"criterion": "absolute"}),
        ("pow2-poly", 100.0, {"criterion": "absolute"}),  # its error peaks at the cut
        ("pow2-rational", 37.0, {}),
    ],
)
def test_fit_reports_the_absolute_error_a_dense_grid_finds(method, n, options):
    result = fit(method, n, **options)
    dense = dense_absolute_error(method, n, **options)
    assert 0.0 < dense <= 1.0
    # The fit refines its grid's peaks, so it finds at least the dense grid's largest error
    # (up to the kernel's float64 rounding) and not much more: the peaks are smooth, and
    # where one is a jump (a cut), the dense grid brackets it to a fraction of a step.
    assert dense * (1 - 1e-9) - 1e-14 <= result.max_absolute_error <= dense * (1 + 1e-6)


def test_result_record():
    result = fit("Pow2_Schlick", 64, squarings=3)
    assert isinstance(result, FitResult)
    assert result.method == "pow2-schlick" and result.n == 64.0 and result.epicenter == 0.6
    assert result.options == {"squarings": 3}
    assert set(result.params) == {"k", "squarings", "power"}
    record = result.to_dict()
    assert set(record) == {
        "method",
        "n",
        "epicenter",
        "params",
        "max_relative_error",
        "argmax_t",
        "argmax_theta",
        "overshoot",
        "undershoot",
        "max_absolute_error",
        "monotonic",
        "options",
        "bound",
        "max_display_error",
    }
    record["params"]["k"] = -1.0
    assert fit("pow2-schlick", 64, squarings=3).params["k"] > 0


def test_an_option_that_fixes_the_free_parameter_is_honoured():
    result = fit("scaled-schlick", 64, a=64.0)
    assert result.params == {"a": 64.0}
    assert result.max_relative_error == pytest.approx(
        fit("schlick", 64).max_relative_error, rel=MEASURED
    )


@pytest.mark.parametrize(
    "n, epicenter, method, options",
    [
        (0.5, 0.6, "schlick", {}),
        (np.nan, 0.6, "schlick", {}),
        (2000, 0.6, "schlick", {}),
        (300, 0.6, "lut", {}),
        (64, 0.0, "schlick", {}),
        (64, 1.0, "schlick", {}),
        (64, np.nan, "pow2-schlick", {}),
        (64, 0.6, "nope", {}),
        (64, 0.6, "schlick", {"a": 1.0}),
        (64, 0.6, "pow2-schlick", {"squarings": 99}),
    ],
)
def test_fit_refuses_bad_arguments(n, epicenter, method, options):
    with pytest.raises(ValueError):
        fit(method, n, epicenter=epicenter, **options)


@pytest.mark.parametrize("n", [-1.0, 0.0, 1.0, np.inf, -np.inf, np.nan])
def test_fit_on_special_exponents(method, n):
    if n == 1.0:
        assert fit(method, n, max_absolute_error=None).max_relative_error < 0.4
    else:
        with pytest.raises(ValueError):
            fit(method, n)


def test_kuijk_blake_error_under_three_percent_up_to_160():
    for n in (1, 2, 8, 32, 64, 128, 160):
        assert fit("kuijk-blake", n).max_relative_error < 0.03, n
    assert fit("kuijk-blake", 256).max_relative_error > 0.07


# ---------------------------------------------------------------------------------------------
# The pieces


def _toy(n):
    """A lobe whose relative error is (1 - t) - p: the minimax p is (1 - t_low)/2."""

    def formula(t, p):
        return t**n * (1.0 + (1.0 - t) - p)

    return lambda p: Prepared(formula, (p,), {"p": p})


@pytest.mark.parametrize("n, guess", [(1.0, 1.0), (64.0, 1.0), (64.0, 1e-6), (300.0, 3.0)])
def test_solve_minimax_on_a_toy_with_a_known_answer(n, guess):
    p, extrema = solve_minimax(_toy(n), n, guess)
    expected = (1 - 0.6 ** (1 / n)) / 2
    assert p == pytest.approx(expected, rel=MEASURED)
    assert extrema.max_relative_error == pytest.approx(expected, rel=MEASURED)
    assert extrema.overshoot_t == pytest.approx(0.6 ** (1 / n), rel=MEASURED)
    assert extrema.undershoot_t == 1.0


def test_solve_minimax_refuses_what_it_cannot_bracket():
    # A parameter that does not move the lobe: no sign change of overshoot - undershoot.
    constant = lambda p: Prepared(lambda t: 1.05 * t**4, (), {})  # noqa: E731
    with pytest.raises(RuntimeError, match="bracket"):
        solve_minimax(constant, 4.0, 1.0)


def test_error_extrema_of_schlick():
    n = 64.0
    extrema = error_extrema(prepare("schlick", n), n)
    t_low = epicenter_low(n)
    # Schlick lies above t^n (Bernoulli) and its error grows away from the peak.
    assert extrema.undershoot == 0.0
    assert extrema.overshoot == pytest.approx(
        t_low / (n - n * t_low + t_low) / t_low**n - 1, rel=MEASURED
    )
    assert extrema.argmax_t == pytest.approx(t_low, rel=MEASURED)


def test_relative_error_is_float64():
    e = relative_error(prepare("schlick", 8.0), 8.0, np.array([1.0, 0.9], dtype=np.float32))
    assert e.dtype == np.float64 and e[0] == 0.0


def test_is_monotonic():
    assert is_monotonic(prepare("exact", 64), 64)
    assert not is_monotonic(prepare("taylor", 64), 64)
    bump = Prepared(lambda t: t**8 + 0.01 * np.exp(-(((t - 0.5) / 0.01) ** 2)), (), {})
    assert not is_monotonic(bump, 8.0)
    nan = Prepared(lambda t: np.where(t > 0.5, np.nan, t), (), {})
    assert not is_monotonic(nan, 8.0)


def test_theta_of():
    assert theta_of(1.0) == 0.0
    assert theta_of(0.0) == pytest.approx(math.pi / 2)
    assert theta_of(1.5) == 0.0 and theta_of(-2.0) == pytest.approx(math.pi)
