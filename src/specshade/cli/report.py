"""``specshade report`` and ``bench``: the report and the benchmarks."""

from __future__ import annotations

from contextlib import ExitStack
from pathlib import Path

import click
from rich.table import Table

from .._cluster import on_cluster
from ..analysis.report_extras import default_extra_sections
from ..bench import run_benchmark, write_json
from ..render import validate_size
from .common import (
    DEFAULT_REPORT_DIR,
    ArgumentError,
    _number,
    _percent,
    _progress,
    _stdout,
    check_writable_directory,
    check_writable_file,
    parse_size,
    path_option,
)


@click.command("report")
@path_option(
    "--out",
    "out_dir",
    "The directory to write the report into.",
    folder=True,
    default=DEFAULT_REPORT_DIR,
    show_default=True,
)
@click.option(
    "--renders/--no-renders",
    default=True,
    show_default=True,
    help="Include the methods compared as pictures (teapot, spheres).",
)
@click.option(
    "--bench/--no-bench", default=True, show_default=True, help="Include a quick benchmark run."
)
@click.option(
    "--scheduler",
    default=None,
    metavar="ADDRESS",
    help="Run the report's measurements (the frontier's fits among them) on the Dask cluster "
    "of this scheduler, e.g. tcp://10.0.0.5:8786.",
)
def report_command(out_dir: Path, renders: bool, bench: bool, scheduler: str | None) -> None:
    """Write the full report (claims, figures, methods, pictures, benchmark) into --out."""
    try:
        from ..analysis.report import write_report
    except ImportError as error:
        raise click.ClickException(f"the report module cannot be loaded: {error}") from None
    check_writable_directory(out_dir)
    with ExitStack() as stack:
        try:
            stack.enter_context(on_cluster(scheduler))
        except ValueError as error:
            raise ArgumentError(str(error)) from None
        _write_report(out_dir, renders, bench, write_report)


def _write_report(out_dir: Path, renders: bool, bench: bool, write_report) -> None:
    with _progress() as progress:
        task = progress.add_task("report", total=None)

        def report(step_name: str, done: int, total: int) -> None:
            progress.update(task, description=step_name, completed=done, total=total)

        extra = default_extra_sections(renders=renders, bench=bench)
        written = Path(write_report(out_dir, progress=report, extra_sections=extra))
    index = written / "index.html" if written.is_dir() else written
    click.echo(f"wrote the report: {index}")


@click.command("bench")
@click.option("--quick", is_flag=True, help="2**20 values and 3 repeats instead of 2**24 and 7.")
@path_option("--json", "json_path", "Also write the full result as JSON to this file.")
@click.option(
    "--size",
    type=click.IntRange(1, 1 << 28),
    default=None,
    help="Number of values per kernel run (overrides --quick's size), for quick checks.",
)
@click.option(
    "--frames/--no-frames",
    default=True,
    show_default=True,
    help="Also time whole frames of the renderer (teapot and knot).",
)
@click.option(
    "--frame-size",
    "frame_size_text",
    default="1920x1080",
    show_default=True,
    metavar="WxH",
    help="Frame size of the frame benchmark.",
)
def bench_command(
    quick: bool, json_path: Path | None, size: int | None, frames: bool, frame_size_text: str
) -> None:
    """Time every method's numpy and compiled paths beside numpy.power and the copy floor,
    and whole frames of the renderer."""
    # Every argument is checked before the first kernel is timed.
    frame_size = parse_size(frame_size_text)
    try:
        validate_size(frame_size)
    except ValueError as error:
        raise ArgumentError(f"--frame-size {frame_size_text!r}: {error}") from None
    if json_path is not None:
        check_writable_file(json_path)
    with _progress() as progress:
        task = progress.add_task("bench", total=None)

        def report(step_name: str, done: int, total: int) -> None:
            progress.update(task, description=step_name, completed=done, total=total)

        result = run_benchmark(
            quick=quick, size=size, frames=frames, frame_size=frame_size, progress=report
        )
    _stdout().print(_bench_table(result["kernels"]))
    if "frames" in result:
        _stdout().print(_frames_table(result["frames"]))
    if json_path is not None:
        click.echo(f"wrote {write_json(result, json_path)}")


def _frames_table(frames: dict) -> Table:
    width, height = frames["size"]
    table = Table(
        title=f"frame time, {width}x{height}, n = {_number(frames['n'])}, median of "
        f"{frames['repeats']}"
    )
    table.add_column("scene", no_wrap=True)
    table.add_column("method", no_wrap=True, min_width=14)
    table.add_column("backend", no_wrap=True)
    for column in ("ms", "min..max ms", "Mpixel/s", "x exact", "software / GL"):
        table.add_column(column, justify="right")
    for record in frames["records"]:
        speedup = record.get("speedup_vs_exact")
        versus_gl = record.get("software_vs_gl")
        table.add_row(
            record["scene"],
            record["method"],
            record["backend"],
            f"{1e3 * record['median']:.1f}",
            f"{1e3 * record['low']:.1f}..{1e3 * record['high']:.1f}",
            f"{record['mpixels_per_s']:.1f}",
            "" if speedup is None else f"{speedup:.2f}",
            "" if versus_gl is None else f"{versus_gl:.2f}",
        )
    for skipped in frames["skipped"]:
        table.add_row(skipped["scene"], "-", "-", "skipped", "", "", "", "")
    gl = frames.get("gl", {})
    table.caption = (
        f"GL: {gl.get('renderer') or gl.get('reason')}; GL frames include the read-back"
        if gl
        else None
    )
    return table


def _native_ratio(record: dict) -> str:
    ratio = record.get("compiled_vs_native")
    if ratio is None:
        return ""
    return f"{ratio:.2f}" + ("" if record.get("native_matches") else " differs")


def _bench_table(kernels: dict) -> Table:
    machine = kernels["machine"]
    table = Table(
        title=f"kernel throughput, {kernels['size']} float32 values, median of "
        f"{kernels['repeats']} (Mvalues/s) on {machine['cpu']}, {machine['logical_cores']} "
        "logical cores"
    )
    table.add_column("method", no_wrap=True, min_width=14)
    columns = (
        "n",
        "numpy",
        "compiled",
        "x numpy.power",
        "of copy floor",
        "max rel. error",
        "specular / kernel",
        "out= / kernel",
        "numba/C",
    )
    for column in columns:
        table.add_column(column, justify="right")
    for n, baseline in kernels["baselines"].items():
        for name, key in (
            ("numpy.power", "numpy_power"),
            ("compiled pow", "compiled_pow"),
            ("compiled copy", "copy"),
        ):
            table.add_row(
                f"[dim]{name}[/dim]",
                n,
                "",
                f"{baseline[key]['mvalues_per_s']:.0f}",
                *[""] * (len(columns) - 3),
            )
    for record in kernels["methods"]:
        table.add_row(
            record["method"],
            str(record["n"]),
            f"{record['numpy']['mvalues_per_s']:.0f}",
            f"{record['compiled']['mvalues_per_s']:.0f}",
            f"{record['compiled_vs_numpy_power']:.1f}",
            f"{100 * record['compiled_vs_copy_floor']:.0f} %",
            _percent(record["max_rel_error"]),
            f"{record['public_vs_kernel']:.2f}",
            f"{record['public_out_vs_kernel']:.2f}",
            _native_ratio(record),
        )
    native = kernels.get("native") or {}
    table.caption = (
        "specular / kernel: specular(t, n, method, backend='numba') over the bare kernel "
        "writing into a new array; out= / kernel: specular(..., out=buffer) over the kernel "
        "writing into a given one (throughput ratios, 1 = no overhead); numba/C: the "
        + (
            f"numba kernel over the C export compiled by {native['compiler']} "
            f"{native['flags']} (throughput ratio; 'differs' where its result is not numpy's)"
            if not native.get("reason")
            else f"C export is not measured: {native['reason']}"
        )
    )
    return table
