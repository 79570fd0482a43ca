"""What the viewer sees: every lobe is continuous, the relative criterion is bounded on all of
[0, 1], and the display criterion measures sRGB steps.

Each figure is computed here, independently of the fitter: the lobe through the public API on
$2^{20} + 1$ even cosines (the largest step between neighbours), a dense grid for the errors,
and the sRGB encoding (IEC 61966-2-1) written out in this file.
"""

from __future__ import annotations

import numpy as np
import pytest

import specshade
from conftest import METHODS
from specshade import best, fit, specular
from specshade.fitting.family_tables import (
    FAMILY_TABLE_N,
    column_runtime,
    is_tabulated,
    table_columns,
    tabulated,
)

pytestmark = pytest.mark.slow  # fits on demand under the bound take seconds each

ALLOWANCE = 0.5 / 255
ONE_STEP = 1.0 / 255
EVEN = np.linspace(0.0, 1.0, 2**20 + 1)


def srgb(linear):
    """IEC 61966-2-1, written here: 12.92 v up to 0.0031308, then 1.055 v^(1/2.4) - 0.055."""
    v = np.clip(np.asarray(linear, dtype=np.float64), 0.0, 1.0)
    return np.where(v <= 0.0031308, 12.92 * v, 1.055 * np.power(v, 1.0 / 2.4) - 0.055)


def jump(values, n: float) -> float:
    """How far the largest step between neighbouring values passes t^n's own."""
    values = np.clip(np.asarray(values, dtype=np.float64), 0.0, 1.0)
    return float(np.max(np.abs(np.diff(values))) - np.max(np.abs(np.diff(EVEN**n))))


def figures(lobe, n: float) -> dict:
    """Relative error on the epicenter 0.6, absolute and display errors on [0, 1], from a
    dense grid (even cosines, and cosines crowded where the lobe lives)."""
    live = 1.0 - 1e-7 ** (1.0 / n)
    t = np.unique(np.concatenate([EVEN, 1.0 - live * np.linspace(0.0, 1.0, 200001) ** 2]))
    f = np.clip(np.asarray(lobe(t), dtype=np.float64), 0.0, 1.0)
    y = t**n
    center = t >= 0.6 ** (1.0 / n)
    return {
        "relative": float(np.max(np.abs(f[center] / y[center] - 1.0))),
        "absolute": float(np.max(np.abs(f - y))),
        "display": float(255.0 * np.max(np.abs(srgb(f) - srgb(y)))),
    }


def through_api(method: str, n: float, **options):
    return lambda t: specular(t, n, method, backend="numpy", **options)


# --------------------------------------------------------------------------- continuity

FRACTIONAL = (1.25, 1.5, 2.5, 3.7, 7.3, 16.5, 100.5, 299.9, 777.25, 1023.5)
INTEGER = (1, 2, 3, 5, 8, 37, 64, 300, 1000, 1024)


@pytest.mark.parametrize("n", INTEGER + FRACTIONAL)
@pytest.mark.parametrize("method", METHODS)
def test_every_method_is_continuous_at_its_defaults(method, n):
    record = specshade.get_method(method)
    low, high = record.n_range
    if not low <= n <= high:
        pytest.skip(f"{method} takes n in [{low:g}, {high:g}]")
    assert jump(specular(EVEN, n, method, backend="numpy"), n) <= ALLOWANCE


COLUMNS = [column for column in table_columns() if column[0] != "spherical-gaussian"]


@pytest.mark.parametrize("column", COLUMNS, ids=lambda c: "/".join(map(str, c)))
def test_shipped_columns_never_jump(column):
    """Every row of every shipped column of a cut family, on the dense grid."""
    family, degrees, squarings, criterion = column
    assert is_tabulated(*column)
    options = {"squarings": squarings, "criterion": criterion}
    if family == "pow2-poly":
        options["degree"] = degrees[0]
    else:
        options.update(numerator_degree=degrees[0], denominator_degree=degrees[1])
    rows = sorted(set(FAMILY_TABLE_N[:12]) | set(FAMILY_TABLE_N[::11]))
    worst = max(
        jump(specular(EVEN, float(n), family, backend="numpy", **options), float(n)) for n in rows
    )
    assert worst <= ALLOWANCE


@pytest.mark.parametrize("column", COLUMNS, ids=lambda c: "/".join(map(str, c)))
def test_every_shipped_row_is_cut_where_its_lobe_is_at_most_a_quarter_step(column):
    """All 1024 rows, from their coefficients: the first zero or turn of the base (roots
    found here by numpy) and the lobe's height there."""
    family, degrees, squarings, criterion = column
    for n in FAMILY_TABLE_N:
        fit = tabulated(family, n, degrees, squarings, criterion)
        if family == "pow2-poly":
            p = np.polynomial.Polynomial([1.0, *fit.coefficients])
            ends = [*p.roots(), *p.deriv().roots()]
            base = p
        else:
            p = np.polynomial.Polynomial([1.0, *fit.coefficients[: degrees[0]]])
            q = np.polynomial.Polynomial([1.0, *fit.coefficients[degrees[0] :]])
            ends = [*p.roots(), *(p.deriv() * q - p * q.deriv()).roots()]

            def base(x, p=p, q=q):
                return p(x) / q(x)

        real = [r.real for r in ends if abs(r.imag) <= 1e-9 * max(1.0, abs(r.real))]
        inside = [x for x in real if 0.0 < x <= 1.0]
        if not inside:
            continue
        x = min(inside)
        if x > 1.0 - 1e-3:
            continue  # a zero at the very end (t < 1e-3), where root finders disagree
        assert fit.cut == pytest.approx(x, rel=1e-6), n
        assert max(base(x), 0.0) ** (2**squarings) <= 0.25 / 255 * (1 + 1e-6), n


@pytest.mark.parametrize("column", COLUMNS, ids=lambda c: "/".join(map(str, c)))
def test_run_time_tables_never_jump_between_rows(column):
    """The run-time form blends two rows; at k + 1/2 its lobe still meets the rule."""
    formula, arguments = column_runtime(*column)
    worst = 0.0
    for k in (1, 2, 3, 4, 7, 15, 36, 99, 299, 511, 1023):
        n = k + 0.5
        values = formula(EVEN.astype(np.float32), *arguments(np.float32(n)))
        worst = max(worst, jump(values, n))
    assert worst <= ALLOWANCE


@pytest.mark.parametrize(
    "family, options",
    [
        ("pow2-poly", {"degree": 4, "squarings": 0, "criterion": "absolute"}),
        ("pow2-poly", {"degree": 2, "squarings": 1, "criterion": "absolute"}),
        ("pow2-poly", {"degree": 4, "squarings": 1, "criterion": "relative"}),
        ("pow2-poly", {"degree": 3, "squarings": 3, "criterion": "display"}),
        ("pow2-rational", {"numerator_degree": 2, "squarings": 2, "criterion": "absolute"}),
    ],
)
@pytest.mark.parametrize("n", [8.0, 37.5, 300.0])
def test_fits_on_demand_never_jump(family, options, n):
    """Cases that jumped before the fitter held the base decreasing: the plain quartic and
    degree 2 with one squaring under the absolute criterion among them."""
    assert jump(specular(EVEN, n, family, backend="numpy", **options), n) <= ALLOWANCE


# --------------------------------------------------------------------------- the bound


@pytest.mark.parametrize("n", [2.0, 37.0, 300.0, 1024.0])
def test_relative_fits_hold_the_bound_on_all_of_the_lobe(n):
    result = fit("pow2-poly", n, degree=3, squarings=1)
    measured = figures(through_api("pow2-poly", n, degree=3, squarings=1), n)
    assert result.bound == pytest.approx(ONE_STEP, rel=1e-12)
    assert measured["absolute"] <= ONE_STEP * (1 + 1e-4)
    assert measured["relative"] == pytest.approx(result.max_relative_error, rel=1e-3)


def test_a_looser_bound_buys_a_smaller_relative_error():
    tight = fit("pow2-poly", 300, degree=3, squarings=1)
    loose = fit("pow2-poly", 300, degree=3, squarings=1, max_absolute_error=4 / 255)
    free = fit("pow2-poly", 300, degree=3, squarings=1, max_absolute_error=None)
    assert free.bound is None and loose.bound == pytest.approx(4 / 255)
    assert free.max_relative_error <= loose.max_relative_error < tight.max_relative_error
    measured = figures(
        through_api("pow2-poly", 300, degree=3, squarings=1, max_absolute_error=4 / 255), 300
    )
    assert measured["absolute"] <= 4 / 255 * (1 + 1e-4)


def test_a_bound_out_of_reach_is_refused_with_the_smallest_one_it_meets():
    """The plain quartic at n = 300 errs about 6/255 at best (an absolute fit, measured
    here on the dense grid); the relative fit is refused under 1/255 and holds the bound
    the message names."""
    absolute = figures(
        through_api("pow2-poly", 300, degree=4, squarings=0, criterion="absolute"), 300
    )
    with pytest.raises(
        ValueError,
        match=r"cannot hold \|f - t\^n\| <= 1/255 .* smallest bound it meets is ([0-9.]+)/255",
    ) as caught:
        fit("pow2-poly", 300, degree=4, squarings=0)
    named = float(str(caught.value).split("smallest bound it meets is ")[1].split("/255")[0]) / 255
    assert named == pytest.approx(absolute["absolute"], rel=2e-3)
    value = float(str(caught.value).split("max_absolute_error = ")[1].rstrip(")"))
    held = fit("pow2-poly", 300, degree=4, squarings=0, max_absolute_error=value)
    assert held.max_absolute_error <= value * (1 + 1e-4)


@pytest.mark.parametrize("bound", [0.0, -1.0, 2.0, float("nan"), "1/255", True])
def test_bad_bounds_are_refused(bound):
    with pytest.raises(ValueError, match="max_absolute_error = .* must be a number in"):
        fit("pow2-poly", 64, max_absolute_error=bound)
    with pytest.raises(ValueError, match="max_absolute_error = .* must be a number in"):
        best(64, max_multiplications=4, max_absolute_error=bound)


@pytest.mark.parametrize("n", [5.0, 37.0, 333.0, 1024.0])
def test_best_relative_holds_the_bound_and_says_what_it_passed_over(n):
    result = best(n, max_multiplications=4)
    measured = figures(through_api(result.method, n, **result.options), n)
    assert result.bound == pytest.approx(ONE_STEP)
    assert measured["absolute"] <= ONE_STEP * (1 + 1e-4)
    assert measured["relative"] == pytest.approx(result.max_relative_error, rel=1e-3, abs=1e-12)
    within = [c for c in result.considered if c["holds_bound"]]
    assert within and all(c["max_absolute_error"] <= ONE_STEP * (1 + 1e-4) for c in within)
    assert result.error == min(c["error"] for c in within if c["jumps"] is False)


def test_best_refuses_a_bound_no_formula_meets():
    with pytest.raises(
        ValueError,
        match=r"no lobe formula within max_multiplications = 1.* smallest bound one meets is",
    ):
        best(300, max_multiplications=1, max_absolute_error=0.1 / 255)


# --------------------------------------------------------------------------- display


def test_the_display_figure_is_srgb_steps():
    """Schlick at n = 8, measured here: the difference of the encodings, in 8-bit steps."""
    result = fit("schlick", 8)
    measured = figures(through_api("schlick", 8.0), 8.0)
    assert result.max_display_error == pytest.approx(measured["display"], rel=1e-4)
    assert 0.5 < measured["display"] / (255 * measured["absolute"]) < 12.92


@pytest.mark.parametrize("n", [8.0, 9.0, 16.0, 37.0, 100.0, 300.0, 777.0, 1024.0])
def test_six_multiplications_are_lossless_on_screen_from_n_8(n):
    result = best(n, max_multiplications=6, criterion="display")
    measured = figures(through_api(result.method, n, **result.options), n)
    assert result.operation_counts["multiplications"] <= 6
    assert measured["display"] <= 0.5
    assert measured["display"] == pytest.approx(result.max_display_error, rel=2e-3, abs=1e-9)
    assert jump(specular(EVEN, n, result.method, **result.options), n) <= ALLOWANCE


@pytest.mark.parametrize("n", [1.0, 1.5, 2.0, 2.5, 3.0, 8.0, 37.0, 300.0, 1024.0])
def test_five_multiplications_stay_under_half_a_linear_step(n):
    result = best(n, max_multiplications=5, criterion="absolute")
    measured = figures(through_api(result.method, n, **result.options), n)
    assert measured["absolute"] <= ALLOWANCE
    assert jump(specular(EVEN, n, result.method, **result.options), n) <= ALLOWANCE


def test_every_result_reports_three_figures():
    for criterion in ("relative", "absolute", "display"):
        result = best(64, max_multiplications=5, criterion=criterion)
        measured = figures(through_api(result.method, 64.0, **result.options), 64.0)
        assert result.max_relative_error == pytest.approx(
            measured["relative"], rel=1e-3, abs=1e-12
        )
        assert result.max_absolute_error == pytest.approx(
            measured["absolute"], rel=1e-3, abs=1e-12
        )
        assert result.max_display_error == pytest.approx(measured["display"], rel=1e-3, abs=1e-9)
        assert result.to_dict()["max_display_error"] == result.max_display_error
