"""The data-sheet section: how the worst-case cond(M) optimum moves as the force and frequency limits tighten.

For a run config with `physics` (configs/datasheet_demo.yaml), `worst_condition_number` is solved
by the exchange method at every pair of a leg-force limit and a first-frequency limit (None: the
limit left out), the config's other limits, payload and workspace as they are. Each pair starts
from the config's named starts and from the optimum of the looser pair before it (continuation);
its best verified solve is re-evaluated over the samples and the verify grid by the numeric
models (model.workspace_indices, model.workspace_physics), independently of the NLP, and the
limits it sits on are named. Everything is computed here; nothing holds timings.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass, replace
from pathlib import Path

import numpy as np

from ..model.design import DESIGN_NAMES, design_vector
from ..model.limits import PhysicalLimits
from ..model.workspace import sample_offsets, verify_offsets
from ..model.workspace_indices import WorkspaceIndices, evaluate_over_poses
from ..model.workspace_physics import WorkspacePhysics, physics_over_poses
from ..study.config.run_config import RunConfig, Start, load_config, one_run
from ..study.errors import ConfigError

#: The cost whose optimum the section follows.
COST = "worst_condition_number"
#: Levels of the limits as factors on the config's own limit (None: left out); a config without a
#: limit gets the levels "none" only.
FORCE_FACTORS = (None, 1.0, 0.92)
FREQUENCY_FACTORS = (None, 1.0, 1.07)
#: A limit is binding when the optimum's index is within this (relative) of it on the verify grid.
ACTIVE_RTOL = 1e-4
FIGURE = "datasheet_limits.png"
SECTION = "datasheet.md"


@dataclass(frozen=True)
class LimitPoint:
    """The best verified `worst_condition_number` optimum at one pair of limits (None: left out).

    solves / verified: starts solved and verified successes; design (5,) or None when none
    succeeded; indices, physics: the design over the samples and the verify grid (numeric models).
    """

    leg_force_max_N: float | None
    frequency_min_hz: float | None
    solves: int
    verified: int
    start: str | None
    design: np.ndarray | None
    indices: WorkspaceIndices | None
    physics: WorkspacePhysics | None

    @property
    def worst_cond(self) -> float:
        return math.nan if self.indices is None else float(self.indices.worst_cond_M)

    @property
    def max_force(self) -> float:
        return math.nan if self.physics is None else float(np.max(self.physics.pose_max_force))

    @property
    def first_frequency(self) -> float:
        return math.nan if self.physics is None else float(np.min(self.physics.first_frequency))

    def binding(self) -> list[str]:
        """The physical limits the optimum sits on (within ACTIVE_RTOL on the verify grid)."""
        active = []
        if self.leg_force_max_N is not None and self.max_force >= self.leg_force_max_N * (1 - ACTIVE_RTOL):
            active.append("force")
        if self.frequency_min_hz is not None and self.first_frequency <= self.frequency_min_hz * (1 + ACTIVE_RTOL):
            active.append("frequency")
        return active


def default_levels(config: RunConfig) -> tuple[list[float | None], list[float | None]]:
    """(leg-force levels N, frequency levels Hz): FORCE_FACTORS and FREQUENCY_FACTORS on the config's limits."""
    limits = config.physics_limits
    force = limits.leg_force_max_N
    frequency = limits.natural_frequency_min_hz
    forces = [None] if force is None else [None if f is None else round(f * force, 6) for f in FORCE_FACTORS]
    frequencies = (
        [None] if frequency is None else [None if f is None else round(f * frequency, 6) for f in FREQUENCY_FACTORS]
    )
    return forces, frequencies


def _silent(step: str) -> None:
    pass


def solve_point(config: RunConfig, force: float | None, frequency: float | None, extra_starts=()) -> LimitPoint:
    """The best verified optimum of COST at one pair of limits, from the config's named starts
    (all its starts when it names none) and `extra_starts` (Start)."""
    from ..nlp.workspace import WorkspaceSolver

    limited = replace(config, costs=(COST,), physics_limits=PhysicalLimits(force, frequency))
    solver = WorkspaceSolver.from_config(limited, COST)
    starts = list(config.initial_guesses or config.starts) + list(extra_starts)
    best, best_start, verified = None, None, 0
    for start in starts:
        result = solver.solve(np.asarray(start.design, dtype=float), start.name)
        if not result.success or result.verified_objective is None:
            continue
        verified += 1
        if best is None or result.verified_objective < best.verified_objective:
            best, best_start = result, start.name
    if best is None:
        return LimitPoint(force, frequency, len(starts), 0, None, None, None, None)
    design = design_vector(best.design)
    everything = np.unique(np.vstack([sample_offsets(config.workspace), verify_offsets(config.workspace)]), axis=0)
    indices = evaluate_over_poses(design, everything, config.three_points)
    physics = physics_over_poses(design, everything, config.physics)
    return LimitPoint(force, frequency, len(starts), verified, best_start, design, indices, physics)


def collect(
    config: RunConfig,
    forces: Sequence[float | None],
    frequencies: Sequence[float | None],
    say: Callable[[str], None] = _silent,
) -> list[LimitPoint]:
    """Every pair of limits, force-major; each pair also starts from the optimum of the pair
    before it in its frequency column (the next looser force limit)."""
    if config.physics is None:
        raise ConfigError(config.source or config.name, "physics", "the data-sheet section needs a `physics` block")
    if config.workspace is None:
        raise ConfigError(config.source or config.name, "workspace", "the data-sheet section needs a `workspace`")
    points: list[LimitPoint] = []
    previous: dict[int, LimitPoint] = {}
    for force in forces:
        for column, frequency in enumerate(frequencies):
            say(f"limits: |f_i| <= {_limit(force, 'N')}, first frequency >= {_limit(frequency, 'Hz')}")
            looser = previous.get(column)
            extra = () if looser is None or looser.design is None else (Start("looser optimum", tuple(looser.design)),)
            point = solve_point(config, force, frequency, extra)
            previous[column] = point
            points.append(point)
    return points


def _limit(value: float | None, unit: str) -> str:
    return "none" if value is None else f"{value:g} {unit}"


def _g(value: float, digits: int) -> str:
    return "n/a" if value is None or not math.isfinite(value) else f"{value:.{digits}g}"


def figure(points: Sequence[LimitPoint], path: Path) -> Path:
    """Best worst cond(M) and zp against the force limit, one line per frequency limit (PNG)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    forces = list(dict.fromkeys(p.leg_force_max_N for p in points))
    frequencies = list(dict.fromkeys(p.frequency_min_hz for p in points))
    labels = [_limit(f, "N") for f in forces]
    fig, axes = plt.subplots(1, 2, figsize=(9, 3.6))
    for frequency in frequencies:
        row = [next(p for p in points if p.leg_force_max_N == f and p.frequency_min_hz == frequency) for f in forces]
        label = f"first frequency >= {_limit(frequency, 'Hz')}"
        axes[0].plot(range(len(forces)), [p.worst_cond for p in row], marker="o", label=label)
        axes[1].plot(range(len(forces)), [np.nan if p.design is None else p.design[4] for p in row], marker="o")
    for axis, title in zip(axes, ("best worst cond(M)", "zp of the optimum (design units)")):
        axis.set_xticks(range(len(forces)), labels)
        axis.set_xlabel("max |f_i| limit")
        axis.set_title(title)
        axis.grid(alpha=0.3)
    axes[0].legend(fontsize=8)
    fig.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def render(
    config: RunConfig, points: Sequence[LimitPoint], figure_name: str | None = FIGURE, label: str | None = None
) -> list[str]:
    """Markdown lines of the section: the setting, one table row per pair of limits, what moves.
    label: how the config is named (default its name)."""
    physics = config.physics
    lines = [
        "## How the optimum moves when the force and frequency limits tighten",
        "",
        f"`{COST}` of `{label or config.name}` (payload {physics.mass_kg:g} kg, "
        f"{len(physics.load_cases)} load cases, the config's workspace and other limits) at every pair of a "
        "leg-force limit and a first-frequency limit (none: left out). Each pair is solved by the exchange method "
        "from the config's named starts and the optimum of the next looser force limit; its best verified design is "
        "re-evaluated over the samples and the verify grid (SVD of M, leg forces and eig(K, M_rb) there). "
        "Binding: the limit is met within a relative "
        f"{ACTIVE_RTOL:g} on the verify grid.",
        "",
        "| max \\|f_i\\| limit | first frequency limit | verified | best worst cond(M) | max \\|f_i\\| | "
        "first frequency | binding | " + " | ".join(DESIGN_NAMES) + " |",
        "|---|---|---|---|---|---|---|" + "---|" * len(DESIGN_NAMES),
    ]
    for p in points:
        design = ["n/a"] * len(DESIGN_NAMES) if p.design is None else [f"{v:.4f}" for v in p.design]
        lines.append(
            f"| {_limit(p.leg_force_max_N, 'N')} | {_limit(p.frequency_min_hz, 'Hz')} | {p.verified} of {p.solves} | "
            f"{_g(p.worst_cond, 5)} | {_g(p.max_force, 5)} N | {_g(p.first_frequency, 5)} Hz | "
            f"{', '.join(p.binding()) or 'none'} | " + " | ".join(design) + " |"
        )
    lines.append("")
    solved = [p for p in points if p.design is not None]
    if solved:
        loosest = solved[0]
        tightest = solved[-1]
        lines.append(
            f"From the loosest pair ({_limit(loosest.leg_force_max_N, 'N')}, {_limit(loosest.frequency_min_hz, 'Hz')}) "
            f"to the tightest ({_limit(tightest.leg_force_max_N, 'N')}, {_limit(tightest.frequency_min_hz, 'Hz')}) "
            f"the best worst cond(M) goes from {_g(loosest.worst_cond, 5)} to {_g(tightest.worst_cond, 5)}, "
            f"zp from {_g(loosest.design[4], 4)} to {_g(tightest.design[4], 4)} and a1 from "
            f"{_g(loosest.design[0], 4)} to {_g(tightest.design[0], 4)}."
        )
        lines.append("")
    if figure_name:
        lines += [f"![Best worst cond(M) and zp against the limits]({figure_name})", ""]
    return lines


def write_section(
    config_path: Path,
    out_dir: Path,
    forces: Sequence[float | None] | None = None,
    frequencies: Sequence[float | None] | None = None,
    say: Callable[[str], None] = _silent,
) -> tuple[Path, list[LimitPoint]]:
    """Solve every pair of limits of the config at `config_path` (default_levels when None), write
    out_dir/datasheet.md and its figure; return the section's path and the points."""
    config = one_run(load_config(config_path), "reproduce --datasheet")
    default_forces, default_frequencies = default_levels(config)
    forces = default_forces if forces is None else list(forces)
    frequencies = default_frequencies if frequencies is None else list(frequencies)
    points = collect(config, forces, frequencies, say)
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    say("figure")
    figure(points, out_dir / FIGURE)
    path = out_dir / SECTION
    header = [
        "# The data sheet's limits, tightened",
        "",
        f"Generated by `stewart-opt reproduce --datasheet {config_path} --out {out_dir}` from the toolbox's own "
        "computations; do not edit by hand.",
        "",
    ]
    path.write_text("\n".join(header + render(config, points, FIGURE, str(config_path))))
    return path, points
