"""The formula primitives that the methods, the fitter and the compiled kernels share.

* :mod:`~specshade.forms.base`: the records (:class:`~specshade.forms.base.LobeMethod`,
  :class:`~specshade.forms.base.Prepared`, :class:`~specshade.forms.base.RuntimeForm`)
  and frozen option values;
* :mod:`~specshade.forms.primitives`: Horner, squaring chains, the fitted forms of the
  paper's methods, interpolated table rows;
* :mod:`~specshade.forms.families`: the formulas of the lobe families (``pow2-poly``,
  ``pow2-rational``, ``spherical-gaussian``) and their option checks.

This package sits below both :mod:`specshade.fitting` and :mod:`specshade.lobes`: the
methods read their fitted parameters from the fitter, and the fitter fits these formulas
without the method registry.
"""
