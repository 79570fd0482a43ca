r"""The source paper's claims, each measured now and set beside what the paper says.

:func:`evaluate_claims` returns one record per claim, C1 to C10:

``id``, ``claim``
    The claim, in the paper's words as far as the extracted text allows.
``paper_value``
    What the paper says (text or number).
``measured_value``
    What specshade measures, computed by calling the library (never typed in).
``verdict``
    ``"reproduced"``, ``"differs"`` (``detail`` says by how much) or ``"cannot be checked"``.
``detail``
    The numbers behind the verdict.

Every error figure is the maximum relative error $\max |f(t)/t^n - 1|$ on the epicenter
$t^n \in [0.6, 1]$, as in the paper. Formulas (3) and (4) are specshade's reconstructions
(``scaled-schlick`` and ``pow2-schlick``), so a claim about them is checked against the
reconstruction, and says so.

Each record is put together here from three parts: the paper's claim and value
(:mod:`specshade.analysis.paper`), the measurement (:mod:`specshade.analysis.claims_measure`)
and its verdict and wording (:mod:`specshade.analysis.claims_wording`).

References
----------
The source paper (see the project's notes on it); Schlick (1994); Lyon (1993).
"""

from __future__ import annotations

from pathlib import Path

from .._files import write_json
from . import claims_measure as measure
from . import claims_wording as wording
from .claims_measure import (  # noqa: F401 - these names are part of this module's interface
    EXACT_ERROR,
    MAX_SQUARINGS,
    REPORTED_N,
    lyon_error_profile,
    taylor_rise,
    transcendental_functions,
)
from .claims_wording import (  # noqa: F401 - part of this module's interface
    CANNOT_BE_CHECKED,
    DIFFERS,
    REPRODUCED,
    VERDICTS,
)
from .paper import CLAIM_STATEMENTS, EPICENTER, PAPER_N  # noqa: F401 - part of the interface

__all__ = [
    "CLAIM_IDS",
    "PAPER_N",
    "VERDICTS",
    "evaluate_claims",
    "transcendental_functions",
    "write_claims_json",
]

CLAIM_IDS = tuple(CLAIM_STATEMENTS)


def _record(claim_id: str, measure_claim, describe_claim) -> dict:
    """Measure one claim, word it, and set it beside the paper's statement of it."""
    statement = CLAIM_STATEMENTS[claim_id]
    measurement = measure_claim()
    words = describe_claim(measurement)
    return {
        "id": claim_id,
        "claim": statement.claim,
        "paper_value": statement.paper_value,
        "measured_value": measurement["recorded"],
        "measured_summary": words["summary"],
        "verdict": words["verdict"],
        "detail": words["detail"],
    }


def claim_schlick_error_grows() -> dict:
    """C1: Schlick's maximum relative error on the epicenter grows with n."""
    return _record(
        "C1", measure.measure_schlick_error_growth, wording.describe_schlick_error_growth
    )


def claim_taylor_rises() -> dict:
    """C2: the truncated Taylor series rises again past some angle (Fig. 1)."""
    return _record("C2", measure.measure_taylor_rises, wording.describe_taylor_rises)


def claim_inflection() -> dict:
    """C3: the inflection point and the choice of 0.6 for the epicenter's edge."""
    return _record("C3", measure.measure_inflection, wording.describe_inflection)


def claim_formula3_bound() -> dict:
    """C4: formula (3) keeps the maximum relative error within 2 %."""
    return _record("C4", measure.measure_formula3_error, wording.describe_formula3_error)


def claim_formula4_bound() -> dict:
    """C5: formula (4) keeps the maximum relative error within 3.2 %."""
    return _record("C5", measure.measure_formula4_error, wording.describe_formula4_error)


def claim_max_a_and_multiplications() -> dict:
    """C6: max(a) = 32 for n <= 256, and six multiplications in the worst case."""
    return _record(
        "C6", measure.measure_max_a_and_operations, wording.describe_max_a_and_operations
    )


def claim_lower_than_schlick() -> dict:
    """C7: the new formula's relative error is 7 to 8 times lower than Schlick's."""
    return _record("C7", measure.measure_ratio_to_schlick, wording.describe_ratio_to_schlick)


def claim_lut_size() -> dict:
    """C8: 2-D tables of t^n for n in [1, 256] take more than 8 MB."""
    return _record("C8", measure.measure_table_size, wording.describe_table_size)


def claim_power_angle_needs_arccos() -> dict:
    """C9: the power-angle method of reference [4] needs the angle, an arccos."""
    return _record(
        "C9", measure.measure_power_angle_functions, wording.describe_power_angle_functions
    )


def claim_lyon_near_peak_only() -> dict:
    """C10: Lyon's method is accurate only for small angles."""
    return _record("C10", measure.measure_lyon_zones, wording.describe_lyon_zones)


CLAIMS = (
    claim_schlick_error_grows,
    claim_taylor_rises,
    claim_inflection,
    claim_formula3_bound,
    claim_formula4_bound,
    claim_max_a_and_multiplications,
    claim_lower_than_schlick,
    claim_lut_size,
    claim_power_angle_needs_arccos,
    claim_lyon_near_peak_only,
)


def evaluate_claims() -> list[dict]:
    """Measure every claim of the paper now.

    Returns
    -------
    list of dict
        One record per claim, C1 to C10, with the keys described in the module docstring,
        plus ``measured_summary``: our headline value in a few words.
    """
    measure.clear_sweeps()
    return [claim() for claim in CLAIMS]


def write_claims_json(path, claims: list[dict] | None = None) -> Path:
    """Write the claims as a JSON list, atomically (:mod:`specshade._files`).

    Parameters
    ----------
    path
        The JSON file; its directory is created if missing.
    claims
        Records from :func:`evaluate_claims`; measured now when not given.

    Returns
    -------
    pathlib.Path
        ``path``.
    """
    return write_json(path, claims if claims is not None else evaluate_claims())
