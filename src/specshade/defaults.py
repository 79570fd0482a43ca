"""The facts that many parts of specshade share, each written once.

Examples
--------
>>> EPICENTER, N_RANGE, TABLE_N[0], TABLE_N[-1], MAX_SQUARINGS, TABLE_MAX_SQUARINGS
(0.6, (1.0, 1024.0), 1, 256, 10, 5)
>>> STEP_POINTS, round(STEP_ALLOWANCE * 255, 12)
(1048577, 0.5)
>>> round(CUT_HEIGHT * 255, 12), round(MAX_ABSOLUTE_ERROR * 255, 12)
(0.25, 1.0)
"""

from __future__ import annotations

# The default lower end y_e of the epicenter t^n >= y_e: the paper's choice, just below the
# inflection point's ordinate ((n-1)/n)^(n/2), which tends to e^(-1/2) = 0.607.
EPICENTER = 0.6
# The exponents every method accepts (lut: its table's range, [1, 256]).
N_RANGE = (1.0, 1024.0)
# The exponents of the shipped tables of the paper's fitted methods: the paper's range.
TABLE_N = tuple(range(1, 257))
# The most squarings an option accepts (2^10 = 1024, the largest n).
MAX_SQUARINGS = 10
# The most squarings of the shipped tables and of the policy for j (2^5 = 32, the paper's
# max(a) for n <= 256).
TABLE_MAX_SQUARINGS = 5
# Continuity: a lobe is measured on this many evenly spaced cosines of [0, 1] (2^20 + 1), and
# jumps where two neighbours differ by more than the exact lobe's own largest step plus this
# (half an 8-bit step).
STEP_POINTS = 2**20 + 1
STEP_ALLOWANCE = 0.5 / 255
# A fitted base may be cut to 0 where it turns only where its power has fallen to this (a
# quarter of an 8-bit step, half the allowance above): elsewhere it is held decreasing until
# it meets 0, so the lobe cannot jump.
CUT_HEIGHT = 0.25 / 255
# The relative criterion's bound on all of [0, 1]: |f - t^n| <= this (one 8-bit step).
MAX_ABSOLUTE_ERROR = 1.0 / 255
