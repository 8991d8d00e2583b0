"""Workspace solves by the exchange method, and what relaxing a limit of their optimum buys.

- `attempts.py`: the attempt policy: the (form, solver) attempts in order (`attempts_for`), the statuses that end
  them, the relaxed-first phase under leg-force or frequency limits, a physical cost's own limit left out.
- `verification.py`: the design re-evaluated by SVD (or the physics model) on the samples, the added poses and
  the verify grid; why a solve is not a success (`workspace_failure`).
- `records.py`: `WorkspaceSolveResult`, built from a verification, and the sums over one start's solves.
- `solver.py`: `WorkspaceSolver(cost, workspace, ...).solve(x0)`: the NLPs built, the exchange rounds, the
  attempts run.
- `sensitivity.py`: d best / d limit of an optimum's binding limits, the KKT multipliers at the optimum.
"""

from .attempts import DEFAULT_SOLVER, SOLVERS, attempts_for
from .records import WorkspaceSolveResult
from .sensitivity import binding_limits
from .solver import WorkspaceSolver
from .verification import VIOLATION_TOL, pose_values

__all__ = [
    "DEFAULT_SOLVER",
    "SOLVERS",
    "VIOLATION_TOL",
    "WorkspaceSolveResult",
    "WorkspaceSolver",
    "attempts_for",
    "binding_limits",
    "pose_values",
]
