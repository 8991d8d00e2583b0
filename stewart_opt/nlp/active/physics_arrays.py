"""Leg forces and the first natural frequency at a batch of poses, with exact gradients, as numpy arrays.

The numbers of model/physics.py (design units, no Cholesky, no inverse of K), per pose k:

- leg forces f_kc (6,) per load case c: J_k^T f_kc = -w_kc, J = [n_i, (R b_i) x n_i] and w the
  scaled load [F; tau / u] (the weight at the com plus the case's wrench). Implicit
  differentiation of that solve: J^T df + dJ^T f = -dw, so df/dx = -J^-T d(J^T f + w)/dx with
  f held fixed; the inner Jacobian comes from a compiled Function of (design, offset, f), so
  dJ/dx never leaves C;
- the first natural frequency: the generalised eigenproblem K v = lambda M_rb v equals
  lambda = (k / m) sigma(G)^2 with G = [J_c,t, J_c,r W] (model/physics.py), so mu = sigma_min(G)^2
  is the least eigenvalue of G^T G and, v its unit eigenvector, dmu = 2 (G v)^T (dG v) (the
  form dlambda = v^T (dK - lambda dM_rb) v takes here: M_rb does not depend on the design).
  A cluster of equal frequencies gives the gradient of one member, which the three-fold
  symmetry of a pose makes the gradient of all, as for M's singular values (pose_arrays.py).

Everything is in the NLP's unit (lengths of `scale` design units each): forces in N,
frequencies f = rate sqrt(mu) in Hz with rate = sqrt(k / m) / (2 pi). The compiled Functions take
the physics as per-pose inputs (com, W, weight), so one library serves every payload.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace
from functools import cache

import casadi as ca
import numpy as np

from ...model.physics import SINGULAR_RTOL, Physics, inverse_gyration, semi_regular_physics
from ..compiled import compiled_function
from .pose_arrays import PoseBatch, over_poses, pose_batch

#: Per-pose physical inputs of the kernels: com (3), W (3, 3) column-major, weight m g (1).
PARAMETERS = 13
#: Where G^T G's least eigenvalue is below this share of its largest (sigma(G)'s ratio below
#: 1e-2), mu and v come from an SVD of G instead: eigh's relative error in mu, eps times that
#: ratio's inverse, reached 1e-8 on a start near a singularity (configs/datasheet_h840.yaml),
#: enough for SLSQP's line search to stall there (1e-8 here failed it, 1e-4 does not).
SVD_RTOL = 1e-4


def _symbols():
    design, offset = ca.SX.sym("design", 5), ca.SX.sym("offset", 6)
    parameters = ca.SX.sym("parameters", PARAMETERS)
    com, gyration, weight = parameters[:3], ca.reshape(parameters[3:12], 3, 3), parameters[12]
    pose = offset + ca.vertcat(0, 0, design[4], 0, 0, 0)
    out = semi_regular_physics()(
        design=design, pose=pose, unit_m=1.0, gravity=1.0, mass=weight, com=com, inertia=ca.DM.eye(3),
        wrench=ca.DM.zeros(6), stiffness=1.0,
    )  # fmt: skip
    about_com = out["J_com"]
    weighted = ca.horzcat(about_com[:, :3], about_com[:, 3:] @ gyration)  # G (6, 6)
    return design, offset, parameters, out["J"], weighted, out["load_scaled"]


@cache
def physics_values() -> ca.Function:
    """Function(design (5), offset (6), parameters (13)) -> J (6, 6), G (6, 6), w (6): the force
    Jacobian, the frequency matrix and the scaled load of the weight, design units; compiled."""
    design, offset, parameters, jacobian, weighted, load = _symbols()
    function = ca.Function("physics_values", [design, offset, parameters], [jacobian, weighted, load])
    return compiled_function(function)


@cache
def physics_gradients(cases: int) -> ca.Function:
    """Function(design (5), offset (6), [parameters (13), F (6, cases), v (6)]) -> D (6 cases, 5)
    = d vec(J^T F + w)/dx and dmu (1, 5) = d |G v|^2 / dx, F and v held fixed; compiled."""
    design, offset, parameters, jacobian, weighted, load = _symbols()
    forces, vector = ca.SX.sym("forces", 6, cases), ca.SX.sym("vector", 6)
    residual = ca.vec(jacobian.T @ forces + ca.repmat(load, 1, cases))
    extra = ca.vertcat(parameters, ca.vec(forces), vector)
    eigenvalue = ca.gradient(ca.sumsqr(weighted @ vector), design).T
    outputs = [ca.densify(ca.cse(ca.jacobian(residual, design))), ca.densify(eigenvalue)]
    function = ca.Function(f"physics_gradients_{cases}", [design, offset, extra], outputs)
    return compiled_function(function)


def _solved(jacobian: np.ndarray, loads: np.ndarray) -> np.ndarray:
    """f (K, C, 6) with J_k^T f_kc = -w_kc, J (K, 6, 6), loads w (K, C, 6)."""
    return np.swapaxes(np.linalg.solve(np.swapaxes(jacobian, 1, 2), -np.swapaxes(loads, 1, 2)), 1, 2)


def _rate(physics: Physics) -> float:
    """Hz per sqrt(mu): sqrt(k / m) / (2 pi)."""
    return math.sqrt(physics.leg_stiffness_N_per_m / physics.mass_kg) / (2 * math.pi)


@dataclass(frozen=True)
class PhysicsNumbers:
    """At K poses: forces (K, C, 6) N, dforces (K, C, 6, p) (None for values alone), mu (K,) the
    least eigenvalue of G^T G, dmu (K, p) or None; a singular or non-finite pose has forces inf
    (its gradients 0) and mu 0."""

    forces: np.ndarray
    mu: np.ndarray
    dforces: np.ndarray | None = None
    dmu: np.ndarray | None = None

    @property
    def pose_force(self) -> np.ndarray:
        """(K,) the largest |f_i| over legs and load cases."""
        return np.max(np.abs(self.forces), axis=(1, 2))


@dataclass(frozen=True)
class PhysicsState:
    """PhysicsArrays.state at K poses: forces (K, C, 6) N and mu (K,) as PhysicsNumbers', with J
    (K, 6, 6), G^T G's least eigenvector v (K, 6) and which poses are regular (K,), for the
    gradients."""

    forces: np.ndarray
    mu: np.ndarray
    jacobian: np.ndarray
    vectors: np.ndarray
    regular: np.ndarray


class PhysicsArrays:
    """Leg forces and the first frequency's eigenvalue mu with gradients at offsets (K, 6), all in
    the NLP's unit: `physics` in design units, `scale` design units per NLP length unit."""

    def __init__(self, physics: Physics, scale: float = 1.0):
        com = tuple(float(c) / scale for c in physics.com)
        self.physics = replace(physics, unit_m=physics.unit_m * scale, com=com)
        unit = self.physics.unit_m
        cases = physics.load_cases.copy()
        cases[:, 3:] /= unit  # [F; tau / u] as the scaled load
        self.cases = cases  # (C, 6)
        weight = physics.mass_kg * physics.gravity_m_s2
        self.parameters = np.concatenate([com, inverse_gyration(self.physics).ravel(order="F"), [weight]])
        #: Hz per sqrt(mu)
        self.rate = _rate(physics)
        self._values = physics_values()
        self._gradients = physics_gradients(len(cases))

    def frequency(self, mu) -> np.ndarray:
        """Hz from mu (any shape); 0 where mu <= 0."""
        return self.rate * np.sqrt(np.maximum(mu, 0.0))

    @staticmethod
    def mu_at(physics: Physics, hz: float) -> float:
        """The mu of a first frequency `hz` (Hz) for `physics` (independent of the unit)."""
        return (hz / _rate(physics)) ** 2

    def _solve(self, jacobian: np.ndarray, weighted: np.ndarray, load: np.ndarray, wanted=None, vectors=True):
        """forces (K, C, 6), mu (K,), the eigenvectors v (K, 6) and which poses are regular;
        wanted: (forces (K,), mu (K,)) bool, the poses whose forces and whose mu are computed
        (the others' forces stay inf; mu is computed wherever forces are, as the singularity
        test of those poses: without it a near-singular J gave forces of rounding, and SLSQP
        stalled), None for all; vectors: False for mu alone (v stays 0).

        mu and v from numpy's batched eigh of G^T G (several times faster than an SVD of G on
        6 x 6 matrices; mu's error eps sigma_max(G)^2, the verification's SVD is the model's).
        Near a singularity (SVD_RTOL) an SVD of G gives them. G = [J_c,t, J_c,r W] has J's rank
        (a shift of the twist and an invertible W), so a pose counts as singular where sigma(G)'s
        ratio is at most SINGULAR_RTOL, or where numpy cannot solve J^T f = -w."""
        count = len(jacobian)
        loads = load[:, None, :] + self.cases[None]  # (K, C, 6)
        forces = np.full(loads.shape, np.inf)
        mu, pairs = np.zeros(count), np.zeros((count, 6))
        regular = np.isfinite(jacobian).all(axis=(1, 2)) & np.isfinite(weighted).all(axis=(1, 2))
        want_forces = regular if wanted is None else regular & wanted[0]
        index = np.flatnonzero(regular if wanted is None else regular & (wanted[0] | wanted[1]))
        if len(index):
            gram = np.swapaxes(weighted[index], 1, 2) @ weighted[index]
            if vectors:
                eigenvalues, eigenvectors = np.linalg.eigh(gram)
                pairs[index] = eigenvectors[:, :, 0]
            else:
                eigenvalues = np.linalg.eigvalsh(gram)
            mu[index] = eigenvalues[:, 0]
            near = index[eigenvalues[:, 0] < SVD_RTOL * eigenvalues[:, -1]]
            if len(near):
                if vectors:
                    _, sigma, vt = np.linalg.svd(weighted[near])
                    pairs[near] = vt[:, -1, :]
                else:
                    sigma = np.linalg.svd(weighted[near], compute_uv=False)
                mu[near] = sigma[:, -1] ** 2
                # the model's rule (physics.SINGULAR_RTOL), on G: forces there are rounding
                regular[near[sigma[:, -1] <= SINGULAR_RTOL * sigma[:, 0]]] = False
            regular[index] &= mu[index] > 0
        index = np.flatnonzero(regular & want_forces)
        try:
            forces[index] = _solved(jacobian[index], loads[index])
        except np.linalg.LinAlgError:  # one by one: the exactly singular ones stay inf
            for k in index:
                try:
                    forces[k] = _solved(jacobian[k : k + 1], loads[k : k + 1])[0]
                except np.linalg.LinAlgError:
                    regular[k] = False
        return forces, mu, pairs, regular

    def _matrices(self, design, batch: PoseBatch, count: int):
        extra = np.broadcast_to(self.parameters, (count, PARAMETERS))
        flat_j, flat_g, load = batch.outputs(self._values, design, (36, 36, 6), extra)
        # column-major (6, 6) per pose: reshape gives the transpose
        return np.swapaxes(flat_j.reshape(-1, 6, 6), 1, 2), np.swapaxes(flat_g.reshape(-1, 6, 6), 1, 2), load

    def numbers(self, design, poses, free: list[int], wanted=None) -> PhysicsNumbers:
        """Forces, mu and their gradients in the `free` design columns at offsets (K, 6) or a
        PoseBatch; wanted: as _solve's (the others' gradients 0)."""
        batch = pose_batch(poses)
        state = self.state(design, batch, wanted)
        return self.derivatives(design, batch, state, free)

    def state(self, design, batch: PoseBatch, wanted=None) -> PhysicsState:
        """The values stage of `numbers` at a PoseBatch: forces and mu, with what their
        gradients need (an SLSQP line search asks for values alone at most of its points)."""
        count, cases = batch.count, len(self.cases)
        if count == 0:
            empty = np.zeros((0, 6, 6))
            return PhysicsState(np.zeros((0, cases, 6)), np.zeros(0), empty, np.zeros((0, 6)), np.zeros(0, bool))
        jacobian, weighted, load = self._matrices(design, batch, count)
        forces, mu, vectors, regular = self._solve(jacobian, weighted, load, wanted)
        return PhysicsState(forces, mu, jacobian, vectors, regular)

    def derivatives(self, design, batch: PoseBatch, state: PhysicsState, free: list[int]) -> PhysicsNumbers:
        """The gradients stage of `numbers`: `state` (from state() at the same design and batch)
        with dforces and dmu in the `free` design columns."""
        count, cases, p = batch.count, len(self.cases), len(free)
        forces = state.forces
        if count == 0:
            return PhysicsNumbers(forces, state.mu, np.zeros((0, cases, 6, p)), np.zeros((0, p)))
        finite_forces = np.where(np.isfinite(forces), forces, 0.0)
        extra = np.concatenate(
            [
                np.broadcast_to(self.parameters, (count, PARAMETERS)),
                finite_forces.reshape(count, 6 * cases),
                state.vectors,
            ],
            axis=1,
        )  # F (6, C) column-major is the cases' forces one after the other
        inner, dmu = batch.outputs(self._gradients, design, (6 * cases * 5, 5), extra)
        inner = inner.reshape(count, 5, cases, 6).transpose(0, 2, 3, 1)[..., free]  # (K, C, 6, p)
        dforces = np.zeros((count, cases, 6, p))
        solved = state.regular & np.isfinite(forces).all(axis=(1, 2))  # the poses whose forces were solved
        if solved.any():
            transposed = np.swapaxes(state.jacobian[solved], 1, 2)  # J^T (R, 6, 6)
            stacked = inner[solved].transpose(0, 2, 1, 3).reshape(int(solved.sum()), 6, cases * p)
            dforces[solved] = -np.linalg.solve(transposed, stacked).reshape(-1, 6, cases, p).transpose(0, 2, 1, 3)
        dmu = np.where(state.regular[:, None], dmu[:, free], 0.0)
        return PhysicsNumbers(forces, state.mu, dforces, dmu)

    def values(self, design, offsets) -> PhysicsNumbers:
        """Forces and mu alone at offsets (N, 6), any N (a pool check)."""
        offsets = np.asarray(offsets, dtype=float).reshape(-1, 6)
        extra = np.broadcast_to(self.parameters, (len(offsets), PARAMETERS))
        flat_j, flat_g, load = over_poses(self._values, design, offsets, (36, 36, 6), extra)
        jacobian = np.swapaxes(flat_j.reshape(-1, 6, 6), 1, 2)
        weighted = np.swapaxes(flat_g.reshape(-1, 6, 6), 1, 2)
        forces, mu, _, _ = self._solve(jacobian, weighted, load, vectors=False)
        return PhysicsNumbers(forces, mu)
