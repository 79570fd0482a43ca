r"""Formula (4) of the source paper, as reconstructed: a power-of-two power of Schlick's lobe.

$$D_4(t) = \left(\frac{t}{k - k t + t}\right)^{2^j},$$

$j$ squarings and $k = k^*(n, j)$ the minimax fit of the relative error on the epicenter.
It rests on $\cos^n = (\cos^{n/2^j})^{2^j}$: Schlick's quotient approximates the lower power
$t^{n/2^j}$, which is flatter and so better matched, and $j$ squarings raise it. With
$2^j = n$ and $k = 1$ it is exact. Cost: one multiplication, two additions and one division
for the quotient, then $j$ multiplications; for $j = 5$ ($a = 2^j = 32$) that is the
paper's "six multiplications in the worst case". One comparison flushes bases so small that
their power would be below $2^{-126}$ to 0 (see ``squaring_floor`` in
``forms.primitives``): it keeps float32 squarings out of the subnormal range, which is very
slow on CPUs.

Policy for $j$ when ``squarings`` is not given: the smallest $j \le$ ``max_squarings``
(default 5) whose fitted error is at most ``target_error`` (default 1/255, one step of an
8-bit display at full intensity); where none reaches it, the $j$ with the smallest error.

A given ``k`` (with ``squarings``) must lie in [1e-6, 1e30], where float32 keeps the quotient
free of 0/0 and inf * 0 (see ``check_lobe_parameter`` in ``forms.primitives``); ``epicenter`` in
[1e-10, 1).

Notes
-----
The paper's typeset formula, its rule for $a$ and its 3.2 % figure were lost; this is the
reconstruction that fits what the text says ("$a = 2^t$", "max(a) = 32 for $n \in [1,256]$",
"six multiplications in the worst case", and reference [4]'s identity).

References
----------
The source paper, formula (4), reconstructed; Schlick (1994).
"""

from __future__ import annotations

from .._validation import validate_epicenter
from ..defaults import EPICENTER, MAX_SQUARINGS, TABLE_MAX_SQUARINGS
from ..fitting.runtime import parameter_fit, parameter_notes, runtime_parameter
from ..fitting.tables import choose_squarings, fitted_parameter
from ..forms.base import LobeMethod, Prepared, RuntimeForm
from ..forms.primitives import (
    FITTED_FORMS,
    check_integer_option,
    check_lobe_parameter,
    check_positive_float,
    fitted_form,
)
from .scaled_schlick import check_runtime_fit

DEFAULT_TARGET_ERROR = 1.0 / 255.0
DEFAULT_MAX_SQUARINGS = TABLE_MAX_SQUARINGS
# The number of squarings when n is a run-time value: it is the shape of the code, and a
# branch on n would diverge between pixels of different materials. 3 is the largest j that
# the policy picks for n <= 256 (every larger n meets the 1/255 target with it); its cost is
# a larger error at small n (2.0 % at n = 1, where j = 0 would be exact).
RUNTIME_SQUARINGS = 3
# The shipped tables hold j = 0..5; the run-time functions of n are fitted to them.
RUNTIME_MAX_SQUARINGS = TABLE_MAX_SQUARINGS


def prepare_pow2(name, n, k, squarings, target_error, max_squarings, epicenter):
    """Shared set-up of ``pow2-schlick`` and ``pow2-linear``: pick ``j``, then fit ``k``."""
    epicenter = validate_epicenter(epicenter)
    max_squarings = check_integer_option("max_squarings", max_squarings, 0, MAX_SQUARINGS)
    target_error = check_positive_float("target_error", target_error, 0.0, 1.0)
    if squarings is None:
        if k is not None:
            raise ValueError("option k needs option squarings: k is fitted for one j")
        squarings = choose_squarings(name, n, target_error, max_squarings, epicenter)
    squarings = check_integer_option("squarings", squarings, 0, MAX_SQUARINGS)
    if k is None:
        k = fitted_parameter(name, n, squarings, epicenter)
    k = check_lobe_parameter("k", k)
    return k, squarings


# The options of pow2-schlick and pow2-linear, and their defaults (squarings None: the policy).
POW2_OPTIONS = {
    "squarings": None,
    "k": None,
    "target_error": DEFAULT_TARGET_ERROR,
    "max_squarings": DEFAULT_MAX_SQUARINGS,
    "epicenter": EPICENTER,
}


def runtime_pow2(name, squarings, k, target_error, max_squarings, epicenter):
    """Shared run-time-``n`` form of ``pow2-schlick`` and ``pow2-linear``: ``j`` fixed by
    ``squarings``, ``k`` a function of ``n`` fitted to the tables."""
    check_runtime_fit(name, "k", k, epicenter)
    for option, value, default in (
        ("target_error", target_error, DEFAULT_TARGET_ERROR),
        ("max_squarings", max_squarings, DEFAULT_MAX_SQUARINGS),
    ):
        if value != default:
            raise ValueError(
                f"option {option} picks j for one n; with a run-time n, j is option squarings"
            )
    j = RUNTIME_SQUARINGS if squarings is None else squarings
    j = check_integer_option("squarings", j, 0, RUNTIME_MAX_SQUARINGS)
    fit = parameter_fit(name, j)
    form, arguments = FITTED_FORMS[name]
    return RuntimeForm(
        form,
        lambda n: arguments(runtime_parameter(fit, n), j),
        {"squarings": j},
        (f"j = {j} squarings for every n (option squarings).",) + parameter_notes(fit, "k"),
    )


def pow2_forms(name: str):
    """``(prepare, runtime)`` of ``pow2-schlick`` or ``pow2-linear``: the same options, the
    same choice of ``j`` and fit of ``k`` (:func:`prepare_pow2`), the same run-time form."""

    def prepare(
        n: float,
        squarings: int | None = None,
        k: float | None = None,
        target_error: float = DEFAULT_TARGET_ERROR,
        max_squarings: int = DEFAULT_MAX_SQUARINGS,
        epicenter: float = EPICENTER,
    ) -> Prepared:
        k, j = prepare_pow2(name, n, k, squarings, target_error, max_squarings, epicenter)
        return fitted_form(name, k, j)

    def runtime(
        squarings=None,
        k=None,
        target_error=DEFAULT_TARGET_ERROR,
        max_squarings=DEFAULT_MAX_SQUARINGS,
        epicenter=EPICENTER,
    ) -> RuntimeForm:
        return runtime_pow2(name, squarings, k, target_error, max_squarings, epicenter)

    return prepare, runtime


_prepare, _runtime = pow2_forms("pow2-schlick")


METHOD = LobeMethod(
    name="pow2-schlick",
    formula=r"(t / (k - k t + t))^{2^j},\ k = k^*(n, j)",
    reference="the source paper's formula (4), reconstructed: Schlick's lobe raised to a "
    "power of two by squarings",
    monotonic=True,
    options=dict(POW2_OPTIONS),
    prepare=_prepare,
    description="formula (4): (t/(k - k t + t))^(2^j), j squarings, minimax-fitted k",
    free_parameter="k",
    runtime=_runtime,
)
