"""stewart_opt: optimal design of 6-DOF parallel manipulators with the three-point Jacobian M.

Layers, each a subpackage importing only the ones before it:
`model` -> `certify` -> `nlp` -> `study` -> `report` -> `bench` -> `interop` -> `cli`
(see docs/architecture.md).
"""

import os as _os

# One BLAS/OpenMP thread in every process, set before numpy and casadi load their libraries:
# a multithreaded reduction changes the last bits, and with them the path of a solve that does
# not converge, so a result would depend on where it ran (Dask workers always use one thread).
for _name in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    _os.environ.setdefault(_name, "1")


def _cpu_has_avx2() -> bool:
    try:
        with open("/proc/cpuinfo") as cpuinfo:
            return any(line.startswith("flags") and " avx2" in line for line in cpuinfo)
    except OSError:
        return False


# One OpenBLAS kernel on every x86-64 machine with AVX2: OpenBLAS picks its kernels by CPU
# (Haswell, SkylakeX, Zen, ...), they round differently, and on the paper's flat families of
# optima that moves IPOPT to other points, so the same config would give other designs on
# another machine. Only set where the CPU runs those kernels (forcing them elsewhere would
# crash); a value set by the user wins.
if _cpu_has_avx2():
    _os.environ.setdefault("OPENBLAS_CORETYPE", "Haswell")


from .certify import CertifiedBounds, certify_workspace
from .interop.mjcf import mjcf, write_mjcf
from .interop.tables import load_results
from .interop.view import view, write_view
from .model import (
    DESIGN_NAMES,
    Indices,
    ThreePoints,
    Workspace,
    WorkspaceIndices,
    design_dict,
    design_vector,
    evaluate_design,
    evaluate_general,
    evaluate_over_poses,
    general_model,
    hexagon_radius,
    neutral_jacobian,
    semi_regular_model,
)
from .model.batch import BatchIndices, BatchWorkspace, evaluate_designs, evaluate_designs_over_poses
from .nlp import (
    COSTS,
    WORKSPACE_COSTS,
    DesignProblem,
    Gauge,
    PoseLimits,
    Solver,
    SolveResult,
    Variable,
    WorkspaceSolver,
    WorkspaceSolveResult,
    build_problem,
    get_cost,
)
from .nlp.solvers import SolveResults
from .report import draw_top_view, top_views
from .study import ConfigError, RunConfig, load_config, parse_config, run
from .study.execution.multistart import RunOutcome

__all__ = [
    "COSTS",
    "DESIGN_NAMES",
    "WORKSPACE_COSTS",
    "BatchIndices",
    "BatchWorkspace",
    "CertifiedBounds",
    "ConfigError",
    "DesignProblem",
    "Gauge",
    "Indices",
    "PoseLimits",
    "RunConfig",
    "RunOutcome",
    "SolveResult",
    "SolveResults",
    "Solver",
    "ThreePoints",
    "Variable",
    "Workspace",
    "WorkspaceIndices",
    "WorkspaceSolveResult",
    "WorkspaceSolver",
    "build_problem",
    "certify_workspace",
    "design_dict",
    "design_vector",
    "draw_top_view",
    "evaluate_design",
    "evaluate_designs",
    "evaluate_designs_over_poses",
    "evaluate_general",
    "evaluate_over_poses",
    "general_model",
    "get_cost",
    "hexagon_radius",
    "load_config",
    "load_results",
    "mjcf",
    "neutral_jacobian",
    "parse_config",
    "run",
    "semi_regular_model",
    "top_views",
    "view",
    "write_mjcf",
    "write_view",
]
