"""The four cost functions of the seed (Sec. III.B) and their exact smooth NLP forms.

Each cost has two faces: `value(sigma)` from the singular values (the SVD check), and
`formulate(blocks)` that returns slack variables, an objective to minimise and equality
constraints whose optimum is the same value. `blocks` are the Hermitian blocks of
X = M^T M (see `model/symmetry.py`): (re, im, multiplicity) with X's spectrum the union of the
blocks' spectra, each repeated `multiplicity` times. Derivations: docs/formulation.md.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass

import casadi as ca
import numpy as np

from ..formulations import factorisation as fz
from ..formulations.psd import MINOR_LIMIT, PsdConstraint, hermitian_det, psd_constraint
from .registry import COSTS, register
from .registry import Cost as Registered

#: Smallest eigenvalue bound t and Cholesky pivot the NLPs admit: keeps log() defined.
POSITIVE_FLOOR = 1e-12


@dataclass(frozen=True)
class SymbolicBlock:
    re: ca.SX
    im: ca.SX | None
    multiplicity: int

    @property
    def size(self) -> int:
        return self.re.shape[0]

    @property
    def real(self) -> bool:
        return self.im is None


@dataclass(frozen=True)
class Formulation:
    """Slack variables, objective (minimised) and constraints lbg <= g <= ubg of one cost."""

    slack: ca.SX
    objective: ca.SX
    constraints: ca.SX
    lbg: np.ndarray
    ubg: np.ndarray
    slack_lower: np.ndarray
    slack_upper: np.ndarray
    #: numeric blocks (real or complex arrays) at the start -> slack start values
    initial_slack: Callable[[Sequence[np.ndarray]], np.ndarray]


@dataclass(frozen=True)
class Cost:
    """A cost function of the singular values of M, minimised or maximised."""

    name: str
    sense: str  # "minimise" or "maximise"
    description: str
    value: Callable[[np.ndarray], float]
    #: (blocks, psd_method) -> Formulation; psd_method omitted = the cost's default
    formulate: Callable[..., Formulation]
    #: the NLP's optimal objective -> the cost value, to compare with the SVD value
    from_objective: Callable[[float], float]

    def better(self, a: float, b: float) -> bool:
        """Whether cost value a is strictly better than b."""
        return a < b if self.sense == "minimise" else a > b


# Starts for eigenvalue bounds t, s sit strictly inside (t0 < lambda_min, s0 > lambda_max), so
# slack Cholesky factors exist there.
_MARGIN = 0.05


def _eigen_range(numeric_blocks) -> tuple[float, float]:
    eigenvalues = np.concatenate([np.linalg.eigvalsh(h) for h in numeric_blocks])
    return float(eigenvalues.min()), float(eigenvalues.max())


def _is_real(block) -> bool:
    return not np.iscomplexobj(block)


class Assembly:
    """The slack variables (with bounds and start values) and constraint rows lbg <= g <= ubg of
    one formulation, in order: every cost's NLP form, neutral, workspace and physical, collects here.

    A start value is given per slack (`scalar`, `variable`'s or `psd`'s start, composed by `build`)
    or for all of them at once (`build`'s `initial`).
    """

    def __init__(self):
        self.slacks, self.lower, self.upper = [], [], []
        self.g, self.lbg, self.ubg = [], [], []
        self.starts = []  # per slack: (numeric blocks, earlier start values) -> its start values, or None

    def _add_slack(self, symbol, lower, upper, start):
        size = symbol.numel()
        self.slacks.append(symbol)
        self.lower.append(np.broadcast_to(np.asarray(lower, dtype=float), (size,)))
        self.upper.append(np.broadcast_to(np.asarray(upper, dtype=float), (size,)))
        self.starts.append(start)

    def scalar(self, name, lower, start):
        """A scalar slack >= lower; start(numeric blocks) -> its start value."""
        symbol = ca.SX.sym(name)
        self._add_slack(symbol, lower, np.inf, lambda numeric, scalars: [start(numeric)])
        return symbol

    def variable(self, symbol, lower, upper, start=None):
        """The slacks `symbol` (n SX) within [lower, upper] (numbers or (n,)); start(numeric blocks)
        -> their start values (n,), or None when `build` is given the whole start."""
        self._add_slack(symbol, lower, upper, None if start is None else lambda numeric, scalars: start(numeric))

    def psd(self, re, im, name, method, start_matrix=None, slack_lower=None, unique_factor=False) -> PsdConstraint:
        """Require re + i im >= 0 written by `method`; start_matrix(numeric blocks, earlier start
        values) -> its value at the start (None: `build`'s initial). slack_lower: bounds on the
        slack factor, if any; unique_factor: a factor's diagonal bounded >= 0 instead."""
        constraint = psd_constraint(re, im, name, method)
        self.constrain(constraint.g, constraint.lbg, constraint.ubg)
        size = constraint.slack.numel()
        if slack_lower is None:
            slack_lower = np.full(size, -np.inf)
            if unique_factor and constraint.diagonal:
                # a factor with a non-negative diagonal is unique: without the bound every sign
                # pattern of the diagonal is another solution, and IPOPT can wander between them
                # (workspace_demo, 23 starts: 21, 20, 21 successes of the three costs against 14, 6, 14)
                slack_lower[fz.diagonal_indices(re.shape[0])] = 0.0
        start = None
        if start_matrix is not None:

            def start(numeric, scalars):
                return constraint.initial(start_matrix(numeric, scalars))

        self._add_slack(constraint.slack, slack_lower, np.inf, start)
        return constraint

    def constrain(self, g, lbg, ubg):
        """Rows lbg <= g <= ubg (g SX or MX (n,), bounds numbers or (n,))."""
        self.g.append(g)
        self.lbg.append(np.broadcast_to(np.asarray(lbg, dtype=float), (g.numel(),)))
        self.ubg.append(np.broadcast_to(np.asarray(ubg, dtype=float), (g.numel(),)))

    def build(self, objective, initial=None) -> Formulation:
        """The Formulation; initial(numeric blocks) -> every slack's start, default the per-slack starts."""

        def composed(numeric):
            values = []
            for start in self.starts:
                values.append(np.atleast_1d(np.asarray(start(numeric, values), dtype=float)))
            return np.concatenate(values) if values else np.zeros(0)

        if initial is None and None in self.starts:
            raise ValueError("a slack without a start value: give build its initial")

        def cat(parts):
            return np.concatenate(parts) if parts else np.zeros(0)

        return Formulation(
            ca.vertcat(*self.slacks),
            objective,
            ca.vertcat(*self.g),
            cat(self.lbg),
            cat(self.ubg),
            cat(self.lower),
            cat(self.upper),
            composed if initial is None else initial,
        )


def _eigenvalue_bounds(blocks, lower: str | None, upper: str | None):
    """Slacks t (lambda_min(X) >= t) and/or s (lambda_max(X) <= s), with X_k - tI >= 0, sI - X_k >= 0;
    `lower` / `upper` name the psd method of each bound (None: no such bound)."""
    assembly = Assembly()
    t = s = None
    if lower:
        t = assembly.scalar("t", POSITIVE_FLOOR, lambda numeric: (1 - _MARGIN) * _eigen_range(numeric)[0])
    if upper:
        s = assembly.scalar("s", POSITIVE_FLOOR, lambda numeric: (1 + _MARGIN) * _eigen_range(numeric)[1])
    for k, block in enumerate(blocks):
        eye = ca.SX.eye(block.size)
        if lower:
            assembly.psd(
                block.re - t * eye,
                block.im,
                f"lower{k}",
                lower,
                lambda numeric, scalars, k=k: numeric[k] - scalars[0][0] * np.eye(numeric[k].shape[0]),
            )
        if upper:
            position = 1 if lower else 0
            assembly.psd(
                s * eye - block.re,
                None if block.im is None else -block.im,
                f"upper{k}",
                upper,
                lambda numeric, scalars, k=k, position=position: (
                    scalars[position][0] * np.eye(numeric[k].shape[0]) - numeric[k]
                ),
            )
    return assembly, t, s


def _formulate_condition(blocks, psd_method=None):
    # cond(M)^2 = lambda_max(X) / lambda_min(X) = min s / t over t I <= X <= s I. By default the
    # lower bound uses principal minors and the upper one a slack factor: the pairing with which
    # IPOPT converges from the most starts (docs/formulation.md).
    lower, upper = (psd_method, psd_method) if psd_method else ("minors", "cholesky")
    assembly, t, s = _eigenvalue_bounds(blocks, lower=lower, upper=upper)
    return assembly.build(ca.log(s) - ca.log(t))


def _formulate_min_sigma(blocks, psd_method="minors"):
    # sigma_min(M)^2 = lambda_min(X) = max t over X - t I >= 0.
    assembly, t, _ = _eigenvalue_bounds(blocks, lower=psd_method, upper=None)
    return assembly.build(-ca.log(t))


def _formulate_determinant(blocks, psd_method="minors"):
    # log |det M| = 1/2 log det X = 1/2 sum_k multiplicity_k log det X_k.
    assembly = Assembly()
    log_det = 0
    for k, block in enumerate(blocks):
        if psd_method == "minors" and block.size <= MINOR_LIMIT:
            # closed form; positive wherever M is non-singular
            log_det += 0.5 * block.multiplicity * ca.log(hermitian_det(block.re, block.im))
            continue
        # det X_k = prod L_ii^2 for the slack Cholesky factor X_k = L L^H with positive diagonal
        lower = np.full(fz.slack_size(block.size, block.real), -np.inf)
        lower[fz.diagonal_indices(block.size)] = POSITIVE_FLOOR
        factor = assembly.psd(
            block.re, block.im, f"chol{k}", "cholesky", lambda numeric, scalars, k=k: numeric[k], slack_lower=lower
        )
        log_det += block.multiplicity * sum(ca.log(entry) for entry in factor.diagonal)
    return assembly.build(-log_det)


def _formulate_mean_sigma(blocks, psd_method="minors"):
    # sum sigma_i = tr sqrt(X) = sum_k multiplicity_k tr S_k, S_k the positive root of X_k:
    # S_k S_k = X_k with S_k >= 0 (the sign condition rules out the other square roots).
    assembly = Assembly()
    trace = 0
    for k, block in enumerate(blocks):
        vector, sr, si = fz.root_symbols(f"root{k}", block.size, block.real)
        residual = fz.gram_residual(block.re, block.im, sr, si)  # S S^H = S S for Hermitian S
        assembly.constrain(residual, np.zeros(residual.numel()), np.zeros(residual.numel()))
        assembly.variable(
            vector,
            np.full(vector.numel(), -np.inf),
            np.full(vector.numel(), np.inf),
            lambda numeric, k=k: fz.root_values(numeric[k], _is_real(numeric[k])),
        )
        assembly.psd(sr, si, f"root_factor{k}", psd_method, lambda numeric, scalars, k=k: fz.root_matrix(numeric[k]))
        trace += block.multiplicity * ca.trace(sr)
    count = sum(block.size * block.multiplicity for block in blocks)
    return assembly.build(-trace / count)


_NEUTRAL_FORMS = (
    Cost(
        "condition_number",
        "minimise",
        "cond(M) = sigma_max / sigma_min (Eq. 15)",
        lambda sigma: float(sigma[0] / sigma[-1]) if sigma[-1] > 0 else math.inf,
        _formulate_condition,
        lambda f: math.exp(f / 2),
    ),
    Cost(
        "determinant",
        "maximise",
        "|det M| = product of the singular values",
        lambda sigma: float(np.prod(sigma)),
        _formulate_determinant,
        lambda f: math.exp(-f),
    ),
    Cost(
        "mean_singular_value",
        "maximise",
        "mean of the singular values",
        lambda sigma: float(np.mean(sigma)),
        _formulate_mean_sigma,
        lambda f: -f,
    ),
    Cost(
        "min_singular_value",
        "maximise",
        "smallest singular value sigma_min",
        lambda sigma: float(sigma[-1]),
        _formulate_min_sigma,
        lambda f: math.exp(-f / 2),
    ),
)
for _form in _NEUTRAL_FORMS:
    register(Registered.of(_form, "neutral"))


def get_cost(name: str) -> Cost:
    """The registered cost called `name`; ValueError listing the valid names otherwise."""
    try:
        return COSTS[name]
    except KeyError:
        raise ValueError(f"unknown cost '{name}'; valid costs: {', '.join(COSTS)}") from None
