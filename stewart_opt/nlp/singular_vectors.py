"""Extreme singular values of many matrices as NLP expressions with exact first and second
derivatives, from a numeric eigen-decomposition (no slack variables: the NLP does not grow with
the pose count).

For a simple eigenvalue lambda_i of X(x) = A(x)^T A(x) with eigenvectors v_j of X(x0),
perturbation theory gives, with w_j(x) = v_j^T X(x) v_i,

    lambda_i(x) = w_i(x) + sum_{j != i} w_j(x)^2 / (lambda_i - lambda_j) + O(|x - x0|^3).

The right-hand side, with v_j and lambda_j numbers from the decomposition at x0 (a Callback
that CasADi differentiates as a constant), has at x0 the value, gradient and Hessian of
lambda_i: w_j(x0) = 0 for j != i. Every NLP function is evaluated at the point where the
decomposition is made, so IPOPT sees exact derivatives. Pairs j within a cluster of equal
eigenvalues (the double eigenvalues of a pose that keeps the three-fold symmetry) are left
out: there the symmetry makes w_j vanish to first order. sigma = sqrt(lambda). Where the
largest or smallest eigenvalue of a pose is multiple by accident the function has a kink.
"""

from __future__ import annotations

from functools import cache

import casadi as ca
import numpy as np

#: Eigenvalues closer than this (relative to the largest) form one cluster.
CLUSTER_RTOL = 1e-9


def second_order_weights(eigenvalues: np.ndarray, index: int) -> np.ndarray:
    """1 / (lambda_index - lambda_j) per pose (N, n), 0 for j in lambda_index's cluster."""
    gaps = eigenvalues[:, [index]] - eigenvalues
    scale = np.abs(eigenvalues).max(axis=1, keepdims=True)
    clustered = np.abs(gaps) <= CLUSTER_RTOL * np.maximum(scale, 1e-300)
    with np.errstate(divide="ignore"):
        return np.where(clustered, 0.0, 1.0 / np.where(clustered, 1.0, gaps))


class _EigenDecomposition(ca.Callback):
    """Matrices [A_0 | A_1 | ...] (rows, n * count) -> eigenvectors [V_0 | ...] (n, n * count) of
    A_k^T A_k (ascending eigenvalues) and the second-order weights (n, count) of the smallest
    and of the largest eigenvalue; differentiated as constants."""

    def __init__(self, rows: int, cols: int, count: int):
        ca.Callback.__init__(self)
        self.rows, self.cols, self.count = rows, cols, count
        self.construct(f"eigen_decomposition_{rows}x{cols}x{count}", {})

    def get_n_in(self):
        return 1

    def get_n_out(self):
        return 3

    def get_sparsity_in(self, i):
        return ca.Sparsity.dense(self.rows, self.cols * self.count)

    def get_sparsity_out(self, i):
        return ca.Sparsity.dense(self.cols, self.cols * self.count if i == 0 else self.count)

    def eval(self, args):
        stacked = np.array(args[0]).reshape(self.rows, self.count, self.cols).transpose(1, 0, 2)
        gram = np.einsum("nki,nkj->nij", stacked, stacked)
        finite = np.all(np.isfinite(gram), axis=(1, 2))
        values = np.full((self.count, self.cols), np.nan)
        vectors = np.full((self.count, self.cols, self.cols), np.nan)
        values[finite], vectors[finite] = np.linalg.eigh(gram[finite])
        low, high = second_order_weights(values, 0), second_order_weights(values, -1)
        return [vectors.transpose(1, 0, 2).reshape(self.cols, -1), low.T, high.T]

    def has_jacobian(self):
        return True

    def get_jacobian(self, name, inames, onames, opts):
        nominal = [ca.MX.sym(inames[0], self.sparsity_in(0))]
        nominal += [ca.MX.sym(n, self.sparsity_out(i)) for i, n in enumerate(inames[1:])]
        numel = self.sparsity_in(0).numel()
        zeros = [ca.MX(ca.Sparsity(self.sparsity_out(i).numel(), numel)) for i in range(3)]
        return ca.Function(name, nominal, zeros, inames, onames)


@cache
def _decomposition(rows: int, cols: int, count: int) -> _EigenDecomposition:
    # cached: a Function that calls a Callback needs the Python object alive as long as it is
    return _EigenDecomposition(rows, cols, count)


def _extreme_eigenvalues(matrix: ca.Function) -> ca.Function:
    """Function(inputs of `matrix`, V, weights_min, weights_max) -> (lambda_min, lambda_max) of
    A^T A with A = matrix(inputs), exact to second order at the decomposition's point."""
    inputs = [ca.SX.sym(f"in{i}", matrix.sparsity_in(i)) for i in range(matrix.n_in())]
    a = matrix(*inputs)
    cols = a.shape[1]
    vectors, low, high = ca.SX.sym("V", cols, cols), ca.SX.sym("weights_min", cols), ca.SX.sym("weights_max", cols)
    product = a @ vectors

    def eigenvalue(index, weights):
        w = product.T @ product[:, index]  # w_j = v_j^T X v_i
        return w[index] + ca.dot(weights, w**2)

    return ca.Function(
        "extreme_eigenvalues", [*inputs, vectors, low, high], [eigenvalue(0, low), eigenvalue(cols - 1, high)]
    )


def extreme_singular_values(matrix: ca.Function, count: int, *arguments) -> tuple[ca.MX, ca.MX]:
    """(sigma_max (1, count), sigma_min (1, count)) of the matrices A_k = matrix(arguments, column k)
    (`matrix` an SX Function of one column of each argument; arguments MX, one column or `count`)."""
    rows, cols = matrix.size1_out(0), matrix.size2_out(0)
    stacked = matrix.map(count)(*arguments)
    vectors, low, high = _decomposition(rows, cols, count)(stacked)
    lam_min, lam_max = _extreme_eigenvalues(matrix).map(count)(*arguments, vectors, low, high)
    return ca.sqrt(lam_max), ca.sqrt(lam_min)
