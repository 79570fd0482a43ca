"""Frame benchmark: the software renderer (and the OpenGL path, where it runs) in one run.

Each scene is loaded once; each frame is a full :func:`specshade.render.render` call (vertex
stage, rasterization, per-pixel shading with the lobe inside the compiled loop) into a float
linear image, timed after a warm-up frame that also compiles the kernels. sRGB encoding and
PNG writing are outside the numbers.

The default scenes are built in, so the benchmark runs anywhere: the ``teapot`` (9120
triangles, many pixels per triangle) and the ``knot`` (131072 triangles, a few pixels per
triangle at 1920x1080), which load the rasterizer's set-up and its shading differently.
"""

from __future__ import annotations

from ..gl import gl_available
from ..render import load_scene, render, validate_size
from ..render.gl_benchmark import gl_frame_benchmark
from .kernels import time_call

DEFAULT_SCENES = ("teapot", "knot")
DEFAULT_METHODS = ("exact", "pow2-schlick")
DEFAULT_FRAME_SIZE = (1920, 1080)


def frame_benchmark(
    scenes=DEFAULT_SCENES,
    methods=DEFAULT_METHODS,
    size=DEFAULT_FRAME_SIZE,
    n: float = 64.0,
    repeats: int = 5,
    gl: bool = True,
    progress=None,
) -> dict:
    """Frame time and Mpixel/s of the software renderer, and of OpenGL where it runs.

    Parameters
    ----------
    scenes, methods : sequence of str
        Scene names or mesh paths (as :func:`specshade.render.load_scene` takes them), and
        the lobe methods to time in each.
    size, n : pair of int, float
        ``(width, height)`` of each frame in pixels; the exponent of every material.
    repeats, gl, progress : int, bool, callable or None
        Frames timed per case (positive); whether to time OpenGL too, where a context can
        be created; ``progress(step, done, total)``, called after each scene and method.

    Returns
    -------
    dict
        ``{"size", "n", "repeats", "records", "skipped", "gl"}``; a record has ``scene``,
        ``method``, ``backend`` (``"software"`` or ``"gl"``), ``median``/``low``/``high``
        seconds, ``mpixels_per_s`` and, for methods other than ``exact``,
        ``speedup_vs_exact`` (exact's median over this one's, same backend). GL frames
        include reading the image back, as the software renderer's end with the image in
        memory; their ``draw_median`` ends at ``glFinish`` instead. Software records gain
        ``software_vs_gl``: the software frame time over the GL one (below 1: faster than
        the driver). ``gl`` says which driver ran, or why none did. Scenes that cannot be
        loaded here (a shared mesh whose folder is absent, a missing file) are listed in
        ``skipped`` with the reason.

    Raises
    ------
    ValueError
        For a bad ``size`` or ``repeats``; for a bad method or ``n`` once its case is timed.
    """
    gl_state = {"available": False, "renderer": None, "reason": "not asked for"}
    if gl:
        available, reason = gl_available()
        gl_state = {"available": available, "renderer": None, "reason": reason}

    width, height = validate_size(size)
    if isinstance(repeats, bool) or not isinstance(repeats, int) or repeats < 1:
        raise ValueError(f"repeats = {repeats!r} must be a positive integer")
    pixels = width * height
    records, skipped = [], []
    total = len(scenes) * len(methods)
    done = 0
    for scene_name in scenes:
        try:
            scene = load_scene(scene_name)
        except (ValueError, OSError) as error:
            skipped.append({"scene": scene_name, "reason": str(error)})
            done += len(methods)
            continue
        exact_median = None
        for method in methods:
            timing = time_call(
                lambda: render(scene, method, n, size=(width, height)), pixels, repeats
            )
            record = {
                "scene": scene_name,
                "method": method,
                "backend": "software",
                "median": timing.median,
                "low": timing.low,
                "high": timing.high,
                "mpixels_per_s": timing.throughput,
            }
            if method == "exact":
                exact_median = timing.median
            elif exact_median is not None:
                record["speedup_vs_exact"] = exact_median / timing.median
            records.append(record)
            if gl_state["available"]:
                gl_record = _gl_record(scene, scene_name, method, n, (width, height), repeats)
                gl_state["renderer"] = gl_record.pop("renderer")
                record["software_vs_gl"] = timing.median / gl_record["median"]
                records.append(gl_record)
            done += 1
            if progress is not None:
                progress(f"{scene_name} {method}", done, total)
        _gl_speedups(records, scene_name)
    return {
        "size": [width, height],
        "n": n,
        "repeats": repeats,
        "records": records,
        "skipped": skipped,
        "gl": gl_state,
    }


def _gl_record(scene, scene_name, method, n, size, repeats) -> dict:
    pixels = size[0] * size[1]
    with_read_back = gl_frame_benchmark(scene, method, n, size, repeats, read_back=True)
    draw_only = gl_frame_benchmark(scene, method, n, size, repeats, read_back=False)
    return {
        "scene": scene_name,
        "method": method,
        "backend": "gl",
        "median": with_read_back["median"],
        "low": with_read_back["min"],
        "high": with_read_back["max"],
        "mpixels_per_s": pixels / with_read_back["median"] / 1e6,
        "draw_median": draw_only["median"],
        "renderer": with_read_back["renderer"],
    }


def _gl_speedups(records: list, scene_name: str) -> None:
    gl_records = [r for r in records if r["backend"] == "gl" and r["scene"] == scene_name]
    exact = next((r for r in gl_records if r["method"] == "exact"), None)
    if exact is None:
        return
    for record in gl_records:
        if record is not exact:
            record["speedup_vs_exact"] = exact["median"] / record["median"]
