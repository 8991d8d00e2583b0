"""Checks of the public API's arguments: one clear sentence per bad input, raised before any
CasADi Function sees it (whose own errors name neither the argument nor what is expected)."""

from __future__ import annotations

import difflib
import math
import warnings
from collections.abc import Iterable

import numpy as np

from .pose import POSE_NAMES
from .three_points import ThreePoints

#: Largest |angle| (radians) a pose may hold: one turn. A larger one is almost surely degrees.
MAX_ANGLE_RAD = 2 * math.pi


def did_you_mean(name: str, valid: Iterable[str]) -> str:
    """' (did you mean 'x'?)' for the closest valid name, or '' when none is close."""
    close = difflib.get_close_matches(str(name).replace("_", ""), list(valid), n=1, cutoff=0.5)
    close = close or difflib.get_close_matches(str(name), list(valid), n=1, cutoff=0.5)
    return f" (did you mean '{close[0]}'?)" if close else ""


def checked_three_points(three_points) -> ThreePoints:
    """`three_points` itself when it is a ThreePoints; TypeError naming the fix otherwise."""
    if isinstance(three_points, ThreePoints):
        return three_points
    example = (
        f"ThreePoints(joints={tuple(three_points)})" if isinstance(three_points, tuple | list) else "ThreePoints()"
    )
    raise TypeError(
        f"three_points must be a ThreePoints (for example {example}), got {type(three_points).__name__} "
        f"{str(three_points)[:60]}"
    )


def checked_length(length) -> float | None:
    """J's characteristic length L: None (the default) or a finite number > 0."""
    if length is None:
        return None
    if isinstance(length, bool) or not isinstance(length, int | float | np.integer | np.floating):
        raise TypeError(f"length (L of J) must be a number > 0 or None, got {type(length).__name__}")
    if not (math.isfinite(length) and length > 0):
        raise ValueError(f"length (L of J) must be a finite number > 0, got {length}")
    return float(length)


def checked_poses(poses, what: str = "pose") -> np.ndarray:
    """Poses (N, 6) [x, y, z, roll, pitch, yaw] (length, radians) from (6,) or (N, 6); ValueError
    for another shape, a non-finite value or an angle beyond one turn (degrees given as radians)."""
    try:
        array = np.asarray(poses, dtype=float)
    except (TypeError, ValueError):
        raise TypeError(f"{what} must be numbers [{', '.join(POSE_NAMES)}], got {str(poses)[:80]}") from None
    rows = array[None, :] if array.ndim == 1 else array
    if rows.ndim != 2 or rows.shape[1] != 6 or len(rows) == 0:
        raise ValueError(f"{what} must have 6 entries [{', '.join(POSE_NAMES)}] per row, got shape {array.shape}")
    if not np.all(np.isfinite(rows)):
        raise ValueError(f"{what} must hold finite numbers")
    beyond = np.argwhere(np.abs(rows[:, 3:]) > MAX_ANGLE_RAD)
    if beyond.size:
        row, axis = beyond[0]
        raise ValueError(
            f"{what} {POSE_NAMES[3 + axis]} = {rows[row, 3 + axis]:g} rad is beyond one turn: pose angles are "
            "radians (convert degrees with numpy.radians)"
        )
    return rows


def in_radians(poses_deg, what: str) -> np.ndarray:
    """Poses (N, 6) or (6,) with angles in degrees -> the same with radians (a new array)."""
    try:
        array = np.array(poses_deg, dtype=float)
    except (TypeError, ValueError):
        raise TypeError(f"{what} must be numbers [{', '.join(POSE_NAMES)}], got {str(poses_deg)[:80]}") from None
    if array.ndim not in (1, 2) or array.shape[-1] != 6:
        raise ValueError(f"{what} must have 6 entries [{', '.join(POSE_NAMES)}] per row, got shape {array.shape}")
    array[..., 3:] = np.radians(array[..., 3:])
    return array


def one_of(radians, degrees, name: str, legacy=None):
    """The `{name}_rad` argument, or the `{name}_deg` one converted to radians; TypeError when more
    than one is given. legacy: the former unsuffixed `{name}` (radians), accepted with a
    DeprecationWarning for one release."""
    if legacy is not None:
        warnings.warn(
            f"{name}= is in radians and is renamed {name}_rad= (or give {name}_deg= in degrees)",
            DeprecationWarning,
            stacklevel=3,
        )
    given = [value for value in (radians, degrees, legacy) if value is not None]
    if len(given) > 1:
        raise TypeError(f"give {name}_rad (radians) or {name}_deg (degrees), not both")
    if degrees is not None:
        return in_radians(degrees, f"{name}_deg")
    return radians if radians is not None else legacy


def checked_pose(pose) -> np.ndarray:
    """One pose (6,); several poses are refused with the batched function's name."""
    array = np.asarray(pose, dtype=float) if not isinstance(pose, str) else pose
    if isinstance(array, np.ndarray) and array.ndim == 2 and array.shape[1] == 6 and len(array) != 1:
        raise ValueError(
            f"pose is one pose (6,), got {len(array)} poses {array.shape}: use evaluate_designs(designs, poses)"
        )
    return checked_poses(pose, "pose")[0]
