"""What every ``specshade`` command shares: argument parsers, checks, output helpers."""

from __future__ import annotations

import functools
import math
import re
from pathlib import Path

import click
from rich.console import Console
from rich.progress import (
    BarColumn,
    MofNCompleteColumn,
    Progress,
    TextColumn,
    TimeElapsedColumn,
)

from .. import _files
from .._json import dumps
from .._validation import validate_epicenter, validate_exponent
from ..defaults import EPICENTER
from ..lobes import LobeMethod, get_method, method_names
from ..render.pipeline import MAX_IMAGE_SIDE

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
    try:
        record.check_option_names(options)
    except ValueError as error:
        raise ArgumentError(str(error)) from None


def parse_method_arguments(method_name: str, n_text: str, option_pairs) -> tuple:
    """``(record, n, options)`` from ``--method``, ``--n`` and ``--option``, checked together
    (:func:`check_method_arguments`)."""
    record = _method(method_name)
    n = parse_exponent(n_text)
    options = parse_options(option_pairs)
    check_method_arguments(record, n, options)
    return record, n, options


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
    help="A method option (repeatable), e.g. --option squarings=3; see 'specshade methods'.",
)
_epicenter_option = click.option(
    "--epicenter",
    type=float,
    default=EPICENTER,
    show_default=True,
    help="Lower bound y_e of the epicenter t**n >= y_e, where the relative error is measured.",
)


def parse_max_abs(text: str):
    """``--max-abs``: a number in (0, 1], ``K/255`` (K 8-bit steps) or ``none``.

    Examples
    --------
    >>> parse_max_abs("0.002"), parse_max_abs("0.5/255") == 0.5 / 255, parse_max_abs("none")
    (0.002, True, None)
    """
    stripped = str(text).strip().lower()
    if stripped == "none":
        return None
    steps, slash, scale = stripped.partition("/")
    try:
        value = float(steps) / (float(scale) if slash else 1.0)
    except (ValueError, ZeroDivisionError):
        value = math.nan
    if not (0.0 < value <= 1.0):  # also refuses nan
        raise ArgumentError(
            f"--max-abs {_abbreviated(str(text))}: give a number in (0, 1], K/255 (K 8-bit "
            "steps) or none"
        )
    return value


_max_abs_option = click.option(
    "--max-abs",
    "max_abs",
    default="1/255",
    show_default=True,
    metavar="E",
    help="Relative criterion: the fit holds |f - t**n| <= E on all of [0, 1] (a number, K/255 "
    "or none).",
)
_json_option = click.option(
    "--json", "as_json", is_flag=True, help="Print JSON instead of a table."
)


def path_option(flag: str, name: str, help: str, folder: bool = False, **attributes):
    """A ``click`` option for a path a command writes: a file, or with ``folder`` a folder
    (``attributes``: ``required``, ``default``, ...)."""
    kind = click.Path(file_okay=not folder, dir_okay=folder, path_type=Path)
    return click.option(flag, name, type=kind, help=help, **attributes)


def choice_option(flag: str, choices, default, help: str):
    """A ``click`` option that takes one of the library's ``choices``, ``default`` shown."""
    return click.option(
        flag, type=click.Choice(choices), default=default, show_default=True, help=help
    )


def option_group(options, keyword: str, combine):
    """A decorator that adds the ``click`` ``options`` to a command and hands the command,
    instead of their values, the one argument ``keyword=combine(**values)``."""

    def probe():  # the options' parameter names, as click derives them
        pass

    for option in options:
        probe = option(probe)
    names = [parameter.name for parameter in probe.__click_params__]  # type: ignore[attr-defined]

    def decorate(command):
        @functools.wraps(command)
        def with_group(*arguments, **values):
            group = {name: values.pop(name) for name in names}
            return command(*arguments, **{keyword: combine(**group)}, **values)

        for option in reversed(options):
            with_group = option(with_group)
        return with_group

    return decorate


_SIZE = re.compile(r"\s*(\d+)\s*[xX]\s*(\d+)\s*")


def parse_size(text: str) -> tuple[int, int]:
    """``WxH`` (e.g. ``1920x1080``) as ``(width, height)``.

    >>> parse_size("640x480")
    (640, 480)
    """
    match = _SIZE.fullmatch(text)
    if match is None:
        raise ArgumentError(f"size {text!r} is not of the form WxH, e.g. 640x480")

    sides = []
    for name, digits in (("width", match.group(1)), ("height", match.group(2))):
        digits = digits.lstrip("0") or "0"
        if len(digits) > 9:  # far beyond any image side, and beyond int()'s digit limit
            raise ArgumentError(
                f"image {name} of {len(digits)} digits is outside [1, {MAX_IMAGE_SIDE}] pixels"
            )
        sides.append(int(digits))
    return sides[0], sides[1]
