"""The kinematic model: geometry, poses, legs, the three points, M and J as CasADi Functions.

Depends on nothing else in stewart_opt.
"""

from .design import DESIGN_NAMES, design_dict, design_vector, hexagon_radius
from .functions import general_model, neutral_jacobian, semi_regular_model
from .indices import Indices, evaluate_design, evaluate_general
from .three_points import ThreePoints

__all__ = [
    "DESIGN_NAMES",
    "Indices",
    "ThreePoints",
    "design_dict",
    "design_vector",
    "evaluate_design",
    "evaluate_general",
    "general_model",
    "hexagon_radius",
    "neutral_jacobian",
    "semi_regular_model",
]
