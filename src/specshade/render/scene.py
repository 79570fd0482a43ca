r"""Scenes: meshes with materials, lights, a camera; the built-in scenes; :func:`load_scene`.

Built-in scenes
---------------
Always available, generated here with exact normals; nothing is read from a file:

``sphere``
    A unit sphere (subdivided icosahedron, exact normals).
``torus``
    A torus of radii 1 and 0.4, tilted towards the camera (exact normals).
``spheres``
    A row of five spheres with exponents n = 1, 4, 16, 64, 256, each labelled below.
``teapot``
    The Utah teapot tessellated from Newell's Bézier patches (:mod:`~specshade.render.teapot`),
    normals from the patches' derivatives: 9120 triangles.
``knot``
    A tube around a trefoil knot with exact normals (:mod:`~specshade.render.knot`):
    131072 triangles, the heavy scene of the frame benchmark.

Shared meshes
-------------
Optional: the classic test models in the shared mesh folder, ``$SPECSHADE_MESHES`` when set,
else ``../shared/meshes`` beside the repository, by their file names (``bunny``, ``suzanne``,
``spot`` there). A file whose name is a built-in scene's is reached by that name with
``-mesh`` added: ``teapot-mesh`` is the folder's ``teapot.obj``. Where the folder is absent
these names are not offered, and asking for one says which folder is missing.

Any other argument is taken as the path of a mesh file.

Exponents
---------
A material's ``exponent`` of ``None`` means "the exponent the renderer is given"; a
material with its own exponent keeps it (the ``spheres`` scene, an MTL file's ``Ns``).
An MTL ``Ns`` lies in [0, 1000]; it becomes $n = \min(\max(N_s, 1), 1024)$, the lobe
library's range. A glTF roughness $r$ becomes the Blinn exponent with the same width,
$n = 2/\alpha^2 - 2$ with $\alpha = r^2$, clamped the same way.
"""

from __future__ import annotations

import math
import os
from dataclasses import dataclass, field, replace
from functools import cached_property
from pathlib import Path

import numpy as np

from .._validation import validate_choice
from .camera import Camera, as_vector, frame_points, unit
from .knot import knot_mesh
from .material import (  # noqa: F401 - N_MIN, N_MAX: part of this module's interface
    N_MAX,
    N_MIN,
    Material,
    color_vector,
    material_from_trimesh,
    non_negative,
)
from .mesh import MESH_EXTENSIONS, Mesh, closed_grid_corners, make_mesh
from .mesh_files import load_mesh_file
from .teapot import DEFAULT_SUBDIVISIONS, teapot_mesh

MESHES_ENVIRONMENT_VARIABLE = "SPECSHADE_MESHES"
SPHERES_EXPONENTS = (1, 4, 16, 64, 256)
# Short names of the shared meshes whose file names are longer.
MESH_ALIASES = {"bunny": "stanford-bunny"}


@dataclass(frozen=True)
class Light:
    """A directional or point light, in world coordinates.

    Use :meth:`directional` or :meth:`point`. ``color * intensity`` is the light's strength:
    a directional light of strength 1 gives a white Lambertian surface facing it the
    radiance 1; a point light's strength falls off as the inverse square of the distance.

    Parameters
    ----------
    kind : {"directional", "point"}
        What the light is.
    vector : tuple of 3 floats
        For a directional light the direction from the scene towards it (normalized on
        construction; not zero); for a point light its position. World coordinates.
    color : tuple of 3 floats, default (1.0, 1.0, 1.0)
        Linear RGB, each finite and at least 0.
    intensity : float, default 1.0
        The factor on ``color``, finite and at least 0.

    Raises
    ------
    ValueError
        For an unknown ``kind``, a ``vector`` that is not 3 finite numbers (or is zero for a
        directional light), or a negative or non-finite colour or intensity.
    """

    kind: str
    vector: tuple  # towards the light (directional, unit) or the light's position (point)
    color: tuple = (1.0, 1.0, 1.0)
    intensity: float = 1.0

    KINDS = ("directional", "point")

    def __post_init__(self):
        validate_choice(self.kind, self.KINDS, "light kind")
        if self.kind == "directional":
            vector = unit(self.vector, "light direction")
        else:
            vector = as_vector(self.vector, "light position")
        object.__setattr__(self, "vector", tuple(float(v) for v in vector))
        object.__setattr__(self, "color", color_vector(self.color, "light color"))
        object.__setattr__(self, "intensity", non_negative(self.intensity, "light intensity"))

    @classmethod
    def directional(cls, direction, color=(1.0, 1.0, 1.0), intensity: float = 1.0) -> Light:
        """Light from infinitely far away; ``direction`` points from the scene towards it."""
        return cls("directional", direction, color, intensity)

    @classmethod
    def point(cls, position, color=(1.0, 1.0, 1.0), intensity: float = 1.0) -> Light:
        """Light from ``position``, falling off as the inverse square of the distance."""
        return cls("point", position, color, intensity)


@dataclass(frozen=True)
class Label:
    """Text drawn on the 8-bit image, centred on the projection of ``anchor`` (world).

    Parameters
    ----------
    anchor : tuple of 3 floats
        The point, in world coordinates, whose projection the text is centred on.
    text : str
        The text to draw.
    """

    anchor: tuple
    text: str


@dataclass(frozen=True)
class Scene:
    """Meshes, lights and a camera.

    Parameters
    ----------
    meshes
        The :class:`~specshade.render.mesh.Mesh` objects to draw.
    lights
        The :class:`Light` objects; an empty tuple gives the default rig of
        :func:`default_lights` around the framed view.
    camera
        A :class:`~specshade.render.camera.Camera`, or ``None`` to frame the scene's bounds
        automatically from ``view_direction``.
    view_direction
        For automatic framing: from the scene's centre towards the eye, world coordinates.
    up
        For automatic framing: the world direction that appears upwards.
    ambient
        Linear RGB ambient light, multiplied by each material's diffuse colour.
    background
        Linear RGB of pixels that no triangle covers.
    labels
        :class:`Label` objects, drawn on the 8-bit image after rendering.
    name : str, default "scene"
        The scene's name, reported in render and comparison records.
    info : dict, optional
        Free facts about the scene's origin (a mesh file's ``"path"``); not compared.

    Raises
    ------
    ValueError
        Where there is no mesh, or a mesh, material, light or camera is not of its class.
    """

    meshes: tuple
    lights: tuple = ()
    camera: Camera | None = None
    view_direction: tuple = (0.35, 0.3, 1.0)
    up: tuple = (0.0, 1.0, 0.0)
    ambient: tuple = (0.03, 0.03, 0.03)
    background: tuple = (0.0, 0.0, 0.0)
    labels: tuple = ()
    name: str = "scene"
    info: dict = field(default_factory=dict, compare=False)

    def __post_init__(self):
        meshes = tuple(self.meshes) if not isinstance(self.meshes, Mesh) else (self.meshes,)
        if not meshes:
            raise ValueError("a scene needs at least one mesh")
        for mesh in meshes:
            if not isinstance(mesh, Mesh):
                raise ValueError(f"scene meshes must be Mesh objects, got {type(mesh).__name__}")
            if mesh.material is not None and not isinstance(mesh.material, Material):
                raise ValueError(f"material of mesh {mesh.name!r} must be a Material")
        lights = tuple(self.lights)
        for light in lights:
            if not isinstance(light, Light):
                raise ValueError(f"scene lights must be Light objects, got {type(light).__name__}")
        if self.camera is not None and not isinstance(self.camera, Camera):
            raise ValueError(f"camera must be a Camera, got {type(self.camera).__name__}")
        object.__setattr__(self, "meshes", meshes)
        object.__setattr__(self, "lights", lights)
        object.__setattr__(self, "labels", tuple(self.labels))
        unit(self.view_direction, "view direction")
        unit(self.up, "up direction")
        object.__setattr__(self, "ambient", color_vector(self.ambient, "ambient color"))
        object.__setattr__(self, "background", color_vector(self.background, "background color"))

    @cached_property
    def bounds(self) -> np.ndarray:
        """``(2, 3)`` bounding box of every mesh, world coordinates."""
        boxes = np.stack([mesh.bounds for mesh in self.meshes])
        bounds = np.stack([boxes[:, 0].min(axis=0), boxes[:, 1].max(axis=0)])
        bounds.setflags(write=False)
        return bounds

    @property
    def triangle_count(self) -> int:
        return int(sum(len(mesh.triangles) for mesh in self.meshes))

    @cached_property
    def _framed_cameras(self) -> dict:
        return {}

    def framed_camera(self, aspect: float) -> Camera:
        """The scene's camera, or one framing its bounds for an image of ``aspect`` = w / h."""
        if self.camera is not None:
            return self.camera
        camera = self._framed_cameras.get(aspect)
        if camera is None:
            camera = self._frame(aspect)
            self._framed_cameras[aspect] = camera
        return camera

    def _frame(self, aspect: float) -> Camera:
        points = [mesh.positions for mesh in self.meshes]
        if self.labels:
            # Room for the text below each anchor (a fraction of the scene's size).
            anchors = np.array([label.anchor for label in self.labels], dtype=np.float64)
            low, high = self.bounds
            drop = 0.12 * float(np.max(high - low)) * unit(self.up, "up direction")
            points += [anchors, anchors - drop]
        return frame_points(np.concatenate(points), aspect, self.view_direction, self.up)

    def scene_lights(self, camera: Camera) -> tuple:
        """The scene's lights, or :func:`default_lights` around ``camera``."""
        return self.lights if self.lights else default_lights(self.bounds, camera)

    def with_material(self, material: Material) -> Scene:
        """The same scene with ``material`` on every mesh."""
        return replace(self, meshes=tuple(mesh.with_material(material) for mesh in self.meshes))

    def with_camera(self, camera: Camera | None) -> Scene:
        return replace(self, camera=camera)

    def with_lights(self, lights) -> Scene:
        return replace(self, lights=tuple(lights))

    def with_view(self, view_direction) -> Scene:
        """The same scene framed from ``view_direction`` (from its centre towards the eye)."""
        return replace(self, view_direction=tuple(unit(view_direction, "view direction")))


def default_lights(bounds, camera: Camera) -> tuple:
    """A key light above left of the camera and a weaker warm point light to its right.

    Placed relative to the camera and sized to the scene, so every scene is lit alike.

    Parameters
    ----------
    bounds : array_like, shape (2, 3)
        The scene's lowest and highest corner, world coordinates.
    camera : Camera
        The camera the lights are placed around.

    Returns
    -------
    tuple of Light
        ``(key, fill)``: a directional key light of intensity 0.9 and a warm point light
        three bounding radii from the centre, its intensity scaled by the square of that
        distance so that it lights the scene alike at any size.
    """
    bounds = np.asarray(bounds, dtype=np.float64)
    center = 0.5 * (bounds[0] + bounds[1])
    radius = max(0.5 * float(np.linalg.norm(bounds[1] - bounds[0])), 1e-12)
    view = camera.view_matrix()
    right, up, backward = view[0, :3], view[1, :3], view[2, :3]  # world coordinates
    key = Light.directional(backward - 0.8 * right + 0.9 * up, intensity=0.9)
    fill_position = center + 3.0 * radius * unit(backward + 1.2 * right + 0.2 * up, "fill")
    fill = Light.point(fill_position, color=(1.0, 0.9, 0.8), intensity=0.45 * (3.0 * radius) ** 2)
    return (key, fill)


# --------------------------------------------------------------------------------------------
# Materials from files


# --------------------------------------------------------------------------------------------
# Built-in scenes


def mesh_folder() -> Path:
    """The shared mesh folder: ``$SPECSHADE_MESHES``, else ``../shared/meshes`` beside the
    repository (it may not exist).

    Returns
    -------
    pathlib.Path
        The folder; not checked for existence.
    """
    override = os.environ.get(MESHES_ENVIRONMENT_VARIABLE)
    if override:
        return Path(override)
    return (Path(__file__).parents[3] / ".." / "shared" / "meshes").resolve()


def shared_mesh_names() -> dict[str, Path]:
    """Scene names of the mesh files in :func:`mesh_folder` (empty where it is absent).

    A file named like a built-in scene gets ``-mesh`` added (``teapot.obj``: ``teapot-mesh``).
    """
    folder = mesh_folder()
    if not folder.is_dir():
        return {}
    names = {}
    for path in sorted(folder.iterdir()):
        if path.suffix.lower() in MESH_EXTENSIONS and path.is_file():
            stem = path.stem.lower()
            names[stem + SHADOWED_SUFFIX if stem in GENERATED_SCENES else stem] = path
    for alias, stem in MESH_ALIASES.items():
        if stem in names:
            names[alias] = names[stem]
    return names


GENERATED_SCENES = ("sphere", "torus", "spheres", "teapot", "knot")
# The shared folder's models by name (where the folder holds them).
SHARED_SCENES = ("teapot-mesh", "bunny", "suzanne", "spot")
# A shared file named like a built-in scene is reached by its name and this suffix.
SHADOWED_SUFFIX = "-mesh"


def scene_names() -> list[str]:
    """Every name :func:`load_scene` accepts here: the built-in scenes, always, then the
    shared meshes where their folder is present.

    Returns
    -------
    list of str
        ``sphere``, ``torus``, ``spheres``, ``teapot``, ``knot``, then the shared meshes.

    Examples
    --------
    >>> scene_names()[:5]
    ['sphere', 'torus', 'spheres', 'teapot', 'knot']
    """
    return list(GENERATED_SCENES) + [
        name for name in shared_mesh_names() if name not in GENERATED_SCENES
    ]


def sphere_mesh(
    subdivisions: int = 5,
    center=(0.0, 0.0, 0.0),
    radius: float = 1.0,
    material: Material | None = None,
    name: str = "sphere",
) -> Mesh:
    """A subdivided icosahedron with exact normals (the normalized positions).

    Parameters
    ----------
    subdivisions : int, default 5
        The icosahedron's subdivision level $s$: $10 \\cdot 4^s + 2$ vertices,
        $20 \\cdot 4^s$ triangles.
    center : tuple of 3 floats, default (0.0, 0.0, 0.0)
        The centre, world coordinates.
    radius : float, default 1.0
        The radius.
    material : Material, optional
        The mesh's material; ``None`` gives the default :class:`Material`.
    name : str, default "sphere"
        The mesh's name.

    Returns
    -------
    Mesh
        The sphere.

    Examples
    --------
    >>> sphere_mesh(1).triangles.shape
    (80, 3)
    """
    import trimesh

    base = trimesh.creation.icosphere(subdivisions=int(subdivisions), radius=1.0)
    directions = np.asarray(base.vertices, dtype=np.float64)
    directions /= np.linalg.norm(directions, axis=1, keepdims=True)
    positions = np.asarray(center, dtype=np.float64) + radius * directions
    return make_mesh(
        positions, np.asarray(base.faces), directions, material=material or Material(), name=name
    )


def torus_mesh(
    major: float = 1.0,
    minor: float = 0.4,
    segments: int = 128,
    rings: int = 48,
    tilt_degrees: float = 60.0,
    material: Material | None = None,
) -> Mesh:
    """A torus around the y axis, tilted about x by ``tilt_degrees``, with exact normals.

    Parameters
    ----------
    major : float, default 1.0
        The distance from the torus's centre to the tube's centre.
    minor : float, default 0.4
        The tube's radius.
    segments : int, default 128
        Vertices around the y axis.
    rings : int, default 48
        Vertices around the tube.
    tilt_degrees : float, default 60.0
        The rotation about the x axis, in degrees.
    material : Material, optional
        The mesh's material; ``None`` gives the default :class:`Material`.

    Returns
    -------
    Mesh
        The torus, named ``"torus"``: ``segments * rings`` vertices, twice as many triangles.

    Examples
    --------
    >>> torus_mesh(segments=8, rings=4).triangles.shape
    (64, 3)
    """
    u = np.linspace(0.0, 2.0 * np.pi, segments, endpoint=False)
    v = np.linspace(0.0, 2.0 * np.pi, rings, endpoint=False)
    uu, vv = np.meshgrid(u, v, indexing="ij")
    normals = np.stack([np.cos(vv) * np.cos(uu), np.sin(vv), np.cos(vv) * np.sin(uu)], axis=-1)
    ring_centers = np.stack([np.cos(uu), np.zeros_like(uu), np.sin(uu)], axis=-1) * major
    positions = ring_centers + minor * normals
    a, b, c, d = closed_grid_corners(segments, rings)
    # Counter-clockwise seen from outside the tube.
    quads = np.stack([a, d, c, b], axis=-1).reshape(-1, 4)
    angle = math.radians(tilt_degrees)
    rotation = np.array(
        [
            [1.0, 0.0, 0.0],
            [0.0, math.cos(angle), -math.sin(angle)],
            [0.0, math.sin(angle), math.cos(angle)],
        ]
    )
    positions = positions.reshape(-1, 3) @ rotation.T
    normals = normals.reshape(-1, 3) @ rotation.T
    return make_mesh(positions, quads, normals, material=material or Material(), name="torus")


def spheres_scene(exponents=SPHERES_EXPONENTS, subdivisions: int = 4) -> Scene:
    """A row of unit spheres, one per exponent, each labelled ``n = ...`` below it."""
    spacing = 2.4
    meshes = []
    labels = []
    for index, exponent in enumerate(exponents):
        x = (index - (len(exponents) - 1) / 2.0) * spacing
        material = Material(exponent=exponent, name=f"n = {exponent:g}")
        meshes.append(
            sphere_mesh(subdivisions, (x, 0.0, 0.0), 1.0, material, f"sphere n={exponent:g}")
        )
        labels.append(Label((x, -1.12, 0.0), f"n = {exponent:g}"))
    return Scene(
        tuple(meshes), view_direction=(0.0, 0.15, 1.0), labels=tuple(labels), name="spheres"
    )


TEAPOT_VIEW = (0.45, 0.45, 1.0)
KNOT_VIEW = (0.0, 0.3, 1.0)

# How each shared model is best seen (from the target towards the eye), and which way is up.
_SHARED_VIEWS = {
    "teapot": {"view_direction": TEAPOT_VIEW},
    "stanford-bunny": {"view_direction": (0.2, 0.25, 1.0)},
    "suzanne": {"view_direction": (0.0, 0.1, 1.0)},
    "spot": {"view_direction": (1.0, 0.35, -1.0)},
}


def load_scene(
    name_or_path,
    *,
    material: Material | None = None,
    lights=None,
    camera: Camera | None = None,
    normals: str = "auto",
    crease_angle: float = 60.0,
    weighting: str = "angle",
    subdivisions: int | None = None,
    view_direction=None,
) -> Scene:
    """A built-in scene by name, or the scene of a mesh file.

    Parameters
    ----------
    name_or_path
        A name from :func:`scene_names` (case-insensitive) or the path of a mesh file.
    material
        A :class:`Material` for every mesh instead of the scene's or the file's.
    lights
        :class:`Light` objects instead of the default rig.
    camera
        A :class:`~specshade.render.camera.Camera` instead of automatic framing.
    normals, crease_angle, weighting
        How mesh files get their normals (see :func:`~specshade.render.mesh_files.load_mesh_file`);
        the built-in scenes have exact normals and ignore them.
    subdivisions
        For ``sphere`` and ``spheres``: the icosahedron's subdivision level (5 and 4); for
        ``teapot``: steps per patch edge (12, see :func:`~specshade.render.teapot.teapot_mesh`).
    view_direction
        For automatic framing: from the scene's centre towards the eye, instead of the
        scene's own (ignored with ``camera``).

    Returns
    -------
    Scene
        The scene, with the replacements given (a :class:`Scene` passed as
        ``name_or_path`` is returned with them).

    Raises
    ------
    ValueError
        For an unknown name (the message lists the valid ones), a shared mesh asked for by
        name when the mesh folder is absent (the message names the folder), and every
        bad-file case of :func:`~specshade.render.mesh_files.load_mesh_file`.
    """
    if isinstance(name_or_path, Scene):
        scene = name_or_path
    else:
        scene = _build_scene(name_or_path, normals, crease_angle, weighting, subdivisions)
    if material is not None:
        if not isinstance(material, Material):
            raise ValueError(f"material must be a Material, got {type(material).__name__}")
        scene = scene.with_material(material)
    if lights is not None:
        scene = scene.with_lights(lights)
    if camera is not None:
        scene = scene.with_camera(camera)
    if view_direction is not None:
        scene = scene.with_view(view_direction)
    return scene


def _looks_like_path(text: str) -> bool:
    return os.sep in text or "/" in text or Path(text).suffix.lower() in MESH_EXTENSIONS


def _build_scene(name_or_path, normals, crease_angle, weighting, subdivisions) -> Scene:
    if isinstance(name_or_path, os.PathLike) or (
        isinstance(name_or_path, str) and _looks_like_path(name_or_path)
    ):
        path = Path(os.fspath(name_or_path))
        meshes = load_mesh_file(
            path, normals=normals, crease_angle=crease_angle, weighting=weighting
        )
        view: dict = _SHARED_VIEWS.get(path.stem.lower(), {})
        return Scene(tuple(meshes), name=path.stem, info={"path": str(path)}, **view)
    if not isinstance(name_or_path, str):
        raise ValueError(f"a scene is a name or a path, got {type(name_or_path).__name__}")
    key = name_or_path.strip().lower()
    if key == "sphere":
        return Scene((sphere_mesh(5 if subdivisions is None else subdivisions),), name="sphere")
    if key == "torus":
        return Scene((torus_mesh(),), view_direction=(0.0, 0.35, 1.0), name="torus")
    if key == "spheres":
        return spheres_scene(subdivisions=4 if subdivisions is None else subdivisions)
    if key == "teapot":
        mesh = teapot_mesh(DEFAULT_SUBDIVISIONS if subdivisions is None else subdivisions)
        return Scene((mesh,), view_direction=TEAPOT_VIEW, name="teapot")
    if key == "knot":
        return Scene((knot_mesh(),), view_direction=KNOT_VIEW, name="knot")
    shared = shared_mesh_names()
    if key in shared:
        return _build_scene(shared[key], normals, crease_angle, weighting, subdivisions)
    if key in SHARED_SCENES or key in MESH_ALIASES.values():
        raise ValueError(
            f"scene {name_or_path!r} needs the shared mesh folder {mesh_folder()}, which is "
            f"absent or lacks it (set {MESHES_ENVIRONMENT_VARIABLE} to another folder)"
        )
    raise ValueError(
        f"unknown scene {name_or_path!r}; valid names are: {', '.join(scene_names())} "
        f"(or the path of an OBJ, PLY, STL or GLB file)"
    )
