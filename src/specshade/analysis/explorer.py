r"""The lobe explorer: one self-contained WebGL 2 page, ``explorer.html``, in the report.

:func:`write_explorer` writes the page. Opened from disk (``file://``, no network), it draws
the built-in ``teapot``, the ``spheres`` row, or a ``plot`` of the lobe against $t$, with any
method of :func:`specshade.method_names` that has a run-time ``n``
(:func:`runtime_method_names`), any $n$ in the method's range, and, where the method
has one, its squarings, degree, terms or ``k``; it shows the approximation, the exact lobe, or
a heat map of their difference (in 8-bit sRGB steps, scale chosen on the page).

Everything the page computes with comes from the library when the page is written:

* **The lobe** is specshade's GLSL ES 3.00 export with a run-time ``n``
  (:func:`explorer_lobe`, the one place that asks for it); the page never writes a lobe of
  its own. Every table the lobe reads (``lut``'s, the per-``n`` constants of ``pow2-poly``,
  ``pow2-rational`` and ``spherical-gaussian``) is embedded as base64 float32 and bound as an
  ``R32F`` texture read with ``texelFetch``.
* **The frame** is the software renderer's (:func:`specshade.render.render`) at the report's
  comparison sizes: the same framed camera, default lights, materials, ambient and
  background, the reflection model of :mod:`specshade.render.gl_renderer` line for line (Phong
  shading, Blinn lobe, no energy normalization), and the sRGB encoding of
  :mod:`specshade.render.image`; the meshes are the scenes' own arrays. The deterministic
  frame at the page's default view therefore matches the software renderer's image
  (``tests/test_browser.py`` measures it).
* **The readouts** (fitted constants, measured error, operation counts) are
  :func:`specshade.analysis.metrics.measure` records for every method and option value at
  the exponents of :data:`EXPLORER_N`; the page shows the record at the grid exponent
  nearest (in $\log n$) to the chosen one and says which. The shader with a run-time ``n``
  takes its constants from the fits of :mod:`specshade.glsl.fits` (their errors are in the
  shader's comments), so the page also measures the shader itself: the plot evaluates it on
  the GPU at 2048 values of $t$, reads the float32 results back bit for bit, and shows the
  largest relative error on the epicenter $0.6 \le t^n \le 1$ against $t^n$ in float64.

The URL sets the state: ``explorer.html?method=pow2-schlick&n=64&scene=teapot`` (also
``view=approximation|exact|error``, ``scale`` in 8-bit steps, and the method's option by
name, e.g. ``squarings=2``); the page keeps the URL in step with its controls.
"""

from __future__ import annotations

import base64
import html
import json
from importlib import resources
from pathlib import Path

import numpy as np

from .._files import write_text
from .._ops import COUNT_KEYS
from .._version import __version__
from ..defaults import EPICENTER
from ..glsl import export_lobe
from ..glsl.export import UNIFORM_SQUARINGS
from ..lobes import get_method, method_names
from ..render import gl_renderer as renderer
from ..render.frame import resolve_frame, scene_geometry
from ..render.gl_renderer import MAX_LIGHTS, depth_range, world_to_clip
from .metrics import measure
from .report_extras import COMPARISON_SIZE, SCENE_SIZES
from .report_parts import Section

__all__ = [
    "EXPLORER_N",
    "EXPLORER_SCENES",
    "VARIANT_OPTIONS",
    "explorer_data",
    "explorer_html",
    "explorer_lobe",
    "explorer_section",
    "write_explorer",
]

EXPLORER_SCENES = ("teapot", "spheres", "plot")
# The exponents whose measurements the page carries (the readouts show the nearest one).
EXPLORER_N = (1, 2, 3, 4, 6, 8, 12, 16, 24, 32, 48, 64, 96, 128, 192, 256, 384, 512, 768, 1024)
# The option of each method that the page offers as a menu, and its values.
VARIANT_OPTIONS = {
    "pow2-schlick": ("squarings", (0, 1, 2, 3, 4, 5)),
    "pow2-linear": ("squarings", (0, 1, 2, 3, 4, 5)),
    "chebyshev": ("degree", (2, 3, 4, 5, 6, 7, 8, 9, 10)),
    "taylor": ("terms", (2, 3, 4, 5, 6)),
    "lyon": ("squarings", (0, 1, 2, 3, 4, 5)),
    # The degree whose relative fits are shipped for every n (one squaring): the bound of
    # 1/255 on all of [0, 1] is out of the plain quartic's reach.
    "pow2-poly": ("degree", (3,)),
}
PLOT_SAMPLES = 2048
STATIC = "explorer_static"


def explorer_lobe(method: str, name: str = "spec_lobe", **options) -> dict:
    """The method's GLSL ES 3.00 lobe with a run-time ``n``: ``{"code", "function",
    "textures"}``, each texture as ``{"width", "height", "base64"}`` (float32, row-major).

    The one call into the shader export that the page uses.
    """
    lobe = export_lobe(method, uniform=True, name=name, version="300 es", **options)
    textures = {
        sampler: {
            "width": int(array.shape[1]),
            "height": int(array.shape[0]),
            "base64": _base64(np.ascontiguousarray(array, dtype="<f4")),
        }
        for sampler, array in lobe.textures.items()
    }
    return {"code": lobe.code, "function": lobe.function, "textures": textures}


def _base64(array: np.ndarray) -> str:
    return base64.b64encode(array.tobytes()).decode("ascii")


def _default_variant(method: str) -> int | None:
    if method not in VARIANT_OPTIONS:
        return None
    option, _ = VARIANT_OPTIONS[method]
    default = get_method(method).options[option]
    if default is None:  # the pow2 methods pick j per n: a run-time n takes the fixed one
        return UNIFORM_SQUARINGS
    return int(default)


def _records(method: str, options: dict) -> list[dict]:
    low, high = get_method(method).n_range
    keys = ("n", "params", "max_rel_error", "max_abs_error", "monotonic", *COUNT_KEYS)
    records = []
    for n in EXPLORER_N:
        if low <= n <= high:
            record = measure(method, n, **options)
            records.append({key: record[key] for key in keys})
    return records


def method_data(method: str) -> dict:
    """What the page knows of one method: description, option menu, and for each option
    value the shader and the measurements at :data:`EXPLORER_N`."""
    record = get_method(method)
    option, values = VARIANT_OPTIONS.get(method, (None, (None,)))
    variants = {}
    for value in values:
        options: dict = {} if option is None else {option: value}
        variants["" if value is None else str(value)] = {
            "lobe": explorer_lobe(method, **options),
            "records": _records(method, options),
        }
    return {
        "name": method,
        "formula": record.formula,
        "reference": record.reference,
        "monotonic": record.monotonic,
        "n_range": list(record.n_range),
        "option": option,
        "option_values": [] if option is None else list(values),
        "default_option": _default_variant(method),
        "variants": variants,
    }


def _geometry(scene) -> dict:
    geometry = scene_geometry(scene)
    index_type = "<u2" if len(geometry.positions) < 65536 else "<u4"
    faces = geometry.material_of_face
    draws = []
    for index in range(len(geometry.materials)):
        members = np.flatnonzero(faces == index)
        if members.size:  # the faces of one mesh are contiguous
            draws.append(
                {"material": index, "first_face": int(members[0]), "face_count": int(members.size)}
            )
    return {
        "positions": _base64(np.asarray(geometry.positions, dtype="<f4")),
        "normals": _base64(np.asarray(geometry.normals, dtype="<f4")),
        "plane_normals": _base64(np.asarray(geometry.plane_normals, dtype="<f4")),
        "triangles": _base64(np.asarray(geometry.triangles, dtype=index_type)),
        "index_bytes": 2 if index_type == "<u2" else 4,
        "vertex_count": int(len(geometry.positions)),
        "face_count": int(len(geometry.triangles)),
        "draws": draws,
        "materials": [
            {
                "name": material.name,
                "diffuse": list(material.diffuse),
                "specular": [float(v) for v in np.multiply(material.specular, material.k_s)],
                "exponent": material.exponent,
            }
            for material in geometry.materials
        ],
    }


def frame_data(scene_name: str) -> dict:
    """One scene as the page draws it: geometry, camera matrix, lights, labels, sizes.

    The camera, lights and materials are those :func:`specshade.render.render` uses for the
    scene at the report's comparison size (the renderer's defaults: Phong shading, Blinn
    lobe, no energy normalization).
    """
    size = SCENE_SIZES.get(scene_name, COMPARISON_SIZE)
    frame = resolve_frame(scene_name, size, "phong", "half-vector")
    scene, camera, lights = frame.scene, frame.camera, frame.lights
    if len(lights) > MAX_LIGHTS:
        raise ValueError(f"the explorer draws at most {MAX_LIGHTS} lights")
    near, far = depth_range(camera, scene.bounds)
    matrix = world_to_clip(camera, frame.width / frame.height, near, far)
    anchors = (
        camera.project([label.anchor for label in scene.labels], size)
        if (scene.labels)
        else np.zeros((0, 2))
    )
    return {
        "name": scene.name,
        "width": frame.width,
        "height": frame.height,
        "world_to_clip": [float(v) for v in matrix.T.reshape(-1)],  # column-major
        "eye": list(camera.eye),
        "target": list(camera.target),
        "up": list(camera.up),
        "field_of_view": camera.field_of_view,
        "near_far": [near, far],
        "ambient": list(scene.ambient),
        "background": list(scene.background),
        "lights": [
            {
                "kind": 0 if light.kind == "directional" else 1,
                "vector": list(light.vector),
                "strength": [float(v) for v in np.multiply(light.color, light.intensity)],
            }
            for light in lights
        ],
        "labels": [
            {"text": label.text, "x": float(x), "y": float(y)}
            for label, (x, y) in zip(scene.labels, anchors, strict=True)
        ],
        "geometry": _geometry(scene),
    }


# ------------------------------------------------------------------------------- shaders

GLSL_ES_VERSION = (
    "#version 300 es\nprecision highp float;\nprecision highp int;\nprecision highp sampler2D;"
)

# The sRGB transfer function of specshade.render.image, and the heat map's colours.
DISPLAY_GLSL = """
float srgb_encode(float value)
{
    if (!(value > 0.0)) {
        return 0.0;
    }
    if (value >= 1.0) {
        return 1.0;
    }
    if (value <= 0.0031308) {
        return 12.92 * value;
    }
    return 1.055 * pow(value, 1.0 / 2.4) - 0.055;
}

vec3 srgb_encode(vec3 value)
{
    return vec3(srgb_encode(value.r), srgb_encode(value.g), srgb_encode(value.b));
}

// Black, red, yellow, white as s goes from 0 to 1 (and past 1).
vec3 heat(float s)
{
    s = clamp(s, 0.0, 1.0);
    return clamp(vec3(3.0 * s, 3.0 * s - 1.0, 3.0 * s - 2.0), 0.0, 1.0);
}
"""

# Each lobe at the page's n; reflection_model calls it through the global switch.
LOBE_SWITCH_GLSL = """
uniform float lobe_n;
uniform int view_mode;      // 0 the approximation, 1 the exact lobe, 2 their difference
uniform float error_scale;  // the heat map's full scale, sRGB units
bool use_exact_lobe;
float explorer_lobe(float t)
{
    return use_exact_lobe ? spec_exact(t, lobe_n) : spec_lobe(t, lobe_n);
}
"""

EXPLORER_MAIN = """
void explorer_shade(vec3 p, vec3 N, vec3 V)
{
    use_exact_lobe = view_mode == 1;
    vec3 shown = srgb_encode(reflection_model(p, N, V));
    if (view_mode == 2) {
        use_exact_lobe = false;
        vec3 approximation = srgb_encode(reflection_model(p, N, V));
        use_exact_lobe = true;
        vec3 exact = srgb_encode(reflection_model(p, N, V));
        vec3 difference = abs(approximation - exact);
        shown = heat(max(difference.r, max(difference.g, difference.b)) / error_scale);
    }
    color = vec4(shown, 1.0);
}
"""

PLOT_VERTEX = """#version 300 es
in vec2 corner;
void main()
{
    gl_Position = vec4(corner, 0.0, 1.0);
}
"""

# One sample of the lobe per pixel of a row, its float32 bits in the four bytes of RGBA8.
PLOT_FRAGMENT_MAIN = """
uniform float lobe_n;
uniform float t_low;
uniform float t_high;
uniform int samples;
out vec4 color;
void main()
{
    int i = int(gl_FragCoord.x);
    float t = samples > 1 ? t_low + (t_high - t_low) * float(i) / float(samples - 1) : t_high;
    uint bits = floatBitsToUint(spec_lobe(t, lobe_n));
    color = vec4(uvec4(bits & 255u, (bits >> 8) & 255u, (bits >> 16) & 255u, bits >> 24)) / 255.0;
}
"""


def shader_parts() -> dict:
    """The page's shaders around the lobes; the page joins the strings: a frame's fragment
    shader is ``prefix + exact lobe + method's lobe + suffix``, the plot's
    ``prefix + method's lobe + suffix``."""
    reflection = renderer.REFLECTION_GLSL.replace("{blinn_call}", "explorer_lobe(t)").replace(
        "{phong_call}", "explorer_lobe(t)"
    )
    common = dict(version=GLSL_ES_VERSION, max_lights=renderer.MAX_LIGHTS)
    vertex = renderer.VERTEX_SHADER.format(
        **common, color_outputs="", lobe="", reflection="", vertex_shading=""
    )
    marker = "// ---- the lobes ----"
    shading = renderer.PHONG_FRAGMENT.replace(
        "color = vec4(reflection_model(surface_position, N, V), 1.0);",
        "explorer_shade(surface_position, N, V);",
    )
    if "explorer_shade" not in shading:
        raise RuntimeError("the GL renderer's Phong fragment changed: update the explorer")
    fragment = renderer.FRAGMENT_SHADER.format(
        **common,
        color_inputs="",
        lobe=marker,
        reflection=LOBE_SWITCH_GLSL + DISPLAY_GLSL + reflection + EXPLORER_MAIN,
        fragment_shading=shading,
    )
    prefix, suffix = fragment.split(marker)
    return {
        "frame": {"vertex": vertex, "fragment_prefix": prefix, "fragment_suffix": suffix},
        "plot": {
            "vertex": PLOT_VERTEX,
            "fragment_prefix": GLSL_ES_VERSION + "\n",
            "fragment_suffix": PLOT_FRAGMENT_MAIN,
        },
    }


# ------------------------------------------------------------------------------- the page


def runtime_method_names() -> list[str]:
    """The registered methods with a run-time-``n`` form, which the page needs (all of
    them)."""
    return [name for name in method_names() if get_method(name).runtime is not None]


def explorer_data(methods=None, scenes=("teapot", "spheres")) -> dict:
    """Everything the page embeds: methods, the exact lobe, scenes, shaders."""
    names = list(runtime_method_names() if methods is None else methods)
    return {
        "version": __version__,
        "methods": {name: method_data(name) for name in names},
        "method_names": names,
        "exact": explorer_lobe("exact", name="spec_exact"),
        "scenes": {name: frame_data(name) for name in scenes},
        "scene_names": list(scenes) + ["plot"],
        "n_grid": list(EXPLORER_N),
        "plot_samples": PLOT_SAMPLES,
        "epicenter": EPICENTER,
        "shaders": shader_parts(),
        "defaults": {
            "method": "pow2-schlick",
            "n": 64,
            "scene": "teapot",
            "view": "approximation",
            "scale": 4,
        },
    }


def _static(name: str) -> str:
    return resources.files("specshade.analysis").joinpath(STATIC, name).read_text("utf-8")


def explorer_html(data: dict | None = None) -> str:
    """The page: the template with the script and the data inlined (one file, no network)."""
    data = explorer_data() if data is None else data
    # "</" would end the script element early.
    payload = json.dumps(data, separators=(",", ":")).replace("</", "<\\/")
    page = _static("explorer.html")
    for key, value in (
        ("{{style}}", _static("explorer.css")),
        ("{{data}}", payload),
        ("{{script}}", _static("explorer.js")),
        ("{{version}}", html.escape(str(data["version"]))),
    ):
        if key not in page:
            raise RuntimeError(f"the explorer template lacks {key}")
        page = page.replace(key, value)
    return page


def write_explorer(out_dir, data: dict | None = None):
    """Write ``explorer.html`` into ``out_dir`` (atomically) and return its path."""
    return write_text(Path(out_dir) / "explorer.html", explorer_html(data))


def explorer_section(context):
    """The report's section: writes ``explorer.html`` beside ``index.html`` and links it."""
    path = write_explorer(context.out_dir)
    context.advance("explorer")
    link = html.escape(path.name)
    body = (
        f'<p><a href="{link}">Open the lobe explorer</a>: every method on the teapot, the '
        "spheres row or a plot against <code>t</code>, for any <code>n</code>, drawn live by "
        "WebGL 2 with the GLSL that specshade exports for a run-time <code>n</code>; the "
        "approximation, the exact lobe or their difference as a heat map, with the fitted "
        "constants, errors and operation counts measured here, and the shader's own error "
        "measured on the GPU. It works opened from disk; the URL holds the view, e.g. "
        f"<code>{link}?method=pow2-schlick&amp;n=64&amp;scene=teapot</code>.</p>"
    )
    return Section("explorer", "The lobe explorer", body)
