"""stewart_opt: optimal design of 6-DOF parallel manipulators with the three-point Jacobian M."""

from .config import RunConfig, load_config, parse_config
from .costs import COSTS, get_cost
from .design import DESIGN_NAMES, design_dict, design_vector, hexagon_radius
from .errors import ConfigError
from .indices import Indices, evaluate_design, evaluate_general
from .model import general_model, neutral_jacobian, semi_regular_model
from .multistart import run
from .plot import draw_top_view, top_views
from .problem import DesignProblem, Gauge, Variable, build_problem
from .solve import Solver, SolveResult
from .three_points import ThreePoints

__all__ = [
    "COSTS",
    "DESIGN_NAMES",
    "ConfigError",
    "DesignProblem",
    "Gauge",
    "Indices",
    "RunConfig",
    "SolveResult",
    "Solver",
    "ThreePoints",
    "Variable",
    "build_problem",
    "design_dict",
    "design_vector",
    "evaluate_design",
    "evaluate_general",
    "general_model",
    "get_cost",
    "hexagon_radius",
    "load_config",
    "neutral_jacobian",
    "parse_config",
    "run",
    "semi_regular_model",
    "draw_top_view",
    "top_views",
]
