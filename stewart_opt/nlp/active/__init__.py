"""The active-rows engine: one NLP of numpy arrays with exact Jacobians, solved by SLSQP, its rows exchanged.

- `pose_arrays.py`: `PoseArrays` (extreme eigenvalues of M^T M and leg numbers with exact gradients) and
  `PoseBatch` (one NLP's poses in the compiled kernels' buffers).
- `physics_arrays.py`: `PhysicsArrays`, leg forces and the first frequency's eigenvalue with exact gradients.
- `physics_rows.py`: `PhysicalRows`, the physical costs' and limits' rows.
- `active_nlp.py`: `Limits`, `RowSet` and `ActiveNLP`: one active-rows NLP and its exact Jacobian.
- `active_rows.py`: `ActiveRowsSolver`: SLSQP on the active rows and their exchange over the pool.
- `elastic.py`: `ElasticPhase`, each physical limit's reach under the others.
"""

from .elastic import INFEASIBLE

__all__ = ["INFEASIBLE"]
