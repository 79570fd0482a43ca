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

import signal
import sys
import threading

import click

from .._version import __version__
from .best import best_command
from .common import PROG, ArgumentError
from .methods import errors_command, fit_command, methods_command, tables_command
from .render import compare_command, render_command
from .report import bench_command, report_command
from .shaders import glsl_command, shader_command


@click.group(context_settings={"help_option_names": ["-h", "--help"]})
@click.version_option(__version__, prog_name=PROG, message="%(prog)s %(version)s")
def cli() -> None:
    """Fast, measured approximations of the Blinn/Phong specular lobe t**n."""


for _command in (
    methods_command,
    fit_command,
    errors_command,
    tables_command,
    report_command,
    render_command,
    compare_command,
    glsl_command,
    shader_command,
    bench_command,
    best_command,
):
    cli.add_command(_command)

# --------------------------------------------------------------------------- entry point


def _one_line(message: str) -> str:
    return " ".join(line.strip() for line in str(message).splitlines() if line.strip())


def _fail(message: str, code: int) -> int:
    click.echo(f"{PROG}: error: {_one_line(message)}", err=True)
    return code


# The exit status after SIGTERM, as a shell reports a process the signal ended.
TERMINATED_STATUS = 128 + signal.SIGTERM


def _on_terminate(signum, frame) -> None:
    """SIGTERM ends a command as Ctrl-C does: the KeyboardInterrupt unwinds it, so that
    joblib stops its worker processes and no file is left half written."""
    _on_terminate.received = True  # type: ignore[attr-defined]
    raise KeyboardInterrupt


def main(argv: list[str] | None = None) -> int:
    """Run the command line on ``argv`` (default: ``sys.argv[1:]``); return the exit status.

    SIGTERM is handled as SIGINT is (the workers of a parallel run are stopped) and ends
    with status 143."""
    _on_terminate.received = False  # type: ignore[attr-defined]
    if threading.current_thread() is not threading.main_thread():
        return _main(argv)
    previous = signal.signal(signal.SIGTERM, _on_terminate)
    try:
        return _main(argv)
    finally:
        signal.signal(signal.SIGTERM, previous)


def _main(argv: list[str] | None) -> int:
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
    except (click.exceptions.Abort, KeyboardInterrupt):
        if getattr(_on_terminate, "received", False):
            return _fail("terminated", TERMINATED_STATUS)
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
