"""Rigorous bounds on the singular values of every matrix in an interval matrix.

For a ball matrix A (arb_mat, n x n) with float midpoint M0 and entrywise radius matrix
R >= |A - M0|, every matrix A' in A satisfies, by Weyl's inequality,

    |sigma_i(A') - sigma_i(M0)| <= ||A' - M0||_2 <= || R ||_2,

and || R ||_2 is bounded from above by the Collatz-Wielandt bound on the Perron root of R^T R.
sigma_i(M0) itself comes from numpy's SVD M0 ~ U S V^T with its rounding error bounded in
ball arithmetic: G = U^T M0 V = diag(S) + F, |sigma_i(G) - S_i| <= ||F||_F, and
sigma_i(M0) lies between sigma_i(G) / (||U|| ||V||) and sigma_i(G) / (sigma_min(U) sigma_min(V)),
with ||U^T U - I||_2 <= ||U^T U - I||_F = alpha giving sigma(U) in [sqrt(1 - alpha), sqrt(1 + alpha)].
"""

from __future__ import annotations

import numpy as np

from .arb import arb, arb_mat


def _as_arb(matrix: np.ndarray):
    return arb_mat([[float(v) for v in row] for row in matrix])


def _frobenius_upper(matrix) -> object:
    """An arb ball whose upper end bounds the Frobenius norm of every matrix in `matrix`."""
    total = arb(0)
    for r in range(matrix.nrows()):
        for c in range(matrix.ncols()):
            m = arb(float(matrix[r, c].abs_upper()))
            total += m * m
    return arb(float(total.sqrt().upper()))


def spectral_norm_upper(radius: np.ndarray) -> float:
    """A float >= ||R||_2 for a non-negative matrix R (n, m).

    Collatz-Wielandt: for the non-negative R^T R and any positive x,
    rho(R^T R) <= max_i (R^T R x)_i / x_i; x from a few float power iterations, the bound
    itself in ball arithmetic. Never above the Frobenius norm (also an upper bound).
    """
    radius = np.asarray(radius, dtype=float)
    if not np.any(radius):
        return 0.0
    x = np.ones(radius.shape[1])
    for _ in range(8):
        x = radius.T @ (radius @ x)
        x = x / np.max(x)
    x = np.maximum(x, 1e-3)  # positive, so every ratio is defined
    R = _as_arb(radius)
    y = R.transpose() * (R * arb_mat([[float(v)] for v in x]))
    ratio = max(float((y[i, 0] / float(x[i])).upper()) for i in range(len(x)))
    collatz = float(arb(ratio).sqrt().upper())
    frobenius = float(_frobenius_upper(R).upper())
    return min(collatz, frobenius)


def point_singular_values(matrix: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Float matrix M0 (n, n) -> (lower (n,), upper (n,), S (n,)): proven bounds on the exact
    singular values of M0 (descending) and numpy's values S."""
    matrix = np.asarray(matrix, dtype=float)
    n = matrix.shape[0]
    U, S, Vt = np.linalg.svd(matrix)
    Ua, Va = _as_arb(U), _as_arb(Vt.T)
    identity = arb_mat(n, n)
    for i in range(n):
        identity[i, i] = arb(1)
    G = Ua.transpose() * _as_arb(matrix) * Va
    for i in range(n):
        G[i, i] -= float(S[i])
    beta = _frobenius_upper(G)
    alpha_u = _frobenius_upper(Ua.transpose() * Ua - identity)
    alpha_v = _frobenius_upper(Va.transpose() * Va - identity)
    shrink = ((1 + alpha_u) * (1 + alpha_v)).sqrt()
    grow = ((1 - alpha_u) * (1 - alpha_v)).sqrt()
    lower = np.array([float(((float(s) - beta) / shrink).lower()) for s in S])
    upper = np.array([float(((float(s) + beta) / grow).upper()) for s in S])
    return np.maximum(lower, 0.0), upper, S


def midpoint_and_radius(matrix) -> tuple[np.ndarray, np.ndarray]:
    """Ball matrix (arb_mat) -> (M0 float midpoint, R float radius with R >= |A - M0| entrywise)."""
    rows, cols = matrix.nrows(), matrix.ncols()
    mid = np.array([[float(matrix[r, c].mid()) for c in range(cols)] for r in range(rows)])
    radius = np.array(
        [[float((matrix[r, c] - float(mid[r, c])).abs_upper()) for c in range(cols)] for r in range(rows)]
    )
    return mid, radius


def singular_value_bounds(box_matrix, centre_matrix) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(lower, upper, S) of the singular values of every matrix in `box_matrix` (arb_mat n x n).

    The SVD is taken at the float midpoint M0 of `centre_matrix` (the ball of the matrix at
    the box centre); S are numpy's singular values of M0 (a sampled value, not a bound).
    """
    M0, _ = midpoint_and_radius(centre_matrix)
    rows, cols = box_matrix.nrows(), box_matrix.ncols()
    radius = np.array(
        [[float((box_matrix[r, c] - float(M0[r, c])).abs_upper()) for c in range(cols)] for r in range(rows)]
    )
    margin = spectral_norm_upper(radius)
    lower, upper, S = point_singular_values(M0)
    # lower - margin and upper + margin rounded outward in ball arithmetic.
    low = np.array([float((arb(float(v)) - margin).lower()) for v in lower])
    high = np.array([float((arb(float(v)) + margin).upper()) for v in upper])
    return np.maximum(low, 0.0), high, S
