"""Rigorous bounds on the singular values of every matrix in an interval matrix.

For a ball matrix A (arb_mat, n x n) with float midpoint M0 and entrywise radius matrix
R >= |A - M0|, every matrix A' in A satisfies, by Weyl's inequality,

    |sigma_i(A') - sigma_i(M0)| <= ||A' - M0||_2 <= || R ||_2,

and || R ||_2 is bounded from above by the Collatz-Wielandt bound on the Perron root of R^T R.
sigma_i(M0) itself comes from numpy's SVD M0 ~ U S V^T with its rounding error bounded (float
products with Higham's a-priori bounds): G = U^T M0 V = diag(S) + F, |sigma_i(G) - S_i| <= ||F||_F, and
sigma_i(M0) lies between sigma_i(G) / (||U|| ||V||) and sigma_i(G) / (sigma_min(U) sigma_min(V)),
with ||U^T U - I||_2 <= ||U^T U - I||_F = alpha giving sigma(U) in [sqrt(1 - alpha), sqrt(1 + alpha)].
"""

from __future__ import annotations

import math

import numpy as np

from . import vertex_bound
from .arb import arb, arb_mat
from .cluster_bound import (
    UNIT,
    ClusterBounds,
    ball_arrays,
    cluster_bounds,
    frobenius_upper,
    gamma_bound,
    product_with_error,
)

#: Switch for the second-order cluster bounds (tests compare with Weyl's and the first-order forms alone).
USE_CLUSTER_BOUNDS = True


def _as_arb(matrix: np.ndarray):
    return arb_mat([[float(v) for v in row] for row in matrix])


def _frobenius_upper(matrix) -> object:
    """An exact arb whose value bounds the Frobenius norm of every matrix in `matrix`.

    The magnitudes are exact floats; their sum of squares in floating point is within a
    factor (1 + gamma) of the exact sum, gamma = 2 n eps (Higham, Thm. 4.3, with the squares'
    own rounding), so inflating by 1 + 4 n eps before the square root covers it.
    """
    magnitudes = np.array(
        [float(matrix[r, c].abs_upper()) for r in range(matrix.nrows()) for c in range(matrix.ncols())]
    )
    total = float(np.dot(magnitudes, magnitudes)) * (1.0 + 4.0 * (magnitudes.size + 2) * np.finfo(float).eps)
    return arb(float(arb(total).sqrt().upper()))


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
    # Non-negative products in floats: each entry within a factor (1 + gamma) of the exact one.
    rows, cols = radius.shape
    y = radius.T @ (radius @ x)
    ratio = float(np.max(y / x)) * (1 + 2 * gamma_bound(rows + cols)) * (1 + 2 * UNIT)
    collatz = math.sqrt(ratio) * (1 + 2 * UNIT)
    return min(collatz, frobenius_upper(radius))


def point_singular_values(matrix: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Float matrix M0 (n, n) -> (lower (n,), upper (n,), S (n,)): proven bounds on the exact
    singular values of M0 (descending) and numpy's values S.

    The products are floats with Higham's bound on their rounding (|fl(A B) - A B| <= gamma_n
    |A| |B|), added to the norms they enter."""
    matrix = np.asarray(matrix, dtype=float)
    return _point_bounds(matrix, np.linalg.svd(matrix))


def _point_bounds(matrix: np.ndarray, svd) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """point_singular_values from numpy's SVD (U, S, Vt) of `matrix`, already taken."""
    n = matrix.shape[0]
    U, S, Vt = svd
    V = Vt.T
    UM, UM_err = product_with_error(U.T, matrix)
    G, G_err = product_with_error(UM, V)
    G_err = G_err + UM_err @ np.abs(V) * (1 + gamma_bound(n))
    F = G - np.diag(S)
    beta = frobenius_upper(np.abs(F) * (1 + 2 * UNIT) + G_err)
    alphas = []
    for Q in (U, V):
        gram, gram_err = product_with_error(Q.T, Q)
        off = gram - np.eye(n)
        alphas.append(frobenius_upper(np.abs(off) * (1 + 2 * UNIT) + gram_err))
    alpha_u, alpha_v = alphas
    if not max(alphas) < 1:
        return np.zeros(n), np.full(n, math.inf), S
    shrink = math.sqrt((1 + alpha_u) * (1 + alpha_v)) * (1 + 4 * UNIT)
    grow = math.sqrt((1 - alpha_u) * (1 - alpha_v)) * (1 - 4 * UNIT)
    lower = (S - beta) * (1 - 2 * UNIT) / shrink * (1 - 2 * UNIT)
    upper = (S + beta) * (1 + 2 * UNIT) / grow * (1 + 2 * UNIT)
    return np.maximum(lower, 0.0), upper, S


def midpoint_and_radius(matrix) -> tuple[np.ndarray, np.ndarray]:
    """Ball matrix (arb_mat) -> (M0 float midpoint, R float radius with R >= |A - M0| entrywise)."""
    return ball_arrays(matrix)


def _vector(values: np.ndarray):
    return arb_mat([[float(v)] for v in values])


def _norm(vector) -> object:
    """Ball of the Euclidean norm of an arb_mat column."""
    total = arb(0)
    for r in range(vector.nrows()):
        total += vector[r, 0] * vector[r, 0]
    return total.sqrt()


def box_radius(box_matrix, M0: np.ndarray) -> np.ndarray:
    """A float matrix R >= |A - M0| entrywise for every A in the ball matrix `box_matrix`:
    |mid - M0| rounded up (one subtraction: a factor 1 + u) plus the ball's radius."""
    mid, rad = ball_arrays(box_matrix)
    return (np.abs(mid - M0) * (1 + 2 * UNIT) + rad) * (1 + 2 * UNIT)


def weyl_bounds(box_matrix, M0: np.ndarray, point=None, radius=None) -> tuple[np.ndarray, np.ndarray, float]:
    """(lower, upper, margin): every matrix in `box_matrix` has sigma_i in [lower_i, upper_i],
    by Weyl's inequality about the float matrix M0; margin >= ||A - M0||_2 over the box.
    point: `point_singular_values(M0)` if already computed; radius: `box_radius(box_matrix, M0)` likewise."""
    if radius is None:
        radius = box_radius(box_matrix, M0)
    margin = spectral_norm_upper(radius)
    lower, upper, _ = point_singular_values(M0) if point is None else point
    # lower - margin and upper + margin rounded outward in ball arithmetic.
    low = np.array([float((arb(float(v)) - margin).lower()) for v in lower])
    high = np.array([float((arb(float(v)) + margin).upper()) for v in upper])
    return np.maximum(low, 0.0), high, margin


def singular_value_bounds(box_matrix, centre_matrix) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(lower, upper, S) of the singular values of every matrix in `box_matrix` (arb_mat n x n).

    The SVD is taken at the float midpoint M0 of `centre_matrix` (the ball of the matrix at
    the box centre); S are numpy's singular values of M0 (a sampled value, not a bound).
    """
    M0, _ = midpoint_and_radius(centre_matrix)
    low, high, _ = weyl_bounds(box_matrix, M0)
    return low, high, np.linalg.svd(M0, compute_uv=False)


def _derivative_enclosures(M0, U, S, V, index, delta, margin, derivatives):
    """Balls of d sigma_index / dp_k over the box, one per derivative matrix, or None.

    (u~, v~) the float singular pair of M0; for every A = M(p) of the box (||A - M0|| <= margin)
    the Davis-Kahan bound on the Jordan-Wielandt matrix [[0, A], [A^T, 0]] gives
    ||(u, v) - (u^, v^)|| <= 2 eta, eta = ||residual|| / (delta ||(u~, v~)||), where delta bounds
    the distance of S_index from every other eigenvalue. Then d sigma / dp_k = u^T dM_k v lies in
    u^^T dM_k(P) v^ +- ||dM_k(P)||_F (2 sqrt(2) eta + 2 eta^2).
    """
    if not delta > 0:
        return None
    u, v, mu = _vector(U[:, index]), _vector(V[:, index]), float(S[index])
    A = _as_arb(M0)
    residual_u = _norm(A * v - u * mu) + _norm(v) * margin
    residual_v = _norm(A.transpose() * u - v * mu) + _norm(u) * margin
    length = (_norm(u) * _norm(u) + _norm(v) * _norm(v)).sqrt()
    eta = (residual_u * residual_u + residual_v * residual_v).sqrt() / (arb(delta) * length)
    if not float(eta.upper()) < 0.5:
        return None
    eta = arb(float(eta.upper()))
    scale = arb(2).sqrt() / length
    u_hat, v_hat = u * scale, v * scale
    spread = 2 * arb(2).sqrt() * eta + 2 * eta * eta
    enclosures = []
    for derivative in derivatives:
        first = (u_hat.transpose() * derivative * v_hat)[0, 0]
        width = float((_frobenius_upper(derivative) * spread).upper())
        enclosures.append(first + arb(0, width))
    return enclosures


def derivative_arrays(derivatives) -> tuple[np.ndarray, np.ndarray]:
    """(mid, rad) float arrays (axes, n, n) of the derivative enclosures: a list of arb_mat, or
    such a pair already (float_model.py)."""
    if isinstance(derivatives, tuple):
        return derivatives
    balls = [ball_arrays(derivative) for derivative in derivatives]
    return np.array([b[0] for b in balls]), np.array([b[1] for b in balls])


def _as_ball_matrices(derivatives) -> list:
    """The derivative enclosures as arb_mat balls (the first-order forms' arb arithmetic)."""
    if not isinstance(derivatives, tuple):
        return derivatives
    mid, rad = derivatives
    return [
        arb_mat([[arb(float(m), float(r)) for m, r in zip(mrow, rrow)] for mrow, rrow in zip(mk, rk)])
        for mk, rk in zip(mid, rad)
    ]


def _cluster_inputs(M0, svd, point, margin, centre_radius, radius, derivatives, deviations) -> ClusterBounds:
    d_mid, d_rad = derivative_arrays(derivatives)
    U, S, V = svd
    return ClusterBounds(M0, U, S, V, point[0], point[1], margin, centre_radius, radius, d_mid, d_rad, deviations)


def cluster_inputs(box_matrix, centre_matrix, derivatives, deviations) -> ClusterBounds:
    """The second-order cluster bounds' inputs of one box (arguments as extreme_bounds)."""
    M0, centre_radius = midpoint_and_radius(centre_matrix)
    point = point_singular_values(M0)
    radius = box_radius(box_matrix, M0)
    _, _, margin = weyl_bounds(box_matrix, M0, point, radius)
    U, S, Vt = np.linalg.svd(M0)
    return _cluster_inputs(M0, (U, S, Vt.T), point, margin, centre_radius, radius, derivatives, deviations)


def deviation_ends(deviations) -> np.ndarray:
    """(A, 2) floats with lower <= p_k - c_k <= upper, from the balls of the deviations: their
    ends converted to doubles and stepped one float outward (exact at arb's 53 bits, safe at any)."""
    ends = np.array([[float(d.lower()), float(d.upper())] for d in deviations]).reshape(-1, 2)
    return np.stack([np.nextafter(ends[:, 0], -np.inf), np.nextafter(ends[:, 1], np.inf)], axis=1)


def vertex_inputs(centre_matrix, derivatives, deviations, mid_radius=None) -> tuple:
    """One box's arguments of vertex_bound.vertex_bounds (without the leading box axis);
    mid_radius: midpoint_and_radius(centre_matrix) if already computed."""
    M0, centre_radius = midpoint_and_radius(centre_matrix) if mid_radius is None else mid_radius
    d_mid, d_rad = derivative_arrays(derivatives)
    return M0, centre_radius, d_mid, d_rad, deviation_ends(deviations)


def box_vertex_bounds(inputs: list, taylors: list | None = None, target=None) -> list[tuple[float, float, float]]:
    """Per box its vertex bounds (sigma_max upper, sigma_min lower, cond upper) from its
    vertex_inputs, all boxes in one batch of vertex_bound.vertex_bounds; taylors: each box's
    Taylor-form inputs (vertex_bound.linear_part), used when every box has them; target: the
    (cond, sigma_min) pair per box (B,) that decides it (vertex_bound._refine), or None."""
    taylor = None
    if taylors is not None and all(t is not None for t in taylors):
        taylor = tuple(np.stack(parts) for parts in zip(*taylors))
    stacked = (np.stack(arrays) for arrays in zip(*inputs))
    results = vertex_bound.vertex_bounds(*stacked, taylor=taylor, target=target)
    return [tuple(float(r[b]) for r in results) for b in range(len(inputs))]


def extreme_bounds(
    box_matrix, centre_matrix, derivatives, deviations, centre=None, vertex=None
) -> tuple[float, float, float, np.ndarray]:
    """(sigma_max upper, sigma_min lower, cond upper, S) over a box for a square matrix function.

    box_matrix: ball matrix of M over the box; centre_matrix: ball of M at the centre c (each an
    arb_mat or float (mid, rad) arrays); derivatives: balls of dM/dp_k over the box (arb_mat list
    or (mid, rad) arrays (axes, n, n)); deviations: balls of p_k - c_k. Weyl's bounds always; the
    second-order cluster bounds (cluster_bound.py, also at doubled singular values) where their
    cluster is separated over the box; where those do not hold and sigma_max, sigma_min are
    simple, the first-order centred forms sigma(c) + sum_k [d sigma / dp_k](P) (p_k - c_k) and
    that of cond. The sharpest valid bound is kept. cond upper is inf when sigma_min cannot be
    bounded away from 0. S: numpy's singular values of the centre's midpoint.
    centre: (midpoint_and_radius(centre_matrix), numpy's SVD of that midpoint) if already computed.
    The vertex bounds (vertex_bound.py) come first; where they bound sigma_min away from 0 they
    are returned, and Weyl's bounds, the cluster bounds and the first-order forms are not
    computed (on the benchmark's boxes the vertex bounds were the sharper: docs/formulation.md).
    Weyl's and the others serve the boxes where they do not. vertex: this box's (sigma_max, sigma_min, cond) from
    vertex_bound.vertex_bounds if already computed (the branch and bound batches them).
    """
    if centre is None:
        M0, centre_radius = midpoint_and_radius(centre_matrix)
        svd = np.linalg.svd(M0)
    else:
        (M0, centre_radius), svd = centre
    if vertex is None and deviations and vertex_bound.USE_VERTEX_BOUNDS:
        (vertex,) = box_vertex_bounds([vertex_inputs(centre_matrix, derivatives, deviations, (M0, centre_radius))])
    if vertex is not None and math.isfinite(vertex[2]):
        return vertex[0], vertex[1], vertex[2], svd[1]
    point = _point_bounds(M0, svd)
    centre_low, centre_high, _ = point
    radius = box_radius(box_matrix, M0)
    low, high, margin = weyl_bounds(box_matrix, M0, point, radius)
    U, S, Vt = svd
    V = Vt.T
    n = len(S)
    weyl_cond = math.inf if low[-1] <= 0 else float((arb(float(high[0])) / float(low[-1])).upper())
    # ||M(c) - M0||_2 <= its Frobenius norm: tiny (rounding only), no need for a sharper bound.
    centre_margin = float(_frobenius_upper(_as_arb(centre_radius)).upper())
    sigma_max = arb(float(low[0])).union(arb(float(high[0])))
    sigma_min = arb(float(low[-1])).union(arb(float(high[-1])))
    cluster_max = cluster_min = cluster_cond = None
    if deviations and USE_CLUSTER_BOUNDS:
        inputs = _cluster_inputs(M0, (U, S, V), point, margin, centre_radius, radius, derivatives, deviations)
        cluster_max, cluster_min, cluster_cond = cluster_bounds(inputs)
    if cluster_max is not None:
        sigma_max = sigma_max.intersection(arb(float(sigma_max.lower())).union(arb(cluster_max)))
    if cluster_min is not None and cluster_min > float(sigma_min.lower()):
        sigma_min = sigma_min.intersection(arb(cluster_min).union(arb(float(sigma_min.upper()))))
    top = bottom = None
    # The first-order forms only where the second-order cluster bounds do not hold (they are sharper).
    if deviations and n > 1 and cluster_cond is None:
        derivatives = _as_ball_matrices(derivatives)
        top = _derivative_enclosures(M0, U, S, V, 0, float(S[0]) - high[1], margin, derivatives)
        # Other eigenvalues of the Jordan-Wielandt matrix: sigma_j >= low[-2] and -sigma_j <= 0.
        bottom = _derivative_enclosures(
            M0, U, S, V, n - 1, min(low[-2] - float(S[-1]), float(S[-1])), margin, derivatives
        )
    sigma_max_centre = arb(float(centre_low[0])).union(arb(float(centre_high[0]))) + arb(0, centre_margin)
    sigma_min_centre = arb(float(centre_low[-1])).union(arb(float(centre_high[-1]))) + arb(0, centre_margin)
    if top is not None:
        centred = sigma_max_centre + sum((d * x for d, x in zip(top, deviations)), arb(0))
        sigma_max = sigma_max.intersection(centred)
    if bottom is not None:
        centred = sigma_min_centre + sum((d * x for d, x in zip(bottom, deviations)), arb(0))
        sigma_min = sigma_min.intersection(centred)
    sigma_min_lower = max(0.0, float(sigma_min.lower()))
    cond = weyl_cond if cluster_cond is None else min(weyl_cond, cluster_cond)
    if sigma_min_lower > 0:
        cond = min(cond, float((sigma_max.upper() / sigma_min_lower).upper()))
        if top is not None and bottom is not None and float(sigma_min_centre.lower()) > 0:
            # d cond / dp_k = (d sigma_max sigma_min - sigma_max d sigma_min) / sigma_min^2 over the box.
            slope = [(dt * sigma_min - sigma_max * db) / (sigma_min * sigma_min) for dt, db in zip(top, bottom)]
            centred = sigma_max_centre / sigma_min_centre + sum((d * x for d, x in zip(slope, deviations)), arb(0))
            cond = min(cond, float(centred.upper()))
    return float(sigma_max.upper()), sigma_min_lower, cond, S
