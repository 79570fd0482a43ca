"""Operation counts measured by evaluating each method's formula on an op-counting number.

Nothing here is typed by hand: :func:`operation_counts` runs the very formula that the numpy
and numba paths run, on a :class:`specshade._ops.OpCounter`, and reports what it did. Per-``n``
constants (computed once per material) are not counted; the clamp of ``t`` to [0, 1] that
every method shares is not counted either. Branches are counted as a select (both sides
evaluated, then one comparison), as a SIMD machine or a GPU runs them.
"""

from __future__ import annotations

import numpy as np

from .._ops import COUNT_KEYS, OpCounter
from .._validation import clamp_cosine
from ..lobes import prepare

REQUIRED_KEYS = ("multiplications", "divisions", "additions", "transcendentals")


def operation_counts(method: str, n, t: float = 0.9, **options) -> dict[str, int]:
    """Per-pixel operations of ``method`` for exponent ``n``.

    Parameters
    ----------
    method, n, **options
        As for :func:`specshade.prepare`.
    t : float, default 0.9
        The cosine the formula is traced at, clamped to [0, 1]; the counts of every method
        in specshade do not depend on it.

    Returns
    -------
    dict of str to int
        ``multiplications``, ``divisions``, ``additions`` (subtractions and negations
        included), ``transcendentals`` (``arccos``, ``cos``, ``pow``, ``exp``, ``sqrt``, ...),
        and also ``comparisons`` (clamps and selects), ``conversions`` (floor) and
        ``lookups`` (table reads).

    Raises
    ------
    ValueError
        As :func:`specshade.prepare` raises it (``t`` is clamped, never refused).

    Examples
    --------
    >>> counts = operation_counts("schlick", 64)
    >>> counts["multiplications"], counts["divisions"], counts["additions"]
    (1, 1, 2)
    >>> operation_counts("pow2-schlick", 256, squarings=5)["multiplications"]
    6
    """
    prepared = prepare(method, n, **options)
    # The formula only ever sees a cosine in [0, 1].
    counter = OpCounter(float(clamp_cosine(np.float64(t))))
    prepared.formula(counter, *prepared.args)
    return {key: int(counter.tally[key]) for key in COUNT_KEYS}
