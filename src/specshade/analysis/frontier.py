r"""Beyond the paper: error against multiplications for every family, and the two targets.

* :func:`frontier`: for one ``n`` and criterion, the smallest error each family reaches
  within $M$ multiplications, $M = 1..6$ (the paper's methods beside the new families);
* :func:`target_sweep`: over every integer ``n`` in [1, 1024], the largest error of the
  best tabulated ``pow2-poly`` at four multiplications (relative) and five (absolute), in
  float64 and in float32 evaluation.

Every error is measured on the formula (:func:`specshade.fitting.families.measure_lobe`);
float32 errors evaluate :func:`specshade.specular` on float32 cosines against float64
$t^n$ on a dense grid.
"""

from __future__ import annotations

import numpy as np

from ..fitting.best import _measure

__all__ = ["FAMILY_GROUPS", "frontier", "target_sweep"]

# Each group: (label, method, options(m, j, criterion) for j squarings within m
# multiplications, or None where none fits).
def _poly(m, j, criterion):
    d = min(4, m - j)
    return None if d < 1 else {"degree": d, "squarings": j, "criterion": criterion}


def _rational(m, j, criterion):
    fits = [pq for pq in ((2, 1), (1, 2), (1, 1)) if sum(pq) + j <= m]
    if not fits:
        return None
    p, q = fits[0]
    return {"numerator_degree": p, "denominator_degree": q, "squarings": j,
            "criterion": criterion}


def _paper(m, j, criterion):
    return {"squarings": j} if 1 + j <= m and j <= 5 else None


FAMILY_GROUPS = (
    ("pow2-poly", "pow2-poly", _poly),
    ("pow2-rational (1 div)", "pow2-rational", _rational),
    ("pow2-schlick (paper, 1 div)", "pow2-schlick", _paper),
    ("pow2-linear", "pow2-linear", _paper),
)


def frontier(n: float, criterion: str = "relative", max_multiplications: int = 6) -> list:
    """Rows ``{"family", "multiplications", "error", "options"}``: the best of each family
    within ``m`` multiplications, ``m = 1..max_multiplications``; plus ``spherical-gaussian``
    (one multiplication and one ``exp2``) as its own row.

    Parameters
    ----------
    n
        The exponent, in [1, 1024].
    criterion
        ``"relative"`` or ``"absolute"``.
    max_multiplications
        The largest budget of the rows.

    Returns
    -------
    list of dict

    Raises
    ------
    ValueError
        For an invalid ``n`` or criterion.

    Examples
    --------
    >>> rows = frontier(16.0, "relative", 2)
    >>> [row["family"] for row in rows if row["multiplications"] == 2][:1]
    ['pow2-poly']
    """
    rows = []
    for label, method, options_for in FAMILY_GROUPS:
        for m in range(1, max_multiplications + 1):
            found = []
            for j in range(0, m):
                options = options_for(m, j, criterion)
                if options is None:
                    continue
                relative, absolute = _measure(method, float(n), options, 0.6)
                found.append((relative if criterion == "relative" else absolute, options))
            if found:
                error, options = min(found, key=lambda item: item[0])
                rows.append({"family": label, "multiplications": m, "error": error,
                             "options": options})
    relative, absolute = _measure("spherical-gaussian", float(n), {"criterion": criterion},
                                  0.6)
    rows.append({"family": "spherical-gaussian (1 exp2)", "multiplications": 1,
                 "error": relative if criterion == "relative" else absolute,
                 "options": {"criterion": criterion}})
    return rows


def _float32_error(method, n, options, criterion) -> float:
    if criterion == "relative":
        low = 0.6 ** (1.0 / n)
        t = (1.0 - (1.0 - low) * np.linspace(0.0, 1.0, 20001)).astype(np.float32)
        t = t[t.astype(np.float64) >= low]
    else:
        live = 1.0 - 1e-7 ** (1.0 / n)
        t = np.concatenate([1.0 - live * np.linspace(0.0, 1.0, 20001) ** 2,
                            np.linspace(0.0, 1.0, 5001)]).astype(np.float32)
    from ..lobes import specular

    y = specular(t, n, method, backend="numpy", **options).astype(np.float64)
    exact = t.astype(np.float64) ** n
    return float(np.max(np.abs(y / exact - 1.0)) if criterion == "relative"
                 else np.max(np.abs(y - exact)))


def target_sweep(n_values=range(1, 1025)) -> dict:
    """For each criterion's budget, the largest error over ``n_values`` of the best shipped
    ``pow2-poly`` column (float64, from the tables; and float32, measured), where it is
    reached, and which degrees win how often.

    The best formula within the budget is at least as good as the best shipped column, so
    these are bounds on what :func:`specshade.best` gives.
    """
    from ..fitting.family_tables import tabulated

    budgets = {"relative": ((3, 1), (4, 0)), "absolute": ((3, 2), (4, 1), (4, 0))}
    result = {}
    for criterion, configs in budgets.items():
        worst64 = worst32 = (0.0, None)
        wins: dict = {}
        for n in n_values:
            fits = [tabulated("pow2-poly", n, (d,), j, criterion) for d, j in configs]
            fit = min(fits, key=lambda f: f.error)
            key = f"{fit.degrees[0]}/{fit.squarings}"
            wins[key] = wins.get(key, 0) + 1
            if fit.error > worst64[0]:
                worst64 = (fit.error, n)
            options = {"degree": fit.degrees[0], "squarings": fit.squarings,
                       "criterion": criterion}
            single = _float32_error("pow2-poly", float(n), options, criterion)
            if single > worst32[0]:
                worst32 = (single, n)
        result[criterion] = {"float64": worst64[0], "float64_n": worst64[1],
                             "float32": worst32[0], "float32_n": worst32[1], "wins": wins,
                             "multiplications": sum(configs[0])}
    return result
