"""Costs over a prescribed workspace: the worst case and the global conditioning of M (or J).

Each cost has a numeric value from the per-pose singular values (the SVD check) and an exact
NLP form. The worst-case costs are written as one row per pose on the extreme eigenvalues of
X = M^T M (`rows`, extreme_rows.py, the default) or, as a fallback, as smooth forms on the
per-pose blocks of X (or J^T J): epigraph variables and eigenvalue bounds written as slack
factorisations or principal minors (psd.py). Away from the neutral pose there is no
three-fold symmetry, so X is a full 9x9 (6x6 for J) block there; poses on the symmetry axis
(only z and yaw offsets) keep the symmetric blocks. The conditioning index, a mean over every
sample, is written on the extreme singular values themselves (singular_vectors.py), without
slacks. Derivations: docs/formulation.md, section "Workspace NLPs".
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass

import casadi as ca
import numpy as np

from .neutral_costs import POSITIVE_FLOOR, Assembly, Formulation, SymbolicBlock, get_cost
from .registry import REGISTRY, WORKSPACE_COST_FORMS, WORKSPACE_COSTS, Cost, register

#: what a cost over a workspace needs of a config
WORKSPACE = frozenset({"workspace"})

# Starts of the eigenvalue bounds sit strictly inside, so that the slack factors exist there.
MARGIN = 0.05


@dataclass(frozen=True)
class WorkspaceCost:
    """A cost over a set of poses, from the per-pose condition numbers and smallest singular values."""

    name: str
    sense: str  # "minimise" or "maximise"
    description: str
    #: (cond (N,), sigma_min (N,)) -> the cost over those poses
    value: Callable[[np.ndarray, np.ndarray], float]
    #: (cond, sigma_min) -> per-pose value whose worst entry (by `sense`) is the cost; None for a mean
    pose_value: Callable[[np.ndarray, np.ndarray], np.ndarray] | None
    #: per-pose symbolic blocks -> a Formulation whose initial_slack takes per-pose numeric blocks
    #: (None: the cost is stated without slacks, by `direct`)
    formulate: Callable[[Sequence[Sequence[SymbolicBlock]]], Formulation] | None
    #: the NLP's optimal objective -> the cost value
    from_objective: Callable[[float], float]
    #: (sigma_max, sigma_min) of one pose (SX) -> the term whose mean over the poses is the
    #: cost, for a cost written directly on the singular values (singular_vectors.py); None for
    #: the slack formulations
    direct: Callable[[ca.SX, ca.SX], ca.SX] | None = None
    #: (physics, design, offset, scale) -> one pose's blocks, for a cost on the physical indices
    #: (physics_costs.py); None: the blocks of X = M^T M (or J^T J)
    pose_blocks: Callable | None = None
    #: (design, offsets, physics) -> the two per-pose arrays that `value` and `pose_value` take,
    #: for a cost on the physical indices; None: (cond, sigma_min) by SVD
    pose_values: Callable | None = None
    #: (c_max, c_min, logarithmic): a worst-case cost's per-pose row on the extreme eigenvalues
    #: of X = M^T M (extreme_rows.py), c_max log lambda_max + c_min log lambda_min when
    #: logarithmic, else c_max lambda_max + c_min lambda_min; the NLP bounds every row by one
    #: epigraph variable e and optimises e (log e when not logarithmic); None for a mean
    rows: tuple[float, float, bool] | None = None

    def better(self, a: float, b: float) -> bool:
        """Whether cost value a is strictly better than b."""
        return a < b if self.sense == "minimise" else a > b

    @property
    def worst_case(self) -> bool:
        return self.pose_value is not None


def _eigen_range(numeric_blocks) -> tuple[float, float]:
    eigenvalues = np.concatenate([np.linalg.eigvalsh(h) for h in numeric_blocks])
    return float(eigenvalues.min()), float(eigenvalues.max())


def _negated(im):
    return None if im is None else -im


def _eye_like(h: np.ndarray) -> np.ndarray:
    return np.eye(h.shape[0])


def _lower_bound(collector, block, t, name):
    # lambda_min(X_k) >= t  <=>  X_k - t I >= 0 (principal minors for a 3x3 block, else a slack factor)
    return collector.psd(block.re - t * ca.SX.eye(block.size), block.im, name, "minors", unique_factor=True)


def _factor_start(constraints, matrices) -> list[np.ndarray]:
    return [c.initial(m) for c, m in zip(constraints, matrices, strict=True)]


def _formulate_worst_condition(pose_blocks):
    # max_k cond(M_k)^2 = min exp(g)  s.t.  t_k I <= X_k <= s_k I and log s_k - log t_k <= g for
    # every pose k: per pose the eigenvalue bounds of the neutral-pose NLP, and one epigraph
    # variable g for the largest log ratio (the ratio's log keeps the rows scale free).
    collector = Assembly()
    g = ca.SX.sym("log_cond_squared")
    collector.variable(g, 0.0, np.inf)
    n = len(pose_blocks)
    ts, ss = ca.SX.sym("t", n), ca.SX.sym("s", n)
    collector.variable(ts, POSITIVE_FLOOR, np.inf)
    collector.variable(ss, POSITIVE_FLOOR, np.inf)
    lower, upper = [], []
    for k, blocks in enumerate(pose_blocks):
        for b, block in enumerate(blocks):
            lower.append(_lower_bound(collector, block, ts[k], f"lower{k}_{b}"))
            above = ss[k] * ca.SX.eye(block.size) - block.re
            upper.append(collector.psd(above, _negated(block.im), f"upper{k}_{b}", "cholesky", unique_factor=True))
    collector.constrain(g - (ca.log(ss) - ca.log(ts)), 0.0, np.inf)  # the epigraph rows

    def initial(numeric):
        ranges = [_eigen_range(blocks) for blocks in numeric]
        t0 = np.array([(1 - MARGIN) * low for low, _ in ranges])
        s0 = np.array([(1 + MARGIN) * high for _, high in ranges])
        g0 = float(np.max(np.log(s0) - np.log(t0)))
        low_m = [h - t0[k] * _eye_like(h) for k, blocks in enumerate(numeric) for h in blocks]
        up_m = [s0[k] * _eye_like(h) - h for k, blocks in enumerate(numeric) for h in blocks]
        return np.concatenate([[g0], t0, s0, *_interleave(_factor_start(lower, low_m), _factor_start(upper, up_m))])

    return collector.build(g, initial)


def _interleave(first, second):
    out = []
    for a, b in zip(first, second, strict=True):
        out += [a, b]
    return out


def _formulate_worst_min_sigma(pose_blocks):
    # min_k sigma_min(M_k)^2 = max t  s.t.  X_k - t I >= 0 for every pose k.
    collector = Assembly()
    t = ca.SX.sym("t")
    collector.variable(t, POSITIVE_FLOOR, np.inf)
    lower = [
        _lower_bound(collector, block, t, f"lower{k}_{b}")
        for k, blocks in enumerate(pose_blocks)
        for b, block in enumerate(blocks)
    ]

    def initial(numeric):
        t0 = (1 - MARGIN) * min(_eigen_range(blocks)[0] for blocks in numeric)
        matrices = [h - t0 * _eye_like(h) for blocks in numeric for h in blocks]
        return np.concatenate([[t0], *_factor_start(lower, matrices)])

    return collector.build(-ca.log(t), initial)


def exp_or_inf(value: float) -> float:
    """exp(value), inf where it overflows: a diverged iterate is a result to record, not a crash."""
    try:
        return math.exp(value)
    except OverflowError:
        return math.inf


def _inverse_condition(cond: np.ndarray) -> np.ndarray:
    return np.where(np.isfinite(cond), 1.0 / np.asarray(cond, dtype=float), 0.0)


_WORST_CONDITION, _WORST_MIN_SIGMA, _CONDITIONING_INDEX = (
    WorkspaceCost(
        "worst_condition_number",
        "minimise",
        "max over the poses of cond(M) (2-norm)",
        lambda cond, sigma: float(np.max(cond)),
        lambda cond, sigma: np.asarray(cond, dtype=float),
        _formulate_worst_condition,
        lambda f: exp_or_inf(f / 2),  # f = log cond^2
        rows=(1.0, -1.0, True),  # log cond^2: scale free
    ),
    WorkspaceCost(
        "worst_min_singular_value",
        "maximise",
        "min over the poses of sigma_min(M)",
        lambda cond, sigma: float(np.min(sigma)),
        lambda cond, sigma: np.asarray(sigma, dtype=float),
        _formulate_worst_min_sigma,
        lambda f: exp_or_inf(-f / 2),  # f = -log sigma_min^2
        # sigma_min^2 itself, as the eigenvalue bound of the slack form: its log drove IPOPT into
        # near-singular designs from a start of the tests (sigma_min 0.077 against 0.593)
        rows=(0.0, 1.0, False),
    ),
    WorkspaceCost(
        "conditioning_index",
        "maximise",
        "mean over the poses of 1 / cond(M) (global conditioning index)",
        lambda cond, sigma: float(np.mean(_inverse_condition(cond))),
        None,
        None,
        lambda f: -f,
        # a mean over every sample: smooth where the extreme singular values are simple, and
        # with no slacks the NLP has the design variables alone whatever the sample count
        lambda sigma_max, sigma_min: sigma_min / sigma_max,
    ),
)
# the three costs over the poses of M's singular values, each with its active-rows form
register(Cost.of(_WORST_CONDITION, "worst_case_extremes", WORKSPACE, active=True))
register(Cost.of(_WORST_MIN_SIGMA, "worst_case_extremes", WORKSPACE, active=True))
register(Cost.of(_CONDITIONING_INDEX, "mean_over_poses", WORKSPACE, active=True))


def get_workspace_cost(name: str) -> WorkspaceCost:
    """The workspace cost called `name`; ValueError listing the valid names otherwise."""
    try:
        return WORKSPACE_COST_FORMS[name]
    except KeyError:
        raise ValueError(f"unknown workspace cost '{name}'; valid: {', '.join(WORKSPACE_COSTS)}") from None


def lookup_cost(name: str):
    """Any cost's form by name, neutral-pose (costs.COSTS) or workspace; both answer `sense` and `better`."""
    if name in REGISTRY:
        return REGISTRY[name].form
    return get_cost(name)
