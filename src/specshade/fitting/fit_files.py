"""Fits on demand kept on disk, so that another process (a second run, a parallel worker,
the command line) reads a fit instead of making it again.

A fit on demand takes seconds (:func:`specshade.fitting.families.fit_family`); its result
depends only on its arguments and on the code and shipped tables that made it. Each is kept
as one small JSON file in ``$SPECSHADE_CACHE_DIR/fits`` (else
``$XDG_CACHE_HOME/specshade/fits``, else ``~/.cache/specshade/fits``;
``SPECSHADE_CACHE_DIR=""`` turns the disk cache off, as for the kernels of
:mod:`specshade._kernel_files`), named by the hash of its arguments and of a fingerprint of
specshade's code and shipped tables, and holding both, so a file is only ever read back for
the very case and code that wrote it.

A file is trusted only as far as it checks out: it must be a regular file of JSON holding
the same case and fingerprint, and every number a fit needs, of the right kind and finite.
Anything else (a truncated or edited file, one copied under another name, a directory, FIFO
or link at its path) is passed over and the fit is made again; a regular file is then
replaced, anything else left alone. Where the folder cannot be written the fit is simply
not kept. Deleting the folder is always safe.
"""

from __future__ import annotations

import functools
import hashlib
import json
import math
import os
import stat
from importlib import resources
from pathlib import Path

from .._files import write_json
from .._kernel_files import cache_root, code_fingerprint

__all__ = ["fit_folder", "fits_fingerprint", "load_fit", "store_fit"]

_FIELDS = ("coefficients", "cut", "error", "absolute_error", "bound", "least_bound")


def fit_folder() -> Path | None:
    """The folder of kept fits, or ``None`` where the disk cache is off."""
    root = cache_root()
    return None if root is None else root / "fits"


@functools.cache
def fits_fingerprint() -> str:
    """SHA-256 of the code fingerprint (:func:`specshade._kernel_files.code_fingerprint`)
    and of the shipped tables a fit on demand may start from."""
    digest = hashlib.sha256(code_fingerprint().encode())
    data = resources.files("specshade.fitting").joinpath("data")
    for entry in sorted(data.iterdir(), key=lambda item: item.name):
        if entry.is_file() and entry.name.endswith(".json"):
            digest.update(entry.name.encode())
            digest.update(entry.read_bytes())
    return digest.hexdigest()


def _case(kind: str, arguments: tuple) -> str:
    return json.dumps([kind, fits_fingerprint(), repr(arguments)])


def _path(folder: Path, case: str) -> Path:
    return folder / f"{hashlib.sha256(case.encode()).hexdigest()[:32]}.json"


def _number(value, positive: bool = False) -> bool:
    return (
        isinstance(value, (int, float))
        and not isinstance(value, bool)
        and math.isfinite(value)
        and (value > 0 or not positive)
    )


def _valid(record, case: str, size: int) -> bool:
    """Whether ``record`` is a kept fit of ``case`` with ``size`` coefficients."""
    if not isinstance(record, dict) or record.get("case") != case:
        return False
    if not all(name in record for name in _FIELDS):
        return False
    coefficients = record["coefficients"]
    if not isinstance(coefficients, list) or len(coefficients) != size:
        return False
    if not all(_number(c) for c in coefficients):
        return False
    if not all(_number(record[name]) for name in ("cut", "error", "absolute_error")):
        return False
    display = record.get("display_error")
    return (
        all(record[name] is None or _number(record[name], True) for name in _FIELDS[4:])
        and (display is None or _number(display))
        and record["error"] >= 0
        and record["absolute_error"] >= 0
    )


def load_fit(kind: str, arguments: tuple, size: int) -> dict | None:
    """The kept record of the fit ``kind`` of ``arguments`` with ``size`` coefficients, or
    ``None`` where there is none to trust (see the module notes)."""
    folder = fit_folder()
    if folder is None:
        return None
    case = _case(kind, arguments)
    path = _path(folder, case)
    try:
        if not stat.S_ISREG(os.lstat(path).st_mode):
            return None
        record = json.loads(path.read_text(encoding="utf-8"))
    except (OSError, UnicodeError, ValueError, RecursionError):
        return None
    return record if _valid(record, case, size) else None


def store_fit(kind: str, arguments: tuple, record: dict) -> None:
    """Keep ``record`` (the fields of a fit) for the fit ``kind`` of ``arguments``; nothing
    where the disk cache is off, its folder cannot be written, or something other than a
    regular file is at the path."""
    folder = fit_folder()
    if folder is None:
        return
    case = _case(kind, arguments)
    path = _path(folder, case)
    try:
        mode = os.lstat(path).st_mode
    except FileNotFoundError:
        mode = None
    except OSError:
        return
    if mode is not None and not stat.S_ISREG(mode):
        return
    try:
        write_json(path, {"case": case, **record}, indent=None)
    except (OSError, ValueError):
        return
