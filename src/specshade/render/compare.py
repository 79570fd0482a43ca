"""Side-by-side comparison of lobe methods on one scene: metrics and a contact sheet.

Every method's image is compared with the ``exact`` method's image of the same scene, view and
lighting. Metrics are computed on the displayed values: sRGB-encoded, clipped to [0, 1],
before 8-bit rounding and without labels.

``max_abs_error``, ``mean_abs_error``
    Over every pixel and channel.
``psnr``
    Peak signal-to-noise ratio in dB for a peak of 1 (``None`` where the images are equal,
    whose PSNR is infinite), by :func:`skimage.metrics.peak_signal_noise_ratio`.
``ssim``
    Structural similarity over the three channels, by
    :func:`skimage.metrics.structural_similarity` (data range 1, 7-pixel windows).
``share_off_by_more_than_1_255``
    The fraction of pixels with a channel that differs by more than 1/255: one step of an
    8-bit display.
"""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np

from .._files import write_together
from .._json import dumps
from ..lobes import canonical_name
from .image import png_bytes
from .pipeline import render, validate_size
from .scene import Scene, load_scene

REFERENCE_METHOD = "exact"
SHEET_NAME = "contact_sheet.png"
METRICS_NAME = "metrics.json"
ONE_STEP = 1.0 / 255.0
# One step of 8-bit values divided by 255 is a/255 - b/255, which rounding can put a few
# ulps above 1/255: a pixel one step off is not off by more than one step.
OFF_THRESHOLD = ONE_STEP * (1.0 + 1e-9)
# SSIM's 7 x 7 window needs images at least that large.
MIN_COMPARE_SIDE = 7


def image_metrics(reference: np.ndarray, image: np.ndarray) -> dict:
    """The module's metrics of ``image`` against ``reference`` (both ``(H, W, 3)`` in [0, 1]).

    Parameters
    ----------
    reference : numpy.ndarray, shape (H, W, 3)
        The reference image, values in [0, 1] (8-bit sRGB divided by 255, or linear);
        ``H`` and ``W`` at least 7 for SSIM's window.
    image : numpy.ndarray, shape (H, W, 3)
        The image compared, of the same shape and scale.

    Returns
    -------
    dict
        ``max_abs_error`` and ``mean_abs_error`` over all channels, ``psnr`` in dB (``None``
        for identical images), ``ssim`` (7 x 7 window, averaged over the channels) and
        ``share_off_by_more_than_1_255``: the share of pixels whose largest channel
        difference exceeds 1/255.

    Examples
    --------
    >>> import numpy as np
    >>> same = np.zeros((8, 8, 3))
    >>> metrics = image_metrics(same, same)
    >>> metrics["psnr"], metrics["ssim"], metrics["max_abs_error"]
    (None, 1.0, 0.0)
    """
    from skimage.metrics import peak_signal_noise_ratio, structural_similarity

    reference = np.asarray(reference, dtype=np.float64)
    image = np.asarray(image, dtype=np.float64)
    difference = np.abs(image - reference)
    if np.array_equal(reference, image):
        psnr = None
    else:
        psnr = float(peak_signal_noise_ratio(reference, image, data_range=1.0))
    ssim = float(
        structural_similarity(reference, image, data_range=1.0, channel_axis=2, win_size=7)
    )
    return {
        "max_abs_error": float(difference.max()),
        "mean_abs_error": float(difference.mean()),
        "psnr": psnr,
        "ssim": ssim,
        "share_off_by_more_than_1_255": float(np.mean(difference.max(axis=2) > OFF_THRESHOLD)),
    }


def _method_options(methods) -> dict:
    if isinstance(methods, str):
        methods = [methods]
    if isinstance(methods, dict):
        items = list(methods.items())
    else:
        items = [(method, {}) for method in methods]
    if not items:
        raise ValueError("compare needs at least one method")
    chosen = {}
    for label, options in items:
        if not isinstance(label, str):
            raise ValueError(f"method names must be strings, got {label!r}")
        if options is None:
            options = {}
        if not isinstance(options, dict):
            raise ValueError(f"options of method {label!r} must be a dict, got {options!r}")
        name = canonical_name(label)
        key = (
            name
            if not options
            else f"{name}({', '.join(f'{k}={v}' for k, v in sorted(options.items()))})"
        )
        chosen[key] = (name, dict(options))
    return chosen


def compare(
    scene,
    methods,
    n: float | None,
    out_dir,
    size=(480, 360),
    shading: str = "phong",
    cosine: str = "half-vector",
    *,
    normalize: bool = False,
    save_images: bool = False,
) -> dict:
    """Render ``scene`` with each method and ``exact``; write a contact sheet and metrics.

    Parameters
    ----------
    scene
        A :class:`~specshade.render.scene.Scene`, or a name or path for :func:`load_scene`.
    methods
        Method names, or a dict from method name to that method's options.
    n, size, shading, cosine, normalize
        As for :func:`~specshade.render.render`; ``size`` at least 7 x 7.
    out_dir
        Folder for ``contact_sheet.png`` and ``metrics.json`` (created if needed). Every
        file is written atomically, and all together, after every image is rendered: a
        failure leaves none of them changed.
    save_images
        Also write each method's image as ``<method>.png``.

    Returns
    -------
    dict
        ``{"scene": ..., "reference": "exact", ..., "methods": {method: metrics}}``, the
        contents of ``metrics.json`` (metrics as in the module notes).
    """
    width, height = validate_size(size, MIN_COMPARE_SIDE)
    chosen = _method_options(methods)
    if not isinstance(scene, Scene):
        scene = load_scene(scene)
    out_dir = Path(os.fspath(out_dir))
    if out_dir.exists() and not out_dir.is_dir():
        raise ValueError(f"out_dir {out_dir} exists and is not a folder")
    settings: dict = dict(
        n=n, size=(width, height), shading=shading, cosine=cosine, normalize=normalize
    )
    reference = render(scene, REFERENCE_METHOD, **settings)
    camera = reference.camera
    results = {}
    for key, (name, options) in chosen.items():
        results[key] = (
            reference
            if name == REFERENCE_METHOD and not options
            else render(scene, name, camera=camera, **settings, **options)
        )
    metrics = {key: image_metrics(reference.srgb, result.srgb) for key, result in results.items()}
    report = {
        "scene": scene.name,
        "reference": REFERENCE_METHOD,
        "n": n,
        "exponents": reference.info["exponents"],
        "size": [width, height],
        "shading": reference.info["shading"],
        "cosine": reference.info["cosine"],
        "normalize": bool(normalize),
        "space": "sRGB-encoded values in [0, 1]",
        "methods": metrics,
    }
    sheet = contact_sheet(reference, results, metrics, report)
    files: list = [
        (out_dir / SHEET_NAME, lambda file: sheet.savefig(file, format="png")),
        (out_dir / METRICS_NAME, (dumps(report, indent=2) + "\n").encode()),
    ]
    if save_images:
        files += [
            (out_dir / f"{_file_stem(key)}.png", png_bytes(result.srgb8))
            for key, result in results.items()
        ]
    write_together(files)  # all of them, or on failure none
    return report


def _file_stem(key: str) -> str:
    return "".join(c if c.isalnum() or c in "-_=." else "_" for c in key)


def contact_sheet(reference, results, metrics, report):
    """A :class:`matplotlib.figure.Figure` with one row per method: its image, and its
    difference from the reference as a heatmap with a colour bar (scaled to that method's own
    largest difference, at least 1/255). The reference itself comes first where it was not
    asked for."""
    # A bare Figure draws with the Agg canvas and leaves pyplot's global state alone.
    from matplotlib.figure import Figure

    width, height = reference.size
    rows = list(results.items())
    if REFERENCE_METHOD not in results:
        rows.insert(0, (f"{REFERENCE_METHOD} (reference)", reference))
    panel = 3.2
    aspect = height / width
    figure = Figure(
        figsize=(2 * panel + 1.0, len(rows) * (panel * aspect + 0.55) + 0.4),
        dpi=110,
        layout="constrained",
    )
    grid = figure.add_gridspec(len(rows), 2)
    for row, (key, result) in enumerate(rows):
        image_axes = figure.add_subplot(grid[row, 0])
        image_axes.imshow(result.srgb8, interpolation="nearest")
        image_axes.set_axis_off()
        image_axes.set_title(key, fontsize=9, loc="left")
        diff_axes = figure.add_subplot(grid[row, 1])
        diff_axes.set_axis_off()
        if key not in metrics:
            diff_axes.text(
                0.0,
                0.5,
                "the reference of every difference below",
                fontsize=8,
                transform=diff_axes.transAxes,
            )
            continue
        values = metrics[key]
        difference = np.abs(result.srgb.astype(np.float64) - reference.srgb).max(axis=2)
        top = max(float(difference.max()), ONE_STEP)
        heat = diff_axes.imshow(
            difference, cmap="inferno", vmin=0.0, vmax=top, interpolation="nearest"
        )
        psnr = "inf" if values["psnr"] is None else f"{values['psnr']:.1f}"
        diff_axes.set_title(
            f"|{key} - exact|  max {values['max_abs_error']:.4f}  "
            f"mean {values['mean_abs_error']:.5f}\n"
            f"PSNR {psnr} dB  SSIM {values['ssim']:.4f}  >1/255: "
            f"{100 * values['share_off_by_more_than_1_255']:.2f}%",
            fontsize=7,
            loc="left",
        )
        bar = figure.colorbar(heat, ax=diff_axes, fraction=0.046, pad=0.02)
        bar.ax.tick_params(labelsize=6)
    exponents = sorted(set(report["exponents"]))
    figure.suptitle(
        f"{report['scene']}: n = {', '.join(f'{e:g}' for e in exponents)}, "
        f"{report['shading']} shading, {report['cosine']} cosine"
        + (", normalized" if report["normalize"] else ""),
        fontsize=10,
    )
    return figure
