r"""Beyond the paper: error against multiplications for every method, and the two targets.

* :func:`frontier` (one ``n`` and criterion) and :func:`frontier_grid` (several, every
  formula measured once, in parallel, with an optional cache on disk): for each method of
  :data:`FAMILY_GROUPS` (the new families, ``pow2-linear``, ``chebyshev`` and the paper's
  methods), the smallest error of its formulas within $M$ multiplications, $M = 1..6$;
  :func:`best_per_budget` picks the best of them per budget, :func:`figure_family_frontier`
  draws them;
* :func:`pareto_fronts`: for each ``n`` and budget, the formulas that no other beats on
  all three figures at once (relative error on the epicenter, absolute and display error on
  [0, 1]): the trade-off that :func:`specshade.best`'s criteria take points of;
* :func:`target_sweep`: over every integer ``n`` in [1, 1024], the largest error of the
  best tabulated ``pow2-poly`` at four multiplications (relative) and five (absolute), in
  float64 and in float32 evaluation.

Every error is measured on the formula (:func:`specshade.fitting.families.measure_lobe`),
every multiplication count by the operation counter (:func:`specshade.operation_counts`);
float32 errors evaluate :func:`specshade.specular` on float32 cosines against float64
$t^n$ on a dense grid.
"""

from __future__ import annotations

import numpy as np

from ..defaults import EPICENTER, MAX_ABSOLUTE_ERROR, STEP_ALLOWANCE
from ..fitting.families import BOUND_RTOL
from ..fitting.family_forms import cut_height
from ..fitting.family_tables import FAMILY_TABLE_N, table_columns, tabulated
from ..forms.families import CRITERIA, check_criterion_option
from ..lobes import prepare, specular
from ..lobes.pow2_rational import DEGREES as RATIONAL_DEGREES
from ..selection.best import _measure
from .measure_cache import measure_all
from .metrics import largest_step
from .opcount import operation_counts
from .pareto_figure import figure_pareto

__all__ = [
    "FAMILY_GROUPS",
    "best_per_budget",
    "extra_cost",
    "figure_family_frontier",
    "figure_pareto",
    "frontier",
    "frontier_grid",
    "measure_candidate",
    "pareto_front",
    "pareto_fronts",
    "target_sweep",
]


# Every formula of each method within the largest budget, as options for one criterion: the
# families take the criterion as an option; the other methods have one fit, measured under
# both criteria.
def _poly(criterion, most):
    return [
        {"degree": d, "squarings": j, "criterion": criterion}
        for j in range(most)
        for d in range(1, 5)
        if d + j <= most
    ]


def _rational(criterion, most):
    return [
        {"numerator_degree": p, "denominator_degree": q, "squarings": j, "criterion": criterion}
        for j in range(most)
        for p, q in RATIONAL_DEGREES
        if p + q + j <= most
    ]


def _squarings(criterion, most):
    return [{"squarings": j} for j in range(min(most, MAX_PAPER_SQUARINGS + 1))]


def _one(criterion, most):
    return [{}]


FAMILY_GROUPS = (
    # (label, method, candidates(criterion, most), the method takes a criterion, of the paper)
    ("pow2-poly", "pow2-poly", _poly, True, False),
    ("pow2-rational", "pow2-rational", _rational, True, False),
    ("spherical-gaussian", "spherical-gaussian", lambda c, m: [{"criterion": c}], True, False),
    ("pow2-linear", "pow2-linear", _squarings, False, False),
    ("chebyshev", "chebyshev", lambda c, m: [{"degree": d} for d in range(1, m)], False, False),
    ("schlick", "schlick", _one, False, True),
    ("scaled-schlick (formula 3)", "scaled-schlick", _one, False, True),
    ("pow2-schlick (formula 4)", "pow2-schlick", _squarings, False, True),
    ("lyon", "lyon", _squarings, False, True),
    ("taylor", "taylor", lambda c, m: [{"terms": k} for k in range(2, 6)], False, True),
    ("power-angle", "power-angle", _squarings, False, True),
    ("kuijk-blake", "kuijk-blake", _one, False, True),
    ("lut", "lut", _one, False, True),
)
MAX_PAPER_SQUARINGS = 5
FRONTIER_MULTIPLICATIONS = 6
FRONTIER_EXPONENTS = (16, 64, 256, 1024)
FRONTIER_CRITERIA = CRITERIA
# The three figures of every formula, one per criterion, that the Pareto front compares.
FIGURES = CRITERIA


def measure_candidate(method: str, n: float, options: dict) -> dict | None:
    """The errors, operation counts and continuity of one formula: ``{"relative",
    "absolute", "display", "counts", "jumps", "holds_bound"}`` (errors in float64,
    :func:`specshade.fitting.families.measure_lobe`, the display error in 8-bit sRGB steps;
    counts by :func:`specshade.operation_counts`; ``jumps`` by
    :func:`specshade.analysis.largest_step`; ``holds_bound``: whether the absolute error is
    within the relative criterion's default bound, one 8-bit step, and a fitted family met
    the bound it was fitted under), or ``None`` where the method refuses ``n`` or the
    options.

    Examples
    --------
    >>> measure_candidate("pow2-linear", 16.0, {"squarings": 4})["counts"]["multiplications"]
    5
    """
    try:
        counts = operation_counts(method, n, **options)
        relative, absolute, display = _measure(method, float(n), dict(options), EPICENTER)
        jumps = largest_step(method, float(n), **options)["jumps"]
        params = prepare(method, float(n), **options).params
    except ValueError:
        return None
    holds = absolute <= MAX_ABSOLUTE_ERROR * (1 + BOUND_RTOL) and "least_bound" not in params
    return {
        "relative": relative,
        "absolute": absolute,
        "display": display,
        "counts": counts,
        "jumps": jumps,
        "holds_bound": bool(holds),
    }


def extra_cost(counts: dict) -> str:
    """What a formula needs besides multiplications and additions, in words.

    Examples
    --------
    >>> extra_cost({"multiplications": 2, "divisions": 1}), extra_cost({})
    (' (1 div)', '')
    """
    parts = [
        f"{counts[key]} {word}"
        for key, word in (
            ("divisions", "div"),
            ("transcendentals", "transc."),
            ("lookups", "lookup"),
        )
        if counts.get(key)
    ]
    return f" ({', '.join(parts)})" if parts else ""


def _group_tasks(n, criteria, most):
    """``(group index, criterion or None, (method, n, options))`` of every candidate."""
    tasks = []
    for index, (_, method, candidates, takes_criterion, _) in enumerate(FAMILY_GROUPS):
        for criterion in criteria if takes_criterion else (None,):
            for options in candidates(criterion or "relative", most):
                tasks.append((index, criterion, (method, float(n), options)))
    return tasks


def frontier_grid(
    exponents=FRONTIER_EXPONENTS,
    criteria=FRONTIER_CRITERIA,
    max_multiplications: int = FRONTIER_MULTIPLICATIONS,
    cache=None,
    jobs: int | None = 1,
) -> dict:
    """:func:`frontier` for every exponent and criterion, every formula measured once, the
    independent measurements spread over ``jobs`` processes and kept in ``cache`` (see
    :func:`specshade.analysis.measure_cache.measure_all`).

    Returns
    -------
    dict
        ``{(criterion, n): rows}``, the rows as :func:`frontier` gives them.
    """
    tasks = {n: _group_tasks(n, criteria, max_multiplications) for n in exponents}
    flat = [task[2] for n in exponents for task in tasks[n]]
    measured = iter(measure_all(measure_candidate, flat, cache=cache, jobs=jobs))
    results = {n: [(task, next(measured)) for task in tasks[n]] for n in exponents}
    grid = {}
    for n in exponents:
        for criterion in criteria:
            grid[(criterion, n)] = _frontier_rows(results[n], criterion, max_multiplications)
    return grid


def _frontier_rows(measured, criterion, most) -> list:
    rows = []
    for index, (label, method, _, _, of_paper) in enumerate(FAMILY_GROUPS):
        found = [
            (
                result[criterion],
                result["counts"]["multiplications"],
                options,
                result["counts"],
                result["holds_bound"] or criterion != "relative",
            )
            for (group, task_criterion, (_, _, options)), result in measured
            if group == index
            and task_criterion in (criterion, None)
            and result is not None
            and not result["jumps"]  # as best() does: a lobe that jumps is never a choice
        ]
        for m in range(1, most + 1):
            within = [item for item in found if item[1] <= m]
            if not within:
                continue
            bounded = [item for item in within if item[4]]
            error, used, options, counts, holds = min(within, key=lambda item: item[:2])
            rows.append(
                {
                    "family": label + extra_cost(counts),
                    "method": method,
                    "paper": of_paper,
                    "multiplications": m,
                    "used_multiplications": used,
                    "error": error,
                    "options": options,
                    "counts": counts,
                    "holds_bound": holds,
                    # The same, among the formulas that hold the relative criterion's bound
                    # (all of them under the other criteria).
                    "bounded": min(bounded, key=lambda item: item[:2])[0] if bounded else None,
                }
            )
    return rows


def frontier(
    n: float,
    criterion: str = "relative",
    max_multiplications: int = FRONTIER_MULTIPLICATIONS,
    cache=None,
    jobs: int | None = 1,
) -> list:
    """For each method, the smallest error of its formulas that do not jump
    (:func:`specshade.analysis.largest_step`) within ``m`` multiplications,
    ``m = 1..max_multiplications``: the new families (``pow2-poly``, ``pow2-rational``,
    ``spherical-gaussian``), ``pow2-linear``, ``chebyshev`` and the paper's methods.

    Every candidate's multiplications are measured (:func:`specshade.operation_counts`), its
    error under ``criterion`` measured on its formula in float64. The families are fitted
    under ``criterion``; the other methods have one fit each (the relative one, where they
    fit), measured under ``criterion``.

    Parameters
    ----------
    n
        The exponent, in [1, 1024].
    criterion
        ``"relative"`` or ``"absolute"``.
    max_multiplications
        The largest budget of the rows.
    cache, jobs
        As for :func:`frontier_grid`.

    Returns
    -------
    list of dict
        ``family`` (with what it needs besides multiplications: divisions, transcendentals,
        lookups), ``method``, ``paper`` (one of the paper's methods), ``multiplications``
        (the budget), ``used_multiplications``, ``error``, ``options`` and ``counts``.

    Raises
    ------
    ValueError
        For an invalid criterion.

    Examples
    --------
    >>> rows = frontier(16.0, "relative", 2)
    >>> [row["family"] for row in rows if row["multiplications"] == 2][:1]
    ['pow2-poly']
    """
    criterion = check_criterion_option(criterion)
    grid = frontier_grid((n,), (criterion,), max_multiplications, cache, jobs)
    return grid[(criterion, n)]


def best_per_budget(rows: list, allow_extra: bool = False) -> dict:
    """The row of least error for each budget ``m`` of :func:`frontier`'s ``rows``: among
    the formulas with no division, transcendental or lookup, or (``allow_extra``) among all;
    rows that do not hold the relative criterion's bound are passed over, as
    :func:`specshade.best` passes them over.

    Examples
    --------
    >>> rows = [{"multiplications": 1, "error": 0.1, "counts": {}},
    ...         {"multiplications": 1, "error": 0.2, "counts": {}}]
    >>> best_per_budget(rows)[1]["error"]
    0.1
    """
    chosen: dict = {}
    for row in rows:
        counts = row["counts"]
        if not allow_extra and any(
            counts.get(key) for key in ("divisions", "transcendentals", "lookups")
        ):
            continue
        if not row.get("holds_bound", True):
            continue
        m = row["multiplications"]
        if m not in chosen or row["error"] < chosen[m]["error"]:
            chosen[m] = row
    return chosen


def pareto_front(points: list) -> list:
    """The points that no other beats on all three figures at once (:data:`FIGURES`):
    ``q`` beats ``p`` where it is at most as large on each and smaller on one. Ties (equal
    figures) are kept once, the first.

    Examples
    --------
    >>> points = [{"relative": 1, "absolute": 1, "display": 1},
    ...           {"relative": 2, "absolute": 2, "display": 2},
    ...           {"relative": 0, "absolute": 3, "display": 1}]
    >>> [p["relative"] for p in pareto_front(points)]
    [1, 0]
    """
    front: list = []
    for point in points:
        values = tuple(point[key] for key in FIGURES)
        beaten = False
        for other in points:
            others = tuple(other[key] for key in FIGURES)
            if other is not point and all(o <= v for o, v in zip(others, values)):
                if others != values or points.index(other) < points.index(point):
                    beaten = True
                    break
        if not beaten:
            front.append(point)
    return front


def pareto_fronts(
    exponents=FRONTIER_EXPONENTS,
    budgets=range(3, FRONTIER_MULTIPLICATIONS + 1),
    cache=None,
    jobs: int | None = 1,
) -> list:
    """For each exponent and budget, the Pareto front (:func:`pareto_front`) of every
    formula of :data:`FAMILY_GROUPS` within the budget, each family fitted under each
    criterion, with no division, transcendental or lookup, and that does not jump.

    The measurements are :func:`frontier_grid`'s (the same cache serves both).

    Returns
    -------
    list of dict
        ``n``, ``multiplications`` and ``front``: the formulas on it, each ``method``,
        ``options``, the three figures and ``used_multiplications``, most accurate
        (relative) first.
    """
    budgets = list(budgets)
    most = max(budgets)
    tasks = {n: _group_tasks(n, FRONTIER_CRITERIA, most) for n in exponents}
    flat = [task[2] for n in exponents for task in tasks[n]]
    measured = iter(measure_all(measure_candidate, flat, cache=cache, jobs=jobs))
    fronts = []
    for n in exponents:
        points = []
        for (_, _, (method, _, options)), result in [(t, next(measured)) for t in tasks[n]]:
            if result is None or result["jumps"]:
                continue
            counts = result["counts"]
            if any(counts.get(key) for key in ("divisions", "transcendentals", "lookups")):
                continue
            points.append(
                {
                    "method": method,
                    "options": options,
                    **{key: result[key] for key in FIGURES},
                    "used_multiplications": counts["multiplications"],
                }
            )
        for m in budgets:
            within = [p for p in points if p["used_multiplications"] <= m]
            front = sorted(pareto_front(within), key=lambda p: p["relative"])
            fronts.append({"n": n, "multiplications": m, "front": front})
    return fronts


def _float32_error(method, n, options, criterion) -> float:
    if criterion == "relative":
        low = EPICENTER ** (1.0 / n)
        t = (1.0 - (1.0 - low) * np.linspace(0.0, 1.0, 20001)).astype(np.float32)
        t = t[t.astype(np.float64) >= low]
    else:
        live = 1.0 - 1e-7 ** (1.0 / n)
        t = np.concatenate(
            [1.0 - live * np.linspace(0.0, 1.0, 20001) ** 2, np.linspace(0.0, 1.0, 5001)]
        ).astype(np.float32)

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
    these are bounds on what :func:`specshade.best` gives. As there, a column whose lobe
    jumps at its cut by more than half an 8-bit step
    (:func:`specshade.fitting.family_forms.cut_height`) is passed over; ``passed_over``
    counts the exponents where the most accurate column was.
    """
    budgets = {"relative": ((3, 1),), "absolute": ((3, 2), (4, 1))}
    result = {}
    for criterion, configs in budgets.items():
        worst64 = worst32 = (0.0, None)
        wins: dict = {}
        passed_over = 0
        for n in n_values:
            fits = sorted(
                (tabulated("pow2-poly", n, (d,), j, criterion) for d, j in configs),
                key=lambda f: f.error,
            )
            continuous = [f for f in fits if _cut_height(f) <= STEP_ALLOWANCE]
            passed_over += continuous[:1] != fits[:1]
            fit = (continuous or fits)[0]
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
            "passed_over": passed_over,
            "multiplications": sum(configs[0]),
        }
    return result


def _cut_height(fit) -> float:
    return cut_height(fit.family, fit.degrees, fit.squarings, fit.coefficients, fit.cut)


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


# What each criterion's errors are shown in, and the floor that exact forms are drawn at.
_UNITS = {
    "relative": (100.0, "max relative error (%)"),
    "absolute": (255.0, "max absolute error (1/255)"),
    "display": (1.0, "max display error (sRGB steps)"),
}
EXACT_FLOOR = 1e-10


def figure_family_frontier(grid: dict):
    """``(figure, axes)``: error against multiplications, one panel per criterion (rows) and
    exponent (columns) of ``grid`` (:func:`frontier_grid`'s result), log scale; the paper's
    methods dashed. Errors below :data:`EXACT_FLOOR` (exact forms up to rounding) are drawn
    at the floor.

    Examples
    --------
    >>> grid = frontier_grid((16,), ("relative",), 2)
    >>> figure, axes = figure_family_frontier(grid)
    >>> axes.shape
    (1, 1)
    """
    from matplotlib.figure import Figure

    criteria = list(dict.fromkeys(criterion for criterion, _ in grid))
    exponents = list(dict.fromkeys(n for _, n in grid))
    figure = Figure(figsize=(3.4 * len(exponents) + 2.6, 3.2 * len(criteria)))
    axes = figure.subplots(len(criteria), len(exponents), squeeze=False)
    from matplotlib import colormaps

    colors = colormaps["tab20"]
    for row, criterion in enumerate(criteria):
        unit, label = _UNITS[criterion]
        for column, n in enumerate(exponents):
            axis = axes[row, column]
            for index, (_, method, _, _, of_paper) in enumerate(FAMILY_GROUPS):
                points = [r for r in grid[(criterion, n)] if r["method"] == method]
                if not points:
                    continue
                axis.semilogy(
                    [r["multiplications"] for r in points],
                    [max(r["error"], EXACT_FLOOR) * unit for r in points],
                    linestyle="--" if of_paper else "-",
                    marker="o" if not of_paper else "x",
                    markersize=3,
                    color=colors(index % 20),
                    drawstyle="steps-post",
                    label=points[0]["family"] + (" [paper]" if of_paper else ""),
                )
            axis.set_title(f"{criterion}, n = {n:g}", fontsize=9)
            axis.set_xlabel("multiplications")
            if column == 0:
                axis.set_ylabel(label)
    handles, labels = axes[0, 0].get_legend_handles_labels()
    figure.legend(handles, labels, loc="center right", fontsize=7)
    figure.tight_layout(rect=(0.0, 0.0, 1.0 - 2.4 / figure.get_figwidth(), 1.0))
    return figure, axes
