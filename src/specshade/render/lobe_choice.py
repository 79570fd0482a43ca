r"""Which lobe each material's exponent takes: one method for all, or a choice per exponent.

Both renderers take ``method`` as a method name (with its ``**options``, the same for every
material) or as a *lobe choice*: a callable that maps an exponent $n$ to a method name, or
to a pair ``(method, options)``. A scene whose materials carry their own exponents (the
``spheres`` row) can so give each material the formula that suits its own $n$, for instance
the most accurate one within a budget (:func:`specshade.selection.best.best_choice`):

>>> from specshade.render.lobe_choice import lobes_per_exponent
>>> choose = lambda n: "exact" if n < 8 else ("pow2-poly", {"degree": 4})
>>> lobes_per_exponent(choose, [4.0, 64.0], {})
[('exact', {}), ('pow2-poly', {'degree': 4})]
"""

from __future__ import annotations

from collections.abc import Callable, Mapping

from ..lobes import canonical_name

__all__ = ["LobeChoice", "lobe_record", "lobes_per_exponent"]

LobeChoice = Callable[[float], "str | tuple[str, Mapping]"]


def _checked_choice(value, exponent: float) -> tuple[str, dict]:
    if isinstance(value, str):
        return canonical_name(value), {}
    if (
        isinstance(value, tuple)
        and len(value) == 2
        and isinstance(value[0], str)
        and isinstance(value[1], Mapping)
    ):
        return canonical_name(value[0]), dict(value[1])
    raise ValueError(
        f"the lobe choice gave {value!r} for n = {exponent:g}: it must give a method name or "
        "a pair (method, options)"
    )


def lobes_per_exponent(method, exponents, options: Mapping) -> list[tuple[str, dict]]:
    """``(method, options)`` of each exponent of ``exponents``.

    Parameters
    ----------
    method
        A method name (any spelling :func:`specshade.canonical_name` accepts), taken with
        ``options`` for every exponent; or a lobe choice: a callable of the exponent giving a
        method name or a pair ``(method, options)``.
    exponents
        The materials' exponents.
    options
        The method's own options; must be empty with a lobe choice (the choice gives them).

    Returns
    -------
    list of (str, dict)
        The canonical method name and the options, one pair per exponent.

    Raises
    ------
    ValueError
        For an unknown method, options beside a lobe choice, or a choice that gives neither
        a name nor a pair.
    """
    if callable(method):
        if options:
            raise ValueError(
                f"options {sorted(options)} were given beside a lobe choice: the choice gives "
                "each exponent's options"
            )
        return [_checked_choice(method(float(n)), float(n)) for n in exponents]
    name = canonical_name(method)
    return [(name, dict(options)) for _ in exponents]


def lobe_record(choices: list[tuple[str, dict]]) -> tuple:
    """``(method, options)`` for a render's record: the one method and its options where
    every exponent takes the same, else ``("per-exponent", {})``.

    Examples
    --------
    >>> lobe_record([("exact", {}), ("exact", {})])
    ('exact', {})
    >>> lobe_record([("exact", {}), ("schlick", {})])
    ('per-exponent', {})
    """
    if choices and all(choice == choices[0] for choice in choices):
        return choices[0][0], dict(choices[0][1])
    return "per-exponent", {}
