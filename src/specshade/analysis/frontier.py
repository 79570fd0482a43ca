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
    return {"numerator_degree": p, "denominator_degree": q, "squarings": j, "criterion": criterion}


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
                rows.append(
                    {"family": label, "multiplications": m, "error": error, "options": options}
                )
    relative, absolute = _measure("spherical-gaussian", float(n), {"criterion": criterion}, 0.6)
    rows.append(
        {
            "family": "spherical-gaussian (1 exp2)",
            "multiplications": 1,
            "error": relative if criterion == "relative" else absolute,
            "options": {"criterion": criterion},
        }
    )
    return rows


def _float32_error(method, n, options, criterion) -> float:
    if criterion == "relative":
        low = 0.6 ** (1.0 / n)
        t = (1.0 - (1.0 - low) * np.linspace(0.0, 1.0, 20001)).astype(np.float32)
        t = t[t.astype(np.float64) >= low]
    else:
        live = 1.0 - 1e-7 ** (1.0 / n)
        t = np.concatenate(
            [1.0 - live * np.linspace(0.0, 1.0, 20001) ** 2, np.linspace(0.0, 1.0, 5001)]
        ).astype(np.float32)
    from ..lobes import specular

    y = specular(t, n, method, backend="numpy", **options).astype(np.float64)
    exact = t.astype(np.float64) ** n
    return float(
        np.max(np.abs(y / exact - 1.0)) if criterion == "relative" else np.max(np.abs(y - exact))
    )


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
            options = {
                "degree": fit.degrees[0],
                "squarings": fit.squarings,
                "criterion": criterion,
            }
            single = _float32_error("pow2-poly", float(n), options, criterion)
            if single > worst32[0]:
                worst32 = (single, n)
        result[criterion] = {
            "float64": worst64[0],
            "float64_n": worst64[1],
            "float32": worst32[0],
            "float32_n": worst32[1],
            "wins": wins,
            "multiplications": sum(configs[0]),
        }
    return result


REPORT_EXPONENTS = (16, 64, 256, 1024)


def figure_shipped_errors():
    """``(figure, axes)``: the error of each shipped ``pow2-poly`` and ``spherical-gaussian``
    column against ``n`` (1..1024), relative (left) and absolute (right), with the targets.

    Examples
    --------
    >>> figure, axes = figure_shipped_errors()
    >>> len(axes)
    2
    """
    from matplotlib.figure import Figure

    from ..fitting.family_tables import FAMILY_TABLE_N, table_columns, tabulated

    figure = Figure(figsize=(10, 4))
    axes = figure.subplots(1, 2)
    n = np.array(FAMILY_TABLE_N, dtype=float)
    for axis, criterion, target, unit in (
        (axes[0], "relative", 5e-6, 100.0),
        (axes[1], "absolute", 0.5 / 255, 255.0),
    ):
        for family, degrees, squarings, column_criterion in table_columns():
            if column_criterion != criterion:
                continue
            errors = [tabulated(family, k, degrees, squarings, criterion).error for k in n]
            label = family if not degrees else f"{family} d={degrees[0]} j={squarings}"
            axis.loglog(n, np.maximum(np.array(errors) * unit, 1e-16), label=label)
        axis.axhline(target * unit, color="black", linestyle="--", label="target")
        axis.set_xlabel("n")
        axis.set_ylabel(
            "max relative error (%)" if criterion == "relative" else "max absolute error (1/255)"
        )
        axis.set_title(f"{criterion}: shipped fits")
        axis.legend(fontsize=7)
    figure.tight_layout()
    return figure, axes


def build_beyond_paper(context):
    """The report's section: the shipped fits against both targets, and the best formula
    per budget at a few exponents (read from the shipped tables: no fit is made here)."""
    from ..fitting.family_tables import tabulated
    from .figures import save_figure
    from .report_parts import Section, _e, _table

    figure, _ = figure_shipped_errors()
    save_figure(figure, context.out_dir / "beyond_paper.png")
    budgets = (("relative", 4, ((3, 1), (4, 0))), ("absolute", 5, ((3, 2), (4, 1), (4, 0))))
    rows, data = [], []
    for n in REPORT_EXPONENTS:
        for criterion, multiplications, configs in budgets:
            fit = min(
                (tabulated("pow2-poly", n, (d,), j, criterion) for d, j in configs),
                key=lambda item: item.error,
            )
            gaussian = tabulated("spherical-gaussian", n, (), 0, criterion)
            shown = (
                (lambda e: f"{100 * e:.3g} %")
                if criterion == "relative"
                else (lambda e: f"{255 * e:.3g}/255")
            )
            rows.append(
                [
                    str(n),
                    _e(criterion),
                    str(multiplications),
                    _e(f"pow2-poly degree {fit.degrees[0]}, j = {fit.squarings}"),
                    shown(fit.error),
                    shown(gaussian.error),
                ]
            )
            data.append(
                {
                    "n": n,
                    "criterion": criterion,
                    "multiplications": multiplications,
                    "degree": fit.degrees[0],
                    "squarings": fit.squarings,
                    "error": fit.error,
                    "spherical_gaussian_error": gaussian.error,
                }
            )
    context.write_json("beyond_paper.json", data)
    body = (
        "<p>Division-free lobes b(1 - t)^(2^j), b a minimax-fitted polynomial "
        "(<code>pow2-poly</code>), and the spherical Gaussian exp2(&lambda;(t - 1)) "
        "(one multiplication and one exp2), from the shipped tables. Targets: 0.0005 % "
        "relative on the epicenter at four multiplications, 0.5/255 absolute on [0, 1] at "
        "five. <code>specshade best</code> chooses among every family for any budget.</p>"
        '<figure><img src="beyond_paper.png" alt="shipped fits against n">'
        "<figcaption>Error of each shipped fit against n, with the targets.</figcaption>"
        "</figure>"
        + _table(
            [
                "n",
                "criterion",
                "multiplications",
                "best shipped formula",
                "error",
                "spherical Gaussian",
            ],
            rows,
            "numbers",
        )
        + '<p>Data: <a href="beyond_paper.json">beyond_paper.json</a>.</p>'
    )
    context.advance("beyond the paper")
    return Section("beyond-paper", "Beyond the paper: fitted families", body)
