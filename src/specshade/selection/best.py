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

from .._validation import short_repr, validate_epicenter, validate_exponent
from ..analysis.metrics import largest_step
from ..analysis.opcount import operation_counts
from ..codegen import fuse_multiply_add, trace_method
from ..defaults import EPICENTER, MAX_ABSOLUTE_ERROR
from ..fitting.families import BOUND_RTOL, measure_lobe
from ..fitting.minimax import clamped_lobe, max_absolute_error, max_display_error
from ..forms.base import thawed_value
from ..forms.families import check_bound_option, check_criterion_option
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
    bound : float or None
        The bound on $|f - t^n|$ that the relative criterion held (``None``: none, and
        under the other criteria).
    formula : str
        The method's formula, as its :class:`~specshade.LobeMethod` record writes it.
    params : dict
        The method's parameters for ``n``, by name.
    max_relative_error : float
        The largest $|f/t^n - 1|$ on the epicenter $t^n \ge y_e$.
    max_absolute_error : float
        The largest $|f - t^n|$ on [0, 1].
    max_display_error : float
        The largest difference on a display between the lobe and $t^n$ on [0, 1], in
        8-bit sRGB steps (the highlight alone on black; half a step is lossless).
    operation_counts : dict
        Operations per evaluation by kind, as :func:`specshade.operation_counts` gives them,
        and ``fmas``.
    considered : list of dict
        Every candidate within the budget, best first: ``method``, ``options``, ``error``
        (under the criterion), ``max_absolute_error``, ``max_display_error``,
        ``multiplications``, ``holds_bound`` (the relative criterion's bound; ``True``
        under the others) and ``jumps`` (``None`` where it was not checked).
    """

    method: str
    options: dict
    n: float
    criterion: str
    epicenter: float
    bound: float | None
    formula: str
    params: dict
    max_relative_error: float
    max_absolute_error: float
    max_display_error: float
    operation_counts: dict
    considered: list = field(default_factory=list)

    @property
    def error(self) -> float:
        """The error under :attr:`criterion`."""
        return {
            "relative": self.max_relative_error,
            "absolute": self.max_absolute_error,
            "display": self.max_display_error,
        }[self.criterion]

    def to_dict(self) -> dict:
        return {
            "method": self.method,
            "options": dict(self.options),
            "n": self.n,
            "criterion": self.criterion,
            "epicenter": self.epicenter,
            "bound": self.bound,
            "formula": self.formula,
            "params": dict(self.params),
            "max_relative_error": self.max_relative_error,
            "max_absolute_error": self.max_absolute_error,
            "max_display_error": self.max_display_error,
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
    max_absolute_error: float | None = MAX_ABSOLUTE_ERROR,
) -> list[tuple[str, dict]]:
    """``(method, options)`` of every candidate whose formula fits the budget.

    Parameters
    ----------
    max_multiplications, max_divisions, max_transcendentals, criterion, epicenter
    max_absolute_error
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
    if criterion == "relative":
        family["max_absolute_error"] = max_absolute_error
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


def _measure(method: str, n: float, options: dict, epicenter: float) -> tuple:
    """``(relative, absolute, display)`` errors of the candidate's lobe, clamped."""
    prepared = prepare(method, n, **options)
    return (
        measure_lobe(clamped_lobe(prepared), n, "relative", epicenter),
        max_absolute_error(prepared, n),
        max_display_error(prepared, n),
    )


def best(
    n,
    *,
    max_multiplications: int,
    max_divisions: int = 0,
    max_transcendentals: int = 0,
    criterion: str = "relative",
    epicenter: float = EPICENTER,
    max_absolute_error: float | None = MAX_ABSOLUTE_ERROR,
) -> BestResult:
    r"""The most accurate lobe formula for exponent ``n`` within a budget of operations.

    Parameters
    ----------
    n
        The exponent, in [1, 1024].
    max_multiplications, max_divisions, max_transcendentals
        The budget per pixel: integers in [0, 64]. Additions and comparisons are free.
    criterion
        ``"relative"``: the largest $|f/t^n - 1|$ on the epicenter $t^n \ge$ ``epicenter``,
        under ``max_absolute_error`` on all of [0, 1] (the paper's measure, bounded);
        ``"absolute"``: the largest $|f - t^n|$ on all of $[0, 1]$ (linear values);
        ``"display"``: the largest difference in 8-bit sRGB steps between the encodings of
        $f$ and $t^n$ on $[0, 1]$, the highlight alone on black as a display shows it
        (half a step is lossless on screen). Each takes a different point of the trade-off
        between the three figures that every result reports: ``"relative"`` the most
        accurate peak, ``"absolute"`` the smallest linear error, ``"display"`` the
        smallest error on screen, where dim values count 12.92 times more.
    epicenter
        The epicenter's lower bound $y_e$, in [1e-10, 1).
    max_absolute_error
        ``"relative"`` only: every candidate holds $|f - t^n| \le$ this on all of [0, 1]
        (default one 8-bit step; ``None``: no bound). The fitted families are fitted
        under it; a candidate that cannot meet it is passed over.

    The candidates are ranked by their error under ``criterion``, then by multiplications
    and by all operations; the first whose lobe does not jump is chosen: whose neighbouring
    values on $2^{20} + 1$ even cosines never differ by more than $t^n$'s own largest step
    plus half an 8-bit step (:func:`specshade.analysis.largest_step`). The fitter holds
    every family continuous; the check is there for what it returns all the same.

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
        For an invalid ``n``, budget, criterion, epicenter or bound, where no formula fits
        the budget (it names the cheapest one), where none within the budget meets the
        bound (it names the smallest bound one meets), and where every one that fits
        jumps.

    Examples
    --------
    >>> r = best(256, max_multiplications=4)
    >>> r.method, r.operation_counts["multiplications"], r.operation_counts["divisions"]
    ('pow2-poly', 4, 0)
    >>> r.max_relative_error < 0.005, r.max_absolute_error <= (1 / 255) * (1 + 1e-4)
    (True, True)
    """
    n = validate_exponent(n)
    m = _check_budget("max_multiplications", max_multiplications)
    d = _check_budget("max_divisions", max_divisions)
    s = _check_budget("max_transcendentals", max_transcendentals)
    criterion = check_criterion_option(criterion)
    epicenter = validate_epicenter(epicenter)
    bound = check_bound_option(max_absolute_error) if criterion == "relative" else None
    scored = _scored(n, (m, d, s), criterion, epicenter, bound)
    if not scored:
        raise ValueError(
            f"no lobe formula fits max_multiplications = {m}, max_divisions = {d}, "
            f"max_transcendentals = {s}: the cheapest are pow2-poly of degree 1 (one "
            "multiplication) and exact (one transcendental)"
        )
    chosen, considered = _chosen(scored, n, (m, d, s), bound)
    method, options, counts, relative, absolute = chosen[3:8]
    display = chosen[9]
    prepared = prepare(method, n, **options)
    counts = dict(counts, fmas=fused_multiply_adds(method, n, **options))

    return BestResult(
        method,
        dict(options),
        n,
        criterion,
        epicenter,
        bound,
        get_method(method).formula,
        thawed_value(prepared.params),
        relative,
        absolute,
        display,
        counts,
        considered,
    )


def _chosen(scored: list, n: float, budget: tuple, bound) -> tuple:
    """``(chosen, considered)``: the first of ``scored`` that holds the bound and does not
    jump, and every candidate as :attr:`BestResult.considered` lists it."""
    m, d, s = budget
    within = [item for item in scored if bound is None or _holds(item, bound)]
    if not within and bound is not None:
        least = min(_least_bound(item) for item in scored)
        raise ValueError(
            f"no lobe formula within max_multiplications = {m}, max_divisions = {d}, "
            f"max_transcendentals = {s} holds |f - t^n| <= {255 * bound:.4g}/255 on "
            f"[0, 1] at n = {n:g}: the smallest bound one meets is {255 * least:.4g}/255 "
            f"(max_absolute_error = {least * (1 + BOUND_RTOL):.6g})"
        )
    jumps = _first_continuous(within, n)
    if jumps[-1]:
        raise ValueError(
            f"every lobe formula within max_multiplications = {m}, max_divisions = {d}, "
            f"max_transcendentals = {s} jumps at n = {n}"
        )
    chosen = within[len(jumps) - 1]
    checked = {id(item): jumped for item, jumped in zip(within, jumps)}
    considered = [
        {
            "method": item[3],
            "options": dict(item[4]),
            "error": item[0],
            "max_absolute_error": item[7],
            "max_display_error": item[9],
            "multiplications": item[1],
            "holds_bound": bound is None or _holds(item, bound),
            "jumps": checked.get(id(item)),
        }
        for item in scored
    ]
    return chosen, considered


def _holds(item: tuple, bound: float) -> bool:
    """Whether a scored candidate holds the bound: its absolute error is at most it."""
    return item[7] <= bound * (1.0 + BOUND_RTOL) and "least_bound" not in item[8]


def _least_bound(item: tuple) -> float:
    """The smallest bound a scored candidate meets: a fitted family's absolute minimax
    error where the bound was out of its reach, else its absolute error."""
    return item[8].get("least_bound", item[7])


def _scored(
    n: float, budget: tuple, criterion: str, epicenter: float, bound=MAX_ABSOLUTE_ERROR
) -> list:
    """``(error, multiplications, operations, method, options, counts, relative,
    absolute, params, display)`` of every candidate within ``budget`` (multiplications,
    divisions, transcendentals), most accurate first."""
    m, d, s = budget
    scored = []
    for method, options in candidates(m, d, s, criterion, epicenter, bound):
        counts = operation_counts(method, n, **options)
        if (
            counts["multiplications"] > m
            or counts["divisions"] > d
            or counts["transcendentals"] > s
        ):
            continue
        relative, absolute, display = _measure(method, n, options, epicenter)
        error = {"relative": relative, "absolute": absolute, "display": display}[criterion]
        total = sum(counts.values())
        params = prepare(method, n, **options).params
        scored.append(
            (
                error,
                counts["multiplications"],
                total,
                method,
                options,
                counts,
                relative,
                absolute,
                params,
                display,
            )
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
    max_absolute_error: float | None = MAX_ABSOLUTE_ERROR,
):
    """A lobe choice for the renderers: each exponent takes the formula that :func:`best`
    chooses for it within the budget (:mod:`specshade.render.lobe_choice`).

    Parameters
    ----------
    max_multiplications, max_divisions, max_transcendentals, criterion, epicenter
    max_absolute_error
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
    bound = check_bound_option(max_absolute_error)

    @cache
    def choose(n: float) -> tuple[str, dict]:
        result = best(
            n,
            max_multiplications=m,
            max_divisions=d,
            max_transcendentals=s,
            criterion=criterion,
            epicenter=epicenter,
            max_absolute_error=bound,
        )
        return result.method, dict(result.options)

    return choose
