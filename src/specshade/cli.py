"""The ``specshade`` command line: list, fit and measure lobe methods; rebuild tables; report.

Usage
-----
::

    specshade methods [--json]
    specshade fit --method M --n N [--epicenter Y] [--option KEY=VALUE ...] [--json]
    specshade errors --methods M1,M2|all --n LIST [--epicenter Y] [--option KEY=VALUE ...] [--json]
    specshade tables [--out PATH] [--n-max N]
    specshade report [--out DIR]
    specshade --version

``LIST`` is a comma-separated list of exponents and inclusive integer ranges, such as
``2,8,32``, ``1..16`` or ``1..4,8,16``. ``--option KEY=VALUE`` (repeatable) passes a method
option; the value becomes an int, a float, ``None`` (``none``), a bool (``true``/``false``)
or else stays a string.

Every bad argument ends the program with one line on stderr,
``specshade: error: ...``, and a non-zero exit status: 2 for a malformed command line,
1 for anything else.
"""

from __future__ import annotations

import math
import re
import sys
from pathlib import Path

import click
from rich.console import Console
from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeElapsedColumn
from rich.table import Table
from rich.text import Text

from . import _files
from ._version import __version__
from ._json import dumps
from ._validation import validate_choice, validate_epicenter, validate_exponent
from .lobes import LobeMethod, get_method, method_names

PROG = "specshade"
DEFAULT_REPORT_DIR = "specshade-report"

_INTEGER = re.compile(r"[+-]?\d+")
_OPTION_KEY = re.compile(r"[A-Za-z_][A-Za-z0-9_]*")


class ArgumentError(click.UsageError):
    """A bad argument that specshade itself found (its message needs no pointer to --help)."""


# --------------------------------------------------------------------------- argument parsing


def parse_option_value(text: str):
    """The Python value of an ``--option`` value.

    Examples
    --------
    >>> [parse_option_value(v) for v in ("3", "-2", "0.5", "1e-3", "None", "true", "corrected")]
    [3, -2, 0.5, 0.001, None, True, 'corrected']
    """
    stripped = text.strip()
    if _INTEGER.fullmatch(stripped):
        return _integer(stripped)
    lowered = stripped.lower()
    if lowered == "none":
        return None
    if lowered in ("true", "false"):
        return lowered == "true"
    try:
        return float(stripped)
    except ValueError:
        return text


def parse_options(pairs) -> dict:
    """``{key: value}`` from ``KEY=VALUE`` strings; a malformed or repeated one is a usage error.

    Examples
    --------
    >>> parse_options(["k=3", "interpolation=nearest"])
    {'k': 3, 'interpolation': 'nearest'}
    """
    options: dict = {}
    for pair in pairs:
        key, separator, value = pair.partition("=")
        key = key.strip()
        if not separator or not _OPTION_KEY.fullmatch(key):
            raise ArgumentError(f"malformed --option {pair!r}; expected KEY=VALUE, e.g. k=3")
        if key in options:
            raise ArgumentError(f"--option {key} is given more than once")
        if key == "epicenter":
            raise ArgumentError("give the epicenter as --epicenter Y, not as --option epicenter=Y")
        options[key] = parse_option_value(value)
    return options


# Integers written with more digits than this are far outside every range specshade takes;
# they are read as floats (``int()`` refuses more than 4300 digits, and a float overflows to
# inf, which every range check refuses).
_MAX_INTEGER_DIGITS = 30


def _integer(text: str):
    """``int(text)`` for an integer written as such; a float past :data:`_MAX_INTEGER_DIGITS`."""
    return int(text) if len(text.lstrip("+-")) <= _MAX_INTEGER_DIGITS else float(text)


def _abbreviated(text: str, limit: int = 24) -> str:
    """``text`` as typed, shortened in the middle when it is long."""
    text = text.strip()
    if len(text) <= limit:
        return repr(text)
    return f"'{text[:10]}...{text[-6:]}' ({len(text)} characters)"


def parse_exponent(text: str):
    """An exponent from the command line: an int where it is written as one, else a float.

    Examples
    --------
    >>> parse_exponent("64"), parse_exponent("2.5")
    (64, 2.5)
    """
    stripped = text.strip()
    if _INTEGER.fullmatch(stripped):
        value = _integer(stripped)
    else:
        try:
            value = float(stripped)
        except ValueError:
            raise ArgumentError(f"n = {_abbreviated(text)} is not a number") from None
    try:
        validate_exponent(value)
    except ValueError as error:
        if len(stripped) > _MAX_INTEGER_DIGITS or not math.isfinite(float(value)):
            raise ArgumentError(f"--n {_abbreviated(text)}: {error}") from None
        raise ArgumentError(str(error)) from None
    return value


def parse_exponent_list(text: str) -> list:
    """Exponents from ``2,8,32``, ``1..16`` (inclusive, integers) or a mix, in order, once each.

    Examples
    --------
    >>> parse_exponent_list("1..4,8,2,16")
    [1, 2, 3, 4, 8, 16]
    """
    values: list = []
    for item in text.split(","):
        item = item.strip()
        if not item:
            raise ArgumentError(f"empty item in --n {text!r}; use e.g. 2,8,32 or 1..16")
        if ".." in item:
            start_text, _, end_text = item.partition("..")
            ends = (start_text.strip(), end_text.strip())
            if not all(_INTEGER.fullmatch(end) for end in ends):
                raise ArgumentError(
                    f"bad range {item!r} in --n; a range is two integers A..B with A <= B"
                )
            # Check both ends before expanding, so a huge range fails at once.
            start, end = int(parse_exponent(ends[0])), int(parse_exponent(ends[1]))
            if start > end:
                raise ArgumentError(f"bad range {item!r} in --n; its start exceeds its end")
            values.extend(range(start, end + 1))
        else:
            values.append(parse_exponent(item))
    unique: list = []
    seen: set = set()
    for value in values:
        if float(value) not in seen:
            seen.add(float(value))
            unique.append(value)
    return unique


def parse_method_list(text: str) -> list[LobeMethod]:
    """The methods named in ``M1,M2`` (any accepted spelling), or every method for ``all``."""
    if text.strip().lower() == "all":
        return [get_method(name) for name in method_names()]
    records: list[LobeMethod] = []
    for item in text.split(","):
        item = item.strip()
        if not item:
            raise ArgumentError(f"empty item in --methods {text!r}; use e.g. exact,schlick or all")
        record = _method(item)
        if record not in records:
            records.append(record)
    return records


def parse_epicenter(value: float) -> float:
    """The epicenter's lower bound, checked to lie in (0, 1)."""
    try:
        return validate_epicenter(value)
    except ValueError as error:
        raise ArgumentError(str(error)) from None


def _method(name: str) -> LobeMethod:
    try:
        return get_method(name)
    except ValueError as error:
        raise ArgumentError(str(error)) from None


def check_method_arguments(record: LobeMethod, n, options: dict) -> None:
    """Refuse an ``n`` outside the method's range or an option it does not accept."""
    low, high = record.n_range
    if not low <= float(n) <= high:
        raise ArgumentError(
            f"method {record.name!r} supports n in [{low:g}, {high:g}]; n = {n} is outside it"
        )
    unknown = sorted(set(options) - set(record.options))
    if unknown:
        accepted = ", ".join(record.options) or "none"
        raise ArgumentError(
            f"method {record.name!r} does not accept option(s) {', '.join(unknown)}; "
            f"accepted options: {accepted}"
        )


def _refuse_unwritable(check, path: Path) -> None:
    try:
        check(path)
    except OSError as error:
        reason = error.strerror or str(error)
        raise ArgumentError(f"cannot write to '{path}': {reason}") from None


def check_writable_file(path: Path) -> None:
    """Refuse, before any work and creating nothing, a file path that cannot be written (by
    the rule of :mod:`specshade._files`: a folder or a block device is refused, a device or
    FIFO is written through)."""
    _refuse_unwritable(_files.check_writable, path)


def check_writable_directory(path: Path) -> None:
    """Refuse, before any work and creating nothing, a directory that cannot be created or
    written into."""
    _refuse_unwritable(_files.check_writable_folder, path)


# --------------------------------------------------------------------------- formatting


def _echo_json(value) -> None:
    click.echo(dumps(value, indent=2))


def _number(value) -> str:
    if isinstance(value, bool) or value is None:
        return str(value)
    if isinstance(value, float) and value.is_integer() and abs(value) < 1e15:
        return str(int(value))
    if isinstance(value, float):
        return f"{value:.6g}"
    return str(value)


def _format_value(value) -> str:
    if isinstance(value, (list, tuple)):
        if len(value) > 4:
            return f"[{len(value)} values]"
        return "[" + ", ".join(_number(item) for item in value) + "]"
    return _number(value)


def _format_params(params: dict) -> str:
    return ", ".join(f"{key}={_format_value(value)}" for key, value in params.items()) or "-"


def _percent(error: float) -> str:
    return f"{100.0 * error:.4g} %"


def _stdout() -> Console:
    return Console(highlight=False)


def _progress() -> Progress:
    return Progress(
        TextColumn("{task.description}"),
        BarColumn(),
        MofNCompleteColumn(),
        TimeElapsedColumn(),
        console=Console(stderr=True),
    )


def method_record(record: LobeMethod) -> dict:
    """What ``specshade methods --json`` lists for one method."""
    return {
        "name": record.name,
        "formula": record.formula,
        "monotonic": record.monotonic,
        "options": dict(record.options),
        "n_range": list(record.n_range),
        "reference": record.reference,
        "description": record.description,
    }


# --------------------------------------------------------------------------- commands

_option_option = click.option(
    "--option",
    "option_pairs",
    metavar="KEY=VALUE",
    multiple=True,
    help="A method option (repeatable), e.g. --option k=3; see 'specshade methods'.",
)
_epicenter_option = click.option(
    "--epicenter",
    type=float,
    default=0.6,
    show_default=True,
    help="Lower bound y_e of the epicenter t**n >= y_e, where the relative error is measured.",
)
_json_option = click.option(
    "--json", "as_json", is_flag=True, help="Print JSON instead of a table."
)


@click.group(context_settings={"help_option_names": ["-h", "--help"]})
@click.version_option(__version__, prog_name=PROG, message="%(prog)s %(version)s")
def cli() -> None:
    """Fast, measured approximations of the Blinn/Phong specular lobe t**n."""


@cli.command("methods")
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


@cli.command("fit")
@click.option("--method", "method_name", required=True, metavar="M", help="A method name.")
@click.option(
    "--n", "n_text", required=True, metavar="N", help="The specular exponent, in [1, 1024]."
)
@_epicenter_option
@_option_option
@_json_option
def fit_command(
    method_name: str, n_text: str, epicenter: float, option_pairs, as_json: bool
) -> None:
    """Fit METHOD for exponent N and report its error on the epicenter."""
    from . import fit

    record = _method(method_name)
    n = parse_exponent(n_text)
    epicenter = parse_epicenter(epicenter)
    options = parse_options(option_pairs)
    check_method_arguments(record, n, options)
    result = fit(record.name, n, epicenter, **options).to_dict()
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
    table.add_row("monotonic on [0, 1]", "yes" if result["monotonic"] else "no")
    _stdout().print(table)


@cli.command("errors")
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
    from .analysis.metrics import measure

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
        table.add_column(column, justify=justify)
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


@cli.command("tables")
@click.option(
    "--out",
    "out_path",
    type=click.Path(dir_okay=False, path_type=Path),
    default=None,
    help="Where to write the tables [default: the shipped file inside the package].",
)
@click.option(
    "--n-max",
    type=click.IntRange(1, 1024),
    default=None,
    help="Fit only n = 1..N-MAX, for quick checks; needs --out below the shipped range "
    "(256; with --families, 1024).  [default: 256; with --families, 1024]",
)
@click.option("--families", is_flag=True,
              help="The tables of pow2-poly and spherical-gaussian (n = 1..1024) instead.")
@click.option("--jobs", type=click.IntRange(-1, 1024), default=-1, show_default=True,
              help="With --families: joblib workers (-1: one per core).")
def tables_command(out_path: Path | None, n_max: int | None, families: bool, jobs: int) -> None:
    """Regenerate the shipped tables of fitted parameters (n = 1..256, epicenter 0.6)."""
    from .fitting.tables import generate_tables, table_path, write_tables

    if families:
        from .cli_best import family_tables

        return family_tables(out_path, n_max, jobs)
    n_max = 256 if n_max is None else n_max
    if n_max > 256:
        raise ArgumentError(f"--n-max {n_max}: the tables cover n = 1..256 (1024 with "
                            "--families)")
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


@cli.command("report")
@click.option(
    "--out",
    "out_dir",
    type=click.Path(file_okay=False, path_type=Path),
    default=DEFAULT_REPORT_DIR,
    show_default=True,
    help="The directory to write the report into.",
)
@click.option("--renders/--no-renders", default=True, show_default=True,
              help="Include the methods compared as pictures (teapot, spheres).")
@click.option("--bench/--no-bench", default=True, show_default=True,
              help="Include a quick benchmark run.")
def report_command(out_dir: Path, renders: bool, bench: bool) -> None:
    """Write the full report (claims, figures, methods, pictures, benchmark) into --out."""
    try:
        from .analysis.report import write_report
        from .analysis.report_extras import default_extra_sections
    except ImportError as error:
        raise click.ClickException(f"the report module cannot be loaded: {error}") from None
    check_writable_directory(out_dir)
    with _progress() as progress:
        task = progress.add_task("report", total=None)

        def report(step_name: str, done: int, total: int) -> None:
            progress.update(task, description=step_name, completed=done, total=total)

        extra = default_extra_sections(renders=renders, bench=bench)
        written = Path(write_report(out_dir, progress=report, extra_sections=extra))
    index = written / "index.html" if written.is_dir() else written
    click.echo(f"wrote the report: {index}")


_SIZE = re.compile(r"\s*(\d+)\s*[xX]\s*(\d+)\s*")


def parse_size(text: str) -> tuple[int, int]:
    """``WxH`` (e.g. ``1920x1080``) as ``(width, height)``.

    >>> parse_size("640x480")
    (640, 480)
    """
    match = _SIZE.fullmatch(text)
    if match is None:
        raise ArgumentError(f"size {text!r} is not of the form WxH, e.g. 640x480")
    from .render.pipeline import MAX_IMAGE_SIDE

    sides = []
    for name, digits in (("width", match.group(1)), ("height", match.group(2))):
        digits = digits.lstrip("0") or "0"
        if len(digits) > 9:  # far beyond any image side, and beyond int()'s digit limit
            raise ArgumentError(
                f"image {name} of {len(digits)} digits is outside [1, {MAX_IMAGE_SIDE}] pixels"
            )
        sides.append(int(digits))
    return sides[0], sides[1]


def parse_direction(text: str, option: str) -> tuple[float, float, float]:
    """A direction ``X,Y,Z``: three finite numbers, not all zero.

    >>> parse_direction("0.2, 0.3, 1", "--view")
    (0.2, 0.3, 1.0)
    """
    parts = text.split(",")
    try:
        values = tuple(float(part) for part in parts)
    except ValueError:
        values = ()
    if len(values) != 3 or not all(math.isfinite(value) for value in values):
        raise ArgumentError(f"{option} {text!r} is not three numbers X,Y,Z, e.g. 0.2,0.3,1")
    if not any(values):
        raise ArgumentError(f"{option} {text!r} is the zero vector: it has no direction")
    return values


def parse_crease_angle(text: str) -> float:
    """Degrees in [0, 180].

    >>> parse_crease_angle("45")
    45.0
    """
    try:
        value = float(text)
    except ValueError:
        raise ArgumentError(f"--crease-angle {text!r} is not a number of degrees") from None
    if not 0.0 <= value <= 180.0:  # NaN fails too
        raise ArgumentError(f"--crease-angle {text!r} is outside [0, 180] degrees")
    return value


_scene_option = click.option(
    "--scene",
    required=True,
    metavar="S",
    help="A built-in scene (sphere, torus, spheres, teapot, knot), a model of the shared mesh "
    "folder where present (bunny, suzanne, spot, teapot-mesh), or a mesh file (OBJ, PLY, STL, "
    "GLB).",
)
_view_options = [
    click.option("--view", "view_text", default=None, metavar="X,Y,Z",
                 help="View direction, from the scene's centre towards the eye "
                 "(default: the scene's own)."),
    click.option("--crease-angle", "crease_text", default=None, metavar="DEGREES",
                 help="For mesh files without normals: edges sharper than this stay sharp "
                 "(0 to 180; 60 by default)."),
    click.option("--light", "light_texts", multiple=True, metavar="X,Y,Z",
                 help="A white directional light from this direction (repeatable); "
                 "replaces the default lights."),
]


def _with_view_options(command):
    for option in reversed(_view_options):
        command = option(command)
    return command


def parse_view_options(view_text, crease_text, light_texts) -> dict:
    """``load_scene`` keywords from ``--view``, ``--crease-angle`` and ``--light``."""
    from .render import Light

    keywords: dict = {}
    if view_text is not None:
        keywords["view_direction"] = parse_direction(view_text, "--view")
    if crease_text is not None:
        keywords["crease_angle"] = parse_crease_angle(crease_text)
    if light_texts:
        keywords["lights"] = [
            Light.directional(parse_direction(text, "--light")) for text in light_texts
        ]
    return keywords


def load_cli_scene(scene_text: str, keywords: dict):
    """The scene of ``--scene`` with the view options applied."""
    import numpy as np

    from .render import load_scene

    scene = load_scene(scene_text, **keywords)
    view = keywords.get("view_direction")
    if view is not None and scene.camera is None:
        view, up = np.asarray(view, dtype=float), np.asarray(scene.up, dtype=float)
        if np.linalg.norm(np.cross(view / np.linalg.norm(view), up)) < 1e-9:
            raise ArgumentError(
                f"--view {','.join(f'{v:g}' for v in view)} is parallel to the scene's up "
                f"direction {tuple(float(u) for u in up)}: the picture would have no up"
            )
    return scene


_shading_options = [
    click.option("--shading", type=click.Choice(["phong", "gouraud", "flat"]), default="phong",
                 show_default=True, help="Per-pixel normals (phong), per-vertex colour, or flat."),
    click.option("--lobe", type=click.Choice(["blinn", "phong"]), default="blinn",
                 show_default=True, help="t = N.H (blinn) or t = R.V (phong)."),
    click.option("--normalize", is_flag=True, help="Energy-normalize the highlight."),
]


def _with_shading_options(command):
    for option in reversed(_shading_options):
        command = option(command)
    return command


@cli.command("render")
@_scene_option
@click.option("--method", "method_name", default="pow2-schlick", show_default=True,
              metavar="M", help="A method name.")
@click.option("--n", "n_text", default="64", show_default=True, metavar="N",
              help="Exponent of every material without its own.")
@click.option("--size", "size_text", default="640x480", show_default=True, metavar="WxH")
@click.option("--out", "out_path", required=True,
              type=click.Path(dir_okay=False, path_type=Path), help="The PNG file to write.")
@_with_shading_options
@_with_view_options
@click.option("--cull", is_flag=True, help="Cull back faces.")
@click.option("--backend", type=click.Choice(["software", "gl"]), default="software",
              show_default=True, help="specshade's rasterizer or OpenGL (EGL, no display).")
@_option_option
def render_command(scene, method_name, n_text, size_text, out_path, shading, lobe, normalize,
                   view_text, crease_text, light_texts, cull, backend, option_pairs) -> None:
    """Render a scene with one lobe method and write a PNG."""
    record = _method(method_name)
    n = parse_exponent(n_text)
    size = parse_size(size_text)
    options = parse_options(option_pairs)
    scene_keywords = parse_view_options(view_text, crease_text, light_texts)
    check_method_arguments(record, n, options)
    from .lobes import prepare
    from .render import render, validate_size

    validate_size(size)
    prepare(record.name, n, **options)  # the options' values, before the scene is loaded
    check_writable_file(out_path)
    scene = load_cli_scene(scene, scene_keywords)
    result = render(scene, record.name, n, size=size, shading=shading, lobe=lobe,
                    normalize=normalize, cull_back_faces=cull, backend=backend, **options)
    written = result.save_png(out_path)
    click.echo(f"wrote {written} ({size[0]}x{size[1]}, {record.name}, n = {_number(n)})")


@cli.command("compare")
@_scene_option
@click.option("--methods", "methods_text", required=True, metavar="M1,M2",
              help="Method names, or 'all'; each is compared with exact.")
@click.option("--n", "n_text", default="64", show_default=True, metavar="N")
@click.option("--size", "size_text", default="480x360", show_default=True, metavar="WxH")
@click.option("--out", "out_dir", required=True, type=click.Path(file_okay=False, path_type=Path),
              help="Folder for contact_sheet.png and metrics.json.")
@_with_shading_options
@_with_view_options
@click.option("--save-images", is_flag=True, help="Also write each method's image.")
@_json_option
def compare_command(scene, methods_text, n_text, size_text, out_dir, shading, lobe, normalize,
                    view_text, crease_text, light_texts, save_images, as_json) -> None:
    """Compare methods as pictures: each image beside its difference from exact."""
    from .render import compare

    records = parse_method_list(methods_text)
    n = parse_exponent(n_text)
    size = parse_size(size_text)
    scene_keywords = parse_view_options(view_text, crease_text, light_texts)
    for record in records:
        check_method_arguments(record, n, {})
    check_writable_directory(out_dir)
    scene = load_cli_scene(scene, scene_keywords)
    report = compare(scene, [record.name for record in records], n, out_dir, size=size,
                     shading=shading, lobe=lobe, normalize=normalize, save_images=save_images)
    if as_json:
        _echo_json(report)
        return
    table = Table(title=f"{report['scene']}: each method against exact, n = {_number(n)}")
    table.add_column("method", no_wrap=True, min_width=14)
    for column in ("max abs", "mean abs", "PSNR dB", "SSIM", "> 1/255"):
        table.add_column(column, justify="right")
    for name, metrics in report["methods"].items():
        psnr = metrics.get("psnr")
        table.add_row(
            Text(name),
            f"{metrics['max_abs_error']:.4g}",
            f"{metrics['mean_abs_error']:.3g}",
            "inf" if psnr is None else f"{psnr:.1f}",
            f"{metrics['ssim']:.4f}",
            f"{100 * metrics['share_off_by_more_than_1_255']:.2f} %",
        )
    _stdout().print(table)
    click.echo(f"wrote {out_dir / 'contact_sheet.png'} and {out_dir / 'metrics.json'}")


def shader_arguments(language, version, method_name, n_text, uniform, option_pairs, out_path):
    """The checked ``(record, n, options)`` of a shader command (``n`` is ``None`` with
    ``--uniform``), every argument refused before any code is made."""
    from .codegen.emit import language_for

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


@cli.command("glsl")
@click.option("--method", "method_name", required=True, metavar="M", help="A method name.")
@click.option("--n", "n_text", default=None, metavar="N",
              help="The exponent to bake in (not with --uniform).")
@click.option("--uniform", is_flag=True,
              help="A variant spec_lobe(float t, float n) that takes n at run time.")
@click.option("--precision", type=click.Choice(["highp", "mediump"]), default=None,
              help="Precision qualifiers (none by default).")
@click.option("--one-minus-t", "one_minus_t", type=click.Choice(["direct", "cross"]),
              default="direct", show_default=True,
              help="'cross' also prints spec_lobe_nh(N, H) with 1 - N.H = |NxH|^2/(1 + N.H).")
@click.option("--arccos", type=click.Choice(["polynomial", "builtin"]), default="polynomial",
              show_default=True, help="How methods in the angle compute it.")
@click.option("--version", "version", default="330", show_default=True, metavar="V",
              help="The GLSL version: 100, '300 es', 330 or 450.")
@click.option("--out", "out_path", type=click.Path(dir_okay=False, path_type=Path),
              default=None, help="Write the code here (and a lut's tables beside it, .npy).")
@_option_option
def glsl_command(method_name, n_text, uniform, precision, one_minus_t, arccos, version,
                 out_path, option_pairs) -> None:
    """Print METHOD as a self-contained GLSL function float spec_lobe(float t)."""
    from .glsl import export_lobe

    record, n, options = shader_arguments("glsl", version, method_name, n_text, uniform,
                                          option_pairs, out_path)
    lobe = export_lobe(record.name, n, uniform=uniform, precision=precision,
                       one_minus_t=one_minus_t, arccos=arccos, version=version, **options)
    if out_path is None:
        if lobe.textures:
            raise ArgumentError(f"method {record.name!r} needs a table: give --out FILE so "
                                "that it can be written beside the code")
        click.echo(lobe.code, nl=not lobe.code.endswith("\n"))
        return
    import numpy as np

    # Everything is computed: check every path, then write all the files or none.
    files = {out_path: lobe.code.encode("utf-8")}
    for sampler, table in lobe.textures.items():
        table_path = out_path.with_name(f"{out_path.stem}.{sampler}.npy")
        check_writable_file(table_path)
        files[table_path] = lambda file, table=table: np.save(file, table)
    _files.write_together(files.items())
    click.echo("wrote " + ", ".join(str(path) for path in files))


@cli.command("shader")
@click.option("--lang", "language", default=None, metavar="L",
              help="c, glsl, hlsl, msl (metal) or wgsl.")
@click.option("--target", "target", default=None, metavar="T",
              help="three: an onBeforeCompile patch of three.js's MeshPhongMaterial "
                   "(JavaScript), instead of --lang.")
@click.option("--method", "method_name", required=True, metavar="M", help="A method name.")
@click.option("--n", "n_text", default=None, metavar="N",
              help="The exponent to bake in (not with --uniform).")
@click.option("--uniform", is_flag=True,
              help="spec_lobe(t, n) with the exponent a run-time argument.")
@click.option("--version", "version", default=None, metavar="V",
              help="The language version (GLSL: 100, '300 es', 330, 450; HLSL: 5_0, 6_0).")
@click.option("--fma", is_flag=True, help="Fuse a*b + c into fma (mad in HLSL).")
@click.option("--out", "out_path", type=click.Path(dir_okay=False, path_type=Path),
              default=None, help="Write the code here instead of printing it.")
@_option_option
def shader_command(language, target, method_name, n_text, uniform, version, fma, out_path,
                   option_pairs) -> None:
    """Print METHOD as a function spec_lobe in a shader language, traced from its formula."""
    from .codegen import shader_source
    from .codegen.three import TARGETS, three_patch

    if target is not None:
        try:
            validate_choice(target, TARGETS, "--target", ignore_case=True)
        except ValueError as error:
            raise ArgumentError(str(error)) from None
        if language is not None or version is not None or fma:
            raise ArgumentError("--target three writes JavaScript with GLSL ES 3.00 inside: "
                                "give it without --lang, --version and --fma")
        if uniform:
            raise ArgumentError("--target three bakes the exponent into the lobe and the "
                                "material's shininess: give --n N, not --uniform")
        record, n, options = shader_arguments("glsl", "300 es", method_name, n_text, uniform,
                                              option_pairs, out_path)
        code = three_patch(record.name, n, **options)
    else:
        if language is None:
            raise ArgumentError("give --lang (c, glsl, hlsl, msl or wgsl) or --target three")
        record, n, options = shader_arguments(language, version, method_name, n_text, uniform,
                                              option_pairs, out_path)
        code = shader_source(record.name, n, language=language, version=version, fma=fma,
                             uniform=uniform, **options)
    if out_path is None:
        click.echo(code, nl=not code.endswith("\n"))
        return
    click.echo(f"wrote {_files.write_text(out_path, code)}")


@cli.command("bench")
@click.option("--quick", is_flag=True, help="2**20 values and 3 repeats instead of 2**24 and 7.")
@click.option(
    "--json",
    "json_path",
    type=click.Path(dir_okay=False, path_type=Path),
    default=None,
    help="Also write the full result as JSON to this file.",
)
@click.option(
    "--size",
    type=click.IntRange(1, 1 << 28),
    default=None,
    help="Number of values per kernel run (overrides --quick's size), for quick checks.",
)
@click.option("--frames/--no-frames", default=True, show_default=True,
              help="Also time whole frames of the renderer (teapot and knot).")
@click.option("--frame-size", "frame_size_text", default="1920x1080", show_default=True,
              metavar="WxH", help="Frame size of the frame benchmark.")
def bench_command(quick: bool, json_path: Path | None, size: int | None, frames: bool,
                  frame_size_text: str) -> None:
    """Time every method's numpy and compiled paths beside numpy.power and the copy floor,
    and whole frames of the renderer."""
    from .bench import run_benchmark, write_json
    from .render import validate_size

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

        result = run_benchmark(quick=quick, size=size, frames=frames, frame_size=frame_size,
                               progress=report)
    _stdout().print(_bench_table(result["kernels"]))
    if "frames" in result:
        _stdout().print(_frames_table(result["frames"]))
    if json_path is not None:
        click.echo(f"wrote {write_json(result, json_path)}")


def _frames_table(frames: dict) -> Table:
    width, height = frames["size"]
    table = Table(title=f"frame time, {width}x{height}, n = {_number(frames['n'])}, median of "
                  f"{frames['repeats']}")
    table.add_column("scene", no_wrap=True)
    table.add_column("method", no_wrap=True, min_width=14)
    table.add_column("backend", no_wrap=True)
    for column in ("ms", "min..max ms", "Mpixel/s", "x exact", "software / GL"):
        table.add_column(column, justify="right")
    for record in frames["records"]:
        speedup = record.get("speedup_vs_exact")
        versus_gl = record.get("software_vs_gl")
        table.add_row(
            record["scene"], record["method"], record["backend"],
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
        if gl else None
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
    columns = ("n", "numpy", "compiled", "x numpy.power", "of copy floor", "max rel. error",
               "specular / kernel", "out= / kernel", "numba/C")
    for column in columns:
        table.add_column(column, justify="right")
    for n, baseline in kernels["baselines"].items():
        for name, key in (("numpy.power", "numpy_power"), ("compiled pow", "compiled_pow"),
                          ("compiled copy", "copy")):
            table.add_row(f"[dim]{name}[/dim]", n, "", f"{baseline[key]['mvalues_per_s']:.0f}",
                          *[""] * (len(columns) - 3))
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
        + (f"numba kernel over the C export compiled by {native['compiler']} "
           f"{native['flags']} (throughput ratio; 'differs' where its result is not numpy's)"
           if not native.get("reason") else f"C export is not measured: {native['reason']}")
    )
    return table


from .cli_best import best_command  # noqa: E402  (a command of its own module)

cli.add_command(best_command)

# --------------------------------------------------------------------------- entry point


def _one_line(message: str) -> str:
    return " ".join(line.strip() for line in str(message).splitlines() if line.strip())


def _fail(message: str, code: int) -> int:
    click.echo(f"{PROG}: error: {_one_line(message)}", err=True)
    return code


def main(argv: list[str] | None = None) -> int:
    """Run the command line on ``argv`` (default: ``sys.argv[1:]``); return the exit status."""
    try:
        result = cli.main(args=argv, prog_name=PROG, standalone_mode=False)
    except click.exceptions.NoArgsIsHelpError as error:
        click.echo(error.ctx.get_help() if error.ctx is not None else "")
        return 0
    except click.UsageError as error:
        message = error.format_message()
        if error.ctx is not None and not isinstance(error, ArgumentError):
            message = f"{_one_line(message)} (see '{error.ctx.command_path} --help')"
        return _fail(message, error.exit_code)
    except click.ClickException as error:
        return _fail(error.format_message(), error.exit_code)
    except click.exceptions.Abort:
        return _fail("aborted", 1)
    except OSError as error:
        if error.filename is not None and error.strerror:
            return _fail(f"{error.strerror}: '{error.filename}'", 1)
        return _fail(str(error) or type(error).__name__, 1)
    except (ValueError, RuntimeError) as error:
        return _fail(str(error) or type(error).__name__, 1)
    return result if isinstance(result, int) else 0


if __name__ == "__main__":
    sys.exit(main())
