"""An actuator catalogue (the `actuators` key): the config designed once per actuator, and the
best feasible actuator.

Each actuator's run is an ordinary run (study/execution/multistart.py) into its own folder out_dir/<name>/;
the table lands in out_dir/catalogue.json. The table judges the config's first cost: an actuator
is feasible when that cost has a verified success (study/analysis/summary.py), and the best feasible one
has the best verified value of those (ties: the first in the catalogue). Of an actuator without
one, the limit that fails is found by running it again (in memory) without each of its limits in
turn: the leg lengths, then its force; the first whose absence gives a verified success is named.
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from pathlib import Path

import numpy as np

from ...model.design import design_vector
from ...model.workspace import sample_offsets, verify_offsets
from ...model.workspace_indices import evaluate_over_poses
from ...model.workspace_physics import physics_over_poses
from ..analysis.summary import summarise
from ..config.run_config import RunConfig
from ..records.run_records import better, write_json_atomic
from .multistart import RunOutcome, run

CATALOGUE_FILE = "catalogue.json"
#: A limit binds when the best design's index over the samples and the verify grid is within
#: this (relative) of it.
BINDING_RTOL = 1e-4


@dataclass(frozen=True)
class CatalogueRow:
    """One actuator's result: value, the verified value of the cost at its best design (None: no
    verified success); binding, the limits that design sits on; failure, why no start succeeded
    (the most common failure, naming the limit that fails when one does)."""

    actuator: str
    value: float | None
    binding: tuple[str, ...]
    failure: str | None
    solves: int
    succeeded: int

    @property
    def feasible(self) -> bool:
        return self.value is not None

    def to_dict(self) -> dict:
        return {
            "actuator": self.actuator,
            "feasible": self.feasible,
            "value": self.value,
            "binding": list(self.binding),
            "failure": self.failure,
            "solves": self.solves,
            "succeeded": self.succeeded,
        }


@dataclass(frozen=True)
class CatalogueOutcome:
    """The table (one row per actuator run, in catalogue order), the best feasible actuator's name
    (None: none is feasible) and the runs; interrupted: a signal ended a run (the later actuators
    were not run)."""

    cost: str
    rows: tuple[CatalogueRow, ...]
    best: str | None
    interrupted: bool
    outcomes: tuple[RunOutcome, ...]

    def to_dict(self) -> dict:
        return {
            "cost": self.cost,
            "best": self.best,
            "interrupted": self.interrupted,
            "actuators": [row.to_dict() for row in self.rows],
        }


def binding_limits(variant: RunConfig, design) -> tuple[str, ...]:
    """The limits of `variant` (one actuator's config) that `design` sits on over the samples and
    the verify grid: retracted / extended length, leg_force_N, natural_frequency_hz."""
    workspace, vector = variant.workspace, design_vector(design)
    offsets = np.vstack([sample_offsets(workspace), verify_offsets(workspace)])
    binding = []
    if variant.constraints.leg_length is not None:
        legs = evaluate_over_poses(vector, offsets, variant.three_points, clearance=False).leg_lengths
        low, high = variant.constraints.leg_length
        if legs.min() <= low * (1 + BINDING_RTOL):
            binding.append("retracted length")
        if legs.max() >= high * (1 - BINDING_RTOL):
            binding.append("extended length")
    limits = variant.physics_limits
    if variant.physics is not None and limits.active():
        physics = physics_over_poses(vector, offsets, variant.physics)
        force, frequency = limits.leg_force_max_N, limits.natural_frequency_min_hz
        if force is not None and physics.pose_max_force.max() >= force * (1 - BINDING_RTOL):
            binding.append("leg_force_N")
        if frequency is not None and physics.first_frequency.min() <= frequency * (1 + BINDING_RTOL):
            binding.append("natural_frequency_hz")
    return tuple(binding)


def _relaxed(variant: RunConfig):
    """(what, the variant without it) for each of the actuator's limits it imposes."""
    actuator = variant.actuator
    lengths = f"the actuator's leg lengths [{actuator.length_m[0]:g}, {actuator.length_m[1]:g}] m"
    yield lengths, replace(variant, constraints=replace(variant.constraints, leg_length=None))
    limits = variant.physics_limits
    if actuator.force_N is not None and limits.leg_force_max_N == actuator.force_N:
        yield (
            f"the actuator's force {actuator.force_N:g} N",
            replace(variant, physics_limits=replace(limits, leg_force_max_N=None)),
        )


def failing_limit(variant: RunConfig, cost: str, **options) -> str | None:
    """The actuator's limit without which `variant` has a verified success of `cost` (runs in
    memory; options: multistart.run's workers, scheduler), None when no single one is."""
    for what, relaxed in _relaxed(variant):
        (summary,) = summarise(run(relaxed, None, progress=False, **options).records, [cost])
        if summary.best is not None:
            return f"{what} cannot hold (without this limit a start succeeds)"
    return None


def catalogue_row(variant: RunConfig, cost: str, records: list[dict], probe: bool = True, **options) -> CatalogueRow:
    """The row of one actuator's run from its records (probe: look for the failing limit,
    options: for `failing_limit`)."""
    (summary,) = summarise(records, [cost])
    name = variant.actuator.name
    if summary.best is None:
        found = failing_limit(variant, cost, **options) if probe else None
        failure = found or next(iter(summary.failures), None)
        return CatalogueRow(name, None, (), failure, summary.solves, summary.succeeded)
    value = summary.verified if summary.verified is not None else summary.best["objective"]
    binding = binding_limits(variant, summary.best["design"])
    return CatalogueRow(name, float(value), binding, None, summary.solves, summary.succeeded)


def best_actuator(rows, cost: str) -> str | None:
    """The feasible row with the best value (the first of equal ones), by name; None: none feasible."""
    best = None
    for row in rows:
        if row.feasible and (best is None or better(cost, row.value, best.value)):
            best = row
    return None if best is None else best.actuator


def run_catalogue(config: RunConfig, out_dir: Path | None = None, **options) -> CatalogueOutcome:
    """Run `config.catalogue` one actuator after the other (options: those of multistart.run), each
    into out_dir/<actuator name>/, and write the table to out_dir/catalogue.json (out_dir None:
    nothing is written). A signal ends the catalogue after the run it interrupted."""
    if not config.catalogue:
        raise ValueError("the config has no actuators catalogue")
    cost = config.costs[0]
    rows, outcomes, interrupted = [], [], False
    for variant in config.catalogue:
        folder = None if out_dir is None else Path(out_dir) / variant.actuator.name
        outcome = run(variant, folder, **options)
        outcomes.append(outcome)
        if outcome.interrupted:
            interrupted = True
            rows.append(catalogue_row(variant, cost, outcome.records, probe=False))
            break
        probe = {key: options[key] for key in ("workers", "scheduler") if key in options}
        rows.append(catalogue_row(variant, cost, outcome.records, **probe))
    result = CatalogueOutcome(cost, tuple(rows), best_actuator(rows, cost), interrupted, tuple(outcomes))
    if out_dir is not None:
        write_json_atomic(Path(out_dir) / CATALOGUE_FILE, result.to_dict())
    return result
