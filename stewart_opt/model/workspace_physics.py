"""The physical indices of a design over many poses: leg forces, first natural frequency, stiffness.

The verification path of the physical costs and constraints: the model's Function mapped over
the poses, then numpy (batched solves and eigenvalues), independently of any NLP form.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .json_numbers import strict
from .physics import Physics, indices_from_outputs, semi_regular_physics
from .workspace import absolute_pose, offset_record
from .workspace_indices import evaluate_mapped


@dataclass(frozen=True)
class WorkspacePhysics:
    """Per-pose physical indices of one design over N offsets (rows [dx, dy, dz, roll, pitch, yaw]).

    leg_forces_N (N, C, 6): per pose, load case (0: the weight alone) and leg, N; frequencies_hz
    (N, 6) ascending; translational_stiffness_N_per_m (N, 3): 1 / (K^-1)_ii along x, y, z;
    singular (N,): J singular at the pose (forces inf, first frequency 0 Hz; model/physics.py).
    """

    offsets: np.ndarray
    leg_forces_N: np.ndarray
    frequencies_hz: np.ndarray
    translational_stiffness_N_per_m: np.ndarray
    singular: np.ndarray | None = None

    @property
    def pose_max_force(self) -> np.ndarray:
        """(N,) the largest |f_i| over the legs and load cases at each pose, N."""
        return np.max(np.abs(self.leg_forces_N), axis=(1, 2))

    @property
    def first_frequency(self) -> np.ndarray:
        """(N,) the lowest natural frequency at each pose, Hz (nan counts as 0)."""
        return np.nan_to_num(self.frequencies_hz[:, 0], nan=0.0)

    def worst_leg_force(self) -> dict:
        """The largest |f_i|: value (N), offset, load case (0: weight alone) and leg (1..6)."""
        flat = int(np.argmax(np.abs(self.leg_forces_N)))
        pose, case, leg = np.unravel_index(flat, self.leg_forces_N.shape)
        return {
            "value_N": float(np.abs(self.leg_forces_N[pose, case, leg])),
            "signed_N": float(self.leg_forces_N[pose, case, leg]),
            "offset": offset_record(self.offsets[pose]),
            "load_case": int(case),
            "leg": int(leg) + 1,
        }

    def lowest_first_frequency(self) -> dict:
        """The least first natural frequency over the poses: value (Hz) and offset."""
        pose = int(np.argmin(self.first_frequency))
        return {
            "value_hz": float(self.first_frequency[pose]),
            "offset": offset_record(self.offsets[pose]),
            "singular": bool(self.singular is not None and self.singular[pose]),
        }

    def singular_offsets(self) -> np.ndarray:
        """(S, 6) the offsets where J is singular (a result: forces unbounded there)."""
        return self.offsets[np.zeros(len(self.offsets), bool) if self.singular is None else self.singular]

    def least_stiffness(self) -> dict:
        """Per axis x, y, z the least translational stiffness (N/m) over the poses and its offset."""
        result = {}
        for column, axis in enumerate("xyz"):
            pose = int(np.argmin(self.translational_stiffness_N_per_m[:, column]))
            value = float(self.translational_stiffness_N_per_m[pose, column])
            result[axis] = {"value_N_per_m": value, "offset": offset_record(self.offsets[pose])}
        return result

    def summary(self) -> dict:
        """poses, worst_leg_force, lowest_first_frequency, least_stiffness, singular_poses (a count);
        a singular pose's force stays inf."""
        return {
            "poses": len(self.offsets),
            "worst_leg_force": self.worst_leg_force(),
            "lowest_first_frequency": self.lowest_first_frequency(),
            "least_stiffness": self.least_stiffness(),
            "singular_poses": int(len(self.singular_offsets())),
        }

    def to_json(self) -> dict:
        """`summary` as a JSON-safe dict (json_numbers.strict): infinite values (a singular pose)
        null, named under non_finite."""
        return strict(self.summary())


def physics_over_poses(design, offsets, physics: Physics) -> WorkspacePhysics:
    """Physical indices of a semi-regular design (5,) at offsets (N, 6) from its neutral pose."""
    design = np.asarray(design, dtype=float)
    offsets = np.asarray(offsets, dtype=float).reshape(-1, 6)
    poses = absolute_pose(design[4], offsets)
    arguments = {"design": design, "pose": poses[:, :, None], "wrench": np.zeros(6)} | physics.parameters()
    arguments = {name: np.asarray(value, dtype=float) for name, value in arguments.items()}
    out = evaluate_mapped(semi_regular_physics(), arguments, len(offsets))
    stacks = indices_from_outputs(out, physics)
    return WorkspacePhysics(
        offsets, stacks["leg_forces"], stacks["frequencies"], stacks["translational_stiffness"], stacks["singular"]
    )
