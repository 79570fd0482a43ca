"""``specshade bench``: speed next to its peers and its limits, measured in one run."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from .. import _files
from ..lobes import method_names
from ..render import validate_size
from .frames import DEFAULT_FRAME_SIZE, frame_benchmark
from .kernels import DEFAULT_SIZE, QUICK_SIZE, check_count, kernel_benchmark, machine_description

__all__ = [
    "DEFAULT_SIZE",
    "frame_benchmark",
    "QUICK_SIZE",
    "kernel_benchmark",
    "machine_description",
    "run_benchmark",
    "write_json",
]


def run_benchmark(
    quick: bool = False,
    size: int | None = None,
    repeats: int | None = None,
    frames: bool = True,
    frame_size=None,
    progress=None,
) -> dict:
    """The whole benchmark, in one run: kernels, then frames.

    ``quick`` uses 2**20 values and 3 repeats for the kernels (2**24 and 7 otherwise), and
    3 frames per case of ``exact`` and ``pow2-schlick``; the full run times 5 frames of every
    method. Frames are 1920x1080 unless ``frame_size`` says otherwise.

    Every argument is checked before anything is timed: a bad ``frame_size`` fails at once,
    not after the kernels.

    Parameters
    ----------
    quick : bool, default False
        The short run (see above).
    size : int, optional
        Values per kernel call, a positive integer; ``None``: 2**20 quick, 2**24 otherwise.
    repeats : int, optional
        Timed rounds per kernel measurement, a positive integer; ``None``: 3 quick, 7
        otherwise.
    frames : bool, default True
        Also time whole frames (:func:`frame_benchmark`).
    frame_size : pair of int, optional
        ``(width, height)`` of the frames; ``None`` gives 1920x1080.
    progress : callable, optional
        ``progress(step, done, total)``, called after each measurement of each part.

    Returns
    -------
    dict
        ``"kernels"``: the result of :func:`kernel_benchmark`; with ``frames``, also
        ``"frames"``: the result of :func:`frame_benchmark`.

    Raises
    ------
    ValueError
        For a ``quick`` or ``frames`` that is not a bool, a ``size`` or ``repeats`` that is
        not a positive integer, a bad ``frame_size`` or a ``progress`` that is not callable.
    RuntimeError
        Where numba is not installed (the kernels' compiled path needs it).
    """
    for name, flag in (("quick", quick), ("frames", frames)):
        if not isinstance(flag, (bool, np.bool_)):
            raise ValueError(f"{name} = {flag!r} must be True or False")
    if size is None:
        size = QUICK_SIZE if quick else DEFAULT_SIZE
    size = check_count("size", size)
    repeats = check_count("repeats", (3 if quick else 7) if repeats is None else repeats)
    frame_size = validate_size(DEFAULT_FRAME_SIZE if frame_size is None else frame_size)
    if progress is not None and not callable(progress):
        raise ValueError(f"progress = {progress!r} must be callable")
    result = {"kernels": kernel_benchmark(size=size, repeats=repeats, progress=progress)}
    if frames:
        kwargs = {"size": frame_size}
        if not quick:
            kwargs["methods"] = tuple(method_names())
        result["frames"] = frame_benchmark(repeats=3 if quick else 5, progress=progress, **kwargs)
    return result


def write_json(result: dict, path) -> Path:
    """Write the benchmark's result as JSON, atomically (:mod:`specshade._files`).

    Parameters
    ----------
    result : dict
        A result of :func:`run_benchmark` (or of either part), JSON-serializable.
    path : path-like
        The file to write, indented by 2; replaced whole or not at all.

    Returns
    -------
    pathlib.Path
        The path written.
    """
    return _files.write_json(path, result, indent=2)
