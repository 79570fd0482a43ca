r"""How large a two-dimensional table of $t^n$ must be for a given accuracy on the epicenter.

The source paper says that tables of the distribution function for $n \in [1, 256]$ take more
than 8 MB (its reference [5]). Here the table is the one of :mod:`specshade.lobes.lut`: 256
float32 rows ($n = 1, \dots, 256$) by $S$ uniformly spaced cosines $t_i = i/(S - 1)$, read
with linear interpolation between the two samples around $t$ or with the nearest sample;
it takes $S \times 256 \times 4$ bytes. For each interpolation and each target error the
analysis finds the smallest $S$ whose largest relative error on the epicenter
$t^n \ge 0.6$ is at most the target, for the worst exponent.

Error model, spacing $h = 1/(S-1)$, near the peak where the epicenter lies:

* nearest sample: the sample at $t = 1$ stands for $t \in [1 - h/2, 1]$, so the error reaches
  $(1 - h/2)^{-n} - 1 \approx n h / 2$;
* linear: the chord over $[1 - h, 1]$ exceeds $t^n$ by at most
  $\approx h^2 \max |(t^n)''| / 8$, a relative error $\approx n(n-1) h^2 / 8$.

Both grow with $n$, so $n = 256$ is the worst row; :func:`required_samples` checks this on
several rows. Nearest sampling needs $S \approx n / (2 \varepsilon)$, linear only
$S \approx n \sqrt{1/(8 \varepsilon)}$.

The error of one row is computed here exactly for nearest sampling (the lobe is constant on
each sample's cell, so the extremes are at the cell ends), and for linear interpolation on a
dense grid inside every interval, refined by a scalar search at the largest humps. The row is
the library's own, :func:`specshade.lobes.lut.tabulated_row`, built without the other 255 rows
so that large $S$ stays cheap. The result is then measured again with :func:`specshade.fit` on
the library's own table.

References
----------
The source paper's reference [5]; :mod:`specshade.lobes.lut`.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass, field

import numpy as np
from scipy import optimize

from .._validation import validate_choice
from ..lobes.lut import (
    INTERPOLATIONS,
    MAX_SAMPLES,
    N_HIGH,
    lut_linear_formula,
    lut_memory_bytes,
    tabulated_row,
)
from ..lobes.pow2_schlick import DEFAULT_TARGET_ERROR
from ..selection.fit import fit
from .paper import EPICENTER, PAPER_BOUND_BYTES

__all__ = [
    "LutRequirement",
    "PAPER_BOUND_BYTES",
    "TABLE_ROWS",
    "lut_epicenter_error",
    "lut_row",
    "lut_size_analysis",
    "required_samples",
]

TABLE_ROWS = int(N_HIGH)  # one row per integer n in [1, 256]
CHECK_N = (1, 2, 8, 32, 64, 128, 200, 255, 256)
# Points per interval for the linear-interpolation error: enough to tell which intervals hold
# the largest humps, whose tops are then refined (REFINED_INTERVALS of them).
POINTS_PER_INTERVAL = 33
REFINED_INTERVALS = 4
MAX_GRID_POINTS = 1 << 22


# The float32 row of exponent n (an integer in [1, 256]) of a samples-wide table: the
# library's own row, under the name this module has always given it.
lut_row = tabulated_row


def _nearest_error(row: np.ndarray, n: float, t_low: float) -> float:
    """Exact largest relative error of nearest sampling on $[t_{low}, 1]$.

    Sample $i$ answers for $t \\in [(i - 1/2)h, (i + 1/2)h)$, clipped to the epicenter; the
    stored value is constant there and $t^n$ is monotone, so the extremes are at the cell ends.
    """
    last = len(row) - 1
    first = int(math.floor(t_low * last + 0.5))
    index = np.arange(first, last + 1)
    left = np.maximum((index - 0.5) / last, t_low)
    right = np.minimum((index + 0.5) / last, 1.0)
    value = row[index].astype(np.float64)
    overshoot = value / np.power(left, n) - 1.0
    undershoot = 1.0 - value / np.power(right, n)
    return float(max(overshoot.max(), undershoot.max(), 0.0))


def _linear_error(row: np.ndarray, n: float, t_low: float) -> float:
    """Largest relative error of linear interpolation on $[t_{low}, 1]$.

    A dense grid in every interval finds the interval of each hump; the largest humps are
    then refined by a bounded scalar search, so the top is found to float64 precision.
    """
    last = len(row) - 1
    first = min(int(math.floor(t_low * last)), last - 1)
    starts = np.arange(first, last)
    points = max(3, min(POINTS_PER_INTERVAL, MAX_GRID_POINTS // max(starts.size, 1)))
    fraction = np.linspace(0.0, 1.0, points)
    t = np.clip((starts[:, None] + fraction[None, :]) / last, t_low, 1.0)

    def error(cosine):
        lobe = np.asarray(lut_linear_formula(cosine, row, float(last)), dtype=np.float64)
        return np.abs(lobe / np.power(cosine, n) - 1.0)

    by_interval = error(t.ravel()).reshape(t.shape).max(axis=1)
    best = float(by_interval.max())
    for index in np.argsort(by_interval)[-REFINED_INTERVALS:]:
        low, high = t[index, 0], t[index, -1]
        if high > low:
            result = optimize.minimize_scalar(
                lambda x: -float(error(np.array([x]))[0]),
                bounds=(low, high),
                method="bounded",
                options={"xatol": 1e-15},
            )
            best = max(best, -float(result.fun))
    return best


def lut_epicenter_error(
    n: int, samples: int, interpolation: str = "linear", epicenter: float = EPICENTER
) -> float:
    """Largest relative error of row ``n`` of a ``samples``-wide table on $t^n \\ge$ ``epicenter``.

    Examples
    --------
    >>> round(lut_epicenter_error(256, 1024, "nearest"), 4)  # about n h / 2 = 256 / 2046
    0.1335
    """
    validate_choice(interpolation, INTERPOLATIONS, "interpolation")
    if not 2 <= int(samples) <= MAX_SAMPLES:
        raise ValueError(f"samples = {samples!r} is outside [2, {MAX_SAMPLES}]")
    exponent = float(n)
    row = tabulated_row(int(exponent), int(samples))
    t_low = epicenter ** (1.0 / exponent)
    if interpolation == "nearest":
        return _nearest_error(row, exponent, t_low)
    return _linear_error(row, exponent, t_low)


@dataclass(frozen=True)
class LutRequirement:
    """The smallest table that meets ``target_error`` with ``interpolation``."""

    interpolation: str
    target_error: float
    samples: int
    bytes: int
    max_relative_error: float  # at n = worst_n, computed by this module
    measured_by_fit: float  # the same error measured by specshade.fit on the library's table
    worst_n: int
    error_by_n: dict = field(default_factory=dict)  # error at `samples` for several n
    previous_fails: bool = True  # whether samples - 1 misses the target at worst_n
    reached: bool = True  # False when even MAX_SAMPLES misses the target

    @property
    def mebibytes(self) -> float:
        return self.bytes / 2**20

    def to_dict(self) -> dict:
        record = asdict(self)
        record["mebibytes"] = self.mebibytes
        record["error_by_n"] = {str(k): v for k, v in self.error_by_n.items()}
        return record


def _smallest_samples(n: int, target: float, interpolation: str, epicenter: float) -> int | None:
    """Bisection for the smallest ``samples`` in [2, MAX_SAMPLES] meeting ``target`` at ``n``.

    The error falls with ``samples`` up to small wiggles (where the epicenter's edge falls in
    a cell); after the bisection a short walk down makes sure the sample count before the
    answer really misses the target.
    """

    def meets(samples: int) -> bool:
        return lut_epicenter_error(n, samples, interpolation, epicenter) <= target

    if not meets(MAX_SAMPLES):
        return None
    low, high = 2, MAX_SAMPLES  # meets(high) holds; meets(low) is checked below
    if meets(low):
        return low
    while high - low > 1:
        middle = (low + high) // 2
        if meets(middle):
            high = middle
        else:
            low = middle
    for _ in range(64):
        if high > 2 and meets(high - 1):
            high -= 1
        else:
            break
    return high


def required_samples(
    target_error: float,
    interpolation: str = "linear",
    epicenter: float = EPICENTER,
    worst_n: int = TABLE_ROWS,
    check_n=CHECK_N,
    verify_with_fit: bool = True,
) -> LutRequirement:
    """The smallest uniformly sampled table meeting ``target_error`` on the epicenter.

    Parameters
    ----------
    target_error
        Largest relative error allowed on the epicenter.
    interpolation
        ``"linear"`` or ``"nearest"``.
    worst_n
        The row searched; 256, the steepest, is the worst (``error_by_n`` shows the error
        of the other rows of ``check_n`` at the chosen size, all smaller).
    verify_with_fit
        Also measure the result with :func:`specshade.fit` on the library's own table
        (``measured_by_fit``; NaN when not asked).

    Returns
    -------
    LutRequirement
        Samples per row, bytes $= S \\times 256 \\times 4$, and the errors.
    """
    samples = _smallest_samples(worst_n, target_error, interpolation, epicenter)
    reached = samples is not None
    if samples is None:
        samples = MAX_SAMPLES
    error = lut_epicenter_error(worst_n, samples, interpolation, epicenter)
    previous_fails = samples == 2 or (
        lut_epicenter_error(worst_n, samples - 1, interpolation, epicenter) > target_error
    )
    error_by_n = {
        int(n): lut_epicenter_error(int(n), samples, interpolation, epicenter) for n in check_n
    }
    measured = float("nan")
    if verify_with_fit:
        measured = fit(
            "lut", worst_n, epicenter=epicenter, samples=samples, interpolation=interpolation
        ).max_relative_error
    return LutRequirement(
        interpolation=interpolation,
        target_error=float(target_error),
        samples=int(samples),
        bytes=lut_memory_bytes(samples, TABLE_ROWS),
        max_relative_error=error,
        measured_by_fit=float(measured),
        worst_n=int(worst_n),
        error_by_n=error_by_n,
        previous_fails=bool(previous_fails),
        reached=reached,
    )


def lut_size_analysis(
    targets=(DEFAULT_TARGET_ERROR, 0.01),
    epicenter: float = EPICENTER,
    verify_with_fit: bool = True,
) -> dict:
    """The table sizes behind the paper's 8 MB figure, for every interpolation and target.

    Returns a dict with ``requirements`` (one :meth:`LutRequirement.to_dict` per
    interpolation and target), ``paper_bound_bytes`` (8 MiB), and ``at_paper_bound``: the
    error of a table of exactly 8 MiB (8192 samples per row) with each interpolation.
    """
    requirements = [
        required_samples(target, interpolation, epicenter, verify_with_fit=verify_with_fit)
        for interpolation in INTERPOLATIONS
        for target in targets
    ]
    bound_samples = PAPER_BOUND_BYTES // (TABLE_ROWS * 4)
    return {
        "rows": TABLE_ROWS,
        "itemsize": 4,
        "epicenter": epicenter,
        "paper_bound_bytes": PAPER_BOUND_BYTES,
        "requirements": [requirement.to_dict() for requirement in requirements],
        "at_paper_bound": {
            "samples": bound_samples,
            "bytes": lut_memory_bytes(bound_samples, TABLE_ROWS),
            "max_relative_error": {
                interpolation: lut_epicenter_error(
                    TABLE_ROWS, bound_samples, interpolation, epicenter
                )
                for interpolation in INTERPOLATIONS
            },
        },
    }
