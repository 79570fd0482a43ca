"""The shipped columns of :mod:`specshade.fitting.family_tables` and their names in the
file (shared with :mod:`specshade.fitting.family_points`)."""

from __future__ import annotations

from ..forms.families import CRITERIA

__all__ = ["column_key", "table_columns"]


def table_columns() -> list[tuple]:
    """``(family, degrees, squarings, criterion)`` of every shipped column."""
    columns: list[tuple] = [("pow2-poly", (3,), 1, "relative")]
    columns += [("pow2-poly", (d,), 5 - d, "absolute") for d in (3, 4)]
    columns += [("pow2-rational", (1, 1), 4, criterion) for criterion in CRITERIA[:2]]
    columns += [("spherical-gaussian", (), 0, criterion) for criterion in CRITERIA[:2]]
    return columns


def column_key(family: str, degrees: tuple, squarings: int, criterion: str) -> str:
    """The column's name in the file, e.g. ``"pow2-poly/3/1/relative"``.

    Examples
    --------
    >>> column_key("pow2-poly", (3,), 1, "relative")
    'pow2-poly/3/1/relative'
    """
    return "/".join([family, "+".join(str(d) for d in degrees) or "-", str(squarings), criterion])
