r"""The native anchor of the kernel benchmark: each lobe as C, compiled with OpenMP.

For a method and ``n``, the C export of :func:`specshade.shader_source` (the function
``spec_lobe``, numpy's float32 operations in numpy's order) is wrapped in a loop

.. code-block:: c

    void lobe_all(const float *t, float *y, long n)
    {
    #pragma omp parallel for simd schedule(static)
        for (long i = 0; i < n; ++i) y[i] = spec_lobe(t[i]);
    }

compiled by the system C compiler (``$CC``, else ``cc``) with :data:`FLAGS` into a shared
library and called through :mod:`ctypes` on the same float32 array and output as the numba
kernel. That is what a C programmer would write for the same lobe, and the numba kernel is
measured against it.

``-ffp-contract=off -fno-fast-math`` keep the C code on numpy's float32 path: its result is
bit for bit numpy's for every method without a transcendental function. The others call the C
library's ``powf``, ``acosf`` and ``cosf``, which may differ from numpy's in the last bits
(:data:`TRANSCENDENTAL_BOUND`).

Libraries are built once per compiler, method, ``n`` and options, into one temporary folder
that lives as long as the process. Where no C compiler or no OpenMP is found,
:func:`native_lobe` raises :class:`NativeUnavailable`, whose message says why; the benchmark
then leaves its native column out and records that reason.
"""

from __future__ import annotations

import ctypes
import hashlib
import os
import shlex
import shutil
import subprocess
import tempfile
import threading
from dataclasses import dataclass

import numpy as np

from ..codegen import shader_source

FLAGS = (
    "-O3",
    "-march=native",
    "-fopenmp",
    "-ffp-contract=off",
    "-fno-fast-math",
    "-shared",
    "-fPIC",
)
# glibc's powf, acosf and cosf against numpy's SIMD versions move the lobe by 1.7e-6 at
# most (see the C tests of specshade.codegen); the benchmark holds them to this.
TRANSCENDENTAL_BOUND = 1e-5
COMPILE_TIMEOUT = 120.0

_LOOP = """
#include <omp.h>

void lobe_all(const float *t, float *y, long n)
{
#pragma omp parallel for simd schedule(static)
    for (long i = 0; i < n; ++i)
        y[i] = spec_lobe(t[i]);
}

/* The same number of threads as the numba kernel it is compared with. */
void lobe_set_threads(int count)
{
    omp_set_num_threads(count);
}
"""

_PROBE = """
#include <omp.h>
int specshade_probe(void) { return omp_get_max_threads(); }
"""

_LOCK = threading.Lock()
_STATE: dict = {"folder": None, "probes": {}, "libraries": {}}


class NativeUnavailable(RuntimeError):
    """No native library can be built here; the message says why (no compiler, no OpenMP)."""


@dataclass(frozen=True)
class NativeLobe:
    """A compiled ``lobe_all`` for one method and ``n``."""

    method: str
    n: float
    compiler: str
    path: str
    library: ctypes.CDLL

    def evaluate(self, t: np.ndarray, out: np.ndarray) -> np.ndarray:
        """Write the lobe of the C-contiguous float32 array ``t`` into ``out`` (same size,
        float32, C-contiguous) and return ``out``."""
        for name, array in (("t", t), ("out", out)):
            if array.dtype != np.float32 or not array.flags.c_contiguous:
                raise ValueError(f"{name} must be a C-contiguous float32 array")
        if out.size != t.size or not out.flags.writeable:
            raise ValueError("out must be a writable array of t's size")
        self.library.lobe_all(t.ctypes.data, out.ctypes.data, t.size)
        return out

    def set_threads(self, count: int) -> None:
        """Run the loop on ``count`` OpenMP threads."""
        self.library.lobe_set_threads(int(count))


def compiler() -> list[str]:
    """The C compiler's command: ``$CC`` (split as a shell would) or ``cc``."""
    return shlex.split(os.environ.get("CC") or "cc") or ["cc"]


def _folder() -> str:
    if _STATE["folder"] is None:
        _STATE["folder"] = tempfile.TemporaryDirectory(prefix="specshade-native-")
    return _STATE["folder"].name


def _build(command: list[str], source: str, name: str) -> str:
    """Compile ``source`` into ``name``.so in the run's folder; return its path, or raise
    ``subprocess.CalledProcessError`` / ``OSError``."""
    folder = _folder()
    source_path = os.path.join(folder, f"{name}.c")
    library_path = os.path.join(folder, f"{name}.so")
    with open(source_path, "w", encoding="utf-8") as handle:
        handle.write(source)
    subprocess.run(
        [*command, *FLAGS, "-o", library_path, source_path, "-lm"],
        check=True,
        capture_output=True,
        text=True,
        timeout=COMPILE_TIMEOUT,
    )
    return library_path


def _first_error(error: subprocess.CalledProcessError) -> str:
    lines = [line.strip() for line in (error.stderr or "").splitlines() if line.strip()]
    errors = [line for line in lines if "error" in line.lower()]
    return (errors or lines or [f"exit status {error.returncode}"])[0]


def availability() -> str | None:
    """``None`` where a library with OpenMP can be built here, else the reason why not."""
    command = compiler()
    key = tuple(command)
    with _LOCK:
        if key in _STATE["probes"]:
            return _STATE["probes"][key]
        shown = " ".join(command)
        if shutil.which(command[0]) is None:
            reason = f"no C compiler: {shown!r} not found (set CC)"
        else:
            try:
                _build(command, _PROBE, "probe-" + _digest(shown))
                reason = None
            except subprocess.CalledProcessError as error:
                reason = (
                    f"{shown!r} cannot build an OpenMP library with "
                    f"{' '.join(FLAGS)}: {_first_error(error)}"
                )
            except (OSError, subprocess.TimeoutExpired) as error:
                reason = f"{shown!r} does not run: {error}"
        _STATE["probes"][key] = reason
        return reason


def _digest(text: str) -> str:
    return hashlib.sha256(text.encode("utf-8")).hexdigest()[:16]


def native_lobe(method: str, n, **options) -> NativeLobe:
    """The compiled ``lobe_all`` of ``method`` at ``n`` (built on first use, then cached).

    Raises :class:`NativeUnavailable` where no compiler or no OpenMP is found here, and
    ``ValueError`` for a bad method, ``n`` or option (as :func:`specshade.shader_source`).
    """
    source = shader_source(method, n, language="c", **options) + _LOOP
    reason = availability()
    if reason is not None:
        raise NativeUnavailable(reason)
    command = compiler()
    key = (tuple(command), method, n, tuple(sorted(options.items())))
    with _LOCK:
        lobe = _STATE["libraries"].get(key)
        if lobe is not None:
            return lobe
        try:
            path = _build(command, source, "lobe-" + _digest(" ".join(command) + source))
        except subprocess.CalledProcessError as error:
            raise RuntimeError(
                f"{' '.join(command)!r} failed on the C export of {method} at n = {n}: "
                f"{_first_error(error)}"
            ) from error
        library = ctypes.CDLL(path)
        library.lobe_all.argtypes = (ctypes.c_void_p, ctypes.c_void_p, ctypes.c_long)
        library.lobe_all.restype = None
        library.lobe_set_threads.argtypes = (ctypes.c_int,)
        library.lobe_set_threads.restype = None
        lobe = NativeLobe(method, n, " ".join(command), path, library)
        _STATE["libraries"][key] = lobe
        return lobe


def max_abs_difference(a: np.ndarray, b: np.ndarray) -> float:
    """Largest ``|a - b|``, NaN where they differ in NaN-ness (0 where both are NaN)."""
    a64, b64 = a.astype(np.float64), b.astype(np.float64)
    a_nan, b_nan = np.isnan(a64), np.isnan(b64)
    if np.any(a_nan != b_nan):
        return float("nan")
    keep = ~a_nan
    return float(np.max(np.abs(a64[keep] - b64[keep]), initial=0.0))
