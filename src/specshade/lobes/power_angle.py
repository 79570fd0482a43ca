r"""The power-angle lobe $\cos^k(\theta\sqrt{n/k})$ (the source paper's reference [4]).

Since $\cos^n\theta = (\cos^{n/k}\theta)^k$ and $\cos^{m}\theta \approx \cos(\theta\sqrt{m})$
near the peak (both are $1 - m\theta^2/2 + \dots$), $\cos^n\theta \approx
\cos^k(\theta\sqrt{n/k})$, with $k$ a power of two so that the $k$-th power is $\log_2 k$
squarings. It is exact for $k = n$. The scaled angle is clamped at $\pi/2$, so the lobe is 0
past $\theta = (\pi/2)\sqrt{k/n}$.

The option is ``squarings`` $= j = \log_2 k$, the name every method gives its number of
squarings; the parameters report ``power`` $= k$.

Rule for $k$ when not given: $k = 2^{\lceil \log_2(n)/2 \rceil}$, the power of two at or
just above $\sqrt n$ (so $k = 1$ for $n = 1$, 2 for $n \le 4$, 4 for $n \le 16$, 8 for
$n \le 64$, 16 for $n \le 256$, 32 for $n \le 1024$): the error falls as $k$ grows and the
cost grows as $\log_2 k$, and $\sqrt n$ balances the two.

Warnings
--------
It needs the angle: one ``arccos`` and one ``cos`` per pixel.

References
----------
The source paper's reference [4]; the identity $\cos^n = (\cos^{n/k})^k$.
"""

from __future__ import annotations

import math

import numpy as np

from .._ops import literal, where_less
from ..forms.base import LobeMethod, Prepared, RuntimeForm
from ..forms.primitives import check_integer_option, square_repeatedly, squaring_floor

HALF_PI = 0.5 * math.pi
MAX_K = 1024


def power_angle_k(n: float) -> int:
    """The documented rule: the power of two at or just above $\\sqrt n$.

    Examples
    --------
    >>> [power_angle_k(n) for n in (1, 2, 4, 5, 16, 64, 65, 256, 1024)]
    [1, 2, 2, 4, 4, 8, 16, 16, 32]
    """
    return 2 ** max(0, math.ceil(math.log2(n) / 2.0 - 1e-12))


def power_angle_formula(t, scale, squarings, floor):
    r"""$\max(0, \cos(\min(\pi/2, s\arccos t)))^{2^j}$ with $s = \sqrt{n/k}$, $k = 2^j$;
    the clamp at 0 is a flush under ``floor``
    (see :func:`~specshade.forms.primitives.squaring_floor`)."""
    angle = np.minimum(scale * np.arccos(t), literal(HALF_PI, t))
    c = np.cos(angle)
    return square_repeatedly(where_less(c, floor, literal(0.0, t), c), squarings)


# With a run-time n and the rule for k, k is at most 32 (n <= 1024): five doublings.
RUNTIME_DOUBLINGS = 5


def power_angle_runtime_formula(t, scale, k, floor):
    r""":func:`power_angle_formula` with $k$ a run-time value: one squaring for each power
    of two $2^i < k$, $i < 5$, as a select (no branch on ``n``)."""
    angle = np.minimum(scale * np.arccos(t), literal(HALF_PI, t))
    c = np.cos(angle)
    y = where_less(c, floor, literal(0.0, t), c)
    for i in range(RUNTIME_DOUBLINGS):
        y = where_less(float(2**i), k, y * y, y)
    return y


def power_angle_runtime_arguments(n):
    r"""The rule for ``k`` (the power of two at or above $\sqrt n$) by doublings while
    $k^2 < n$, the scale $\sqrt{n/k}$ and the flush floor $2^{-126/k}$."""
    one = np.float32(1.0)
    k = where_less(one, n, np.float32(2.0), one)
    for _ in range(RUNTIME_DOUBLINGS - 1):
        k = where_less(k * k, n, 2.0 * k, k)
    return (np.sqrt(n / k), k, np.exp2(-126.0 / k))


MAX_SQUARINGS = MAX_K.bit_length() - 1


def _checked_power(squarings) -> int:
    """The power $k = 2^j$ of option ``squarings`` $= j$."""
    return 2 ** check_integer_option("squarings", squarings, 0, MAX_SQUARINGS)


def _runtime(squarings: int | None = None) -> RuntimeForm:
    if squarings is None:
        return RuntimeForm(
            power_angle_runtime_formula,
            power_angle_runtime_arguments,
            {},
            (
                "k: the power of two at or above sqrt(n), by doublings; one squaring per power "
                "of two below k.",
            ),
        )
    k = _checked_power(squarings)
    floor = squaring_floor(squarings)
    return RuntimeForm(
        power_angle_formula,
        lambda n: (np.sqrt(n / float(k)), squarings, floor),
        {"squarings": squarings},
        (f"k = 2^{squarings} = {k} (option squarings); scale sqrt(n / k).",),
    )


def _prepare(n: float, squarings: int | None = None) -> Prepared:
    k = power_angle_k(n) if squarings is None else _checked_power(squarings)
    j = k.bit_length() - 1
    return Prepared(
        power_angle_formula,
        (math.sqrt(n / k), j, squaring_floor(j)),
        {"squarings": j, "power": k, "scale": math.sqrt(n / k)},
    )


METHOD = LobeMethod(
    name="power-angle",
    formula=r"\cos^k(\theta \sqrt{n/k}),\ \theta = \arccos t,\ k = 2^j",
    reference="the source paper's reference [4]: cos^n(theta) ~ cos^k(theta sqrt(n/k))",
    monotonic=True,
    options={"squarings": None},
    prepare=_prepare,
    description="cos^k(theta*sqrt(n/k)), k a power of two near sqrt(n): needs arccos and cos",
    runtime=_runtime,
)
