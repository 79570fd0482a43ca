"""The compiled path: each lobe formula inside a fused, parallel numba kernel.

The kernel is made from the very function the numpy path calls (see :mod:`specshade._ops`):
numba compiles the formula for one scalar, inlines it in a ``prange`` loop that also clamps
``t``, and so evaluates the whole lobe in one pass over memory. One kernel is built per
formula and specialised by numba per argument types (float32 or float64 ``t``).

Concurrent calls
----------------
numba runs a parallel kernel on its threading layer: ``tbb``, ``omp`` or, where neither
library is installed, its own ``workqueue``, which aborts the whole process when two threads
launch parallel kernels at once. Every parallel kernel of specshade is therefore launched
through :func:`run_parallel`, which serializes launches (a lock) unless the layer that numba
chose is one of the threadsafe ones (:data:`THREADSAFE_LAYERS`); the layer is known only once
a parallel kernel has run, so the first launches always take the lock. The renderer's kernels
are compiled without ``parallel=True`` and run on Python threads of their own
(:mod:`specshade.render.parallel`): they never touch the threading layer.
"""

from __future__ import annotations

import sys
import threading

import numpy as np

from ._kernel_files import kernel_module
from ._ops import _register_numba_overloads
from .forms.base import Prepared

_KERNELS: dict = {}
_SCALARS: dict = {}
_LOCK = threading.RLock()
_STATE: dict = {"checked": False, "available": False, "error": ""}

# numba's threading layers that take concurrent launches of parallel kernels from several
# threads (numba's documentation, "The Threading Layers"); "workqueue" does not.
THREADSAFE_LAYERS = ("tbb", "omp")
_LAUNCH_LOCK = threading.Lock()
_LAYER: dict = {"name": None, "threadsafe": False}


def run_parallel(kernel, *arguments):
    """``kernel(*arguments)`` for a numba kernel compiled with ``parallel=True``, safe to call
    from any number of threads at once whatever numba's threading layer.

    Launches are serialized unless the active layer is threadsafe; once numba has chosen its
    layer (at the first parallel run) the check is one dictionary lookup.
    """
    if _LAYER["threadsafe"]:
        return kernel(*arguments)
    with _LAUNCH_LOCK:
        result = kernel(*arguments)
        if _LAYER["name"] is None:
            _note_threading_layer()
    return result


def _note_threading_layer() -> None:
    import numba

    try:
        name = numba.threading_layer()
    except ValueError:  # no parallel kernel has run yet
        return
    _LAYER["name"] = name
    _LAYER["threadsafe"] = name in THREADSAFE_LAYERS


def threading_layer() -> str | None:
    """The threading layer numba runs parallel kernels on, once one has run (else ``None``)."""
    return _LAYER["name"]


def numba_available() -> bool:
    """Whether numba imports here (the compiled path's only requirement)."""
    if not _STATE["checked"]:
        try:
            import numba  # noqa: F401

            _register_numba_overloads()
            _STATE["available"] = True
        except Exception as error:  # an import failure of any kind means no compiled path
            _STATE["error"] = f"{type(error).__name__}: {error}"
        _STATE["checked"] = True
    return _STATE["available"]


def kernel_for(formula, arity: int, literals: tuple = ()):
    """The parallel numba kernel ``kernel(t, out, zero, one, *args)`` of ``formula``.

    ``literals`` holds ``(position, value)`` pairs of integer arguments (numbers of
    squarings) that are written into the kernel as constants: LLVM then unrolls the squaring
    loop and vectorizes the whole kernel, about three times faster than with a run-time count.
    One kernel is compiled per formula and set of such integers.
    """
    key = (formula, arity, literals)
    with _LOCK:
        kernel = _KERNELS.get(key)
        if kernel is None:
            kernel = _build_kernel(formula, arity, dict(literals))
            _KERNELS[key] = kernel
        return kernel


_KERNEL_SOURCE = """
def kernel(t, out, zero, one, {names}):
    for i in numba.prange(t.size):
        x = t[i]
        # As in the numpy path: negatives and NaN give 0, above 1 counts as 1, and the lobe
        # is clamped to [0, 1] against rounding. Selects rather than branches, so that the
        # loop vectorizes; the formula only ever sees a cosine in [0, 1].
        inside = x >= zero
        y = scalar(min(x if inside else zero, one), {values})
        out[i] = min(max(y, zero), one) if inside else zero
"""


# A kernel kept on disk (specshade._kernel_files): the formula imported by name, and the
# kernel compiled with cache=True, so that numba stores its machine code beside the module.
_KERNEL_DECORATOR = '@numba.njit(parallel=True, nogil=True, error_model="numpy", cache=True)'


def _build_kernel(formula, arity: int, literals: dict):
    import numba

    # numba's parallel loops take no ``*args``, so the kernel is written out for the
    # formula's arity.
    names = ", ".join(f"a{i}" for i in range(arity))
    values = ", ".join(str(literals[i]) if i in literals else f"a{i}" for i in range(arity))
    loop = _KERNEL_SOURCE.format(names=names, values=values)
    module = None
    imported = numba_import(formula, "scalar")
    if imported is not None:
        source = f"import numba\n\n{imported}\n{_KERNEL_DECORATOR}{loop}"
        module = kernel_module("lobe_kernel", source)
    if module is not None:
        return module.kernel
    # A formula that cannot be imported by name (a closure, a test's own), or no disk cache:
    # compiled in memory, for this process only.
    scalar, _ = scalar_lobe(Prepared(formula, (), {}))
    namespace = {"numba": numba, "scalar": scalar}
    exec(loop, namespace)
    # Launched through run_parallel only (see "Concurrent calls" above).
    return numba.njit(parallel=True, nogil=True, error_model="numpy")(namespace["kernel"])


def importable_by_name(function) -> bool:
    """Whether ``function`` is what its module's attribute of its name holds."""
    module = sys.modules.get(getattr(function, "__module__", None) or "")
    name = getattr(function, "__qualname__", "")
    return module is not None and name.isidentifier() and getattr(module, name, None) is function


def numba_import(function, name: str) -> str | None:
    """Module text binding ``name`` to ``function`` (or the Python function a numba
    dispatcher compiles) compiled by numba, imported by its own name; ``None`` where it
    cannot be imported so. A generated kernel module starts with such lines."""
    python = getattr(function, "py_func", function)
    if not importable_by_name(python):
        return None
    return (
        f"from {python.__module__} import {python.__qualname__} as _{name}\n"
        f'{name} = numba.njit(error_model="numpy")(_{name})\n'
    )


def integer_literals(args: tuple) -> tuple:
    """``(position, value)`` of each plain integer among a formula's constants."""
    return tuple(
        (i, int(value))
        for i, value in enumerate(args)
        if isinstance(value, (int, np.integer)) and not isinstance(value, (bool, np.bool_))
    )


def _kernel_argument(value, dtype=np.float64, tuples_as_arrays: bool = True):
    """A formula constant as the kernel takes it: floats in the working precision ``dtype``
    (so that a float32 formula stays float32), tuples of numbers in that precision too.

    A tuple holds polynomial coefficients that the numpy path meets next to float32 values,
    where NEP 50 rounds each to float32; the kernel gets the same numbers. The library's
    kernels take them as a tuple, whose length numba knows, so that the Horner loop unrolls
    and vectorizes (eight times faster for ``chebyshev`` than over an array); other kernels
    that take the constants (the renderer's pixel loops) get an array.
    """
    if isinstance(value, tuple):
        if tuples_as_arrays:
            return np.asarray(value, dtype=dtype)
        return tuple(np.dtype(dtype).type(item) for item in value)
    if isinstance(value, (float, np.floating)):
        return np.dtype(dtype).type(value)
    return value


def scalar_lobe(prepared: Prepared):
    """``(function, args)``: the method's formula compiled for one scalar, and its constants
    as numba-friendly values, so that another kernel (a renderer's pixel loop) can call
    ``function(t, *args)`` inline. ``t`` must already be clamped to [0, 1]."""
    if not numba_available():
        raise RuntimeError(f"backend 'numba' is not available: {_STATE['error']}")
    with _LOCK:
        function = _SCALARS.get(prepared.formula)
        if function is None:
            import numba

            # error_model="numpy": IEEE division (no zero check per value), which lets LLVM
            # vectorize the loop; no formula divides by zero for a validated n.
            function = numba.njit(error_model="numpy")(prepared.formula)
            _SCALARS[prepared.formula] = function
    return function, tuple(_kernel_argument(value) for value in prepared.args)


def kernel_call(prepared: Prepared, dtype) -> tuple:
    """``(kernel, arguments)``: the compiled kernel of ``prepared`` and the constants it takes
    after ``(t, out)`` for cosines of ``dtype`` (``zero``, ``one`` and the formula's
    constants in that precision). Made once per prepared method and dtype."""
    if not numba_available():
        raise RuntimeError(f"backend 'numba' is not available: {_STATE['error']}")
    dtype = np.dtype(dtype)
    calls = prepared.compiled_calls
    call = calls.get(dtype)
    if call is None:
        scalar_type = dtype.type
        args = tuple(
            _kernel_argument(value, scalar_type, tuples_as_arrays=False) for value in prepared.args
        )
        kernel = kernel_for(prepared.formula, len(args), integer_literals(prepared.args))
        call = (kernel, (scalar_type(0), scalar_type(1), *args))
        calls[dtype] = call
    return call


def evaluate(prepared: Prepared, t: np.ndarray, out: np.ndarray | None = None) -> np.ndarray:
    """Evaluate ``prepared`` on the float32 or float64 array ``t`` with the compiled kernel.

    ``out``, when given, must be a C-contiguous array of ``t``'s shape (or size) and dtype;
    the result is written there and ``out`` is returned. Without it the kernel writes into a
    new array of ``t``'s shape, which is returned as it is (it owns its data).
    """
    if out is None:
        out = np.empty(t.shape, dtype=t.dtype)
    elif out.dtype != t.dtype or out.size != t.size or not out.flags.c_contiguous:
        raise ValueError("out must be a C-contiguous array of the same size and dtype as t")
    kernel, arguments = kernel_call(prepared, t.dtype)
    flat = t.reshape(-1) if t.flags.c_contiguous else np.ascontiguousarray(t).reshape(-1)
    run_parallel(kernel, flat, out.reshape(-1), *arguments)
    return out
