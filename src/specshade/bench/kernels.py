r"""Kernel benchmark: how fast each lobe method evaluates, next to its peers, in one run.

For each method and exponent, the throughput (million values per second) of evaluating
``size`` float32 cosines (uniform in [0, 1]) in the numpy path and in the compiled path,
beside three baselines measured in the same run:

* ``numpy.power`` (what a numpy user writes),
* the compiled exact ``pow`` (``exact`` through the numba path),
* a compiled copy of the array: one read and one write per value, the memory-bandwidth floor
  that no per-value kernel can beat.

Each timing is the median of ``repeats`` runs after a warm-up run (which also compiles the
numba kernels), with the spread (min and max) reported; outputs are preallocated so that
allocation and page faults stay out of every number alike.

The public call against its kernel
----------------------------------
What :func:`specshade.specular` costs above the compiled kernel it runs is measured per method
in two pairs, each pair timed in alternation (so that both see the same machine):

* ``specular(t, n, method, backend="numba")`` beside the bare kernel writing into a new
  ``numpy.empty`` array, as a hand-written kernel that returns its result does (both pay for
  the allocation and its page faults);
* ``specular(..., out=buffer)`` beside the bare kernel writing into a given array.

``public_vs_kernel`` and ``public_out_vs_kernel`` are the throughput of the public call over
that of its kernel (1 is no overhead), the median of the per-round ratios over
``public_rounds`` rounds: ``repeats`` or more, until the rounds have taken
:data:`PAIR_BUDGET` seconds (at most 101; less below 2**20 values).

The native anchor
-----------------
Each method's C export, compiled with OpenMP (:mod:`specshade.bench.native`), is timed in
alternation with the numba kernel (``compiled.evaluate`` into the same output) on the same
number of threads; ``compiled_vs_native`` is numba's throughput over the C loop's, the median
of the per-round ratios. The C result is checked against numpy's in the same run:
``native_max_abs_difference`` is the largest difference (against the numba kernel's:
``native_vs_compiled_max_abs_difference``), ``native_matches`` whether it is 0
for a method without transcendental functions (under
:data:`~specshade.bench.native.TRANSCENDENTAL_BOUND` for the others). Where no C compiler or
no OpenMP is found, these are ``None`` and ``native["reason"]`` says why.
"""

from __future__ import annotations

import os
import platform
import time
from dataclasses import asdict, dataclass

import numpy as np

from .. import compiled
from ..analysis import operation_counts
from ..lobes import method_names, prepare, specular
from ..selection.fit import fit
from . import native

DEFAULT_SIZE = 1 << 24
QUICK_SIZE = 1 << 20
DEFAULT_EXPONENTS = (64, 256)
# Seconds of rounds, at least, behind each pair of public call and kernel (see
# time_alternating): about 20 rounds of 2**20 values for the fast methods. Smaller sizes,
# for quick checks, get a budget in proportion.
PAIR_BUDGET = 1.0


@dataclass(frozen=True)
class Timing:
    """Median and spread of repeated runs, in seconds, and the values each run processed."""

    median: float
    low: float
    high: float
    values: int

    @property
    def throughput(self) -> float:
        """Million values per second at the median."""
        return self.values / self.median / 1e6


def time_call(function, values: int, repeats: int) -> Timing:
    """Warm ``function`` up once, then time ``repeats`` calls."""
    function()
    samples = []
    for _ in range(repeats):
        start = time.perf_counter()
        function()
        samples.append(time.perf_counter() - start)
    samples.sort()
    return Timing(float(np.median(samples)), samples[0], samples[-1], values)


def time_alternating(
    functions, values: int, repeats: int, budget: float = 0.0, max_rounds: int = 101
) -> tuple[list, list]:
    """Warm each of ``functions`` up once, then time rounds calling each in turn (in reverse
    order every other round, so that no function always runs after the same one).

    At least ``repeats`` rounds are run, and more while the rounds so far took less than
    ``budget`` seconds, up to ``max_rounds``: short calls get enough rounds for a median
    that a busy machine does not sway, long ones no more than ``repeats``.

    Returns the :class:`Timing` of each function and, per function, its per-round times.
    """
    for function in functions:
        function()
    rounds: list[list[float]] = [[] for _ in functions]
    order = list(range(len(functions)))
    started = time.perf_counter()
    round_index = 0
    while round_index < repeats or (
        round_index < max_rounds and time.perf_counter() - started < budget
    ):
        for index in order if round_index % 2 == 0 else order[::-1]:
            start = time.perf_counter()
            functions[index]()
            rounds[index].append(time.perf_counter() - start)
        round_index += 1
    timings = []
    for samples in rounds:
        ordered = sorted(samples)
        timings.append(Timing(float(np.median(ordered)), ordered[0], ordered[-1], values))
    return timings, rounds


def _paired_ratio(reference: list, measured: list) -> float:
    """Median over rounds of ``reference / measured`` time: ``measured``'s throughput
    relative to ``reference``'s."""
    return float(np.median([r / m for r, m in zip(reference, measured)]))


def check_count(name: str, value) -> int:
    """A positive integer argument of the benchmark, or ``ValueError`` naming it."""
    if (
        isinstance(value, (bool, np.bool_))
        or not isinstance(value, (int, np.integer))
        or (value < 1)
    ):
        raise ValueError(f"{name} = {value!r} must be a positive integer")
    return int(value)


def _copy_kernel():
    import numba

    # Launched through compiled.run_parallel only, as every parallel kernel is.
    @numba.njit(parallel=True, nogil=True)
    def copy(source, destination):
        for i in numba.prange(source.size):
            destination[i] = source[i]

    return copy


def machine_description() -> dict:
    """What the numbers were measured on.

    Returns
    -------
    dict
        ``cpu`` (the model name from ``/proc/cpuinfo`` where readable), ``logical_cores``,
        ``python``, ``numpy``, ``platform``, and where numba is installed ``numba`` and
        ``numba_threads``.
    """
    cpu = platform.processor() or platform.machine()
    try:
        with open("/proc/cpuinfo", encoding="utf-8") as handle:
            for line in handle:
                if line.startswith("model name"):
                    cpu = line.split(":", 1)[1].strip()
                    break
    except OSError:
        pass
    info = {
        "cpu": cpu,
        "logical_cores": os.cpu_count(),
        "python": platform.python_version(),
        "numpy": np.__version__,
        "platform": platform.platform(),
    }
    if compiled.numba_available():
        import numba

        info["numba"] = numba.__version__
        info["numba_threads"] = numba.get_num_threads()
    return info


def kernel_benchmark(
    methods=None,
    exponents=DEFAULT_EXPONENTS,
    size: int = DEFAULT_SIZE,
    repeats: int = 7,
    seed: int = 0,
    progress=None,
) -> dict:
    """Run the kernel benchmark; return ``{"machine", "size", "baselines", "methods"}``.

    ``baselines`` holds, per exponent, the throughput of ``numpy.power``, the compiled exact
    ``pow`` and the compiled copy. Each record of ``methods`` has ``method``, ``n``,
    ``params``, ``numpy`` and ``compiled`` throughputs (with spread; ``compiled`` is the bare
    kernel writing into a given array), their ratios to ``numpy.power`` and to the copy
    floor, and ``max_rel_error`` on the epicenter; then the public call against its kernel
    (see the module's notes): ``kernel_allocating``, ``public`` and ``public_out``
    throughputs and the ratios ``public_vs_kernel`` and ``public_out_vs_kernel``; then the
    native anchor: ``native`` throughput, ``compiled_vs_native``, ``native_max_abs_difference``
    and ``native_matches`` (``None`` where no C compiler or OpenMP is found; the result's
    ``native`` says which compiler ran, or why none did).
    ``progress(step, done, total)`` is called after each measurement.

    Parameters
    ----------
    methods : sequence of str, optional
        The methods to time; ``None``: every method of :func:`specshade.method_names`.
        ``lut`` is skipped at exponents above 256.
    exponents : sequence of float, default (64, 256)
        The exponents to time each method at.
    size : int, default 2**24
        Values per call, a positive integer.
    repeats : int, default 7
        Timed rounds per measurement, a positive integer; medians are reported.
    seed : int, default 0
        Seed of the uniform random cosines in [0, 1), float32.
    progress : callable, optional
        ``progress(step, done, total)``: the measurement's name, how many are done and how
        many there are.

    Returns
    -------
    dict
        ``machine`` (:func:`machine_description`), ``size``, ``repeats``, ``dtype``
        (``"float32"``), ``baselines``, ``native`` (the C compiler, its flags, and why it
        did not run or ``None``) and ``methods``, as above; throughputs in million values
        per second.

    Raises
    ------
    ValueError
        For a ``size`` or ``repeats`` that is not a positive integer, or a method that is
        unknown or refuses the first exponent (checked before anything is timed).
    RuntimeError
        Where numba is not installed.
    """
    size = check_count("size", size)
    repeats = check_count("repeats", repeats)
    if not compiled.numba_available():
        raise RuntimeError("the kernel benchmark needs numba for its compiled path and floor")
    methods = list(method_names() if methods is None else methods)
    for method in methods:
        prepare(method, exponents[0])  # fail early on a bad name
    t = np.random.default_rng(seed).random(int(size), dtype=np.float32)
    out = np.empty_like(t)
    copy = _copy_kernel()
    native_reason = native.availability()
    total = len(exponents) * (3 + (2 if native_reason else 3) * len(methods))
    done = 0

    def step(name):
        nonlocal done
        done += 1
        if progress is not None:
            progress(name, done, total)

    baselines = {}
    records = []
    run = compiled.run_parallel
    copy_timing = time_call(lambda: run(copy, t, out), t.size, repeats)
    for n in exponents:
        baselines[str(n)], power, floor = _baselines(n, t, out, copy, copy_timing, repeats, step)
        for method in methods:
            if method == "lut" and n > 256:
                continue
            records.append(
                _method_record(method, n, t, out, power, floor, repeats, size, native_reason, step)
            )
    return {
        "machine": machine_description(),
        "size": int(size),
        "repeats": int(repeats),
        "dtype": "float32",
        "baselines": baselines,
        "native": {
            "compiler": " ".join(native.compiler()),
            "flags": " ".join(native.FLAGS),
            "reason": native_reason,
        },
        "methods": records,
    }


def _baselines(n, t, out, copy, copy_timing, repeats, step) -> tuple:
    """``(record, numpy.power's timing, the copy floor)`` at exponent ``n``."""
    run = compiled.run_parallel
    power_n = np.float32(n)
    power = time_call(lambda: np.power(t, power_n, out=out), t.size, repeats)
    step(f"numpy.power n={n}")
    exact_kernel, exact_arguments = compiled.kernel_call(prepare("exact", n), t.dtype)
    compiled_pow = time_call(lambda: run(exact_kernel, t, out, *exact_arguments), t.size, repeats)
    step(f"compiled pow n={n}")
    copy_n = time_call(lambda: run(copy, t, out), t.size, repeats)
    step(f"compiled copy n={n}")
    # The floor is the faster of the two copy measurements: a floor must not be noisy-low.
    floor = min(copy_timing.median, copy_n.median)
    record = {
        "numpy_power": _timing_dict(power),
        "compiled_pow": _timing_dict(compiled_pow),
        "copy": _timing_dict(copy_n if copy_n.median == floor else copy_timing),
    }
    return record, power, floor


def _method_record(method, n, t, out, power, floor, repeats, size, native_reason, step) -> dict:
    """One method at one exponent: numpy, the kernel, the public call, the native anchor."""
    run = compiled.run_parallel
    prepared = prepare(method, n)
    numpy_timing = time_call(lambda: specular(t, n, method, backend="numpy"), t.size, repeats)
    step(f"{method} numpy n={n}")
    kernel, arguments = compiled.kernel_call(prepared, t.dtype)
    (compiled_timing, allocating, public, public_out), rounds = time_alternating(
        [
            lambda: run(kernel, t, out, *arguments),
            lambda: run(kernel, t, np.empty_like(t), *arguments),
            lambda: specular(t, n, method, backend="numba"),
            lambda: specular(t, n, method, backend="numba", out=out),
        ],
        t.size,
        repeats,
        budget=PAIR_BUDGET * min(1.0, size / QUICK_SIZE),
    )
    step(f"{method} compiled n={n}")
    native_fields = {
        "native": None,
        "compiled_vs_native": None,
        "native_max_abs_difference": None,
        "native_vs_compiled_max_abs_difference": None,
        "native_matches": None,
    }
    if native_reason is None:
        native_fields = _native_fields(method, n, prepared, t, out, repeats)
        step(f"{method} native n={n}")
    return {
        "method": method,
        "n": n,
        "params": _plain(dict(prepared.params)),
        "numpy": _timing_dict(numpy_timing),
        "compiled": _timing_dict(compiled_timing),
        "compiled_vs_numpy_power": power.median / compiled_timing.median,
        "numpy_vs_numpy_power": power.median / numpy_timing.median,
        "compiled_vs_copy_floor": floor / compiled_timing.median,
        "max_rel_error": fit(method, n).max_relative_error,
        "kernel_allocating": _timing_dict(allocating),
        "public": _timing_dict(public),
        "public_out": _timing_dict(public_out),
        "public_vs_kernel": _paired_ratio(rounds[1], rounds[2]),
        "public_out_vs_kernel": _paired_ratio(rounds[0], rounds[3]),
        "public_rounds": len(rounds[0]),
        **native_fields,
    }


def _native_fields(method: str, n, prepared, t: np.ndarray, out: np.ndarray, repeats: int) -> dict:
    """The C loop of ``method`` against the numba kernel, and its result against numpy's."""
    lobe = native.native_lobe(method, n)
    if compiled.numba_available():
        import numba

        lobe.set_threads(numba.get_num_threads())
    reference = specular(t, n, method, backend="numpy")
    native_out = np.empty_like(t)
    lobe.evaluate(t, native_out)
    difference = native.max_abs_difference(native_out, reference)
    numba_difference = native.max_abs_difference(
        native_out, compiled.evaluate(prepared, t, np.empty_like(t))
    )
    if operation_counts(method, n)["transcendentals"] == 0:
        matches = bool(np.array_equal(native_out.view(np.uint32), reference.view(np.uint32)))
    else:
        matches = bool(difference < native.TRANSCENDENTAL_BOUND)
    (numba_timing, native_timing), rounds = time_alternating(
        [lambda: compiled.evaluate(prepared, t, out), lambda: lobe.evaluate(t, out)],
        t.size,
        repeats,
        budget=PAIR_BUDGET * min(1.0, t.size / QUICK_SIZE),
    )
    return {
        "native": _timing_dict(native_timing),
        "compiled_vs_native": _paired_ratio(rounds[1], rounds[0]),
        "native_max_abs_difference": difference,
        "native_vs_compiled_max_abs_difference": numba_difference,
        "native_matches": matches,
    }


def _timing_dict(timing: Timing) -> dict:
    return {**asdict(timing), "mvalues_per_s": timing.throughput}


def _plain(params: dict) -> dict:
    out = {}
    for key, value in params.items():
        if isinstance(value, np.ndarray):
            continue
        if isinstance(value, (np.floating, np.integer)):
            value = value.item()
        if isinstance(value, (list, tuple)) and len(value) > 8:
            continue
        out[key] = value
    return out
