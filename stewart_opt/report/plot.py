"""Top views of designs at the neutral pose, in the style of the seed's Fig. 4.

Every view has its unit on its axes and a scale bar: millimetres when the metres per design unit
are known (a config's physics `unit_m`), else "design units" (the toolbox's lengths are relative).
"""

from __future__ import annotations

import textwrap
from collections.abc import Sequence
from pathlib import Path

import numpy as np
from matplotlib.figure import Figure  # no pyplot: saving figures never touches the user's backend
from matplotlib.lines import Line2D
from matplotlib.ticker import FuncFormatter

from ..model.design import DESIGN_NAMES, design_vector, hexagon_radius
from ..model.functions import semi_regular_model
from ..model.three_points import ThreePoints

BASE_COLOUR, PLATFORM_COLOUR, LEG_COLOUR, POINTS_COLOUR = "tab:blue", "tab:red", "0.35", "black"
#: Mode of the figures written (rw-r--r--).
FILE_MODE = 0o644


def joints(design) -> tuple[np.ndarray, np.ndarray]:
    """(base (6, 3), platform (6, 3) in the base frame at the neutral pose) of a design."""
    vector = design_vector(design)
    out = semi_regular_model()(design=vector, pose=[0, 0, vector[4], 0, 0, 0], length=1.0)
    platform = np.array(out["platform"]) + np.array([0.0, 0.0, vector[4]])
    return np.array(out["base"]), platform


def point_positions(design, three_points: ThreePoints) -> np.ndarray:
    """The points T_1..T_3 (3, 2) seen from above at the neutral pose (unit of the design)."""
    _, platform = joints(design)
    if three_points.joints is not None:
        return platform[[j - 1 for j in three_points.joints], :2]
    vector = design_vector(design)
    return hexagon_radius(vector[2], vector[3]) * np.array(three_points.coordinates)


def _legend_handles() -> list[Line2D]:
    return [
        Line2D([], [], color=BASE_COLOUR, marker="o", ms=4, lw=1.5, label="base joints A_i (z = 0)"),
        Line2D([], [], color=PLATFORM_COLOUR, marker="o", ms=4, lw=1.5, ls="--", label="platform joints B_i"),
        Line2D([], [], color=LEG_COLOUR, lw=1, label="legs A_i B_i"),
        Line2D([], [], color=POINTS_COLOUR, marker="^", ms=6, lw=0.8, ls=":", label="points T_1, T_2, T_3"),
    ]


def length_unit(unit_m: float | None) -> tuple[float, str]:
    """(display units per design unit, unit name) of a figure: mm when unit_m (m per design unit)
    is known, else the design's own unit."""
    return (1.0, "design units") if unit_m is None else (1e3 * unit_m, "mm")


def scale_length(span: float) -> float:
    """A round length 1, 2 or 5 x 10^k, at most `span` (> 0) and more than span / 2.5."""
    exponent = 10.0 ** np.floor(np.log10(span))
    return float(max(m * exponent for m in (1.0, 2.0, 5.0) if m * exponent <= span))


def dimension_axes(ax, reach: float, unit_m: float | None, axes: str = "xy") -> None:
    """Label the axes of a view drawn in design units with the display unit (mm or design units),
    ticks in that unit, and draw a scale bar of a round length in the lower left corner."""
    factor, name = length_unit(unit_m)
    ticks = FuncFormatter(lambda value, _: f"{value * factor:.4g}")
    ax.xaxis.set_major_formatter(ticks)
    ax.yaxis.set_major_formatter(ticks)
    ax.set_xlabel(f"{axes[0]} ({name})", fontsize=7)
    ax.set_ylabel(f"{axes[1]} ({name})", fontsize=7)
    ax.tick_params(labelsize=6)
    bar = scale_length(0.4 * reach * factor)
    x0, x1 = ax.get_xlim()
    y0, y1 = ax.get_ylim()
    left, bottom = x0 + 0.05 * (x1 - x0), y0 + 0.05 * (y1 - y0)
    ax.plot([left, left + bar / factor], [bottom, bottom], color="black", lw=2, solid_capstyle="butt")
    ax.annotate(
        f"{bar:g} {'units' if unit_m is None else name}",
        (left + bar / factor / 2, bottom),
        xytext=(0, 3),
        textcoords="offset points",
        fontsize=6,
        ha="center",
        va="bottom",
    )


def draw_top_view(
    ax, design, title: str = "", value: str = "", three_points: ThreePoints | None = None, unit_m: float | None = None
) -> None:
    """Base (solid), platform (dashed), legs, joint labels and the points T of one design,
    seen from above. `value`: a line such as "cond_M = 2.32" shown under the title; unit_m: metres
    per design unit (axes and scale bar in mm), None: in design units."""
    three_points = ThreePoints() if three_points is None else three_points
    base, platform = joints(design)
    reach = max(np.abs(base[:, :2]).max(), np.abs(platform[:, :2]).max(), 1e-9)
    offset = 0.1 * reach
    for points, style, label, colour in ((base, "-", "A", BASE_COLOUR), (platform, "--", "B", PLATFORM_COLOUR)):
        ring = np.vstack([points, points[:1]])
        ax.plot(ring[:, 0], ring[:, 1], style, color=colour, lw=1.5)
        ax.plot(points[:, 0], points[:, 1], "o", color=colour, ms=4)
        # joints that (nearly) coincide, on a short side, share one label
        groups: list[tuple[float, float, list[str]]] = []
        for i, (x, y, _) in enumerate(points):
            home = next((g for g in groups if np.hypot(g[0] - x, g[1] - y) < 0.06 * reach), None)
            if home is None:
                groups.append((x, y, [f"{label}{i + 1}"]))
            else:
                home[2].append(f"{label}{i + 1}")
        for x, y, names in groups:
            angle = np.arctan2(y, x)
            # platform labels inside the platform, base labels outside the base: they never overlap
            sign = -1.0 if label == "B" else 1.0
            ax.annotate(
                ",".join(names),
                (x + sign * offset * np.cos(angle), y + sign * offset * np.sin(angle)),
                fontsize=7,
                color=colour,
                ha="center",
                va="center",
            )
    for a, b in zip(base, platform):
        ax.plot([a[0], b[0]], [a[1], b[1]], color=LEG_COLOUR, lw=1)
    try:
        tee = point_positions(design, three_points)
        ring = np.vstack([tee, tee[:1]])
        ax.plot(ring[:, 0], ring[:, 1], ":", color=POINTS_COLOUR, lw=0.8)
        ax.plot(tee[:, 0], tee[:, 1], "^", color=POINTS_COLOUR, ms=6)
        for j, (x, y) in enumerate(tee, 1):
            # outward of the point, away from the platform labels drawn inward of the joints
            angle = np.arctan2(y, x)
            ax.annotate(
                f"T{j}",
                (x, y),
                xytext=(9 * np.cos(angle), 9 * np.sin(angle)),
                textcoords="offset points",
                fontsize=6,
                color=POINTS_COLOUR,
                ha="center",
                va="center",
            )
    except (ValueError, IndexError):
        pass  # a degenerate platform has no points to draw
    values = design_vector(design)
    caption = ", ".join(f"{n}={v:.4g}" for n, v in zip(DESIGN_NAMES, values))
    lines = textwrap.wrap(title, 34) if title else []
    if value:
        lines.append(value)
    lines += textwrap.wrap(caption, 44)
    ax.set_title("\n".join(lines), fontsize=7.5)
    limit = reach + 2.2 * offset  # room for the labels outside the base
    ax.set_xlim(-limit, limit)
    ax.set_ylim(-limit, limit)
    ax.set_aspect("equal")
    dimension_axes(ax, reach, unit_m)


def top_views(
    designs: Sequence,
    titles: Sequence[str],
    path: Path,
    columns: int = 4,
    values: Sequence[str] | None = None,
    three_points: ThreePoints | None = None,
    unit_m: float | None = None,
) -> Path:
    """Save a grid of top views to `path` (PNG), one legend for the figure.

    values: one line per design (e.g. the cost value), shown under its title; unit_m: metres per
    design unit (axes in mm), None: axes in design units.
    """
    count = max(len(designs), 1)
    columns = min(columns, count)
    rows = -(-count // columns)
    figure = Figure(figsize=(3.3 * columns, 4.2 * rows + 0.6), layout="constrained")
    axes = figure.subplots(rows, columns, squeeze=False)
    for ax in axes.ravel():
        ax.axis("off")
    values = list(values) if values is not None else [""] * len(designs)
    for ax, design, title, value in zip(axes.ravel(), designs, titles, values):
        ax.axis("on")
        draw_top_view(ax, design, title, value, three_points, unit_m)
    figure.legend(handles=_legend_handles(), loc="outside lower center", ncols=min(4, 2 * columns), fontsize=7)
    figure.savefig(path, dpi=120)
    Path(path).chmod(FILE_MODE)
    return Path(path)
