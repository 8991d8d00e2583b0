"""The numbers of a workspace NLP at a batch of poses, as numpy arrays.

A = M at the poses from one compiled CasADi Function mapped over them
(extreme_rows.matrix_derivatives), the extreme eigenvalues of A^T A by numpy's batched eigh, and
their exact gradients d lambda_i = 2 (A v_i)^T (dA/dx v_i) from a second compiled Function of the
design, the pose and the eigenvectors v_i (extreme_gradients: dA/dx never leaves C). A cluster of
equal eigenvalues gives the gradient of one member, which the three-fold symmetry of a pose makes
the gradient of all (extreme_rows.eigen_derivatives). The legs' squared lengths and joint-angle
cosines with their gradients come the same way (pose_rows.geometry_derivatives, on
model.pose_geometry's numbers).
"""

from __future__ import annotations

import math
import threading
from functools import cache

import casadi as ca
import numpy as np

from ..compiled import compiled_function
from ..formulations.extreme_rows import matrix_derivatives
from ..formulations.pose_rows import PER_POSE, geometry_derivatives

#: Poses are evaluated in blocks of this many (a mapped Function per block size, built once).
BLOCK = 1024


def _bucket(count: int) -> int:
    """The size a set of `count` poses is padded to: one mapped Function serves several sizes."""
    return max(4, 4 * math.ceil(count / 4))


class _Kernel:
    """A Function(design (5), per-pose inputs ...) mapped over `count` poses, evaluated through
    one buffer kept with its numpy arrays (a new buffer per call cost about 0.1 ms, the
    evaluation of 8 poses less); inputs (sizes per pose) and outputs flat, pose-major."""

    def __init__(self, function: ca.Function, count: int, per_pose: tuple[int, ...], inputs: tuple[int, ...]):
        mapped = function.map(f"{function.name()}_{count}", "serial", count, [0], [])
        self.design = np.zeros(5)
        self.inputs = [np.zeros(count * size) for size in inputs]
        self.outputs = [np.zeros(count * size) for size in per_pose]
        self.buffer, self.evaluate = mapped.buffer()
        self.owner = None  # the PoseBatch whose offsets the buffer holds, if any
        self.buffer.set_arg(0, memoryview(self.design))
        for index, array in enumerate(self.inputs):
            self.buffer.set_arg(index + 1, memoryview(array))
        for index, output in enumerate(self.outputs):
            self.buffer.set_res(index, memoryview(output))

    def __call__(self, design, *inputs) -> list[np.ndarray]:
        self.design[:] = design
        for array, values in zip(self.inputs, inputs):
            array[:] = values.ravel()
        self.owner = None
        self.evaluate()
        return self.outputs


#: Kernels kept per thread, at most this many each (the oldest dropped first).
MAX_KERNELS = 64
_local = threading.local()


def _kernel(function: ca.Function, count: int, per_pose: tuple[int, ...], inputs: tuple[int, ...]) -> _Kernel:
    """This thread's kernel of `function` over `count` poses: its buffers are written, evaluated
    and read in one go, so two threads sharing one would read each other's numbers (and, seen,
    corrupt the heap); the compiled Function itself is shared."""
    kernels = getattr(_local, "kernels", None)
    if kernels is None:
        kernels = _local.kernels = {}
    key = (function, count, per_pose, inputs)
    kernel = kernels.get(key)
    if kernel is None:
        if len(kernels) >= MAX_KERNELS:
            del kernels[next(iter(kernels))]
        kernel = kernels[key] = _Kernel(function, count, per_pose, inputs)
    return kernel


def over_poses(function: ca.Function, design: np.ndarray, offsets: np.ndarray, per_pose: tuple[int, ...], *more):
    """The outputs of Function(design (5), offset (6), more ...) at each offset (K, 6) (and the
    rows (K, m) of each array of `more`), flat per pose: a list of arrays (K, size) in CasADi's
    column-major order, evaluated in padded blocks."""
    count = len(offsets)
    outputs = [np.empty((count, size)) for size in per_pose]
    inputs = (offsets,) + more
    sizes = tuple(array.shape[1] for array in inputs)
    for start in range(0, count, BLOCK):
        stop = min(start + BLOCK, count)
        size = _bucket(stop - start)
        kernel = _kernel(function, size, per_pose, sizes)
        padded = []
        for array in inputs:  # the last pose repeated up to the bucket's size
            block = np.empty((size, array.shape[1]))
            block[: stop - start], block[stop - start :] = array[start:stop], array[stop - 1]
            padded.append(block)
        parts = kernel(design, *padded)
        for output, part, s in zip(outputs, parts, per_pose):
            output[start:stop] = part.reshape(size, s)[: stop - start]
    return outputs


class PoseBatch:
    """Offsets (K, 6) evaluated at many designs (one NLP's poses): written into a kernel's
    buffer once, and again only after another batch or call used that kernel (the wrapping
    of each call cost more than the evaluation of a few poses)."""

    def __init__(self, offsets):
        self.offsets = np.ascontiguousarray(offsets, dtype=float).reshape(-1, 6)
        self.count = len(self.offsets)

    def outputs(self, function: ca.Function, design, per_pose: tuple[int, ...], extra=None) -> list[np.ndarray]:
        """As over_poses(function, design, offsets, per_pose[, extra]), copies of the outputs."""
        count = self.count
        if count == 0 or count > BLOCK:
            return over_poses(function, design, self.offsets, per_pose, *(() if extra is None else (extra,)))
        size = _bucket(count)
        kernel = _kernel(function, size, per_pose, (6,) if extra is None else (6, extra.shape[1]))
        if kernel.owner is not self:
            padded = kernel.inputs[0].reshape(size, 6)
            padded[:count], padded[count:] = self.offsets, self.offsets[-1]
            kernel.owner = self
        if extra is not None:
            kernel.inputs[1][: extra.size] = extra.ravel()  # the padding poses' stay: unread
        kernel.design[:] = design
        kernel.evaluate()
        return [output.reshape(size, s)[:count].copy() for output, s in zip(kernel.outputs, per_pose)]


def pose_batch(poses) -> PoseBatch:
    return poses if isinstance(poses, PoseBatch) else PoseBatch(poses)


@cache
def extreme_gradients(matrix: ca.Function) -> ca.Function:
    """Function(design (5), offset (6), V (n, 2)) -> the gradients (2, 5) of v_m^T A^T A v_m with
    each column v_m of V held fixed, 2 (A v_m)^T (dA/dx v_m): for the unit eigenvectors of the
    extreme eigenvalues, those eigenvalues' exact gradients; compiled and cached when possible."""
    n = matrix.size2_out(0)
    design, offset = ca.SX.sym("design", 5), ca.SX.sym("offset", 6)
    vectors = ca.SX.sym("vectors", n, 2)
    squares = ca.sum1((matrix(design, offset) @ vectors) ** 2)  # (1, 2)
    gradients = ca.densify(ca.cse(ca.jacobian(squares.T, design)))
    return compiled_function(ca.Function(f"{matrix.name()}_extreme_gradients", [design, offset, vectors], [gradients]))


class PoseArrays:
    """At offsets (K, 6) for a design (5,), all in the NLP's unit: the extreme eigenvalues of
    M^T M with their gradients, the 18 leg numbers q (K, 18) of pose_rows (squared lengths,
    base cosines, platform cosines) with dq/dx (K, 18, 5); values alone for a pool check."""

    def __init__(self, matrix: ca.Function):
        self.n = matrix.size2_out(0)
        self._values = matrix_derivatives(matrix, 0)
        self._extreme_gradients = extreme_gradients(matrix)
        self._geometry_values = geometry_derivatives(0)
        self._geometry = geometry_derivatives(1)

    def extremes(self, design, poses, free: list[int]):
        """Smallest and largest eigenvalue (K, 2) of A_k^T A_k and their gradients (K, 2, p) in
        the `free` design columns: numpy's batched eigh, then d lambda = 2 (A v)^T (dA v) for
        each end's eigenvector v from a compiled Function of (design, offset, v) (extreme_gradients:
        no dA/dx leaves C); nan for a pose with non-finite entries. poses: offsets (K, 6) or a PoseBatch."""
        batch = pose_batch(poses)
        values, ends = self.extreme_values(design, batch)
        return values, self.gradients_of_extremes(design, batch, values, ends, free)

    def extreme_values(self, design, batch: PoseBatch):
        """The values stage of `extremes`: the eigenvalues (K, 2) (nan where not finite) and
        their unit eigenvectors (K, 2, n), one per row."""
        n, count = self.n, batch.count
        (flat,) = batch.outputs(self._values, design, (n * n,))
        at = flat.reshape(-1, n, n)  # A^T per pose (column-major)
        gram = at @ np.swapaxes(at, 1, 2)
        values = np.full((count, 2), np.nan)
        ends = np.zeros((count, 2, n))  # the ends' eigenvectors, one per row
        finite = np.isfinite(gram).all(axis=(1, 2))
        if finite.all():
            eigenvalues, vectors = np.linalg.eigh(gram)
            values[:], ends[:] = eigenvalues[:, [0, -1]], np.swapaxes(vectors[:, :, [0, -1]], 1, 2)
        elif finite.any():
            eigenvalues, vectors = np.linalg.eigh(gram[finite])
            values[finite], ends[finite] = eigenvalues[:, [0, -1]], np.swapaxes(vectors[:, :, [0, -1]], 1, 2)
        return values, ends

    def gradients_of_extremes(self, design, batch: PoseBatch, values, ends, free: list[int]) -> np.ndarray:
        """The gradients stage of `extremes`: (K, 2, p) from extreme_values' eigenvalues and
        eigenvectors at the same design and batch; nan where the eigenvalues are."""
        (flat,) = batch.outputs(self._extreme_gradients, design, (10,), ends.reshape(batch.count, 2 * self.n))
        gradients = flat.reshape(batch.count, 5, 2).transpose(0, 2, 1)[:, :, free]  # column-major (2, 5)
        gradients[np.isnan(values).any(axis=1)] = np.nan
        return gradients

    def geometry_values(self, design, batch: PoseBatch) -> np.ndarray:
        """q (K, 18) alone at a PoseBatch (the values stage of `geometry`)."""
        return batch.outputs(self._geometry_values, design, (PER_POSE,))[0]

    def geometry(self, design, poses):
        """q (K, 18) and dq/dx (K, 18, 5) at offsets (K, 6) or a PoseBatch."""
        q, dq = pose_batch(poses).outputs(self._geometry, design, (PER_POSE, 5 * PER_POSE))
        return q, dq.reshape(-1, 5, PER_POSE).transpose(0, 2, 1)

    def leg_numbers(self, design, offsets) -> np.ndarray:
        """q (K, 18) alone at offsets (K, 6) (a cost that needs no M)."""
        return over_poses(self._geometry_values, design, offsets, (PER_POSE,))[0]

    def values(self, design, offsets):
        """(lambda (K, n) of M^T M ascending, nan where not finite; q (K, 18))."""
        n = self.n
        (a,) = over_poses(self._values, design, offsets, (n * n,))
        (q,) = over_poses(self._geometry_values, design, offsets, (PER_POSE,))
        at = a.reshape(-1, n, n)  # A^T per pose (column-major)
        gram = at @ np.swapaxes(at, 1, 2)  # A^T A (a batched matmul: faster than einsum)
        finite = np.all(np.isfinite(gram), axis=(1, 2))
        values = np.full((len(a), n), np.nan)
        values[finite] = np.linalg.eigvalsh(gram[finite])
        return values, q
