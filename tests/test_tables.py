"""The shipped tables of fitted parameters, fits on demand, and the policy for ``j``."""

from __future__ import annotations

import json

import numpy as np
import pytest

from specshade import fit, specular
from specshade.fitting import tables
from specshade.fitting.minimax import solve_minimax
from specshade.fitting.tables import (
    FITTED_METHODS,
    TABLE_N,
    TABLE_SQUARINGS,
    choose_squarings,
    fit_on_demand,
    fitted,
    fitted_parameter,
    generate_tables,
    is_close_fit,
    load_tables,
    write_tables,
)
from specshade.lobes import prepare

# A regenerated entry must match the shipped one to this relative tolerance (the solver's
# own is about 1e-15); errors near 0 (exact cases) are compared to ABSOLUTE.
RELATIVE = 1e-9
ABSOLUTE = 1e-12
SAMPLE_N = (1, 7, 64, 255)
COLUMNS = [("scaled-schlick", None)] + [
    (method, j) for method in ("pow2-schlick", "pow2-linear") for j in TABLE_SQUARINGS
]


def column(method: str, squarings: int | None) -> dict:
    shipped = load_tables()[method]
    return shipped if squarings is None else shipped[str(squarings)]


def test_layout():
    shipped = load_tables()
    assert shipped["epicenter"] == 0.6
    assert shipped["n"] == list(range(1, 257)) == list(TABLE_N)
    assert tuple(TABLE_SQUARINGS) == (0, 1, 2, 3, 4, 5)
    assert set(FITTED_METHODS) == {"scaled-schlick", "pow2-schlick", "pow2-linear"}
    for method, j in COLUMNS:
        entries = column(method, j)
        for key in ("parameter", "max_relative_error"):
            values = np.array(entries[key], dtype=np.float64)
            assert values.shape == (256,) and np.all(np.isfinite(values)), (method, j, key)
        assert np.all(np.array(entries["parameter"]) > 0)
        assert np.all(np.array(entries["max_relative_error"]) >= 0)


def test_the_shipped_file_is_the_one_loaded():
    with tables.table_path().open(encoding="utf-8") as handle:
        assert json.load(handle) == load_tables()


@pytest.mark.parametrize("method, squarings", COLUMNS)
@pytest.mark.parametrize("n", SAMPLE_N)
def test_regenerated_entries_match_the_shipped_ones(method, squarings, n):
    parameter, error = fit_on_demand(method, float(n), squarings, 0.6)
    entries = column(method, squarings)
    assert parameter == pytest.approx(entries["parameter"][n - 1], rel=RELATIVE, abs=ABSOLUTE)
    assert error == pytest.approx(entries["max_relative_error"][n - 1], rel=RELATIVE, abs=ABSOLUTE)
    assert is_close_fit(parameter, entries["parameter"][n - 1], rel=RELATIVE) or error < ABSOLUTE


@pytest.mark.parametrize("method, squarings", COLUMNS)
def test_shipped_errors_are_what_the_fitter_measures(method, squarings):
    entries = column(method, squarings)
    options = {} if squarings is None else {"squarings": squarings}
    for n in (2, 13, 100, 256):
        result = fit(method, n, **options)
        assert (
            result.params["a" if method == "scaled-schlick" else "k"]
            == entries["parameter"][n - 1]
        )
        assert result.max_relative_error == pytest.approx(
            entries["max_relative_error"][n - 1], rel=RELATIVE, abs=ABSOLUTE
        )


def test_pow2_schlick_without_squarings_is_scaled_schlick():
    # (t / (k - k t + t))^1 is formula (3): the two columns are the same fit.
    np.testing.assert_allclose(
        column("pow2-schlick", 0)["parameter"],
        column("scaled-schlick", None)["parameter"],
        rtol=RELATIVE,
    )


@pytest.mark.parametrize("method", ["pow2-schlick", "pow2-linear"])
@pytest.mark.parametrize("j", TABLE_SQUARINGS)
def test_exact_where_two_to_the_j_is_n(method, j):
    # With k = 1 both forms are t^(2^j): the fit must find it.
    n = 2**j
    assert column(method, j)["parameter"][n - 1] == pytest.approx(1.0, abs=1e-12)
    assert column(method, j)["max_relative_error"][n - 1] < 1e-13


def test_scaled_schlick_parameter_ratio():
    a = np.array(column("scaled-schlick", None)["parameter"])
    ratio = a / np.arange(1, 257)
    assert ratio[0] == pytest.approx(1.0, abs=1e-12)  # n = 1: t itself, a = 1
    assert np.all((ratio >= 1.0 - 1e-12) & (ratio <= 1.25))
    assert np.all(np.diff(ratio) > 0)


def test_scaled_schlick_error_grows_with_n():
    errors = np.array(column("scaled-schlick", None)["max_relative_error"])
    assert np.all(np.diff(errors) > 0)


# ---------------------------------------------------------------------------------------------
# Table or fit on demand


@pytest.mark.parametrize("method, squarings", COLUMNS)
def test_integral_n_comes_from_the_table(method, squarings):
    entries = column(method, squarings)
    for n in (1, 64, 256):
        assert fitted(method, n, squarings) == (
            entries["parameter"][n - 1],
            entries["max_relative_error"][n - 1],
        )
        assert fitted(method, float(n), squarings, 0.6)[0] == entries["parameter"][n - 1]


@pytest.mark.parametrize(
    "method, squarings, n, epicenter",
    [
        ("scaled-schlick", None, 37.5, 0.6),
        ("scaled-schlick", None, 300.0, 0.6),
        ("scaled-schlick", None, 1024.0, 0.6),
        ("scaled-schlick", None, 64.0, 0.5),
        ("pow2-schlick", 3, 37.5, 0.6),
        ("pow2-schlick", 7, 64.0, 0.6),  # a j the tables do not hold
        ("pow2-linear", 2, 600.25, 0.6),
        ("pow2-linear", 3, 64.0, 0.7),
    ],
)
def test_other_cases_are_fitted_on_demand(method, squarings, n, epicenter):
    assert tables._table_entry(method, n, squarings, epicenter) is None
    parameter, error = fitted(method, n, squarings, epicenter)
    assert (parameter, error) == fit_on_demand(method, n, squarings, epicenter)
    options = {} if squarings is None else {"squarings": squarings}
    result = fit(method, n, epicenter=epicenter, **options)
    assert result.params["a" if method == "scaled-schlick" else "k"] == parameter
    assert result.max_relative_error == pytest.approx(error, rel=RELATIVE)
    assert abs(result.overshoot - result.undershoot) <= 1e-9 * error


def test_an_on_demand_fit_lies_between_its_tabulated_neighbours():
    a_low = fitted_parameter("scaled-schlick", 37, None, 0.6)
    a_high = fitted_parameter("scaled-schlick", 38, None, 0.6)
    a, error = fitted("scaled-schlick", 37.5, None)
    assert a_low < a < a_high
    assert fitted("scaled-schlick", 37, None)[1] < error < fitted("scaled-schlick", 38, None)[1]


def test_fit_on_demand_refuses_methods_without_a_parameter():
    with pytest.raises(ValueError, match="no fitted parameter"):
        fit_on_demand("schlick", 8.0, None, 0.6)


def test_without_a_table_file_everything_is_fitted(monkeypatch, tmp_path):
    monkeypatch.setattr(tables, "table_path", lambda: tmp_path / "missing.json")
    load_tables.cache_clear()
    try:
        assert load_tables() == {}
        assert tables._table_entry("scaled-schlick", 64, None, 0.6) is None
        assert fitted("scaled-schlick", 64, None) == fit_on_demand(
            "scaled-schlick", 64.0, None, 0.6
        )
    finally:
        monkeypatch.undo()
        load_tables.cache_clear()
    assert load_tables()["epicenter"] == 0.6


def test_generate_and_write_tables(tmp_path):
    calls = []
    generated = generate_tables(
        n_values=(2, 5), progress=lambda done, total: calls.append((done, total))
    )
    assert calls == [(i, 26) for i in range(1, 27)]
    assert generated["n"] == [2, 5] and generated["epicenter"] == 0.6
    assert generated["scaled-schlick"]["parameter"][1] == pytest.approx(
        column("scaled-schlick", None)["parameter"][4], rel=RELATIVE
    )
    path = write_tables(generated, tmp_path / "sub" / "tables.json")
    assert path == tmp_path / "sub" / "tables.json"
    assert json.loads(path.read_text(encoding="utf-8")) == generated
    assert not (tmp_path / "sub" / "tables.json.tmp").exists()
    # The shipped tables are untouched.
    assert load_tables()["n"] == list(range(1, 257))


def test_solve_minimax_reproduces_a_shipped_entry_directly():
    from specshade.lobes import METHODS

    n = 100.0
    p, extrema = solve_minimax(lambda a: METHODS["scaled-schlick"].prepare(n, a=a), n, 1.2 * n)
    assert p == pytest.approx(column("scaled-schlick", None)["parameter"][99], rel=RELATIVE)
    assert extrema.max_relative_error == pytest.approx(
        column("scaled-schlick", None)["max_relative_error"][99], rel=RELATIVE
    )


# ---------------------------------------------------------------------------------------------
# The policy for j


def expected_squarings(method: str, n: float, target: float = 1 / 255, max_squarings: int = 5):
    """The documented policy, written out: the smallest j whose fitted error reaches the
    target, else the j with the smallest error."""
    errors = [fit(method, n, squarings=j).max_relative_error for j in range(max_squarings + 1)]
    for j, error in enumerate(errors):
        if error <= target:
            return j
    return int(np.argmin(errors))


@pytest.mark.parametrize("method", ["pow2-schlick", "pow2-linear"])
@pytest.mark.parametrize("n", [1.0, 2.0, 3.0, 7.0, 16.0, 37.5, 64.0, 200.0, 256.0, 300.0, 1024.0])
def test_squarings_policy(method, n):
    j = prepare(method, n).params["squarings"]
    assert j == expected_squarings(method, n)
    assert fit(method, n).max_relative_error <= 1 / 255
    assert choose_squarings(method, n, 1 / 255, 5, 0.6) == j


@pytest.mark.parametrize("method", ["pow2-schlick", "pow2-linear"])
def test_squarings_policy_with_other_targets(method):
    for n, target, max_squarings in [
        (64.0, 1e-3, 5),
        (64.0, 1e-6, 5),
        (200.0, 1e-6, 3),
        (37.5, 0.05, 5),
        (64.0, 1e-3, 0),
    ]:
        j = prepare(method, n, target_error=target, max_squarings=max_squarings).params[
            "squarings"
        ]
        assert j == expected_squarings(method, n, target, max_squarings)
        assert 0 <= j <= max_squarings


@pytest.mark.parametrize("method", ["pow2-schlick", "pow2-linear"])
def test_squarings_never_exceed_five_by_default(method):
    for n in (1, 5, 32, 100, 255, 256, 512, 1024):
        assert prepare(method, n).params["squarings"] <= 5
        assert prepare(method, n, target_error=1e-9).params["squarings"] <= 5


def test_explicit_squarings_bypass_the_policy():
    assert prepare("pow2-schlick", 64, squarings=5).params == {
        "k": fitted_parameter("pow2-schlick", 64, 5, 0.6),
        "squarings": 5,
        "power": 32,
    }
    assert specular(0.99, 64, "pow2-schlick", squarings=5) == pytest.approx(0.99**64, rel=2e-3)
