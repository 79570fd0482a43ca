"""Shipped tables of fitted parameters for n = 1..256, and fits on demand for any other n.

``data/tables.json`` holds, for the default epicenter 0.6 and every integer ``n`` in
[1, 256]: ``a`` of ``scaled-schlick``, and ``k`` of ``pow2-schlick`` and ``pow2-linear`` for
each number of squarings ``j`` in 0..5, each with its minimax error. ``specshade tables``
regenerates the file. Any other ``n``, ``j`` or epicenter is fitted on demand and cached.
"""

from __future__ import annotations

import json
import math
from functools import lru_cache
from importlib import resources
from pathlib import Path

from .._files import write_json
from ..defaults import EPICENTER, TABLE_MAX_SQUARINGS, TABLE_N
from ..forms.base import frozen_value, thawed_value
from ..forms.primitives import fitted_form
from .minimax import solve_minimax

TABLE_SQUARINGS = tuple(range(TABLE_MAX_SQUARINGS + 1))
TABLE_EPICENTER = EPICENTER
FITTED_METHODS = ("scaled-schlick", "pow2-schlick", "pow2-linear")
TABLE_FILE = "tables.json"


def _initial_guess(method: str, n: float, squarings: int | None) -> float:
    """A starting value near the minimax parameter, to bracket it quickly."""
    if method == "scaled-schlick":
        return 1.2 * n
    # Both pow2 forms are $1 - 2^j k (1 - t) + \dots$ near the peak, against $1 - n(1 - t)$.
    return n / 2.0 ** (squarings or 0)


def _maker(method: str, n: float, squarings: int | None):
    """The method with a trial parameter, as its ``prepare`` builds it for a given one."""
    return lambda p: fitted_form(method, float(p), squarings)


@lru_cache(maxsize=8192, typed=True)
def fit_on_demand(method: str, n: float, squarings: int | None, epicenter: float):
    """``(parameter, max_relative_error)`` of a fresh minimax fit."""
    if method not in FITTED_METHODS:
        raise ValueError(f"method {method!r} has no fitted parameter")
    p, extrema = solve_minimax(
        _maker(method, n, squarings), n, _initial_guess(method, n, squarings), epicenter
    )
    return p, extrema.max_relative_error


def table_path() -> Path:
    """Where the shipped tables live."""
    return Path(str(resources.files("specshade.fitting") / "data" / TABLE_FILE))


@lru_cache(maxsize=1)
def _shipped_tables():
    """The shipped tables as read, once, and frozen (read-only mappings, tuples): every
    lookup shares them, so no caller may change them."""
    path = table_path()
    if not path.exists():
        return frozen_value({})
    with path.open(encoding="utf-8") as handle:
        return frozen_value(json.load(handle))


def load_tables() -> dict:
    """The shipped tables, as the caller's own copy (empty where the file is missing, so
    everything is fitted). The file is read once; ``load_tables.cache_clear()`` reads it
    again on the next call."""
    return thawed_value(_shipped_tables())


load_tables.cache_clear = _shipped_tables.cache_clear  # type: ignore[attr-defined]


def _table_entry(method: str, n: float, squarings: int | None, epicenter: float):
    if epicenter != TABLE_EPICENTER or not float(n).is_integer() or not 1 <= n <= 256:
        return None
    tables = _shipped_tables()
    if method not in tables:
        return None
    column = tables[method] if squarings is None else tables[method].get(str(squarings))
    if column is None:
        return None
    index = _row_index().get(int(n))
    if index is None:
        return None
    return column["parameter"][index], column["max_relative_error"][index]


@lru_cache(maxsize=1)
def _row_index():
    """Row of each tabulated exponent, read from the file's own ``n`` list (read-only)."""
    return frozen_value({int(n): row for row, n in enumerate(_shipped_tables().get("n", ()))})


def fitted(method: str, n: float, squarings: int | None, epicenter: float = TABLE_EPICENTER):
    """``(parameter, max_relative_error)``: from the shipped table where it covers the case.

    Parameters
    ----------
    method : str
        A canonical name from :data:`FITTED_METHODS`.
    n : float
        The exponent; the table covers the integers in [1, 256].
    squarings : int or None
        The number of squarings ``j`` (the table holds 0..5); ``None`` for
        ``scaled-schlick``, which has none.
    epicenter : float, default 0.6
        The epicenter's lower bound; only 0.6 is tabulated.

    Returns
    -------
    tuple of (float, float)
        The minimax parameter (``a`` or ``k``) and its largest relative error on the
        epicenter; fitted on demand (and cached) where the table does not cover the case.

    Examples
    --------
    >>> parameter, error = fitted("scaled-schlick", 64, None)
    >>> round(parameter, 3), round(error, 4)
    (78.975, 0.0207)
    """
    entry = _table_entry(method, n, squarings, epicenter)
    if entry is not None:
        return entry
    return fit_on_demand(method, float(n), squarings, float(epicenter))


def fitted_parameter(method: str, n: float, squarings: int | None, epicenter: float) -> float:
    """The minimax parameter (``a`` or ``k``) of ``method`` for ``n`` and ``squarings``.

    Parameters
    ----------
    method, n, squarings, epicenter
        As for :func:`fitted`.

    Returns
    -------
    float
        The first item of :func:`fitted`'s result.
    """
    return fitted(method, n, squarings, epicenter)[0]


def choose_squarings(
    method: str, n: float, target_error: float, max_squarings: int, epicenter: float
) -> int:
    """The smallest ``j <= max_squarings`` whose fitted error is at most ``target_error``;
    where none reaches it, the ``j`` with the smallest fitted error.

    Parameters
    ----------
    method : str
        ``"pow2-schlick"`` or ``"pow2-linear"`` (canonical names).
    n : float
        The exponent.
    target_error : float
        The largest relative error on the epicenter that is good enough.
    max_squarings : int
        The most squarings to consider, at least 0.
    epicenter : float
        The epicenter's lower bound, as for :func:`fitted`.

    Returns
    -------
    int
        The chosen number of squarings, in ``[0, max_squarings]``.

    Examples
    --------
    >>> choose_squarings("pow2-schlick", 64, 0.01, 5, 0.6)
    2
    """
    errors = [fitted(method, n, j, epicenter)[1] for j in range(max_squarings + 1)]
    for j, error in enumerate(errors):
        if error <= target_error:
            return j
    return min(range(len(errors)), key=errors.__getitem__)


def generate_tables(n_values=TABLE_N, progress=None) -> dict:
    """Fit every shipped column afresh; ``progress(done, total)`` is called as it goes.

    Parameters
    ----------
    n_values : sequence of int, default 1..256
        The exponents to fit, the table's rows.
    progress : callable, optional
        ``progress(done, total)``, called after each fit with the fits done and the number
        to do; ``None`` reports nothing.

    Returns
    -------
    dict
        ``"epicenter"`` (0.6), ``"n"`` (the rows), ``"scaled-schlick"`` (one column), and
        ``"pow2-schlick"`` and ``"pow2-linear"``, each a column per squarings ``"0"`` to
        ``"5"``; a column is ``{"parameter": [...], "max_relative_error": [...]}``. The layout
        that :func:`write_tables` writes and the lookups read.
    """
    columns = [("scaled-schlick", None)] + [
        (method, j) for method in ("pow2-schlick", "pow2-linear") for j in TABLE_SQUARINGS
    ]
    total = len(columns) * len(n_values)
    done = 0
    result: dict = {"epicenter": TABLE_EPICENTER, "n": list(n_values)}
    for method, j in columns:
        parameters, errors = [], []
        for n in n_values:
            p, extrema = solve_minimax(
                _maker(method, float(n), j),
                float(n),
                _initial_guess(method, n, j),
                TABLE_EPICENTER,
            )
            parameters.append(p)
            errors.append(extrema.max_relative_error)
            done += 1
            if progress is not None:
                progress(done, total)
        column = {"parameter": parameters, "max_relative_error": errors}
        if j is None:
            result[method] = column
        else:
            result.setdefault(method, {})[str(j)] = column
    return result


def write_tables(tables: dict, path: Path | None = None) -> Path:
    """Write ``tables`` as compact JSON, atomically (:mod:`specshade._files`).

    The cached shipped tables are dropped, so later lookups read the file written.

    Parameters
    ----------
    tables : dict
        Tables in the layout of :func:`generate_tables`.
    path : path-like, optional
        Where to write; ``None`` writes the shipped file, ``data/tables.json`` in the package.

    Returns
    -------
    pathlib.Path
        The path written.
    """
    path = Path(path) if path is not None else table_path()
    write_json(path, tables, indent=None, separators=(",", ":"))
    _shipped_tables.cache_clear()
    _row_index.cache_clear()
    return path


def is_close_fit(a: float, b: float, rel: float = 1e-9) -> bool:
    """Whether two fitted parameters agree (used when comparing a table to a refit)."""
    return math.isclose(a, b, rel_tol=rel, abs_tol=0.0)
