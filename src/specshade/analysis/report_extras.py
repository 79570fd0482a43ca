"""Report sections beyond the paper: methods compared as pictures, and a quick benchmark.

:func:`default_extra_sections` is what ``specshade report`` (and so ``make report``) adds to
the standard sections of :mod:`specshade.analysis.report`.
"""

from __future__ import annotations

import html
from pathlib import Path

from ..bench import run_benchmark
from ..lobes import method_names
from ..render import compare
from .report_parts import ReportContext, Section, SectionBuilder

# Built-in scenes only: the report needs no file from outside the package.
COMPARISON_SCENES = ("teapot", "spheres")
COMPARISON_SIZE = (480, 360)
# A row of five spheres wants a wide frame.
SCENE_SIZES = {"spheres": (800, 200)}
COMPARISON_N = 64.0


def _e(value) -> str:
    return html.escape(str(value), quote=True)


def _speedup(record: dict) -> str:
    value = record.get("speedup_vs_exact")
    return "&ndash;" if value is None else f"{value:.2f}&times;"


def _versus_gl(record: dict) -> str:
    value = record.get("software_vs_gl")
    return "&ndash;" if value is None else f"{value:.2f}"


def _comparison_rows(report: dict) -> str:
    rows = []
    for name, metrics in report["methods"].items():
        psnr = metrics.get("psnr")
        rows.append(
            "<tr>"
            f"<td>{_e(name)}</td><td>{metrics['max_abs_error']:.4g}</td>"
            f"<td>{metrics['mean_abs_error']:.3g}</td>"
            f"<td>{'&infin;' if psnr is None else f'{psnr:.1f}'}</td>"
            f"<td>{metrics['ssim']:.4f}</td>"
            f"<td>{100 * metrics['share_off_by_more_than_1_255']:.2f} %</td>"
            "</tr>"
        )
    head = "".join(
        f"<th>{h}</th>"
        for h in ("method", "max abs", "mean abs", "PSNR (dB)", "SSIM", "pixels off by > 1/255")
    )
    return (
        f'<table class="numbers"><thead><tr>{head}</tr></thead><tbody>'
        + "".join(rows)
        + "</tbody></table>"
    )


def renderer_section(scenes=COMPARISON_SCENES, size=COMPARISON_SIZE, n=COMPARISON_N):
    """Each method's image beside its difference from ``exact``, per scene (Phong shading)."""

    def build(context: ReportContext) -> Section:
        parts = [
            "<p>Phong shading (normals interpolated per pixel and renormalized), Blinn lobe, "
            f"{size[0]}&times;{size[1]} pixels (the spheres row wider), specular exponent "
            f"n = {n:g} for materials "
            "without their own (the <code>spheres</code> row carries n = 1, 4, 16, 64, 256). "
            "Metrics are on sRGB-encoded values against <code>exact</code>.</p>"
        ]
        for scene in scenes:
            folder = Path("renders") / scene
            scene_size = SCENE_SIZES.get(scene, size) if size == COMPARISON_SIZE else size
            try:
                report = compare(
                    scene, method_names(), n, context.out_dir / folder, size=scene_size
                )
            except (ValueError, OSError) as error:
                parts.append(f"<h3>{_e(scene)}</h3><p>Not rendered here: {_e(error)}</p>")
                context.advance(f"render {scene} (skipped)")
                continue
            context.results[f"compare_{scene}"] = report
            sheet = (folder / "contact_sheet.png").as_posix()
            metrics = (folder / "metrics.json").as_posix()
            if metrics not in context.data_files:
                context.data_files.append(metrics)
            parts.append(
                f"<h3>{_e(scene)}</h3>{_comparison_rows(report)}"
                f'<figure><img src="{_e(sheet)}" alt="{_e(scene)} contact sheet">'
                f"<figcaption>{_e(scene)}: each method (left) and its absolute difference from "
                "exact (right, own colour scale).</figcaption></figure>"
            )
            context.advance(f"render {scene}")
        return Section("renders", "Methods as pictures", "\n".join(parts))

    return SectionBuilder("renders", len(scenes), build)


def benchmark_section(quick: bool = True, kernel_size: int | None = None, frame_size=None):
    """A benchmark run (quick by default), clearly labelled with the machine it ran on."""

    def build(context: ReportContext) -> Section:
        result = run_benchmark(quick=quick, size=kernel_size, frame_size=frame_size)
        context.write_json("bench.json", result)
        kernels = result["kernels"]
        machine = kernels["machine"]
        label = (
            f"{'Quick' if quick else 'Full'} run on {_e(machine['cpu'])}, "
            f"{machine['logical_cores']} logical cores, numpy {_e(machine['numpy'])}, "
            f"numba {_e(machine.get('numba', '-'))}: {kernels['size']} float32 values, median "
            f"of {kernels['repeats']}. These are one machine's numbers, noisy on a shared "
            "machine; ratios within the run are what to read."
        )
        rows = []
        for n, baseline in kernels["baselines"].items():
            for name, key in (
                ("numpy.power", "numpy_power"),
                ("compiled pow", "compiled_pow"),
                ("compiled copy (floor)", "copy"),
            ):
                rows.append(
                    f"<tr><td><i>{name}</i></td><td>{n}</td><td></td>"
                    f"<td>{baseline[key]['mvalues_per_s']:.0f}</td><td></td><td></td><td></td></tr>"
                )
        for record in kernels["methods"]:
            rows.append(
                f"<tr><td>{_e(record['method'])}</td><td>{record['n']}</td>"
                f"<td>{record['numpy']['mvalues_per_s']:.0f}</td>"
                f"<td>{record['compiled']['mvalues_per_s']:.0f}</td>"
                f"<td>{record['compiled_vs_numpy_power']:.1f}&times;</td>"
                f"<td>{100 * record['compiled_vs_copy_floor']:.0f} %</td>"
                f"<td>{100 * record['max_rel_error']:.3g} %</td></tr>"
            )
        head = "".join(
            f"<th>{h}</th>"
            for h in (
                "method",
                "n",
                "numpy (Mvalues/s)",
                "compiled (Mvalues/s)",
                "compiled / numpy.power",
                "of the copy floor",
                "max rel. error",
            )
        )
        parts = [
            f"<p>{label}</p>",
            f'<table class="numbers"><thead><tr>{head}</tr></thead><tbody>'
            + "".join(rows)
            + "</tbody></table>",
        ]
        frames = result.get("frames")
        if frames:
            width, height = frames["size"]
            frame_rows = "".join(
                f"<tr><td>{_e(r['scene'])}</td><td>{_e(r['method'])}</td><td>{_e(r['backend'])}</td>"
                f"<td>{1e3 * r['median']:.1f}</td><td>{r['mpixels_per_s']:.1f}</td>"
                f"<td>{_speedup(r)}</td><td>{_versus_gl(r)}</td></tr>"
                for r in frames["records"]
            )
            skipped = "".join(
                f"<p>{_e(s['scene'])} not timed: {_e(s['reason'])}</p>" for s in frames["skipped"]
            )
            parts.append(
                f"<h3>Frames, {width}&times;{height}</h3>"
                '<table class="numbers"><thead><tr><th>scene</th><th>method</th><th>backend</th>'
                "<th>frame (ms)</th><th>Mpixel/s</th><th>speed-up vs exact</th>"
                "<th>software / GL frame time</th></tr></thead>"
                f"<tbody>{frame_rows}</tbody></table>{skipped}"
                f"<p>OpenGL: {_e(frames['gl'].get('renderer') or frames['gl'].get('reason'))}. "
                "GL frames include reading the image back, as the software renderer's end "
                "with the image in memory.</p>"
            )
        context.advance("benchmark")
        return Section("bench", "Benchmark (quick)" if quick else "Benchmark", "\n".join(parts))

    return SectionBuilder("benchmark", 1, build)


def default_extra_sections(renders: bool = True, bench: bool = True) -> list[SectionBuilder]:
    """The sections ``specshade report`` adds: comparisons as pictures, a quick benchmark."""
    sections = []
    if renders:
        sections.append(renderer_section())
    if bench:
        sections.append(benchmark_section())
    return sections
