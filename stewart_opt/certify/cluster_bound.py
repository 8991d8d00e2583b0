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

import numpy as np

from .arb import arb, arb_mat

#: Unit roundoff of doubles.
UNIT = np.finfo(float).eps / 2


def _columns(matrix: np.ndarray, indices) -> object:
    return arb_mat([[float(matrix[r, j]) for j in indices] for r in range(matrix.shape[0])])


def _column_norms_upper(matrix) -> float:
    """A float >= the Frobenius norm of every matrix in the ball matrix `matrix`."""
    total = arb(0)
    for r in range(matrix.nrows()):
        for c in range(matrix.ncols()):
            magnitude = arb(float(matrix[r, c].abs_upper()))
            total += magnitude * magnitude
    return float(total.sqrt().upper())


def _mid_radius(ball) -> tuple[float, float]:
    mid = float(ball.mid())
    return mid, float((ball - mid).abs_upper())


def _symmetric_part(left, right, k: int):
    """Balls of (X_ij + X_ji) / 2 for X = left (k x k arb_mat), as a k x k list."""
    return [[(left[i, j] + right[j, i]) / 2 for j in range(k)] for i in range(k)]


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


class ClusterBounds:
    """Inputs common to the bottom and top clusters of one box."""

    def __init__(self, M0, U, S, V, low, high, margin, centre_matrix, box_matrix, derivatives, deviations):
        self.M0, self.U, self.S, self.V = M0, U, S, V
        self.low, self.high, self.margin = low, high, margin
        self.centre_matrix, self.box_matrix = centre_matrix, box_matrix
        self.derivatives = derivatives
        ends = [(float(d.lower()), float(d.upper())) for d in deviations]
        # Vertices of a box containing every deviation p - c (outward-rounded ends).
        self.vertices = np.array(list(itertools.product(*ends))) if ends else np.zeros((1, 0))
        self.reach = np.array([max(abs(lo), abs(hi)) for lo, hi in ends])
        self.n = len(S)
        # ||M(c) - M0||_F: the centre's ball around its float midpoint (rounding only).
        self.centre_shift = _column_norms_upper(centre_matrix - arb_mat([[float(v) for v in row] for row in M0]))

    def _projected_residual(self, B_mid, B_rad, indices, alpha: float, spread: float) -> float:
        """A float >= ||P (H(p) - H(c)) Q|| over the box, P the projector off Q's span.

        Mean value: (H(p) - H(c)) Q lies in sum_k B_k d_k with B_k the balls of dH/dp_k Q over the
        box; (I - Q Q^T) mid(B_k) = W_k in floats, the norm of sum_k W_k d_k is convex in d, so at
        most its largest value at a vertex; the radii add sum_k ||rad B_k|| |d_k|.
        """
        n = self.n
        Q = np.vstack([self.U[:, indices], self.V[:, indices]]) / math.sqrt(2)
        B_mid, B_rad = B_mid / math.sqrt(2), B_rad / math.sqrt(2) * (1 + 2 * UNIT)
        projection = np.einsum("rj,ajc->arc", Q, np.einsum("rj,arc->ajc", Q, B_mid))
        W = B_mid - projection
        W_error = (4 * n + 8) * UNIT * (
            np.abs(B_mid) + np.einsum("rj,ajc->arc", np.abs(Q), np.einsum("rj,arc->ajc", np.abs(Q), np.abs(B_mid)))
        ) + 2 * UNIT * np.abs(B_mid)
        sums = np.einsum("va,arc->vrc", self.vertices, W)
        sums_error = np.einsum("va,arc->vrc", np.abs(self.vertices), (len(W) + 2) * 2 * UNIT * np.abs(W) + W_error)
        first = float(np.max(np.sqrt(np.sum(sums * sums, axis=(1, 2))) + np.sqrt(np.sum(sums_error**2, axis=(1, 2)))))
        radii = float(np.sum(np.sqrt(np.sum(B_rad * B_rad, axis=(1, 2))) * self.reach))
        # The float I - Q Q^T differs from the exact projector by <= (1 + alpha) alpha / (1 - alpha).
        skew = (1 + alpha) * alpha / (1 - alpha) * spread
        return (first * (1 + 8 * n * UNIT) + radii * (1 + 8 * UNIT) + skew) * (1 + 8 * UNIT)

    def cluster(self, side: str):
        """Per vertex (float arrays) lambda bounds of the cluster's extreme singular value, or None.

        Returns (values, slack): the bottom cluster's sigma_min(p) >= values - slack
        (side 'bottom') or the top cluster's sigma_max(p) <= values + slack (side 'top') for every
        p whose deviation lies in the convex hull of the vertices, with values the extreme
        eigenvalue of the linear part at each vertex and slack >= 0 covering every other term.
        """
        n = self.n
        k, centre_gap = choose_cluster(self.low, self.high, side)
        if k == 0 or not centre_gap > 0:
            return None
        indices = list(range(n - k, n)) if side == "bottom" else list(range(k))
        Uk, Vk = _columns(self.U, indices), _columns(self.V, indices)
        sqrt2 = arb(2).sqrt()
        # Orthonormality of Q: Q^T Q = (Uk^T Uk + Vk^T Vk) / 2, alpha >= ||Q^T Q - I||_F.
        gram = (Uk.transpose() * Uk + Vk.transpose() * Vk) / 2
        for j in range(k):
            gram[j, j] -= 1
        alpha = _column_norms_upper(gram)
        if not alpha < 0.5:
            return None
        # Centre residual r0 >= ||H0 Q - Q Lambda||_F about the exact float matrix M0.
        M0 = arb_mat([[float(v) for v in row] for row in self.M0])
        lam = arb_mat(k, k)
        for j, index in enumerate(indices):
            lam[j, j] = arb(float(self.S[index]))
        r0 = math.sqrt(
            _column_norms_upper(M0 * Vk - Uk * lam) ** 2 + _column_norms_upper(M0.transpose() * Uk - Vk * lam) ** 2
        ) / float(sqrt2.lower())
        r0 *= 1 + 8 * UNIT
        # ||(H(p) - H0) Q|| over the box, from the box's ball matrix minus M0.
        delta = self.box_matrix - M0
        spread = math.sqrt(
            _column_norms_upper(delta * Vk) ** 2 + _column_norms_upper(delta.transpose() * Uk) ** 2
        ) / float(sqrt2.lower())
        spread *= 1 + 8 * UNIT
        shrink = 1.0 / math.sqrt(1.0 - alpha) * (1 + 8 * UNIT)
        residual = (r0 + spread) * shrink * (1 + 4 * UNIT)  # e >= ||E'(p)||, Q' = Q (Q^T Q)^(-1/2)
        centre_residual = r0 * shrink * (1 + 4 * UNIT)
        lam_norm = max(abs(float(self.S[i])) for i in indices)
        # eig(Q'^T H0 Q') within delta0 of the float cluster values.
        base = math.sqrt(1 + alpha) * r0 + alpha * lam_norm
        delta0 = (base + (lam_norm + base) * alpha / (1 - alpha)) * (1 + 16 * UNIT)
        tau = max(delta0, centre_residual)

        # A(c) and the derivative enclosures Q^T dH_k(P) Q, symmetrised.
        centre_left = Uk.transpose() * self.centre_matrix * Vk
        A_centre = _symmetric_part(centre_left, centre_left, k)
        mid = np.zeros((k, k))
        rho = np.zeros((k, k))
        for i in range(k):
            for j in range(k):
                mid[i, j], rho[i, j] = _mid_radius(A_centre[i][j])
        slopes = np.zeros((len(self.derivatives), k, k))
        axes = len(self.derivatives)
        # B_k = [dM_k V; dM_k^T U] / sqrt 2 (2n, k) over the box: floats of its midpoint and radius.
        B_mid, B_rad = np.zeros((axes, 2 * n, k)), np.zeros((axes, 2 * n, k))
        for axis, derivative in enumerate(self.derivatives):
            Y, Z = derivative * Vk, derivative.transpose() * Uk
            left = Uk.transpose() * Y
            ball = _symmetric_part(left, left, k)
            for i in range(k):
                for j in range(k):
                    slopes[axis, i, j], radius = _mid_radius(ball[i][j])
                    rho[i, j] += radius * self.reach[axis]
            for half, part in ((0, Y), (n, Z)):
                for r in range(n):
                    for j in range(k):
                        B_mid[axis, half + r, j], B_rad[axis, half + r, j] = _mid_radius(part[r, j])
        projected = self._projected_residual(B_mid, B_rad, indices, alpha, spread)
        if projected < spread:
            residual = (r0 + self.centre_shift * math.sqrt(1 + alpha) + projected) * shrink * (1 + 4 * UNIT)
        # Entries of the linear part at every vertex, in floats: a_ij(v) = mid_ij + sum_k G_k,ij v_k.
        entries = mid[None] + np.einsum("va,aij->vij", self.vertices, slopes)
        size = np.abs(mid)[None] + np.einsum("va,aij->vij", np.abs(self.vertices), np.abs(slopes))
        entry_error = (len(self.derivatives) + 2) * 2 * UNIT * size  # floating-point sums (Higham 3.5)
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
        remainder = float(np.sqrt(np.sum(rho * rho))) * (1 + 8 * UNIT)  # ||r|| <= ||rho||_F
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
        # Li & Li: |lambda_j(H) - lambda_j(diag(A', C'))| <= 2 e^2 / (eta + sqrt(eta^2 + 4 e^2)) <= e.
        quadratic = min(residual, 2 * residual**2 / (eta + math.sqrt(eta * eta + 4 * residual**2)))
        quadratic *= 1 + 16 * UNIT
        self.last = dict(side=side, k=k, eta=eta, residual=residual, r0=r0, spread=spread, quadratic=quadratic, remainder=remainder, lin=(float(lo_eig.min()), float(hi_eig.max())), margin=margin)
        if side == "bottom":
            # sigma_min(p) >= lambda_min(A'(p)) - quadratic, lambda_min(A'(p)) >= scaled lambda_min(A(p)).
            return _scale_down(lo_eig - error - remainder, alpha) - quadratic
        return _scale_up(hi_eig + error + remainder, alpha) + quadratic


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
