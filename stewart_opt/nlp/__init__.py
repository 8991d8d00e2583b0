"""The design NLPs, one sub-package per kind of thing they hold (each lower one imported by the later ones):

- `compiled.py`, `cache_trust.py`: compiled CasADi functions and the rule for loading a cached library.
- `formulations/`: how rows are written: PSD and factorisation rows, extreme-eigenvalue rows, pose and physical
  constraints, sets of poses.
- `costs/`: the cost registries (neutral, workspace, physical), each cost's value and NLP forms.
- `problems/`: the builders, `build_problem` -> `DesignProblem`, `build_workspace_problem` -> `WorkspaceProblem`.
- `solvers/`: `Solver` and `SolveResult` (IPOPT, SLSQP, verified by SVD), IPOPT's options, `solve_many`.
- `active/`: the numpy active-rows engine: arrays with exact gradients, `ActiveNLP`, SLSQP's exchange, the
  elastic phase.
- `workspace/`: `WorkspaceSolver` (the exchange method) split into its attempt policy, verification and
  records; the sensitivity of an optimum to its limits.

Inside nlp/ a module imports names from the module that defines them; other layers import them from the
sub-packages. Imports only from `stewart_opt.model`.
"""

from ..model.limits import PhysicalLimits, PoseLimits
from .costs import physics_costs  # noqa: F401  (registers the costs on the physical indices)
from .costs.neutral_costs import COSTS, get_cost
from .costs.workspace_costs import WORKSPACE_COSTS
from .formulations.pose_constraints import WorkspaceLimits
from .problems.problem import DesignProblem, Gauge, Variable, build_problem
from .problems.workspace_problem import WorkspaceProblem, build_workspace_problem
from .solvers.solve import Solver, SolveResult
from .workspace.records import WorkspaceSolveResult
from .workspace.solver import WorkspaceSolver

__all__ = [
    "COSTS",
    "WORKSPACE_COSTS",
    "DesignProblem",
    "Gauge",
    "PhysicalLimits",
    "PoseLimits",
    "SolveResult",
    "Solver",
    "Variable",
    "WorkspaceProblem",
    "WorkspaceSolveResult",
    "WorkspaceLimits",
    "WorkspaceSolver",
    "build_problem",
    "build_workspace_problem",
    "get_cost",
]
