"""The design NLPs: cost registry, smooth PSD reformulations, problem builder, IPOPT wrapper.

Imports only from `stewart_opt.model`.
"""

from .costs import COSTS, get_cost
from .problem import DesignProblem, Gauge, Variable, build_problem
from .solve import Solver, SolveResult

__all__ = ["COSTS", "DesignProblem", "Gauge", "SolveResult", "Solver", "Variable", "build_problem", "get_cost"]
