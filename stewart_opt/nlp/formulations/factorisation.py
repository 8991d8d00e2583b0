"""Slack matrices that make matrix inequalities smooth equality constraints.

A Hermitian n x n matrix H = A + iB is positive semidefinite iff H = L L^H for some lower
triangular L = Lr + i Li (Li with zero diagonal). Writing H - L L^H = 0 with L as extra NLP
variables turns "H >= 0" into polynomial equalities with exact derivatives. Likewise the
positive square root S = Sr + i Si of H >= 0 is a slack with S S = H.
Vectors hold the real unknowns: lower triangle of Lr (or Sr), column by column, then the
strict lower triangle of Li (or Si). Real blocks have no Li / Si part.
"""

from __future__ import annotations

import casadi as ca
import numpy as np


def _lower(n: int, strict: bool) -> list[tuple[int, int]]:
    return [(i, j) for j in range(n) for i in range(j + (1 if strict else 0), n)]


def slack_size(n: int, real: bool) -> int:
    """Number of real unknowns of an n x n lower triangular (real or complex) slack."""
    return n * (n + 1) // 2 + (0 if real else n * (n - 1) // 2)


def _fill(vector, n: int, real: bool, symmetric: bool):
    """(Mr, Mi) SX matrices from the slack vector; symmetric=True builds Hermitian S."""
    entries = _lower(n, False) + ([] if real else _lower(n, True))
    mr, mi = ca.SX(n, n), ca.SX(n, n)
    for index, (i, j) in enumerate(entries):
        target = mr if index < n * (n + 1) // 2 else mi
        target[i, j] = vector[index]
        if symmetric and i != j:
            target[j, i] = vector[index] if target is mr else -vector[index]
    return mr, (None if real else mi)


def factor_symbols(name: str, n: int, real: bool):
    """(vector, Lr, Li) for a lower triangular slack factor L; Li is None for a real block."""
    vector = ca.SX.sym(name, slack_size(n, real))
    return (vector, *_fill(vector, n, real, symmetric=False))


def root_symbols(name: str, n: int, real: bool):
    """(vector, Sr, Si) for a Hermitian slack S (Sr symmetric, Si antisymmetric)."""
    vector = ca.SX.sym(name, slack_size(n, real))
    return (vector, *_fill(vector, n, real, symmetric=True))


def product(left_re, left_im, right_re, right_im):
    """(re, im) of (left)(right)^H for complex matrices given by parts (im may be None)."""
    if left_im is None:
        return left_re @ right_re.T, None
    re = left_re @ right_re.T + left_im @ right_im.T
    im = left_im @ right_re.T - left_re @ right_im.T
    return re, im


def hermitian_residual(re, im):
    """Independent real entries of a Hermitian residual: lower triangle of re, strict lower of im."""
    n = re.shape[0]
    entries = [re[i, j] for i, j in _lower(n, False)]
    if im is not None:
        entries += [im[i, j] for i, j in _lower(n, True)]
    return ca.vertcat(*entries)


def gram_residual(re, im, factor_re, factor_im):
    """Independent real entries of H - F F^H for H = re + i im and F = factor_re + i factor_im.

    With F a lower triangular factor this says H = L L^H; with F Hermitian, H = S S.
    """
    gram_re, gram_im = product(factor_re, factor_im, factor_re, factor_im)
    return hermitian_residual(re - gram_re, None if im is None else im - gram_im)


def diagonal_indices(n: int) -> list[int]:
    """Positions of L's diagonal entries in the slack vector."""
    return [index for index, (i, j) in enumerate(_lower(n, False)) if i == j]


def _vector(matrix: np.ndarray, real: bool) -> np.ndarray:
    n = matrix.shape[0]
    values = [matrix.real[i, j] for i, j in _lower(n, False)]
    if not real:
        values += [matrix.imag[i, j] for i, j in _lower(n, True)]
    return np.array(values)


def factor_values(hermitian: np.ndarray, real: bool) -> np.ndarray:
    """Slack vector of the Cholesky factor of a positive definite Hermitian matrix."""
    return _vector(np.linalg.cholesky(hermitian), real)


def root_matrix(hermitian: np.ndarray) -> np.ndarray:
    """The positive semidefinite square root of a positive semidefinite Hermitian matrix."""
    eigenvalues, vectors = np.linalg.eigh(hermitian)
    return (vectors * np.sqrt(np.maximum(eigenvalues, 0.0))) @ vectors.conj().T


def root_values(hermitian: np.ndarray, real: bool) -> np.ndarray:
    """Slack vector of the positive square root of a positive semidefinite Hermitian matrix."""
    return _vector(root_matrix(hermitian), real)
