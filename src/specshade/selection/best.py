r"""The most accurate lobe formula within a budget of operations: :func:`best`.

Candidates, each measured (never assumed):

* ``pow2-poly``: for each number of squarings $j$, the largest degree $d \le 4$ with
  $d + j \le$ ``max_multiplications`` (a lower degree at the same $j$ is a special case of
  it, so it cannot do better);
* ``pow2-rational`` where a division is allowed: for each $j$, the largest degrees of
  (1, 1), (2, 1), (1, 2) that fit;
* ``spherical-gaussian`` where a transcendental is allowed;
* the paper's and the classic methods: ``exact`` (one ``pow``), ``schlick``,
  ``scaled-schlick``, ``pow2-schlick`` and ``pow2-linear`` for $j = 0..5$.

Each candidate's operation counts are measured on its formula
(:func:`specshade.operation_counts`, plus the fused multiply-adds of its traced graph) and
checked against the budget; its errors under both criteria are measured on its formula in
float64 (:func:`specshade.fitting.families.measure_lobe`). The smallest error under
``criterion`` wins; ties go to fewer multiplications, then fewer operations in all.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from functools import cache

import numpy as np

from .._validation import short_repr, validate_epicenter, validate_exponent
from ..analysis.metrics import largest_step
from ..analysis.opcount import operation_counts
from ..codegen import fuse_multiply_add, trace_method
from ..defaults import EPICENTER
from ..fitting.families import measure_lobe
from ..fitting.minimax import max_absolute_error
from ..forms.base import thawed_value
from ..forms.families import check_criterion_option
from ..lobes import get_method, prepare
from ..lobes.pow2_rational import DEGREES as RATIONAL_DEGREES

__all__ = ["BestResult", "best", "best_choice", "candidates"]

MAX_BUDGET = 64
PAPER_SQUARINGS = range(0, 6)


@dataclass(frozen=True)
class BestResult:
    r"""What :func:`best` chose.

    ``specular(t, n, method=r.method, **r.options)`` and
    ``operation_counts(r.method, n, **r.options)`` reproduce it; ``operation_counts`` here
    also holds ``fmas``, the multiply-adds of the formula that fuse into one instruction.
    ``considered`` lists every candidate within the budget with its error under the
    criterion, best first.

    Attributes
    ----------
    method : str
        The canonical name of the chosen method.
    options : dict
        The options it was chosen with (degree, squarings and the like).
    n : float
        The exponent.
    criterion : str
        ``"relative"`` or ``"absolute"``, as passed to :func:`best`.
    epicenter : float
        The epicenter's lower bound $y_e$ the relative error was measured on.
    formula : str
        The method's formula, as its :class:`~specshade.LobeMethod` record writes it.
    params : dict
        The method's parameters for ``n``, by name.
    max_relative_error : float
        The largest $|f/t^n - 1|$ on the epicenter $t^n \ge y_e$.
    max_absolute_error : float
        The largest $|f - t^n|$ on [0, 1].
    operation_counts : dict
        Operations per evaluation by kind, as :func:`specshade.operation_counts` gives them,
        and ``fmas``.
    considered : list of dict
        Every candidate within the budget, best first: ``method``, ``options``, ``error``
        (under the criterion) and ``multiplications``.
    """

    method: str
    options: dict
    n: float
    criterion: str
    epicenter: float
    formula: str
    params: dict
    max_relative_error: float
    max_absolute_error: float
    operation_counts: dict
    considered: list = field(default_factory=list)

    @property
    def error(self) -> float:
        """The error under :attr:`criterion`."""
        return (
            self.max_relative_error if self.criterion == "relative" else (self.max_absolute_error)
        )

    def to_dict(self) -> dict:
        return {
            "method": self.method,
            "options": dict(self.options),
            "n": self.n,
            "criterion": self.criterion,
            "epicenter": self.epicenter,
            "formula": self.formula,
            "params": dict(self.params),
            "max_relative_error": self.max_relative_error,
            "max_absolute_error": self.max_absolute_error,
            "operation_counts": dict(self.operation_counts),
            "considered": [dict(item) for item in self.considered],
        }


def _check_budget(name: str, value) -> int:
    if isinstance(value, bool) or not isinstance(value, int) or not 0 <= value <= MAX_BUDGET:
        raise ValueError(f"{name} = {short_repr(value)} must be an integer in [0, {MAX_BUDGET}]")
    return value


def candidates(
    max_multiplications: int,
    max_divisions: int = 0,
    max_transcendentals: int = 0,
    criterion: str = "relative",
    epicenter: float = EPICENTER,
) -> list[tuple[str, dict]]:
    """``(method, options)`` of every candidate whose formula fits the budget.

    Parameters
    ----------
    max_multiplications, max_divisions, max_transcendentals, criterion, epicenter
        As for :func:`best` (not checked here).

    Returns
    -------
    list of (str, dict)
        Each candidate's method and options; :func:`best` measures their costs.

    Examples
    --------
    >>> [options["degree"] for method, options in candidates(4) if method == "pow2-poly"]
    [4, 3, 2, 1]
    """
    m, d, s = max_multiplications, max_divisions, max_transcendentals
    family = {"criterion": criterion, "epicenter": epicenter}
    found: list[tuple[str, dict]] = []
    for j in range(0, min(m, 10) + 1):
        degree = min(4, m - j)
        if degree >= 1:
            found.append(("pow2-poly", {"degree": degree, "squarings": j, **family}))
    if d >= 1:
        for j in range(0, min(m, 10) + 1):
            fitting = [pq for pq in RATIONAL_DEGREES if sum(pq) + j <= m]
            largest = max((sum(pq) for pq in fitting), default=0)
            for p, q in fitting:
                if sum((p, q)) == largest:
                    found.append(
                        (
                            "pow2-rational",
                            {
                                "numerator_degree": p,
                                "denominator_degree": q,
                                "squarings": j,
                                **family,
                            },
                        )
                    )
        if m >= 1:
            found += [("schlick", {}), ("scaled-schlick", {"epicenter": epicenter})]
            found += [
                ("pow2-schlick", {"squarings": j, "epicenter": epicenter})
                for j in PAPER_SQUARINGS
                if 1 + j <= m
            ]
    if s >= 1:
        found.append(("exact", {}))
        if m >= 1:
            found.append(("spherical-gaussian", family))
    found += [
        ("pow2-linear", {"squarings": j, "epicenter": epicenter})
        for j in PAPER_SQUARINGS
        if 1 + j <= m
    ]
    return found


def fused_multiply_adds(method: str, n, **options) -> int:
    """How many ``a * b + c`` of the formula fuse into one fma (its traced graph, fused)."""
    return fuse_multiply_add(trace_method(method, n, **options)).count("fma")


def _measure(method: str, n: float, options: dict, epicenter: float) -> tuple[float, float]:
    prepared = prepare(method, n, **options)

    def lobe(t):
        with np.errstate(all="ignore"):
            value = np.asarray(prepared.formula(t, *prepared.args), dtype=float)
        return np.clip(value, 0.0, 1.0)

    return (measure_lobe(lobe, n, "relative", epicenter), max_absolute_error(prepared, n))


def best(
    n,
    *,
    max_multiplications: int,
    max_divisions: int = 0,
    max_transcendentals: int = 0,
    criterion: str = "relative",
    epicenter: float = EPICENTER,
) -> BestResult:
    r"""The most accurate lobe formula for exponent ``n`` within a budget of operations.

    Parameters
    ----------
    n
        The exponent, in [1, 1024].
    max_multiplications, max_divisions, max_transcendentals
        The budget per pixel: integers in [0, 64]. Additions and comparisons are free.
    criterion
        ``"relative"``: the largest $|f/t^n - 1|$ on the epicenter $t^n \ge$ ``epicenter``;
        ``"absolute"``: the largest $|f - t^n|$ on all of $[0, 1]$.
    epicenter
        The epicenter's lower bound $y_e$, in [1e-10, 1).

    The candidates are ranked by their error under ``criterion``, then by multiplications
    and by all operations; the first whose lobe does not jump is chosen. A lobe jumps where
    two neighbouring values of it on $2^{20} + 1$ even cosines differ by more than $t^n$'s
    own largest step plus half an 8-bit step (:func:`specshade.analysis.largest_step`): a
    fitted base cut to 0 where it turns, not where it meets 0, draws a hard-edged disc
    instead of a highlight. The most accurate relative quartic (four multiplications) jumps
    for most ``n``; four multiplications then take the cubic with one squaring.

    Returns
    -------
    BestResult
        ``method``, ``options``, ``params``, ``max_relative_error`` (on the epicenter),
        ``max_absolute_error`` (on [0, 1]), ``operation_counts`` (with ``fmas``) and the
        candidates ``considered``, most accurate first, each with ``jumps`` (``True`` or
        ``False`` where it was checked, ``None`` past the chosen one).

    Raises
    ------
    ValueError
        For an invalid ``n``, budget, criterion or epicenter, where no formula fits the
        budget (it names the cheapest one), and where every one that fits jumps.

    Examples
    --------
    >>> r = best(256, max_multiplications=4)
    >>> r.method, r.operation_counts["multiplications"], r.operation_counts["divisions"]
    ('pow2-poly', 4, 0)
    >>> r.max_relative_error < 5e-6
    True
    """
    n = validate_exponent(n)
    m = _check_budget("max_multiplications", max_multiplications)
    d = _check_budget("max_divisions", max_divisions)
    s = _check_budget("max_transcendentals", max_transcendentals)
    criterion = check_criterion_option(criterion)
    epicenter = validate_epicenter(epicenter)
    scored = _scored(n, (m, d, s), criterion, epicenter)
    if not scored:
        raise ValueError(
            f"no lobe formula fits max_multiplications = {m}, max_divisions = {d}, "
            f"max_transcendentals = {s}: the cheapest are pow2-poly of degree 1 (one "
            "multiplication) and exact (one transcendental)"
        )
    jumps = _first_continuous(scored, n)
    if jumps[-1]:
        raise ValueError(
            f"every lobe formula within max_multiplications = {m}, max_divisions = {d}, "
            f"max_transcendentals = {s} jumps at n = {n}"
        )
    error, _, _, method, options, counts, relative, absolute = scored[len(jumps) - 1]

    prepared = prepare(method, n, **options)
    counts = dict(counts, fmas=fused_multiply_adds(method, n, **options))
    considered = [
        {
            "method": item[3],
            "options": dict(item[4]),
            "error": item[0],
            "multiplications": item[1],
            "jumps": jumps[position] if position < len(jumps) else None,
        }
        for position, item in enumerate(scored)
    ]

    return BestResult(
        method,
        dict(options),
        n,
        criterion,
        epicenter,
        get_method(method).formula,
        thawed_value(prepared.params),
        relative,
        absolute,
        counts,
        considered,
    )


def _scored(n: float, budget: tuple, criterion: str, epicenter: float) -> list:
    """``(error, multiplications, operations, method, options, counts, relative,
    absolute)`` of every candidate within ``budget`` (multiplications, divisions,
    transcendentals), most accurate first."""
    m, d, s = budget
    scored = []
    for method, options in candidates(m, d, s, criterion, epicenter):
        counts = operation_counts(method, n, **options)
        if (
            counts["multiplications"] > m
            or counts["divisions"] > d
            or counts["transcendentals"] > s
        ):
            continue
        relative, absolute = _measure(method, n, options, epicenter)
        error = relative if criterion == "relative" else absolute
        total = sum(counts.values())
        scored.append(
            (error, counts["multiplications"], total, method, options, counts, relative, absolute)
        )
    return sorted(scored, key=lambda item: item[:3])


def _first_continuous(scored: list, n: float) -> list[bool]:
    """Whether each candidate jumps, in order, up to the first that does not: a lobe that
    jumps (a base cut to 0 where it turns) draws a hard edge and is never chosen."""
    jumps = []
    for item in scored:
        jumps.append(largest_step(item[3], n, **item[4])["jumps"])
        if not jumps[-1]:
            break
    return jumps


def best_choice(
    *,
    max_multiplications: int,
    max_divisions: int = 0,
    max_transcendentals: int = 0,
    criterion: str = "relative",
    epicenter: float = EPICENTER,
):
    """A lobe choice for the renderers: each exponent takes the formula that :func:`best`
    chooses for it within the budget (:mod:`specshade.render.lobe_choice`).

    Parameters
    ----------
    max_multiplications, max_divisions, max_transcendentals, criterion, epicenter
        As for :func:`best`; checked here, once.

    Returns
    -------
    callable
        ``choose(n) -> (method, options)``, :func:`best`'s choice for ``n``; each ``n`` is
        measured once.

    Examples
    --------
    >>> choose = best_choice(max_multiplications=5, criterion="absolute")
    >>> choose(16.0)[0], choose(16.0)[1]["squarings"]
    ('pow2-poly', 3)
    """

    m = _check_budget("max_multiplications", max_multiplications)
    d = _check_budget("max_divisions", max_divisions)
    s = _check_budget("max_transcendentals", max_transcendentals)
    criterion = check_criterion_option(criterion)
    epicenter = validate_epicenter(epicenter)

    @cache
    def choose(n: float) -> tuple[str, dict]:
        result = best(
            n,
            max_multiplications=m,
            max_divisions=d,
            max_transcendentals=s,
            criterion=criterion,
            epicenter=epicenter,
        )
        return result.method, dict(result.options)

    return choose
