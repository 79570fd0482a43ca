r"""Pictures at five multiplications: each lobe the best formula for its own exponent.

The budget is five multiplications, no division and no transcendental, under the absolute
criterion, where every integer $n \le 1024$ has a formula within 0.12/255 of $t^n$ in
linear values. A picture drawn with :func:`specshade.selection.best.best_choice`'s formula
for each material's exponent is compared with the exact lobe's on 8-bit sRGB values: the
share of pixels whose largest channel differs by more than one step (:func:`share_off`).
The worst case (:func:`worst_case_scene`) draws the highlight alone, on black: there sRGB's
encoding, steep near 0, shows what a diffuse colour hides, and a budget is lossless on
screen only where that picture has no pixel off by more than one step.

:func:`sphere_shares` splits a picture's differing pixels by the mesh they lie on, each
mesh's pixels found by drawing it alone with the same camera and lights: that is how the
``spheres`` row's differences are told apart per sphere.
"""

from __future__ import annotations

import dataclasses

import numpy as np

from ..forms.families import CRITERIA
from ..render import Material, Scene, load_scene, render
from ..selection.best import best, best_choice
from .measure_cache import measure_all

__all__ = [
    "LOSSLESS_MULTIPLICATIONS",
    "SWEEP_BUDGETS",
    "SWEEP_CRITERIA",
    "best_formula",
    "lossless_budgets",
    "worst_case_sweep",
    "difference_steps",
    "figure_lossless",
    "lossless_comparison",
    "mesh_masks",
    "share_off",
    "sphere_shares",
    "worst_case_scene",
]

LOSSLESS_MULTIPLICATIONS = 5  # and no division, no transcendental; absolute criterion
LOSSLESS_SCENES = (("teapot", (480, 360)), ("spheres", (640, 160)))
# The worst-case sweep: every budget and criterion, each exponent its own best formula.
SWEEP_BUDGETS = tuple(range(3, 9))
SWEEP_CRITERIA = CRITERIA
# The exponent of materials without their own (the teapot's).
DEFAULT_EXPONENT = 64.0


def difference_steps(image: np.ndarray, reference: np.ndarray) -> np.ndarray:
    """The largest channel difference of each pixel, in 8-bit steps: ``(H, W)`` integers.

    Examples
    --------
    >>> a = np.zeros((1, 2, 3), dtype=np.uint8)
    >>> b = np.array([[[0, 2, 1], [0, 0, 0]]], dtype=np.uint8)
    >>> difference_steps(a, b).tolist()
    [[2, 0]]
    """
    return np.abs(image.astype(np.int64) - reference.astype(np.int64)).max(axis=-1)


def share_off(image: np.ndarray, reference: np.ndarray, mask: np.ndarray | None = None) -> float:
    """The share of pixels (of ``mask``'s, or of all) whose largest channel difference
    between two 8-bit images is more than one step (1/255).

    Examples
    --------
    >>> a = np.zeros((1, 2, 3), dtype=np.uint8)
    >>> share_off(a, np.array([[[0, 2, 0], [1, 1, 1]]], dtype=np.uint8))
    0.5
    """
    off = difference_steps(image, reference) > 1
    if mask is not None:
        off = off[mask]
    return float(off.mean()) if off.size else 0.0


def mesh_masks(scene, size, camera, lights) -> list[np.ndarray]:
    """For each mesh of ``scene``, the pixels it covers when drawn alone (same camera and
    lights, exact lobe): ``(H, W)`` booleans, one per mesh."""
    masks = []
    background = np.asarray(scene.background, dtype=np.float32)
    for mesh in scene.meshes:
        alone = dataclasses.replace(scene, meshes=(mesh,), labels=())
        image = render(alone, "exact", None, size=size, camera=camera, lights=lights)
        masks.append(np.any(image.linear != background, axis=-1))
    return masks


def sphere_shares(image, reference, masks) -> list[float]:
    """:func:`share_off` of each mesh's pixels (``masks`` from :func:`mesh_masks`)."""
    return [share_off(image, reference, mask) for mask in masks]


def worst_case_scene(scene):
    """``scene`` with the highlight alone: every material black (no diffuse colour) with
    ``k_s = 1``, and no ambient light; exponents, lights, camera and labels kept.

    Raises
    ------
    ValueError
        Where ``scene`` is not a :class:`~specshade.render.Scene`.
    """
    if not isinstance(scene, Scene):
        raise ValueError(f"worst_case_scene takes a Scene, got {type(scene).__name__}")
    meshes = tuple(
        dataclasses.replace(
            mesh,
            material=dataclasses.replace(
                mesh.material or Material(), diffuse=(0.0, 0.0, 0.0), k_s=1.0
            ),
        )
        for mesh in scene.meshes
    )
    return dataclasses.replace(scene, meshes=meshes, ambient=(0.0, 0.0, 0.0))


def lossless_comparison(
    scene_name: str, size, method=None, n: float = 64.0, worst_case: bool = False, **options
) -> dict:
    """One scene drawn with ``method`` (by default the best formula of each material's own
    exponent within :data:`LOSSLESS_MULTIPLICATIONS`, absolute criterion) beside the exact lobe.

    Parameters
    ----------
    scene_name
        A built-in scene's name.
    size
        ``(width, height)``.
    method, **options
        A method name and its options, or a lobe choice; ``None``:
        ``best_choice(max_multiplications=5, criterion="absolute")``.
    n
        The exponent of materials without their own.
    worst_case
        Draw :func:`worst_case_scene` of the scene: the highlight alone, on black.

    Returns
    -------
    dict
        ``approximation`` and ``exact`` (:class:`~specshade.render.RenderResult`), ``share``
        and ``pixels_off`` (the share and the count of pixels off by more than 1/255),
        ``largest_step``, ``max_difference`` (linear),
        ``lobes`` and ``exponents`` (per material), and ``mesh_shares`` (per mesh) where the
        scene has more than one mesh.
    """
    scene = load_scene(scene_name)
    if worst_case:
        scene = worst_case_scene(scene)
    camera = scene.framed_camera(size[0] / size[1])
    lights = scene.scene_lights(camera)
    views = {"size": size, "camera": camera, "lights": lights}
    if method is None:
        method = best_choice(max_multiplications=LOSSLESS_MULTIPLICATIONS, criterion="absolute")
    approximation = render(scene, method, n, **views, **options)
    exact = render(scene, "exact", n, **views)
    result = {
        "approximation": approximation,
        "exact": exact,
        "share": share_off(approximation.srgb8, exact.srgb8),
        "pixels_off": int(
            np.count_nonzero(difference_steps(approximation.srgb8, exact.srgb8) > 1)
        ),
        "largest_step": int(difference_steps(approximation.srgb8, exact.srgb8).max()),
        "max_difference": float(np.abs(approximation.linear - exact.linear).max()),
        "lobes": approximation.info["lobes"],
        "exponents": approximation.info["exponents"],
    }
    if len(scene.meshes) > 1:
        masks = mesh_masks(scene, size, camera, lights)
        result["mesh_shares"] = sphere_shares(approximation.srgb8, exact.srgb8, masks)
        result["mesh_pixels"] = [int(mask.sum()) for mask in masks]
        width = size[0]
        off = difference_steps(approximation.srgb8, exact.srgb8) > 1
        count = len(scene.meshes)
        # The differing pixels counted by equal columns of the image instead of by mesh.
        result["column_counts"] = [
            int(off[:, k * width // count : (k + 1) * width // count].sum()) for k in range(count)
        ]
        result["mesh_counts"] = [int(off[mask].sum()) for mask in masks]
    return result


def figure_lossless(comparison: dict, title: str):
    """``(figure, axes)``: the approximation, the exact picture and the difference heat map
    (largest channel difference in 8-bit steps) of one :func:`lossless_comparison`."""
    from matplotlib.figure import Figure

    approximation, exact = comparison["approximation"].srgb8, comparison["exact"].srgb8
    steps = difference_steps(approximation, exact)
    height, width = steps.shape
    wide = width / height > 2.0
    size = (9.0, 3 * 9.0 * height / width + 2.0) if wide else (12.0, 3.8)
    figure = Figure(figsize=size, layout="constrained")
    axes = figure.subplots(3, 1) if wide else figure.subplots(1, 3)
    for axis, picture, label in (
        (axes[0], approximation, "best formula per exponent"),
        (axes[1], exact, "exact"),
    ):
        axis.imshow(picture)
        axis.set_title(label, fontsize=9)
        axis.axis("off")
    shown = axes[2].imshow(steps, cmap="magma", vmin=0, vmax=max(2, int(steps.max())))
    figure.colorbar(
        shown, ax=axes[2], orientation="horizontal" if wide else "vertical", shrink=0.6
    )
    axes[2].set_title(
        f"difference (8-bit steps); {100 * comparison['share']:.3g} % of pixels off by > 1",
        fontsize=9,
    )
    axes[2].axis("off")
    figure.suptitle(title, fontsize=10)
    return figure, axes


def best_formula(n: float, multiplications: int, criterion: str) -> list:
    """``[method, options, holds_bound]`` of :func:`specshade.best` for ``n`` within
    ``multiplications`` (no division, no transcendental) under ``criterion``: one task of
    :func:`worst_case_sweep`, run in parallel and cached.

    Where no formula of the budget holds ``best``'s bound on the absolute error
    (:data:`specshade.defaults.MAX_ABSOLUTE_ERROR`), the bound is lifted and ``holds_bound``
    is ``False``: the picture then shows what the budget's best formula draws beyond it.
    """
    try:
        result = best(float(n), max_multiplications=int(multiplications), criterion=criterion)
        holds = True
    except ValueError:
        result = best(
            float(n),
            max_multiplications=int(multiplications),
            criterion=criterion,
            max_absolute_error=None,
        )
        holds = False
    return [result.method, dict(result.options), holds]


def _scene_exponents(scene) -> list:
    found = {
        float(mesh.material.exponent)
        for mesh in scene.meshes
        if mesh.material is not None and mesh.material.exponent is not None
    }
    if any(mesh.material is None or mesh.material.exponent is None for mesh in scene.meshes):
        found.add(DEFAULT_EXPONENT)
    return sorted(found)


def worst_case_sweep(
    scenes=LOSSLESS_SCENES,
    criteria=SWEEP_CRITERIA,
    budgets=SWEEP_BUDGETS,
    cache=None,
    jobs: int | None = None,
) -> list:
    """The worst case (:func:`worst_case_scene`: the highlight alone on black) of each
    scene drawn for every criterion and budget, each material's exponent with its own best
    formula (:func:`best_formula`), against the exact lobe.

    Parameters
    ----------
    scenes
        ``(name, (width, height))`` of built-in scenes.
    criteria, budgets
        What :func:`specshade.best` is asked, each with each.
    cache, jobs
        As for :func:`specshade.analysis.measure_cache.measure_all`: the choices of
        :func:`best_formula` are computed in parallel and kept in ``cache``.

    Returns
    -------
    list of dict
        ``scene``, ``criterion``, ``multiplications``, ``pixels_off`` (pixels whose
        largest channel is more than one 8-bit sRGB step from the exact picture's),
        ``largest_step``, ``holds_bound`` (whether every formula of the row holds
        :func:`specshade.best`'s bound on the absolute error; where one cannot, the row
        draws the budget's best formula with the bound lifted) and ``lobes`` (``n``,
        ``method``, ``options`` and ``holds_bound`` per exponent).
    """
    loaded = {name: worst_case_scene(load_scene(name)) for name, _ in scenes}
    exponents = sorted({n for scene in loaded.values() for n in _scene_exponents(scene)})
    tasks = [(n, m, c) for n in exponents for m in budgets for c in criteria]
    chosen = {
        task: (found[0], found[1], bool(found[2]) if len(found) > 2 else True)
        for task, found in zip(tasks, measure_all(best_formula, tasks, cache=cache, jobs=jobs))
    }
    rows = []
    for name, size in scenes:
        scene = loaded[name]
        camera = scene.framed_camera(size[0] / size[1])
        views = {"size": size, "camera": camera, "lights": scene.scene_lights(camera)}
        exact = render(scene, "exact", DEFAULT_EXPONENT, **views).srgb8
        for criterion in criteria:
            for m in budgets:

                def choose(n, m=m, criterion=criterion):
                    method, options, _ = chosen[(float(n), m, criterion)]
                    return method, dict(options)

                image = render(scene, choose, DEFAULT_EXPONENT, **views).srgb8
                steps = difference_steps(image, exact)
                rows.append(
                    {
                        "scene": name,
                        "criterion": criterion,
                        "multiplications": m,
                        "pixels_off": int(np.count_nonzero(steps > 1)),
                        "largest_step": int(steps.max()),
                        "holds_bound": all(
                            chosen[(n, m, criterion)][2] for n in _scene_exponents(scene)
                        ),
                        "lobes": [
                            {
                                "n": n,
                                "method": chosen[(n, m, criterion)][0],
                                "options": chosen[(n, m, criterion)][1],
                                "holds_bound": chosen[(n, m, criterion)][2],
                            }
                            for n in _scene_exponents(scene)
                        ],
                    }
                )
    return rows


def lossless_budgets(rows: list) -> dict:
    """For each criterion of :func:`worst_case_sweep`'s ``rows``, the smallest budget from
    which every scene shows no pixel off by more than one step (``None``: none of them).

    Examples
    --------
    >>> lossless_budgets([{"criterion": "display", "multiplications": 5, "pixels_off": 0},
    ...                   {"criterion": "display", "multiplications": 4, "pixels_off": 2}])
    {'display': 5}
    """
    found: dict = {}
    for criterion in dict.fromkeys(row["criterion"] for row in rows):
        budgets = sorted({row["multiplications"] for row in rows if row["criterion"] == criterion})
        clean = [
            m
            for m in budgets
            if all(
                row["pixels_off"] == 0
                for row in rows
                if row["criterion"] == criterion and row["multiplications"] >= m
            )
        ]
        found[criterion] = clean[0] if clean else None
    return found
