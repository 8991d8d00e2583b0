"""Figures of a sweep, from its points table: the best value against each swept parameter, and a
trade-off front (the non-dominated grid points) of two chosen columns."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
from matplotlib.figure import Figure  # no pyplot: saving figures never touches the user's backend

from ..study.config.sweep_file import Front, Sweep
from ..study.errors import ConfigError
from ..study.records.sweep_tables import non_dominated

BEST_FIGURE, FRONT_FIGURE = "sweep_best.png", "sweep_front.png"


def _positions(column) -> tuple[np.ndarray, list[str] | None]:
    """x positions of a column: its numbers, or 0..n-1 for categories (with their labels)."""
    try:
        return column.astype(float).to_numpy(), None
    except (TypeError, ValueError):
        labels = list(dict.fromkeys(column.astype(str)))
        return np.array([labels.index(v) for v in column.astype(str)], dtype=float), labels


def best_vs_parameters(points, keys: list[str], path: Path) -> Path:
    """One panel per cost (rows) and swept key (columns): the best verified value of every grid
    point (dots) and, per value of the key, the best over the other keys (line). PNG at path."""
    costs = list(dict.fromkeys(points["cost"]))
    figure = Figure(figsize=(3.6 * len(keys), 2.9 * len(costs)), layout="constrained")
    axes = figure.subplots(len(costs), len(keys), squeeze=False)
    for row, cost in enumerate(costs):
        rows = points[points["cost"] == cost]
        sense = rows["sense"].iloc[0]
        for column, key in enumerate(keys):
            ax = axes[row, column]
            x, labels = _positions(rows[key])
            y = rows["best"].to_numpy(dtype=float)
            ax.plot(x, y, "o", color="0.6", ms=4, label="grid point")
            levels = np.unique(x)
            best = []
            for level in levels:
                values = y[(x == level) & np.isfinite(y)]
                best.append((values.min() if sense == "min" else values.max()) if len(values) else np.nan)
            ax.plot(levels, best, "-o", color="tab:blue", ms=5, label=f"best ({sense})")
            if labels is not None:
                # long values (lists of points) are cut so that neighbouring labels stay apart
                short = [label if len(label) <= 16 else label[:15] + "\u2026" for label in labels]
                ax.set_xticks(range(len(labels)), short, fontsize=6, rotation=25, ha="right")
            ax.set_xlabel(key, fontsize=8)
            ax.set_ylabel(f"{cost}", fontsize=8)
            ax.tick_params(labelsize=7)
            ax.ticklabel_format(axis="y", useOffset=False)
            ax.legend(fontsize=7)
    figure.suptitle("best verified value per grid point", fontsize=10)
    figure.savefig(path, dpi=110)
    return Path(path)


def _sense(front: Front, axis: str, cost_sense: str) -> str:
    column = getattr(front, axis)
    return cost_sense if column == "best" else getattr(front, f"{axis}_sense")


def front_figure(points, front: Front, path: Path) -> Path:
    """One panel per cost: every grid point in (front.x, front.y), the non-dominated ones joined. PNG at path."""
    costs = list(dict.fromkeys(points["cost"]))
    figure = Figure(figsize=(4.2 * len(costs), 3.6), layout="constrained")
    axes = figure.subplots(1, len(costs), squeeze=False)[0]
    for ax, cost in zip(axes, costs):
        rows = points[points["cost"] == cost]
        senses = [_sense(front, "x", rows["sense"].iloc[0]), _sense(front, "y", rows["sense"].iloc[0])]
        values = np.column_stack([rows[front.x].to_numpy(dtype=float), rows[front.y].to_numpy(dtype=float)])
        mask = non_dominated(values, senses)
        ax.plot(values[:, 0], values[:, 1], "o", color="0.65", ms=4, label="grid point")
        on_front = values[mask][np.argsort(values[mask][:, 0])]
        ax.plot(on_front[:, 0], on_front[:, 1], "-o", color="tab:red", ms=5, label="non-dominated")
        ax.set_xlabel(f"{front.x} ({senses[0]})", fontsize=8)
        ax.set_ylabel(f"{front.y} ({senses[1]})", fontsize=8)
        ax.set_title(cost, fontsize=9)
        ax.tick_params(labelsize=7)
        ax.ticklabel_format(axis="both", useOffset=False)
        ax.legend(fontsize=7)
    figure.savefig(path, dpi=110)
    return Path(path)


def sweep_figures(sweep: Sweep, points, out_dir: Path) -> list[Path]:
    """The sweep's figures in out_dir: best value against every swept key, and its front if it names one."""
    out_dir = Path(out_dir)
    paths = [best_vs_parameters(points, sweep.keys, out_dir / BEST_FIGURE)]
    if sweep.front is not None:
        for axis in ("x", "y"):
            column = getattr(sweep.front, axis)
            if column not in points.columns:
                numeric = [c for c in points.columns if points[c].dtype.kind in "fiu"]
                raise ConfigError(
                    sweep.source,
                    f"front.{axis}",
                    f"no column {json.dumps(column)[:200]} in points.parquet; numeric columns: {', '.join(numeric)}",
                )
        paths.append(front_figure(points, sweep.front, out_dir / FRONT_FIGURE))
    return paths
