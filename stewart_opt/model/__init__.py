"""The kinematic model: geometry, poses, legs, the three points, M and J as CasADi Functions.

Depends on nothing else in stewart_opt.
"""

from .design import DESIGN_NAMES, design_dict, design_vector, hexagon_radius
from .functions import general_model, neutral_jacobian, semi_regular_model
from .indices import Indices, evaluate_design, evaluate_general
from .three_points import ThreePoints
from .workspace import Workspace, absolute_pose, grid_offsets, sample_offsets, verify_offsets
from .workspace_indices import WorkspaceIndices, evaluate_over_poses

__all__ = [
    "DESIGN_NAMES",
    "Indices",
    "ThreePoints",
    "Workspace",
    "WorkspaceIndices",
    "absolute_pose",
    "design_dict",
    "design_vector",
    "evaluate_design",
    "evaluate_general",
    "evaluate_over_poses",
    "general_model",
    "grid_offsets",
    "hexagon_radius",
    "neutral_jacobian",
    "sample_offsets",
    "semi_regular_model",
    "verify_offsets",
]
