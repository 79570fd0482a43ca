"""The HTML report: the paper's claims beside our measurements, every figure, every method.

:func:`write_report` writes ``index.html`` into a directory, with the PNG figures and the
JSON data it shows (``claims.json``, ``methods.json``, ``lut_size.json``) beside it. The page
is a list of sections; each comes from a :class:`SectionBuilder`, and
:func:`make_report_sections` runs the builders in order, so a new section (a renderer
comparison, a benchmark) is one more builder passed as ``extra_sections``.

Examples
--------
>>> def build_benchmarks(context):
...     context.advance("benchmarks")  # one step, as declared below
...     return Section("benchmarks", "Benchmarks", "<p>...</p>")
>>> extra = [SectionBuilder("benchmarks", 1, build_benchmarks)]
>>> write_report("specshade-report", extra_sections=extra)  # doctest: +SKIP
PosixPath('specshade-report/index.html')
"""

from __future__ import annotations

import math
from collections.abc import Iterable
from pathlib import Path

from .._files import write_text
from .._version import __version__
from ..lobes import get_method, method_names
from ..lobes.lut import N_HIGH
from .beyond_paper import BEYOND_PAPER_STEPS
from .beyond_paper import build_beyond_paper as build
from .claims import evaluate_claims
from .explorer import explorer_section
from .figures import FIGURES, save_figure
from .lutsize import PAPER_BOUND_BYTES, lut_size_analysis
from .metrics import measure
from .report_parts import (  # noqa: F401 - Progress and the HTML helpers: this module's too
    Progress,
    ReportContext,
    Section,
    SectionBuilder,
    _e,
    _number,
    _percent,
    _table,
)

__all__ = [
    "REPORT_N",
    "ReportContext",
    "Section",
    "SectionBuilder",
    "STANDARD_SECTIONS",
    "make_report_sections",
    "render_html",
    "write_report",
]

REPORT_N = (1, 2, 4, 8, 16, 32, 64, 128, 256)
# ---------------------------------------------------------------- sections


def build_intro(context: ReportContext) -> Section:
    """What specshade is, what the paper claims, and what is reconstructed."""
    context.advance("introduction")
    body = f"""
<p>specshade {_e(__version__)} is a Python library of approximations of the specular lobe of the
Blinn and Phong models, <code>cos<sup>n</sup>&theta; = t<sup>n</sup></code> with
<code>t = N&middot;H</code>, each measured against the exact lobe, with a minimax fitter for their
parameters. This report sets each claim of a short Ukrainian paper (&ldquo;A new formula for
computing the surface reflectance distribution function&rdquo;) beside the value specshade
measures now, redraws the paper's figures, and compares every method.</p>
<p><strong>A reconstruction.</strong> The paper's typeset formulas were lost in its text
extraction. Its formula (3) is taken here to be <code>t / (a - a t + t)</code> with
<code>a = a*(n)</code> the minimax fit (method <code>scaled-schlick</code>), and its formula (4)
to be <code>(t / (k - k t + t))<sup>2<sup>j</sup></sup></code>, <code>a = 2<sup>j</sup></code> by
<code>j</code> squarings and <code>k</code> fitted (method <code>pow2-schlick</code>). Both fit
what the text says around them but are reconstructions, not transcriptions; the paper's rule
for choosing <code>a</code> and its 3.2 % figure cannot be recovered, and specshade's policy
for <code>j</code> (the smallest <code>j &le; 5</code> whose fitted error is at most 1/255) is
its own.</p>
<p>Every error below is, as in the paper, the maximum relative error
<code>|f(t)/t<sup>n</sup> - 1|</code> on the highlight's epicenter
<code>0.6 &le; t<sup>n</sup> &le; 1</code>.</p>
"""
    return Section("intro", "specshade: the paper's claims, measured", body)


def build_figures(context: ReportContext) -> Section:
    """Render every figure into the output directory and show them."""
    items = []
    for spec in FIGURES:
        figure, _ = spec.build()
        save_figure(figure, context.out_dir / spec.filename)
        items.append(
            f'<figure><img src="{_e(spec.filename)}" alt="{_e(spec.caption)}">'
            f"<figcaption>{_e(spec.caption)}</figcaption></figure>"
        )
        context.advance(f"figure {spec.filename}")
    return Section("figures", "Figures", "\n".join(items))


def build_claims(context: ReportContext) -> Section:
    """The claims table; the full measured values go to ``claims.json``."""
    claims = evaluate_claims()
    context.results["claims"] = claims
    context.write_json("claims.json", claims)
    rows = []
    for claim in claims:
        paper_value = claim["paper_value"]
        if isinstance(paper_value, float):
            paper_value = _percent(paper_value)
        verdict = claim["verdict"]
        rows.append(
            [
                _e(claim["id"]),
                _e(claim["claim"]),
                _e(paper_value),
                _e(claim.get("measured_summary", "")),
                f'<span class="verdict {_e(verdict.replace(" ", "-"))}">{_e(verdict)}</span>',
                _e(claim["detail"]),
            ]
        )
    verdicts = [c["verdict"] for c in claims]
    counts = {v: verdicts.count(v) for v in sorted(set(verdicts))}
    summary = ", ".join(f"{count} {verdict}" for verdict, count in counts.items())
    body = (
        f"<p>{_e(summary)}. Every value in the &ldquo;our value&rdquo; column is computed now "
        'by the library; the full measurements are in <a href="claims.json">claims.json</a>.</p>'
        + _table(
            ["id", "claim", "paper's value", "our value", "verdict", "detail"],
            rows,
            "claims",
        )
    )
    context.advance("claims")
    return Section("claims", "The paper's claims", body)


def _measure_all(context: ReportContext) -> list[dict]:
    records = []
    for name in method_names():
        low, high = get_method(name).n_range
        for n in REPORT_N:
            if low <= n <= high:
                records.append(measure(name, n))
        context.advance(f"method {name}")
    return records


def _params_text(params: dict) -> str:
    shown = []
    for key, value in params.items():
        if isinstance(value, (list, tuple)):
            continue  # coefficient lists and intervals: in methods.json
        shown.append(f"{key} = {_number(value, 5) if isinstance(value, float) else value}")
    return ", ".join(shown)


def build_methods(context: ReportContext) -> Section:
    """Every method at every n of :data:`REPORT_N`: error and operation counts."""
    records = _measure_all(context)
    context.results["methods"] = records
    context.write_json("methods.json", records)
    by_key = {(r["method"], int(r["n"])): r for r in records}
    names = method_names()
    description_rows = [
        [
            f"<code>{_e(name)}</code>",
            f"<code>{_e(get_method(name).formula)}</code>",
            _e(get_method(name).reference),
            "yes" if get_method(name).monotonic else "no",
        ]
        for name in names
    ]
    error_rows = [
        [f"<code>{_e(name)}</code>"]
        + [
            _percent(by_key[(name, n)]["max_rel_error"]) if (name, n) in by_key else "&ndash;"
            for n in REPORT_N
        ]
        for name in names
    ]
    detail_rows = [
        [
            f"<code>{_e(r['method'])}</code>",
            _number(int(r["n"])),
            _e(_params_text(r["params"])),
            _number(r["max_rel_error"]),
            _number(r["max_abs_error"]),
            "yes" if r["monotonic"] else "no",
            _number(r["multiplications"]),
            _number(r["divisions"]),
            _number(r["additions"]),
            _number(r["transcendentals"]),
            _number(r["comparisons"]),
            _number(r["lookups"]),
        ]
        for r in records
    ]
    body = (
        "<h3>The methods</h3>"
        + _table(["method", "formula", "source", "promised monotone"], description_rows)
        + "<h3>Maximum relative error on the epicenter</h3>"
        + f"<p>Default options; <code>lut</code> covers n &le; {N_HIGH:g} only.</p>"
        + _table(["method"] + [f"n = {n}" for n in REPORT_N], error_rows, "numbers")
        + "<h3>Every measurement</h3>"
        "<p>Per-pixel operation counts are traced from the very formula that is evaluated; "
        "per-exponent constants are not counted. &ldquo;monotone&rdquo; is measured on all of "
        '[0, 1]. All of it is in <a href="methods.json">methods.json</a>.</p>'
        + "<details><summary>table of every method and n</summary>"
        + _table(
            [
                "method",
                "n",
                "parameters",
                "max rel. error",
                "max abs. error",
                "monotone",
                "mult.",
                "div.",
                "add.",
                "transc.",
                "comp.",
                "reads",
            ],
            detail_rows,
            "numbers",
        )
        + "</details>"
    )
    return Section("methods", "Every method, every exponent", body)


def build_lut_size(context: ReportContext) -> Section:
    """How large a 2-D table must be (the paper's 8 MB), for each interpolation and target."""
    analysis = lut_size_analysis()
    context.results["lut_size"] = analysis
    context.write_json("lut_size.json", analysis)
    rows = []
    for r in analysis["requirements"]:
        target = r["target_error"]
        target = "1/255" if math.isclose(target, 1 / 255) else _percent(target)
        rows.append(
            [
                _e(r["interpolation"]),
                _e(target),
                _number(r["samples"]),
                f"{r['mebibytes']:.2f} MiB",
                "yes" if r["bytes"] > PAPER_BOUND_BYTES else "no",
                _number(r["max_relative_error"], 4),
                _number(r["measured_by_fit"], 4),
            ]
        )
    bound = analysis["at_paper_bound"]
    body = (
        "<p>A float32 table of 256 rows (n = 1, &hellip;, 256) by S uniformly spaced cosines "
        "takes S &times; 256 &times; 4 bytes. For each way of reading it and each target error, "
        "the smallest S whose maximum relative error on the epicenter meets the target in the "
        "worst row (n = 256, the steepest) is found by bisection; the error is computed exactly "
        "for the nearest sample and on a dense grid for linear interpolation, then measured "
        'again by <code>specshade.fit("lut", 256, samples=S, ...)</code>.</p>'
        + _table(
            [
                "interpolation",
                "target error",
                "samples S",
                "size",
                "more than 8 MiB",
                "error at n = 256",
                "same, by specshade.fit",
            ],
            rows,
            "numbers",
        )
        + f"<p>A table of exactly 8 MiB ({bound['samples']} samples per row) reaches "
        f"{_percent(bound['max_relative_error']['nearest'])} with the nearest sample and "
        f"{_percent(bound['max_relative_error']['linear'])} with linear interpolation. "
        'Data: <a href="lut_size.json">lut_size.json</a>.</p>'
    )
    context.advance("lookup-table size")
    return Section("lut-size", "Lookup-table size (the paper's 8 MB)", body)


def build_data_files(context: ReportContext) -> Section:
    """Links to every data file written beside the page."""
    items = "".join(f'<li><a href="{_e(name)}">{_e(name)}</a></li>' for name in context.data_files)
    context.advance("data files")
    return Section("data", "Data files", f"<ul>{items}</ul>")


def build_explorer(context: ReportContext) -> Section:
    """``explorer.html`` beside the page: the lobe live in WebGL 2 (:mod:`.explorer`)."""
    return explorer_section(context)


def build_beyond_paper(context: ReportContext) -> Section:
    """The fitted families, the frontier, the lossless pictures and the driver's ``pow``
    (:mod:`.beyond_paper`)."""
    return build(context)


STANDARD_SECTIONS: tuple[SectionBuilder, ...] = (
    SectionBuilder("introduction", 1, build_intro),
    SectionBuilder("claims", 1, build_claims),
    SectionBuilder("figures", len(FIGURES), build_figures),
    SectionBuilder("methods", len(method_names()), build_methods),
    SectionBuilder("lookup-table size", 1, build_lut_size),
    SectionBuilder("beyond the paper", BEYOND_PAPER_STEPS, build_beyond_paper),
    SectionBuilder("explorer", 1, build_explorer),
)
DATA_SECTION = SectionBuilder("data files", 1, build_data_files)


def make_report_sections(
    context: ReportContext, extra_sections: Iterable[SectionBuilder] = ()
) -> list[Section]:
    """Run the standard builders, then ``extra_sections``, then the data-file list."""
    builders = list(STANDARD_SECTIONS) + list(extra_sections) + [DATA_SECTION]
    context.total_steps = context.done_steps + sum(b.steps for b in builders) + 1  # + the page
    return [builder.build(context) for builder in builders]


_STYLE = """
body { font-family: system-ui, sans-serif; max-width: 1200px; margin: 2em auto; padding: 0 1em;
       line-height: 1.45; color: #222; }
table { border-collapse: collapse; margin: 1em 0; font-size: 0.9em; }
th, td { border: 1px solid #ccc; padding: 0.3em 0.5em; vertical-align: top; text-align: left; }
th { background: #f0f0f0; }
table.numbers td { text-align: right; }
table.numbers td:first-child { text-align: left; }
.verdict { font-weight: bold; white-space: nowrap; }
.verdict.reproduced { color: #1a7f37; }
.verdict.differs { color: #b35900; }
.verdict.cannot-be-checked { color: #666; }
figure { margin: 1.5em 0; }
figure img { max-width: 100%; border: 1px solid #eee; }
figcaption { font-size: 0.9em; color: #555; }
nav ul { columns: 2; }
"""


def render_html(sections: list[Section]) -> str:
    """The whole page: a table of contents, then every section."""
    contents = "".join(
        f'<li><a href="#{_e(s.anchor)}">{_e(s.title)}</a></li>' for s in sections[1:]
    )
    parts = []
    for i, section in enumerate(sections):
        level = "h1" if i == 0 else "h2"
        parts.append(
            f'<section id="{_e(section.anchor)}"><{level}>{_e(section.title)}</{level}>'
            f"{section.body}</section>"
        )
        if i == 0:
            parts.append(f"<nav><ul>{contents}</ul></nav>")
    return (
        '<!DOCTYPE html>\n<html lang="en">\n<head>\n<meta charset="utf-8">\n'
        f"<title>specshade report</title>\n<style>{_STYLE}</style>\n</head>\n<body>\n"
        + "\n".join(parts)
        + "\n</body>\n</html>\n"
    )


def _prepare_directory(out_dir) -> Path:
    out_dir = Path(out_dir)
    if out_dir.exists() and not out_dir.is_dir():
        raise NotADirectoryError(
            f"cannot write the report into {str(out_dir)!r}: it exists and is not a directory; "
            "give the path of a directory (it is created if missing)"
        )
    try:
        out_dir.mkdir(parents=True, exist_ok=True)
    except (FileExistsError, NotADirectoryError) as error:
        raise NotADirectoryError(
            f"cannot create the report directory {str(out_dir)!r}: a part of the path is a "
            f"file ({error})"
        ) from None
    return out_dir


def write_report(
    out_dir, progress: Progress | None = None, extra_sections: Iterable[SectionBuilder] = ()
) -> Path:
    """Write the report into ``out_dir`` (created if missing) and return the path of index.html.

    Parameters
    ----------
    out_dir
        Directory for ``index.html``, the PNG figures and the JSON data files.
    progress
        ``progress(step_name, done, total)``, called after each step.
    extra_sections
        More :class:`SectionBuilder` objects, placed after the standard sections.

    Raises
    ------
    NotADirectoryError
        (an ``OSError``) when ``out_dir`` or one of its parents is a file.
    """
    out_dir = _prepare_directory(out_dir)
    context = ReportContext(out_dir=out_dir, progress=progress)
    sections = make_report_sections(context, extra_sections)
    path = write_text(out_dir / "index.html", render_html(sections))
    context.advance("index.html")
    return path
