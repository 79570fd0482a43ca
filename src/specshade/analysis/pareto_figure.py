"""The figure of the Pareto fronts of :func:`specshade.analysis.frontier.pareto_fronts`."""

from __future__ import annotations

__all__ = ["ROUNDING_STEPS", "figure_pareto"]

# A display error at most this (in 8-bit steps) is rounding: the formula is t^n itself.
ROUNDING_STEPS = 1e-6


def figure_pareto(fronts: list):
    """``(figure, axes)``: for each exponent, the Pareto fronts of :func:`pareto_fronts`,
    relative error on the epicenter against display error, one line per budget (each
    point's absolute error is the third figure, in ``frontier.json``).

    Examples
    --------
    >>> fronts = [{"n": 16, "multiplications": 3, "front": [
    ...     {"relative": 1e-3, "absolute": 1e-3, "display": 0.5}]}]
    >>> figure, axes = figure_pareto(fronts)
    >>> len(axes)
    1
    """
    from matplotlib.figure import Figure

    exponents = list(dict.fromkeys(front["n"] for front in fronts))
    figure = Figure(figsize=(3.4 * len(exponents) + 1.0, 3.4), layout="constrained")
    axes = figure.subplots(1, len(exponents), squeeze=False)[0]
    for axis, n in zip(axes, exponents):
        here = [f for f in fronts if f["n"] == n]
        # A formula exact to rounding (t^16 by four squarings: 1e-13 steps) is drawn a
        # decade below the smallest error of the rest, and marked, so as not to squeeze it.
        rest = [p for f in here for p in f["front"] if p["display"] > ROUNDING_STEPS]
        floor_x = 0.1 * min((p["display"] for p in rest), default=1.0)
        floor_y = 0.1 * min((100 * p["relative"] for p in rest), default=1.0)
        exact = False
        for front in here:
            points = sorted(front["front"], key=lambda p: p["display"])
            x = [max(p["display"], floor_x) for p in points]
            y = [max(100 * p["relative"], floor_y) for p in points]
            exact = exact or any(p["display"] <= ROUNDING_STEPS for p in points)
            axis.loglog(x, y, marker="o", markersize=3, label=f"{front['multiplications']} mult.")
        if exact:
            axis.annotate(
                "exact to rounding",
                (floor_x, floor_y),
                fontsize=7,
                xytext=(4, 4),
                textcoords="offset points",
            )
        axis.axvline(0.5, color="black", linestyle=":", linewidth=0.8)
        axis.set_title(f"n = {n:g}", fontsize=9)
        axis.set_xlabel("display error (8-bit sRGB steps)")
        axis.set_ylabel("relative error on the epicenter (%)")
        axis.legend(fontsize=7)
    return figure, axes
