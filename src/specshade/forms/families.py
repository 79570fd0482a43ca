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
from .primitives import check_integer_option, horner, square_repeatedly

CRITERIA = ("relative", "absolute", "display")


@jitable
def pow2_poly_form(t, coefficients, cut, squarings, floor):
    r"""$b(x)^{2^j}$, $b = 1 + c_1 x + \dots + c_d x^d$ by Horner (``coefficients`` from the
    highest degree down, ending with the constant 1), 0 from ``cut`` on and flushed to 0
    under ``floor`` (see ``squaring_floor`` in ``forms.primitives``)."""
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
    """``criterion`` if it is ``"relative"``, ``"absolute"`` or ``"display"``, else a
    ``ValueError``."""
    return validate_choice(criterion, CRITERIA, "option criterion")


def check_bound_option(bound):
    """``max_absolute_error`` as a float in (0, 1], or ``None`` (no bound); else a
    ``ValueError`` that names it.

    Examples
    --------
    >>> check_bound_option(0.5), check_bound_option(None)
    (0.5, None)
    """
    if bound is None:
        return None
    message = f"option max_absolute_error = {bound!r} must be a number in (0, 1], or None"
    if isinstance(bound, bool) or not isinstance(bound, (int, float, np.integer, np.floating)):
        raise ValueError(message)
    try:
        value = float(bound)
    except OverflowError:
        raise ValueError(message) from None
    if not (0.0 < value <= 1.0):
        raise ValueError(message)
    return value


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
