r"""A short polynomial raised to a power of two: $b(x)^{2^j}$, $x = 1 - t$, no division.

$$f(t) = b(x)^{2^j},\qquad b(x) = 1 + c_1 x + c_2 x^2 + \dots + c_d x^d,$$

$d$ = ``degree`` (1 to 4), $j$ = ``squarings``, the $c_k = c_k^*(n, d, j)$ the minimax fit
of ``criterion`` (:mod:`specshade.fitting.families`): ``"relative"``, the largest
$|f/t^n - 1|$ on the epicenter $t^n \ge$ ``epicenter`` (the paper's measure), or
``"absolute"``, the largest $|f - t^n|$ on all of $[0, 1]$. Horner costs $d$
multiplications (each one fused multiply-add), then $j$ squarings: $d + j$ multiplications
and no division. Degree 1 is ``pow2-linear``'s shape, fitted here under either criterion.

$b$ is cut to 0 from its first zero or turning point in $(0, 1]$ on, so the lobe never
rises as $t$ falls; $b(0) = 1$ and $b$ decreases, so the lobe is at most 1 and exactly 1 at
the peak. Under the relative criterion the fit holds $b$ decreasing and positive on the
epicenter, so the cut lies past it. One more comparison flushes bases so small that their
power would be below $2^{-126}$ to 0, as in ``pow2-schlick``.

Defaults: ``degree=3`` and ``squarings=None``, which means $j = 4 - d$ under the relative
criterion and $j = 5 - d$ under the absolute one: four multiplications (relative) or five
(absolute). For degrees 3 and 4 at these budgets (and the plain quartic) every integer
$n \le 1024$ is read from ``data/families.json``; anything else is fitted on demand (a
fraction of a second; about a second for degree 4 under the absolute criterion, which
polishes its fit) and cached. At $n = 256$: 0.00031 % (relative, $d = 3$, $j = 1$)
and 0.11/255 (absolute, $d = 3$, $j = 2$).

With a run-time $n$ (``uniform=True`` in the shader exports) the coefficients and the cut are
the shipped fits, a float32 table of 1024 rows (one per integer $n$) read at $n$ with the
rows of $\lfloor n \rfloor$ and $\lfloor n \rfloor + 1$ blended linearly
(``interpolated_row`` in ``forms.primitives``), and the formula is this one. Only the
shipped columns are accepted (degree 3 or 4 at the relative or absolute budgets above, and
the plain quartic; epicenter 0.6); other options are refused. At integer $n$ the lobe is
the fixed-$n$ one; between integers it is not a minimax fit, and its error, measured over
$n = k + 1/4, 1/2, 3/4$, is in the shader's comment: largest between $n = 1$ and $2$, where
neighbouring fits differ most, and close to the fixed-$n$ error from $n = 16$ on.

Warnings
--------
Between integer $n$ the blended cut can lie a little past the blended base's turning point,
so that the lobe rises again by up to $4 \cdot 10^{-5}$ (the plain quartic, relative, $n$
between 4 and 5), far below one 8-bit step.

The coefficients grow like $(n/2^j)^k$ (about $10^{10}$ for $d = 4$, $j = 0$,
$n = 1024$); float32 holds them, and the Horner form keeps the rounding relative to the
value, but a pure polynomial ($j = 0$) of high $n$ is far less accurate than one of the
same cost with squarings. Outside the epicenter the relative fit is not held to anything
but monotonicity.

References
----------
The $\cos^n = (\cos^{n/2^j})^{2^j}$ identity of the paper's ref. [4]; Lyon (1993) for
degree 1; the polynomial base and its minimax fit are specshade's own.
"""

from __future__ import annotations

from ..defaults import EPICENTER, MAX_SQUARINGS
from ..fitting.family_tables import (
    check_runtime_epicenter,
    column_notes,
    column_runtime,
    fitted_family,
    tabulated_runtime_columns,
)
from ..forms.base import LobeMethod, Prepared, RuntimeForm
from ..forms.families import (
    check_criterion_option,
    check_family_options,
    high_first,
    pow2_poly_form,
)
from ..forms.primitives import check_integer_option, squaring_floor

MAX_DEGREE = 4


def default_squarings(degree: int, criterion: str) -> int:
    """$j = 4 - d$ (relative) or $5 - d$ (absolute), at least 0: the tabulated budgets.

    Examples
    --------
    >>> default_squarings(3, "relative"), default_squarings(3, "absolute")
    (1, 2)
    """
    return max(0, (4 if criterion == "relative" else 5) - degree)


def _checked_options(degree, squarings, criterion, epicenter) -> tuple:
    """``(degree, squarings, criterion, epicenter)`` checked, the squarings defaulted."""
    degree = check_integer_option("degree", degree, 1, MAX_DEGREE)
    if squarings is None:
        squarings = default_squarings(degree, check_criterion_option(criterion))
    criterion, epicenter, squarings = check_family_options(
        criterion, epicenter, squarings, 0, MAX_SQUARINGS
    )
    return degree, squarings, criterion, epicenter


def _prepare(
    n: float,
    degree: int = 3,
    squarings: int | None = None,
    criterion: str = "relative",
    epicenter: float = EPICENTER,
) -> Prepared:
    degree, squarings, criterion, epicenter = _checked_options(
        degree, squarings, criterion, epicenter
    )
    fit = fitted_family("pow2-poly", n, (degree,), squarings, criterion, epicenter)
    return Prepared(
        pow2_poly_form,
        (high_first(fit.coefficients), fit.cut, squarings, squaring_floor(squarings)),
        {
            "coefficients": list(fit.coefficients),
            "cut": fit.cut,
            "degree": degree,
            "squarings": squarings,
            "criterion": criterion,
            "error": fit.error,
        },
    )


def _runtime(
    degree: int = 3,
    squarings: int | None = None,
    criterion: str = "relative",
    epicenter: float = EPICENTER,
) -> RuntimeForm:
    degree, squarings, criterion, _ = _checked_options(degree, squarings, criterion, EPICENTER)
    check_runtime_epicenter(METHOD.name, criterion, epicenter)
    columns = tabulated_runtime_columns(METHOD.name)
    if ((degree,), squarings, criterion) not in columns:
        accepted = "; ".join(f"degree {d} with squarings {j} ({c})" for (d,), j, c in columns)
        raise ValueError(
            f"options degree = {degree}, squarings = {squarings}, criterion = {criterion}: "
            f"with a run-time n, {METHOD.name} takes the tabulated columns: {accepted}"
        )
    formula, arguments = column_runtime(METHOD.name, (degree,), squarings, criterion)
    return RuntimeForm(
        formula,
        arguments,
        {"degree": degree, "squarings": squarings, "criterion": criterion},
        column_notes(METHOD.name, (degree,), squarings, criterion),
    )


METHOD = LobeMethod(
    name="pow2-poly",
    formula=r"(1 + c_1 x + \dots + c_d x^d)^{2^j},\ x = 1 - t,\ c = c^*(n, d, j)",
    reference="specshade: a minimax-fitted polynomial base raised by squarings "
    "(ref. [4]'s identity; Lyon 1993 for d = 1)",
    monotonic=True,
    options={"degree": 3, "squarings": None, "criterion": "relative", "epicenter": EPICENTER},
    prepare=_prepare,
    description="b(1-t)^(2^j), b a fitted polynomial of degree 1-4 (Horner), no division",
    free_parameter="coefficients",
    runtime=_runtime,
)
