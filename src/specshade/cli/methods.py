"""``specshade methods``, ``fit``, ``errors`` and ``tables``: the methods and their fits."""

from __future__ import annotations

import math
from pathlib import Path

import click
from rich.table import Table
from rich.text import Text

from ..analysis.metrics import measure
from ..fitting.tables import generate_tables, table_path, write_tables
from ..lobes import get_method, method_names
from ..selection.fit import fit
from .best import family_points, family_tables
from .common import (
    ArgumentError,
    _echo_json,
    _epicenter_option,
    _format_params,
    _json_option,
    _max_abs_option,
    _number,
    _option_option,
    _percent,
    _progress,
    _stdout,
    check_method_arguments,
    check_writable_file,
    method_record,
    parse_epicenter,
    parse_exponent_list,
    parse_max_abs,
    parse_method_arguments,
    parse_method_list,
    parse_options,
    path_option,
)


@click.command("methods")
@_json_option
def methods_command(as_json: bool) -> None:
    """List every lobe method: formula, monotonic promise, options, reference."""
    records = [method_record(get_method(name)) for name in method_names()]
    if as_json:
        _echo_json(records)
        return
    table = Table(title="specshade lobe methods", show_lines=True)
    table.add_column("method", no_wrap=True)
    table.add_column("monotonic", no_wrap=True)
    table.add_column("n", no_wrap=True)
    table.add_column("options (defaults)", no_wrap=True)
    table.add_column("formula, reference")
    for record in records:
        options = "\n".join(f"{k}={_number(v)}" for k, v in record["options"].items()) or "-"
        low, high = record["n_range"]
        formula_and_reference = Text(record["formula"])
        formula_and_reference.append("\n" + record["reference"], style="dim")
        table.add_row(
            Text(record["name"]),
            "yes" if record["monotonic"] else "no",
            f"{low:g}..{high:g}",
            Text(options),
            formula_and_reference,
        )
    _stdout().print(table)


@click.command("fit")
@click.option("--method", "method_name", required=True, metavar="M", help="A method name.")
@click.option(
    "--n", "n_text", required=True, metavar="N", help="The specular exponent, in [1, 1024]."
)
@_epicenter_option
@_max_abs_option
@_option_option
@_json_option
def fit_command(
    method_name: str, n_text: str, epicenter: float, max_abs: str, option_pairs, as_json: bool
) -> None:
    """Fit METHOD for exponent N and report its error on the epicenter."""
    record, n, options = parse_method_arguments(method_name, n_text, option_pairs)
    epicenter = parse_epicenter(epicenter)
    bound = parse_max_abs(max_abs)
    if "max_absolute_error" in options:
        raise ArgumentError("give the bound as --max-abs E, not as --option max_absolute_error=E")
    result = fit(record.name, n, epicenter, max_absolute_error=bound, **options).to_dict()
    result["argmax_theta_degrees"] = math.degrees(result["argmax_theta"])
    if as_json:
        _echo_json(result)
        return
    table = Table(title=f"fit of {record.name} for n = {_number(result['n'])}", show_header=False)
    table.add_column("quantity")
    table.add_column("value")
    table.add_row("method", Text(record.name))
    table.add_row("n", _number(result["n"]))
    table.add_row("epicenter", f"t**n >= {_number(result['epicenter'])}")
    table.add_row("params", Text(_format_params(result["params"])))
    table.add_row("max relative error", _percent(result["max_relative_error"]))
    table.add_row(
        "reached at",
        f"t = {result['argmax_t']:.6g}, theta = {result['argmax_theta_degrees']:.4g} deg",
    )
    absolute = result["max_absolute_error"]
    table.add_row("max absolute error", f"{absolute:.4g} ({255 * absolute:.4g}/255) on [0, 1]")
    table.add_row("max display error", f"{result['max_display_error']:.3g} sRGB steps on [0, 1]")
    if result["bound"] is not None:
        table.add_row("held to", f"|f - t**n| <= {255 * result['bound']:.4g}/255 on [0, 1]")
    table.add_row("monotonic on [0, 1]", "yes" if result["monotonic"] else "no")
    _stdout().print(table)


@click.command("errors")
@click.option(
    "--methods", "methods_text", required=True, metavar="M1,M2", help="Method names, or 'all'."
)
@click.option(
    "--n",
    "n_text",
    required=True,
    metavar="LIST",
    help="Exponents: a list (2,8,32), an inclusive range (1..16) or both (1..4,8,16).",
)
@_epicenter_option
@_option_option
@_json_option
def errors_command(
    methods_text: str, n_text: str, epicenter: float, option_pairs, as_json: bool
) -> None:
    """Measure error, monotonicity and operation counts of methods over exponents."""
    records = parse_method_list(methods_text)
    exponents = parse_exponent_list(n_text)
    epicenter = parse_epicenter(epicenter)
    options = parse_options(option_pairs)
    for record in records:
        for n in exponents:
            check_method_arguments(record, n, options)
    results = [
        measure(record.name, n, epicenter, **options) for record in records for n in exponents
    ]
    if as_json:
        _echo_json(results)
        return
    table = Table(title=f"specshade errors on the epicenter t**n >= {epicenter:g}")
    for column, justify in (
        ("method", "left"),
        ("n", "right"),
        ("params", "left"),
        ("rel. error", "right"),
        ("abs. error", "right"),
        ("monotonic", "left"),
        ("mul", "right"),
        ("div", "right"),
        ("add", "right"),
        ("transc.", "right"),
    ):
        table.add_column(column, justify=justify)  # type: ignore[arg-type]
    for result in results:
        table.add_row(
            Text(result["method"]),
            _number(result["n"]),
            Text(_format_params(result["params"])),
            _percent(result["max_rel_error"]),
            f"{result['max_abs_error']:.3g}",
            "yes" if result["monotonic"] else "no",
            str(result["multiplications"]),
            str(result["divisions"]),
            str(result["additions"]),
            str(result["transcendentals"]),
        )
    _stdout().print(table)


@click.command("tables")
@path_option(
    "--out",
    "out_path",
    "Where to write the tables [default: the shipped file inside the package].",
)
@click.option(
    "--n-max",
    type=click.IntRange(1, 1024),
    default=None,
    help="Fit only n = 1..N-MAX, for quick checks; needs --out below the shipped range "
    "(256; with --families, 1024).  [default: 256; with --families, 1024]",
)
@click.option(
    "--families",
    is_flag=True,
    help="The tables of pow2-poly and spherical-gaussian (n = 1..1024) instead.",
)
@click.option(
    "--points",
    is_flag=True,
    help="The fits of every family form at the report's exponents (n = 1, 4, 16, 64, 256, "
    "1024) instead.",
)
@click.option(
    "--jobs",
    type=click.IntRange(-1, 1024),
    default=-1,
    show_default=True,
    help="With --families or --points: joblib workers (-1: one per core).",
)
@click.option(
    "--scheduler",
    default=None,
    metavar="ADDRESS",
    help="With --families or --points: fit on the Dask cluster of this scheduler (e.g. "
    "tcp://10.0.0.5:8786) instead of local processes.",
)
def tables_command(
    out_path: Path | None,
    n_max: int | None,
    families: bool,
    points: bool,
    jobs: int,
    scheduler: str | None,
) -> None:
    """Regenerate the shipped tables of fitted parameters (n = 1..256, epicenter 0.6)."""
    if families and points:
        raise ArgumentError("--families and --points write different files: give one")
    if scheduler is not None and not (families or points):
        raise ArgumentError(
            "--scheduler runs the family tables or points: give --families or --points with it"
        )
    if points:
        if n_max is not None:
            raise ArgumentError("--n-max does not apply to --points (six exponents)")
        return family_points(out_path, jobs, scheduler)
    if families:
        return family_tables(out_path, n_max, jobs, scheduler)
    n_max = 256 if n_max is None else n_max
    if n_max > 256:
        raise ArgumentError(f"--n-max {n_max}: the tables cover n = 1..256 (1024 with --families)")
    shipped = table_path()
    target = out_path if out_path is not None else shipped
    if n_max < 256 and target.absolute().resolve() == shipped.absolute().resolve():
        raise ArgumentError(
            f"--n-max {n_max} would leave the shipped tables short of n = 256; give --out PATH"
        )
    check_writable_file(target)
    with _progress() as progress:
        task = progress.add_task("fitting tables", total=None)

        def report(done: int, total: int) -> None:
            progress.update(task, completed=done, total=total)

        tables = generate_tables(n_values=tuple(range(1, n_max + 1)), progress=report)
    written = write_tables(tables, target)
    click.echo(f"wrote the tables for n = 1..{n_max} to {written}")
