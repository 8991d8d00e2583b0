"""The NLP builders: the rows of formulations/ and a cost of costs/ as one CasADi NLP; they solve nothing.

- `problem.py`: `build_problem(cost, ...)` -> `DesignProblem` at the neutral pose (`Variable`, `Gauge`).
- `workspace_problem.py`: `build_workspace_problem(cost, offsets, ..., form)` -> `WorkspaceProblem`, poses as
  parameters; `form` "rows" (default) or "slack".
"""

from .problem import DEFAULT_UPPER, DesignProblem, Gauge, Variable, build_problem
from .workspace_problem import FORMS, WorkspaceProblem, build_workspace_problem, check_form, pose_matrix

__all__ = [
    "DEFAULT_UPPER",
    "FORMS",
    "DesignProblem",
    "Gauge",
    "Variable",
    "WorkspaceProblem",
    "build_problem",
    "build_workspace_problem",
    "check_form",
    "pose_matrix",
]
