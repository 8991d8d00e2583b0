"""The solvers of a CasADi NLP and the verification of a neutral-pose solve.

- `solve.py`: `Solver(problem).solve(x0)` -> `SolveResult`: IPOPT (SLSQP where asked), verified by SVD.
- `slsqp.py`: scipy's SLSQP on a CasADi NLP, with its exact derivatives.
- `ipopt_options.py`: IPOPT's defaults, the option checks, the tuned early attempts.
- `multistart_memory.py`: `solve_many` over forked workers and `SolveResults` with `to_frame()`.
"""

from .ipopt_options import rejected_option, silenced_stdout
from .multistart_memory import SolveResults, records_frame
from .solve import CONVERGED_STATUSES, Solver, SolveResult, not_converged

__all__ = [
    "CONVERGED_STATUSES",
    "SolveResult",
    "SolveResults",
    "Solver",
    "not_converged",
    "records_frame",
    "rejected_option",
    "silenced_stdout",
]
