"""Second-order bounds on sigma_max, sigma_min and cond of M over a box, from M's linear part at the box's vertices.

Over a box of deviations d = p - c, M(c + d) = M0 + L(d) + E(d) with M0 the centre's float
matrix, L(d) = sum_k G_k d_k (G_k the midpoints of the box's enclosures of dM/dp_k) and
||E(d)||_2 <= rho, rho bounding |M(c) - M0| + sum_k rad(dM/dp_k over P) |d_k| (mean value
theorem entry by entry): rho = O(h^2) in the box width h. By Weyl, sigma_i(M(p)) is within rho
of sigma_i(M0 + L(d)). In the basis of M0's float SVD U S V^T, W(d) = U^T (M0 + L(d)) V is affine
in d and near diag(S), and

- sigma_max(M0 + L(d)) <= ||W(d)|| / (sigma_min(U) sigma_min(V)): a norm of an affine function,
  convex in d, so at most its largest value at a vertex of the box;
- sigma_min(M0 + L(d)) >= lambda_min(sym W(d)) / (||U|| ||V||) (for z = V x, ||U|| ||B z|| ||x||
  >= x^T sym(U^T B V) x): lambda_min of an affine symmetric function is concave, so at least its
  least value at a vertex; exact at the centre and to first order in d, at simple and at
  clustered singular values alike;
- cond: the ratio of the convex top bound to the concave positive bottom one is quasi-convex in
  d, so at most its largest value at a vertex.

The eigenvalues at each vertex come from a block bound (the bottom or top k x k block, k = 1 or
2, against Gershgorin's edge of the rest), which needs a gap only between the block and the rest
(the cluster bounds' e^2 / eta can fail on wide boxes, where Weyl's margin closes the gap). Every
float step has its rounding bounded a priori (Higham's gamma_n); each box is scaled by a power of
two to max |M0| ~ 1 first and the norms get absolute floors, so underflow cannot undo the bounds.
Everything is batched over boxes (leading axis) and their 2^A vertices.
"""

from __future__ import annotations

import itertools

import numpy as np

from .cluster_bound import UNIT, gamma_bound, product_with_error

#: Switch for the vertex bounds (tests compare the branch and bound with and without them).
USE_VERTEX_BOUNDS = True
#: Switch for the eigenbasis bound of sym W's least eigenvalue (tests and benchmarks compare without it).
USE_EIGEN_BOUNDS = True
#: The block bound's largest relative loss (against the least diagonal entry) left without the eigenbasis bound.
EIGEN_SLACK = 1e-3
#: An absolute floor of the norms and margins (2^-530, about 3e-160): the square root of what the
#: squares' underflow can lose, so the a-priori relative rounding bounds stay valid near 0.
FLOOR = 2.0**-530
#: The smallest positive double: what one scaling by a power of two can lose in a subnormal result.
TINY = np.nextafter(0.0, 1.0)


def _combined(weights: np.ndarray, mats: np.ndarray) -> np.ndarray:
    """sum_a weights[b, v, a] mats[b, a] (B, V, n, m) from weights (B, V, A), mats (B, A, n, m):
    one batched matmul (several times faster than the einsum); any order of the A + 1 terms'
    sums, fused or not, errs within the gamma_(A+1) the callers allow."""
    count, axes = mats.shape[:2]
    return (weights @ mats.reshape(count, axes, -1)).reshape(weights.shape[:2] + mats.shape[2:])


def _squares(parts: np.ndarray) -> np.ndarray:
    """sum of parts^2 over the last two axes (...), in float (the callers bound its rounding)."""
    flat = parts.reshape(parts.shape[:-2] + (1, -1))
    return (flat @ np.swapaxes(flat, -1, -2))[..., 0, 0]


def _frobenius_rows(parts: np.ndarray) -> np.ndarray:
    """Floats >= the Frobenius norms of the non-negative matrices (..., r, c), rounding inflated."""
    count = parts.shape[-1] * parts.shape[-2]
    return np.sqrt(_squares(parts) * (1 + gamma_bound(count))) * (1 + 2 * UNIT) + FLOOR


def spectral_norm_upper_many(R: np.ndarray) -> np.ndarray:
    """Floats >= ||R_b||_2 for non-negative matrices R (B, n, m): Collatz-Wielandt on R^T R
    (as singular_bounds.spectral_norm_upper, batched), never above the Frobenius norm."""
    rows, cols = R.shape[-2:]
    Rt = np.swapaxes(R, -1, -2)
    x = np.ones(R.shape[:-2] + (cols, 1))
    for _ in range(8):
        x = Rt @ (R @ x)
        x = x / np.maximum(np.max(x, axis=-2, keepdims=True), 1e-300)
    x = np.maximum(x, 1e-3)
    y = Rt @ (R @ x)
    ratio = np.max(y / x, axis=(-2, -1)) * (1 + 2 * gamma_bound(rows + cols)) * (1 + 2 * UNIT)
    collatz = np.sqrt(ratio) * (1 + 2 * UNIT) + FLOOR
    return np.minimum(collatz, _frobenius_rows(R))


def vertices_of(ends: np.ndarray) -> np.ndarray:
    """Vertices (B, 2^A, A) of boxes given by their deviation ends (B, A, 2)."""
    axes = ends.shape[1]
    choices = np.array(list(itertools.product((0, 1), repeat=axes)), dtype=int).reshape(-1, axes)
    return ends[:, np.arange(axes)[None, :], choices]


def _pair_extremes(a, b, c) -> tuple[np.ndarray, np.ndarray]:
    """Floats below lambda_min and above lambda_max of [[a, b], [b, c]] (arrays): the closed form,
    each of its few operations' rounding (<= u relative) covered by a margin of 8 u (|a| + |c| + 2 |b|)
    plus FLOOR (the squares' underflow)."""
    middle, half = 0.5 * (a + c), 0.5 * (a - c)
    radius = np.sqrt(half * half + b * b)
    margin = 8 * UNIT * (np.abs(a) + np.abs(c) + 2 * np.abs(b)) + FLOOR
    return middle - radius - margin, middle + radius + margin


def _block_bound(Y: np.ndarray, k: int, side: str) -> np.ndarray:
    """A float below lambda_min (side 'bottom': the last k rows and columns as the block) or above
    lambda_max ('top': the first k) of each exact float symmetric matrix Y (..., n, n); -inf / inf
    where the block is not separated from the rest.

    With Y = [[A, R^T], [R, C]] (A the k x k block) and c bounding eig(C) on the far side of eig(A)
    (Gershgorin), lambda_min(Y) >= lambda_min(A) - ||R||^2 / (c - lambda_min(A)) when c >
    lambda_min(A): lambda_min(Y) <= lambda_min(A) is an eigenvalue of A - R^T (C - lambda)^-1 R, whose
    subtracted term is at most ||R||^2 / (c - lambda) <= ||R||^2 / (c - lambda_min(A)). Likewise for
    lambda_max. The excess over the block's eigenvalue is O(||R||^2), second order near diag."""
    n = Y.shape[-1]
    block, rest = (slice(n - k, n), slice(0, n - k)) if side == "bottom" else (slice(0, k), slice(k, n))
    A, C, R = Y[..., block, block], Y[..., rest, rest], Y[..., rest, block]
    if k == 1:
        low = high = A[..., 0, 0]
    else:
        low, high = _pair_extremes(A[..., 0, 0], A[..., 0, 1], A[..., 1, 1])
    diagonal = np.diagonal(C, axis1=-2, axis2=-1)
    off = np.sum(np.abs(C), axis=-1) - np.abs(diagonal)
    slack = gamma_bound(n) * (np.abs(diagonal) + off) * 2 + 1e-300  # the sums' and differences' rounding
    r2 = _squares(R) * (1 + gamma_bound(R.shape[-1] * R.shape[-2] + 1)) * (1 + 2 * UNIT) + FLOOR**2
    with np.errstate(divide="ignore", invalid="ignore"):
        if side == "bottom":
            edge = np.min(diagonal - off - slack, axis=-1)  # <= lambda_min(C)
            gap = (edge - low) * (1 - 4 * UNIT)
            shift = r2 / gap * (1 + 4 * UNIT)
            value = low - shift - 4 * UNIT * (np.abs(low) + shift) - 1e-300
            return np.where(gap > 0, value, -np.inf)
        edge = np.max(diagonal + off + slack, axis=-1)  # >= lambda_max(C)
        gap = (high - edge) * (1 - 4 * UNIT)
        shift = r2 / gap * (1 + 4 * UNIT)
        value = high + shift + 4 * UNIT * (np.abs(high) + shift) + 1e-300
        return np.where(gap > 0, value, np.inf)


def _eigen_bound(Y: np.ndarray, side: str) -> np.ndarray:
    """A float below lambda_min (side 'bottom') or above lambda_max ('top') of each exact float
    symmetric matrix Y (..., n, n), from its float eigenvectors Q: -inf / inf where it fails.

    Z = Q^T Y Q, enclosed as fl(Z) +- err, is near diagonal; Gershgorin's outermost disc edge mu
    of Z bounds its eigenvalues, and with x = Q z, x^T Y x = z^T Z z, ||x||^2 / (1 + alpha) <=
    ||z||^2 <= ||x||^2 / (1 - alpha) (alpha >= ||Q^T Q - I||_F < 1): lambda_min(Y) >= mu / (1 + alpha)
    when mu > 0, lambda_max(Y) <= mu / (1 - alpha) when mu > 0. Unlike the block bounds it needs no
    gap in Y's spectrum: a cluster of three or more small singular values is bounded as tightly."""
    n = Y.shape[-1]
    flat = Y.reshape(-1, n, n)
    _, Q = np.linalg.eigh(flat)
    Z, Z_err = _rotated(Q, flat, Q)
    alpha = _orthogonality(Q)
    diagonal = np.diagonal(Z, axis1=-2, axis2=-1)
    diagonal_err = np.diagonal(Z_err, axis1=-2, axis2=-1)
    # radii: sums of n nonnegative terms, each |z| + err rounded (u), the sum within gamma_n
    radii = np.sum((np.abs(Z) + Z_err) * (1 - np.eye(n)), axis=-1) * (1 + gamma_bound(n + 1)) + 1e-300
    with np.errstate(divide="ignore", invalid="ignore"):
        if side == "bottom":
            mu = np.min(diagonal - diagonal_err - radii, axis=-1)
            mu = mu - 4 * UNIT * (np.abs(mu) + np.max(np.abs(diagonal) + diagonal_err + radii, axis=-1)) - 1e-300
            value = mu / (1 + alpha) * (1 - 4 * UNIT) - 1e-300
            value = np.where((mu > 0) & (alpha < 1), value, -np.inf)
        else:
            mu = np.max(diagonal + diagonal_err + radii, axis=-1)
            mu = mu + 4 * UNIT * (np.abs(mu) + np.max(np.abs(diagonal) + diagonal_err + radii, axis=-1)) + 1e-300
            value = mu / (1 - alpha) * (1 + 4 * UNIT) + 1e-300
            value = np.where((mu > 0) & (alpha < 1), value, np.inf)
    return value.reshape(Y.shape[:-2])


def _orthogonality(Q: np.ndarray) -> np.ndarray:
    """Floats alpha >= ||Q^T Q - I||_F (B,) for float matrices Q (B, n, n): sigma(Q)^2 in [1 - alpha, 1 + alpha]."""
    gram, gram_err = product_with_error(np.swapaxes(Q, -1, -2), Q)
    return _frobenius_rows(np.abs(gram - np.eye(Q.shape[-1])) * (1 + 2 * UNIT) + gram_err)


def _rotated(U, X, V) -> tuple[np.ndarray, np.ndarray]:
    """(fl(U^T X V), a bound of its error) for float U, V (B, n, n) and X (B, ..., n, n)."""
    n = U.shape[-1]
    extra = X.ndim - U.ndim
    Ut = np.swapaxes(U, -1, -2).reshape(U.shape[:1] + (1,) * extra + U.shape[1:])
    Vb = V.reshape(V.shape[:1] + (1,) * extra + V.shape[1:])
    UX, UX_err = product_with_error(Ut, X)
    W, W_err = product_with_error(UX, Vb)
    return W, (W_err + UX_err @ np.abs(Vb)) * (1 + gamma_bound(n))


def remainder(centre_radius, d_rad, ends) -> np.ndarray:
    """rho (B,) >= ||M(c + d) - M0 - L(d)||_2 over each box (arguments as vertex_values): per entry
    |M(c) - M0| + sum_k rad(dM/dp_k over P) |d_k| by the mean value theorem, then its spectral norm."""
    return linear_part(centre_radius, None, d_rad, ends)[1]


def linear_part(centre_radius, d_mid, d_rad, ends, taylor=None) -> tuple[np.ndarray, np.ndarray]:
    """(G (B, A, n, n), rho (B,)): L(d) = sum_k G_k d_k and rho >= ||M(c + d) - M0 - L(d)||_2 over
    each box (arguments as vertex_values).

    Mean value form: G_k = mid dM_k(P), per entry |M(c) - M0| + sum_k rad(dM_k(P)) |d_k| (first
    order in the box times its width). taylor = (g_mid, g_rad, h_mag) (B, A, n, n), (B, A, n, n),
    (B, A, A, n, n): dM_k(c) in g_mid +- g_rad and |d2M/dp_j dp_k| <= h_mag over P, giving the
    Taylor form G_k = g_mid_k, per entry |M(c) - M0| + sum_k g_rad_k |d_k| + 1/2 sum_jk h_mag_jk
    |d_j| |d_k| (Lagrange's remainder of t -> M_ij(c + t d) on [0, 1]): half the mean value form's
    second-order part where the centred dM_k(P) = dM_k(c) + sum_j H_kj(P) (P_j - c_j) is its
    tighter enclosure. Each entry takes the smaller of the two, with its own G (an entry's linear
    part may be chosen per entry); then the spectral norm of the entries."""
    reach = np.max(np.abs(ends), axis=2)  # (B, A)
    axes = d_rad.shape[1]
    entries = (centre_radius + _combined(reach[:, None], d_rad)[:, 0]) * (1 + gamma_bound(axes + 1)) * (1 + 2 * UNIT)
    G = d_mid
    if taylor is not None:
        g_mid, g_rad, h_mag = taylor
        second = (
            0.5
            * _combined(
                (reach[:, :, None] * reach[:, None, :]).reshape(len(reach), 1, -1),
                h_mag.reshape(h_mag.shape[0], -1, *h_mag.shape[3:]),
            )[:, 0]
        )
        grown = (1 + gamma_bound(axes * axes + axes + 4)) * (1 + 2 * UNIT)
        taylor_entries = (centre_radius + _combined(reach[:, None], g_rad)[:, 0] + second) * grown
        pick = taylor_entries < entries
        G = np.where(pick[:, None], g_mid, d_mid)
        entries = np.minimum(entries, taylor_entries)
    return G, spectral_norm_upper_many(entries)


def vertex_values(M0, centre_radius, d_mid, d_rad, ends, taylor=None, target=None) -> tuple[np.ndarray, np.ndarray]:
    """(top, bottom) (B, V) per box and vertex (vertices_of(ends)): top >= the convex bound
    N(d) = sigma_max(M0 + L(d)) + rho and bottom <= the concave one D(d) = lambda_min(sym W(d)) /
    (||U|| ||V||) - rho at that vertex, so sigma_max(M(c + d)) <= N(d) and sigma_min(M(c + d)) >=
    D(d) at every d of the box (inf / -inf where a block bound fails).

    M0 (B, n, n): the centre's float matrix; centre_radius (B, n, n) >= |M(c) - M0|; d_mid,
    d_rad (B, A, n, n): dM/dp_k over the box in d_mid +- d_rad; ends (B, A, 2): floats with
    lower <= p_k - c_k <= upper over the box; taylor: the Taylor form's inputs (linear_part) or None.

    In the basis of M0's float SVD, W(d) = U^T (M0 + L(d)) V is affine in d and near diag(S):
    sigma_max(M0 + L) <= ||W|| / (sigma_min(U) sigma_min(V)), sigma_min(M0 + L) >=
    lambda_min(sym W) / (||U|| ||V||) (for z = V x: ||U|| ||B z|| >= x^T sym(U^T B V) x); the
    eigenvalues of sym W and W^T W at each vertex from _block_bound (k = 1 or 2, the sharper),
    sym W's least one raised by _eigen_bound where the block bound may be loose (_refine, which
    takes target (cond (B,), sigma_min (B,)) or None)."""
    M0, centre_radius = np.asarray(M0, dtype=float), np.asarray(centre_radius, dtype=float)
    d_mid, d_rad, ends = np.asarray(d_mid, dtype=float), np.asarray(d_rad, dtype=float), np.asarray(ends, dtype=float)
    # a box with a non-finite input gets no bound (the others keep theirs): identity in its place
    finite = np.isfinite(M0).all(axis=(1, 2)) & np.isfinite(centre_radius).all(axis=(1, 2))
    finite &= np.isfinite(d_mid).all(axis=(1, 2, 3)) & np.isfinite(d_rad).all(axis=(1, 2, 3))
    finite &= np.isfinite(ends).all(axis=(1, 2))
    if taylor is not None:
        taylor = tuple(np.asarray(part, dtype=float) for part in taylor)
        finite &= np.all([np.isfinite(part).all(axis=tuple(range(1, part.ndim))) for part in taylor], axis=0)
    if not finite.all():
        keep = finite[:, None, None]
        M0, centre_radius = np.where(keep, M0, np.eye(M0.shape[-1])), np.where(keep, centre_radius, 0.0)
        d_mid, d_rad = np.where(keep[..., None], d_mid, 0.0), np.where(keep[..., None], d_rad, 0.0)
        ends = np.where(keep, ends, 0.0)
        if taylor is not None:
            taylor = tuple(np.where(keep.reshape((-1,) + (1,) * (p.ndim - 1)), p, 0.0) for p in taylor)
    # scaled by 2^e to max |M0| ~ 1: exact but where a result is subnormal, which the radii cover
    largest = np.max(np.abs(M0), axis=(1, 2))
    e = -np.frexp(np.where(largest > 0, largest, 1.0))[1]
    M0, d_mid = np.ldexp(M0, e[:, None, None]), np.ldexp(d_mid, e[:, None, None, None])
    centre_radius = np.ldexp(centre_radius, e[:, None, None]) + 2 * TINY
    d_rad = np.ldexp(d_rad, e[:, None, None, None]) + 2 * TINY
    if taylor is not None:
        g_mid, g_rad, h_mag = taylor
        taylor = (
            np.ldexp(g_mid, e[:, None, None, None]),
            np.ldexp(g_rad, e[:, None, None, None]) + 2 * TINY,
            np.ldexp(h_mag, e[:, None, None, None, None]) + 2 * TINY,
        )
    if target is not None:  # sigma_min's target in the scaled units (cond is scale-free)
        target = (np.asarray(target[0], dtype=float), np.ldexp(np.asarray(target[1], dtype=float), e))
    top, bottom = _scaled_values(M0, centre_radius, d_mid, d_rad, ends, taylor, target)
    top = np.where(finite[:, None], np.nextafter(np.ldexp(top, -e[:, None]), np.inf), np.inf)
    bottom = np.where(finite[:, None], np.nextafter(np.ldexp(bottom, -e[:, None]), -np.inf), -np.inf)
    return top, bottom


def _scaled_values(M0, centre_radius, d_mid, d_rad, ends, taylor, target=None) -> tuple[np.ndarray, np.ndarray]:
    """vertex_values for finite inputs with max |M0| ~ 1."""
    axes = d_mid.shape[1]
    d_mid, rho = linear_part(centre_radius, d_mid, d_rad, ends, taylor)
    U, _, Vt = np.linalg.svd(M0)
    V = np.swapaxes(Vt, -1, -2)
    alpha_u, alpha_v = _orthogonality(U), _orthogonality(V)
    W0, W0_err = _rotated(U, M0, V)
    Wk, Wk_err = _rotated(U, d_mid, V)  # (B, A, n, n)
    vertices = vertices_of(ends)  # (B, V, A)
    W = W0[:, None] + _combined(vertices, Wk)
    W_err = (
        gamma_bound(axes + 1) * (np.abs(W0)[:, None] + _combined(np.abs(vertices), np.abs(Wk)))
        + W0_err[:, None]
        + _combined(np.abs(vertices), Wk_err)
    ) * (1 + 2 * UNIT)
    spread = _frobenius_rows(W_err)  # (B, V) >= ||W_exact - fl(W)||_2
    # top: ||W|| = sqrt(lambda_max(W^T W)) at each vertex, then the exact W's excess
    gram = np.swapaxes(W, -1, -2) @ W
    # |fl(W^T W) - W^T W| <= gamma_n |W|^T |W| entrywise (Higham), of Frobenius norm at most
    # gamma_n ||W||_F^2; made exactly symmetric (the block bound needs it) by mirroring the upper
    # triangle, each entry then within an entry's bound of the exact, symmetric W^T W: at most twice
    n = W.shape[-1]
    squares = _squares(W) * (1 + gamma_bound(n * n + 1))
    gram_err = 2 * gamma_bound(n) * squares * (1 + 4 * UNIT) + FLOOR
    below = np.tril_indices(n, -1)
    gram[..., below[0], below[1]] = gram[..., below[1], below[0]]
    high = np.minimum(_block_bound(gram, 1, "top"), _block_bound(gram, 2, "top")) + gram_err
    norm = np.sqrt(np.maximum(high, 0.0)) * (1 + 2 * UNIT) + spread
    with np.errstate(divide="ignore", invalid="ignore"):
        scale_high = np.where(
            (alpha_u < 1) & (alpha_v < 1), np.sqrt((1 - alpha_u) * (1 - alpha_v)) * (1 - 4 * UNIT), 0.0
        )[:, None]
        top = (norm / scale_high + rho[:, None]) * (1 + 4 * UNIT)  # (B, V)
    top = np.where(np.isfinite(top), top, np.inf)
    # bottom: lambda_min(sym W) at each vertex
    Y = 0.5 * (W + np.swapaxes(W, -1, -2))
    Y_round = _frobenius_rows(UNIT * np.abs(Y))
    scale_low = (np.sqrt((1 + alpha_u) * (1 + alpha_v)) * (1 + 4 * UNIT))[:, None]

    def bottoms(low):
        """D's bound at each vertex from a float below lambda_min(fl(Y)) there."""
        low = low - spread - Y_round
        low = low - 2 * UNIT * np.abs(low) - 1e-300
        # only a positive lambda_min bound gives one of sigma_min (and needs U, V nonsingular)
        usable = (low > 0) & ((alpha_u < 1) & (alpha_v < 1))[:, None]
        bottom = np.where(usable, low, 0.0) / scale_low - rho[:, None]
        return np.where(usable, bottom - 4 * UNIT * np.abs(bottom) - 1e-300, -np.inf)  # (B, V)

    low = np.maximum(_block_bound(Y, 1, "bottom"), _block_bound(Y, 2, "bottom"))
    if USE_EIGEN_BOUNDS:
        _refine(Y, low, top, bottoms, target)
    return top, bottoms(low)


def _refine(Y, low, top, bottoms, target) -> None:
    """Raise the block bounds `low` (B, V) of lambda_min(Y) in place by the eigenbasis bound
    (_eigen_bound) where they may be loose by more than EIGEN_SLACK (the least diagonal entry is >=
    lambda_min(Y), a Rayleigh quotient, so it bounds the loss). target or None: the cond and
    sigma_min values that decide a box; with it, a box's worst loose vertex is refined first and
    the rest of its vertices above its target only if every vertex may still come below it (a box
    that stays above its target keeps a valid, looser bound: the eigendecompositions go where
    they can decide a box)."""
    # target: (cond (B,), sigma_min (B,)): a box is decided when every vertex's ratio is at most
    # the first and every bottom at least the second
    estimate = np.min(np.diagonal(Y, axis1=-2, axis2=-1), axis=-1)
    loose = ~(estimate - low <= EIGEN_SLACK * np.abs(estimate))

    def raise_at(where):
        if where.any():
            low[where] = np.maximum(low[where], _eigen_bound(Y[where], "bottom"))

    if target is None:
        raise_at(loose)
        return

    def ratios(bottom):
        with np.errstate(divide="ignore", invalid="ignore"):
            return np.where(bottom > 0, top / bottom, np.inf)

    rows = np.arange(len(low))
    worst = np.argmax(np.where(loose, ratios(bottoms(low)), -np.inf), axis=1)
    first = np.zeros_like(loose)
    first[rows, worst] = loose[rows, worst]
    raise_at(first)
    cond_target, sigma_target = target
    bottom = bottoms(low)
    above = ~((ratios(bottom) <= cond_target[:, None]) & (bottom >= sigma_target[:, None]))
    settled = np.any(above & (first | ~loose), axis=1)  # above its target whatever the rest gives
    raise_at(loose & ~first & above & ~settled[:, None])


def vertex_bounds(
    M0, centre_radius, d_mid, d_rad, ends, taylor=None, target=None
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(sigma_max upper, sigma_min lower, cond upper) (B,) over boxes, every matrix of each box
    (arguments as vertex_values): the largest top, the least bottom and the largest ratio
    top / bottom over the vertices (N convex, D concave, N / D quasi-convex). sigma_min lower is 0
    and cond inf where a bottom is not positive, sigma_max upper inf where a top fails."""
    top, bottom = vertex_values(M0, centre_radius, d_mid, d_rad, ends, taylor, target)
    sigma_max = np.max(top, axis=1)
    positive = np.all(bottom > 0, axis=1)
    sigma_min = np.where(positive, np.min(bottom, axis=1), 0.0)
    with np.errstate(divide="ignore", invalid="ignore"):
        ratio = np.max(top / np.where(positive[:, None], bottom, 1.0), axis=1) * (1 + 4 * UNIT)
    cond = np.where(positive & np.isfinite(ratio), ratio, np.inf)
    return sigma_max, sigma_min, cond
