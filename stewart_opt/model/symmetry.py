"""Three-fold symmetry of the semi-regular platform and the block form of X = M^T M.

Turning the whole neutral-pose manipulator by 120 deg about z maps leg i to leg i + 2 and,
for a symmetric choice of T (default B1, B3, B5), T_j to T_sigma(j). M is equivariant, so
X = M^T M commutes with the fixed 9x9 map P: t_sigma(j) <- Rz(120) t_j. In a basis adapted
to P, X splits into a real 3x3 block (P = 1) and a Hermitian 3x3 block (P = e^{2 pi i/3})
whose every eigenvalue is an eigenvalue of X twice. The smooth reformulations work on the
blocks: this removes the eigenvalue pairs the symmetry forces, which would otherwise make
the slack factorisations degenerate at every design. The basis does not depend on the design.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .three_points import ThreePoints

_C, _S = math.cos(2 * math.pi / 3), math.sin(2 * math.pi / 3)
ROTATION_120 = np.array([[_C, -_S, 0.0], [_S, _C, 0.0], [0.0, 0.0, 1.0]])


@dataclass(frozen=True)
class SpectralBlock:
    """Orthonormal basis (9, n) of an invariant subspace of X; each eigenvalue of the block
    basis^H X basis is an eigenvalue of X `multiplicity` times."""

    basis: np.ndarray
    multiplicity: int

    @property
    def real(self) -> bool:
        return not np.iscomplexobj(self.basis)

    @property
    def size(self) -> int:
        return self.basis.shape[1]


def point_permutation(three_points: ThreePoints) -> tuple[int, int, int] | None:
    """sigma with Rz(120) T_j = T_sigma(j) for every j, or None if the T choice is not symmetric."""
    if three_points.joints is not None:
        joints = list(three_points.joints)
        images = [(j + 1) % 6 + 1 for j in joints]  # joint j -> joint j + 2 (1-based, mod 6)
        if sorted(images) != sorted(joints):
            return None
        return tuple(joints.index(image) for image in images)
    points = np.array(three_points.coordinates)
    sigma = []
    for point in points:
        image = ROTATION_120[:2, :2] @ point
        match = np.flatnonzero(np.linalg.norm(points - image, axis=1) <= 1e-9 * max(1.0, np.abs(points).max()))
        if match.size != 1:
            return None
        sigma.append(int(match[0]))
    return tuple(sigma) if sorted(sigma) == [0, 1, 2] else None


def rotation_action(sigma: tuple[int, int, int]) -> np.ndarray:
    """P (9, 9) on q = [t1; t2; t3]: the block of t_sigma(j) receives Rz(120) t_j."""
    action = np.zeros((9, 9))
    for j, image in enumerate(sigma):
        action[3 * image : 3 * image + 3, 3 * j : 3 * j + 3] = ROTATION_120
    return action


def _null_space(matrix: np.ndarray, dimension: int) -> np.ndarray:
    _, _, vh = np.linalg.svd(matrix)
    return vh[-dimension:].conj().T


def blocks_of_action(action: np.ndarray) -> tuple[SpectralBlock, ...]:
    """Blocks of any X commuting with the orthogonal `action` (A^3 = I): the real eigenspace of
    eigenvalue 1 once, the complex eigenspace of exp(2 pi i / 3) twice (its conjugate's)."""
    n = action.shape[0]
    omega = complex(_C, _S)
    eigenvalues = np.linalg.eigvals(action)
    fixed_dimension = int(np.sum(np.abs(eigenvalues - 1) < 1e-8))
    turning_dimension = int(np.sum(np.abs(eigenvalues - omega) < 1e-8))
    invariant, _ = np.linalg.qr(_null_space(action - np.eye(n), fixed_dimension).real)
    turning = _null_space(action - omega * np.eye(n), turning_dimension)
    return (SpectralBlock(invariant, 1), SpectralBlock(turning, 2))


def spectral_blocks(three_points: ThreePoints) -> tuple[SpectralBlock, ...]:
    """Blocks of X = M^T M for this T choice: (real 3x3, Hermitian 3x3 twice) if symmetric, else (X,)."""
    sigma = point_permutation(three_points)
    if sigma is None:
        return (SpectralBlock(np.eye(9), 1),)
    return blocks_of_action(rotation_action(sigma))


def twist_blocks() -> tuple[SpectralBlock, ...]:
    """Blocks of J^T J for the classical Jacobian: the turn acts on a twist (v, w) as (Rz v, Rz w)."""
    action = np.zeros((6, 6))
    action[:3, :3] = action[3:, 3:] = ROTATION_120
    return blocks_of_action(action)


def block_parts(matrix, block: SpectralBlock):
    """(re, im) of the block basis^H X basis of X = matrix^T matrix; im is None for a real block.

    Computed as (matrix basis)^H (matrix basis), far fewer operations than forming X first.
    Works on numpy arrays and on CasADi SX alike.
    """
    if block.real:
        y = matrix @ block.basis
        return y.T @ y, None
    yr, yi = matrix @ block.basis.real, matrix @ block.basis.imag
    return yr.T @ yr + yi.T @ yi, yr.T @ yi - yi.T @ yr
