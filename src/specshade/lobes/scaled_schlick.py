r"""Formula (3) of the source paper, as reconstructed: Schlick's lobe with a fitted scale.

$$D_3(t) = \frac{t}{a - a t + t},$$

with $a = a^*(n)$ the minimax fit of the relative error on the highlight's epicenter
($t^n \ge 0.6$). For $a = n$ it is Schlick's formula; the fit gives $a^*/n$ between about
1 and 1.25. One multiplication, two additions, one division. A given ``a`` must lie in
[1e-6, 1e30], where float32 keeps the quotient free of 0/0 and inf * 0 (see
``check_lobe_parameter`` in ``forms.primitives``); ``epicenter`` in [1e-10, 1).

Notes
-----
The paper's typeset formula was lost; the text says it is a modification of Schlick's
formula with one parameter $a$ chosen from $n$ (its Fig. 5 plots the $a$ that minimizes the
deviation on the epicenter) and a maximum relative error of at most 2 %. This is the
reconstruction that fits those facts; it is a reconstruction, not a transcription.

References
----------
The source paper, formula (3); Schlick (1994).
"""

from __future__ import annotations

from .._validation import validate_epicenter
from ..defaults import EPICENTER
from ..fitting.runtime import parameter_fit, parameter_notes, runtime_parameter
from ..fitting.tables import fitted_parameter
from ..forms.base import LobeMethod, Prepared, RuntimeForm
from ..forms.primitives import (
    check_lobe_parameter,
    fitted_form,
    scaled_schlick_arguments,
    schlick_quotient,
)


def _prepare(n: float, a: float | None = None, epicenter: float = EPICENTER) -> Prepared:
    epicenter = validate_epicenter(epicenter)
    if a is None:
        a = fitted_parameter("scaled-schlick", n, None, epicenter)
    return fitted_form("scaled-schlick", check_lobe_parameter("a", a), None)


def check_runtime_fit(name: str, fixed: str, value, epicenter) -> None:
    """Refuse, for a run-time ``n``, a fitted parameter given by value and an epicenter other
    than the shipped tables' 0.6 (the functions of ``n`` are fitted to those tables)."""
    if value is not None:
        raise ValueError(
            f"option {fixed} of {name!r} depends on n: it cannot be fixed when n is a run-time "
            f"value"
        )
    if validate_epicenter(epicenter) != RUNTIME_EPICENTER:
        raise ValueError(
            f"a run-time n uses the shipped tables, fitted for epicenter {RUNTIME_EPICENTER}, "
            f"not {epicenter!r}"
        )


RUNTIME_EPICENTER = EPICENTER


def _runtime(a: float | None = None, epicenter: float = EPICENTER) -> RuntimeForm:
    check_runtime_fit("scaled-schlick", "a", a, epicenter)
    fit = parameter_fit("scaled-schlick", None)
    return RuntimeForm(
        schlick_quotient,
        lambda n: scaled_schlick_arguments(runtime_parameter(fit, n)),
        {},
        parameter_notes(fit, "a"),
    )


METHOD = LobeMethod(
    name="scaled-schlick",
    formula=r"t / (a - a t + t),\ a = a^*(n)\ \text{(minimax on the epicenter)}",
    reference="the source paper's formula (3), reconstructed: Schlick's lobe with a fitted a",
    monotonic=True,
    options={"a": None, "epicenter": EPICENTER},
    prepare=_prepare,
    description="formula (3): Schlick's lobe t/(a - a t + t) with a minimax-fitted a",
    free_parameter="a",
    runtime=_runtime,
)
