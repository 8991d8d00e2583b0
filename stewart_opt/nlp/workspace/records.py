"""The record of a workspace solve: `WorkspaceSolveResult` (results.json's keys), built from a
verification, and the sums over the solves made for one start."""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace

import numpy as np

from ...model.design import design_dict
from ...model.json_numbers import strict
from ...model.workspace import offset_record
from ...model.workspace_physics import physics_over_poses
from ..solvers.solve import SolveResult
from .verification import Verified


@dataclass(frozen=True)
class WorkspaceSolveResult(SolveResult):
    """One exchange-method solve of a workspace cost from one start.

    fun / objective: the cost over the samples and the poses added by the exchange, by SVD;
    verified_objective: over the samples and the verify grid; constraint_violation: largest
    relative violation over samples and verify grid (0 when feasible); wall_time_s: every
    solve round and the pool checks that added poses; verify_time_s: the verification of every
    attempt, with the exchange's last pool check (the one that found no worse pose).
    """

    verified_objective: float | None = None
    worst_pose: dict[str, float] = field(default_factory=dict)
    exchange_rounds: int = 0
    constraint_violation: float | None = None
    verify_time_s: float = 0.0
    workspace: dict = field(default_factory=dict)
    exchange_poses: list[dict[str, float]] = field(default_factory=list)
    round_statuses: list[str] = field(default_factory=list)

    def __str__(self) -> str:
        return (
            f"{super().__str__()}; verified {self.verified_objective}, violation {self.constraint_violation}, "
            f"{self.exchange_rounds} exchange rounds"
        )

    def to_json(self) -> dict:
        """The results.json record: every key of SolveResult.to_json(), then the workspace keys."""
        return strict(
            super().to_json()
            | {
                "verified_objective": self.verified_objective,
                "worst_pose": self.worst_pose,
                "exchange_rounds": self.exchange_rounds,
                "constraint_violation": self.constraint_violation,
                "verify_time_s": self.verify_time_s,
                "workspace": self.workspace,
                "exchange_poses": self.exchange_poses,
                "round_statuses": self.round_statuses,
            }
        )


def physics_summary(physics, design, offsets) -> dict:
    """{"physics": the physical indices over the poses} when the run has `physics` (None: none), else {}."""
    if physics is None or not np.all(np.isfinite(design)):
        return {}
    return {"physics": physics_over_poses(design, offsets, physics).to_json()}


def workspace_record(
    check: Verified, cost_name: str, start, start_name: str, design, scale: float, physics, jacobian: str, *,
    status: str, iterations: int, wall_time_s: float, nlp_value, evaluations: dict, evaluation_time_s: float,
    rounds: int, added, statuses: list[str],
) -> WorkspaceSolveResult:  # fmt: skip
    """The record of one attempt ending at `design` (5,) from `start` (5,): `check`, its
    verification; scale: the design's scale back to the start's (design_start_scale); the
    solve's own numbers by keyword; added (k, 6): the poses the exchange added."""
    fun, verified = check.fun, check.verified
    return WorkspaceSolveResult(
        cost=cost_name,
        start=start_name,
        design=design_dict(design),
        objective=fun if math.isfinite(fun) else None,
        success=check.failure is None,
        failure=check.failure,
        status=status,
        message=check.message,
        iterations=iterations,
        wall_time_s=wall_time_s,
        nlp_objective=nlp_value,
        objective_mismatch=check.mismatch,
        indices=check.neutral,
        start_design=design_dict(start),
        design_start_scale=design_dict(design * scale),
        evaluations=evaluations,
        evaluation_time_s=evaluation_time_s,
        jacobian=jacobian,
        verified_objective=verified if math.isfinite(verified) else None,
        worst_pose=offset_record(check.poses[check.worst]),
        exchange_rounds=rounds,
        constraint_violation=check.violation,
        verify_time_s=check.verify_time_s,
        workspace=check.indices.to_json() | physics_summary(physics, design, check.poses),
        exchange_poses=[offset_record(row) for row in added],
        round_statuses=statuses,
    )


def summed(result: WorkspaceSolveResult, runs, **fields) -> WorkspaceSolveResult:
    """`result` with the iterations, wall, verify and evaluation times and evaluations of all
    `runs` (every solve made for it), and `fields`."""
    evaluations: dict[str, int] = {}
    for run in runs:
        for name, value in run.evaluations.items():
            evaluations[name] = evaluations.get(name, 0) + value
    return replace(
        result,
        iterations=sum(run.iterations for run in runs),
        wall_time_s=sum(run.wall_time_s for run in runs),
        verify_time_s=sum(run.verify_time_s for run in runs),  # the failed runs' too
        evaluation_time_s=sum(run.evaluation_time_s for run in runs),
        evaluations=evaluations,
        **fields,
    )


def counted(result: WorkspaceSolveResult, runs, start) -> WorkspaceSolveResult:
    """`result` with the sums of all `runs`, their attempts, and the start's design."""
    return summed(result, runs, attempts=sum(run.attempts for run in runs), start_design=design_dict(start))
