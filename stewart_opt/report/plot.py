"""Top views of designs at the neutral pose, in the style of the seed's Fig. 4."""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

import numpy as np
from matplotlib.figure import Figure  # no pyplot: saving figures never touches the user's backend

from ..model.design import DESIGN_NAMES, design_vector
from ..model.functions import semi_regular_model


def joints(design) -> tuple[np.ndarray, np.ndarray]:
    """(base (6, 3), platform (6, 3) in the base frame at the neutral pose) of a design."""
    vector = design_vector(design)
    out = semi_regular_model()(design=vector, pose=[0, 0, vector[4], 0, 0, 0], length=1.0)
    platform = np.array(out["platform"]) + np.array([0.0, 0.0, vector[4]])
    return np.array(out["base"]), platform


def draw_top_view(ax, design, title: str = "") -> None:
    """Base (solid), platform (dashed), legs and joint labels of one design, seen from above."""
    base, platform = joints(design)
    for points, style, label, colour in ((base, "-", "A", "tab:blue"), (platform, "--", "B", "tab:red")):
        ring = np.vstack([points, points[:1]])
        ax.plot(ring[:, 0], ring[:, 1], style, color=colour, lw=1.5)
        ax.plot(points[:, 0], points[:, 1], "o", color=colour, ms=4)
        for i, (x, y, _) in enumerate(points):
            angle = np.arctan2(y, x)
            offset = 0.08 * max(np.abs(base[:, :2]).max(), 1e-9)
            ax.annotate(
                f"{label}{i + 1}",
                (x + offset * np.cos(angle), y + offset * np.sin(angle)),
                fontsize=7,
                color=colour,
                ha="center",
                va="center",
            )
    for a, b in zip(base, platform):
        ax.plot([a[0], b[0]], [a[1], b[1]], color="0.3", lw=1)
    values = design_vector(design)
    caption = ", ".join(f"{n}={v:.4g}" for n, v in zip(DESIGN_NAMES, values))
    ax.set_title(f"{title}\n{caption}" if title else caption, fontsize=8)
    ax.set_aspect("equal")
    ax.axis("off")


def top_views(designs: Sequence, titles: Sequence[str], path: Path, columns: int = 4) -> Path:
    """Save a grid of top views to `path` (PNG)."""
    count = max(len(designs), 1)
    columns = min(columns, count)
    rows = -(-count // columns)
    figure = Figure(figsize=(3.2 * columns, 3.4 * rows))
    axes = figure.subplots(rows, columns, squeeze=False)
    for ax in axes.ravel():
        ax.axis("off")
    for ax, design, title in zip(axes.ravel(), designs, titles):
        draw_top_view(ax, design, title)
    figure.tight_layout()
    figure.savefig(path, dpi=120)
    return Path(path)
