r"""The exact lobe $t^n$ (Blinn 1977), evaluated with ``pow``.

References
----------
J. F. Blinn, "Models of light reflection for computer synthesized pictures",
SIGGRAPH 1977, pp. 192-198.
"""

from __future__ import annotations

import numpy as np

from ..forms.base import LobeMethod
from ..forms.primitives import forms_of_n


def exact_formula(t, n):
    r"""$t^n$ by one call of ``pow``."""
    return np.power(t, n)


def exact_arguments(n):
    """The formula's constant: ``n`` itself."""
    return (n,)


_prepare, _runtime = forms_of_n(exact_formula, exact_arguments, ("n: the exponent itself.",))


METHOD = LobeMethod(
    name="exact",
    formula=r"t^n",
    reference="Blinn (1977), Models of light reflection for computer synthesized pictures",
    monotonic=True,
    options={},
    prepare=_prepare,
    description="the exact lobe t**n by pow (the reference every method is measured against)",
    runtime=_runtime,
)
