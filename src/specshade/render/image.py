"""Rendered images: linear floats, 8-bit sRGB, labels and atomic PNG files."""

from __future__ import annotations

import io
import math
from dataclasses import dataclass, field
from functools import cached_property
from pathlib import Path

import numpy as np
from numba import njit

from .. import _srgb
from .._files import write_bytes
from .camera import Camera
from .parallel import run_in_parallel


@njit(cache=True, inline="always")
def _encode_one(value):
    # The sRGB transfer function (IEC 61966-2-1); NaN and negatives give 0, above 1 gives 1.
    if not value > 0.0:
        return 0.0
    if value >= 1.0:
        return 1.0
    if value <= _srgb.KNEE:
        return _srgb.LINEAR_SLOPE * value
    return _srgb.SCALE * value ** (1.0 / _srgb.GAMMA) - _srgb.OFFSET


@njit(cache=True, nogil=True)
def _encode(first_row, end_row, step, linear, out, quantize):
    for y in range(first_row, end_row, step):
        for x in range(linear.shape[1]):
            for c in range(linear.shape[2]):
                encoded = _encode_one(np.float64(linear[y, x, c]))
                out[y, x, c] = math.floor(encoded * 255.0 + 0.5) if quantize else encoded


def encode_srgb(linear: np.ndarray) -> np.ndarray:
    """Linear RGB to sRGB-encoded floats in [0, 1] (clipped).

    Parameters
    ----------
    linear : numpy.ndarray, shape (H, W, C)
        Linear values, any real dtype; NaN and negatives encode to 0, values above 1 to 1.

    Returns
    -------
    numpy.ndarray
        float32, ``linear``'s shape: the sRGB transfer function (IEC 61966-2-1) of each value.
    """
    linear = np.ascontiguousarray(linear)
    out = np.empty(linear.shape, dtype=np.float32)
    run_in_parallel(_encode, linear.shape[0], linear, out, False, interleave=True)
    return out


def to_srgb8(linear: np.ndarray) -> np.ndarray:
    """Linear RGB to 8-bit sRGB, rounded to nearest.

    Parameters
    ----------
    linear : numpy.ndarray, shape (H, W, C)
        Linear values, as for :func:`encode_srgb`.

    Returns
    -------
    numpy.ndarray
        uint8, ``linear``'s shape: ``floor(255 * encoded + 0.5)``.
    """
    linear = np.ascontiguousarray(linear)
    out = np.empty(linear.shape, dtype=np.uint8)
    run_in_parallel(_encode, linear.shape[0], linear, out, True, interleave=True)
    return out


def png_bytes(pixels: np.ndarray) -> bytes:
    """An ``(H, W, 3)`` uint8 array encoded as a PNG file."""
    from PIL import Image

    buffer = io.BytesIO()
    Image.fromarray(np.ascontiguousarray(pixels), mode="RGB").save(buffer, format="PNG")
    return buffer.getvalue()


def save_png(pixels: np.ndarray, path) -> Path:
    """Write an ``(H, W, 3)`` uint8 array as a PNG file, atomically (:mod:`specshade._files`)."""
    return write_bytes(path, png_bytes(pixels))


def draw_labels(pixels: np.ndarray, labels, camera, size) -> np.ndarray:
    """A copy of ``pixels`` with each label's text centred on its anchor's projection."""
    if not labels:
        return pixels
    from PIL import Image, ImageDraw, ImageFont

    width, height = size
    image = Image.fromarray(pixels, mode="RGB")
    draw = ImageDraw.Draw(image)
    font_size = max(8, int(round(min(width, height) * 0.05)))
    try:
        font = ImageFont.load_default(size=font_size)
    except TypeError:  # Pillow before 10.1 has one bitmap size
        font = ImageFont.load_default()
    anchors = camera.project([label.anchor for label in labels], size)
    for label, (x, y) in zip(labels, anchors, strict=True):
        if np.isfinite(x) and np.isfinite(y):
            draw.text(
                (float(x), float(y)), label.text, fill=(235, 235, 235), font=font, anchor="mt"
            )
    return np.asarray(image).copy()


@dataclass(frozen=True, eq=False)
class RenderResult:
    """A rendered image and how it was made.

    Attributes
    ----------
    linear
        ``(H, W, 3)`` float32 linear RGB, unclipped (no labels).
    camera
        The camera used (the framed one where the scene had none).
    labels
        The scene's labels, drawn on :attr:`srgb8` only.
    info
        Method, exponents, counts and stage timings (seconds).
    """

    linear: np.ndarray
    camera: Camera
    labels: tuple = ()
    info: dict = field(default_factory=dict)

    @property
    def size(self) -> tuple[int, int]:
        """``(width, height)``."""
        return self.linear.shape[1], self.linear.shape[0]

    @cached_property
    def srgb(self) -> np.ndarray:
        """``(H, W, 3)`` float32 sRGB-encoded values in [0, 1], no labels."""
        return encode_srgb(self.linear)

    @cached_property
    def srgb8(self) -> np.ndarray:
        """``(H, W, 3)`` uint8 sRGB, with the scene's labels drawn."""
        pixels = to_srgb8(self.linear)
        return draw_labels(pixels, self.labels, self.camera, self.size)

    def save_png(self, path) -> Path:
        """Write :attr:`srgb8` to ``path`` as PNG, atomically (:mod:`specshade._files`)."""
        return save_png(self.srgb8, path)
