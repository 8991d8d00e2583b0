"""Second-order bounds on the extreme singular values over a box, valid also for clustered values.

With H(p) = [[0, M(p)], [M(p)^T, 0]] (eigenvalues +-sigma_i) and Q = [(u_j; v_j) / sqrt 2] the
float singular vectors of the centre's float matrix M0 for the bottom (or top) cluster of k <= 2
singular values, A(p) = Q^T H(p) Q (k, k) is smooth in p and

    A(c + d) = A(c) + sum_k G_k d_k + r(d),  |r_ij| <= sum_k rad([dA_ij/dp_k](P)) |d_k|,

G_k the midpoints of the box's enclosures of dA/dp_k. The cluster's singular values are within
e^2 / eta of eig(A(p)) (Li & Li 2005, quadratic residual bound), e >= ||H(p) Q - Q A(p)||, eta the
gap from eig(A(p)) to the rest of H(p)'s spectrum (located by Weyl about M0). lambda_min of the
linear part is concave in d and lambda_max convex, so their extremes over the box, and the
maximum of the quasi-convex ratio of the top one to the bottom one, are at the box's vertices.
Every excess is O(h^2) in the box width h. See docs/formulation.md for the proof.
"""

from __future__ import annotations

import itertools
import math
from dataclasses import dataclass

import numpy as np

#: Unit roundoff of doubles.
UNIT = np.finfo(float).eps / 2


def ball_arrays(matrix) -> tuple[np.ndarray, np.ndarray]:
    """arb_mat (r, c) -> float (mid, rad) with every entry's ball inside mid +- rad.

    The midpoint is rounded to a double (its error added to the radius); the radius, a 30-bit
    magnitude, converts exactly and is inflated by two units of roundoff anyway. A (mid, rad)
    pair of float arrays (float_model.py's, already rigorous) is returned as it is."""
    if isinstance(matrix, tuple):
        return matrix
    entries = matrix.entries()
    mid = np.array([float(x.mid()) for x in entries])
    rad = np.array([float(x.rad()) for x in entries])
    shape = (matrix.nrows(), matrix.ncols())
    return mid.reshape(shape), (rad * (1 + 4 * UNIT) + 2 * UNIT * np.abs(mid)).reshape(shape)


def gamma_bound(terms: int) -> float:
    """A float >= gamma_m = m u / (1 - m u) (Higham, Lemma 3.1), for an inner product of `terms` terms."""
    return (terms + 2) * UNIT * 1.01


def frobenius_upper(*parts: np.ndarray) -> float:
    """A float >= the Frobenius norm of the stacked non-negative arrays (rounding inflated)."""
    total = sum(float(np.sum(part * part)) for part in parts)
    count = sum(part.size for part in parts)
    return math.sqrt(total * (1 + gamma_bound(count))) * (1 + 2 * UNIT)


def product_with_error(A: np.ndarray, B: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(fl(A B), error bound >= |fl(A B) - A B| entrywise) for float matrices (last axes)."""
    inner = A.shape[-1]
    return A @ B, gamma_bound(inner) * (np.abs(A) @ np.abs(B)) * (1 + 2 * UNIT)


def _eigen_extremes(a: np.ndarray, b: np.ndarray, c: np.ndarray, k: int) -> tuple[np.ndarray, np.ndarray]:
    """lambda_min and lambda_max (float arrays) of [[a, b], [b, c]] (k = 2) or [[a]] (k = 1) per vertex."""
    if k == 1:
        return a, a
    middle, half = 0.5 * (a + c), 0.5 * (a - c)
    radius = np.sqrt(half * half + b * b)
    return middle - radius, middle + radius


def choose_cluster(low: np.ndarray, high: np.ndarray, side: str) -> tuple[int, float]:
    """(k, centre gap): the cluster size k in {1, 2} at the bottom or top of the proven singular
    values [low_i, high_i] (descending) of M0 whose gap to the rest of the spectrum is widest."""
    n = len(low)
    best = (0, -math.inf)
    for k in (1, 2):
        if k >= n:
            break
        if side == "bottom":
            gap = min(low[n - k - 1] - high[n - k], 2 * low[n - 1])
        else:
            gap = low[k - 1] - high[k]
        if gap > best[1]:
            best = (k, gap)
    return best


@dataclass(frozen=True)
class ClusterModel:
    """One cluster's model over a box: the indices (k,) of its singular values (descending
    order); A(c + d) = mid + sum_a slopes[a] d_a + r(d) with ||r|| <= remainder (mid (k, k),
    slopes (axes, k, k)); the cluster's singular values within `quadratic` of eig(A'(p)),
    A' = S A S with ||S^2 - I|| <= alpha / (1 - alpha); values: the per-vertex bounds."""

    indices: list
    mid: np.ndarray
    slopes: np.ndarray
    remainder: float
    quadratic: float
    alpha: float
    values: np.ndarray


class ClusterBounds:
    """Float inputs common to the bottom and top clusters of one box.

    M0 (n, n): the centre's float matrix, taken as exact; U, S, V: its float SVD; low, high:
    proven bounds on its singular values (descending); margin >= ||M(p) - M0||_2 over the box;
    centre_radius (n, n) >= |M(c) - M0|; box_radius (n, n) >= |M(p) - M0| over the box;
    d_mid, d_rad (axes, n, n): dM/dp_k(p) in d_mid +- d_rad over the box; deviations: balls of
    p_k - c_k, one per axis.
    """

    def __init__(self, M0, U, S, V, low, high, margin, centre_radius, box_radius, d_mid, d_rad, deviations):
        self.M0, self.U, self.S, self.V = M0, U, S, V
        self.low, self.high, self.margin = low, high, margin
        self.centre_radius, self.box_radius = centre_radius, box_radius
        self.d_mid, self.d_rad = d_mid, d_rad
        ends = [(float(d.lower()), float(d.upper())) for d in deviations]
        # Vertices of a box containing every deviation p - c (outward-rounded ends).
        self.vertices = np.array(list(itertools.product(*ends))) if ends else np.zeros((1, 0))
        self.reach = np.array([max(abs(lo), abs(hi)) for lo, hi in ends])
        self.n = len(S)
        self.centre_shift = frobenius_upper(centre_radius)  # >= ||M(c) - M0||_F

    def _projected_residual(self, Uk, Vk, B_mid, B_err, alpha: float, spread: float) -> float:
        """A float >= ||P (H(p) - H(c)) Q|| over the box, P the exact projector off span(Q').

        Mean value: sqrt 2 (H(p) - H(c)) Q lies in sum_k B_k d_k with B_k = [dM_k V; dM_k^T U]
        over the box (mid B_mid, radius B_err); (I - Q Q^T) B_mid = W_k in floats; the norm of
        sum_k W_k d_k is convex in d, so at most its largest value at a vertex; the radii add
        sum_k ||B_err_k|| |d_k|.
        """
        n = self.n
        stacked = np.vstack([Uk, Vk])  # sqrt 2 Q
        inner, inner_err = product_with_error(stacked.T, B_mid)
        outer, outer_err = product_with_error(stacked, inner)
        W = B_mid - 0.5 * outer
        W_err = 0.5 * (outer_err + np.abs(stacked) @ inner_err) * (1 + gamma_bound(2 * n)) + UNIT * np.abs(W)
        sums = np.einsum("va,arc->vrc", self.vertices, W)
        sums_err = np.einsum("va,arc->vrc", np.abs(self.vertices), gamma_bound(len(W)) * np.abs(W) + W_err)
        norms = np.sqrt(np.sum(sums * sums, axis=(1, 2)) * (1 + gamma_bound(sums[0].size)))
        norms += np.sqrt(np.sum(sums_err * sums_err, axis=(1, 2)))
        first = float(np.max(norms)) * (1 + 4 * UNIT)
        radii = float(np.sqrt(np.sum(B_err * B_err, axis=(1, 2)) * (1 + gamma_bound(B_err[0].size))) @ self.reach)
        radii *= 1 + gamma_bound(len(B_err))
        # The float I - Q Q^T differs from the exact projector by <= (1 + alpha) alpha / (1 - alpha).
        skew = (1 + alpha) * alpha / (1 - alpha) * spread
        return ((first + radii) / math.sqrt(2) * (1 + 4 * UNIT) + skew) * (1 + 8 * UNIT)

    def cluster(self, side: str):
        """Per vertex v (float array): sigma_min over the box >= the least value (side 'bottom'),
        sigma_max <= the greatest (side 'top'); None where the cluster is not separated from the
        rest of the spectrum over the box."""
        model = self.model(side)
        return None if model is None else model.values

    def model(self, side: str) -> ClusterModel | None:
        """The second-order model of the bottom or top cluster over the box (ClusterModel), or None."""
        n = self.n
        k, centre_gap = choose_cluster(self.low, self.high, side)
        if k == 0 or not centre_gap > 0:
            return None
        indices = list(range(n - k, n)) if side == "bottom" else list(range(k))
        Uk, Vk = self.U[:, indices], self.V[:, indices]
        S = self.S[indices]
        # Orthonormality of Q: Q^T Q = (Uk^T Uk + Vk^T Vk) / 2, alpha >= ||Q^T Q - I||_F.
        gu, gu_err = product_with_error(Uk.T, Uk)
        gv, gv_err = product_with_error(Vk.T, Vk)
        gram = 0.5 * (gu + gv) - np.eye(k)
        alpha = frobenius_upper(np.abs(gram) + 0.5 * (gu_err + gv_err) + 2 * UNIT * (np.abs(gram) + 1))
        if not alpha < 0.5:
            return None
        # Centre residual r0 >= ||H0 Q - Q Lambda||_F about the exact float matrix M0.
        mv, mv_err = product_with_error(self.M0, Vk)
        mu, mu_err = product_with_error(self.M0.T, Uk)
        left, right = mv - Uk * S, mu - Vk * S
        left_err = mv_err + UNIT * np.abs(Uk * S) + UNIT * np.abs(left)
        right_err = mu_err + UNIT * np.abs(Vk * S) + UNIT * np.abs(right)
        r0 = frobenius_upper(np.abs(left) + left_err, np.abs(right) + right_err) / math.sqrt(2) * (1 + 4 * UNIT)
        # ||(H(p) - H0) Q|| over the box: |M(p) - M0| <= box_radius entrywise.
        spread = (
            frobenius_upper(
                *(
                    part + gamma_bound(n) * part
                    for part in (self.box_radius @ np.abs(Vk), self.box_radius.T @ np.abs(Uk))
                )
            )
            / math.sqrt(2)
            * (1 + 4 * UNIT)
        )
        shrink = 1.0 / math.sqrt(1.0 - alpha) * (1 + 8 * UNIT)
        residual = (r0 + spread) * shrink * (1 + 4 * UNIT)  # e >= ||E'(p)||, Q' = Q (Q^T Q)^(-1/2)
        centre_residual = r0 * shrink * (1 + 4 * UNIT)
        lam_norm = float(np.max(np.abs(S)))
        # eig(Q'^T H0 Q') within delta0 of the float cluster values.
        base = math.sqrt(1 + alpha) * r0 + alpha * lam_norm
        delta0 = (base + (lam_norm + base) * alpha / (1 - alpha)) * (1 + 16 * UNIT)
        tau = max(delta0, centre_residual)

        # A(c) = sym(Uk^T M(c) Vk): M(c) in M0 +- centre_radius.
        uc, uc_err = product_with_error(Uk.T, self.M0)
        X, X_err = product_with_error(uc, Vk)
        X_rad = (
            X_err
            + uc_err @ np.abs(Vk) * (1 + gamma_bound(n))
            + np.abs(Uk).T @ self.centre_radius @ np.abs(Vk) * (1 + gamma_bound(2 * n))
        )
        mid = 0.5 * (X + X.T)
        rho = 0.5 * (X_rad + X_rad.T) + 2 * UNIT * np.abs(mid)
        # Slopes G_k = mid sym(Uk^T dM_k Vk) and the remainder's radii; B_k = [dM_k Vk; dM_k^T Uk].
        axes = len(self.d_mid)
        D, D_rad = self.d_mid, self.d_rad
        Y, Y_err = product_with_error(D, Vk)
        Z, Z_err = product_with_error(np.swapaxes(D, 1, 2), Uk)
        Y_rad = Y_err + D_rad @ np.abs(Vk) * (1 + gamma_bound(n))
        Z_rad = Z_err + np.swapaxes(D_rad, 1, 2) @ np.abs(Uk) * (1 + gamma_bound(n))
        B_mid, B_err = np.concatenate([Y, Z], axis=1), np.concatenate([Y_rad, Z_rad], axis=1)
        T, T_err = product_with_error(Uk.T, Y)
        T_rad = T_err + np.abs(Uk).T @ Y_rad * (1 + gamma_bound(n))
        slopes = 0.5 * (T + np.swapaxes(T, 1, 2))
        radius = 0.5 * (T_rad + np.swapaxes(T_rad, 1, 2)) + 2 * UNIT * np.abs(slopes)
        rho += np.einsum("aij,a->ij", radius, self.reach) * (1 + gamma_bound(axes))
        rho *= 1 + gamma_bound(axes + 1)
        projected = self._projected_residual(Uk, Vk, B_mid, B_err, alpha, spread)
        if projected < spread:
            residual = (r0 + self.centre_shift * math.sqrt(1 + alpha) + projected) * shrink * (1 + 4 * UNIT)
        # Entries of the linear part at every vertex, in floats: a_ij(v) = mid_ij + sum_k G_k,ij v_k.
        entries = mid[None] + np.einsum("va,aij->vij", self.vertices, slopes)
        size = np.abs(mid)[None] + np.einsum("va,aij->vij", np.abs(self.vertices), np.abs(slopes))
        entry_error = gamma_bound(axes + 1) * size  # floating-point sums (Higham 3.5)
        if k == 1:
            a = entries[:, 0, 0]
            lo_eig, hi_eig = a, a
            magnitude = np.abs(a)
            error = entry_error[:, 0, 0]
        else:
            a, b, c = entries[:, 0, 0], entries[:, 0, 1], entries[:, 1, 1]
            lo_eig, hi_eig = _eigen_extremes(a, b, c, k)
            magnitude = np.abs(a) + np.abs(b) + np.abs(c)
            # Weyl for the entries' rounding (Frobenius of a symmetric 2 x 2), plus the closed form's own.
            error = np.sqrt(entry_error[:, 0, 0] ** 2 + 2 * entry_error[:, 0, 1] ** 2 + entry_error[:, 1, 1] ** 2)
        error = (error + 32 * UNIT * magnitude) * (1 + 16 * UNIT)
        remainder = remainder_norm(rho)
        lower_A = float(np.min(lo_eig - error)) - remainder
        upper_A = float(np.max(hi_eig + error)) + remainder
        # Ostrowski: eig(S A S) = theta eig(A), theta in [1 / (1 + alpha), 1 / (1 - alpha)].
        lower_A = float(_scale_down(np.array([lower_A]), alpha)[0])
        upper_A = float(_scale_up(np.array([upper_A]), alpha)[0])
        margin = self.margin
        if side == "bottom":
            window = (float(self.low[n - 1]) - tau, float(self.high[n - k]) + tau)
            above = float(self.low[n - k - 1]) - centre_residual
            below = -float(self.low[n - 1]) + centre_residual
            if not (window[1] < above and window[0] > below):
                return None
            eta = min(above - margin - upper_A, lower_A - (below + margin))
        else:
            window = (float(self.low[k - 1]) - tau, float(self.high[0]) + tau)
            below = float(self.high[k]) + centre_residual
            if not window[0] > below:
                return None
            eta = lower_A - (below + margin)
        eta *= 1 - 8 * UNIT
        if not eta > 0:
            return None
        quadratic = quadratic_residual(residual, eta)
        if side == "bottom":
            # sigma_min(p) >= lambda_min(A'(p)) - quadratic, lambda_min(A'(p)) >= scaled lambda_min(A(p)).
            values = _scale_down(lo_eig - error - remainder, alpha) - quadratic
        else:
            values = _scale_up(hi_eig + error + remainder, alpha) + quadratic
        return ClusterModel(indices, mid, slopes, remainder, quadratic, alpha, values)


def remainder_norm(rho: np.ndarray) -> float:
    """A float >= ||r||_2 for every k x k matrix r with |r| <= rho entrywise (its Frobenius norm)."""
    return frobenius_upper(rho)


def quadratic_residual(residual: float, eta: float) -> float:
    """Li & Li (2005): |lambda_j(H) - lambda_j(diag(A', C'))| <= 2 e^2 / (eta + sqrt(eta^2 + 4 e^2)) <= e,
    for the off-diagonal block's norm e <= residual and the gap eta > 0 between eig(A') and eig(C')."""
    bound = min(residual, 2 * residual**2 / (eta + math.sqrt(eta * eta + 4 * residual**2)))
    return bound * (1 + 16 * UNIT)


def _scale_down(values: np.ndarray, alpha: float) -> np.ndarray:
    """Lower bounds of theta x, theta in [1 / (1 + alpha), 1 / (1 - alpha)], for x >= values (concave, increasing)."""
    scaled = np.where(values > 0, values / (1 + alpha), values / (1 - alpha))
    return scaled - 8 * UNIT * np.abs(scaled) - 1e-300


def _scale_up(values: np.ndarray, alpha: float) -> np.ndarray:
    """Upper bounds of theta x for x <= values (convex, increasing)."""
    scaled = np.where(values > 0, values / (1 - alpha), values / (1 + alpha))
    return scaled + 8 * UNIT * np.abs(scaled) + 1e-300


def cluster_bounds(inputs: ClusterBounds) -> tuple[float | None, float | None, float | None]:
    """(sigma_max upper, sigma_min lower, cond upper) from the cluster bounds, None where not available.

    The lower bound of sigma_min over the box is the least over vertices of the bottom cluster's
    per-vertex lower bound (concave in d, so its minimum over the box is at a vertex once the
    constant terms are subtracted); sigma_max's likewise; cond <= max over vertices of their ratio,
    a quasi-convex function of d.
    """
    bottom = inputs.cluster("bottom")
    top = inputs.cluster("top")
    sigma_min = float(np.min(bottom)) if bottom is not None else None
    sigma_max = float(np.max(top)) if top is not None else None
    cond = None
    if bottom is not None and top is not None and sigma_min > 0:
        cond = float(np.max(top / bottom)) * (1 + 4 * UNIT)
    return sigma_max, sigma_min, cond
