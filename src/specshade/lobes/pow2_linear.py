r"""Lyon's shape with a fitted slope: $\max(0, 1 - k(1 - t))^{2^j}$.

Lyon (1993) uses the slope $n/2^j$; here $k = k^*(n, j)$ is the minimax fit of the relative
error on the epicenter instead. No division: one multiplication and two additions for the
base, one comparison for the clamp, and $j$ squarings. Same ``squarings`` policy and the
same ranges of ``k`` ([1e-6, 1e30]) and ``epicenter`` ([1e-10, 1)) as ``pow2-schlick``.

Notes
-----
Compared with ``pow2-schlick`` at the same $j$ it saves the division but its base is a
straight line in $t$, while Schlick's quotient bends like $t^{n/2^j}$; the report compares
the two side by side at every $j$.

References
----------
Lyon (1993), Apple Technical Report #43; the fitted slope is specshade's own.
"""

from __future__ import annotations

from ..forms.base import LobeMethod
from .pow2_schlick import POW2_OPTIONS, pow2_forms

_prepare, _runtime = pow2_forms("pow2-linear")


METHOD = LobeMethod(
    name="pow2-linear",
    formula=r"\max(0, 1 - k(1 - t))^{2^j},\ k = k^*(n, j)",
    reference="Lyon (1993) with a minimax-fitted slope (specshade)",
    monotonic=True,
    options=dict(POW2_OPTIONS),
    prepare=_prepare,
    description="Lyon's shape with a fitted slope: max(0, 1 - k(1-t))^(2^j), no division",
    free_parameter="k",
    runtime=_runtime,
)
