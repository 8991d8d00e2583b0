"""The design NLPs: cost registry, smooth PSD reformulations, problem builder, IPOPT and SLSQP wrappers.

Imports only from `stewart_opt.model`.
"""

from .costs import physics_costs  # noqa: F401  (registers the costs on the physical indices)
from .costs.neutral_costs import COSTS, get_cost
from .costs.workspace_costs import WORKSPACE_COSTS
from .exchange import WorkspaceSolver, WorkspaceSolveResult
from .formulations.pose_constraints import PoseLimits
from .problems.problem import DesignProblem, Gauge, Variable, build_problem
from .problems.workspace_problem import WorkspaceProblem, build_workspace_problem
from .solvers.solve import Solver, SolveResult

__all__ = [
    "COSTS",
    "WORKSPACE_COSTS",
    "DesignProblem",
    "Gauge",
    "PoseLimits",
    "SolveResult",
    "Solver",
    "Variable",
    "WorkspaceProblem",
    "WorkspaceSolveResult",
    "WorkspaceSolver",
    "build_problem",
    "build_workspace_problem",
    "get_cost",
]
