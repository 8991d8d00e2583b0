"""Worst-case costs with the extreme eigenpairs of X_k = A_k^T A_k as NLP variables: all SX, no callback.

Per cost pose k and extreme i (largest, smallest, those the cost uses) the NLP holds an
eigenvector v (n,) and eigenvalue lambda with the equality rows

    X_k(design) v - lambda v = 0   (n rows),     v^T v - 1 = 0,

and the cost row on the lambdas (as extreme_rows.py: r_k = c_max log lambda_max + c_min log
lambda_min, or without logs). Every term is a polynomial of the design's SX, so IPOPT gets the
exact Hessian of the Lagrangian from CasADi's AD of one SX graph. The rows say only that
(lambda, v) is an eigenpair; which one is set by the start: each round starts the pairs at the
extremes of a numeric `eigh` at the start design, and a pair that crossed to another eigenvalue
on the way is caught by the exchange's SVD check of the cost poses (exchange.py), which then
solves again from pairs at the extremes.
"""

from __future__ import annotations

from dataclasses import dataclass

import casadi as ca
import numpy as np

#: Lower bound of an eigenvalue variable: X = A^T A is PSD, and the logs need lambda > 0.
LAMBDA_FLOOR = 1e-12


@dataclass(frozen=True)
class EigenPairRows:
    """The eigenpair variables, their equality rows and the cost rows of K poses.

    variables (SX, K * pairs * (n + 1)): per pose and pair [v (n); lambda]; rows: the equality
    rows (SX, K * pairs * (n + 1)), zero; extremes (SX, K): r_k of the cost; used: the eigenvalue
    indices of the pairs (-1 largest, 0 smallest) with their coefficients.
    """

    variables: ca.SX
    rows: ca.SX
    extremes: ca.SX
    lower: np.ndarray
    upper: np.ndarray
    used: tuple[tuple[int, float], ...]
    logarithmic: bool
    n: int
    count: int


def eigen_pair_rows(matrix: ca.Function, design: ca.SX, offsets: list, coefficients) -> EigenPairRows:
    """The rows at poses `offsets` (SX or numbers, 6 each) of A = matrix(design, offset); coefficients
    (c_max, c_min, logarithmic) as WorkspaceCost.rows."""
    c_max, c_min, logarithmic = coefficients
    used = tuple((index, c) for index, c in ((-1, c_max), (0, c_min)) if c)
    n = matrix.size2_out(0)
    variables, rows, extremes = [], [], []
    for k, offset in enumerate(offsets):
        a = matrix(design, offset)
        value = 0
        for index, coefficient in used:
            v = ca.SX.sym(f"v{k}_{index}", n)
            lam = ca.SX.sym(f"lambda{k}_{index}")
            variables += [v, lam]
            # (A^T A) v written as A^T (A v): a matrix-vector product instead of the 9x9 product
            rows += [a.T @ (a @ v) - lam * v, ca.dot(v, v) - 1]
            value = value + coefficient * (ca.log(lam) if logarithmic else lam)
        extremes.append(value)
    count = len(offsets)
    pair = np.r_[np.full(n, -np.inf), LAMBDA_FLOOR]
    size = count * len(used)
    return EigenPairRows(
        variables=ca.vertcat(*variables),
        rows=ca.vertcat(*rows),
        extremes=ca.vertcat(*extremes),
        lower=np.tile(pair, size),
        upper=np.full(size * (n + 1), np.inf),
        used=used,
        logarithmic=bool(logarithmic),
        n=n,
        count=count,
    )


def initial_pairs(pairs: EigenPairRows, matrices: ca.Function, design: np.ndarray, offsets: np.ndarray):
    """(start of the eigenpair variables, the rows r_k) at a numeric scaled design (5,) and offsets
    (6K,): the pairs of `eigh` of each X_k at its extremes; nan where a pose is singular."""
    n, count = pairs.n, pairs.count
    stacked = np.asarray(matrices(design, np.asarray(offsets, float).reshape(count, 6).T))
    a = stacked.reshape(n, count, n).transpose(1, 0, 2)
    gram = np.einsum("kri,krj->kij", a, a)
    finite = np.all(np.isfinite(gram), axis=(1, 2))
    values = np.full((count, n), np.nan)
    vectors = np.full((count, n, n), np.nan)
    values[finite], vectors[finite] = np.linalg.eigh(gram[finite])
    start = []
    extremes = np.zeros(count)
    for index, coefficient in pairs.used:
        lam = values[:, index]
        with np.errstate(divide="ignore", invalid="ignore"):
            extremes = extremes + coefficient * (np.log(np.where(lam > 0, lam, np.nan)) if pairs.logarithmic else lam)
        start.append(np.concatenate([vectors[:, :, index], np.maximum(lam, LAMBDA_FLOOR)[:, None]], axis=1))
    # per pose, the pairs in `used` order
    return np.stack(start, axis=1).ravel(), extremes
