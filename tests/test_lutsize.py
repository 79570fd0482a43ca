"""The table-size analysis: errors against closed forms, the search against brute force."""

from __future__ import annotations

import math

import numpy as np
import pytest

import specshade
from conftest import epicenter_low
from specshade.analysis.lutsize import (
    PAPER_BOUND_BYTES,
    lut_epicenter_error,
    lut_row,
    lut_size_analysis,
    required_samples,
)
from specshade.lobes.lut import lookup_table, tabulated_row


def brute_force_error(n: int, samples: int, interpolation: str, points: int = 400001) -> float:
    """The table read back on a very dense grid, written out here: float32 samples of t^n."""
    h = 1.0 / (samples - 1)
    row = (np.linspace(0.0, 1.0, samples) ** n).astype(np.float32).astype(np.float64)
    t = np.linspace(epicenter_low(n), 1.0, points)
    x = t / h
    if interpolation == "nearest":
        lobe = row[np.floor(x + 0.5).astype(int)]
    else:
        i = np.minimum(np.floor(x), samples - 2).astype(int)
        lobe = row[i] + (x - i) * (row[i + 1] - row[i])
    return float(np.max(np.abs(lobe / t**n - 1.0)))


@pytest.mark.parametrize("n, samples", [(1, 64), (37, 300), (256, 1024)])
def test_row_is_the_library_table_row(n, samples):
    np.testing.assert_array_equal(lut_row(n, samples), lookup_table(samples)[n - 1])


def test_row_is_the_one_the_library_tabulates():
    assert lut_row is tabulated_row


@pytest.mark.parametrize("interpolation", ["linear", "nearest"])
def test_row_and_error_under_raising_float_errors(interpolation):
    # Small t**256 underflow by design: a caller's np.seterr(all="raise") must not stop them.
    with np.errstate(all="raise"):
        row = lut_row(256, 1024)
        error = lut_epicenter_error(256, 1024, interpolation)
    np.testing.assert_array_equal(row, lookup_table(1024)[255])
    assert error == lut_epicenter_error(256, 1024, interpolation)


@pytest.mark.parametrize("interpolation", ["linear", "nearest"])
@pytest.mark.parametrize("n, samples", [(8, 200), (64, 1024), (256, 1500), (256, 5000)])
def test_error_matches_a_brute_force_scan(interpolation, n, samples):
    ours = lut_epicenter_error(n, samples, interpolation)
    brute = brute_force_error(n, samples, interpolation)
    # The scan can only miss the top of a hump or a cell end, so it never exceeds ours.
    assert brute <= ours * (1 + 1e-9)
    assert brute == pytest.approx(ours, rel=2e-3)


@pytest.mark.parametrize("samples", [2048, 20000])
def test_nearest_error_is_about_n_h_over_2(samples):
    h = 1.0 / (samples - 1)
    top_cell = (1.0 - h / 2.0) ** -256 - 1.0  # the sample at t = 1 answers down to 1 - h/2
    ours = lut_epicenter_error(256, samples, "nearest")
    assert ours == pytest.approx(top_cell, rel=0.01)


@pytest.mark.parametrize("samples", [1024, 4096])
def test_linear_error_is_about_n_squared_h_squared_over_8(samples):
    h = 1.0 / (samples - 1)
    assert lut_epicenter_error(256, samples, "linear") == pytest.approx(
        256 * 255 * h**2 / 8.0, rel=0.02
    )


@pytest.mark.parametrize("interpolation, target", [("linear", 1 / 255), ("nearest", 0.01)])
def test_required_samples_is_the_smallest_that_meets_the_target(interpolation, target):
    result = required_samples(target, interpolation)
    assert brute_force_error(256, result.samples, interpolation) <= target
    assert lut_epicenter_error(256, result.samples - 1, interpolation) > target
    assert result.previous_fails and result.reached
    assert result.bytes == result.samples * 256 * 4
    # n = 256 is the worst row: every other row checked is better at that size.
    assert max(result.error_by_n.values()) == result.error_by_n[256]
    # The library's own fitter on its own table agrees.
    assert result.measured_by_fit == pytest.approx(result.max_relative_error, rel=2e-3)
    library = specshade.fit("lut", 256, samples=result.samples, interpolation=interpolation)
    assert library.max_relative_error <= target * (1 + 1e-9)


def test_sizes_follow_the_error_model():
    linear = required_samples(0.01, "linear", verify_with_fit=False)
    nearest = required_samples(0.01, "nearest", verify_with_fit=False)
    # linear: n(n-1) h^2 / 8 = eps; nearest: n h / 2 = eps (to first order).
    assert linear.samples == pytest.approx(1 + math.sqrt(256 * 255 / (8 * 0.01)), rel=0.02)
    assert nearest.samples == pytest.approx(1 + 256 / (2 * 0.01), rel=0.02)


def test_analysis_nearest_tables_exceed_the_paper_bound_linear_do_not():
    analysis = lut_size_analysis(verify_with_fit=False)
    assert analysis["paper_bound_bytes"] == PAPER_BOUND_BYTES == 8 * 2**20
    for requirement in analysis["requirements"]:
        exceeds = requirement["bytes"] > PAPER_BOUND_BYTES
        assert exceeds == (requirement["interpolation"] == "nearest"), requirement
    bound = analysis["at_paper_bound"]
    assert bound["samples"] == 8192 and bound["bytes"] == PAPER_BOUND_BYTES
    assert bound["max_relative_error"]["nearest"] == pytest.approx(
        (1 - 0.5 / 8191) ** -256 - 1, rel=0.01
    )


@pytest.mark.parametrize(
    "kwargs",
    [{"interpolation": "cubic"}, {"samples": 1}, {"samples": 2**21}],
)
def test_bad_arguments_are_refused(kwargs):
    arguments = {"n": 64, "samples": 1024, "interpolation": "linear"} | kwargs
    with pytest.raises(ValueError):
        lut_epicenter_error(**arguments)
