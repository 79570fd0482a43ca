"""The analysis: error, monotonicity, operation counts, the paper's claims and figures."""

from __future__ import annotations

from .inflection import inflection_ordinate, inflection_point, smallest_n_with_ordinate_at_least
from .metrics import largest_step, max_absolute_error, measure, periphery
from .opcount import operation_counts

__all__ = [
    "inflection_ordinate",
    "inflection_point",
    "largest_step",
    "max_absolute_error",
    "measure",
    "operation_counts",
    "periphery",
    "smallest_n_with_ordinate_at_least",
]
