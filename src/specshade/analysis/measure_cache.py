"""Independent measurements run in parallel through joblib, and kept on disk between runs.

:func:`measure_all` calls one module-level function on many argument tuples, spreads the
calls over the cores (:class:`joblib.Parallel`) and, given a cache file, keeps each result
under its arguments there. The file is stamped with a fingerprint of the code that the
results depend on (:func:`code_fingerprint`: the specshade version and the text of the
lobes, the fitters, the operation counter and the measuring function's module); a file
with another stamp is ignored, so that a changed fitter is never read from an old cache.
"""

from __future__ import annotations

import hashlib
import inspect
import json
from collections.abc import Callable, Sequence
from importlib import resources
from pathlib import Path

from .._files import write_json
from .._json import dumps, jsonable
from .._version import __version__

__all__ = ["code_fingerprint", "measure_all"]

# The packages and modules whose code decides what a fit or an error measurement gives.
_FINGERPRINTED = (
    "forms",
    "fitting",
    "lobes",
    "selection",
    "_ops.py",
    "defaults.py",
    "analysis/opcount.py",
)


def code_fingerprint(function: Callable | None = None) -> str:
    """A hex digest of the specshade version and of the code that fits and measures lobes.

    Parameters
    ----------
    function
        A measuring function whose module's text is taken in too, or ``None``.

    Returns
    -------
    str
        The SHA-256 of the version and of the bytes of every file of the forms, fitting,
        lobes and selection packages (the shipped tables included), ``_ops.py``, ``defaults.py``,
        ``analysis/opcount.py`` and the module of ``function``.

    Examples
    --------
    >>> len(code_fingerprint())
    64
    """
    root = resources.files("specshade")
    digest = hashlib.sha256(__version__.encode())
    try:
        source = inspect.getsourcefile(function) if function is not None else None
    except TypeError:  # a built-in function has no source file
        source = None
    entries = [_package_entry(root, name) for name in _FINGERPRINTED]
    for entry in entries + ([Path(source)] if source else []):
        for file in _files_below(entry):
            if file.name.endswith((".py", ".json")):
                digest.update(file.name.encode())
                digest.update(file.read_bytes())
    return digest.hexdigest()


def _package_entry(root, name: str):
    entry = root
    for part in name.split("/"):
        entry = entry.joinpath(part)
    return entry


def _files_below(entry) -> list:
    """The files at or below ``entry`` (a path or a package resource), sorted by name."""
    if entry.is_file():
        return [entry]
    if not entry.is_dir():
        return []
    found = []
    for child in sorted(entry.iterdir(), key=lambda item: item.name):
        found.extend(_files_below(child))
    return found


def _read_cache(path: Path | None, fingerprint: str) -> dict:
    if path is None or not path.is_file():
        return {}
    try:
        stored = json.loads(path.read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return {}
    if not isinstance(stored, dict) or stored.get("fingerprint") != fingerprint:
        return {}
    entries = stored.get("entries")
    return entries if isinstance(entries, dict) else {}


def measure_all(
    function: Callable,
    arguments: Sequence[tuple],
    cache: Path | str | None = None,
    jobs: int | None = None,
) -> list:
    """``[function(*a) for a in arguments]``, in parallel, with results kept in ``cache``.

    Parameters
    ----------
    function
        A module-level function (joblib sends it to worker processes) of JSON-serializable
        arguments, returning a JSON-serializable result.
    arguments
        One tuple of arguments per call.
    cache
        A JSON file: results found there (under the same :func:`code_fingerprint`) are not
        computed again, and the new ones are added. ``None``: no cache.
    jobs
        Worker processes, as joblib's ``n_jobs`` (``None``: one per core; 1: in this process).

    Returns
    -------
    list
        The results, in the order of ``arguments``, as JSON gives them back (tuples become
        lists).

    Examples
    --------
    >>> measure_all(pow, [(2, 3), (3, 2)], jobs=1)
    [8, 9]
    """
    from joblib import Parallel, delayed

    fingerprint = code_fingerprint(function)
    path = None if cache is None else Path(cache)
    entries = _read_cache(path, fingerprint)
    name = f"{function.__module__}.{function.__qualname__}"
    keys = [dumps([name, list(item)], indent=None) for item in arguments]
    missing = [index for index, key in enumerate(keys) if key not in entries]
    if missing:
        computed = Parallel(n_jobs=-1 if jobs is None else jobs)(
            delayed(function)(*arguments[index]) for index in missing
        )
        for index, result in zip(missing, computed, strict=True):
            entries[keys[index]] = jsonable(result)
        if path is not None:
            write_json(path, {"fingerprint": fingerprint, "entries": entries})
    return [entries[key] for key in keys]
