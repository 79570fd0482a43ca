r"""Formulas and option checks shared by the fitted families (``pow2-poly``,
``pow2-rational``, ``spherical-gaussian``); see :mod:`specshade.fitting.families`.

Each formula is a plain function of the clamped cosine (see :mod:`specshade._ops`), written
around $x = 1 - t$, which is exact for $t \ge 1/2$ (Sterbenz) and so keeps every bit near
the peak.
"""

from __future__ import annotations

import numpy as np

from .._ops import jitable, literal, where_less
from .._validation import validate_choice, validate_epicenter
from ._forms import check_integer_option, horner, square_repeatedly

CRITERIA = ("relative", "absolute")


@jitable
def pow2_poly_form(t, coefficients, cut, squarings, floor):
    r"""$b(x)^{2^j}$, $b = 1 + c_1 x + \dots + c_d x^d$ by Horner (``coefficients`` from the
    highest degree down, ending with the constant 1), 0 from ``cut`` on and flushed to 0
    under ``floor`` (see ``squaring_floor`` in ``_forms``)."""
    zero = literal(0.0, t)
    x = literal(1.0, t) - t
    base = where_less(x, cut, horner(x, coefficients), zero)
    return square_repeatedly(where_less(base, floor, zero, base), squarings)


@jitable
def pow2_rational_form(t, numerator, denominator, cut, squarings, floor):
    r"""$(p(x)/q(x))^{2^j}$, each by Horner (highest degree first, ending with 1), 0 from
    ``cut`` on and flushed to 0 under ``floor``; $q \ge 10^{-3}$ on $[0, 1]$."""
    zero = literal(0.0, t)
    x = literal(1.0, t) - t
    ratio = horner(x, numerator) / horner(x, denominator)
    base = where_less(x, cut, ratio, zero)
    return square_repeatedly(where_less(base, floor, zero, base), squarings)


@jitable
def spherical_gaussian_form(t, rate):
    r"""$2^{\lambda (t - 1)}$: one multiplication, one addition, one ``exp2``."""
    return np.exp2(rate * (t - literal(1.0, t)))


def check_criterion_option(criterion) -> str:
    """``criterion`` if it is ``"relative"`` or ``"absolute"``, else a ``ValueError``."""
    return validate_choice(criterion, CRITERIA, "option criterion")


def check_family_options(criterion, epicenter, squarings, low: int, high: int):
    """The shared options checked: ``(criterion, epicenter, squarings)``; ``squarings`` in
    ``[low, high]``."""
    criterion = check_criterion_option(criterion)
    epicenter = validate_epicenter(epicenter)
    squarings = check_integer_option("squarings", squarings, low, high)
    return criterion, epicenter, squarings


def high_first(coefficients_low_first) -> tuple:
    """``(c_d, ..., c_1, 1.0)`` from ``(c_1, ..., c_d)``: what :func:`horner` takes."""
    return tuple(float(c) for c in reversed(tuple(coefficients_low_first))) + (1.0,)


# ---------------------------------------------------------------------------------------------
# A run-time n: the shipped fits as a table of per-n constants, read at n by
# interpolated_row and passed to the fixed-n formula unchanged.


def column_runtime(family: str, degrees: tuple, squarings: int, criterion: str):
    """``(formula, arguments)`` of a shipped column (see
    :func:`specshade.fitting.family_tables.runtime_table`) with ``n`` a run-time value:
    ``arguments(n)`` reads the table's row at ``n`` (rows of floor(n) and floor(n) + 1
    blended linearly) and returns what the fixed-``n`` formula takes."""
    from ..fitting.family_tables import runtime_table
    from ._forms import interpolated_row, squaring_floor

    table = runtime_table(family, tuple(degrees), squarings, criterion)
    if family == "spherical-gaussian":
        return spherical_gaussian_form, lambda n: (interpolated_row(table, n)[0],)
    degree, floor = degrees[0], squaring_floor(squarings)

    def arguments(n):
        row = interpolated_row(table, n)
        return (tuple(reversed(row[:degree])) + (1.0,), row[degree], squarings, floor)

    return pow2_poly_form, arguments


def tabulated_runtime_columns(family: str) -> list[tuple]:
    """The ``(degrees, squarings, criterion)`` that a run-time ``n`` of ``family`` takes:
    the shipped columns."""
    from ..fitting.family_tables import is_tabulated, table_columns

    return [
        (degrees, squarings, criterion)
        for name, degrees, squarings, criterion in table_columns()
        if name == family and is_tabulated(name, degrees, squarings, criterion)
    ]


def check_runtime_epicenter(family: str, criterion: str, epicenter) -> None:
    """The shipped relative fits are for epicenter 0.6; anything else is refused."""
    from ..fitting.families import SCALE_EPICENTER

    epicenter = validate_epicenter(epicenter)
    if criterion == "relative" and epicenter != SCALE_EPICENTER:
        raise ValueError(
            f"option epicenter = {epicenter:g}: with a run-time n, {family} takes the shipped "
            f"fits, epicenter {SCALE_EPICENTER:g}"
        )


def _percent_or_steps(error: float, criterion: str) -> str:
    return f"{100 * error:.3g} %" if criterion == "relative" else f"{255 * error:.3g}/255"


def column_notes(family: str, degrees: tuple, squarings: int, criterion: str) -> tuple:
    """What reading the shipped column at a run-time ``n`` costs, measured
    (:func:`specshade.fitting.family_tables.runtime_table_error`), one line each."""
    from ..fitting.family_tables import (
        RUNTIME_FAR_N,
        RUNTIME_FRACTIONS,
        runtime_table,
        runtime_table_error,
    )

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
