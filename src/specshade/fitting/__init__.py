"""The fitter: minimax parameters on the epicenter and the shipped tables.

Nothing here knows the method registry: the methods of :mod:`specshade.lobes` read their
fitted parameters from here, and :func:`specshade.fit` (:mod:`specshade.selection.fit`)
fits and measures a method by name.
"""

from __future__ import annotations

from .minimax import ErrorExtrema, error_extrema, is_monotonic, max_absolute_error
from .tables import choose_squarings, fitted, fitted_parameter, generate_tables, write_tables

__all__ = [
    "ErrorExtrema",
    "choose_squarings",
    "error_extrema",
    "fitted",
    "fitted_parameter",
    "generate_tables",
    "is_monotonic",
    "max_absolute_error",
    "write_tables",
]
