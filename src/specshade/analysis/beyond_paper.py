"""The report's section beyond the paper: the fitted families, the frontier of every method,
the pictures at the lossless budget and the GL driver's ``pow`` against float32 formulas.

Every number is computed while the report is built. The fits of the frontier and of the
driver comparison run through joblib on every core and are kept in ``cache/`` beside the
report (:mod:`specshade.analysis.measure_cache`), so that a second build reads them back.
"""

from __future__ import annotations

import itertools

from ..defaults import EPICENTER
from ..fitting.family_tables import tabulated
from .driver_pow import DRIVER_BUDGETS, driver_comparison
from .frontier import (
    FRONTIER_CRITERIA,
    FRONTIER_EXPONENTS,
    FRONTIER_MULTIPLICATIONS,
    best_per_budget,
    figure_family_frontier,
    figure_pareto,
    figure_shipped_errors,
    frontier_grid,
    pareto_fronts,
)
from .lossless import (
    LOSSLESS_SCENES,
    SWEEP_BUDGETS,
    SWEEP_CRITERIA,
    figure_lossless,
    lossless_budgets,
    lossless_comparison,
    worst_case_sweep,
)
from .report_parts import Section, _e, _table

__all__ = ["BEYOND_PAPER_STEPS", "build_beyond_paper"]

BEYOND_PAPER_STEPS = 4
CACHE_FOLDER = "cache"


def _relative(e: float) -> str:
    return f"{100 * e:.3g} %"


def _absolute(e: float) -> str:
    return f"{255 * e:.3g}/255"


_SHORT = {"degree": "d", "squarings": "j", "numerator_degree": "p", "denominator_degree": "q"}


def _formula(row: dict) -> str:
    """A formula in a few words: the method and its options, the defaults left out."""
    options = ", ".join(
        f"{_SHORT.get(key, key)} = {value}"
        for key, value in row["options"].items()
        if key != "criterion" and not (key == "epicenter" and value == EPICENTER)
    )
    return f"{row['method']}" + (f" ({options})" if options else "")


def _display(e: float) -> str:
    return f"{e:.3g} steps"


_SHOWN = {"relative": _relative, "absolute": _absolute, "display": _display}


def frontier_part(context, jobs=None) -> str:
    """The frontier figure (three criteria, four exponents), the best formula per budget
    and the Pareto fronts of the three figures."""
    from .figures import save_figure

    cache = context.out_dir / CACHE_FOLDER / "frontier.json"
    grid = frontier_grid(cache=cache, jobs=jobs)
    fronts = pareto_fronts(cache=cache, jobs=jobs)
    figure, _ = figure_family_frontier(grid)
    save_figure(figure, context.out_dir / "beyond_frontier.png")
    figure, _ = figure_pareto(fronts)
    save_figure(figure, context.out_dir / "beyond_pareto.png")
    context.write_json(
        "frontier.json",
        {
            "panels": [{"criterion": c, "n": n, "rows": rows} for (c, n), rows in grid.items()],
            "pareto": fronts,
        },
    )
    table_rows = []
    for n in FRONTIER_EXPONENTS:
        plain = {c: best_per_budget(grid[(c, n)]) for c in FRONTIER_CRITERIA}
        for m in range(1, FRONTIER_MULTIPLICATIONS + 1):
            cells = [str(n), str(m)]
            for criterion in FRONTIER_CRITERIA:
                chosen = plain[criterion].get(m)
                cells += (
                    [_e(_formula(chosen)), _SHOWN[criterion](chosen["error"])]
                    if chosen
                    else ["", ""]
                )
            table_rows.append(cells)
    context.advance("beyond the paper: frontier")
    header = ["n", "M"]
    for criterion in FRONTIER_CRITERIA:
        header += [f"{criterion}: best, no division", "error"]
    return (
        "<h3>Error against multiplications, every method</h3>"
        "<p>For each method, the smallest error of its formulas within M multiplications "
        "(measured by the operation counter) whose lobe does not jump, fitted and measured "
        "here in float64: the new families under each criterion; <code>pow2-schlick</code>, "
        "<code>pow2-linear</code> and the paper's other methods have one fit, measured under "
        "each. The relative criterion holds |f - t<sup>n</sup>| &le; 1/255 on all of [0, 1] "
        "(the families are fitted under that bound; the best formula per budget below is "
        "chosen among those that hold it, as <code>best</code> chooses); the display "
        "criterion is the largest difference on screen, in 8-bit sRGB steps, with the "
        "highlight alone on black. Dashed: the paper's methods. Divisions, transcendentals "
        "and table lookups are named in the legend; errors below 1e-10 (exact forms up to "
        "rounding) are drawn at that floor.</p>"
        '<figure><img src="beyond_frontier.png" alt="error against multiplications">'
        "<figcaption>Relative error on the epicenter (top), absolute error on [0, 1] "
        "(middle) and display error (bottom) against multiplications, at n = "
        + ", ".join(str(n) for n in FRONTIER_EXPONENTS)
        + ".</figcaption></figure>"
        + _table(header, table_rows, "numbers")
        + _pareto_text(fronts)
        + '<p>Data: <a href="frontier.json">frontier.json</a> (<code>panels</code>: the '
        "frontier; <code>pareto</code>: the fronts).</p>"
    )


def _pareto_text(fronts: list) -> str:
    sizes = [len(front["front"]) for front in fronts]
    return (
        "<h3>The trade-off between the three figures</h3>"
        "<p>No formula is best on all three figures at once: the most accurate peak "
        "(relative) is not the smallest linear error (absolute), which is not the smallest "
        "error on screen (display). For each n and budget of 3 to "
        f"{FRONTIER_MULTIPLICATIONS} multiplications (no division), the Pareto front holds "
        "the formulas that no other beats on all three at once, "
        f"{min(sizes)} to {max(sizes)} formulas each. <code>best</code>'s criteria take "
        "three points of it: <code>relative</code> the front's smallest relative error "
        "within the bound, <code>absolute</code> its smallest absolute error, "
        "<code>display</code> its smallest display error.</p>"
        '<figure><img src="beyond_pareto.png" alt="Pareto fronts"><figcaption>Relative '
        "error on the epicenter against display error, the Pareto front of each budget; "
        "the dotted line is half an sRGB step.</figcaption></figure>"
    )


def lossless_part(context) -> str:
    """The teapot and the spheres at five multiplications, as drawn and with the highlight
    alone on black, with the pixels off."""
    from .figures import save_figure

    rows, data, figures, worst = [], [], [], []
    for (scene, size), worst_case in itertools.product(LOSSLESS_SCENES, (False, True)):
        result = lossless_comparison(scene, size, worst_case=worst_case)
        suffix = "_black" if worst_case else ""
        where = ", highlight alone on black" if worst_case else ""
        figure, _ = figure_lossless(result, f"{scene}{where}, {size[0]}x{size[1]}")
        name = f"lossless_{scene}{suffix}.png"
        save_figure(figure, context.out_dir / name)
        figures.append(
            f'<figure><img src="{name}" alt="{_e(scene)}{where} at five multiplications"></figure>'
        )
        lobes = "; ".join(
            f"n = {n:g}: {_formula(lobe)}"
            for n, lobe in dict(zip(result["exponents"], result["lobes"], strict=True)).items()
        )
        rows.append(
            _lossless_row(f"{scene}{where}, best formula per exponent", size, result, lobes)
        )
        data.append(
            {**_lossless_data(scene, "best per exponent", result), "worst_case": worst_case}
        )
        if worst_case:
            worst.append(result)
    fixed = lossless_comparison("spheres", (640, 160), "pow2-poly", criterion="absolute")
    rows.append(
        _lossless_row("spheres, one column for all", (640, 160), fixed, "pow2-poly (d = 3, j = 2)")
    )
    data.append(
        {**_lossless_data("spheres", "pow2-poly degree 3, j = 2", fixed), "worst_case": False}
    )
    sweep = worst_case_sweep(cache=context.out_dir / CACHE_FOLDER / "sweep.json")
    context.write_json("lossless.json", {"pictures": data, "worst_case_sweep": sweep})
    context.advance("beyond the paper: lossless pictures")
    return (
        "<h3>Pictures at five multiplications</h3>"
        "<p>At most five multiplications, no division, absolute criterion: each material "
        'takes the formula <code>best(n, max_multiplications=5, criterion="absolute")</code> '
        "picks for its own exponent (the renderer's lobe choice, "
        "<code>specshade.selection.best.best_choice</code>), against the exact lobe; Phong "
        "shading, default camera and lights, 8-bit sRGB values. The worst case draws the "
        "highlight alone (black materials, <i>k<sub>s</sub></i> = 1, no ambient), where "
        "the sRGB encoding, steep near black, shows what a diffuse colour hides. "
        + _worst_case_verdict(worst)
        + "</p>"
        + _table(
            ["picture", "size", "formulas", "pixels off by > 1/255", "largest step", "per mesh"],
            rows,
        )
        + _spheres_note(fixed)
        + "".join(figures)
        + _sweep_text(sweep)
        + '<p>Data: <a href="lossless.json">lossless.json</a> (<code>pictures</code>, and '
        "<code>worst_case_sweep</code>).</p>"
    )


def _sweep_text(sweep: list) -> str:
    """The worst case at every budget and criterion, and which budget each makes lossless."""
    scenes = list(dict.fromkeys(row["scene"] for row in sweep))
    header = ["criterion", "picture"] + [f"{m} mult." for m in SWEEP_BUDGETS]
    rows = []
    for criterion in SWEEP_CRITERIA:
        for scene in scenes:
            cells = {
                row["multiplications"]: f"{row['pixels_off']} ({row['largest_step']})"
                + ("" if row.get("holds_bound", True) else " *")
                for row in sweep
                if row["scene"] == scene and row["criterion"] == criterion
            }
            rows.append([criterion, scene] + [cells.get(m, "") for m in SWEEP_BUDGETS])
    found = lossless_budgets(sweep)
    verdicts = "; ".join(
        f"<code>{criterion}</code>: "
        + (f"from {m} multiplications" if m is not None else "at no budget up to 8")
        for criterion, m in found.items()
    )
    return (
        "<h3>The worst case at every budget</h3>"
        "<p>The same pictures with the highlight alone on black, for each criterion of "
        "<code>best</code> and each budget of "
        f"{SWEEP_BUDGETS[0]} to {SWEEP_BUDGETS[-1]} multiplications (no division), each "
        "exponent with its own best formula. Each cell: the pixels off by more than one "
        "8-bit sRGB step from the exact picture, and (in brackets) the largest step. "
        f"Lossless on these pictures (no pixel off by more than one step): {verdicts}.</p>"
        + _table(header, rows, "numbers")
        + _beyond_bound_note(sweep)
    )


def _beyond_bound_note(sweep: list) -> str:
    """Which cells of the sweep drew a formula beyond ``best``'s bound, in words."""
    beyond = [
        (row["criterion"], row["multiplications"], lobe["n"])
        for row in sweep
        for lobe in row.get("lobes", [])
        if not lobe.get("holds_bound", True)
    ]
    if not beyond:
        return ""
    where = "; ".join(
        f"<code>{criterion}</code> at {m} multiplications: n = "
        + ", ".join(
            f"{n:g}" for n in sorted({n for c, b, n in beyond if (c, b) == (criterion, m)})
        )
        for criterion, m in dict.fromkeys((c, b) for c, b, _ in beyond)
    )
    return (
        "<p>* No formula of the budget holds <code>best</code>'s bound on the absolute "
        "error (1/255 on [0, 1]) for some exponents of the picture, and <code>best</code> "
        "refuses them; the cell draws the budget's best formula with the bound lifted "
        f"(<code>max_absolute_error=None</code>): {where}.</p>"
    )


def _worst_case_verdict(results: list) -> str:
    """Whether the worst-case pictures show five multiplications lossless, in words."""
    off = [r["pixels_off"] for r in results]
    if not any(off):
        return "There no pixel is off by more than one step: lossless on these pictures."
    largest = max(r["largest_step"] for r in results)
    return (
        f"There {sum(off)} pixels are off by more than one step, by up to {largest}: five "
        "multiplications are within half a step of the lobe in linear values, but not "
        "lossless on screen."
    )


def _lossless_row(label, size, result, lobes) -> list:
    shares = result.get("mesh_shares")
    per_mesh = (
        ", ".join(f"n = {n:g}: {100 * s:.3g} %" for n, s in zip(result["exponents"], shares))
        if shares
        else ""
    )
    return [
        _e(label),
        f"{size[0]}&times;{size[1]}",
        _e(lobes),
        f"{100 * result['share']:.3g} %",
        str(result["largest_step"]),
        _e(per_mesh),
    ]


def _lossless_data(scene, lobe, result) -> dict:
    keys = ("share", "pixels_off", "largest_step", "max_difference", "lobes", "exponents")
    extra = ("mesh_shares", "mesh_pixels", "mesh_counts", "column_counts")
    return {"scene": scene, "lobe": lobe, **{k: result[k] for k in keys + extra if k in result}}


def _spheres_note(fixed: dict) -> str:
    counts = ", ".join(str(count) for count in fixed["mesh_counts"])
    columns = ", ".join(str(count) for count in fixed["column_counts"])
    return (
        "<p>With one column for every sphere, the differing pixels lie on the spheres "
        f"whose lobe is poor at their exponent: {counts} pixels per sphere (n = "
        + ", ".join(f"{n:g}" for n in fixed["exponents"])
        + "), each sphere's pixels found by drawing it alone with the same camera. Counted "
        f"by five equal columns of the image instead, they are {columns}: the perspective "
        "view widens the outer spheres, so the first one (n = 1) reaches past the first "
        "fifth of the image, and its pixels were counted for its neighbour (n = 4), whose "
        "lobe is exact.</p>"
    )


def driver_part(context, jobs=None) -> str:
    """The GL driver's ``pow`` beside the best float32 formula per budget."""
    cache = context.out_dir / CACHE_FOLDER / "driver_pow.json"
    result = driver_comparison(cache=cache, jobs=jobs)
    context.write_json("driver_pow.json", result)
    context.advance("beyond the paper: the driver's pow")
    if result["renderer"] is None:
        measured = f"<p>No OpenGL context could be made here ({_e(result['reason'])}), so "
        measured += "the driver's <code>pow</code> was not measured; the formulas were.</p>"
    else:
        measured = f"<p>Driver measured: <code>{_e(result['renderer'])}</code>.</p>"
    rows = []
    for row in result["rows"]:
        cells = [str(row["n"]), _number(row["driver"]), _number(row["numpy_pow"])]
        for formula in row["formulas"]:
            text = f"{_number(formula['float32_error'])} ({_formula(formula)})"
            cells.append(f"<b>{_e(text)}</b>" if formula["closer"] else _e(text))
        rows.append(cells)
    header = ["n", "driver's pow", "numpy float32 pow"]
    measured += _driver_answer(result)
    header += [f"M = {m}" for m in DRIVER_BUDGETS]
    return (
        "<h3>From which budget is float32 closer to t^n than the driver's pow?</h3>"
        "<p>The largest |f - t^n| against float64 t^n on 65,536 evenly spaced float32 "
        "cosines in [0, 1] and the 4,096 float32 values just below 1: the driver's "
        "<code>pow(t, n)</code> in a GLSL 3.30 fragment shader, and the formula "
        '<code>best(n, max_multiplications=M, criterion="absolute")</code> picks, evaluated '
        "in float32. Bold: closer to t^n than the driver's <code>pow</code>.</p>"
        + measured
        + _table(header, rows, "numbers")
        + '<p>Data: <a href="driver_pow.json">driver_pow.json</a>.</p>'
    )


def _driver_answer(result: dict) -> str:
    """The question answered per exponent, from the measured rows."""
    if result["renderer"] is None:
        return ""
    parts = []
    for row in result["rows"]:
        closer = [f["budget"] for f in row["formulas"] if f["closer"]]
        budgets = [f["budget"] for f in row["formulas"]]
        parts.append(
            f"at n = {row['n']:g} from M = {min(closer)}"
            if closer
            else f"at n = {row['n']:g} not within M = {max(budgets)}"
        )
    return "<p>Answer, as measured here: " + "; ".join(parts) + ".</p>"


def _number(value) -> str:
    return "not measured" if value is None else f"{value:.2g}"


def shipped_fits_part(context) -> str:
    """The shipped fits against both targets, and the best shipped formula per budget at a
    few exponents (read from the shipped tables: no fit is made here)."""
    from .figures import save_figure

    figure, _ = figure_shipped_errors()
    save_figure(figure, context.out_dir / "beyond_paper.png")
    budgets = (("relative", 4, ((3, 1), (4, 0))), ("absolute", 5, ((3, 2), (4, 1), (4, 0))))
    rows, data = [], []
    for n in FRONTIER_EXPONENTS:
        for criterion, multiplications, configs in budgets:
            shipped = [tabulated("pow2-poly", n, (d,), j, criterion) for d, j in configs]
            fit = min((item for item in shipped if item is not None), key=lambda item: item.error)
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
    context.advance("beyond the paper: shipped fits")
    return (
        "<h3>The shipped fits</h3><p>Division-free lobes b(1 - t)^(2^j), b a minimax-fitted "
        "polynomial "
        "(<code>pow2-poly</code>), and the spherical Gaussian exp2(&lambda;(t - 1)) "
        "(one multiplication and one exp2), from the shipped tables. The targets were "
        "0.0005 % relative on the epicenter at four multiplications and 0.5/255 absolute "
        "on [0, 1] at five. Held continuous and within 1/255 on all of [0, 1], the best "
        "four-multiplication fit errs "
        + _worst_relative(data)
        + " on the epicenter at these exponents, far from the first (the unbounded "
        "quartic that met it jumped by 48/255); the second is met. "
        "<code>specshade best</code> chooses among every family for any budget.</p>"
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


def _worst_relative(data: list) -> str:
    """The range of the relative rows' errors of :func:`shipped_fits_part`, in words."""
    errors = [row["error"] for row in data if row["criterion"] == "relative"]
    return f"{100 * min(errors):.3g} % to {100 * max(errors):.3g} %"


def build_beyond_paper(context, jobs=None) -> Section:
    """The section: the shipped fits, the frontier, the lossless pictures, the driver's pow."""
    body = (
        shipped_fits_part(context)
        + frontier_part(context, jobs)
        + lossless_part(context)
        + driver_part(context, jobs)
    )
    return Section("beyond-paper", "Beyond the paper: fitted families", body)
