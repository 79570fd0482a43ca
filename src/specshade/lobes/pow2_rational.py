r"""A short rational function raised to a power of two: $(p(x)/q(x))^{2^j}$, $x = 1 - t$.

$$f(t) = \left(\frac{1 + p_1 x + \dots}{1 + q_1 x + \dots}\right)^{2^j}$$

with degrees (``numerator_degree``, ``denominator_degree``) one of (1, 1), (2, 1) and
(1, 2), and the coefficients the minimax fit of ``criterion`` (as ``pow2-poly``). It
generalizes Schlick's quotient: ``pow2-schlick``'s $t/(k - kt + t)$ is $(1 - x)/(1 + (k-1)x)$,
the (1, 1) case with $p_1 = -1$ held fixed. Cost: both Horner chains
(``numerator_degree + denominator_degree`` multiplications), one division, $j$ squarings.

Defaults: (1, 1) and ``squarings=None``, which gives $j = 6 - p - q$: the paper's budget of
six multiplications and one division. For these defaults every integer $n \le 1024$ is read
from ``data/families.json`` under both criteria (epicenter 0.6): at $n = 256$, 0.00017 %
(relative) and 0.025/255 (absolute). Anything else is fitted on demand (a fraction of a
second) and cached.

With a run-time $n$ (``uniform=True`` in the shader exports) $p_1$, $q_1$ and the cut are the
shipped fits, a float32 table of 1024 rows of three, read at $n$ with the rows of
$\lfloor n \rfloor$ and $\lfloor n \rfloor + 1$ blended linearly (``interpolated_row`` in
``forms.primitives``), into this formula: the fixed-$n$ lobe at integer $n$. Only the
shipped columns are accepted (degrees (1, 1), four squarings, either criterion; epicenter
0.6). Between integers, measured over $n = k + 1/4, 1/2, 3/4$: relative, at most 0.061 % (at
$n = 1.25$, 0.019 % above the larger fixed-$n$ error of $k$ and $k + 1$) and 0.00022 %
above it from $n = 16$ on; absolute, at most 5.4/255 (at $n = 1.25$) and 0.0004/255 above
the neighbouring fits. The shader's comment gives these figures as measured; the lobe
did not rise anywhere on those $n$.

The denominator is held at or above $10^{-3}$ on all of $[0, 1]$ (no pole); the base is cut
to 0 from its first zero or turning point on, so the lobe is monotone, at most 1 and exactly
1 at the peak; bases under the squaring floor are flushed to 0, as in ``pow2-schlick``.

Warnings
--------
Where a division costs as much as several multiplications (most GPUs: a reciprocal and a
multiply), ``pow2-poly`` of one more degree reaches the same error for less; see
``specshade best``.

References
----------
Schlick (1994); the source paper's formula (4), reconstructed, which it generalizes.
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
    check_family_options,
    high_first,
    pow2_rational_form,
)
from ..forms.primitives import check_integer_option, squaring_floor

DEGREES = ((1, 1), (2, 1), (1, 2))


def _check_options(numerator_degree, denominator_degree, squarings, criterion, epicenter):
    """``(p, q, squarings, criterion, epicenter)`` checked, ``squarings=None`` as $6 - p - q$."""
    p = check_integer_option("numerator_degree", numerator_degree, 1, 2)
    q = check_integer_option("denominator_degree", denominator_degree, 1, 2)
    if (p, q) not in DEGREES:
        raise ValueError(
            f"options numerator_degree = {p}, denominator_degree = {q}: the degrees must be "
            "one of " + ", ".join(f"({a}, {b})" for a, b in DEGREES)
        )
    if squarings is None:
        squarings = 6 - p - q
    criterion, epicenter, squarings = check_family_options(
        criterion, epicenter, squarings, 0, MAX_SQUARINGS
    )
    return p, q, squarings, criterion, epicenter


def _prepare(
    n: float,
    numerator_degree: int = 1,
    denominator_degree: int = 1,
    squarings: int | None = None,
    criterion: str = "relative",
    epicenter: float = EPICENTER,
    max_absolute_error: float | None = MAX_ABSOLUTE_ERROR,
) -> Prepared:
    p, q, squarings, criterion, epicenter = _check_options(
        numerator_degree, denominator_degree, squarings, criterion, epicenter
    )
    bound = check_bound_option(max_absolute_error)
    fit = fitted_family("pow2-rational", n, (p, q), squarings, criterion, epicenter, bound)
    numerator, denominator = fit.coefficients[:p], fit.coefficients[p:]
    return Prepared(
        pow2_rational_form,
        (
            high_first(numerator),
            high_first(denominator),
            fit.cut,
            squarings,
            squaring_floor(squarings),
        ),
        {
            "numerator": list(numerator),
            "denominator": list(denominator),
            "cut": fit.cut,
            "degrees": [p, q],
            "squarings": squarings,
            "criterion": criterion,
            "error": fit.error,
            **fit_bounds(fit),
        },
    )


def _runtime(
    numerator_degree: int = 1,
    denominator_degree: int = 1,
    squarings: int | None = None,
    criterion: str = "relative",
    epicenter: float = EPICENTER,
    max_absolute_error: float | None = MAX_ABSOLUTE_ERROR,
) -> RuntimeForm:
    p, q, squarings, criterion, _ = _check_options(
        numerator_degree, denominator_degree, squarings, criterion, EPICENTER
    )
    check_runtime_epicenter(METHOD.name, criterion, epicenter)
    check_runtime_bound(METHOD.name, criterion, max_absolute_error)
    columns = tabulated_runtime_columns(METHOD.name)
    if ((p, q), squarings, criterion) not in columns:
        accepted = "; ".join(
            f"degrees ({a}, {b}) with squarings {j} ({c})" for (a, b), j, c in columns
        )
        raise ValueError(
            f"options numerator_degree = {p}, denominator_degree = {q}, squarings = "
            f"{squarings}, criterion = {criterion}: with a run-time n, {METHOD.name} takes "
            f"the tabulated columns: {accepted}"
        )
    formula, arguments = column_runtime(METHOD.name, (p, q), squarings, criterion)
    return RuntimeForm(
        formula,
        arguments,
        {"degrees": [p, q], "squarings": squarings, "criterion": criterion},
        column_notes(METHOD.name, (p, q), squarings, criterion),
    )


METHOD = LobeMethod(
    name="pow2-rational",
    formula=r"(p(x)/q(x))^{2^j},\ x = 1 - t,\ (\deg p, \deg q) \in \{(1,1), (2,1), (1,2)\}",
    reference="specshade: Schlick's (1994) quotient generalized, minimax-fitted, raised by "
    "squarings",
    monotonic=True,
    options={
        "numerator_degree": 1,
        "denominator_degree": 1,
        "squarings": None,
        "criterion": "relative",
        "epicenter": EPICENTER,
        "max_absolute_error": MAX_ABSOLUTE_ERROR,
    },
    prepare=_prepare,
    description="(p(1-t)/q(1-t))^(2^j), p/q a fitted rational of degrees (1,1), (2,1), (1,2)",
    free_parameter="coefficients",
    runtime=_runtime,
)
