r"""Kuijk and Blake's piecewise quadratic in the angle (Kuijk & Blake 1989).

With $\alpha = \arccos t$,

$$f(\alpha) = \begin{cases} 1 - \alpha^2/(ab) & \alpha < a\\
(\alpha - b)^2 / (b(b - a)) & a \le \alpha < b\\ 0 & \alpha \ge b\end{cases}$$

continuous with a continuous derivative, and

$$a = \frac{n + 5.6}{n(0.09 n + 5.2)},\qquad b = \frac{n + 65}{5 n + 31.7}.$$

The 1989 paper prints the two constants swapped; these are Kuijk's correction
(comp.graphics.research, 19 September 1991). ``constants="printed"`` gives the swapped pair
for comparison: then $a > b$, the middle piece is empty, and the lobe is the single parabola
$1 - \alpha^2/(ab)$ clamped at 0, which has a kink where it meets 0 and is far too narrow:
it ends at $\alpha = \sqrt{ab}$, where $\cos^n\alpha$ is still above 0.2 for $n$ in [2, 128]
(see the report's Kuijk-Blake figure). ``"corrected"`` is the default.

Warnings
--------
It needs the angle, an ``arccos`` per pixel. The corrected constants hold the relative error
on the epicenter under 3 % for $n$ up to about 160; past that the second piece is too wide
($b$ tends to 0.2 while the lobe narrows like $1/\sqrt n$) and the error grows (about 8 % at
$n = 256$, 27 % at $n = 1024$).

References
----------
A. A. M. Kuijk and E. H. Blake, "Faster Phong shading via angular interpolation",
Computer Graphics Forum 8(4), pp. 315-324, 1989; F. Kuijk, "(R.V)^n in the Phong lighting
model", comp.graphics.research, 19 September 1991.
"""

from __future__ import annotations

import numpy as np

from .._ops import where_less
from .._validation import validate_choice
from ..forms.base import LobeMethod, Prepared, RuntimeForm

CONSTANTS = ("corrected", "printed")


def kuijk_blake_constants(n: float, constants: str = "corrected") -> tuple[float, float]:
    """The pair ``(a, b)`` in radians; ``"printed"`` swaps them as the 1989 paper did.

    Examples
    --------
    >>> a, b = kuijk_blake_constants(1.0)
    >>> round(a, 4), round(b, 4)
    (1.2476, 1.7984)
    """
    a = (n + 5.6) / (n * (0.09 * n + 5.2))
    b = (n + 65.0) / (5.0 * n + 31.7)
    if constants == "printed":
        return b, a
    return a, b


def kuijk_blake_formula(t, a, inner, outer, b):
    r"""$1 - \alpha^2/(ab)$ for $\alpha < a$, else $(b - \min(\alpha, b))^2/(b(b-a))$."""
    alpha = np.arccos(t)
    near = 1.0 - inner * (alpha * alpha)
    gap = b - np.minimum(alpha, b)
    far = outer * (gap * gap)
    return np.maximum(where_less(alpha, a, near, far), 0.0)


def kuijk_blake_arguments(n, constants: str = "corrected") -> tuple:
    """The formula's constants ``(a, 1/(ab), 1/(b(b - a)), b)`` from ``n``: a Python number
    or a run-time value (numpy array, traced), for which the test is a select."""
    a, b = kuijk_blake_constants(n, constants)
    inner = 1.0 / (a * b)
    # With the printed (swapped) pair b < a: the far piece is never reached for alpha < a and
    # is 0 beyond, since min(alpha, b) = b there.
    if isinstance(a, float):
        outer = 1.0 / (b * (b - a)) if b > a else 0.0
    else:
        outer = where_less(a, b, 1.0 / (b * (b - a)), np.float32(0.0))
    return a, inner, outer, b


def _checked_constants(constants) -> str:
    return validate_choice(constants, CONSTANTS, "option constants")


def _prepare(n: float, constants: str = "corrected") -> Prepared:
    constants = _checked_constants(constants)
    arguments = kuijk_blake_arguments(n, constants)
    a, b = arguments[0], arguments[3]
    return Prepared(kuijk_blake_formula, arguments, {"a": a, "b": b, "constants": constants})


def _runtime(constants: str = "corrected") -> RuntimeForm:
    constants = _checked_constants(constants)
    return RuntimeForm(
        kuijk_blake_formula,
        lambda n: kuijk_blake_arguments(n, constants),
        {"constants": constants},
        ("a(n), b(n): the closed forms, computed in float32.",),
    )


METHOD = LobeMethod(
    name="kuijk-blake",
    formula=r"1 - \alpha^2/(ab)\ (\alpha<a);\ (\alpha-b)^2/(b(b-a))\ (a\le\alpha<b);\ 0",
    reference="Kuijk & Blake (1989), Faster Phong shading via angular interpolation, "
    "Computer Graphics Forum 8(4); constants as corrected by Kuijk (1991)",
    monotonic=True,
    options={"constants": "corrected"},
    prepare=_prepare,
    description="Kuijk-Blake piecewise quadratic in the angle (needs arccos)",
    runtime=_runtime,
)
