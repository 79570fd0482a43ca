"""``specshade bench``: speed next to its peers and its limits, measured in one run."""

from __future__ import annotations

from pathlib import Path

from .. import _files
from ..lobes import method_names
from .frames import frame_benchmark
from .kernels import DEFAULT_SIZE, QUICK_SIZE, kernel_benchmark, machine_description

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
    """
    if size is None:
        size = QUICK_SIZE if quick else DEFAULT_SIZE
    if repeats is None:
        repeats = 3 if quick else 7
    result = {"kernels": kernel_benchmark(size=size, repeats=repeats, progress=progress)}
    if frames:
        kwargs = {} if frame_size is None else {"size": frame_size}
        if not quick:
            kwargs["methods"] = tuple(method_names())
        result["frames"] = frame_benchmark(repeats=3 if quick else 5, progress=progress, **kwargs)
    return result


def write_json(result: dict, path) -> Path:
    """Write the benchmark's result as JSON, atomically (:mod:`specshade._files`)."""
    return _files.write_json(path, result, indent=2)
