r"""The source paper's numbers and statements, each written once.

Everything here is what the paper says, not what specshade measures: the range of exponents,
the epicenter, the inflection facts, the error bounds, the operation count, the ratio to
Schlick's error, the table size, and the text and paper value of each claim C1 to C10 that
:mod:`specshade.analysis.claims` reports. The comments say where in the paper each one
stands. Nothing is measured here (the range and the table size are also spelt out as every
exponent and as bytes); the measurements are in :mod:`specshade.analysis.claims_measure`,
the comparison and its wording in :mod:`specshade.analysis.claims_wording`.

The claims' texts state these numbers again, in words; ``tests/test_claims.py`` checks that
the two agree.

References
----------
The source paper (see the project's notes on it).
"""

from __future__ import annotations

from typing import NamedTuple

__all__ = [
    "CLAIM_STATEMENTS",
    "EPICENTER",
    "FORMULA3_MAX_ERROR",
    "FORMULA4_MAX_ERROR",
    "INFLECTION_BANDS",
    "INFLECTION_ORDINATES",
    "INFLECTION_THRESHOLD_N",
    "MAX_A",
    "N_HIGH",
    "N_LOW",
    "PAPER_BOUND_BYTES",
    "PAPER_BOUND_MIB",
    "PAPER_N",
    "SCHLICK_RATIO_BAND",
    "WORST_CASE_MULTIPLICATIONS",
    "ClaimStatement",
]

# Introduction, reference [5] and Fig. 7: the specular exponent n in [1, 256].
N_LOW = 1
N_HIGH = 256
PAPER_N = tuple(range(N_LOW, N_HIGH + 1))  # every integer exponent of that range

# Before Fig. 3 and at the end of the inflection section: the epicenter is the interval of
# cos^n from 1 down to 0.6; every error figure of the paper is taken on it.
EPICENTER = 0.6

# After Fig. 4: the inflection ordinate y(n) is above 0.6 for n >= 23 ...
INFLECTION_THRESHOLD_N = 23
# ... y(10) ~ 0.59 and y(6) ~ 0.57, as (n, y(n)) in the paper's order ...
INFLECTION_ORDINATES = ((10, 0.59), (6, 0.57))
# ... and y(n) lies in [0.6 - eps, 0.6 + eps], as (first n, past the last n, eps):
# eps = 0.01 for n in [10, 23), eps = 0.03 for n in [6, 10).
INFLECTION_BANDS = ((10, 23, 0.01), (6, 10, 0.03))

# Formula (3), after Fig. 5: maximum relative error on the epicenter at most 2 %.
FORMULA3_MAX_ERROR = 0.02
# Formula (4): maximum relative error at most 3.2 %.
FORMULA4_MAX_ERROR = 0.032
# After formula (4), Fig. 7: max(a) = 32 for n in [1, 256] ...
MAX_A = 32
# ... and six multiplications in the worst case.
WORST_CASE_MULTIPLICATIONS = 6

# Conclusion: the relative error is 7 to 8 times lower than Schlick's.
SCHLICK_RATIO_BAND = (7, 8)

# Reference [5]: 2-D tables for n in [1, 256] take more than "8 Mbytes", read as 8 MiB.
PAPER_BOUND_MIB = 8
PAPER_BOUND_BYTES = PAPER_BOUND_MIB * 2**20


class ClaimStatement(NamedTuple):
    """One claim as the paper makes it: the claim and the paper's own value."""

    claim: str
    paper_value: str | float


# Each claim in the paper's words as far as the extracted text allows; formulas (3) and (4)
# are named by specshade's reconstructions of them.
CLAIM_STATEMENTS = {
    # Fig. 3.
    "C1": ClaimStatement(
        "Schlick's maximum relative error on the epicenter grows with n (Fig. 3).",
        "grows with n (Fig. 3, n in [1, 256])",
    ),
    # Fig. 1 and the text before it.
    "C2": ClaimStatement(
        "The truncated Taylor series of cos^n in the angle rises again past some angle "
        "instead of decaying (Fig. 1).",
        "rises past some angle (Fig. 1)",
    ),
    # The inflection section, formulas (1) and (2) and Fig. 4.
    "C3": ClaimStatement(
        "theta_i = arctan(1/sqrt(n-1)); y(n) = ((n-1)/n)^(n/2) increases with n; y > 0.6 "
        "for n >= 23, y(10) ~ 0.59, y(6) ~ 0.57; |y - 0.6| <= 0.01 for n in [10, 23) "
        "and <= 0.03 for n in [6, 10) (Fig. 4).",
        "y > 0.6 for n >= 23; y(10) ~ 0.59; y(6) ~ 0.57; eps 0.01 on [10, 23), 0.03 on [6, 10)",
    ),
    # Formula (3) and Fig. 5.
    "C4": ClaimStatement(
        "Formula (3) (reconstructed: scaled-schlick, t/(a - a t + t) with fitted a) has a "
        "maximum relative error of at most 2 % for n in [1, 256].",
        FORMULA3_MAX_ERROR,
    ),
    # Formula (4).
    "C5": ClaimStatement(
        "Formula (4) (reconstructed: pow2-schlick, (t/(k - k t + t))^(2^j)) has a maximum "
        "relative error of at most 3.2 %.",
        FORMULA4_MAX_ERROR,
    ),
    # Fig. 7 and the text after it.
    "C6": ClaimStatement(
        "For n in [1, 256], max(a) = 32 (Fig. 7); formula (4) then needs six "
        "multiplications in the worst case.",
        "max(a) = 32; 6 multiplications",
    ),
    # Conclusion.
    "C7": ClaimStatement(
        "The new formula's relative error is 7 to 8 times lower than Schlick's.",
        "7-8 times lower",
    ),
    # Reference [5] in the introduction.
    "C8": ClaimStatement(
        "A 2-D lookup table of the distribution function for n in [1, 256] needs more than 8 MB.",
        "> 8 MB",
    ),
    # Reference [4] in the introduction.
    "C9": ClaimStatement(
        "The power-angle method cos^k(theta sqrt(n/k)) of reference [4] needs the angle, "
        "that is an arccos.",
        "needs arccos",
    ),
    # Reference [3] (Lyon) in the introduction.
    "C10": ClaimStatement(
        "Lyon's chord-length method is accurate only for small angles (near the peak).",
        "accurate only near the peak",
    ),
}
