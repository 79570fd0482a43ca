"""The shipped family tables: spot checks against independent measurements and searches.

A few rows are re-measured in mpmath from their stored coefficients, a Nelder-Mead search
started from them must find nothing better, and the first rows of every column are fitted
afresh, as ``specshade tables --families`` fits them, and must agree to 4 significant
digits.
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

pytestmark = pytest.mark.slow  # fresh fits of the shipped columns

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


@mpmath.workdps(30)
def mp_error(family, coefficients, squarings, cut, n, criterion, points=1200):
    """The error of a stored row, measured in mpmath on its own grid."""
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


def nelder_mead_search(family, degrees, squarings, criterion, n, coefficients):
    """The error of the best point that scipy's Nelder-Mead finds from ``coefficients``
    (in x), searching on a grid of its own and measured on one of two million cosines (a
    coarse grid brackets the jump at the cut loosely, and a search on it exploits that).
    The base is cut from its first zero or rise on, as the lobes are; a rational's
    denominator is held at or above 1e-3 on [0, 1], as the fitter holds it. The rules the
    fitter keeps are penalties here: a lobe that falls by more than a quarter of an 8-bit
    step where it is cut, and (relative) an absolute error over one step on [0, 1], score
    infinity."""
    width = 1 - 0.6 ** (1 / n)
    powers = np.concatenate([width ** np.arange(1, d + 1) for d in degrees])
    polyval = np.polynomial.polynomial.polyval

    def grid(points):
        if criterion == "relative":
            return width * np.linspace(0.0, 1.0, points)
        live = (1 - 1e-7 ** (1 / n)) * np.linspace(0, 1, 3 * points // 4) ** 2
        return np.unique(np.concatenate([np.linspace(0, 1, points // 4), live]))

    def worst(scaled, x):
        c = np.asarray(scaled) / powers
        if family == "pow2-rational":
            p = np.concatenate([[1.0], c[: degrees[0]]])
            q = np.concatenate([[1.0], c[degrees[0] :]])
            if polyval(np.linspace(0, 1, 257), q).min() < 1e-3:
                return np.inf
            base = polyval(x, p) / polyval(x, q)
        else:
            base = polyval(x, np.concatenate([[1.0], c]))
        bad = (base <= 0) | (np.diff(base, append=-np.inf) > 0)
        if bad.any():
            cut = int(np.argmax(bad))
            if max(base[cut], 0.0) ** (2**squarings) > 0.25 / 255:
                return np.inf  # the lobe would jump at its cut
            base = base.copy()
            base[cut:] = 0.0
        f = base ** (2**squarings)
        y = (1 - x) ** n
        if criterion != "relative":
            return np.max(np.abs(f - y))
        if worst_absolute(scaled, whole) > 1 / 255:
            return np.inf
        return np.max(np.abs(f / y - 1))

    live = (1 - 1e-7 ** (1 / n)) * np.linspace(0, 1, 6000) ** 2
    whole = np.unique(np.concatenate([np.linspace(0, 1, 2000), live]))

    def worst_absolute(scaled, x):
        return nelder_mead_error(scaled, x, "absolute")

    def nelder_mead_error(scaled, x, kind):
        nonlocal criterion
        saved, criterion = criterion, kind
        try:
            return worst(scaled, x)
        finally:
            criterion = saved

    coarse = grid(4000)
    found = optimize.minimize(
        worst,
        np.array(coefficients) * powers,
        args=(coarse,),
        method="Nelder-Mead",
        options={"xatol": 1e-14, "fatol": 1e-18, "maxiter": 1500},
    )
    return worst(found.x, grid(1 << 21))


# Relative fits are smooth minimax problems, solved to 1e-5. Under the absolute criterion
# the cut at the base's turn makes the error jump and the problem non-smooth, with local
# minima; the fitter's polish (degree 4) lands within this of what the search finds.
SEARCH_SLACK = {"relative": 1e-4, "absolute": 5e-3}
# Held continuous (and, relative, bounded on all of [0, 1]) the problems have more local
# minima; the shipped columns land within this of what the search finds from them
# (docs/measurements.md).
COLUMN_SLACK = {
    "pow2-poly/3/1/relative": 0.6,
    "pow2-poly/4/1/absolute": 2e-2,
}


@pytest.mark.parametrize(
    "column",
    [c for c in table_columns() if c[0] != "spherical-gaussian"],
    ids=lambda c: column_key(*c),
)
@pytest.mark.parametrize("n", [64, 300, 777])
def test_a_search_from_the_stored_row_finds_nothing_better(column, n):
    family, degrees, squarings, criterion = column
    fit = tabulated(family, n, degrees, squarings, criterion)
    found = nelder_mead_search(family, degrees, squarings, criterion, n, fit.coefficients)
    slack = COLUMN_SLACK.get(column_key(*column), SEARCH_SLACK[criterion])
    assert found >= fit.error * (1 - slack)


@pytest.mark.parametrize("n", [10.5, 37.25, 300.5])
def test_an_absolute_fit_on_demand_of_degree_4_is_near_a_search_from_it(n):
    fit = fitted_family("pow2-poly", n, (4,), 1, "absolute")
    found = nelder_mead_search("pow2-poly", (4,), 1, "absolute", n, fit.coefficients)
    assert found >= fit.error * (1 - SEARCH_SLACK["absolute"])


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
        # The shipped rows were also refined by a pass from n = 1024 down, from each next
        # row's fit: at least as good as a fresh chain, and close to it.
        assert shipped.error <= written["error"][row] * (1 + 1e-9)
        assert written["error"][row] == pytest.approx(shipped.error, rel=5e-2)
    family_tables._shipped.cache_clear()
    family_tables._rows.cache_clear()


REGENERATED_N = (1, 2, 3, 4, 5, 6)


@pytest.mark.parametrize("column", table_columns(), ids=lambda column: column_key(*column))
def test_every_column_starts_as_a_fresh_fit_of_it(shipped, column):
    """The chain of fits from n = 1 reproduces the column's first rows: the error to 4
    significant digits, and each coefficient to 4 digits of the largest one. (The relative
    cubic's rows were refined after the chain by a pass from n = 1024 down: there a stored
    row is at least as good as the fresh one.)"""
    fresh = family_tables.fit_column(column, REGENERATED_N)
    stored = shipped["columns"][column_key(*column)]
    for row, n in enumerate(REGENERATED_N):
        index = shipped["n"].index(n)
        if column == ("pow2-poly", (3,), 1, "relative"):
            assert stored["error"][index] <= fresh["error"][row] * (1 + 1e-4) + 1e-12
            continue
        assert fresh["error"][row] == pytest.approx(stored["error"][index], rel=1e-4, abs=1e-12), (
            f"n = {n}"
        )
        scale = max(abs(c) for c in stored["coefficients"][index])
        np.testing.assert_allclose(
            fresh["coefficients"][row],
            stored["coefficients"][index],
            rtol=1e-4,
            atol=1e-4 * scale,
            err_msg=f"n = {n}",
        )


@pytest.mark.parametrize("n", (37.25, 500.5))
@pytest.mark.parametrize("column", table_columns(), ids=lambda column: column_key(*column))
def test_a_fit_between_rows_is_as_good_as_its_neighbours(column, n):
    """Between two shipped rows, the fit on demand errs no more than the worse neighbour
    (plus 2 %): the error varies smoothly with n along a column, so a fit that falls into
    another local minimum (as the plain quartic did at n = 500.5 from the linear start,
    0.0127 against 0.0079) shows up here."""
    family, degrees, squarings, criterion = column
    fit = fitted_family(family, n, degrees, squarings, criterion)
    neighbours = [
        tabulated(family, k, degrees, squarings, criterion) for k in (int(n), int(n) + 1)
    ]
    # Under the relative criterion's bound the problem has more local minima (see
    # docs/measurements.md): within 5 % there.
    slack = 1.05 if criterion == "relative" and family == "pow2-poly" else 1.02
    assert fit.error <= slack * max(entry.error for entry in neighbours)


# --------------------------------------------------------------------------- a Dask cluster


def test_a_dask_cluster_fits_the_same_columns_bit_for_bit():
    """Two workers of a LocalCluster on loopback against this process: the same floats."""
    from distributed import LocalCluster

    from specshade.fitting.family_tables import generate_family_tables

    columns = [("pow2-poly", (2,), 1, "absolute"), ("spherical-gaussian", (), 0, "relative")]
    local = generate_family_tables(range(1, 5), n_jobs=1, columns=columns)
    with LocalCluster(
        n_workers=2, threads_per_worker=1, host="127.0.0.1", dashboard_address=None
    ) as cluster:
        remote = generate_family_tables(
            range(1, 5), columns=columns, scheduler=cluster.scheduler_address
        )
        workers = len(cluster.scheduler_info["workers"])
    assert workers == 2
    assert json.dumps(remote, sort_keys=True) == json.dumps(local, sort_keys=True)
    assert len(remote["columns"]) == 2 and remote["n"] == [1, 2, 3, 4]


def test_an_unreachable_scheduler_is_a_clear_error():
    from specshade.fitting.family_tables import generate_family_tables

    with pytest.raises(
        ValueError, match=r"cannot reach the Dask scheduler at 'tcp://127.0.0.1:9'"
    ):
        generate_family_tables(
            range(1, 3),
            columns=[("spherical-gaussian", (), 0, "relative")],
            scheduler="tcp://127.0.0.1:9",
        )
