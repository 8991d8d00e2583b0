"""Clearance between legs: the exact minimum distance between two 3-D line segments."""

from __future__ import annotations

import itertools

import numpy as np

#: The 15 unordered pairs of the six legs.
LEG_PAIRS: tuple[tuple[int, int], ...] = tuple(itertools.combinations(range(6), 2))


def segment_distance(p0, p1, q0, q1) -> np.ndarray:
    """Minimum distance between the segments [p0, p1] and [q0, q1]; arrays (..., 3) -> (...).

    Closed form: the unconstrained closest points of the two lines, then the clamping cases
    (parameter of one segment clamped to [0, 1], the other re-projected and clamped), which
    also covers parallel and zero-length segments.
    """
    p0, p1, q0, q1 = (np.asarray(v, dtype=float) for v in (p0, p1, q0, q1))
    d1, d2, r = p1 - p0, q1 - q0, p0 - q0
    s, t = closest_parameters(d1, d2, r)
    closest_p = p0 + s[..., None] * d1
    closest_q = q0 + t[..., None] * d2
    return np.linalg.norm(closest_p - closest_q, axis=-1)


def closest_parameters(d1, d2, r) -> tuple[np.ndarray, np.ndarray]:
    """(s, t) in [0, 1] (...) of the closest points p0 + s d1, q0 + t d2 of two segments, from their
    directions d1, d2 and r = p0 - q0 (..., 3): segment_distance's closed form."""
    a = np.einsum("...i,...i", d1, d1)
    e = np.einsum("...i,...i", d2, d2)
    b = np.einsum("...i,...i", d1, d2)
    c = np.einsum("...i,...i", d1, r)
    f = np.einsum("...i,...i", d2, r)
    with np.errstate(divide="ignore", invalid="ignore"):
        denominator = a * e - b * b
        # Parallel (or degenerate) segments: any s works once t is clamped and s re-projected.
        parallel = denominator <= 1e-14 * a * e
        s = np.where(parallel, 0.0, np.clip((b * f - c * e) / denominator, 0.0, 1.0))
        t = np.where(e > 0, (b * s + f) / e, 0.0)
        # t outside [0, 1] (or segment 2 a point): clamp t, take the point of segment 1 closest to that end.
        t_clamped = np.clip(t, 0.0, 1.0)
        reproject = (t != t_clamped) | (e <= 0)
        s = np.where(reproject, np.where(a > 0, np.clip((b * t_clamped - c) / a, 0.0, 1.0), 0.0), s)
    return s, t_clamped


def leg_clearance(base, joints) -> np.ndarray:
    """Smallest distance between any two of the six legs.

    base (..., 6, 3) base joints, joints (..., 6, 3) platform joints, both in the base frame;
    leg i is the segment from base[i] to joints[i]. Returns (...) in the unit of length.
    """
    base, joints = np.asarray(base, dtype=float), np.asarray(joints, dtype=float)
    first, second = (list(index) for index in zip(*LEG_PAIRS))
    distances = segment_distance(
        base[..., first, :], joints[..., first, :], base[..., second, :], joints[..., second, :]
    )
    return distances.min(axis=-1)
