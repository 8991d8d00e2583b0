"""The numbers of a workspace NLP at a batch of poses, as numpy arrays.

A = M and dA/dx at the poses from one compiled CasADi Function mapped over them
(extreme_rows.matrix_derivatives), the legs' squared lengths and joint-angle cosines with their
gradients likewise (pose_rows.geometry_derivatives); the extreme eigenvalues of A^T A by numpy's
batched eigh with their exact gradients d lambda_i = 2 (A v_i)^T (dA v_i)
(extreme_rows.eigen_derivatives: a cluster of equal eigenvalues gives the gradient of one member,
which the three-fold symmetry of a pose makes the gradient of all).
"""

from __future__ import annotations

import math
from functools import lru_cache

import casadi as ca
import numpy as np

from .extreme_rows import matrix_derivatives
from .pose_rows import PER_POSE, geometry_derivatives

#: Poses are evaluated in blocks of this many (a mapped Function per block size, built once).
BLOCK = 1024


def _bucket(count: int) -> int:
    """The size a set of `count` poses is padded to: one mapped Function serves several sizes."""
    return max(8, 8 * math.ceil(count / 8))


class _Kernel:
    """A Function(design (5), offset (6)) mapped over `count` poses, evaluated through one
    buffer kept with its numpy arrays (a new buffer per call cost about 0.1 ms, the
    evaluation of 8 poses less)."""

    def __init__(self, function: ca.Function, count: int, per_pose: tuple[int, ...]):
        mapped = function.map(f"{function.name()}_{count}", "serial", count, [0], [])
        self.design, self.offsets = np.zeros(5), np.zeros(6 * count)
        self.outputs = [np.zeros(count * size) for size in per_pose]
        self.buffer, self.evaluate = mapped.buffer()
        self.buffer.set_arg(0, memoryview(self.design))
        self.buffer.set_arg(1, memoryview(self.offsets))
        for index, output in enumerate(self.outputs):
            self.buffer.set_res(index, memoryview(output))

    def __call__(self, design, offsets) -> list[np.ndarray]:
        self.design[:] = design
        self.offsets[:] = offsets.ravel()
        self.evaluate()
        return self.outputs


@lru_cache(maxsize=64)
def _kernel(function: ca.Function, count: int, per_pose: tuple[int, ...]) -> _Kernel:
    return _Kernel(function, count, per_pose)


def _over_poses(function: ca.Function, design: np.ndarray, offsets: np.ndarray, per_pose: tuple[int, ...]):
    """The outputs of Function(design (5), offset (6)) at each offset (K, 6), flat per pose:
    a list of arrays (K, size) in CasADi's column-major order, evaluated in padded blocks."""
    count = len(offsets)
    outputs = [np.empty((count, size)) for size in per_pose]
    for start in range(0, count, BLOCK):
        block = offsets[start : start + BLOCK]
        size = _bucket(len(block))
        padded = np.empty((size, 6))
        padded[: len(block)], padded[len(block) :] = block, block[-1]
        parts = _kernel(function, size, per_pose)(design, padded)
        for output, part, s in zip(outputs, parts, per_pose):
            output[start : start + len(block)] = part.reshape(size, s)[: len(block)]
    return outputs


class PoseArrays:
    """M (K, n, n), dM/dx (K, 5, n, n), the 18 leg numbers q (K, 18) and dq/dx (K, 18, 5) of
    pose_rows (squared lengths, base cosines, platform cosines) at offsets (K, 6), for a
    design (5,), all in the NLP's unit; values alone for a pool check."""

    def __init__(self, matrix: ca.Function):
        self.n = matrix.size2_out(0)
        self._values = matrix_derivatives(matrix, 0)
        self._derivatives = matrix_derivatives(matrix, 1)
        self._geometry_values = geometry_derivatives(0)
        self._geometry = geometry_derivatives(1)

    def matrices(self, design, offsets):
        n = self.n
        a, da = _over_poses(self._derivatives, design, offsets, (n * n, 5 * n * n))
        # column-major per pose: A is [c, r]; d vec(A)/dx (n^2, 5) is [j, c, r]
        return a.reshape(-1, n, n).transpose(0, 2, 1), da.reshape(-1, 5, n, n).transpose(0, 1, 3, 2)

    def geometry(self, design, offsets):
        q, dq = _over_poses(self._geometry, design, offsets, (PER_POSE, 5 * PER_POSE))
        return q, dq.reshape(-1, 5, PER_POSE).transpose(0, 2, 1)

    def values(self, design, offsets):
        """(lambda (K, n) of M^T M ascending, nan where not finite; q (K, 18))."""
        n = self.n
        (a,) = _over_poses(self._values, design, offsets, (n * n,))
        (q,) = _over_poses(self._geometry_values, design, offsets, (PER_POSE,))
        at = a.reshape(-1, n, n)  # A^T per pose (column-major)
        gram = at @ np.swapaxes(at, 1, 2)  # A^T A (a batched matmul: faster than einsum)
        finite = np.all(np.isfinite(gram), axis=(1, 2))
        values = np.full((len(a), n), np.nan)
        values[finite] = np.linalg.eigvalsh(gram[finite])
        return values, q


def extreme_pairs(a: np.ndarray, da: np.ndarray, free: list[int]):
    """Smallest and largest eigenvalue (K, 2) of A_k^T A_k and their gradients (K, 2, p) in the
    `free` design columns, from A (K, n, n) and dA/dx (K, 5, n, n): d lambda = 2 (A v)^T (dA v)
    (extreme_rows.eigen_derivatives, both ends in one pass); nan for a non-finite A."""
    gram = np.swapaxes(a, 1, 2) @ a
    if not np.isfinite(gram).all():
        values = np.full((len(a), 2), np.nan)
        gradients = np.full((len(a), 2, len(free)), np.nan)
        finite = np.isfinite(gram).all(axis=(1, 2))
        if finite.any():
            values[finite], gradients[finite] = extreme_pairs(a[finite], da[finite], free)
        return values, gradients
    eigenvalues, vectors = np.linalg.eigh(gram)
    ends = vectors[:, :, [0, -1]]  # (K, n, 2)
    av = a @ ends  # (K, n, 2)
    dav = da[:, free] @ ends[:, None]  # (K, p, n, 2)
    return eigenvalues[:, [0, -1]], 2.0 * np.einsum("krm,kjrm->kmj", av, dav)
