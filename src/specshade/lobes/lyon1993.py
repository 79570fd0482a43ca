r"""Lyon's chord-length lobe $(1 - x/2^k)^{2^k}$, $x = n(1 - t)$ (Lyon 1993).

Lyon replaces the angle by the chord between the two unit vectors: for Blinn's lobe
$|N - H|^2/2 = 1 - N \cdot H = 1 - t$, so $x = n |N - H|^2 / 2 = n (1 - t)$, and
$\cos^n\theta \approx e^{-x} \approx (1 - x/2^k)^{2^k}$, clamped at 0 where $x > 2^k$. It is
``k`` squarings and no division; for $2^k = n$ it is exactly $t^n$.

Warnings
--------
Both steps are accurate only near the peak ($x$ small): by Bernoulli's inequality the
approximation lies below $t^n$ (too narrow) for $2^k < n$ and above it (too wide) for
$2^k > n$, and far from the peak the clamp leaves a kink at $x = 2^k$.

References
----------
R. F. Lyon, "Phong shading reformulation for hardware renderer simplification",
Apple Technical Report #43, 1993.
"""

from __future__ import annotations

from ._base import LobeMethod, Prepared, RuntimeForm
from ._forms import check_integer_option, pow2_linear_form, squaring_floor

MAX_K = 10


def lyon_arguments(n, k: int):
    """The slope $n / 2^k$ (a multiplication by the exact $2^{-k}$), ``k`` squarings, and
    the flush floor."""
    return (n * 0.5**k, k, squaring_floor(k))


def _prepare(n: float, k: int = 2) -> Prepared:
    k = check_integer_option("k", k, 0, MAX_K)
    arguments = lyon_arguments(n, k)
    return Prepared(pow2_linear_form, arguments, {"k": k, "slope": arguments[0]})


def _runtime(k: int = 2) -> RuntimeForm:
    k = check_integer_option("k", k, 0, MAX_K)
    return RuntimeForm(
        pow2_linear_form,
        lambda n: lyon_arguments(n, k),
        {"k": k},
        (f"slope = n / 2^{k}; {k} squarings (option k).",),
    )


METHOD = LobeMethod(
    name="lyon",
    formula=r"\max(0, 1 - n(1 - t)/2^k)^{2^k}",
    reference="Lyon (1993), Phong shading reformulation for hardware renderer "
    "simplification, Apple Technical Report #43",
    monotonic=True,
    options={"k": 2},
    prepare=_prepare,
    description="Lyon's chord method (1 - n(1-t)/2^k)^(2^k): k squarings, no division",
    runtime=_runtime,
)
