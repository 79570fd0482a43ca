"""The sRGB transfer function (IEC 61966-2-1) in float64, and its slope: what a display
shows of a linear value, and what the display criterion measures.

The renderers encode with the same constants (:mod:`specshade.render.image`).
"""

from __future__ import annotations

import numpy as np

# Linear values at or under the knee are encoded linearly, by the slope; above it by
# SCALE * v^(1/GAMMA) - OFFSET.
KNEE = 0.0031308
LINEAR_SLOPE = 12.92
SCALE = 1.055
OFFSET = 0.055
GAMMA = 2.4
# 8-bit sRGB: a display step is 1/STEPS of the encoded range.
STEPS = 255.0


def srgb_encode(linear) -> np.ndarray:
    """The sRGB encoding of linear values, clipped to [0, 1] first, in float64.

    Examples
    --------
    >>> [round(float(v), 6) for v in srgb_encode([0.0, 0.001, 0.5, 1.0, 2.0])]
    [0.0, 0.01292, 0.735357, 1.0, 1.0]
    """
    v = np.clip(np.asarray(linear, dtype=np.float64), 0.0, 1.0)
    with np.errstate(all="ignore"):
        curve = SCALE * v ** (1.0 / GAMMA) - OFFSET
    return np.where(v <= KNEE, LINEAR_SLOPE * v, curve)


def srgb_slope(linear) -> np.ndarray:
    """The derivative of :func:`srgb_encode` in the linear value (0 outside [0, 1]).

    Examples
    --------
    >>> [round(float(v), 6) for v in srgb_slope([0.001, 1.0, 1.5])]
    [12.92, 0.439583, 0.0]
    """
    v = np.asarray(linear, dtype=np.float64)
    inside = (v >= 0.0) & (v <= 1.0)
    with np.errstate(all="ignore"):
        curve = SCALE / GAMMA * np.maximum(v, KNEE) ** (1.0 / GAMMA - 1.0)
    return np.where(inside, np.where(v <= KNEE, LINEAR_SLOPE, curve), 0.0)


def display_steps(lobe, reference) -> np.ndarray:
    """How many 8-bit sRGB steps apart two linear values show on a display:
    ``255 * |srgb(lobe) - srgb(reference)|``, each clipped to [0, 1] first.

    Examples
    --------
    >>> round(float(display_steps(0.5 / 255, 0.0)), 4)  # half a linear step near black
    6.46
    """
    return STEPS * np.abs(srgb_encode(lobe) - srgb_encode(reference))
