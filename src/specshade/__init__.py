"""specshade: fast, measured approximations of the Blinn/Phong specular lobe $t^n$.

>>> import specshade
>>> round(float(specshade.specular(0.99, 64, method="exact")), 6)
0.525596
"""

from __future__ import annotations

from ._version import __version__
from .analysis import inflection_point, operation_counts
from .codegen import shader_source
from .lobes import METHODS, LobeMethod, canonical_name, get_method, method_names, specular
from .selection.best import BestResult, best, best_choice
from .selection.fit import FitResult, fit

__all__ = [
    "__version__",
    "BestResult",
    "FitResult",
    "LobeMethod",
    "METHODS",
    "best",
    "best_choice",
    "canonical_name",
    "fit",
    "inflection_point",
    "operation_counts",
    "get_method",
    "method_names",
    "shader_source",
    "specular",
]
