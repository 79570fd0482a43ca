"""Frame times of the GL renderer: set up once, warm up, then time whole frames.

A frame is the clear, the draw of every mesh and then either ``glFinish`` (the driver has
drawn everything: ``read_back=False``) or the read-back of the float image into numpy,
flipped to image orientation (``read_back=True``, which waits for the draw as well). Without
either the time would only be that of handing commands to the driver. Shader compilation,
buffer uploads and the first frames (``warmup``) are left out: llvmpipe compiles its
rasterizer and shader code on the first draw.
"""

from __future__ import annotations

import statistics
import time

from ..gl.context import current_gl_context
from .frame import DEFAULT_SIZE
from .gl_renderer import prepare_frame

__all__ = ["gl_frame_benchmark"]


def gl_frame_benchmark(
    scene,
    method: str = "exact",
    n: float | None = 64.0,
    size=DEFAULT_SIZE,
    repeats: int = 20,
    *,
    warmup: int = 3,
    read_back: bool = True,
    shading: str = "phong",
    cosine: str = "half-vector",
    **options,
) -> dict:
    """Median, minimum and maximum seconds per frame of the GL renderer
    (:func:`specshade.render.gl_renderer.render`).

    Parameters
    ----------
    scene, method, n, size, shading, cosine, **options
        As for :func:`specshade.render.gl_renderer.render`.
    repeats
        Timed frames (at least 1).
    warmup
        Untimed frames drawn first.
    read_back
        Whether each frame includes reading the image back (else it ends with ``glFinish``).

    Returns
    -------
    dict
        ``median``, ``min``, ``max`` (seconds), ``repeats``, ``read_back``, ``set_up``
        (seconds to compile and upload, not in the frame times), ``renderer``, ``size``,
        ``method``, ``exponents``, ``triangles``.
    """
    if isinstance(repeats, bool) or not isinstance(repeats, int) or repeats < 1:
        raise ValueError(f"repeats = {repeats!r} must be a positive integer")
    if isinstance(warmup, bool) or not isinstance(warmup, int) or warmup < 0:
        raise ValueError(f"warmup = {warmup!r} must be a non-negative integer")
    started = time.perf_counter()
    frame = prepare_frame(scene, method, n, size, shading, cosine, **options)
    try:
        set_up = time.perf_counter() - started

        def one_frame():
            frame.draw()
            if read_back:
                frame.read()
            else:
                frame.finish()

        with current_gl_context():  # held for the whole run: no other thread draws in between
            for _ in range(warmup):
                one_frame()
            times = []
            for _ in range(repeats):
                begin = time.perf_counter()
                one_frame()
                times.append(time.perf_counter() - begin)
    finally:
        frame.release()
    return {
        "median": statistics.median(times),
        "min": min(times),
        "max": max(times),
        "repeats": repeats,
        "read_back": bool(read_back),
        "set_up": set_up,
        "renderer": frame.info["renderer"],
        "size": frame.info["size"],
        "method": frame.info["method"],
        "exponents": frame.info["exponents"],
        "triangles": frame.info["triangles"],
    }
