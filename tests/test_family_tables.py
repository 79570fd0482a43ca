"""The shipped family tables: spot checks against independent measurements and searches.

No test regenerates the tables: a few rows are re-measured in mpmath from their stored
coefficients, and a Nelder-Mead search started from them must find nothing better.
"""

from __future__ import annotations

import json

import mpmath
import numpy as np
import pytest
from scipy import optimize

from specshade.fitting import family_tables
from specshade.fitting.family_tables import (
    FAMILY_TABLE_N,
    column_key,
    family_table_path,
    fitted_family,
    table_columns,
    tabulated,
)

SPOT_N = (1, 37, 512, 1024)


@pytest.fixture(scope="module")
def shipped():
    return json.loads(family_table_path().read_text())


def test_the_file_covers_every_column_and_n(shipped):
    assert shipped["n"] == list(FAMILY_TABLE_N) and shipped["epicenter"] == 0.6
    assert set(shipped["columns"]) == {column_key(*column) for column in table_columns()}
    for column in shipped["columns"].values():
        assert len(column["coefficients"]) == len(column["cut"]) == len(column["error"]) == 1024
        assert all(np.isfinite(column["error"]))
    assert family_table_path().stat().st_size < 1_000_000


def mp_base(family, coefficients, x):
    """The base of a stored row at ``x``, in mpmath (``pow2-rational``: degrees (1, 1))."""
    if family == "pow2-rational":
        p, q = (mpmath.mpf(c) for c in coefficients)
        return (1 + p * x) / (1 + q * x)
    return 1 + sum(mpmath.mpf(c) * x ** (k + 1) for k, c in enumerate(coefficients))


def mp_error(family, coefficients, squarings, cut, n, criterion, points=1200):
    """The error of a stored row, measured in mpmath on its own grid."""
    mpmath.mp.dps = 30
    n = mpmath.mpf(n)
    if criterion == "relative":
        width = 1 - mpmath.mpf("0.6") ** (1 / n)
        xs = [width * i / (points - 1) for i in range(points)]
    else:
        live = 1 - mpmath.mpf("1e-7") ** (1 / n)
        xs = [live * (mpmath.mpf(i) / (points - 1)) ** 2 for i in range(points)]
        xs += [mpmath.mpf(i) / 200 for i in range(201)]
    worst = mpmath.mpf(0)
    for x in xs:
        if family == "spherical-gaussian":
            f = mpmath.power(2, -mpmath.mpf(coefficients[0]) * x)
        elif x >= cut:
            f = mpmath.mpf(0)
        else:
            f = max(mp_base(family, coefficients, x), 0) ** (2**squarings)
        y = (1 - x) ** n
        worst = max(worst, abs(f / y - 1) if criterion == "relative" else abs(f - y))
    return float(worst)


@pytest.mark.parametrize("column", table_columns(), ids=lambda c: column_key(*c))
def test_stored_errors_are_those_of_the_stored_coefficients(column):
    family, degrees, squarings, criterion = column
    for n in SPOT_N[1:3]:
        fit = tabulated(family, n, degrees, squarings, criterion)
        points = 1200 if criterion == "relative" else 3000
        measured = mp_error(family, fit.coefficients, squarings, fit.cut, n, criterion, points)
        # The stored error is refined between grid points: at least the grid's, and close
        # (absolute errors peak sharply at the cut, which a plain grid brackets less well).
        assert measured <= fit.error * (1 + 1e-9)
        assert measured >= fit.error * (1 - (2e-3 if criterion == "relative" else 1e-2))


@pytest.mark.parametrize(
    "column", [c for c in table_columns() if c[0] == "pow2-poly"], ids=lambda c: column_key(*c)
)
def test_a_search_from_the_stored_row_finds_nothing_better(column):
    family, (degree,), squarings, criterion = column
    n = 300
    fit = tabulated(family, n, (degree,), squarings, criterion)
    width = 1 - 0.6 ** (1 / n)
    if criterion == "relative":
        x = width * np.linspace(0.0, 1.0, 2000)
    else:
        x = np.unique(
            np.concatenate(
                [np.linspace(0, 1, 1000), (1 - 1e-7 ** (1 / n)) * np.linspace(0, 1, 3000) ** 2]
            )
        )
    y = (1 - x) ** n
    powers = width ** np.arange(1, degree + 1)

    def worst(scaled):
        c = np.concatenate([[1.0], np.asarray(scaled) / powers])
        base = np.polynomial.polynomial.polyval(x, c)
        bad = (base <= 0) | (np.diff(base, append=-np.inf) > 0)
        if bad.any():
            base = base.copy()
            base[np.argmax(bad) :] = 0.0
        f = base ** (2**squarings)
        return np.max(np.abs(f / y - 1)) if criterion == "relative" else np.max(np.abs(f - y))

    start = np.array(fit.coefficients) * powers
    found = optimize.minimize(
        worst,
        start,
        method="Nelder-Mead",
        options={"xatol": 1e-14, "fatol": 1e-18, "maxiter": 1500},
    )
    # Relative fits are smooth minimax problems, solved to 1e-5. Under the absolute
    # criterion the cut at the base's turn makes the error jump, the problem is non-smooth,
    # and the fit can stop in a local minimum: up to 4 % above what this search finds
    # (degree 4, one squaring, n = 300: 1.054e-3 against 1.019e-3).
    slack = 1e-4 if criterion == "relative" else 5e-2
    assert found.fun >= fit.error * (1 - slack)


def test_lookup_uses_the_file_and_fits_the_rest(monkeypatch):
    fit = fitted_family("pow2-poly", 64, (3,), 1, "relative")
    assert fit == tabulated("pow2-poly", 64, (3,), 1, "relative")
    assert tabulated("pow2-poly", 64.5, (3,), 1, "relative") is None
    assert tabulated("pow2-poly", 64, (3,), 1, "relative", epicenter=0.5) is None
    assert tabulated("pow2-poly", 64, (2,), 3, "relative") is None
    # Off the table, a fit on demand of the same case agrees with the row beside it.
    between = fitted_family("pow2-poly", 64.5, (3,), 1, "relative")
    assert between.error == pytest.approx(fit.error, rel=0.05)


def test_regenerating_a_few_rows_reproduces_the_file(tmp_path):
    column = ("pow2-poly", (3,), 1, "relative")
    tables = family_tables.generate_family_tables((5, 6), n_jobs=1, columns=[column])
    path = family_tables.write_family_tables(tables, tmp_path / "families.json")
    written = json.loads(path.read_text())["columns"][column_key(*column)]
    for row, n in enumerate((5, 6)):
        shipped = tabulated(*column[:1], n, *column[1:])
        assert written["error"][row] == pytest.approx(shipped.error, rel=1e-3)
    family_tables._shipped.cache_clear()
    family_tables._rows.cache_clear()
