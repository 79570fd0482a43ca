r"""A two-dimensional lookup table of $t^n$ over $n \in [1, 256]$ and $t \in [0, 1]$.

The table holds ``rows`` values of $n$ (1, 2, ..., 256 by default) by ``samples`` uniformly
spaced values of $t$, in float32: $256 \times 1024 \times 4$ bytes = 1 MiB by default,
reported as ``memory_bytes``. For a given $n$ the row is interpolated linearly between the
two nearest tabulated exponents (per-material set-up); per pixel, ``t`` is looked up with
linear interpolation between samples (two reads) or with the nearest sample (one read).

Warnings
--------
The exponent must lie in the table's range, [1, 256]. Uniform spacing in $t$ is poor for
large $n$, whose whole lobe lives in a few samples near $t = 1$: the error on the epicenter
grows quickly with $n$ unless ``samples`` is large (see the report's table-size analysis,
which is what the source paper's 8 MB figure is about).

References
----------
The source paper's reference [5] (lookup tables for the distribution function).
"""

from __future__ import annotations

from functools import lru_cache

import numpy as np

from .._ops import gather
from .._validation import validate_choice
from ..forms.base import LobeMethod, Prepared, RuntimeForm
from ..forms.primitives import check_integer_option

N_LOW = 1.0
N_HIGH = 256.0
INTERPOLATIONS = ("linear", "nearest")
MAX_SAMPLES = 1 << 20


@lru_cache(maxsize=2)
def lookup_table(samples: int = 1024) -> np.ndarray:
    """The full table, shape ``(256, samples)``, float32, read-only: row ``r`` is $n = r + 1$."""
    table = np.empty((int(N_HIGH), samples), dtype=np.float32)
    for row in range(int(N_HIGH)):
        table[row] = tabulated_row(row + 1, samples)
    table.setflags(write=False)
    return table


def tabulated_row(exponent: int, samples: int) -> np.ndarray:
    """Row ``exponent - 1`` of the table, as float32, computed without building the table."""
    # Small t**n underflow to float32 subnormals or 0 by design: no error, whatever the
    # caller's numpy error state.
    with np.errstate(under="ignore"):
        return np.power(np.linspace(0.0, 1.0, samples), float(exponent)).astype(np.float32)


def lut_memory_bytes(samples: int = 1024, rows: int = 256, itemsize: int = 4) -> int:
    """Bytes taken by a table of ``rows`` exponents by ``samples`` cosines.

    Examples
    --------
    >>> lut_memory_bytes(1024)
    1048576
    """
    return int(samples) * int(rows) * int(itemsize)


def lut_linear_formula(t, row, last):
    """Linear interpolation between the two samples around ``t * last``."""
    x = t * last
    i = np.minimum(np.floor(x), last - 1.0)
    f = x - i
    y0 = gather(row, i)
    y1 = gather(row, i + 1.0)
    return y0 + f * (y1 - y0)


def lut_nearest_formula(t, row, last):
    """The sample nearest to ``t * last``."""
    return gather(row, np.floor(t * last + 0.5))


def table_row(n: float, samples: int) -> np.ndarray:
    """The row for exponent ``n``: linear between the two nearest tabulated exponents."""
    low = min(int(np.floor(n)), int(N_HIGH) - 1)
    weight = n - low
    with np.errstate(under="ignore"):  # as in tabulated_row
        row = (1.0 - weight) * tabulated_row(low, samples).astype(np.float64)
        if weight > 0.0:
            row += weight * tabulated_row(low + 1, samples).astype(np.float64)
        row = row.astype(np.float32)
    row.setflags(write=False)  # it lives in the prepared-method cache
    return row


def _read_linear(table, start, i, f):
    """Linear interpolation at sample ``i`` plus ``f`` of the row from entry ``start``."""
    index = start + i
    y0 = gather(table, index)
    y1 = gather(table, index + 1.0)
    return y0 + f * (y1 - y0)


def lut_runtime_linear_formula(t, table, last, start, weight):
    r"""The whole table with a run-time ``n``: rows $\lfloor n \rfloor$ and
    $\lfloor n \rfloor + 1$ (from entry ``start``), each read at ``t`` as
    :func:`lut_linear_formula` reads its row, blended with ``weight`` =
    $n - \lfloor n \rfloor$."""
    x = t * last
    i = np.minimum(np.floor(x), last - 1.0)
    f = x - i
    low = _read_linear(table, start, i, f)
    high = _read_linear(table, start + (last + 1.0), i, f)
    return (1.0 - weight) * low + weight * high


def lut_runtime_nearest_formula(t, table, last, start, weight):
    """As :func:`lut_runtime_linear_formula`, with the nearest sample of each row."""
    i = np.floor(t * last + 0.5)
    low = gather(table, start + i)
    high = gather(table, (start + (last + 1.0)) + i)
    return (1.0 - weight) * low + weight * high


# A run-time n indexes the flat table with float32 integers, exact up to 2^24.
RUNTIME_MAX_SAMPLES = (1 << 24) // int(N_HIGH)


def lut_runtime_arguments(n, table: np.ndarray, samples: int) -> tuple:
    r"""``(table, S - 1, start, weight)``: the row of $\lfloor n \rfloor$ (at most 255, so
    that the row above exists) starts at entry $(\lfloor n \rfloor - 1) S$."""
    lower = np.minimum(np.floor(n), N_HIGH - 1.0)
    return (table, float(samples - 1), (lower - 1.0) * float(samples), n - lower)


def _checked(samples, interpolation, high: int = MAX_SAMPLES) -> tuple:
    samples = check_integer_option("samples", samples, 2, high)
    return samples, validate_choice(interpolation, INTERPOLATIONS, "option interpolation")


def _runtime(samples: int = 1024, interpolation: str = "linear") -> RuntimeForm:
    samples, interpolation = _checked(samples, interpolation, RUNTIME_MAX_SAMPLES)
    table = lookup_table(samples).reshape(-1)
    formula = (
        lut_runtime_linear_formula if interpolation == "linear" else lut_runtime_nearest_formula
    )
    return RuntimeForm(
        formula,
        lambda n: lut_runtime_arguments(n, table, samples),
        {"samples": samples, "interpolation": interpolation},
        (f"The whole {int(N_HIGH)} x {samples} table; rows floor(n) and floor(n) + 1 blended.",),
    )


def _prepare(n: float, samples: int = 1024, interpolation: str = "linear") -> Prepared:
    if not N_LOW <= n <= N_HIGH:
        raise ValueError(
            f"specular exponent n = {n!r} is outside the lookup table's range "
            f"[{N_LOW:g}, {N_HIGH:g}]"
        )
    samples, interpolation = _checked(samples, interpolation)
    formula = lut_linear_formula if interpolation == "linear" else lut_nearest_formula
    return Prepared(
        formula,
        (table_row(n, samples), float(samples - 1)),
        {
            "samples": samples,
            "interpolation": interpolation,
            "memory_bytes": lut_memory_bytes(samples),
        },
    )


METHOD = LobeMethod(
    name="lut",
    formula=r"T[n][t (S-1)]\ \text{(2-D table, linear or nearest)}",
    reference="the source paper's reference [5]: tables of the distribution function",
    monotonic=True,
    options={"samples": 1024, "interpolation": "linear"},
    prepare=_prepare,
    description="2-D lookup table over n in [1, 256] and t (1 MiB float32 by default)",
    n_range=(N_LOW, N_HIGH),
    runtime=_runtime,
)
