"""Reference values of every method, computed independently with mpmath.

Each reference is the method's published formula written out again here, evaluated in 40-digit
arithmetic at float64 cosines; fitted methods use the fitted parameter the library reports
(the fit itself is checked in ``test_fitting.py`` and ``test_tables.py``).
"""

from __future__ import annotations

import math

import mpmath as mp
import numpy as np
import pytest

from conftest import EXPONENTS, describe_failures, epicenter_low
from specshade import get_method, specular
from specshade.lobes import prepare
from specshade.lobes.taylor import taylor_coefficients

# Ten significant digits. The absolute floor is the rounding of formulas that cancel near
# their zero: $1 - s(1 - t)$ with a slope $s$ up to 1024 carries an absolute error of about
# $2 s$ ulp, about $5 \cdot 10^{-13}$.
RTOL = 1e-10
ATOL = 1e-12
# pow itself: within an ulp of the correctly rounded t^n.
EXACT_RTOL = 2 * np.finfo(np.float64).eps
DIGITS = 40


def cosines(n: float) -> np.ndarray:
    """Fixed cosines: round values, and points scaled to the epicenter (inside and past it)."""
    width = 1.0 - epicenter_low(n)
    scaled = 1.0 - width * np.array(
        [0.0, 1e-6, 0.01, 0.1, 0.3, 0.5, 0.7, 0.9, 1.0, 1.5, 2.5, 4.0, 8.0]
    )
    fixed = np.array([0.0, 1e-3, 0.1, 0.25, 0.5, 0.75, 0.9, 0.99, 0.999, 0.9999, 1.0])
    return np.unique(np.clip(np.concatenate([fixed, scaled]), 0.0, 1.0))


def assert_matches(t, actual, expected, rtol=RTOL, atol=ATOL):
    actual = np.asarray(actual, dtype=np.float64)
    expected = np.asarray(expected, dtype=np.float64)
    bad = ~(np.abs(actual - expected) <= atol + rtol * np.abs(expected))
    assert not bad.any(), describe_failures(t, actual, expected, bad)


def reference(function, t) -> np.ndarray:
    """``function`` (of one mpf cosine) at every cosine of ``t``, in ``DIGITS`` digits."""
    with mp.workdps(DIGITS):
        return np.array([float(function(mp.mpf(float(x)))) for x in np.ravel(t)])


def clip_unit(y):
    return min(max(y, mp.mpf(0)), mp.mpf(1))


# ---------------------------------------------------------------------------------------------
# exact


@pytest.mark.parametrize("n", EXPONENTS)
def test_exact(n):
    t = cosines(n)
    assert_matches(
        t, specular(t, n, "exact"), reference(lambda x: x**n, t), rtol=EXACT_RTOL, atol=0
    )


def test_exact_literal_values():
    # Values a reader can check by hand: 0.9^8, 0.5^3, 0.99^64 (given to 17 digits).
    assert specular(0.5, 3, "exact") == 0.125
    assert specular(0.9, 8, "exact") == pytest.approx(0.43046721, rel=1e-15)
    assert specular(0.99, 64, "exact") == pytest.approx(0.52559648752556233, rel=1e-15)


# ---------------------------------------------------------------------------------------------
# taylor: the truncated series of cos^n(theta) in theta


def taylor_series_mp(n: float, terms: int) -> list:
    """Coefficients of $\\theta^0, \\theta^2, \\dots$ of $\\cos^n\\theta$ by ``mpmath.taylor``."""
    with mp.workdps(DIGITS):
        series = mp.taylor(lambda x: mp.cos(x) ** n, 0, 2 * (terms - 1))
        return [series[2 * m] for m in range(terms)]


@pytest.mark.parametrize("n", [1.0, 2.0, 2.5, 7.0, 64.0, 256.0, 1024.0])
@pytest.mark.parametrize("terms", [2, 3, 4, 6, 8])
def test_taylor_coefficients(n, terms):
    expected = [float(c) for c in taylor_series_mp(n, terms)]
    np.testing.assert_allclose(taylor_coefficients(n, terms), expected, rtol=RTOL, atol=0)


def test_taylor_first_coefficients_in_closed_form():
    # cos^n = 1 - n/2 theta^2 + n(3n - 2)/24 theta^4 - ...
    for n in (1.0, 3.0, 64.0, 37.5):
        g = taylor_coefficients(n, 3)
        assert g[0] == 1.0
        assert g[1] == pytest.approx(-n / 2, rel=1e-15)
        assert g[2] == pytest.approx(n * (3 * n - 2) / 24, rel=1e-14)


@pytest.mark.parametrize("n", [1.0, 2.0, 7.0, 37.5, 64.0, 256.0])
@pytest.mark.parametrize("terms", [2, 3, 5])
def test_taylor(n, terms):
    series = taylor_series_mp(n, terms)

    def lobe(x):
        theta_squared = mp.acos(x) ** 2
        return clip_unit(mp.fsum(c * theta_squared**m for m, c in enumerate(series)))

    t = cosines(n)
    assert_matches(t, specular(t, n, "taylor", terms=terms), reference(lobe, t))


# ---------------------------------------------------------------------------------------------
# chebyshev: interpolation of t^n at the Chebyshev-Lobatto points of [cutoff^(1/n), 1]


def chebyshev_lobatto_interpolant(n: float, degree: int, cutoff: float):
    """The interpolant, in barycentric form, as a function of one mpf cosine."""
    with mp.workdps(DIGITS):
        t_c = mp.mpf(cutoff) ** (1 / mp.mpf(n))
        nodes_x = [mp.cos(mp.pi * j / degree) for j in range(degree + 1)]
        nodes_t = [(x + 1) / 2 * (1 - t_c) + t_c for x in nodes_x]
        values = [t**n for t in nodes_t]
        weights = [
            (-1) ** j * (mp.mpf(1) / 2 if j in (0, degree) else 1) for j in range(degree + 1)
        ]

    def lobe(t):
        if t < t_c:
            return mp.mpf(0)
        x = (2 * t - 1 - t_c) / (1 - t_c)
        for node, value in zip(nodes_x, values):
            if x == node:
                return clip_unit(value)
        terms = [w / (x - node) for w, node in zip(weights, nodes_x)]
        return clip_unit(mp.fsum(c * v for c, v in zip(terms, values)) / mp.fsum(terms))

    return lobe, float(t_c), [float(t) for t in nodes_t]


@pytest.mark.parametrize("n", [1.0, 2.0, 7.0, 37.5, 64.0, 256.0, 1024.0])
@pytest.mark.parametrize("degree, cutoff", [(6, 1e-3), (3, 1e-3), (10, 1e-2), (1, 0.5)])
def test_chebyshev(n, degree, cutoff):
    lobe, t_c, nodes = chebyshev_lobatto_interpolant(n, degree, cutoff)
    t = cosines(n)
    t = t[np.abs(t - t_c) > 1e-9]  # the step at t_c itself is tested below
    actual = specular(t, n, "chebyshev", degree=degree, cutoff=cutoff)
    assert_matches(t, actual, reference(lobe, t))
    # Exact at its nodes, the peak among them; the lowest node is t_c, the step, whose side
    # depends on the last bit of t_c: it is taken from the library's own t_c.
    nodes = np.array(nodes[:-1])
    assert_matches(nodes, specular(nodes, n, "chebyshev", degree=degree, cutoff=cutoff), nodes**n)
    assert specular(1.0, n, "chebyshev", degree=degree, cutoff=cutoff) == pytest.approx(
        1.0, abs=ATOL
    )
    own_t_c = prepare("chebyshev", n, degree=degree, cutoff=cutoff).params["interval"][0]
    assert own_t_c == pytest.approx(t_c, rel=1e-15)
    assert specular(own_t_c, n, "chebyshev", degree=degree, cutoff=cutoff) == pytest.approx(
        cutoff, rel=RTOL
    )


@pytest.mark.parametrize("n", [7.0, 64.0, 256.0])
def test_chebyshev_step_at_its_cutoff(n):
    cutoff = 1e-3
    t_c = cutoff ** (1 / n)
    below = specular(t_c * (1 - 1e-12), n, "chebyshev", cutoff=cutoff)
    above = specular(t_c * (1 + 1e-12), n, "chebyshev", cutoff=cutoff)
    assert below == 0.0
    assert above == pytest.approx(cutoff, rel=1e-2)


@pytest.mark.parametrize("n", [7.0, 64.0, 256.0, 1024.0])
@pytest.mark.parametrize("degree", [4, 6, 8])
def test_chebyshev_error_within_interpolation_theory(n, degree):
    # |f - p| <= max|f^(d+1)| / (d+1)! * max|w(t)|, where the Lobatto nodal polynomial of
    # [t_c, 1] is bounded by 2^(1-d) ((1 - t_c)/2)^(d+1) (twice the Chebyshev-node bound).
    cutoff = 1e-3
    t_c = cutoff ** (1 / n)
    # d^(d+1) t^n = n (n-1) ... (n-d) t^(n-d-1), largest at t = 1 (or at t_c if n < d + 1).
    derivative = math.prod(n - i for i in range(degree + 1)) * max(1.0, t_c ** (n - degree - 1))
    bound = (
        abs(derivative)
        / math.factorial(degree + 1)
        * 2.0 ** (1 - degree)
        * ((1 - t_c) / 2) ** (degree + 1)
    )
    t = np.linspace(t_c, 1.0, 20001)[1:]
    error = np.abs(specular(t, n, "chebyshev", degree=degree, cutoff=cutoff) - t**n)
    assert error.max() <= bound * 1.001 + 1e-13


# ---------------------------------------------------------------------------------------------
# lyon: (1 - n(1 - t)/2^k)^(2^k), clamped at 0


@pytest.mark.parametrize("n", EXPONENTS)
@pytest.mark.parametrize("k", [0, 1, 2, 3, 5])
def test_lyon(n, k):
    def lobe(x):
        return max(1 - n * (1 - x) / mp.mpf(2) ** k, mp.mpf(0)) ** (2**k)

    t = cosines(n)
    actual = specular(t, n, "lyon", squarings=k) if k != 2 else specular(t, n, "lyon")
    assert_matches(t, actual, reference(lobe, t))


def test_lyon_is_exact_when_two_to_the_k_is_n():
    t = np.linspace(0.0, 1.0, 101)
    for k in range(0, 6):
        n = 2.0**k
        assert_matches(t, specular(t, n, "lyon", squarings=k), reference(lambda x: x**n, t))


# ---------------------------------------------------------------------------------------------
# power-angle: cos^k(theta sqrt(n/k)), k the power of two at or just above sqrt(n)


def documented_k(n: float) -> int:
    k = 1
    while k * k < n:
        k *= 2
    return k


@pytest.mark.parametrize(
    "n, k",
    [
        (1, 1),
        (2, 2),
        (4, 2),
        (4.5, 4),
        (5, 4),
        (16, 4),
        (17, 8),
        (64, 8),
        (65, 16),
        (256, 16),
        (257, 32),
        (1024, 32),
    ],
)
def test_power_angle_k_rule(n, k):
    assert documented_k(n) == k
    assert prepare("power-angle", n).params["power"] == k


@pytest.mark.parametrize("n", EXPONENTS)
@pytest.mark.parametrize("k", [None, 1, 4, 32])
def test_power_angle(n, k):
    kk = documented_k(n) if k is None else k

    def lobe(x):
        angle = min(mp.acos(x) * mp.sqrt(mp.mpf(n) / kk), mp.pi / 2)
        return max(mp.cos(angle), mp.mpf(0)) ** kk

    t = cosines(n)
    options = {} if k is None else {"squarings": k.bit_length() - 1}
    assert_matches(t, specular(t, n, "power-angle", **options), reference(lobe, t))


# ---------------------------------------------------------------------------------------------
# lut: a float32 table of t^n, linearly interpolated


def lut_error_bound(t: np.ndarray, n: float, samples: int) -> np.ndarray:
    """Linear interpolation theory, $h^2/8 \\max|f''|$ on the cell of each ``t``, plus the
    interpolation between the two tabulated exponents $L, L + 1$ around a non-integral ``n``,
    $w(1-w)/2 \\max_m|\\partial_m^2 t^m| = w(1-w)/2\\, t^L \\ln^2 t$, plus float32 storage."""
    h = 1.0 / (samples - 1)
    low = min(math.floor(n), 255)
    w = n - low
    top = np.minimum((np.floor(t / h) + 1) * h, 1.0)  # f'' grows with t: its cell maximum
    second = (1 - w) * low * (low - 1) * top ** max(low - 2, 0) + w * (low + 1) * low * top ** (
        low - 1
    )
    in_t = h * h / 8 * second
    safe = np.maximum(t, 1e-300)
    in_n = np.where(t > 0, w * (1 - w) / 2 * safe**low * np.log(safe) ** 2, 0.0)
    storage = 2.0**-23 * top**low  # two float32 roundings: the table and the blended row
    return in_t + in_n + storage + 1e-15


@pytest.mark.parametrize("n", [1.0, 2.0, 3.0, 7.0, 37.5, 64.0, 100.5, 255.0, 256.0])
@pytest.mark.parametrize("samples", [1024, 4096])
def test_lut_within_linear_interpolation_theory(n, samples, rng):
    t = np.concatenate(
        [cosines(n), rng.random(5000), 1 - rng.random(5000) * (1 - epicenter_low(n))]
    )
    actual = specular(t, n, "lut", samples=samples)
    exact = t**n
    bound = lut_error_bound(t, n, samples)
    bad = ~(np.abs(actual - exact) <= bound)
    assert not bad.any(), describe_failures(t, actual, exact, bad)


def test_lut_bound_is_nearly_reached():
    # For n = 64 the interpolation term dominates: the worst error is close to h^2/8 max|f''|.
    n, samples = 64.0, 1024
    t = np.linspace(0.0, 1.0, 200001)
    error = np.abs(specular(t, n, "lut") - t**n)
    h = 1.0 / (samples - 1)
    assert error.max() >= 0.9 * h * h / 8 * n * (n - 1)


def test_lut_exact_at_its_samples():
    eps = np.finfo(np.float64).eps
    for n in (1.0, 8.0, 255.0):
        t = np.linspace(0.0, 1.0, 1024)
        samples = (t**n).astype(np.float32).astype(np.float64)
        # Up to the rounding of the index x = t (S - 1): the fraction x - floor(x) is off by
        # an ulp of x, which moves the value by that much of the step to the next sample.
        step = np.abs(np.diff(samples, prepend=0.0, append=1.0))
        bound = 2 * eps * t * 1023 * np.maximum(step[:-1], step[1:]) + eps * samples
        assert np.all(np.abs(specular(t, n, "lut") - samples) <= bound)


@pytest.mark.parametrize("n", [2.0, 64.0, 255.0])
def test_lut_nearest(n):
    samples = 1024
    h = 1.0 / (samples - 1)
    t = np.linspace(0.0, 1.0, 30001)
    actual = specular(t, n, "lut", interpolation="nearest")
    nearest = np.floor(t / h + 0.5) * h
    np.testing.assert_allclose(actual, nearest**n, rtol=2.0**-23, atol=1e-30)
    top = np.minimum(t + h / 2, 1.0)
    assert np.all(np.abs(actual - t**n) <= h / 2 * n * top ** (n - 1) + 2.0**-23)


# ---------------------------------------------------------------------------------------------
# schlick: t / (n - n t + t)


@pytest.mark.parametrize("n", EXPONENTS)
def test_schlick(n):
    t = cosines(n)
    assert_matches(t, specular(t, n, "schlick"), reference(lambda x: x / (n - n * x + x), t))


def test_schlick_literal_values():
    # 0.9 / (8 - 7.2 + 0.9) = 9/17 and 0.5 / (2 - 1 + 0.5) = 1/3.
    assert specular(0.9, 8, "schlick") == pytest.approx(9 / 17, rel=1e-15)
    assert specular(0.5, 2, "schlick") == pytest.approx(1 / 3, rel=1e-15)
    assert specular(0.25, 1, "schlick") == 0.25


# ---------------------------------------------------------------------------------------------
# kuijk-blake: the piecewise quadratic with Kuijk's corrected constants


def kuijk_blake_reference(n: float, constants: str = "corrected"):
    with mp.workdps(DIGITS):
        a = (n + mp.mpf("5.6")) / (n * (mp.mpf("0.09") * n + mp.mpf("5.2")))
        b = (n + 65) / (5 * n + mp.mpf("31.7"))
    if constants == "printed":
        a, b = b, a

    def lobe(x):
        alpha = mp.acos(x)
        if alpha < a:
            return max(1 - alpha**2 / (a * b), mp.mpf(0))
        if alpha < b:
            return (alpha - b) ** 2 / (b * (b - a))
        return mp.mpf(0)

    return lobe, float(a), float(b)


@pytest.mark.parametrize("n", EXPONENTS)
@pytest.mark.parametrize("constants", ["corrected", "printed"])
def test_kuijk_blake(n, constants):
    lobe, a, b = kuijk_blake_reference(n, constants)
    params = prepare("kuijk-blake", n, constants=constants).params
    assert params["a"] == pytest.approx(a, rel=EXACT_RTOL)
    assert params["b"] == pytest.approx(b, rel=EXACT_RTOL)
    t = cosines(n)
    assert_matches(t, specular(t, n, "kuijk-blake", constants=constants), reference(lobe, t))


def test_kuijk_blake_corrected_constants_are_c1():
    for n in (1.0, 8.0, 64.0, 256.0):
        lobe, a, b = kuijk_blake_reference(n)
        assert a < b
        with mp.workdps(DIGITS):
            # Value and slope in alpha meet at alpha = a: 1 - a/b and -2/b on both sides.
            near = 1 - mp.mpf(a) ** 2 / (mp.mpf(a) * b)
            far = (mp.mpf(a) - b) ** 2 / (b * (b - mp.mpf(a)))
            assert abs(near - far) < 1e-30
            assert abs(-2 * mp.mpf(a) / (a * b) - 2 * (mp.mpf(a) - b) / (b * (b - a))) < 1e-12


def _kuijk_blake_float64(t, n, a, b):
    alpha = np.arccos(t)
    near = 1 - alpha**2 / (a * b)
    far = np.where(alpha < b, (alpha - b) ** 2 / (b * (b - a)) if b > a else 0.0, 0.0)
    return np.maximum(np.where(alpha < a, near, far), 0.0)


@pytest.mark.parametrize("n", [2.0, 4.0, 8.0, 16.0, 32.0, 64.0, 128.0])
def test_kuijk_blake_corrected_pair_is_far_better_than_printed(n):
    # Measured here with the pieces written out in float64, on all of [0, 1]. Near the peak
    # both pairs give the same parabola 1 - alpha^2/(ab); the swapped pair ends it at
    # alpha = sqrt(ab), far too early, where the corrected pair goes on with its second piece.
    a = (n + 5.6) / (n * (0.09 * n + 5.2))
    b = (n + 65.0) / (5.0 * n + 31.7)
    t = np.linspace(0.0, 1.0, 200001)
    exact = t**n
    corrected = _kuijk_blake_float64(t, n, a, b)
    printed = _kuijk_blake_float64(t, n, b, a)
    absolute = np.abs(corrected - exact).max(), np.abs(printed - exact).max()
    assert absolute[0] * 5 < absolute[1], absolute
    # The printed lobe is 0 from alpha = sqrt(ab) on, where cos^n is still above 0.2.
    assert math.cos(math.sqrt(a * b)) ** n > 0.2
    np.testing.assert_allclose(specular(t, n, "kuijk-blake"), corrected, rtol=RTOL, atol=ATOL)
    np.testing.assert_allclose(
        specular(t, n, "kuijk-blake", constants="printed"), printed, rtol=RTOL, atol=ATOL
    )


@pytest.mark.parametrize("n", [4.0, 8.0, 16.0, 32.0, 64.0, 128.0, 256.0])
def test_kuijk_blake_corrected_pair_is_better_on_the_epicenter(n):
    a = (n + 5.6) / (n * (0.09 * n + 5.2))
    b = (n + 65.0) / (5.0 * n + 31.7)
    t = np.linspace(epicenter_low(n), 1.0, 100001)
    exact = t**n
    corrected = np.abs(_kuijk_blake_float64(t, n, a, b) / exact - 1).max()
    printed = np.abs(_kuijk_blake_float64(t, n, b, a) / exact - 1).max()
    assert corrected < printed


# ---------------------------------------------------------------------------------------------
# the fitted forms, with the parameters the library reports


@pytest.mark.parametrize("n", EXPONENTS)
def test_scaled_schlick(n):
    a = prepare("scaled-schlick", n).params["a"]
    t = cosines(n)
    expected = reference(lambda x: x / (a - a * x + x), t)
    assert_matches(t, specular(t, n, "scaled-schlick"), expected)
    assert_matches(t, specular(t, n, "formula3"), expected)


@pytest.mark.parametrize("n", EXPONENTS)
@pytest.mark.parametrize("squarings", [None, 0, 2, 5])
def test_pow2_schlick(n, squarings):
    options = {} if squarings is None else {"squarings": squarings}
    params = prepare("pow2-schlick", n, **options).params
    k, j = params["k"], params["squarings"]
    assert params["power"] == 2**j
    t = cosines(n)
    expected = reference(lambda x: (x / (k - k * x + x)) ** (2**j), t)
    assert_matches(t, specular(t, n, "pow2-schlick", **options), expected)


@pytest.mark.parametrize("n", EXPONENTS)
@pytest.mark.parametrize("squarings", [None, 0, 3, 5])
def test_pow2_linear(n, squarings):
    options = {} if squarings is None else {"squarings": squarings}
    params = prepare("pow2-linear", n, **options).params
    k, j = params["k"], params["squarings"]
    t = cosines(n)
    expected = reference(lambda x: max(1 - k * (1 - x), mp.mpf(0)) ** (2**j), t)
    assert_matches(t, specular(t, n, "pow2-linear", **options), expected)


@pytest.mark.parametrize("n", EXPONENTS)
def test_explicit_parameters_are_used(n):
    t = cosines(n)
    a = 1.1 * n
    assert_matches(
        t, specular(t, n, "scaled-schlick", a=a), reference(lambda x: x / (a - a * x + x), t)
    )
    k = n / 8
    assert_matches(
        t,
        specular(t, n, "pow2-schlick", squarings=3, k=k),
        reference(lambda x: (x / (k - k * x + x)) ** 8, t),
    )


def test_pow2_forms_are_exact_when_two_to_the_j_is_n():
    t = np.linspace(0.0, 1.0, 101)
    for j in range(0, 6):
        n = 2.0**j
        for method in ("pow2-schlick", "pow2-linear"):
            assert_matches(t, specular(t, n, method, squarings=j), t**n)


@pytest.mark.parametrize("n", EXPONENTS)
@pytest.mark.parametrize("degree", [1, 3])
def test_pow2_poly(n, degree):
    t = cosines(n)
    params = prepare("pow2-poly", n, degree=degree).params
    c, cut, j = params["coefficients"], params["cut"], params["squarings"]

    def lobe(x):
        s = 1 - x
        if s >= cut:
            return mp.mpf(0)
        base = 1 + sum(mp.mpf(ck) * s ** (k + 1) for k, ck in enumerate(c))
        # The flush under float32's squaring floor is below 1e-38 once squared: nothing here.
        return clip_unit(max(base, 0) ** (2**j))

    assert_matches(t, specular(t, n, "pow2-poly", degree=degree), reference(lobe, t), atol=1e-10)


@pytest.mark.parametrize("n", [1.0, 37.5, 256.0])
def test_pow2_rational(n):
    t = cosines(n)
    params = prepare("pow2-rational", n).params
    (p,), (q,), cut, j = (
        params["numerator"],
        params["denominator"],
        params["cut"],
        params["squarings"],
    )

    def lobe(x):
        s = 1 - x
        if s >= cut:
            return mp.mpf(0)
        return clip_unit(max((1 + mp.mpf(p) * s) / (1 + mp.mpf(q) * s), 0) ** (2**j))

    assert_matches(t, specular(t, n, "pow2-rational"), reference(lobe, t), atol=1e-10)


@pytest.mark.parametrize("n", EXPONENTS)
def test_spherical_gaussian(n):
    t = cosines(n)
    rate = prepare("spherical-gaussian", n).params["rate"]
    assert_matches(
        t,
        specular(t, n, "spherical-gaussian"),
        reference(lambda x: mp.power(2, mp.mpf(rate) * (x - 1)), t),
    )


def test_every_method_has_a_reference_here():
    tested = {
        "exact",
        "taylor",
        "chebyshev",
        "lyon",
        "power-angle",
        "lut",
        "schlick",
        "kuijk-blake",
        "scaled-schlick",
        "pow2-schlick",
        "pow2-linear",
        "pow2-poly",
        "pow2-rational",
        "spherical-gaussian",
    }
    from specshade import method_names

    assert set(method_names()) == tested
    assert all(get_method(name) for name in tested)
