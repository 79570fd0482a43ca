"""Methods chosen by name, fitted and measured: :func:`specshade.fit`
(:mod:`~specshade.selection.fit`) fits one method for one exponent and measures it;
:func:`specshade.best` (:mod:`~specshade.selection.best`) measures every formula within a
budget of operations and returns the most accurate.

Both need the method registry, so this package sits above :mod:`specshade.lobes`, and
:func:`best` also above :mod:`specshade.codegen` (it counts fused multiply-adds on the
traced formula) and :mod:`specshade.analysis.opcount`.
"""
