r"""Shipped fits at the report's exponents: every form of the families that the report's
frontier and worst-case sweep measure, at each of their exponents.

The report measures, at n = 1, 4, 16, 64, 256 and 1024 (:data:`POINT_EXPONENTS`, the
exponents of the frontier and of the built-in scenes), every ``pow2-poly`` within eight
multiplications, every ``pow2-rational`` and ``spherical-gaussian`` within six, under each
criterion: some 700 fits that the shipped columns (:mod:`specshade.fitting.family_tables`)
do not hold, a few seconds each. ``data/points.json`` holds them, each exactly as
:func:`specshade.fitting.families.fit_family` gives it at the defaults (epicenter 0.6, the
relative criterion bounded by one 8-bit step): :func:`shipped_point` returns it in place of
a fit on demand, so a report, ``best`` or ``fit`` at these exponents gives the same numbers,
bit for bit, in a fraction of the time. ``specshade tables --points`` fits them afresh,
one joblib task per form, locally or on a Dask cluster.
"""

from __future__ import annotations

import json
from functools import lru_cache
from importlib import resources
from pathlib import Path

from .._cluster import on_cluster
from .._files import write_json
from ..defaults import MAX_ABSOLUTE_ERROR
from ..forms.base import frozen_value
from .families import (
    CRITERIA,
    RATIONAL_DEGREES,
    SCALE_EPICENTER,
    FamilyFit,
    fit_family,
    fit_from_record,
    fit_record,
)
from .family_columns import column_key, table_columns

__all__ = [
    "POINT_EXPONENTS",
    "POINT_FILE",
    "generate_points",
    "point_forms",
    "point_path",
    "shipped_point",
    "write_points",
]

POINT_FILE = "points.json"
# The frontier's exponents (16, 64, 256, 1024) and the built-in scenes' (1, 4, 16, 64, 256).
POINT_EXPONENTS = (1, 4, 16, 64, 256, 1024)
# pow2-poly up to the worst-case sweep's largest budget; the others up to the frontier's.
POLY_MULTIPLICATIONS = 8
OTHER_MULTIPLICATIONS = 6


def point_forms() -> list[tuple]:
    """``(family, degrees, squarings, criterion)`` of every shipped point's form, the
    shipped columns' forms left out (their fits are in ``families.json``)."""
    columns = set(table_columns())
    forms: list[tuple] = []
    for criterion in CRITERIA:
        for d in range(1, 5):
            for j in range(POLY_MULTIPLICATIONS - d + 1):
                forms.append(("pow2-poly", (d,), j, criterion))
        for p, q in RATIONAL_DEGREES:
            for j in range(OTHER_MULTIPLICATIONS - p - q + 1):
                forms.append(("pow2-rational", (p, q), j, criterion))
        forms.append(("spherical-gaussian", (), 0, criterion))
    return [form for form in forms if form not in columns]


def _key(family: str, degrees: tuple, squarings: int, criterion: str) -> str:
    return column_key(family, tuple(degrees), squarings, criterion)


def fit_points(form: tuple, exponents=POINT_EXPONENTS) -> dict:
    """``{str(n): record}`` of one form's fits at ``exponents``: one joblib task of
    :func:`generate_points`."""
    family, degrees, squarings, criterion = form
    return {
        f"{n:g}": fit_record(fit_family(family, float(n), degrees, squarings, criterion))
        for n in exponents
    }


def generate_points(
    exponents=POINT_EXPONENTS, n_jobs: int = -1, forms=None, scheduler: str | None = None
) -> dict:
    """Fit every form of :func:`point_forms` (or ``forms``) at ``exponents``, one joblib
    task per form (``n_jobs`` as in :class:`joblib.Parallel`), locally or on the Dask
    cluster of ``scheduler`` (:func:`specshade._cluster.on_cluster`).

    Raises
    ------
    ValueError
        Where the scheduler cannot be reached.
    """
    from joblib import Parallel, delayed

    forms = point_forms() if forms is None else list(forms)
    exponents = tuple(float(n) for n in exponents)
    with on_cluster(scheduler):
        results = Parallel(n_jobs=n_jobs)(delayed(fit_points)(form, exponents) for form in forms)
    return {
        "epicenter": SCALE_EPICENTER,
        "bound": MAX_ABSOLUTE_ERROR,
        "exponents": [float(n) for n in exponents],
        "fits": {_key(*form): result for form, result in zip(forms, results)},
    }


def point_path() -> Path:
    """Where the shipped points live."""
    return Path(str(resources.files("specshade.fitting") / "data" / POINT_FILE))


@lru_cache(maxsize=1)
def _shipped():
    path = point_path()
    if not path.exists():
        return frozen_value({"fits": {}})
    with path.open(encoding="utf-8") as handle:
        return frozen_value(json.load(handle))


def write_points(points: dict, path: Path | None = None) -> Path:
    """Write ``points`` as compact JSON, atomically; the next lookup reads the new file."""
    path = Path(path) if path is not None else point_path()
    write_json(path, points, indent=None, separators=(",", ":"))
    _shipped.cache_clear()
    return path


def shipped_point(family, n, degrees, squarings, criterion) -> FamilyFit | None:
    """The shipped fit of this form at ``n`` (at the defaults: epicenter 0.6, the relative
    criterion bounded by one 8-bit step), or ``None`` where the file lacks it."""
    shipped = _shipped()
    if (
        shipped.get("epicenter") != SCALE_EPICENTER
        or shipped.get("bound") != MAX_ABSOLUTE_ERROR
        or not float(n).is_integer()
    ):
        return None
    record = shipped["fits"].get(_key(family, degrees, squarings, criterion), {}).get(f"{n:g}")
    if record is None:
        return None
    return fit_from_record(
        family, float(n), tuple(degrees), int(squarings), criterion, SCALE_EPICENTER, record
    )
