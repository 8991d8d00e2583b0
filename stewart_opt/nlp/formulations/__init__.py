"""How the NLPs' rows are written, from the model's expressions; nothing here builds or solves an NLP.

- `psd.py`: "H >= 0" for a Hermitian block as smooth rows (leading minors or a slack factor).
- `factorisation.py`: slack Cholesky and LDL factors that make matrix inequalities equalities.
- `singular_vectors.py`: a mean over poses of a function of the extreme singular values, one expression.
- `extreme_rows.py`: per-pose rows on the extreme eigenvalues of M^T M, exact Jacobian and Hessian.
- `pose_constraints.py`: `WorkspaceLimits` (model/limits.py's PoseLimits, the physics, its PhysicalLimits)
  as rows; violations.
- `pose_rows.py`: the same pose constraints as rows on compiled per-pose leg geometry.
- `physics_constraints.py`: the leg-force and natural-frequency rows.
- `pose_sets.py`: sets of poses as arrays (unique rows, membership).
"""

from .extreme_rows import matrix_derivatives, read_buffers
from .pose_constraints import WorkspaceLimits, total_violation, violations
from .pose_rows import PER_POSE, geometry_derivatives
from .pose_sets import unique_rows

__all__ = [
    "PER_POSE",
    "WorkspaceLimits",
    "geometry_derivatives",
    "matrix_derivatives",
    "read_buffers",
    "total_violation",
    "unique_rows",
    "violations",
]
