"""``specshade render`` and ``compare``: pictures of a scene with any method."""

from __future__ import annotations

import math

import click
import numpy as np
from rich.table import Table
from rich.text import Text

from ..lobes import prepare
from ..render import Light, compare, load_scene, render, validate_size
from ..render.pipeline import BACKENDS
from ..render.shading import COSINES, SHADINGS
from .common import (
    ArgumentError,
    _echo_json,
    _json_option,
    _number,
    _option_option,
    _stdout,
    check_method_arguments,
    check_writable_directory,
    check_writable_file,
    choice_option,
    option_group,
    parse_exponent,
    parse_method_arguments,
    parse_method_list,
    parse_size,
    path_option,
)


def parse_direction(text: str, option: str) -> tuple[float, float, float]:
    """A direction ``X,Y,Z``: three finite numbers, not all zero.

    >>> parse_direction("0.2, 0.3, 1", "--view")
    (0.2, 0.3, 1.0)
    """
    parts = text.split(",")
    try:
        values = tuple(float(part) for part in parts)
    except ValueError:
        values = ()
    if len(values) != 3 or not all(math.isfinite(value) for value in values):
        raise ArgumentError(f"{option} {text!r} is not three numbers X,Y,Z, e.g. 0.2,0.3,1")
    if not any(values):
        raise ArgumentError(f"{option} {text!r} is the zero vector: it has no direction")
    return values


def parse_crease_angle(text: str) -> float:
    """Degrees in [0, 180].

    >>> parse_crease_angle("45")
    45.0
    """
    try:
        value = float(text)
    except ValueError:
        raise ArgumentError(f"--crease-angle {text!r} is not a number of degrees") from None
    if not 0.0 <= value <= 180.0:  # NaN fails too
        raise ArgumentError(f"--crease-angle {text!r} is outside [0, 180] degrees")
    return value


_scene_option = click.option(
    "--scene",
    required=True,
    metavar="S",
    help="A built-in scene (sphere, torus, spheres, teapot, knot), a model of the shared mesh "
    "folder where present (bunny, suzanne, spot, teapot-mesh), or a mesh file (OBJ, PLY, STL, "
    "GLB).",
)
_view_options = [
    click.option(
        "--view",
        "view_text",
        default=None,
        metavar="X,Y,Z",
        help="View direction, from the scene's centre towards the eye (default: the scene's own).",
    ),
    click.option(
        "--crease-angle",
        "crease_text",
        default=None,
        metavar="DEGREES",
        help="For mesh files without normals: edges sharper than this stay sharp "
        "(0 to 180; 60 by default).",
    ),
    click.option(
        "--light",
        "light_texts",
        multiple=True,
        metavar="X,Y,Z",
        help="A white directional light from this direction (repeatable); "
        "replaces the default lights.",
    ),
]


def parse_view_options(view_text, crease_text, light_texts) -> dict:
    """``load_scene`` keywords from ``--view``, ``--crease-angle`` and ``--light``."""
    keywords: dict = {}
    if view_text is not None:
        keywords["view_direction"] = parse_direction(view_text, "--view")
    if crease_text is not None:
        keywords["crease_angle"] = parse_crease_angle(crease_text)
    if light_texts:
        keywords["lights"] = [
            Light.directional(parse_direction(text, "--light")) for text in light_texts
        ]
    return keywords


# The view options reach a command as one argument, scene_keywords: load_scene's keywords.
_with_view_options = option_group(_view_options, "scene_keywords", parse_view_options)


def load_cli_scene(scene_text: str, keywords: dict):
    """The scene of ``--scene`` with the view options applied."""
    scene = load_scene(scene_text, **keywords)
    view = keywords.get("view_direction")
    if view is not None and scene.camera is None:
        view, up = np.asarray(view, dtype=float), np.asarray(scene.up, dtype=float)
        if np.linalg.norm(np.cross(view / np.linalg.norm(view), up)) < 1e-9:
            raise ArgumentError(
                f"--view {','.join(f'{v:g}' for v in view)} is parallel to the scene's up "
                f"direction {tuple(float(u) for u in up)}: the picture would have no up"
            )
    return scene


_shading_options = [
    choice_option(
        "--shading", SHADINGS, "phong", "Per-pixel normals (phong), per-vertex colour, or flat."
    ),
    choice_option(
        "--cosine",
        COSINES,
        "half-vector",
        "The lobe's cosine: t = N.H (half-vector, Blinn) or t = R.V (reflected, Phong).",
    ),
    click.option("--normalize", is_flag=True, help="Energy-normalize the highlight."),
]

# They reach a command as one argument, shading_keywords: render's and compare's keywords.
_with_shading_options = option_group(_shading_options, "shading_keywords", dict)
_n_option = click.option(
    "--n",
    "n_text",
    default="64",
    show_default=True,
    metavar="N",
    help="Exponent of every material without its own.",
)


@click.command("render")
@_scene_option
@click.option(
    "--method",
    "method_name",
    default="pow2-schlick",
    show_default=True,
    metavar="M",
    help="A method name.",
)
@_n_option
@click.option("--size", "size_text", default="640x480", show_default=True, metavar="WxH")
@path_option("--out", "out_path", "The PNG file to write.", required=True)
@_with_shading_options
@_with_view_options
@click.option("--cull", is_flag=True, help="Cull back faces.")
@choice_option(
    "--backend", BACKENDS, "software", "specshade's rasterizer or OpenGL (EGL, no display)."
)
@_option_option
def render_command(
    scene,
    method_name,
    n_text,
    size_text,
    out_path,
    shading_keywords,
    scene_keywords,
    cull,
    backend,
    option_pairs,
) -> None:
    """Render a scene with one lobe method and write a PNG."""
    record, n, options = parse_method_arguments(method_name, n_text, option_pairs)
    size = parse_size(size_text)

    validate_size(size)
    prepare(record.name, n, **options)  # the options' values, before the scene is loaded
    check_writable_file(out_path)
    scene = load_cli_scene(scene, scene_keywords)
    result = render(
        scene,
        record.name,
        n,
        size=size,
        **shading_keywords,
        cull_back_faces=cull,
        backend=backend,
        **options,
    )
    written = result.save_png(out_path)
    click.echo(f"wrote {written} ({size[0]}x{size[1]}, {record.name}, n = {_number(n)})")


@click.command("compare")
@_scene_option
@click.option(
    "--methods",
    "methods_text",
    required=True,
    metavar="M1,M2",
    help="Method names, or 'all'; each is compared with exact.",
)
@_n_option
@click.option("--size", "size_text", default="480x360", show_default=True, metavar="WxH")
@path_option(
    "--out",
    "out_dir",
    "Folder for contact_sheet.png and metrics.json.",
    folder=True,
    required=True,
)
@_with_shading_options
@_with_view_options
@click.option("--save-images", is_flag=True, help="Also write each method's image.")
@_json_option
def compare_command(
    scene,
    methods_text,
    n_text,
    size_text,
    out_dir,
    shading_keywords,
    scene_keywords,
    save_images,
    as_json,
) -> None:
    """Compare methods as pictures: each image beside its difference from exact."""
    records = parse_method_list(methods_text)
    n = parse_exponent(n_text)
    size = parse_size(size_text)
    for record in records:
        check_method_arguments(record, n, {})
    check_writable_directory(out_dir)
    scene = load_cli_scene(scene, scene_keywords)
    report = compare(
        scene,
        [record.name for record in records],
        n,
        out_dir,
        size=size,
        **shading_keywords,
        save_images=save_images,
    )
    if as_json:
        _echo_json(report)
        return
    table = Table(title=f"{report['scene']}: each method against exact, n = {_number(n)}")
    table.add_column("method", no_wrap=True, min_width=14)
    for column in ("max abs", "mean abs", "PSNR dB", "SSIM", "> 1/255"):
        table.add_column(column, justify="right")
    for name, metrics in report["methods"].items():
        psnr = metrics.get("psnr")
        table.add_row(
            Text(name),
            f"{metrics['max_abs_error']:.4g}",
            f"{metrics['mean_abs_error']:.3g}",
            "inf" if psnr is None else f"{psnr:.1f}",
            f"{metrics['ssim']:.4f}",
            f"{100 * metrics['share_off_by_more_than_1_255']:.2f} %",
        )
    _stdout().print(table)
    click.echo(f"wrote {out_dir / 'contact_sheet.png'} and {out_dir / 'metrics.json'}")
