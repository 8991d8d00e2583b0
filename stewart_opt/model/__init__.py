"""The kinematic model: geometry, poses, legs, the three points, M and J as CasADi Functions.

Depends on nothing else in stewart_opt.
"""

from .design import DESIGN_NAMES, design_dict, design_vector, hexagon_radius
from .functions import general_model, neutral_jacobian, semi_regular_model
from .indices import Indices, evaluate_design, evaluate_general
from .physics import Physics, PosePhysics, evaluate_design_physics, evaluate_physics
from .three_points import ThreePoints
from .workspace import Workspace, absolute_pose, grid_offsets, sample_offsets, verify_offsets
from .workspace_indices import WorkspaceIndices, evaluate_over_poses
from .workspace_physics import WorkspacePhysics, physics_over_poses

__all__ = [
    "DESIGN_NAMES",
    "Indices",
    "Physics",
    "PosePhysics",
    "ThreePoints",
    "Workspace",
    "WorkspaceIndices",
    "WorkspacePhysics",
    "absolute_pose",
    "design_dict",
    "design_vector",
    "evaluate_design",
    "evaluate_design_physics",
    "evaluate_general",
    "evaluate_over_poses",
    "evaluate_physics",
    "general_model",
    "grid_offsets",
    "hexagon_radius",
    "neutral_jacobian",
    "physics_over_poses",
    "sample_offsets",
    "semi_regular_model",
    "verify_offsets",
]
