r"""The Taylor series of $\cos^n\theta$ in the angle $\theta = \arccos t$, truncated.

$\cos^n\theta = \sum_m c_m(n)\,\theta^{2m}$ with $c_0 = 1$, $c_1 = -n/2$,
$c_2 = n(3n - 2)/24$, ... The coefficients come from J. C. P. Miller's recurrence for a power
of a power series: with $\cos\theta = \sum_k f_k u^k$, $u = \theta^2$, $f_k = (-1)^k/(2k)!$,

$$g_0 = 1,\qquad g_m = \frac{1}{m}\sum_{k=1}^{m} (n k - m + k)\, f_k\, g_{m-k}.$$

Warnings
--------
A truncated series does not decay: with an odd number of terms its leading power has a
positive coefficient, so past some angle the approximation rises again (the source paper's
Fig. 1). The result is clamped to [0, 1], which keeps it a valid intensity but not a
monotone one. It also needs the angle, an ``arccos`` per pixel.

References
----------
D. E. Knuth, The Art of Computer Programming, vol. 2, section 4.7 (powers of power series).
"""

from __future__ import annotations

from fractions import Fraction
from math import factorial

import numpy as np

from ..forms.base import LobeMethod, Prepared, RuntimeForm
from ..forms.primitives import check_integer_option, clip_unit, horner

MAX_TERMS = 12


def taylor_coefficients(n: float, terms: int) -> list[float]:
    """Coefficients $g_0, \\dots, g_{terms-1}$ of $\\cos^n\\theta$ in powers of $\\theta^2$.

    Examples
    --------
    >>> taylor_coefficients(2.0, 3)  # cos^2 = 1 - u + u^2/3 - ...
    [1.0, -1.0, 0.3333333333333333]
    """
    f = [Fraction((-1) ** k, factorial(2 * k)) for k in range(terms)]
    g = [1.0]
    for m in range(1, terms):
        total = sum((n * k - m + k) * float(f[k]) * g[m - k] for k in range(1, m + 1))
        g.append(total / m)
    return g


def taylor_formula(t, coefficients_high_first):
    r"""$\mathrm{clip}_{[0,1]} \sum_m g_m (\arccos t)^{2m}$, by Horner in $u = \theta^2$."""
    theta = np.arccos(t)
    u = theta * theta
    return clip_unit(horner(u, coefficients_high_first))


def taylor_polynomials(terms: int) -> list[list[Fraction]]:
    r"""Each coefficient $g_m(n)$ of the Taylor series as a polynomial in $n$ (lowest first).

    The same recurrence as :func:`specshade.lobes.taylor.taylor_coefficients`, on
    polynomials with rational coefficients:
    $g_m = \frac1m \sum_{k=1}^m f_k\,(k n + k - m)\,g_{m-k}$.

    Examples
    --------
    >>> [[str(c) for c in g] for g in taylor_polynomials(3)]
    [['1'], ['0', '-1/2'], ['0', '-1/12', '1/8']]
    """
    f = [Fraction((-1) ** k, factorial(2 * k)) for k in range(terms)]
    g: list[list[Fraction]] = [[Fraction(1)]]
    for m in range(1, terms):
        total = [Fraction(0)] * (m + 1)
        for k in range(1, m + 1):
            previous = g[m - k]
            # (k n + (k - m)) * previous
            for i, c in enumerate(previous):
                total[i] += f[k] * (k - m) * c
                total[i + 1] += f[k] * k * c
        g.append([c / m for c in total])
    return g


def taylor_polynomial_bound(terms: int, n_high: float = 1024.0) -> float:
    """The largest $|g_m(n)|$ over $n \\in [1, n_{high}]$ (for the fp16 range check)."""
    n = np.geomspace(1.0, n_high, 257)
    largest = 0.0
    for polynomial in taylor_polynomials(terms):
        values = np.polynomial.polynomial.polyval(n, [float(c) for c in polynomial])
        largest = max(largest, float(np.abs(values).max()))
    return largest


def polynomial_of_n(n, lowest_first) -> object:
    """A polynomial with float coefficients (lowest degree first) at ``n``, by Horner, its
    vanishing low terms written as factors of ``n``."""
    coefficients = [float(c) for c in lowest_first]
    zeros = 0
    while zeros < len(coefficients) - 1 and coefficients[zeros] == 0.0:
        zeros += 1
    value = horner(n, tuple(reversed(coefficients[zeros:])))
    for _ in range(zeros):
        value = value * n
    return value


def _runtime(terms: int = 3) -> RuntimeForm:
    terms = check_integer_option("terms", terms, 2, MAX_TERMS)
    polynomials = taylor_polynomials(terms)

    def arguments(n):
        return (tuple(polynomial_of_n(n, p) for p in reversed(polynomials)),)

    return RuntimeForm(
        taylor_formula,
        arguments,
        {"terms": terms},
        ("g_m(n): Miller's recurrence as exact polynomials in n.",),
    )


def _prepare(n: float, terms: int = 3) -> Prepared:
    terms = check_integer_option("terms", terms, 2, MAX_TERMS)
    coefficients = taylor_coefficients(n, terms)
    return Prepared(
        taylor_formula,
        (tuple(reversed(coefficients)),),
        {"terms": terms, "coefficients": coefficients},
    )


METHOD = LobeMethod(
    name="taylor",
    formula=r"\sum_{m<terms} c_m(n) \theta^{2m},\ \theta = \arccos t",
    reference="Taylor series in the angle (the source paper's Fig. 1); coefficients by "
    "J. C. P. Miller's power-series recurrence",
    monotonic=False,
    options={"terms": 3},
    prepare=_prepare,
    description="truncated Taylor series of cos^n in the angle: needs arccos, rises again",
    runtime=_runtime,
)
