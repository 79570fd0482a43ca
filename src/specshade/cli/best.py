"""``specshade best``: the most accurate lobe formula within a budget, with its shader code.

::

    specshade best --n 64 --max-mul 5 [--max-div 0] [--max-transcendental 0]
                   [--criterion relative|absolute|display] [--epicenter Y]
                   [--max-abs E] [--lang glsl] [--json]

It prints the formula, its parameters, its errors under both criteria, its operation counts
and the function ``spec_lobe`` in the shader language ``--lang`` (see
:func:`specshade.shader_source`).
"""

from __future__ import annotations

import click

from .._json import dumps
from ..codegen import shader_source
from ..codegen.emit import language_for
from ..defaults import EPICENTER
from ..fitting.family_points import POINT_EXPONENTS, generate_points, point_path, write_points
from ..fitting.family_tables import (
    FAMILY_TABLE_N,
    family_table_path,
    generate_family_tables,
    write_family_tables,
)
from ..selection.best import best
from .common import (
    ArgumentError,
    _max_abs_option,
    check_writable_file,
    parse_epicenter,
    parse_exponent,
    parse_max_abs,
)


@click.command("best")
@click.option("--n", "n_text", required=True, metavar="N", help="The exponent, in [1, 1024].")
@click.option(
    "--max-mul",
    "max_mul",
    required=True,
    type=int,
    metavar="M",
    help="Most multiplications per pixel.",
)
@click.option(
    "--max-div",
    "max_div",
    default=0,
    show_default=True,
    type=int,
    help="Most divisions per pixel.",
)
@click.option(
    "--max-transcendental",
    "max_transcendental",
    default=0,
    show_default=True,
    type=int,
    help="Most transcendental calls (pow, exp2, ...) per pixel.",
)
@click.option(
    "--criterion",
    default="relative",
    show_default=True,
    metavar="C",
    help="relative (on the epicenter, bounded by --max-abs on [0, 1]), absolute (on [0, 1]) "
    "or display (sRGB steps on [0, 1]).",
)
@click.option(
    "--epicenter",
    type=float,
    default=EPICENTER,
    show_default=True,
    help="Lower bound y_e of the epicenter t**n >= y_e.",
)
@_max_abs_option
@click.option(
    "--lang",
    "language",
    default="glsl",
    show_default=True,
    metavar="L",
    help="Shader language of the code: c, glsl, hlsl, msl (metal) or wgsl.",
)
@click.option("--json", "as_json", is_flag=True, help="Print JSON instead of text.")
def best_command(
    n_text, max_mul, max_div, max_transcendental, criterion, epicenter, max_abs, language, as_json
) -> None:
    """Print the most accurate lobe formula within a budget of operations, and its code."""
    n = parse_exponent(n_text)
    epicenter = parse_epicenter(epicenter)
    bound = parse_max_abs(max_abs)
    try:
        language_for(language, None)
        result = best(
            n,
            max_multiplications=max_mul,
            max_divisions=max_div,
            max_transcendentals=max_transcendental,
            criterion=criterion,
            epicenter=epicenter,
            max_absolute_error=bound,
        )
    except ValueError as error:
        raise ArgumentError(str(error)) from None
    code = shader_source(result.method, n, language=language, **result.options)
    if as_json:
        click.echo(dumps({**result.to_dict(), "language": language, "code": code}, indent=2))
        return
    counts = result.operation_counts
    options = ", ".join(f"{k}={v}" for k, v in result.options.items()) or "-"
    click.echo(
        f"best formula for n = {n:g} within {max_mul} multiplications, {max_div} "
        f"divisions, {max_transcendental} transcendentals ({result.criterion} error)"
    )
    click.echo(f"method      {result.method} ({options})")
    click.echo(f"formula     {result.formula}")
    click.echo(
        f"relative    {100 * result.max_relative_error:.4g} % on the epicenter "
        f"t**n >= {result.epicenter:g}"
    )
    held = f" (held to {255 * result.bound:.4g}/255)" if result.bound is not None else ""
    click.echo(f"absolute    {255 * result.max_absolute_error:.4g}/255 on [0, 1]{held}")
    click.echo(
        f"display     {result.max_display_error:.3g} sRGB steps on [0, 1], the highlight "
        "alone on black"
    )
    click.echo(
        "cost        "
        + ", ".join(
            f"{counts[key]} {key}"
            for key in (
                "multiplications",
                "fmas",
                "divisions",
                "additions",
                "transcendentals",
                "comparisons",
            )
        )
    )
    click.echo(f"\n{code}", nl=not code.endswith("\n"))


def family_tables(out_path, n_max, jobs: int, scheduler: str | None = None) -> None:
    """``specshade tables --families``: refit the shipped family tables through joblib."""
    full = len(FAMILY_TABLE_N)
    n_max = full if n_max is None else n_max
    if jobs == 0:
        raise ArgumentError("--jobs 0: give a number of workers, or -1 for one per core")
    shipped = family_table_path()
    target = out_path if out_path is not None else shipped
    if n_max < full and target.absolute().resolve() == shipped.absolute().resolve():
        raise ArgumentError(
            f"--n-max {n_max} would leave the shipped family tables short of n = {full}; "
            "give --out PATH"
        )
    check_writable_file(target)
    try:
        tables = generate_family_tables(range(1, n_max + 1), n_jobs=jobs, scheduler=scheduler)
    except ValueError as error:
        raise ArgumentError(str(error)) from None
    written = write_family_tables(tables, target)
    click.echo(f"wrote the family tables for n = 1..{n_max} to {written}")


def family_points(out_path, jobs: int, scheduler: str | None = None) -> None:
    """``specshade tables --points``: refit the shipped fits at the report's exponents."""
    if jobs == 0:
        raise ArgumentError("--jobs 0: give a number of workers, or -1 for one per core")
    target = out_path if out_path is not None else point_path()
    check_writable_file(target)
    try:
        points = generate_points(n_jobs=jobs, scheduler=scheduler)
    except ValueError as error:
        raise ArgumentError(str(error)) from None
    written = write_points(points, target)
    exponents = ", ".join(f"{n:g}" for n in POINT_EXPONENTS)
    click.echo(f"wrote the fits at n = {exponents} to {written}")
