"""DIR/solves.jsonl of a sweep: one solve record a line, stamped with the sweep's fingerprint,
and what a resumed sweep keeps of it.

A resumed sweep keeps a line only if it is a whole record this toolbox wrote for this sweep:
the fingerprint, a grid point of the sweep with that point's values, one of its costs and
starts, a finite design within the point's bounds, and, for a success, the value the SVD gives
again at that design (the objective; for a workspace cost also the verified value over the
samples and the verify grid, and the constraints). Lines that fail are skipped and counted; a
success the SVD does not confirm is solved again, so that no edited or foreign value enters a
table.
"""

from __future__ import annotations

import json
import math
import os
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ...model.design import DESIGN_NAMES
from ...model.indices import evaluate_design
from ...model.workspace import sample_offsets, verify_offsets
from ...model.workspace_indices import evaluate_over_poses
from ...nlp.costs import COSTS, get_workspace_cost
from ...nlp.formulations import WorkspaceLimits, unique_rows, violations
from ...nlp.workspace import VIOLATION_TOL, pose_values
from .run_records import FILE_MODE, repair_torn_line, valid_record

SOLVES_LOG = "solves.jsonl"
#: Relative agreement asked of a resumed success's value with its SVD recomputation (the same
#: computation gives the same value up to the order of a mean over poses).
RECHECK_RTOL = 1e-9


def solve_key(record: dict) -> tuple[int, str, str]:
    """Identity of a solve in a sweep: (grid point, cost, start name)."""
    return int(record["point"]), record["cost"], record["start"]


class SolvesLog:
    """Appends each finished solve to DIR/solves.jsonl, flushed and synced, stamped with the
    sweep's fingerprint; a torn last line is cut first."""

    def __init__(self, path: Path, fingerprint: str, fresh: bool):
        if not fresh:
            repair_torn_line(path)  # a kill mid-write left half a line: the next record starts clean
        self.fingerprint = fingerprint
        # unbuffered: a write that fails (a full disk) leaves nothing behind for close() to fail on
        self._file = open(path, "wb" if fresh else "ab", buffering=0)
        os.chmod(path, FILE_MODE)

    def append(self, record: dict) -> None:
        """Write one record; it is stamped (in place) with the fingerprint first."""
        record["fingerprint"] = self.fingerprint
        data = memoryview((json.dumps(record, allow_nan=False) + "\n").encode())
        while data:
            data = data[self._file.write(data) :]
        os.fsync(self._file.fileno())

    def close(self) -> None:
        self._file.close()


def read_lines(out_dir: Path) -> tuple[list, int]:
    """(the JSON values of DIR/solves.jsonl's lines, count of non-empty lines that are not JSON)."""
    path = Path(out_dir) / SOLVES_LOG
    if not path.exists():
        return [], 0
    values, broken = [], 0
    with open(path, errors="replace") as file:
        for line in file:
            if not line.strip():
                continue
            try:
                values.append(json.loads(line))
            except ValueError:
                broken += 1
    return values, broken


def logged_fingerprint(out_dir: Path) -> str | None:
    """The fingerprint of the first line of DIR/solves.jsonl that has one, or None."""
    values, _ = read_lines(out_dir)
    for value in values:
        if isinstance(value, dict) and isinstance(value.get("fingerprint"), str):
            return value["fingerprint"]
    return None


@dataclass(frozen=True)
class Resumed:
    """What a resumed sweep keeps of DIR/solves.jsonl."""

    records: list[dict]  # valid and confirmed records of this sweep, one per task
    invalid: int  # lines skipped: not JSON, not a record, another sweep's, another task's
    refuted: int  # successes whose value the SVD does not give again (solved again)


def resumable(sweep, out_dir: Path) -> Resumed:
    """The records of DIR/solves.jsonl a resumed `sweep` keeps (the last one of each task)."""
    values, broken = read_lines(out_dir)
    fingerprint = sweep.fingerprint()
    points = {p.index: p for p in sweep.points}
    grids = {p.index: _canonical(p.values) for p in sweep.points}
    starts = {p.index: {s.name for s in p.config.starts} for p in sweep.points}
    kept: dict[tuple, dict] = {}
    invalid, refuted = broken, 0
    for value in values:
        if not valid_record(value, fingerprint):
            invalid += 1
            continue
        point = value.get("point")
        if isinstance(point, bool) or not isinstance(point, int) or point not in points:
            invalid += 1
            continue
        config = points[point].config
        if (
            value["cost"] not in config.costs
            or value["start"] not in starts[point]
            or _canonical(value.get("grid")) != grids[point]
            or not within_bounds(value["design"], config)
        ):
            invalid += 1
            continue
        if value["success"] and not confirmed(value, config):
            refuted += 1
            continue
        kept[(point, value["cost"], value["start"])] = value
    return Resumed(list(kept.values()), invalid, refuted)


def _canonical(values) -> str:
    return json.dumps(values, sort_keys=True, default=str)


def within_bounds(design: dict, config) -> bool:
    """Whether every design variable lies within the config's bounds (to 1e-12 relative)."""
    for name in DESIGN_NAMES:
        variable = config.variables[name]
        slack = 1e-12 * max(1.0, abs(variable.lower), abs(variable.upper) if math.isfinite(variable.upper) else 1.0)
        if not variable.lower - slack <= design[name] <= variable.upper + slack:
            return False
    return True


def _close(value, expected) -> bool:
    if isinstance(value, bool) or not isinstance(value, (int, float)) or expected is None:
        return False
    if not (math.isfinite(value) and math.isfinite(expected)):
        return False
    return abs(value - expected) <= RECHECK_RTOL * max(abs(expected), 1e-300)


def confirmed(record: dict, config) -> bool:
    """Whether the SVD gives a success record's values again at its design (see the module)."""
    design = np.array([record["design"][n] for n in DESIGN_NAMES])
    try:
        if record["cost"] in COSTS:
            # the neutral-pose NLPs of a sweep are on M (multistart builds them so)
            indices = evaluate_design(design, config.three_points)
            if indices.singular or indices.sigma_M is None:
                return False
            return _close(record["objective"], COSTS[record["cost"]].value(indices.sigma_M))
        return _workspace_confirmed(record, config, design)
    except (ValueError, FloatingPointError, OverflowError, np.linalg.LinAlgError):
        return False


def _workspace_confirmed(record: dict, config, design: np.ndarray) -> bool:
    cost = get_workspace_cost(record["cost"])
    samples, verify = sample_offsets(config.workspace), verify_offsets(config.workspace)
    everything = unique_rows(samples, verify)
    values = pose_values(design, everything, config.three_points, config.jacobian, config.length)
    if not _close(record.get("verified_objective"), cost.value(*values)):
        return False
    if not cost.worst_case:
        # the objective of a mean is over the samples alone
        sampled = pose_values(design, samples, config.three_points, config.jacobian, config.length)
        if not _close(record["objective"], cost.value(*sampled)):
            return False
    else:
        # a worst case over the samples and the poses added to them: no worse than the verified value
        sign = 1.0 if cost.sense == "minimise" else -1.0
        verified = record["verified_objective"]
        if sign * (record["objective"] - verified) > RECHECK_RTOL * max(abs(verified), 1e-300):
            return False
    indices = evaluate_over_poses(design, everything, config.three_points, config.length)
    design_violation, pose_violation = violations(WorkspaceLimits.of(config.constraints), indices)
    return max(0.0, design_violation, float(np.max(pose_violation))) <= VIOLATION_TOL
