"""A mean over many poses of a function of the extreme singular values, as one NLP expression
with exact value, gradient and Hessian, from a numeric eigen-decomposition (no slack variables:
the NLP does not grow with the pose count).

For a simple eigenvalue lambda_i of X(x) = A(x)^T A(x) with eigenvectors v_j of X(x0),
perturbation theory gives, with w_j(x) = v_j^T X(x) v_i,

    lambda_i(x) = w_i(x) + sum_{j != i} w_j(x)^2 / (lambda_i - lambda_j) + O(|x - x0|^3).

The right-hand side, with v_j and lambda_j numbers from numpy's eigh at x0, has at x0 the
value, gradient and Hessian of lambda_i (w_j(x0) = 0 for j != i); its gradient and Hessian in
x are CasADi's AD of one pose, summed over the poses in one compiled pass. The mean enters the
NLP as a Callback whose Jacobian is a Callback of the gradient, whose Jacobian is one of the
Hessian, each evaluated at the point asked for. Pairs j within a cluster of equal eigenvalues
(the double eigenvalues of a pose that keeps the three-fold symmetry) are left out: there the
symmetry makes w_j vanish to first order. sigma = sqrt(lambda). Where the largest or smallest
eigenvalue of a pose is multiple by accident the mean has a kink.
"""

from __future__ import annotations

import casadi as ca
import numpy as np

from ..compiled import compiled_function, find_compiler, notice

#: Eigenvalues closer than this (relative to the largest) form one cluster.
CLUSTER_RTOL = 1e-9
#: From this many matrices the per-matrix function and its derivatives are compiled to C
#: (CasADi's jit with the machine's compiler, once per process): at 65 poses of the box the
#: Hessian then takes 3.9 against 16.4 ms, for about 7 s of compiling, which five solves repay
#: from about 400 poses on.
COMPILE_COUNT = 500


def second_order_weights(eigenvalues: np.ndarray, index: int) -> np.ndarray:
    """1 / (lambda_index - lambda_j) per pose (N, n), 0 for j in lambda_index's cluster."""
    gaps = eigenvalues[:, [index]] - eigenvalues
    scale = np.abs(eigenvalues).max(axis=1, keepdims=True)
    clustered = np.abs(gaps) <= CLUSTER_RTOL * np.maximum(scale, 1e-300)
    with np.errstate(divide="ignore"):
        return np.where(clustered, 0.0, 1.0 / np.where(clustered, 1.0, gaps))


def _decomposition(stacked: np.ndarray, rows: int, cols: int, count: int):
    """Matrices [A_0 | A_1 | ...] (rows, cols * count) -> eigenvectors [V_0 | ...] (cols, cols * count)
    of A_k^T A_k (ascending eigenvalues) and the second-order weights (cols, count) of the
    smallest and of the largest eigenvalue (NaN for a matrix with non-finite entries)."""
    matrices = np.asarray(stacked).reshape(rows, count, cols).transpose(1, 0, 2)
    gram = np.einsum("nki,nkj->nij", matrices, matrices)
    finite = np.all(np.isfinite(gram), axis=(1, 2))
    values = np.full((count, cols), np.nan)
    vectors = np.full((count, cols, cols), np.nan)
    # eigh of A^T A: half the time of a full SVD; the values come from A itself (_pose_term)
    values[finite], vectors[finite] = np.linalg.eigh(gram[finite])
    low, high = second_order_weights(values, 0), second_order_weights(values, -1)
    return vectors.transpose(1, 0, 2).reshape(cols, -1), low.T, high.T


def _pose_term(matrix: ca.Function, term) -> ca.Function:
    """Function(inputs of `matrix`, V, weights_min, weights_max) -> term(sigma_max, sigma_min) of
    A = matrix(inputs), its singular values exact to second order at the decomposition's point."""
    inputs = [ca.SX.sym(f"in{i}", matrix.sparsity_in(i)) for i in range(matrix.n_in())]
    a = matrix(*inputs)
    cols = a.shape[1]
    vectors, low, high = ca.SX.sym("V", cols, cols), ca.SX.sym("weights_min", cols), ca.SX.sym("weights_max", cols)
    product = a @ vectors

    def eigenvalue(index, weights):
        w = product.T @ product[:, index]  # w_j = v_j^T X v_i
        return w[index] + ca.dot(weights, w**2)

    value = term(ca.sqrt(eigenvalue(cols - 1, high)), ca.sqrt(eigenvalue(0, low)))
    return ca.Function("pose_term", [*inputs, vectors, low, high], [value])


def _compiled(function: ca.Function) -> ca.Function:
    """`function` and the derivatives CasADi makes of it, compiled to C; itself without a compiler."""
    compiler = find_compiler()
    if compiler is None:
        notice("no C compiler found (set CC); the singular-value functions stay interpreted")
        return function
    options = {
        "jit": True,
        "compiler": "shell",
        "jit_options": {"compiler": compiler, "flags": ["-O1", "-ffp-contract=off"]},
    }
    inputs = function.sx_in()
    return ca.Function(
        function.name(),
        inputs,
        function.call(inputs),
        function.name_in(),
        function.name_out(),
        options | {"der_options": options},
    )


class _MeanOverPoses(ca.Callback):
    """design (n, 1) -> mean_k term_k (order 0), its gradient (1, n) (order 1) or Hessian (n, n)
    (order 2), evaluated numerically. Each order's Jacobian is the next order, so CasADi's AD
    never unrolls the poses: memory stays that of the inputs (an MX Hessian through a map of
    15625 poses took 1 GB to build)."""

    def __init__(self, evaluate, size: int, order: int, name: str):
        ca.Callback.__init__(self)
        self.evaluate, self.size, self.order = evaluate, size, order
        self.derivative = None  # kept here: CasADi holds only a reference to a Callback
        self.construct(f"{name}_{order}", {})

    def get_n_in(self):
        return 1

    def get_n_out(self):
        return 1

    def get_sparsity_in(self, i):
        return ca.Sparsity.dense(self.size, 1)

    def get_sparsity_out(self, i):
        return ca.Sparsity.dense(*[(1, 1), (1, self.size), (self.size, self.size)][self.order])

    def eval(self, args):
        return [self.evaluate(np.array(args[0]).ravel(), self.order)[self.order]]

    def has_jacobian(self):
        return self.order < 2

    def get_jacobian(self, name, inames, onames, opts):
        if self.derivative is None:
            self.derivative = _MeanOverPoses(self.evaluate, self.size, self.order + 1, self.name())
        design, output = ca.MX.sym(inames[0], self.size, 1), ca.MX.sym(inames[1], self.sparsity_out(0))
        return ca.Function(name, [design, output], [self.derivative(design)], inames, onames)


def _per_pose_derivatives(matrix: ca.Function, term, order: int = 2) -> ca.Function:
    """`_pose_term` with its gradient and (order 2) Hessian in the design (the first input of `matrix`)."""
    function = _pose_term(matrix, term)
    inputs = function.sx_in()
    value = function.call(inputs)[0]
    if order < 2:
        return ca.Function("pose_term_gradient", inputs, [value, ca.gradient(value, inputs[0]).T])
    hessian, gradient = ca.hessian(value, inputs[0])
    return ca.Function("pose_term_derivatives", inputs, [value, gradient.T, hessian])


def mean_over_matrices(term, matrix: ca.Function, offsets: np.ndarray, design: ca.MX, order: int = 2) -> ca.MX:
    """mean_k term(sigma_max(A_k), sigma_min(A_k)) (MX scalar) for A_k = matrix(design, offsets[k]),
    `term` an SX expression of the two singular values, offsets (N, m) numbers; exact value,
    gradient and Hessian in the design. Compiled to C from COMPILE_COUNT poses on. order: what
    one pass at a new point computes (2: all three, as IPOPT asks; 1: no Hessian until asked)."""
    count = len(offsets)
    rows, cols = matrix.size1_out(0), matrix.size2_out(0)
    columns = np.ascontiguousarray(np.asarray(offsets, dtype=float).T)
    matrices = matrix.map(count)
    summed: dict[int, ca.Function] = {}  # by order
    last: dict = {}
    first = order

    def mapped(order: int) -> ca.Function:
        if order not in summed:
            derivatives = _per_pose_derivatives(matrix, term, order)
            if order < 2:
                derivatives = compiled_function(derivatives)  # small: compiled once, cached on disk
            elif count >= COMPILE_COUNT:
                derivatives = _compiled(derivatives)
            summed[order] = derivatives.map(f"summed_pose_terms{order}", "serial", count, [0], list(range(order + 1)))
        return summed[order]

    mapped(2 if first >= 2 else 1)  # the order used at every point built now, with the NLP

    def evaluate(values: np.ndarray, wanted: int = 2):
        # value, gradient and Hessian come from one pass; IPOPT asks for them at the same point,
        # a solver without Hessians (SLSQP) never for the Hessian
        key = values.tobytes()
        if last.get("key") != key or last["order"] < wanted:
            order = 2 if max(wanted, first) >= 2 else 1
            vectors, low, high = _decomposition(np.array(matrices(values, columns)), rows, cols, count)
            total = mapped(order)(values, columns, vectors, low, high)
            parts = [np.array(v) / count for v in total]
            last.update(key=key, order=order, value=parts + [None] * (3 - len(parts)))
        return last["value"]

    mean = _MeanOverPoses(evaluate, design.numel(), 0, f"mean_over_{count}_poses")
    _alive.append(mean)
    return mean(design)


#: Callbacks of built NLPs, kept alive with the process (CasADi holds only references).
_alive: list = []
