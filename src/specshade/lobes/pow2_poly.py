r"""A short polynomial raised to a power of two: $b(x)^{2^j}$, $x = 1 - t$, no division.

$$f(t) = b(x)^{2^j},\qquad b(x) = 1 + c_1 x + c_2 x^2 + \dots + c_d x^d,$$

$d$ = ``degree`` (1 to 4), $j$ = ``squarings``, the $c_k = c_k^*(n, d, j)$ the minimax fit
of ``criterion`` (:mod:`specshade.fitting.families`): ``"relative"``, the largest
$|f/t^n - 1|$ on the epicenter $t^n \ge$ ``epicenter`` (the paper's measure) subject to
$|f - t^n| \le$ ``max_absolute_error`` on all of $[0, 1]$ (default 1/255; ``None``: no
bound); ``"absolute"``, the largest $|f - t^n|$ on all of $[0, 1]$; or ``"display"``, the
largest difference in 8-bit sRGB steps between the encodings of $f$ and $t^n$ on
$[0, 1]$. Horner costs $d$ multiplications (each one fused multiply-add), then $j$
squarings: $d + j$ multiplications and no division. Degree 1 is ``pow2-linear``'s shape,
fitted here under any criterion.

Every lobe is continuous: the fit holds $b$ decreasing until it meets 0, or until its power
is at most a quarter of an 8-bit step, and $b$ is cut to 0 from there on, so the lobe never
rises as $t$ falls and never falls by more than that at once; $b(0) = 1$ and $b$ decreases,
so the lobe is at most 1 and exactly 1 at the peak. One more comparison flushes bases so
small that their power would be below $2^{-126}$ to 0, as in ``pow2-schlick``. Where the
bound is out of the form's reach (the plain quartic, four multiplications, errs 3 to
7/255 at best for most $n$), the relative fit holds 1.01 times the smallest bound it meets,
and its ``params`` say so (``least_bound``); :func:`specshade.fit` and
:func:`specshade.best` refuse or pass over such a fit.

Defaults: ``degree=3`` and ``squarings=None``, which means $j = 4 - d$ under the relative
criterion, $j = 5 - d$ under the absolute one and $j = 6 - d$ under the display one: four,
five or six multiplications. Degree 3 at the relative budget, degrees 3 and 4 at the
absolute one are read from ``data/families.json`` for every
integer $n \le 1024$; anything else is fitted on demand (about a second, a few under the
display criterion or with degree 4, which polishes its fit) and cached.

With a run-time $n$ (``uniform=True`` in the shader exports) the coefficients and the cut are
the shipped fits, a float32 table of 1024 rows (one per integer $n$) read at $n$ with the
rows of $\lfloor n \rfloor$ and $\lfloor n \rfloor + 1$ blended linearly
(``interpolated_row`` in ``forms.primitives``), and the formula is this one. Only the
shipped columns are accepted (degree 3 at the relative budget, epicenter 0.6 and the default
bound; degrees 3 and 4 at the absolute budget); other options are
refused. At integer $n$ the lobe is
the fixed-$n$ one; between integers it is not a minimax fit, and its error, measured over
$n = k + 1/4, 1/2, 3/4$, is in the shader's comment: largest between $n = 1$ and $2$, where
neighbouring fits differ most, and close to the fixed-$n$ error from $n = 16$ on.

Warnings
--------
The coefficients grow like $(n/2^j)^k$ (about $10^{10}$ for $d = 4$, $j = 0$,
$n = 1024$); float32 holds them, and the Horner form keeps the rounding relative to the
value, but a pure polynomial ($j = 0$) of high $n$ is far less accurate than one of the
same cost with squarings. The relative fit is held to its bound outside the epicenter, and
to nothing finer: at four multiplications that bound costs it most of its accuracy on the
epicenter (0.0003 % unbounded, a few tenths of a percent under 1/255).

References
----------
The $\cos^n = (\cos^{n/2^j})^{2^j}$ identity of the paper's ref. [4]; Lyon (1993) for
degree 1; the polynomial base and its minimax fit are specshade's own.
"""

from __future__ import annotations

from ..defaults import EPICENTER, MAX_ABSOLUTE_ERROR, MAX_SQUARINGS
from ..fitting.family_tables import (
    check_runtime_bound,
    check_runtime_epicenter,
    column_notes,
    column_runtime,
    fit_bounds,
    fitted_family,
    tabulated_runtime_columns,
)
from ..forms.base import LobeMethod, Prepared, RuntimeForm
from ..forms.families import (
    check_bound_option,
    check_criterion_option,
    check_family_options,
    high_first,
    pow2_poly_form,
)
from ..forms.primitives import check_integer_option, squaring_floor

MAX_DEGREE = 4


def default_squarings(degree: int, criterion: str) -> int:
    """$j = 4 - d$ (relative), $5 - d$ (absolute) or $6 - d$ (display), at least 0.

    Examples
    --------
    >>> [default_squarings(3, c) for c in ("relative", "absolute", "display")]
    [1, 2, 3]
    """
    budget = {"relative": 4, "absolute": 5, "display": 6}[criterion]
    return max(0, budget - degree)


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
    max_absolute_error: float | None = MAX_ABSOLUTE_ERROR,
) -> Prepared:
    degree, squarings, criterion, epicenter = _checked_options(
        degree, squarings, criterion, epicenter
    )
    bound = check_bound_option(max_absolute_error)
    fit = fitted_family("pow2-poly", n, (degree,), squarings, criterion, epicenter, bound)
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
            **fit_bounds(fit),
        },
    )


def _runtime(
    degree: int = 3,
    squarings: int | None = None,
    criterion: str = "relative",
    epicenter: float = EPICENTER,
    max_absolute_error: float | None = MAX_ABSOLUTE_ERROR,
) -> RuntimeForm:
    degree, squarings, criterion, _ = _checked_options(degree, squarings, criterion, EPICENTER)
    check_runtime_epicenter(METHOD.name, criterion, epicenter)
    check_runtime_bound(METHOD.name, criterion, max_absolute_error)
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
    options={
        "degree": 3,
        "squarings": None,
        "criterion": "relative",
        "epicenter": EPICENTER,
        "max_absolute_error": MAX_ABSOLUTE_ERROR,
    },
    prepare=_prepare,
    description="b(1-t)^(2^j), b a fitted polynomial of degree 1-4 (Horner), no division",
    free_parameter="coefficients",
    runtime=_runtime,
)
