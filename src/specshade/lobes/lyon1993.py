r"""Lyon's chord-length lobe $(1 - x/2^j)^{2^j}$, $x = n(1 - t)$ (Lyon 1993).

Lyon replaces the angle by the chord between the two unit vectors: for Blinn's lobe
$|N - H|^2/2 = 1 - N \cdot H = 1 - t$, so $x = n |N - H|^2 / 2 = n (1 - t)$, and
$\cos^n\theta \approx e^{-x} \approx (1 - x/2^j)^{2^j}$, clamped at 0 where $x > 2^j$. It is
$j$ = ``squarings`` squarings and no division; for $2^j = n$ it is exactly $t^n$. (Lyon
writes $k$ for $j$; specshade calls the number of squarings ``squarings`` in every method.)

Warnings
--------
Both steps are accurate only near the peak ($x$ small): by Bernoulli's inequality the
approximation lies below $t^n$ (too narrow) for $2^j < n$ and above it (too wide) for
$2^j > n$, and far from the peak the clamp leaves a kink at $x = 2^j$.

References
----------
R. F. Lyon, "Phong shading reformulation for hardware renderer simplification",
Apple Technical Report #43, 1993.
"""

from __future__ import annotations

from ..defaults import MAX_SQUARINGS
from ..forms.base import LobeMethod, Prepared, RuntimeForm
from ..forms.primitives import check_integer_option, pow2_linear_form, squaring_floor


def lyon_arguments(n, squarings: int):
    """The slope $n / 2^j$ (a multiplication by the exact $2^{-j}$), ``j`` squarings, and
    the flush floor."""
    return (n * 0.5**squarings, squarings, squaring_floor(squarings))


def _prepare(n: float, squarings: int = 2) -> Prepared:
    squarings = check_integer_option("squarings", squarings, 0, MAX_SQUARINGS)
    arguments = lyon_arguments(n, squarings)
    return Prepared(
        pow2_linear_form,
        arguments,
        {"squarings": squarings, "power": 2**squarings, "slope": arguments[0]},
    )


def _runtime(squarings: int = 2) -> RuntimeForm:
    squarings = check_integer_option("squarings", squarings, 0, MAX_SQUARINGS)
    return RuntimeForm(
        pow2_linear_form,
        lambda n: lyon_arguments(n, squarings),
        {"squarings": squarings},
        (f"slope = n / 2^{squarings}; {squarings} squarings (option squarings).",),
    )


METHOD = LobeMethod(
    name="lyon",
    formula=r"\max(0, 1 - n(1 - t)/2^j)^{2^j}",
    reference="Lyon (1993), Phong shading reformulation for hardware renderer "
    "simplification, Apple Technical Report #43",
    monotonic=True,
    options={"squarings": 2},
    prepare=_prepare,
    description="Lyon's chord method (1 - n(1-t)/2^j)^(2^j): j squarings, no division",
    runtime=_runtime,
)
