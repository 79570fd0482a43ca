r"""Schlick's rational approximation $t / (n - n t + t)$ (Schlick 1994).

It needs only $t = N \cdot H$ and $n$, never the angle, and it falls monotonically; it
matches $t^n$ only at the very centre of the highlight, and its maximum relative error on
the epicenter grows with $n$.

References
----------
C. Schlick, "A fast alternative to Phong's specular model", Graphics Gems IV,
pp. 385-387, 1994.
"""

from __future__ import annotations

from ..forms.base import LobeMethod
from ..forms.primitives import forms_of_n, schlick_quotient


def schlick_arguments(n):
    """$t / (n - n t + t) = t / (1 + (n - 1)(1 - t))$: the constant $c = n - 1$."""
    return (n - 1.0,)


_prepare, _runtime = forms_of_n(schlick_quotient, schlick_arguments, ("c = n - 1.",))


METHOD = LobeMethod(
    name="schlick",
    formula=r"t / (n - n t + t)",
    reference="Schlick (1994), A fast alternative to Phong's specular model, Graphics Gems IV",
    monotonic=True,
    options={},
    prepare=_prepare,
    description="Schlick's rational lobe t/(n - n t + t): one division, no angle",
    runtime=_runtime,
)
