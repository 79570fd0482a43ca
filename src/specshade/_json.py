"""Plain JSON from specshade's results: one converter for every JSON that specshade writes.

Examples
--------
>>> import numpy as np
>>> jsonable({"n": np.int64(3), "k": np.float32(0.5), "ok": np.bool_(True), "e": float("nan")})
{'n': 3, 'k': 0.5, 'ok': True, 'e': None}
>>> dumps((np.arange(2), 1.5), indent=None)
'[[0, 1], 1.5]'
"""

from __future__ import annotations

import json
import math
from collections.abc import Mapping

import numpy as np


def jsonable(value):
    """``value`` in plain JSON types: numpy arrays and scalars made Python lists and numbers,
    mappings made dicts, tuples made lists, keys made strings, and non-finite floats made
    ``None`` (JSON has no NaN or infinity). Anything else is left as it is, for
    :func:`json.dumps` to judge."""
    if isinstance(value, Mapping):
        return {str(key): jsonable(item) for key, item in value.items()}
    if isinstance(value, (list, tuple)):
        return [jsonable(item) for item in value]
    if isinstance(value, (np.ndarray, np.generic)):
        return jsonable(value.tolist())
    if isinstance(value, float) and not math.isfinite(value):
        return None
    return value


def dumps(value, indent: int | None = 1, separators: tuple[str, str] | None = None) -> str:
    """``value`` as JSON text, through :func:`jsonable`; never NaN or infinity."""
    return json.dumps(jsonable(value), indent=indent, separators=separators, allow_nan=False)
