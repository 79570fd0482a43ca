r"""Shipped fits of the lobe families for n = 1..1024, and fits on demand for the rest.

``data/families.json`` holds, for every integer ``n`` in [1, 1024], the columns that win
:func:`specshade.best`'s two reference budgets and ``pow2-poly``'s defaults:

* ``pow2-poly`` under the relative criterion (epicenter 0.6, bounded by 1/255 on [0, 1])
  at four multiplications: degree 3 with one squaring;
* ``pow2-poly`` under the absolute criterion at five multiplications: degree 3 with two
  squarings, and degree 4 with one;
* ``spherical-gaussian`` under both criteria;
* ``pow2-rational`` at its defaults, degrees (1, 1) with four squarings (six
  multiplications and one division), under both criteria: what its run-time form reads.

The plain quartic is no longer shipped: held continuous it loses to the cubic with one
squaring at the same four multiplications under either criterion (and cannot meet the
relative criterion's bound), and its continuous absolute fits vary from 2 to 25/255
between neighbouring n, a poor table to read at a run-time n. That is 7 columns of 1024
fits, 0.76 MB. Every other case (other ``n``, degrees, squarings,
epicenters) is fitted on demand and cached; a non-integer ``n`` of a shipped column is
fitted from the linear start and from the nearest shipped row, and the better is kept (the
linear start alone can land in a worse minimum). ``specshade tables --families``
regenerates the file through joblib, one column per task, locally or on a Dask cluster.

Along a column the fit of ``n`` starts from that of ``n - 1`` (scaled coefficients vary
slowly with ``n``); under the absolute criterion, every 32nd ``n`` and wherever the error
jumps by more than 2 % the relative fit and the linear start are tried too, and the best of
all is kept.
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass
from functools import lru_cache
from importlib import resources
from pathlib import Path

import numpy as np

from .._cluster import on_cluster
from .._files import write_json
from .._validation import clamp_cosine
from ..defaults import CUT_HEIGHT, MAX_ABSOLUTE_ERROR
from ..forms.base import frozen_value
from ..forms.families import (
    check_bound_option,
    pow2_poly_form,
    pow2_rational_form,
    spherical_gaussian_form,
    validate_epicenter,
)
from ..forms.primitives import interpolated_row, squaring_floor
from .families import (
    SCALE_EPICENTER,
    FamilyFit,
    coefficient_count,
    cut_point,
    family_lobe,
    fit_family,
    fit_from_record,
    fit_from_starts,
    fit_record,
    measure_lobe,
    measurement_grid,
    scaled_coefficients,
)
from .family_columns import column_key, table_columns
from .family_forms import cut_height
from .family_points import shipped_point
from .fit_files import load_fit, store_fit

FAMILY_TABLE_FILE = "families.json"
FAMILY_TABLE_N = tuple(range(1, 1025))
STORED_DIGITS = 12
# Under the absolute criterion, every this many n the chain is also restarted from the
# relative fit (and wherever its error jumps by more than 2 %).
RESTART_EVERY = 32
# Along a column the absolute fits of four coefficients are polished (Nelder-Mead, see
# specshade.fitting.families) every this many n; the rows between start from a polished one.
POLISH_EVERY = 4


def _rounded(value: float) -> float:
    return float(f"{value:.{STORED_DIGITS}g}")


def fit_column(column: tuple, n_values=FAMILY_TABLE_N) -> dict:
    """One column: the coefficients, cut and errors of each ``n`` of ``n_values``, each fit
    started from the previous one (see the module notes). Coefficients are stored to
    :data:`STORED_DIGITS` significant digits and the errors are measured on them; a
    relative column also stores, per row, the bound held (one 8-bit step, or
    :data:`~specshade.fitting.families.BOUND_SLACK` times ``least_bound`` where the form
    cannot meet it)."""
    family, degrees, squarings, criterion = column
    rows: dict = {"coefficients": [], "cut": [], "error": [], "absolute_error": []}
    if criterion == "relative":
        rows.update(bound=[], least_bound=[])
    previous, previous_relative = None, None
    for index, n in enumerate(n_values):
        args = (family, float(n), degrees, squarings, criterion, SCALE_EPICENTER)
        fit, chained, relative = fit_from_starts(
            *args,
            (previous, previous_relative),
            relative_start=index % RESTART_EVERY == 0,
            polish=index % POLISH_EVERY == 0,
        )
        if (
            criterion == "absolute"
            and index % RESTART_EVERY
            and rows["error"]
            and (fit.error > 1.02 * rows["error"][-1])
        ):
            # A jump: the chain may have slid into a worse local minimum; start afresh.
            fit, chained, relative = fit_from_starts(*args, (chained,))
        stored = tuple(_rounded(c) for c in fit.coefficients)
        if _stored_jumps(family, degrees, squarings, stored):
            # Rounded to STORED_DIGITS, a base that nearly touched 0 slope now turns high:
            # fit afresh, from the linear start alone.
            fit, chained, relative = fit_from_starts(*args)
            stored = tuple(_rounded(c) for c in fit.coefficients)
        previous = chained
        previous_relative = relative if relative is not None else previous_relative
        cut = cut_point(family, degrees, stored, 1.0)

        def lobe(t, stored=stored, cut=cut):
            return family_lobe(family, degrees, squarings, stored, cut, 1.0 - t)

        rows["coefficients"].append(list(stored))
        rows["cut"].append(cut)
        rows["error"].append(measure_lobe(lobe, float(n), criterion, SCALE_EPICENTER))
        rows["absolute_error"].append(measure_lobe(lobe, float(n), "absolute"))
        if criterion == "relative":
            rows["bound"].append(fit.bound)
            rows["least_bound"].append(fit.least_bound)
    return rows


def _stored_jumps(family, degrees, squarings, stored) -> bool:
    """Whether stored coefficients cut the base higher than the fitter allows."""
    if family == "spherical-gaussian":
        return False
    cut = cut_point(family, degrees, stored, 1.0)
    return cut_height(family, degrees, squarings, stored, cut) > CUT_HEIGHT * (1.0 + 1e-6)


def generate_family_tables(
    n_values=FAMILY_TABLE_N, n_jobs: int = -1, columns=None, scheduler: str | None = None
) -> dict:
    """Fit every shipped column afresh, one joblib task per column (``n_jobs`` as in
    :class:`joblib.Parallel`), locally or, given the address of a Dask ``scheduler``, on
    that cluster's workers (:func:`specshade._cluster.on_cluster`): the same columns, bit
    for bit.

    Raises
    ------
    ValueError
        Where the scheduler cannot be reached.
    """
    from joblib import Parallel, delayed

    columns = table_columns() if columns is None else list(columns)
    with on_cluster(scheduler):
        results = Parallel(n_jobs=n_jobs)(
            delayed(fit_column)(column, tuple(n_values)) for column in columns
        )
    tables: dict = {"epicenter": SCALE_EPICENTER, "n": [int(n) for n in n_values], "columns": {}}
    for column, result in zip(columns, results):
        tables["columns"][column_key(*column)] = result
    return tables


def family_table_path() -> Path:
    """Where the shipped family tables live."""
    return Path(str(resources.files("specshade.fitting") / "data" / FAMILY_TABLE_FILE))


@lru_cache(maxsize=1)
def _shipped():
    path = family_table_path()
    if not path.exists():
        return frozen_value({"n": [], "columns": {}})
    with path.open(encoding="utf-8") as handle:
        return frozen_value(json.load(handle))


@lru_cache(maxsize=1)
def _rows():
    return {int(n): row for row, n in enumerate(_shipped()["n"])}


def write_family_tables(tables: dict, path: Path | None = None) -> Path:
    """Write ``tables`` as compact JSON, atomically; the next lookup reads the new file."""
    path = Path(path) if path is not None else family_table_path()
    write_json(path, tables, indent=None, separators=(",", ":"))
    _shipped.cache_clear()
    _rows.cache_clear()
    return path


def tabulated(family, n, degrees, squarings, criterion, epicenter=SCALE_EPICENTER):
    """The shipped :class:`FamilyFit` of this case, or ``None`` where the file lacks it."""
    if criterion == "relative" and epicenter != SCALE_EPICENTER:
        return None
    if not float(n).is_integer():
        return None
    row = _rows().get(int(n))
    column = _shipped()["columns"].get(column_key(family, tuple(degrees), squarings, criterion))
    if row is None or column is None:
        return None
    coefficients = tuple(column["coefficients"][row])
    return FamilyFit(
        family,
        float(n),
        tuple(degrees),
        squarings,
        criterion,
        SCALE_EPICENTER,
        coefficients,
        column["cut"][row],
        column["error"][row],
        column["absolute_error"][row],
        column["bound"][row] if criterion == "relative" else None,
        column["least_bound"][row] if criterion == "relative" else None,
    )


def fitted_family(
    family: str,
    n,
    degrees=(),
    squarings: int = 0,
    criterion: str = "relative",
    epicenter: float = SCALE_EPICENTER,
    bound=MAX_ABSOLUTE_ERROR,
) -> FamilyFit:
    """The shipped fit where the tables (or the shipped points of
    :mod:`specshade.fitting.family_points`) cover the case, else :func:`fit_family`
    (cached).

    Parameters
    ----------
    family, n, degrees, squarings, criterion, epicenter, bound
        As for :func:`specshade.fitting.families.fit_family`; the shipped relative fits
        hold the default bound (one 8-bit step).

    Returns
    -------
    FamilyFit

    Raises
    ------
    ValueError
        As :func:`~specshade.fitting.families.fit_family`, for a case the tables lack.

    Examples
    --------
    >>> fit = fitted_family("pow2-poly", 256, (3,), 1, "relative")
    >>> fit.absolute_error <= fit.bound * (1 + 1e-4), fit.cut > 1 - 0.6 ** (1 / 256)
    (True, True)
    """
    bound = check_bound_option(bound) if criterion == "relative" else None
    if bound == MAX_ABSOLUTE_ERROR or criterion != "relative":
        entry = tabulated(family, n, degrees, squarings, criterion, epicenter)
        if entry is not None and math.isfinite(entry.error):
            return entry
        if criterion != "relative" or epicenter == SCALE_EPICENTER:
            point = _shipped_point(family, n, degrees, squarings, criterion)
            if point is not None:
                return point
    fit = fit_family(family, n, degrees, squarings, criterion, epicenter, bound)
    near = None
    if bound == MAX_ABSOLUTE_ERROR or criterion != "relative":
        near = _nearest_row(family, fit.n, fit.degrees, squarings, fit.criterion, fit.epicenter)
    if near is None:
        return fit
    started = _fit_from_row(family, fit.n, fit.degrees, squarings, fit.criterion, near)
    return started if _better(started, fit) else fit


def _shipped_point(family, n, degrees, squarings, criterion) -> FamilyFit | None:
    """The shipped fit at one of the report's exponents (:mod:`.family_points`), checked
    as :func:`fit_family` checks its arguments; ``None`` where the file lacks it."""
    try:
        n = float(n)
        degrees = tuple(int(d) for d in degrees)
    except (TypeError, ValueError):
        return None
    if not (math.isfinite(n) and isinstance(squarings, int) and not isinstance(squarings, bool)):
        return None
    return shipped_point(family, n, degrees, squarings, criterion)


def _better(one: FamilyFit, other: FamilyFit) -> bool:
    """Whether ``one`` holds a bound as tight as ``other``'s and errs less."""
    if (one.least_bound or 0.0) != (other.least_bound or 0.0):
        return (one.least_bound or 0.0) < (other.least_bound or 0.0)
    return one.error < other.error


def _nearest_row(family, n, degrees, squarings, criterion, epicenter):
    """The shipped fit of the integer nearest ``n`` in 1..1024, for a shipped column and the
    epicenter it was fitted for; else ``None``."""
    if criterion == "relative" and epicenter != SCALE_EPICENTER:
        return None
    nearest = min(max(round(n), FAMILY_TABLE_N[0]), FAMILY_TABLE_N[-1])
    return tabulated(family, nearest, degrees, squarings, criterion)


@lru_cache(maxsize=256)
def _fit_from_row(family, n, degrees, squarings, criterion, near) -> FamilyFit:
    """The fit of ``n`` started from the shipped fit ``near`` of a neighbouring integer, as
    the table's chain starts each fit from the last; on demand, for an ``n`` between or past
    the rows, it lands in the chain's minimum where the linear start may not."""
    arguments = (family, n, degrees, squarings, criterion, near.n, near.coefficients)
    kept = load_fit("fit_from_row", arguments, coefficient_count(family, degrees))
    if kept is not None:
        return fit_from_record(family, n, degrees, squarings, criterion, SCALE_EPICENTER, kept)
    start = scaled_coefficients(family, degrees, near.n, near.coefficients)
    fit = fit_from_starts(
        family, n, degrees, squarings, criterion, SCALE_EPICENTER, (start,), relative_start=False
    )[0]
    store_fit("fit_from_row", arguments, fit_record(fit))
    return fit


# --------------------------------------------------------------------------- run-time n

# A run-time n reads these rows: row r holds the constants of n = r + 1.
RUNTIME_ROWS = len(FAMILY_TABLE_N)
# The fractional exponents k + f (k = 1..1023) at which the run-time lobe is measured.
RUNTIME_FRACTIONS = (0.25, 0.5, 0.75)
# Cosines per exponent in the run-time measurement (measurement_grid's layout).
RUNTIME_CHECK_POINTS = 2049
# The run-time error is also stated from this exponent on, past the first rows, where
# neighbouring fits differ most.
RUNTIME_FAR_N = 16.0


def is_tabulated(family: str, degrees: tuple, squarings: int, criterion: str) -> bool:
    """Whether the shipped file holds this column (for every ``n`` in 1..1024)."""
    key = column_key(family, tuple(degrees), squarings, criterion)
    return key in _shipped()["columns"] and len(_shipped()["n"]) == RUNTIME_ROWS


@lru_cache(maxsize=16)
def runtime_table(family: str, degrees: tuple, squarings: int, criterion: str):
    """The column as a read-only float32 array of shape ``(1024, columns)``, row ``r`` the
    constants of $n = r + 1$: the coefficients (lowest degree first) and, for the cut
    families, the cut; what :func:`specshade.forms.primitives.interpolated_row` reads."""
    if not is_tabulated(family, degrees, squarings, criterion):
        raise ValueError(f"no shipped column {column_key(family, degrees, squarings, criterion)}")
    column = _shipped()["columns"][column_key(family, tuple(degrees), squarings, criterion)]
    columns = [np.asarray(column["coefficients"], dtype=np.float64)]
    if family != "spherical-gaussian":
        columns.append(np.asarray(column["cut"], dtype=np.float64)[:, None])
    table = np.ascontiguousarray(np.concatenate(columns, axis=1).astype(np.float32))
    table.setflags(write=False)
    return table


@dataclass(frozen=True)
class RuntimeTableError:
    r"""What reading a shipped column at a run-time ``n`` costs, measured on the lobe.

    The lobe is the run-time form on float32 cosines (:data:`RUNTIME_CHECK_POINTS` of
    :func:`~specshade.fitting.families.measurement_grid` per exponent), its error under the
    column's criterion against $t^n$ in float64.

    Attributes
    ----------
    criterion
        ``"relative"`` (on the epicenter 0.6) or ``"absolute"`` (on [0, 1]).
    fitted_error
        Largest error of the shipped fixed-``n`` fits, n = 1..1024 (from the file).
    integer_error
        Largest error of the run-time lobe at n = 1..1024.
    fractional_error, fractional_n
        Largest error of the run-time lobe at n = k + f (k = 1..1023, f in
        :data:`RUNTIME_FRACTIONS`) and where it is.
    excess, far_excess
        Largest excess of the error at k + f over the larger fixed-``n`` error of k and
        k + 1: over all k, and for k >= :data:`RUNTIME_FAR_N`.
    """

    criterion: str
    fitted_error: float
    integer_error: float
    fractional_error: float
    fractional_n: float
    excess: float
    far_excess: float


def _lobe_errors(formula, arguments, exponents, criterion: str):
    errors = np.empty(len(exponents))
    with np.errstate(all="ignore"):
        for index, n in enumerate(exponents):
            t = measurement_grid(
                float(n), criterion, SCALE_EPICENTER, RUNTIME_CHECK_POINTS
            ).astype(np.float32)
            f = formula(clamp_cosine(t), *arguments(np.float32(n)))
            f = np.clip(np.broadcast_to(f, t.shape), 0.0, 1.0).astype(np.float64)
            y = t.astype(np.float64) ** float(n)
            errors[index] = (
                np.abs(f / y - 1.0) if criterion == "relative" else np.abs(f - y)
            ).max()
    return errors


@lru_cache(maxsize=16)
def runtime_table_error(
    family: str, degrees: tuple, squarings: int, criterion: str
) -> RuntimeTableError:
    """Measure the run-time form that reads this shipped column
    (:func:`specshade.forms.families.column_runtime`) over n = 1..1024 and n = k + f; see
    :class:`RuntimeTableError`. About a second."""
    formula, arguments = column_runtime(family, degrees, squarings, criterion)
    fitted = np.asarray(
        _shipped()["columns"][column_key(family, degrees, squarings, criterion)]["error"]
    )
    whole = np.asarray(FAMILY_TABLE_N, dtype=np.float64)
    integer = _lobe_errors(formula, arguments, whole, criterion)
    k = whole[:-1]
    fractional_n = np.concatenate([k + f for f in RUNTIME_FRACTIONS])
    fractional = _lobe_errors(formula, arguments, fractional_n, criterion)
    neighbours = np.tile(np.maximum(fitted[:-1], fitted[1:]), len(RUNTIME_FRACTIONS))
    excess = fractional - neighbours
    far = np.floor(fractional_n) >= RUNTIME_FAR_N
    worst = int(np.argmax(fractional))
    return RuntimeTableError(
        criterion,
        fitted_error=float(fitted.max()),
        integer_error=float(integer.max()),
        fractional_error=float(fractional[worst]),
        fractional_n=float(fractional_n[worst]),
        excess=float(max(excess.max(), 0.0)),
        far_excess=float(max(excess[far].max(), 0.0)),
    )


# The run-time form of a shipped column (the families' LobeMethod.runtime).


def column_runtime(family: str, degrees: tuple, squarings: int, criterion: str):
    """``(formula, arguments)`` of a shipped column (see
    :func:`specshade.fitting.family_tables.runtime_table`) with ``n`` a run-time value:
    ``arguments(n)`` reads the table's row at ``n`` (rows of floor(n) and floor(n) + 1
    blended linearly) and returns what the fixed-``n`` formula takes."""
    table = runtime_table(family, tuple(degrees), squarings, criterion)
    if family == "spherical-gaussian":
        return spherical_gaussian_form, lambda n: (interpolated_row(table, n)[0],)
    floor = squaring_floor(squarings)
    if family == "pow2-rational":
        p, q = degrees

        def rational_arguments(n):
            row = interpolated_row(table, n)
            numerator = tuple(reversed(row[:p])) + (1.0,)
            denominator = tuple(reversed(row[p : p + q])) + (1.0,)
            return (numerator, denominator, row[p + q], squarings, floor)

        return pow2_rational_form, rational_arguments
    degree = degrees[0]

    def arguments(n):
        row = interpolated_row(table, n)
        return (tuple(reversed(row[:degree])) + (1.0,), row[degree], squarings, floor)

    return pow2_poly_form, arguments


def tabulated_runtime_columns(family: str) -> list[tuple]:
    """The ``(degrees, squarings, criterion)`` that a run-time ``n`` of ``family`` takes:
    the shipped columns."""
    return [
        (degrees, squarings, criterion)
        for name, degrees, squarings, criterion in table_columns()
        if name == family and is_tabulated(name, degrees, squarings, criterion)
    ]


def check_runtime_epicenter(family: str, criterion: str, epicenter) -> None:
    """The shipped relative fits are for epicenter 0.6; anything else is refused."""
    epicenter = validate_epicenter(epicenter)
    if criterion == "relative" and epicenter != SCALE_EPICENTER:
        raise ValueError(
            f"option epicenter = {epicenter:g}: with a run-time n, {family} takes the shipped "
            f"fits, epicenter {SCALE_EPICENTER:g}"
        )


def check_runtime_bound(family: str, criterion: str, bound) -> None:
    """The shipped relative fits hold the default bound (one 8-bit step); with a run-time
    ``n`` any other is refused."""
    bound = check_bound_option(bound)
    if criterion == "relative" and bound != MAX_ABSOLUTE_ERROR:
        raise ValueError(
            f"option max_absolute_error = {bound!r}: with a run-time n, {family} takes the "
            f"shipped fits, which hold |f - t^n| <= 1/255"
        )


def fit_bounds(fit: FamilyFit) -> dict:
    """A fit's absolute error and, for a relative fit, the bound it holds and (where the
    bound asked for was out of the form's reach) the smallest it meets: the parameters that
    :func:`specshade.lobes.prepare` reports beside ``error``."""
    found: dict = {"absolute_error": fit.absolute_error}
    if fit.criterion == "relative":
        found["max_absolute_error"] = fit.bound
        if fit.least_bound is not None:
            found["least_bound"] = fit.least_bound
    return found


def _percent_or_steps(error: float, criterion: str) -> str:
    return f"{100 * error:.3g} %" if criterion == "relative" else f"{255 * error:.3g}/255"


def column_notes(family: str, degrees: tuple, squarings: int, criterion: str) -> tuple:
    """What reading the shipped column at a run-time ``n`` costs, measured
    (:func:`specshade.fitting.family_tables.runtime_table_error`), one line each."""
    table = runtime_table(family, tuple(degrees), squarings, criterion)
    error = runtime_table_error(family, tuple(degrees), squarings, criterion)
    where = "on the epicenter 0.6" if criterion == "relative" else "on [0, 1]"
    kind = "relative" if criterion == "relative" else "absolute"
    fractions = ", ".join(f"k + {f:g}" for f in RUNTIME_FRACTIONS)

    def show(value):
        return _percent_or_steps(value, criterion)

    return (
        f"Constants: the shipped {criterion} fits for n = 1..1024, a {table.shape[0]} x "
        f"{table.shape[1]} float32 table; rows floor(n) and floor(n) + 1 blended linearly.",
        f"  max {kind} error {where}: {show(error.integer_error)} at integer n (the fixed-n "
        f"fits: {show(error.fitted_error)}),",
        f"  {show(error.fractional_error)} at n = {fractions} (worst at n = "
        f"{error.fractional_n:g}), at most {show(error.excess)} above the larger fixed-n "
        f"error of k and k + 1,",
        f"  {show(error.far_excess)} above it for n >= {RUNTIME_FAR_N:g}.",
    )
