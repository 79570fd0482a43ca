r"""Every figure of the paper, redrawn from the library, and specshade's own comparisons.

Each ``figure_*`` function computes what it draws by calling the library and returns
``(figure, axes)``: a :class:`matplotlib.figure.Figure` and a 2-D array of its axes (rows by
columns, ``axes[0, 0]`` even for a single panel). :func:`save_all` writes them all as PNG
files. Figures are built on
:class:`matplotlib.figure.Figure` directly (no pyplot state), so they render headless and
nothing accumulates between calls.

The paper's figures:

* Fig. 1 :func:`figure_taylor_rise`: the truncated Taylor series against $\cos^n\theta$;
* Fig. 2 :func:`figure_schlick`: Schlick's lobe against $\cos^n\theta$;
* Fig. 3 :func:`figure_schlick_error`: Schlick's maximum relative error on the epicenter;
* Fig. 4 :func:`figure_inflection`: the inflection ordinate $y(n) = ((n-1)/n)^{n/2}$;
* Fig. 5 :func:`figure_scaled_schlick_fit`: the fitted $a^*(n)$ of formula (3);
* Fig. 6 :func:`figure_pow2_schlick_fit`: the fitted $k^*(n, j)$ of formula (4);
* Fig. 7 :func:`figure_squarings_policy`: $a = 2^j$ against $n$.

specshade's own: the accuracy/cost frontier, the error of every approximation against $n$,
``pow2-schlick`` against ``pow2-linear`` at each $j$, Kuijk and Blake's two pairs of
constants, and the relative error across the epicenter.
"""

from __future__ import annotations

import math
import sys
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

import matplotlib

from ..defaults import EPICENTER

# Headless, unless an interactive program has already chosen a backend through pyplot.
if "matplotlib.pyplot" not in sys.modules:
    matplotlib.use("Agg")

import numpy as np  # noqa: E402
from matplotlib.figure import Figure  # noqa: E402

from .._files import write_atomically  # noqa: E402
from ..fitting import fitted  # noqa: E402
from ..fitting.minimax import error_extrema  # noqa: E402
from ..lobes import method_names, prepare, specular  # noqa: E402
from ..lobes.kuijk_blake1989 import kuijk_blake_constants  # noqa: E402
from ..lobes.pow2_schlick import DEFAULT_TARGET_ERROR  # noqa: E402
from ..selection.fit import fit  # noqa: E402
from .inflection import inflection_ordinate  # noqa: E402
from .metrics import measure  # noqa: E402

__all__ = [
    "FIGURES",
    "FigureSpec",
    "figure_epicenter_errors",
    "figure_error_vs_n",
    "figure_frontier",
    "figure_inflection",
    "figure_kuijk_blake",
    "figure_pow2_families",
    "figure_pow2_schlick_fit",
    "figure_scaled_schlick_fit",
    "figure_schlick",
    "figure_schlick_error",
    "figure_squarings_policy",
    "figure_taylor_rise",
    "save_all",
]

PAPER_N = np.arange(1, 257)
SQUARINGS = tuple(range(6))
# Log axes cannot show an error of 0 (a method exact at that n): such points are drawn here.
ERROR_FLOOR = 1e-7
DPI = 100


def _figure(rows: int = 1, columns: int = 1, width: float = 7.0, height: float = 4.5, **kw):
    figure = Figure(figsize=(width, height), layout="constrained")
    axes = figure.subplots(rows, columns, squeeze=False, **kw)
    return figure, axes


def _angles_deg(stop: float = 90.0, count: int = 1201) -> np.ndarray:
    return np.linspace(0.0, stop, count)


def _lobe_extent_deg(n: float, level: float = 1e-3) -> float:
    """The angle (degrees) where $\\cos^n$ falls to ``level``: a plot range that shows the lobe."""
    return min(90.0, math.degrees(math.acos(level ** (1.0 / n))))


def _approximations() -> list[str]:
    """Every method except the exact reference."""
    return [name for name in method_names() if name != "exact"]


def figure_taylor_rise(n: float = 16, terms: int = 3):
    r"""The paper's Fig. 1: the ``terms``-term Taylor series of $\cos^n\theta$ rises again.

    Draws $\cos^n\theta$, the library's ``taylor`` lobe (clamped to [0, 1]), the raw series
    and its minimum at $\theta^* = \sqrt{6/(3n-2)}$ (3 terms).
    """
    figure, axes = _figure()
    ax = axes[0, 0]
    degrees = _angles_deg()
    theta = np.radians(degrees)
    t = np.cos(theta)
    coefficients = fit("taylor", n, terms=terms).params["coefficients"]
    raw_series = np.polynomial.polynomial.polyval(theta**2, coefficients)
    ax.plot(degrees, t**n, color="black", label=f"cos^n, n = {n:g}")
    ax.plot(degrees, specular(t, n, method="taylor", terms=terms), label="taylor (clamped)")
    ax.plot(degrees, raw_series, linestyle="--", label=f"series, {terms} terms (raw)")
    minimum = int(np.argmin(raw_series))
    ax.plot(degrees[minimum], raw_series[minimum], "o", color="red", label="series minimum")
    ax.set_ylim(-0.05, 1.3)
    ax.set_xlim(0.0, 90.0)
    ax.set_xlabel("angle theta between N and H (degrees)")
    ax.set_ylabel("lobe value")
    ax.set_title(f"Fig. 1: Taylor series of cos^n ({terms} terms) rises again, n = {n:g}")
    ax.legend()
    return figure, axes


def figure_schlick(n_values=(4, 16, 64)):
    """The paper's Fig. 2: Schlick's $t/(n - n t + t)$ against $\\cos^n\\theta$."""
    figure, axes = _figure()
    ax = axes[0, 0]
    degrees = _angles_deg(_lobe_extent_deg(min(n_values)))
    t = np.cos(np.radians(degrees))
    for n in n_values:
        (line,) = ax.plot(degrees, t**n, label=f"cos^n, n = {n}")
        ax.plot(
            degrees,
            specular(t, n, method="schlick"),
            linestyle="--",
            color=line.get_color(),
            label=f"Schlick, n = {n}",
        )
    ax.axhline(EPICENTER, color="gray", linewidth=0.8, linestyle=":")
    ax.set_xlabel("angle theta between N and H (degrees)")
    ax.set_ylabel("lobe value")
    ax.set_title("Fig. 2: Schlick's lobe t/(n - n t + t) against cos^n (dotted: epicenter edge)")
    ax.legend()
    return figure, axes


def figure_schlick_error():
    """The paper's Fig. 3: Schlick's maximum relative error on the epicenter, n in [1, 256]."""
    figure, axes = _figure()
    ax = axes[0, 0]
    errors = [fit("schlick", int(n)).max_relative_error for n in PAPER_N]
    ax.plot(PAPER_N, 100.0 * np.array(errors))
    ax.set_xlabel("specular exponent n")
    ax.set_ylabel("max relative error on t^n in [0.6, 1] (%)")
    ax.set_title("Fig. 3: maximum relative error of Schlick's approximation")
    ax.grid(True, alpha=0.3)
    return figure, axes


def figure_inflection():
    r"""The paper's Fig. 4: inflection ordinate $y(n) = ((n-1)/n)^{n/2}$, the 0.6 line, the bands.

    The shaded boxes are the paper's bands $0.6 \pm 0.03$ for $n \in [6, 10)$ and
    $0.6 \pm 0.01$ for $n \in [10, 23)$.
    """
    figure, axes = _figure()
    ax = axes[0, 0]
    n = np.arange(2, 257)
    ax.plot(n, inflection_ordinate(n), marker=".", markersize=3, label="y(n) = ((n-1)/n)^(n/2)")
    ax.axhline(EPICENTER, color="red", linewidth=1.0, label="0.6")
    ax.axhline(math.exp(-0.5), color="gray", linestyle="--", linewidth=0.8, label="e^(-1/2)")
    for (low, high), epsilon, color in (((6, 10), 0.03, "orange"), ((10, 23), 0.01, "green")):
        ax.fill_between(
            [low, high],
            0.6 - epsilon,
            0.6 + epsilon,
            color=color,
            alpha=0.25,
            label=f"0.6 ± {epsilon}, n in [{low}, {high})",
        )
    ax.set_xscale("log", base=2)
    ax.set_ylim(0.45, 0.62)
    ax.set_xlabel("specular exponent n")
    ax.set_ylabel("ordinate of the inflection point")
    ax.set_title("Fig. 4: ordinate of the inflection point of cos^n")
    ax.legend(loc="lower right")
    ax.grid(True, alpha=0.3)
    return figure, axes


def figure_scaled_schlick_fit():
    """The paper's Fig. 5: the fitted $a^*(n)$ of formula (3) (``scaled-schlick``), and $a^*/n$."""
    figure, axes = _figure(1, 2, width=10.0)
    a = np.array([fitted("scaled-schlick", int(n), None)[0] for n in PAPER_N])
    left, right = axes[0]
    left.plot(PAPER_N, a, label="a*(n), minimax")
    left.plot(PAPER_N, PAPER_N, linestyle="--", color="gray", label="a = n (Schlick)")
    left.set_xlabel("specular exponent n")
    left.set_ylabel("a*")
    left.set_title("Fig. 5: fitted a*(n) of formula (3) (reconstructed)")
    left.legend()
    right.plot(PAPER_N, a / PAPER_N)
    right.set_xlabel("specular exponent n")
    right.set_ylabel("a* / n")
    right.set_title("a*(n) / n")
    for ax in axes[0]:
        ax.grid(True, alpha=0.3)
    return figure, axes


def figure_pow2_schlick_fit():
    r"""The paper's Fig. 6: the fitted $k^*(n, j)$ of formula (4) (``pow2-schlick``), j = 0..5.

    The right panel shows $k^* 2^j / n$: near the peak the form is $1 - 2^j k (1 - t)$
    against $1 - n (1 - t)$, so this ratio is what the fit adds to the obvious $k = n/2^j$.
    """
    figure, axes = _figure(1, 2, width=11.0)
    left, right = axes[0]
    for j in SQUARINGS:
        k = np.array([fitted("pow2-schlick", int(n), j)[0] for n in PAPER_N])
        left.plot(PAPER_N, k, label=f"j = {j} (a = {2**j})")
        right.plot(PAPER_N, k * 2**j / PAPER_N, label=f"j = {j}")
    left.set_yscale("log", base=2)
    left.set_ylabel("k*")
    left.set_title("Fig. 6: fitted k*(n, j) of formula (4) (reconstructed)")
    left.legend()
    right.set_ylabel("k* 2^j / n")
    right.set_title("k*(n, j) 2^j / n")
    for ax in axes[0]:
        ax.set_xscale("log", base=2)
        ax.set_xlabel("specular exponent n")
        ax.grid(True, alpha=0.3)
    return figure, axes


def figure_squarings_policy(target_error: float = DEFAULT_TARGET_ERROR, max_squarings: int = 5):
    """The paper's Fig. 7: $a = 2^j$ against $n$, by specshade's policy and by the least error.

    The default policy takes the smallest $j$ whose error is at most ``target_error``; the
    second rule takes the most accurate $j \\le$ ``max_squarings``.
    """
    figure, axes = _figure()
    ax = axes[0, 0]
    target_text = "1/255" if math.isclose(target_error, 1 / 255) else f"{target_error:.4g}"
    rules = {
        f"smallest j with error <= {target_text} (default)": target_error,
        f"most accurate j <= {max_squarings}": 1e-300,
    }
    for label, target in rules.items():
        a = [
            prepare(
                "pow2-schlick", int(n), target_error=target, max_squarings=max_squarings
            ).params["power"]
            for n in PAPER_N
        ]
        ax.step(PAPER_N, a, where="mid", label=label)
    ax.set_yscale("log", base=2)
    ax.set_xlabel("specular exponent n")
    ax.set_ylabel("a = 2^j")
    ax.set_title("Fig. 7: the power of two a chosen for each n (formula (4))")
    ax.legend()
    ax.grid(True, alpha=0.3)
    return figure, axes


def frontier_points(n: float) -> list[dict]:
    """Per method at ``n``: max relative error on the epicenter and per-pixel operations."""
    points = []
    for name in method_names():
        record = measure(name, n)
        points.append(
            {
                "method": name,
                "error": record["max_rel_error"],
                "arithmetic": record["multiplications"] + record["divisions"],
                "transcendentals": record["transcendentals"],
                "lookups": record["lookups"],
            }
        )
    return points


# Candidate label positions around a marker (offset in points), tried in this order.
_LABEL_OFFSETS = ((6, 0), (6, 9), (6, -9), (-6, 0), (-6, 9), (-6, -9), (6, 18), (6, -18))


def _place_labels(figure: Figure, ax, labels, xs, ys, fontsize: float = 7) -> None:
    """Annotate each point with its label where it overlaps no earlier label or marker.

    Each label takes the first free spot of :data:`_LABEL_OFFSETS` (measured on the laid-out
    figure), or the first spot if none is free.
    """
    figure.draw_without_rendering()  # fixes the layout, so display positions are final
    marker_boxes = []
    for x, y in zip(xs, ys):
        cx, cy = ax.transData.transform((x, y))
        marker_boxes.append((cx - 4, cy - 4, cx + 4, cy + 4))
    taken = list(marker_boxes)
    for label, x, y in zip(labels, xs, ys):
        for attempt, (dx, dy) in enumerate(_LABEL_OFFSETS):
            text = ax.annotate(
                label,
                (x, y),
                textcoords="offset points",
                xytext=(dx, dy),
                fontsize=fontsize,
                va="center",
                ha="left" if dx > 0 else "right",
            )
            text.set_in_layout(False)
            box = text.get_window_extent()
            bounds = (box.x0, box.y0, box.x1, box.y1)
            free = not any(
                bounds[0] < b[2] and b[0] < bounds[2] and bounds[1] < b[3] and b[1] < bounds[3]
                for b in taken
            )
            if free or attempt == len(_LABEL_OFFSETS) - 1:
                if not free:  # nowhere free: fall back to the first spot
                    text.remove()
                    text = ax.annotate(
                        label,
                        (x, y),
                        textcoords="offset points",
                        xytext=_LABEL_OFFSETS[0],
                        fontsize=fontsize,
                        va="center",
                    )
                    text.set_in_layout(False)
                    box = text.get_window_extent()
                    bounds = (box.x0, box.y0, box.x1, box.y1)
                taken.append(bounds)
                break
            text.remove()


def figure_frontier(n_values=(64, 256), error_floor: float = 1e-5):
    """Accuracy against cost: max relative error against multiplications + divisions.

    One panel per ``n``; every method is one labelled point. Hollow red squares need a
    transcendental function (``arccos``, ``cos``, ``pow``) or table reads, which the
    multiplication count leaves out; the label says how many. An error below
    ``error_floor`` (the exact lobe's 0) is drawn at the floor of the log axis.
    """
    figure, axes = _figure(1, len(n_values), width=6.0 * len(n_values), height=5.0, sharey=True)
    placements = []
    for ax, n in zip(axes[0], n_values):
        points = frontier_points(n)
        errors = [max(point["error"], error_floor) for point in points]
        labels = []
        for point, error in zip(points, errors):
            extra = point["transcendentals"] or point["lookups"]
            ax.scatter(
                [point["arithmetic"]],
                [error],
                marker="s" if extra else "o",
                facecolors="none" if extra else "C0",
                edgecolors="C3" if extra else "C0",
                s=40,
            )
            label = point["method"]
            if point["transcendentals"]:
                label += f" (+{point['transcendentals']} transc.)"
            if point["lookups"]:
                label += f" (+{point['lookups']} reads)"
            labels.append(label)
        ax.set_yscale("log")
        ax.set_xlabel("multiplications + divisions per pixel")
        ax.set_title(f"accuracy vs cost, n = {n:g}")
        ax.grid(True, alpha=0.3, which="both")
        ax.set_xlim(-1.0, max(p["arithmetic"] for p in points) + 3.0)
        placements.append((ax, labels, [p["arithmetic"] for p in points], errors))
    axes[0, 0].set_ylabel(f"max relative error on the epicenter (0 drawn at {error_floor:g})")
    for ax, labels, xs, ys in placements:
        _place_labels(figure, ax, labels, xs, ys)
    return figure, axes


def _sweep_n(count: int = 40) -> np.ndarray:
    """Exponents in [1, 256], log-spaced, with every power of two."""
    spaced = np.round(np.geomspace(1.0, 256.0, count))
    return np.unique(np.concatenate([spaced, 2.0 ** np.arange(9)])).astype(int)


def figure_error_vs_n(n_values=None):
    """Max relative error on the epicenter against $n$ for every approximation (log y).

    The exact lobe, the reference, is left out (its error is 0); errors of 0 (a method
    exact at that $n$) are drawn at the floor.
    """
    n_values = _sweep_n() if n_values is None else np.asarray(n_values)
    figure, axes = _figure(width=9.0, height=5.5)
    ax = axes[0, 0]
    for name in _approximations():
        # The lobe at its default options, measured: where a fitted family cannot hold the
        # relative criterion's bound at small n, that lobe holds the smallest bound it meets.
        errors = [
            max(error_extrema(prepare(name, int(n)), int(n)).max_relative_error, ERROR_FLOOR)
            for n in n_values
        ]
        ax.plot(n_values, errors, marker=".", label=name)
    _style_error_against_n(ax, "error of every approximation against n (default options)", 8)
    return figure, axes


def _style_error_against_n(ax, title: str, legend_size: int) -> None:
    """Log-log axes of the maximum relative error on the epicenter against $n$."""
    ax.set_xscale("log", base=2)
    ax.set_yscale("log")
    ax.set_xlabel("specular exponent n")
    ax.set_ylabel("max relative error on t^n in [0.6, 1]")
    ax.set_title(title)
    ax.legend(fontsize=legend_size, ncol=2)
    ax.grid(True, alpha=0.3, which="both")


def figure_pow2_families():
    """``pow2-schlick`` (solid) against ``pow2-linear`` (dashed) at each fixed j, n in [1, 256].

    Both are exact at $n = 2^j$ (drawn at the floor).
    """
    figure, axes = _figure(width=9.0, height=5.5)
    ax = axes[0, 0]
    for j in SQUARINGS:
        color = f"C{j}"
        for method, style in (("pow2-schlick", "-"), ("pow2-linear", "--")):
            errors = [max(fitted(method, int(n), j)[1], ERROR_FLOOR) for n in PAPER_N]
            ax.plot(PAPER_N, errors, linestyle=style, color=color, label=f"{method}, j = {j}")
    _style_error_against_n(
        ax, "pow2-schlick (solid) vs pow2-linear (dashed) at each number of squarings j", 7
    )
    return figure, axes


def figure_kuijk_blake(n_values=(8, 64)):
    r"""Kuijk and Blake's lobe with the corrected and the printed constants, against $\cos^n$.

    The corrected pair follows $\cos^n$; the printed (swapped) pair gives one parabola
    $1 - \alpha^2/(ab)$ that is far too wide, which is how the corrected pair is told apart.
    """
    figure, axes = _figure(1, len(n_values), width=6.0 * len(n_values))
    for ax, n in zip(axes[0], n_values):
        a, b = kuijk_blake_constants(n, "corrected")
        extent = max(_lobe_extent_deg(n), math.degrees(math.sqrt(a * b)), math.degrees(b))
        degrees = _angles_deg(min(90.0, 1.1 * extent))
        t = np.cos(np.radians(degrees))
        ax.plot(degrees, t**n, color="black", label=f"cos^n, n = {n}")
        for constants, style in (("corrected", "-"), ("printed", "--")):
            ax.plot(
                degrees,
                specular(t, n, method="kuijk-blake", constants=constants),
                linestyle=style,
                label=f"Kuijk-Blake, {constants} constants",
            )
        ax.set_xlabel("angle alpha between N and H (degrees)")
        ax.set_ylabel("lobe value")
        ax.set_title(f"Kuijk-Blake: corrected vs printed constants, n = {n}")
        ax.legend()
        ax.grid(True, alpha=0.3)
    return figure, axes


EPICENTER_METHODS = (
    "schlick",
    "scaled-schlick",
    "pow2-schlick",
    "pow2-linear",
    "lyon",
    "power-angle",
    "kuijk-blake",
    "taylor",
    "chebyshev",
    "lut",
)


def figure_epicenter_errors(n: float = 64, methods=EPICENTER_METHODS):
    r"""Relative error $f(t)/t^n - 1$ across the epicenter at exponent ``n``, several methods.

    The horizontal axis is the exact lobe value $t^n$, from the peak (1) to the epicenter's
    edge (0.6).
    """
    figure, axes = _figure(width=9.0, height=5.5)
    ax = axes[0, 0]
    level = np.linspace(EPICENTER, 1.0, 1601)
    t = level ** (1.0 / n)
    for name in methods:
        error = specular(t, n, method=name) / level - 1.0
        ax.plot(level, 100.0 * error, label=name)
    ax.invert_xaxis()
    ax.set_xlabel("exact lobe value t^n (peak at left)")
    ax.set_ylabel("relative error (%)")
    ax.set_title(f"relative error across the epicenter, n = {n:g}")
    ax.legend(fontsize=8, ncol=2)
    ax.grid(True, alpha=0.3)
    return figure, axes


@dataclass(frozen=True)
class FigureSpec:
    """One figure: its file name, how to build it, and a caption for the report."""

    filename: str
    build: Callable[[], tuple]
    caption: str


FIGURES: tuple[FigureSpec, ...] = (
    FigureSpec(
        "fig1_taylor.png",
        figure_taylor_rise,
        "Paper's Fig. 1: the 3-term Taylor series of cos^n (n = 16) turns and rises.",
    ),
    FigureSpec(
        "fig2_schlick.png",
        figure_schlick,
        "Paper's Fig. 2: Schlick's approximation against cos^n.",
    ),
    FigureSpec(
        "fig3_schlick_error.png",
        figure_schlick_error,
        "Paper's Fig. 3: Schlick's maximum relative error on the epicenter against n.",
    ),
    FigureSpec(
        "fig4_inflection.png",
        figure_inflection,
        "Paper's Fig. 4: inflection ordinate y(n), the 0.6 line and the paper's bands.",
    ),
    FigureSpec(
        "fig5_scaled_schlick_a.png",
        figure_scaled_schlick_fit,
        "Paper's Fig. 5: the minimax a*(n) of formula (3) as reconstructed, and a*/n.",
    ),
    FigureSpec(
        "fig6_pow2_schlick_k.png",
        figure_pow2_schlick_fit,
        "Paper's Fig. 6: the minimax k*(n, j) of formula (4) as reconstructed.",
    ),
    FigureSpec(
        "fig7_squarings_policy.png",
        figure_squarings_policy,
        "Paper's Fig. 7: a = 2^j for each n, by the default policy and by least error.",
    ),
    FigureSpec(
        "frontier.png",
        figure_frontier,
        "Accuracy against cost for every method at n = 64 and n = 256.",
    ),
    FigureSpec(
        "error_vs_n.png",
        figure_error_vs_n,
        "Maximum relative error on the epicenter of every approximation against n.",
    ),
    FigureSpec(
        "pow2_families.png",
        figure_pow2_families,
        "pow2-schlick against pow2-linear at each fixed number of squarings.",
    ),
    FigureSpec(
        "kuijk_blake_constants.png",
        figure_kuijk_blake,
        "Kuijk-Blake with the corrected and the printed constants against cos^n.",
    ),
    FigureSpec(
        "epicenter_errors.png",
        figure_epicenter_errors,
        "Relative error across the epicenter at n = 64 for several methods.",
    ),
)


def save_figure(figure: Figure, path) -> Path:
    """Write ``figure`` as a PNG to ``path``, atomically (:mod:`specshade._files`)."""
    return write_atomically(path, lambda file: figure.savefig(file, dpi=DPI, format="png"))


def save_all(out_dir, progress: Callable[[str, int, int], None] | None = None) -> list[Path]:
    """Render every figure of :data:`FIGURES` into ``out_dir`` as PNG.

    Parameters
    ----------
    out_dir
        Directory for the PNG files; created if missing.
    progress
        ``progress(filename, done, total)``, called after each figure.

    Returns
    -------
    list of pathlib.Path
        The files written, in the order of :data:`FIGURES`.
    """
    out_dir = Path(out_dir)
    paths = []
    for done, spec in enumerate(FIGURES, start=1):
        figure, _ = spec.build()
        paths.append(save_figure(figure, out_dir / spec.filename))
        if progress is not None:
            progress(spec.filename, done, len(FIGURES))
    return paths
