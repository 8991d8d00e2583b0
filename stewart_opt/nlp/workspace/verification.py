"""The verification of a workspace solve: the design re-evaluated by SVD (or by the physics model)
over the samples, the poses the exchange added and the verify grid, and why it is not a success."""

from __future__ import annotations

import math
import time
from dataclasses import dataclass

import numpy as np

from ...model.design import hexagon_radius
from ...model.functions import semi_regular_model
from ...model.indices import SINGULAR_RTOL, Indices, evaluate_design
from ...model.three_points import ThreePoints
from ...model.workspace import offset_record
from ...model.workspace_indices import BLOCK, WorkspaceIndices, evaluate_over_poses
from ..costs.registry import declared
from ..costs.workspace_costs import WorkspaceCost
from ..formulations.pose_constraints import WorkspaceLimits, violations
from ..formulations.pose_sets import unique_rows
from ..solvers.solve import CONVERGED_STATUSES, MISMATCH_RTOL, failure_reason

#: Largest verified constraint violation of a successful result.
VIOLATION_TOL = 1e-6


def workspace_failure(
    status: str, message: str, fun, nlp_value, mismatch: bool, violation: float, verified_by: str = "the SVD value",
    singular: str | None = None,
) -> str | None:  # fmt: skip
    """Why an exchange-method solve is not a verified success, or None when it is one: the
    neutral solve's reasons (solve.failure_reason; a singular pose makes cond(M) infinite), a
    design singular at a verified pose (singular: where, or None), which a cost finite there
    (the conditioning index, sigma_min, a frequency) would otherwise count as an optimum, then a
    constraint violated on the samples or the verify grid."""
    if status == "Invalid_Start":
        return f"the NLP cannot start here: {message or 'no reason given'}"
    if singular is not None and status in CONVERGED_STATUSES:
        return f"singular design: {singular}"
    reason = failure_reason(status, fun, nlp_value, mismatch, verified_by=verified_by)
    if reason is None and not violation <= VIOLATION_TOL:
        return f"a constraint is violated by {violation:.3g} (relative) on the samples or the verify grid"
    return reason


def singular_at(indices) -> str | None:
    """Where M is singular among the verified poses (WorkspaceIndices: cond inf), or None."""
    rows = np.flatnonzero(~np.isfinite(indices.cond_M))
    if not len(rows):
        return None
    pose = ", ".join(f"{name} {value:.6g}" for name, value in offset_record(indices.offsets_rad[rows[0]]).items())
    return f"M is singular at {len(rows)} of the {len(indices.cond_M)} verified poses, first at ({pose})"


def objective_mismatch(nlp_value: float | None, fun: float) -> bool:
    """Whether the NLP's value and the verified one differ by more than MISMATCH_RTOL (relative)."""
    return bool(
        nlp_value is not None and math.isfinite(fun) and abs(nlp_value - fun) > MISMATCH_RTOL * max(abs(fun), 1e-300)
    )


def pose_values(design, offsets, three_points: ThreePoints, jacobian: str, length: float | None):
    """(cond (N,), sigma_min (N,)) of M (or J) by SVD at offsets (N, 6); cond inf where singular.

    J uses the characteristic length `length`, default the platform circumradius.
    """
    design = np.asarray(design, dtype=float)
    if jacobian == "M":
        indices = evaluate_over_poses(design, offsets, three_points)
        return indices.cond_M, indices.min_sigma_M
    if length is None:
        length = hexagon_radius(design[2], design[3])
    poses = np.asarray(offsets, dtype=float) + np.array([0, 0, design[4], 0, 0, 0])
    sigma = np.zeros((len(poses), 6))
    # block by block, as evaluate_over_poses: memory bounded whatever the number of poses
    for start in range(0, len(poses), BLOCK):
        block = poses[start : start + BLOCK]
        out = semi_regular_model(three_points).map(len(block))(design=design, pose=block.T, length=length)
        matrices = np.array(out["J"]).reshape(6, len(block), 6).transpose(1, 0, 2)
        finite = np.all(np.isfinite(matrices), axis=(1, 2))
        sigma[start : start + len(block)][finite] = np.linalg.svd(matrices[finite], compute_uv=False)
    with np.errstate(divide="ignore", invalid="ignore"):
        cond = np.where(sigma[:, -1] > SINGULAR_RTOL * sigma[:, 0], sigma[:, 0] / sigma[:, -1], math.inf)
    return cond, sigma[:, -1]


@dataclass(frozen=True)
class Verified:
    """A design verified: fun, the cost over the samples and the added poses; verified, over those
    and the verify grid (`poses`, (n, 6)); violation, the largest relative constraint violation
    there; worst, the row of `poses` where the cost is worst; indices, the SVD indices over
    `poses`; neutral, those at the neutral pose; verify_time_s, the re-evaluation's time (s)."""

    fun: float
    verified: float
    violation: float
    worst: int
    poses: np.ndarray
    indices: WorkspaceIndices
    neutral: Indices
    mismatch: bool
    message: str
    failure: str | None
    verify_time_s: float


class Verifier:
    """The numbers of one workspace cost at a design: per-pose values by SVD (or the physics model),
    the constraints' indices, and the verification of a solve's end."""

    def __init__(
        self, cost: WorkspaceCost, limits: WorkspaceLimits, imposed: WorkspaceLimits, samples: np.ndarray,
        verify: np.ndarray, three_points: ThreePoints, jacobian: str, length: float | None,
    ):  # fmt: skip
        # limits: every limit the result must meet; imposed: those the NLP has as rows
        self.cost, self.limits, self.imposed = cost, limits, imposed
        # a cost on the physical indices: its own per-pose values from the physics model, not the SVD's
        declaration = declared(cost.name)
        self.physical, self.rejects_singular = declaration.physical, declaration.rejects_singular
        self.samples, self.verify = samples, verify
        self.three_points, self.jacobian, self.length = three_points, jacobian, length

    def indices(self, design, offsets, full: bool = False) -> WorkspaceIndices:
        # the rounds need the leg clearance only when it is imposed (it is most of the cost)
        clearance = full or bool(self.limits.pose.leg_clearance)
        return evaluate_over_poses(design, offsets, self.three_points, self.length, clearance)

    def cost_values(self, design, offsets) -> tuple[np.ndarray, np.ndarray]:
        """(cond, sigma_min) per pose at offsets (N, 6), or a physical cost's own per-pose values."""
        if self.physical:
            return self.cost.pose_values(design, offsets, self.limits.physics)
        return pose_values(design, offsets, self.three_points, self.jacobian, self.length)

    def evaluate(self, design, offsets) -> tuple[tuple[np.ndarray, np.ndarray], WorkspaceIndices | None]:
        """(cond, sigma_min) per pose and the constraints' indices (None without pose
        constraints) at offsets (N, 6), from one SVD of M over them where it serves both."""
        from_svd = self.jacobian == "M" and not self.physical
        indices = self.indices(design, offsets) if self.imposed.per_pose or from_svd else None
        if from_svd:
            return (indices.cond_M, indices.min_sigma_M), indices if self.imposed.per_pose else None
        return self.cost_values(design, offsets), indices

    def check(self, design, added, status: str, message: str, nlp_value, checked_s: float = 0.0) -> Verified:
        """`design` (5,) verified over the samples, the `added` poses (k, 6) and the verify grid;
        checked_s: time of a verification already made (the exchange's last pool check), added
        to verify_time_s."""
        cost, limits = self.cost, self.limits
        began = time.perf_counter()
        objective_set = unique_rows(self.samples, added) if cost.worst_case else self.samples
        fun = cost.value(*self.cost_values(design, objective_set))
        everything = unique_rows(self.samples, added, self.verify)
        indices = self.indices(design, everything, full=True)
        if self.jacobian == "M" and not self.physical:
            verified_values = indices.cond_M, indices.min_sigma_M
        else:
            verified_values = self.cost_values(design, everything)
        verified = cost.value(*verified_values)
        design_violation, pose_violation = violations(limits, indices, design=design)
        violation = max(0.0, design_violation, float(np.max(pose_violation)))
        if cost.worst_case:
            per_pose = cost.pose_value(*verified_values)
            worst = int(np.argmax(per_pose) if cost.sense == "minimise" else np.argmin(per_pose))
        else:
            worst = int(np.argmax(verified_values[0]))
        verify_time = time.perf_counter() - began + checked_s
        neutral = evaluate_design(design, self.three_points, length=self.length)
        mismatch = objective_mismatch(nlp_value, fun)
        if not message:
            message = neutral.reason or ""
        # a physical cost is re-evaluated by the physics model (model/workspace_physics.py), not by an SVD of M
        verified_by = "the physics model's value" if self.physical else "the SVD value"
        singular = singular_at(indices) if self.rejects_singular else None
        failure = workspace_failure(status, message, fun, nlp_value, mismatch, violation, verified_by, singular)
        return Verified(
            fun, verified, violation, worst, everything, indices, neutral, mismatch, message, failure, verify_time
        )
