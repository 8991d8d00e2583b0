"""Per-pose rows on the extreme singular values, with exact value, Jacobian and Hessian.

For poses k (offsets given per solve) and A_k = matrix(design, offset_k), the rows are

    r_k = c_max log lambda_max(X_k) + c_min log lambda_min(X_k),   X_k = A_k^T A_k,

or the same without the logs (log cond(A_k)^2: (1, -1) with logs; sigma_min(A_k)^2: (0, 1)
without). For a simple eigenvalue lambda_i with
eigenvectors v_m of X and X_j = dX/dx_j (perturbation theory, as in singular_vectors.py):

    d lambda_i / dx_j = v_i^T X_j v_i,
    d2 lambda_i / dx_j dx_l = v_i^T X_jl v_i + 2 sum_{m not in i's cluster} c_mj c_ml / (lambda_i - lambda_m),

with c_mj = v_m^T X_j v_i; pairs within a cluster of equal eigenvalues are left out (there the
three-fold symmetry of a pose makes c_mj vanish). A, dA/dx and d2A/dx2 at the poses come from
one compiled, disk-cached CasADi Function mapped over them (compiled.compiled_function), the
eigen-decomposition and the sums above from batched numpy, once per point the solver asks for.
So the NLP holds the design and one epigraph variable per cost whatever the pose count, and no
slack factors.
"""

from __future__ import annotations

from functools import cache

import casadi as ca
import numpy as np

from ..compiled import compiled_function
from .singular_vectors import second_order_weights


@cache
def matrix_derivatives(matrix: ca.Function, order: int = 2) -> ca.Function:
    """Function(design (5), offset (6)) -> A (n, n), (order >= 1) d vec(A) / d design (n^2, 5)
    and (order 2) d vec(d vec(A) / d design) / d design (5 n^2, 5), all dense (numpy reads the
    buffers), compiled and cached when possible."""
    design, offset = ca.SX.sym("design", matrix.sparsity_in(0)), ca.SX.sym("offset", matrix.sparsity_in(1))
    a = matrix(design, offset)
    outputs = [a, ca.jacobian(ca.vec(a), design)][: order + 1]
    if order == 2:
        outputs.append(ca.jacobian(ca.vec(outputs[1]), design))
    outputs = [ca.densify(ca.cse(m)) for m in outputs]
    function = ca.Function(f"{matrix.name()}_derivatives{order}", [design, offset], outputs)
    return compiled_function(function)


def eigen_derivatives(a, da, d2a, indices=(0, -1)):
    """Per index i of `indices`: eigenvalue lambda_i (K,) of X_k = A_k^T A_k (ascending order)
    and its exact gradient (K, p) and Hessian (K, p, p), from A (K, n, n), dA/dx (K, p, n, n)
    and d2A/dx2 (K, p, p, n, n) (None: no Hessian, returned as None); nan for a pose with
    non-finite entries."""
    count, n = a.shape[0], a.shape[2]
    gram = np.einsum("kri,krj->kij", a, a)
    finite = np.all(np.isfinite(gram), axis=(1, 2))
    values = np.full((count, n), np.nan)
    vectors = np.full((count, n, n), np.nan)
    values[finite], vectors[finite] = np.linalg.eigh(gram[finite])
    av = a @ vectors  # columns A v_m
    out = []
    if d2a is None:
        for index in indices:
            du = da @ vectors[:, None, :, index, None]  # A_j v_i (K, p, n, 1)
            gradient = 2.0 * np.einsum("kr,kjr->kj", av[:, :, index], du[..., 0])
            out.append((values[:, index], gradient, None))
        return out
    dav = da @ vectors[:, None]  # columns A_j v_m
    for index in indices:
        weights = second_order_weights(values, index)  # (K, n), 0 within the cluster of lambda_i
        u = av[:, :, index]  # A v_i
        du = dav[:, :, :, index]  # A_j v_i
        gradient = 2.0 * np.einsum("kr,kjr->kj", u, du)
        coupling = np.einsum("kjrm,kr->kjm", dav, u) + np.einsum("krm,kjr->kjm", av, du)  # c_mj
        d2u = d2a @ vectors[:, None, None, :, index, None]  # A_jl v_i (K, p, p, n, 1)
        hessian = 2.0 * (
            np.einsum("kr,kjlr->kjl", u, d2u[..., 0])
            + np.einsum("kjr,klr->kjl", du, du)
            + np.einsum("kjm,klm->kjl", coupling * weights[:, None, :], coupling)
        )
        out.append((values[:, index], gradient, hessian))
    return out


def _log_parts(value, gradient, hessian):
    """log lambda with its gradient and Hessian (None: none), from lambda's."""
    with np.errstate(divide="ignore", invalid="ignore"):
        g = gradient / value[:, None]
        if hessian is None:
            return np.log(value), g, None
        return np.log(value), g, hessian / value[:, None, None] - np.einsum("kj,kl->kjl", g, g)


class RowsCallback(ca.Callback):
    """(design (5, 1), offsets (6P, 1)) -> R rows (R, 1) (order 0), their Jacobian in the design
    (R, 5) (order 1) or that Jacobian's Jacobian (5R, 5) (order 2), from
    `evaluate(design, offsets, order)` -> [value, jacobian, d vec(jacobian) / d design][: order + 1]
    (a solver without Hessians never pays for them); the offsets of the P poses are parameters
    (no derivatives)."""

    def __init__(self, evaluate, rows: int, poses: int, order: int, name: str):
        ca.Callback.__init__(self)
        self.evaluate, self.rows, self.poses, self.order, self.base_name = evaluate, rows, poses, order, name
        self.derivative = None  # kept here: CasADi holds only a reference to a Callback
        self.construct(f"{name}_{order}", {})

    def get_n_in(self):
        return 2

    def get_n_out(self):
        return 1

    def get_sparsity_in(self, i):
        return ca.Sparsity.dense(5 if i == 0 else 6 * self.poses, 1)

    def get_sparsity_out(self, i):
        return ca.Sparsity.dense(*[(self.rows, 1), (self.rows, 5), (5 * self.rows, 5)][self.order])

    def eval(self, args):
        return [self.evaluate(args[0].full().ravel(), args[1].full().ravel(), self.order)[self.order]]

    def has_jacobian(self):
        return self.order < 2

    def get_jacobian(self, name, inames, onames, opts):
        if self.derivative is None:
            self.derivative = RowsCallback(self.evaluate, self.rows, self.poses, self.order + 1, self.base_name)
        design = ca.MX.sym(inames[0], 5, 1)
        offsets = ca.MX.sym(inames[1], 6 * self.poses, 1)
        output = ca.MX.sym(inames[2], self.sparsity_out(0))
        size = self.sparsity_out(0).numel()
        return ca.Function(
            name,
            [design, offsets, output],
            [self.derivative(design, offsets), ca.MX(size, 6 * self.poses)],
            inames,
            onames,
        )


def read_buffers(function: ca.Function, inputs, sizes) -> list[np.ndarray]:
    """Evaluate `function` on numpy inputs through its buffers: flat outputs of `sizes` doubles
    (column-major, as CasADi stores them); a DM conversion of large outputs takes several times
    the evaluation itself."""
    inputs = [np.ascontiguousarray(value, dtype=float) for value in inputs]
    outputs = [np.empty(size) for size in sizes]
    buffer, evaluate = function.buffer()
    for index, value in enumerate(inputs):
        buffer.set_arg(index, memoryview(value))
    for index, value in enumerate(outputs):
        buffer.set_res(index, memoryview(value))
    evaluate()
    return outputs


class ExtremeRows:
    """The rows r_k of `matrix` (Function(design (5), offset (6)) -> A) at K poses as an MX
    expression of the design with exact derivatives; `values` gives the numbers alone."""

    def __init__(
        self, matrix: ca.Function, count: int, coefficients: tuple[float, float, bool], name: str, order: int = 2
    ):
        # order: what one pass at a new point computes (2: value, Jacobian and Hessian, for
        # IPOPT's exact Hessian; 1: no Hessian until one is asked for, for SLSQP)
        self.count, self.coefficients, self.logarithmic = count, coefficients[:2], bool(coefficients[2])
        self.order = order
        self.n = matrix.size2_out(0)
        self._matrix = matrix
        self._derivatives: dict[int, ca.Function] = {}  # by order, mapped over the poses
        self._mapped(order)  # the order used at every point built now, with the NLP (the other one if ever asked)
        self.matrices = matrix.map(count)
        self._last: dict = {}
        self.callback = RowsCallback(self._evaluate, count, count, 0, name)

    def __call__(self, design: ca.MX, offsets: ca.MX) -> ca.MX:
        return self.callback(design, offsets)

    def values(self, design: np.ndarray, offsets: np.ndarray) -> np.ndarray:
        """The rows (K,) at a numeric design (5,) and offsets (6K,) in the NLP's unit; nan where
        a pose is singular."""
        n, count = self.n, self.count
        stacked = self.matrices(np.asarray(design, float), np.asarray(offsets, float).reshape(count, 6).T).full()
        a = stacked.reshape(n, count, n).transpose(1, 0, 2)
        finite = np.all(np.isfinite(a), axis=(1, 2))
        sigma = np.full((count, n), np.nan)
        sigma[finite] = np.linalg.svd(a[finite], compute_uv=False)
        c_max, c_min = self.coefficients
        if not self.logarithmic:
            return c_max * sigma[:, 0] ** 2 + c_min * sigma[:, -1] ** 2
        with np.errstate(divide="ignore", invalid="ignore"):
            logs = 2.0 * np.log(np.where(sigma > 0, sigma, np.nan))
        return c_max * logs[:, 0] + c_min * logs[:, -1]

    def derivative_parts(self, design: np.ndarray, offsets: np.ndarray, order: int = 2):
        """A (K, n, n), dA/dx (K, 5, n, n), d2A/dx2 (K, 5, 5, n, n) (None below order 2) at a
        numeric design and offsets (6K,)."""
        n, count = self.n, self.count
        order = 1 if order < 2 else 2
        sizes = (count * n * n, count * 5 * n * n, count * 25 * n * n)[: order + 1]
        outputs = read_buffers(self._mapped(order), [design, offsets], sizes)
        # column-major outputs: A (n, n K) is [k, c, r]; d vec(A)/dx (n^2, 5 K) is [k, j, c, r];
        # its Jacobian (5 n^2, 5 K), row r + n c + n^2 j, column 5 k + l, is [k, l, j, c, r]
        a = outputs[0].reshape(count, n, n).transpose(0, 2, 1)
        da = outputs[1].reshape(count, 5, n, n).transpose(0, 1, 3, 2)
        d2a = outputs[2].reshape(count, 5, 5, n, n).transpose(0, 2, 1, 4, 3) if order == 2 else None
        return a, da, d2a

    def _mapped(self, order: int) -> ca.Function:
        """A, dA/dx (and d2A/dx2 at order 2) mapped over the K poses for one design."""
        order = 1 if order < 2 else 2
        if order not in self._derivatives:
            function = matrix_derivatives(self._matrix, order)
            self._derivatives[order] = function.map(f"pose_derivatives{order}", "serial", self.count, [0], [])
        return self._derivatives[order]

    def _evaluate(self, design: np.ndarray, offsets: np.ndarray, order: int = 2):
        """[rows (K, 1), Jacobian (K, 5), d vec(Jacobian) / d design (5K, 5)], the last None below
        order 2; one pass serves every order up to the one computed, at one point."""
        key = design.tobytes() + offsets.tobytes()
        if self._last.get("key") != key or self._last["order"] < order:
            order = 2 if max(order, self.order) >= 2 else 1
            parts = self.derivative_parts(design, offsets, order)
            value = np.zeros(self.count)
            gradient = np.zeros((self.count, 5))
            hessian = np.zeros((self.count, 5, 5)) if order == 2 else None
            used = [(c, i) for c, i in zip(self.coefficients, (-1, 0)) if c]
            for (coefficient, _), eigen in zip(used, eigen_derivatives(*parts, [i for _, i in used])):
                v, g, h = _log_parts(*eigen) if self.logarithmic else eigen
                value = value + coefficient * v
                gradient = gradient + coefficient * g
                if hessian is not None:
                    hessian = hessian + coefficient * h
            # d vec(J) / d design, vec(J)[k + K j] = dr_k / dx_j: row j K + k, column l
            stacked = None if hessian is None else hessian.transpose(1, 0, 2).reshape(5 * self.count, 5)
            self._last.update(key=key, order=order, value=[value.reshape(-1, 1), gradient, stacked])
        return self._last["value"]
