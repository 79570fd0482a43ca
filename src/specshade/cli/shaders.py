"""``specshade glsl`` and ``shader``: a method as shader code."""

from __future__ import annotations

import click
import numpy as np

from .. import _files
from .._validation import validate_choice
from ..codegen import shader_source
from ..codegen.emit import language_for
from ..codegen.three import TARGETS, three_patch
from ..glsl import export_lobe
from ..glsl.export import ARCCOS_MODES, ONE_MINUS_T_FORMS, PRECISIONS
from .common import (
    ArgumentError,
    _method,
    _option_option,
    check_method_arguments,
    check_writable_file,
    choice_option,
    parse_exponent,
    parse_options,
    path_option,
)


def shader_arguments(language, version, method_name, n_text, uniform, option_pairs, out_path):
    """The checked ``(record, n, options)`` of a shader command (``n`` is ``None`` with
    ``--uniform``), every argument refused before any code is made."""
    try:
        language_for(language, version)
    except ValueError as error:
        raise ArgumentError(str(error)) from None
    record = _method(method_name)
    options = parse_options(option_pairs)
    if uniform and n_text is not None:
        raise ArgumentError("give either --n or --uniform, not both")
    if not uniform and n_text is None:
        raise ArgumentError("give --n N (the exponent to bake in) or --uniform")
    n = None if uniform else parse_exponent(n_text)
    if n is not None:
        check_method_arguments(record, n, options)
    if out_path is not None:
        check_writable_file(out_path)
    return record, n, options


# The options that choose what both commands print: the method, and a fixed or run-time n.
_method_option = click.option(
    "--method", "method_name", required=True, metavar="M", help="A method name."
)
_n_option = click.option(
    "--n",
    "n_text",
    default=None,
    metavar="N",
    help="The exponent to bake in (not with --uniform).",
)
_uniform_option = click.option(
    "--uniform", is_flag=True, help="spec_lobe(t, n): the exponent a run-time argument."
)


@click.command("glsl")
@_method_option
@_n_option
@_uniform_option
@click.option(
    "--precision",
    type=click.Choice([precision for precision in PRECISIONS if precision is not None]),
    default=None,
    help="Precision qualifiers (none by default).",
)
@choice_option(
    "--one-minus-t",
    ONE_MINUS_T_FORMS,
    "direct",
    "'cross' also prints spec_lobe_nh(N, H) with 1 - N.H = |NxH|^2/(1 + N.H).",
)
@choice_option("--arccos", ARCCOS_MODES, "polynomial", "How methods in the angle compute it.")
@click.option(
    "--version",
    "version",
    default="330",
    show_default=True,
    metavar="V",
    help="The GLSL version: 100, '300 es', 330 or 450.",
)
@path_option("--out", "out_path", "Write the code here (and a lut's tables beside it, .npy).")
@_option_option
def glsl_command(
    method_name, n_text, uniform, precision, one_minus_t, arccos, version, out_path, option_pairs
) -> None:
    """Print METHOD as a self-contained GLSL function float spec_lobe(float t)."""
    record, n, options = shader_arguments(
        "glsl", version, method_name, n_text, uniform, option_pairs, out_path
    )
    lobe = export_lobe(
        record.name,
        n,
        uniform=uniform,
        precision=precision,
        one_minus_t=one_minus_t,
        arccos=arccos,
        version=version,
        **options,
    )
    if out_path is None:
        if lobe.textures:
            raise ArgumentError(
                f"method {record.name!r} needs a table: give --out FILE so "
                "that it can be written beside the code"
            )
        click.echo(lobe.code, nl=not lobe.code.endswith("\n"))
        return

    # Everything is computed: check every path, then write all the files or none.
    files: dict = {out_path: lobe.code.encode("utf-8")}
    for sampler, table in lobe.textures.items():
        table_path = out_path.with_name(f"{out_path.stem}.{sampler}.npy")
        check_writable_file(table_path)
        files[table_path] = lambda file, table=table: np.save(file, table)
    _files.write_together(files.items())
    click.echo("wrote " + ", ".join(str(path) for path in files))


@click.command("shader")
@click.option(
    "--lang", "language", default=None, metavar="L", help="c, glsl, hlsl, msl (metal) or wgsl."
)
@click.option(
    "--target",
    "target",
    default=None,
    metavar="T",
    help="three: an onBeforeCompile patch of three.js's MeshPhongMaterial "
    "(JavaScript), instead of --lang.",
)
@_method_option
@_n_option
@_uniform_option
@click.option(
    "--version",
    "version",
    default=None,
    metavar="V",
    help="The language version (GLSL: 100, '300 es', 330, 450; HLSL: 5_0, 6_0).",
)
@click.option("--fma", is_flag=True, help="Fuse a*b + c into fma (mad in HLSL).")
@path_option("--out", "out_path", "Write the code here instead of printing it.")
@_option_option
def shader_command(
    language, target, method_name, n_text, uniform, version, fma, out_path, option_pairs
) -> None:
    """Print METHOD as a function spec_lobe in a shader language, traced from its formula."""
    if target is not None:
        try:
            validate_choice(target, TARGETS, "--target", ignore_case=True)
        except ValueError as error:
            raise ArgumentError(str(error)) from None
        if language is not None or version is not None or fma:
            raise ArgumentError(
                "--target three writes JavaScript with GLSL ES 3.00 inside: "
                "give it without --lang, --version and --fma"
            )
        if uniform:
            raise ArgumentError(
                "--target three bakes the exponent into the lobe and the "
                "material's shininess: give --n N, not --uniform"
            )
        record, n, options = shader_arguments(
            "glsl", "300 es", method_name, n_text, uniform, option_pairs, out_path
        )
        code = three_patch(record.name, n, **options)
    else:
        if language is None:
            raise ArgumentError("give --lang (c, glsl, hlsl, msl or wgsl) or --target three")
        record, n, options = shader_arguments(
            language, version, method_name, n_text, uniform, option_pairs, out_path
        )
        code = shader_source(
            record.name, n, language=language, version=version, fma=fma, uniform=uniform, **options
        )
    if out_path is None:
        click.echo(code, nl=not code.endswith("\n"))
        return
    click.echo(f"wrote {_files.write_text(out_path, code)}")
