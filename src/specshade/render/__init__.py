"""A Phong-shading software rasterizer that draws meshes with any lobe method.

The renderer is small stages, each in its own module:

* :mod:`~specshade.render.scene` and :mod:`~specshade.render.mesh`: scenes, materials,
  lights, the built-in scenes and mesh files read through trimesh (normals computed with a
  crease angle where a file has none); :mod:`~specshade.render.teapot` (the Utah teapot from
  Newell's Bézier patches) and :mod:`~specshade.render.knot` (a knotted tube), built-in
  meshes with exact normals;
* :mod:`~specshade.render.camera`: look-at cameras and automatic framing;
* :mod:`~specshade.render.raster`: vertex stage, near-plane clipping, fixed-point edge
  functions with the top-left rule, a depth buffer, row bands rasterized in parallel;
* :mod:`~specshade.render.shading`: the fragment stage, the Phong reflection model with the
  Blinn or Phong lobe of any registry method inside the compiled pixel loop, evaluated by
  flat, Gouraud or Phong shading;
* :mod:`~specshade.render.lobe_choice`: one method for every material, or a lobe choice
  that gives each material's exponent its own method and options;
* :mod:`~specshade.render.image` and :mod:`~specshade.render.compare`: sRGB, PNG files, and a
  contact sheet with metrics against the exact lobe.

:func:`render` is the entry point.

>>> from specshade.render import render
>>> image = render("sphere", "pow2-schlick", 64, size=(32, 24))
>>> image.linear.shape, image.srgb8.dtype.name
((24, 32, 3), 'uint8')
"""

from __future__ import annotations

from .camera import Camera, frame_bounds, frame_points
from .compare import compare, image_metrics
from .image import RenderResult, encode_srgb, to_srgb8
from .knot import knot_mesh
from .lobe_choice import LobeChoice, lobes_per_exponent
from .mesh import Mesh, make_mesh, smooth_normals
from .mesh_files import load_mesh_file
from .pipeline import MAX_IMAGE_SIDE, render, validate_size
from .scene import (
    Label,
    Light,
    Material,
    Scene,
    default_lights,
    load_scene,
    mesh_folder,
    scene_names,
    sphere_mesh,
    torus_mesh,
)
from .shading import COSINES, SHADINGS, energy_normalization
from .teapot import teapot_mesh

__all__ = [
    "Camera",
    "COSINES",
    "Label",
    "LobeChoice",
    "Light",
    "MAX_IMAGE_SIDE",
    "Material",
    "Mesh",
    "RenderResult",
    "SHADINGS",
    "Scene",
    "compare",
    "default_lights",
    "encode_srgb",
    "energy_normalization",
    "frame_bounds",
    "frame_points",
    "image_metrics",
    "knot_mesh",
    "load_mesh_file",
    "load_scene",
    "lobes_per_exponent",
    "make_mesh",
    "mesh_folder",
    "render",
    "scene_names",
    "smooth_normals",
    "sphere_mesh",
    "teapot_mesh",
    "to_srgb8",
    "torus_mesh",
    "validate_size",
]
