r"""The spherical Gaussian: $2^{\lambda (t - 1)}$, one multiplication and one ``exp2``.

$$f(t) = 2^{\lambda (t - 1)} = e^{-\lambda \ln 2\,(1 - t)},$$

the form of Lagarde (2012) and of Unreal Engine's mobile ``PhongApprox``, which take
$\lambda = n/\ln 2$ (the tangent of $\ln t^n$ at the peak, $-n(1 - t)$). Here $\lambda$ is
the minimax fit of ``criterion`` (as ``pow2-poly``), or given as ``rate``. Cost: one
multiplication, one addition and one ``exp2``, a transcendental that GPUs run in one
special-function instruction; no division. The lobe decreases on all of $[0, 1]$, is
exactly 1 at the peak and never 0 (at $t = 0$ it is $2^{-\lambda}$).

It loses where transcendentals are dear: with none allowed it is not a candidate at all.
At $n = 256$ it reaches 0.0087 % (relative; ``pow2-poly`` has 0.0051 % at four
multiplications) and 0.13/255 (absolute; ``pow2-poly`` has 0.86/255 at four and 0.11/255
at five), for one multiplication and one ``exp2``. It is poor at small $n$: 2.2 % and
37/255 at $n = 1$.

``rate`` must lie in $[10^{-6}, 10^{6}]$; shipped tables hold the fitted $\lambda$ for every
integer $n \le 1024$ under both criteria (epicenter 0.6).

With a run-time $n$ (``uniform=True`` in the shader exports) $\lambda$ comes from the shipped
fits, a float32 table of 1024 rows read at $n$ with the rows of $\lfloor n \rfloor$ and
$\lfloor n \rfloor + 1$ blended linearly; ``rate`` is refused. $\lambda^*(n)$ is nearly
linear in $n$, so the blend costs nothing measurable (its excess over the neighbouring fits'
error is in the shader's comment, a few float32 roundings), and at integer $n$ the lobe is the
fixed-$n$ one. A closed form was measured as well: $n$ times a polynomial in $1/n$ matches the
table's lobe only from degree 4 (relative) or 8 (absolute) on, for about as many operations
as the table read, and is not the fixed-$n$ lobe at integer $n$; the table it is.

References
----------
S. Lagarde, "Spherical Gaussian approximation for Blinn-Phong, Phong and Fresnel", 2012;
B. Karis, "Physically Based Shading on Mobile", Unreal Engine blog, 2014.
"""

from __future__ import annotations

from ..defaults import EPICENTER, MAX_ABSOLUTE_ERROR
from ..fitting.family_tables import (
    check_runtime_bound,
    check_runtime_epicenter,
    column_notes,
    column_runtime,
    fit_bounds,
    fitted_family,
)
from ..forms.base import LobeMethod, Prepared, RuntimeForm
from ..forms.families import (
    check_bound_option,
    check_family_options,
    spherical_gaussian_form,
)
from ..forms.primitives import check_real_option

RATE_RANGE = (1e-6, 1e6)


def _prepare(
    n: float,
    rate: float | None = None,
    criterion: str = "relative",
    epicenter: float = EPICENTER,
    max_absolute_error: float | None = MAX_ABSOLUTE_ERROR,
) -> Prepared:
    criterion, epicenter, _ = check_family_options(criterion, epicenter, 0, 0, 0)
    bound = check_bound_option(max_absolute_error)
    params: dict = {}
    if rate is None:
        fit = fitted_family("spherical-gaussian", n, (), 0, criterion, epicenter, bound)
        rate = fit.coefficients[0]
        params = {"error": fit.error, **fit_bounds(fit)}
    else:
        rate = check_real_option("rate", rate, *RATE_RANGE)
    params = {"rate": rate, "criterion": criterion, **params}
    return Prepared(spherical_gaussian_form, (rate,), params)


def _runtime(
    rate: float | None = None,
    criterion: str = "relative",
    epicenter: float = EPICENTER,
    max_absolute_error: float | None = MAX_ABSOLUTE_ERROR,
) -> RuntimeForm:
    criterion, _, _ = check_family_options(criterion, EPICENTER, 0, 0, 0)
    check_runtime_bound(METHOD.name, criterion, max_absolute_error)
    if rate is not None:
        raise ValueError(
            "option rate is one lambda for one n: with a run-time n, spherical-gaussian takes "
            "lambda(n) from the shipped fits (leave rate unset)"
        )
    check_runtime_epicenter(METHOD.name, criterion, epicenter)
    formula, arguments = column_runtime(METHOD.name, (), 0, criterion)
    return RuntimeForm(
        formula, arguments, {"criterion": criterion}, column_notes(METHOD.name, (), 0, criterion)
    )


METHOD = LobeMethod(
    name="spherical-gaussian",
    formula=r"2^{\lambda (t - 1)},\ \lambda = \lambda^*(n)",
    reference="Lagarde (2012); Karis (2014), Unreal Engine's mobile PhongApprox; "
    "lambda minimax-fitted (specshade)",
    monotonic=True,
    options={
        "rate": None,
        "criterion": "relative",
        "epicenter": EPICENTER,
        "max_absolute_error": MAX_ABSOLUTE_ERROR,
    },
    prepare=_prepare,
    description="exp2(lambda (t - 1)), lambda fitted: one multiplication, one exp2",
    free_parameter="rate",
    runtime=_runtime,
)
