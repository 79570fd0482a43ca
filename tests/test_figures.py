"""The figures render headless, draw what they say, and save_all writes every PNG."""

from __future__ import annotations

import math

import numpy as np
import pytest
from matplotlib.figure import Figure

from specshade import method_names
from specshade.analysis import figures
from specshade.lobes.kuijk_blake1989 import kuijk_blake_constants

pytestmark = pytest.mark.slow  # every figure drawn

PNG_SIGNATURE = b"\x89PNG\r\n\x1a\n"
APPROXIMATIONS = len(method_names()) - 1  # every method but the exact reference

# (function, number of axes, lines on each axis)
EXPECTED = [
    (figures.figure_taylor_rise, 1, [4]),  # cos^n, clamped lobe, raw series, its minimum
    (figures.figure_schlick, 1, [7]),  # 3 x (cos^n, Schlick) and the epicenter line
    (figures.figure_schlick_error, 1, [1]),
    (figures.figure_inflection, 1, [3]),  # y(n), 0.6, e^(-1/2)
    (figures.figure_scaled_schlick_fit, 2, [2, 1]),
    (figures.figure_pow2_schlick_fit, 2, [6, 6]),
    (figures.figure_squarings_policy, 1, [2]),
    (figures.figure_frontier, 2, [0, 0]),  # points are scatter collections
    (figures.figure_error_vs_n, 1, [APPROXIMATIONS]),
    (figures.figure_pow2_families, 1, [12]),
    (figures.figure_kuijk_blake, 2, [3, 3]),
    (figures.figure_epicenter_errors, 1, [len(figures.EPICENTER_METHODS)]),
]


@pytest.mark.parametrize(
    "function, axes_count, lines", EXPECTED, ids=lambda v: getattr(v, "__name__", "")
)
def test_figure_has_the_expected_axes_and_lines(function, axes_count, lines):
    figure, axes = function()
    assert isinstance(figure, Figure)
    flat = np.ravel(axes)
    assert len(flat) == axes_count == len(figure.axes)
    assert [len(ax.lines) for ax in flat] == lines
    assert flat[0].get_ylabel()  # panels that share it label the first only
    for ax in flat:
        assert ax.get_xlabel() and ax.get_title()


def test_every_figure_is_listed_once():
    built = {spec.build for spec in figures.FIGURES}
    assert built == {function for function, _, _ in EXPECTED}
    names = [spec.filename for spec in figures.FIGURES]
    assert len(set(names)) == len(names) and all(name.endswith(".png") for name in names)


def test_paper_figures_name_their_number():
    for number, spec in enumerate(figures.FIGURES[:7], start=1):
        figure, axes = spec.build()
        assert f"Fig. {number}" in np.ravel(axes)[0].get_title()


def test_schlick_error_curve_at_n2_is_the_closed_form():
    _, axes = figures.figure_schlick_error()
    n, percent = axes[0, 0].lines[0].get_data()
    low = math.sqrt(0.6)  # at n = 2 the error 1/(t(2-t)) - 1 peaks at the epicenter's edge
    assert n[1] == 2
    assert percent[1] == pytest.approx(100.0 * (1.0 / (low * (2.0 - low)) - 1.0), rel=1e-9)
    assert percent[0] == pytest.approx(0.0, abs=1e-12) and np.all(np.diff(percent) > 0)


def test_inflection_curve_is_the_closed_form_and_shows_two_bands():
    _, axes = figures.figure_inflection()
    ax = axes[0, 0]
    n, y = ax.lines[0].get_data()
    np.testing.assert_allclose(y, ((n - 1.0) / n) ** (n / 2.0), rtol=1e-14)
    assert ax.lines[1].get_ydata()[0] == 0.6
    assert len(ax.collections) == 2


def test_taylor_figure_marks_the_closed_form_minimum():
    _, axes = figures.figure_taylor_rise(n=16)
    degrees, _ = axes[0, 0].lines[3].get_data()
    assert degrees[0] == pytest.approx(math.degrees(math.sqrt(6.0 / 46.0)), abs=0.1)


def test_kuijk_blake_printed_pair_is_zero_past_sqrt_ab():
    _, axes = figures.figure_kuijk_blake(n_values=(8,))
    degrees, printed = axes[0, 0].lines[2].get_data()
    a, b = kuijk_blake_constants(8, "printed")
    past = np.radians(degrees) > math.sqrt(a * b) * 1.001
    assert past.any() and np.all(printed[past] == 0.0)


def test_policy_figure_default_rule_stays_at_or_below_8():
    _, axes = figures.figure_squarings_policy()
    default, least_error = (line.get_ydata() for line in axes[0, 0].lines)
    assert max(default) == 8 and max(least_error) == 32


def test_frontier_labels_every_method():
    _, axes = figures.figure_frontier()
    for ax in np.ravel(axes):
        labels = [text.get_text().split(" ")[0] for text in ax.texts]
        assert sorted(labels) == sorted(method_names())
        assert len(ax.collections) == len(method_names())
        assert ax.get_yscale() == "log"


def test_save_all_writes_every_png(tmp_path):
    calls = []
    out = tmp_path / "figures"
    paths = figures.save_all(out, progress=lambda *args: calls.append(args))
    assert [p.name for p in paths] == [spec.filename for spec in figures.FIGURES]
    for path in paths:
        data = path.read_bytes()
        assert data.startswith(PNG_SIGNATURE) and len(data) > 5000, path
    assert [done for _, done, _ in calls] == list(range(1, len(paths) + 1))
    assert sorted(p.name for p in out.iterdir()) == sorted(p.name for p in paths)
