r"""The fragment stage: the Phong reflection model, evaluated by flat, Gouraud or Phong shading.

Two things share the name Phong and are kept apart here:

* the **reflection model** (:data:`REFLECTION_SOURCE`, one function ``reflect``): what light
  leaves a surface point with normal $N$ towards the viewer $V$, for lights $L_i$ of
  strength $E_i$:

  .. math::

     c = a\,k_d + \sum_i E_i \left[k_d \max(N\cdot L_i, 0) + k_s\,s\,D(t_i)\,g_i\right]
     \quad\text{where } N\cdot L_i > 0,

  with $a$ the ambient light, $k_d$ the diffuse colour, $k_s\,s$ the specular weight times
  the specular colour, $D \approx t^n$ the lobe of any registry method, $t = N\cdot H$
  (``cosine="half-vector"``, $H = (L + V)/\lVert L + V\rVert$: Blinn) or $t = R\cdot V$
  (``cosine="reflected"``: Phong,
  $R = 2(N\cdot L)N - L$), treated as :func:`specshade.specular` treats it (no highlight
  for a negative $t$, $t$ above 1 taken as 1, the lobe clamped to [0, 1]). Without energy
  normalization $g_i = 1$ (the classic model: no cosine on the highlight). With it,
  $g_i = (N\cdot L_i)\,\nu(n)$ and the highlight's integral stays constant as $n$ grows: the
  BRDF is $k_d/\pi + k_s \frac{n+8}{8\pi} (N\cdot H)^n$ for Blinn and
  $k_d/\pi + k_s \frac{n+2}{2\pi} (R\cdot V)^n$ for Phong, and with light strengths measured
  so that strength 1 gives a white Lambertian surface radiance 1 (a factor $\pi$), the image is
  the formula above with $\nu(n) = (n+8)/8$ or $(n+2)/2$.

* the **shading** (interpolation) modes: ``"flat"`` evaluates the model once per triangle
  (its centroid and its plane's normal), ``"gouraud"`` once per vertex and interpolates the
  colour, ``"phong"`` (the default) interpolates position and normal, renormalizes the normal
  and evaluates the model at every pixel.

The lobe is called inline, per light and per pixel (or vertex, or triangle), in the compiled
loop: :func:`specshade.compiled.scalar_lobe` gives the method's formula as a numba function,
and the loops below are written out for the formula's number of constants and compiled once
per formula, as :mod:`specshade.compiled` does for its own kernel: each constant is an array
indexed by material, ``lobe(t, a0[m], a1[m], ...)``, which numba cannot do over the items of
a ``*args`` tuple of mixed types.

References
----------
B. T. Phong, "Illumination for computer generated pictures", CACM 18(6), 1975.
H. Gouraud, "Continuous shading of curved surfaces", IEEE Trans. Computers C-20(6), 1971.
F. Giesen, "The Blinn-Phong normalization zoo", 2009 (the factors $(n+8)/(8\pi)$, $(n+2)/(2\pi)$).
"""

from __future__ import annotations

import math
import threading
from typing import NamedTuple

import numpy as np
from numba import njit

from .. import compiled
from .._kernel_files import kernel_module
from .raster import HALF_PIXEL, STATE_BACK, SUBPIXEL, original_weights

SHADINGS = ("flat", "gouraud", "phong")
# Which cosine the lobe takes: N.H with the half vector (Blinn), or R.V with the reflected
# light direction (Phong). Not the shading: "phong" shading interpolates normals.
COSINES = ("half-vector", "reflected")
LIGHT_DIRECTIONAL = 0
LIGHT_POINT = 1


def energy_normalization(n: float, cosine: str) -> float:
    r"""$\nu(n)$: $(n+8)/8$ for Blinn, $(n+2)/2$ for Phong ($\pi$ times the BRDF factor).

    Parameters
    ----------
    n : float
        The specular exponent.
    cosine : {"half-vector", "reflected"}
        Which lobe: Blinn's $N \cdot H$ (``"half-vector"``) or Phong's $R \cdot V$; any
        other value is taken as ``"reflected"`` (not checked here).

    Returns
    -------
    float
        The factor that keeps the lobe's reflected energy independent of ``n``.

    Examples
    --------
    >>> energy_normalization(8.0, "half-vector"), energy_normalization(2.0, "reflected")
    (2.0, 2.0)
    """
    return (n + 8.0) / 8.0 if cosine == "half-vector" else (n + 2.0) / 2.0


class ShadingModel(NamedTuple):
    """The Phong reflection model's per-frame values; the kernels take it whole."""

    diffuse: np.ndarray  # (materials, 3), linear RGB
    specular: np.ndarray  # (materials, 3), k_s times the specular colour
    normalization: np.ndarray  # (materials,), the energy normalization of each exponent
    ambient: np.ndarray  # (3,)
    light_kind: np.ndarray  # (lights,), LIGHT_DIRECTIONAL or LIGHT_POINT
    light_vector: np.ndarray  # (lights, 3), world coordinates
    light_strength: np.ndarray  # (lights, 3), colour times intensity
    reflected_cosine: bool  # t = R.V rather than N.H
    normalize: bool


class MeshArrays(NamedTuple):
    """The scene's meshes as the pixel kernels read them (world coordinates)."""

    triangles: np.ndarray  # (F, 3) vertex indices
    positions: np.ndarray  # (V, 3)
    normals: np.ndarray  # (V, 3), unit
    plane_normals: np.ndarray  # (F, 3), unit
    material_of_face: np.ndarray  # (F,)


class ShadingPoints(NamedTuple):
    """Points the model is evaluated at once each: vertices (Gouraud) or centroids (flat)."""

    positions: np.ndarray  # (P, 3), world coordinates
    normals: np.ndarray  # (P, 3), unit
    material: np.ndarray  # (P,)


REFLECTION_SOURCE = '''
def reflect(px, py, pz, nx, ny, nz, vx, vy, vz, m, model, {names}):
    """The Phong reflection model at one point; all vectors in world coordinates, N and V unit.

    ``model`` is a ShadingModel; ``m`` the material."""
    diffuse, specular, ambient = model.diffuse, model.specular, model.ambient
    light_kind, light_vector, strength = model.light_kind, model.light_vector, model.light_strength
    red = ambient[0] * diffuse[m, 0]
    green = ambient[1] * diffuse[m, 1]
    blue = ambient[2] * diffuse[m, 2]
    for i in range(light_kind.shape[0]):
        if light_kind[i] == 0:  # directional: the vector points towards the light
            lx = light_vector[i, 0]
            ly = light_vector[i, 1]
            lz = light_vector[i, 2]
            falloff = 1.0
        else:  # point: inverse-square falloff from its position
            lx = light_vector[i, 0] - px
            ly = light_vector[i, 1] - py
            lz = light_vector[i, 2] - pz
            squared = lx * lx + ly * ly + lz * lz
            if not squared > 0.0:
                continue
            inverse = 1.0 / math.sqrt(squared)
            lx *= inverse
            ly *= inverse
            lz *= inverse
            falloff = 1.0 / squared
        n_dot_l = nx * lx + ny * ly + nz * lz
        if not n_dot_l > 0.0:  # the light is behind the surface: neither term
            continue
        if model.reflected_cosine:
            # t = R . V with R the mirror direction of L about N.
            t = 2.0 * n_dot_l * (nx * vx + ny * vy + nz * vz) - (lx * vx + ly * vy + lz * vz)
        else:
            hx = lx + vx
            hy = ly + vy
            hz = lz + vz
            length = math.sqrt(hx * hx + hy * hy + hz * hz)
            # L = -V leaves H undefined; it also puts the light behind a surface facing V.
            t = (nx * hx + ny * hy + nz * hz) / length if length > 0.0 else -1.0
        # As specshade.specular: a negative t (or NaN) gives no highlight, above 1 counts as
        # 1, and the lobe is clamped to [0, 1] against rounding.
        if t >= 0.0:
            highlight = min(max(lobe(min(t, 1.0), {indexed}), 0.0), 1.0)
        else:
            highlight = 0.0
        if model.normalize:
            highlight *= model.normalization[m] * n_dot_l
        red += falloff * strength[i, 0] * (diffuse[m, 0] * n_dot_l + specular[m, 0] * highlight)
        green += falloff * strength[i, 1] * (diffuse[m, 1] * n_dot_l + specular[m, 1] * highlight)
        blue += falloff * strength[i, 2] * (diffuse[m, 2] * n_dot_l + specular[m, 2] * highlight)
    return red, green, blue
'''

PIXELS_SOURCE = '''
def shade_pixels(first_row, end_row, step, triangle_id, screen, mesh, eye, background, model, out,
                 {names}):
    """Phong shading of rows ``range(first_row, end_row, step)``: the model at every pixel.

    ``screen`` holds the ScreenTriangles, ``mesh`` the MeshArrays."""
    width = triangle_id.shape[1]
    for y in range(first_row, end_row, step):
        for x in range(width):
            t = triangle_id[y, x]
            if t < 0:
                out[y, x, 0] = background[0]
                out[y, x, 1] = background[1]
                out[y, x, 2] = background[2]
                continue
            sx, sy, sz, nx, ny, nz, face = surface_at(t, x, y, screen, mesh)
            vx, vy, vz = towards(eye, sx, sy, sz, nx, ny, nz)
            red, green, blue = reflect(
                sx, sy, sz, nx, ny, nz, vx, vy, vz, mesh.material_of_face[face], model, {names})
            out[y, x, 0] = red
            out[y, x, 1] = green
            out[y, x, 2] = blue


def shade_points(first, end, step, points, eye, model, out, {names}):
    """The model at ShadingPoints ``points`` ``range(first, end, step)``."""
    point_normals = points.normals
    for i in range(first, end, step):
        sx = points.positions[i, 0]
        sy = points.positions[i, 1]
        sz = points.positions[i, 2]
        nx = point_normals[i, 0]
        ny = point_normals[i, 1]
        nz = point_normals[i, 2]
        vx, vy, vz = towards(eye, sx, sy, sz, nx, ny, nz)
        red, green, blue = reflect(
            sx, sy, sz, nx, ny, nz, vx, vy, vz, points.material[i], model, {names})
        out[i, 0] = red
        out[i, 1] = green
        out[i, 2] = blue
'''


@njit(nogil=True, inline="always", error_model="numpy")
def surface_at(t, x, y, screen, mesh):
    """Phong shading's interpolation at pixel ``(x, y)`` of screen triangle ``t``.

    ``screen`` holds the :class:`~specshade.render.raster.ScreenTriangles`, ``mesh`` the
    :class:`MeshArrays`.

    Returns the surface point and the renormalized interpolated normal (world coordinates,
    turned towards the viewer on a back face) and the mesh triangle's index.
    """
    px = float(x * SUBPIXEL + HALF_PIXEL)
    py = float(y * SUBPIXEL + HALF_PIXEL)
    b0, b1, b2 = original_weights(t, px, py, screen)
    face = screen.source_face[t]
    i0 = mesh.triangles[face, 0]
    i1 = mesh.triangles[face, 1]
    i2 = mesh.triangles[face, 2]
    positions, normals = mesh.positions, mesh.normals
    sx = b0 * positions[i0, 0] + b1 * positions[i1, 0] + b2 * positions[i2, 0]
    sy = b0 * positions[i0, 1] + b1 * positions[i1, 1] + b2 * positions[i2, 1]
    sz = b0 * positions[i0, 2] + b1 * positions[i1, 2] + b2 * positions[i2, 2]
    nx = b0 * normals[i0, 0] + b1 * normals[i1, 0] + b2 * normals[i2, 0]
    ny = b0 * normals[i0, 1] + b1 * normals[i1, 1] + b2 * normals[i2, 1]
    nz = b0 * normals[i0, 2] + b1 * normals[i1, 2] + b2 * normals[i2, 2]
    squared = nx * nx + ny * ny + nz * nz
    if squared > 1e-60:
        inverse = 1.0 / math.sqrt(squared)
        nx *= inverse
        ny *= inverse
        nz *= inverse
    else:  # opposite vertex normals cancel: use the triangle's plane
        nx = mesh.plane_normals[face, 0]
        ny = mesh.plane_normals[face, 1]
        nz = mesh.plane_normals[face, 2]
    if screen.state[t] == STATE_BACK:  # the back of a two-sided surface
        nx = -nx
        ny = -ny
        nz = -nz
    return sx, sy, sz, nx, ny, nz, face


@njit(nogil=True, inline="always", error_model="numpy")
def towards(eye, sx, sy, sz, nx, ny, nz):
    """Unit vector from the surface point towards the eye (the normal if they coincide)."""
    vx = eye[0] - sx
    vy = eye[1] - sy
    vz = eye[2] - sz
    squared = vx * vx + vy * vy + vz * vz
    if squared > 0.0:
        inverse = 1.0 / math.sqrt(squared)
        return vx * inverse, vy * inverse, vz * inverse
    return nx, ny, nz


_KERNELS: dict = {}
_LOCK = threading.RLock()

# The kernels kept on disk (specshade._kernel_files), whose machine code numba keeps beside
# them: the lobe imported by name, the reflection model and the two loops of this module.
_KERNEL_MODULE = """import math

import numba

from specshade.render.shading import surface_at, towards

{lobe}
{reflection}
reflect = numba.njit(nogil=True, error_model="numpy")(reflect)
{pixels}
shade_pixels = numba.njit(nogil=True, error_model="numpy", cache=True)(shade_pixels)
shade_points = numba.njit(nogil=True, error_model="numpy", cache=True)(shade_points)
"""


def _lobe_source(lobe_function) -> str | None:
    """Module text that defines ``lobe`` as ``lobe_function`` (a formula or a
    :func:`composite_lobe`), or ``None`` where a formula cannot be imported by name."""
    if lobe_function in _COMPOSITE_SOURCES:
        source, functions = _COMPOSITE_SOURCES[lobe_function]
        lines = []
        for k, function in enumerate(functions):
            line = compiled.numba_import(function, f"f{k}")
            if line is None:
                return None
            lines.append(line)
        return "".join(lines) + source + 'lobe = numba.njit(error_model="numpy")(lobe)\n'
    return compiled.numba_import(lobe_function, "lobe")


def kernels_for(lobe_function, arity: int, literals: tuple = ()):
    """``(shade_pixels, shade_points)`` compiled around ``lobe_function`` of ``arity`` constants.

    Each constant reaches the kernels as an array with one entry (or row) per material, and
    the lobe is called as ``lobe(t, a0[m], a1[m], ...)`` for material ``m``; ``literals``
    holds ``(position, value)`` pairs of integer constants shared by every material (numbers
    of squarings), written into the kernel instead, so that the squaring chain folds away.
    The kernels run without the GIL on a range of rows (or points): :func:`run_in_parallel`
    spreads them over the cores (see :mod:`specshade.render.parallel`).
    """
    import numba

    with _LOCK:
        key = (lobe_function, arity, literals)
        kernels = _KERNELS.get(key)
        if kernels is None:
            fixed = dict(literals)
            names = ", ".join(f"a{i}" for i in range(arity))
            indexed = ", ".join(str(fixed[i]) if i in fixed else f"a{i}[m]" for i in range(arity))
            namespace = {
                "math": math,
                "lobe": lobe_function,
                "surface_at": surface_at,
                "towards": towards,
            }
            # A trailing comma keeps the generated code valid when the formula has no constant.
            names_argument = names + "," if arity else ""
            reflection = REFLECTION_SOURCE.format(names=names_argument, indexed=indexed)
            pixels = PIXELS_SOURCE.format(names=names_argument)
            lobe = _lobe_source(lobe_function)
            module = None
            if lobe is not None:
                text = _KERNEL_MODULE.format(lobe=lobe, reflection=reflection, pixels=pixels)
                module = kernel_module("shading_kernel", text)
            if module is not None:
                kernels = (module.shade_pixels, module.shade_points)
                _KERNELS[key] = kernels
                return kernels
            # A lobe that cannot be imported by name, or no disk cache: compiled in memory.
            exec(reflection, namespace)
            # The numpy error model drops the zero-division checks: every division here is
            # guarded, and the checks cost a third of the pixel loop's time.
            namespace["reflect"] = numba.njit(nogil=True, error_model="numpy")(
                namespace["reflect"]
            )
            exec(pixels, namespace)
            kernels = (
                numba.njit(nogil=True, error_model="numpy")(namespace["shade_pixels"]),
                numba.njit(nogil=True, error_model="numpy")(namespace["shade_points"]),
            )
            _KERNELS[key] = kernels
        return kernels


def _signature(args) -> tuple:
    """What two materials' constants must share to be stacked: types and array shapes."""
    return tuple(
        ("array", value.shape) if isinstance(value, np.ndarray) else type(value).__name__
        for value in args
    )


_COMPOSITES: dict = {}
_COMPOSITE_SOURCES: dict = {}  # each composite lobe: its module text and its formulas


def composite_lobe(functions: tuple, arities: tuple):
    """A numba lobe ``lobe(t, which, *constants)`` that calls ``functions[which]`` with its
    own ``arities[which]`` constants (those of the other formulas follow, unused): several
    formulas in one pixel loop, one per material. Compiled once per tuple of formulas."""
    import numba

    with _LOCK:
        key = (functions, arities)
        composite = _COMPOSITES.get(key)
        if composite is None:
            namespace = {f"f{k}": function for k, function in enumerate(functions)}
            names, lines, first = [], [], 0
            for k, arity in enumerate(arities):
                own = [f"c{first + i}" for i in range(arity)]
                names += own
                first += arity
                call = f"f{k}(t{''.join(', ' + name for name in own)})"
                lines.append(f"    if which == {k}:\n        return {call}")
            lines[-1] = lines[-1].split("\n")[1].replace("        ", "    ", 1)
            source = f"def lobe(t, which{''.join(', ' + name for name in names)}):\n"
            source += "\n".join(lines) + "\n"
            exec(source, namespace)
            composite = numba.njit(error_model="numpy")(namespace["lobe"])
            _COMPOSITES[key] = composite
            _COMPOSITE_SOURCES[composite] = (source, functions)
        return composite


def _stack(values) -> tuple:
    """One constant of every material as an array, and whether it is a shared integer."""
    if isinstance(values[0], np.ndarray):
        return np.ascontiguousarray(np.stack(values)), False
    if all(isinstance(value, (bool, int, np.integer)) for value in values):
        shared = not isinstance(values[0], bool) and len(set(values)) == 1
        return np.asarray(values, dtype=np.int64), shared
    return np.asarray(values, dtype=np.float64), False


def stack_lobe_constants(prepared_per_material) -> tuple:
    """One array per lobe constant, indexed by material: scalars become ``(M,)`` arrays,
    tuples and tables ``(M, k)`` arrays (so that ``a[m]`` is the constant of material ``m``).

    Where the materials' lobes differ (other formulas, or constants of other shapes), the
    function is a :func:`composite_lobe` and the first array says which formula each
    material takes; each formula's constants are stacked as above, materials of another
    formula holding copies of the first of its own.

    Returns ``(function, arrays, literals)``; ``literals`` are the ``(position, value)`` of
    integer constants that every material shares (see :func:`kernels_for`).
    """
    scalars = [compiled.scalar_lobe(p) for p in prepared_per_material]
    groups: dict = {}  # (function, signature) -> the materials that use it
    for index, (function, args) in enumerate(scalars):
        groups.setdefault((function, _signature(args)), []).append(index)
    columns = []  # per constant, the value of each material
    for members in groups.values():
        template = scalars[members[0]][1]
        for position in range(len(template)):
            columns.append(
                [
                    args[position] if index in members else template[position]
                    for index, (_, args) in enumerate(scalars)
                ]
            )
    if len(groups) == 1:
        function = scalars[0][0]
    else:
        which = [0] * len(scalars)
        for k, members in enumerate(groups.values()):
            for index in members:
                which[index] = k
        columns.insert(0, which)
        function = composite_lobe(
            tuple(key[0] for key in groups), tuple(len(key[1]) for key in groups)
        )
    stacked, literals = [], []
    for position, values in enumerate(columns):
        array, shared = _stack(values)
        stacked.append(array)
        if shared:
            literals.append((position, int(values[0])))
    return function, tuple(stacked), tuple(literals)


@njit(cache=True, nogil=True, error_model="numpy")
def interpolate_colors(
    first_row,
    end_row,
    step,
    triangle_id,
    screen,
    triangles,
    vertex_colors,
    face_colors,
    per_vertex,
    background,
    out,
):
    """Flat and Gouraud shading's pixel loop: the colour of the face, or of the vertices
    interpolated perspective-correctly; back faces read the second half of the colour arrays."""
    width = triangle_id.shape[1]
    vertex_count = vertex_colors.shape[0] // 2
    face_count = face_colors.shape[0] // 2
    for y in range(first_row, end_row, step):
        py = float(y * SUBPIXEL + HALF_PIXEL)
        for x in range(width):
            t = triangle_id[y, x]
            if t < 0:
                for c in range(3):
                    out[y, x, c] = background[c]
                continue
            face = screen.source_face[t]
            back = screen.state[t] == STATE_BACK
            if per_vertex:
                px = float(x * SUBPIXEL + HALF_PIXEL)
                b0, b1, b2 = original_weights(t, px, py, screen)
                offset = vertex_count if back else 0
                i0 = triangles[face, 0] + offset
                i1 = triangles[face, 1] + offset
                i2 = triangles[face, 2] + offset
                for c in range(3):
                    out[y, x, c] = (
                        b0 * vertex_colors[i0, c]
                        + b1 * vertex_colors[i1, c]
                        + b2 * vertex_colors[i2, c]
                    )
            else:
                row = face + (face_count if back else 0)
                for c in range(3):
                    out[y, x, c] = face_colors[row, c]
