"""The `physics` config key and the physical constraints: schema, validation, resolved form.

YAML (SI units; lengths of the geometry stay in design units):
  physics:
    unit_m                  metres per design unit, in [1e-6, 1e3]
    gravity_m_s2            along -z of the base frame, in [0, 1000] [9.81]
    payload                 {mass_kg in [1e-6, 1e7], com [x, y, z] in the platform frame, design units,
                            each within +-100 [0, 0, 0], inertia_kgm2: principal moments [Ixx, Iyy, Izz]
                            about the com along the platform axes, or a symmetric 3x3 list; physically
                            realisable, each radius of gyration sqrt(I / mass_kg) / unit_m in [1e-3, 1e3]
                            design units}; the whole moving mass (platform plate included), the legs massless
    wrenches                optional load cases [[fx, fy, fz, mx, my, mz], ...] (N, N m, base frame, at
                            the platform centre), each added to the weight [none]
    leg_stiffness_N_per_m   axial stiffness of one leg, in [1, 1e12] [the actuator's stiffness_N_per_m]
    actuator                optional, one leg's actuator from its data sheet (SI, model/actuator.py):
                            {length_m: [retracted, extended] joint centre to joint centre, 0 < retracted
                            < extended; force_N > 0; speed_m_s > 0; resolution_m > 0; stiffness_N_per_m in
                            [1, 1e12]; name}: every leg length within length_m / unit_m over the workspace,
                            force_N the default leg_force_N.max, stiffness_N_per_m the default
                            leg_stiffness_N_per_m (both given: they must agree)
  constraints:
    leg_force_N             {max: F > 0}: |f_i| <= F for every leg, pose and load case (needs physics);
                            at least the largest |weight + wrench force| / 6, else no design holds the
                            payload [the actuator's force_N: an explicit limit wins]
    natural_frequency_hz    {min: f > 0}: the first natural frequency >= f at every pose (needs physics)
Errors are ConfigError(file, dotted key, what is expected).
"""

from __future__ import annotations

import math

import numpy as np

from ...model.actuator import Actuator
from ...model.limits import PhysicalLimits
from ...model.physics import Physics
from ..errors import ConfigError
from .workspace_config import checked_mapping, checked_number

PHYSICS_KEYS = ("unit_m", "gravity_m_s2", "payload", "wrenches", "leg_stiffness_N_per_m", "actuator")
ACTUATOR_KEYS = ("name", "length_m", "force_N", "speed_m_s", "resolution_m", "stiffness_N_per_m")
PAYLOAD_KEYS = ("mass_kg", "com", "inertia_kgm2")
#: Keys of the `constraints` block that this module owns (the others: workspace_config.py).
PHYSICS_CONSTRAINT_KEYS = ("leg_force_N", "natural_frequency_hz")
#: Most load cases (each multiplies the force rows of the NLP).
MAX_WRENCHES = 20
#: Largest magnitude of a wrench component or a limit: far larger ones overflow when squared.
MAX_VALUE = 1e12
#: Admitted ranges (docs/configuration.md derives them). The frequencies depend on the payload
#: only through com / platform size and radius of gyration / platform size (model/physics.py);
#: within these, every index agrees with a 60-digit computation to 1e-9 relative or better for
#: designs of order one design unit, and the SI values neither overflow nor underflow.
UNIT_RANGE_M = (1e-6, 1e3)
GRAVITY_RANGE_M_S2 = (0.0, 1e3)
MASS_RANGE_KG = (1e-6, 1e7)
STIFFNESS_RANGE_N_PER_M = (1.0, 1e12)
#: Largest |com| component, design units (100 platform radii at the gauge's platform_radius 1).
COM_LIMIT = 100.0
#: Radius of gyration sqrt(I / m) / unit_m of each principal moment, design units.
GYRATION_RANGE = (1e-3, 1e3)


def _value(source, value, key, minimum=None, strict=False) -> float:
    number = checked_number(source, value, key, minimum, strict)
    if abs(number) > MAX_VALUE:
        raise ConfigError(source, key, f"expected a number of magnitude at most {MAX_VALUE:g}, got {value!r}")
    return number


def _in_range(source: str, value, key: str, bounds: tuple[float, float], what: str) -> float:
    """A finite number within [low, high] (the key's admitted range, named in the error)."""
    number = checked_number(source, value, key)
    low, high = bounds
    if not low <= number <= high:
        raise ConfigError(source, key, f"expected {what} in [{low:g}, {high:g}], got {value!r}")
    return number


def _vector(source: str, raw, key: str, size: int, what: str, limit: float = MAX_VALUE) -> tuple[float, ...]:
    if not isinstance(raw, list) or len(raw) != size:
        raise ConfigError(source, key, f"expected {what}, got {raw!r}")
    return tuple(_in_range(source, v, f"{key}[{i}]", (-limit, limit), "a number") for i, v in enumerate(raw))


def _inertia(source: str, raw, key: str, mass: float, unit: float) -> tuple[tuple[float, ...], ...]:
    expected = "principal moments [Ixx, Iyy, Izz] (kg m^2) or a symmetric 3x3 list"
    if isinstance(raw, list) and len(raw) == 3 and all(not isinstance(v, list) for v in raw):
        matrix = np.diag(_vector(source, raw, key, 3, expected, math.inf))
    elif isinstance(raw, list) and len(raw) == 3 and all(isinstance(row, list) for row in raw):
        rows = [
            _vector(source, row, f"{key}[{i}]", 3, "a row of 3 numbers (kg m^2) of a symmetric 3x3 inertia", math.inf)
            for i, row in enumerate(raw)
        ]
        matrix = np.array(rows)
        if not np.allclose(matrix, matrix.T, rtol=1e-12, atol=0.0):
            raise ConfigError(source, key, f"expected a symmetric 3x3 inertia, got {raw!r}")
    else:
        raise ConfigError(source, key, f"expected {expected}, got {raw!r}")
    # any finite size (the radii of gyration bound it below), scaled by a power of two (exact) to a
    # largest entry of order one: subnormal moments keep their digits
    exponent = int(np.frexp(np.abs(matrix).max())[1]) if np.abs(matrix).max() > 0 else 0
    scaled = np.linalg.eigvalsh(np.ldexp(matrix, -exponent))
    moments = np.ldexp(scaled, exponent)
    shown = [float(f"{m:.6g}") for m in moments]
    # a rigid body: principal moments > 0 and each at most the sum of the other two
    if scaled[0] <= 0 or scaled[2] > (scaled[0] + scaled[1]) * (1 + 1e-12):
        raise ConfigError(
            source,
            key,
            f"expected a rigid body's inertia (principal moments > 0, each <= the sum of the other two), "
            f"got moments {shown}",
        )
    gyration = np.sqrt(scaled / mass) * 2.0 ** (exponent / 2) / unit
    low, high = GYRATION_RANGE
    # a radius typed at an end of the range is in it, whatever the rounding of sqrt(I / m) / u
    if not (low * (1 - 1e-12) <= gyration[0] and gyration[2] <= high * (1 + 1e-12)):
        raise ConfigError(
            source,
            key,
            f"expected principal moments whose radii of gyration sqrt(I / mass_kg) / unit_m are in "
            f"[{low:g}, {high:g}] design units, got moments {shown} kg m^2 "
            f"(radii {[float(f'{g:.3g}') for g in gyration]})",
        )
    return tuple(tuple(float(v) for v in row) for row in matrix)


def parse_physics(raw, source: str) -> Physics | None:
    """Validate the `physics` mapping (None: absent) into a Physics; ConfigError on any problem."""
    if raw is None:
        return None
    raw = checked_mapping(source, raw, "physics", PHYSICS_KEYS)
    actuator = parse_actuator(raw.get("actuator"), "physics.actuator", source)
    for name in ("unit_m", "payload", "leg_stiffness_N_per_m"):
        if raw.get(name) is None and not (name == "leg_stiffness_N_per_m" and _actuator_stiffness(actuator)):
            raise ConfigError(source, f"physics.{name}", f"missing; expected {_EXPECTED[name]}")
    unit = _in_range(source, raw["unit_m"], "physics.unit_m", UNIT_RANGE_M, "metres per design unit")
    gravity = _in_range(
        source, raw.get("gravity_m_s2", 9.81), "physics.gravity_m_s2", GRAVITY_RANGE_M_S2, "an acceleration (m/s^2)"
    )
    payload = checked_mapping(source, raw["payload"], "physics.payload", PAYLOAD_KEYS)
    for name in ("mass_kg", "inertia_kgm2"):
        if payload.get(name) is None:
            raise ConfigError(source, f"physics.payload.{name}", f"missing; expected {_EXPECTED[name]}")
    mass = _in_range(source, payload["mass_kg"], "physics.payload.mass_kg", MASS_RANGE_KG, "a mass (kg)")
    com = (0.0, 0.0, 0.0)
    if payload.get("com") is not None:
        com = _vector(source, payload["com"], "physics.payload.com", 3, "[x, y, z] (design units)", COM_LIMIT)
    inertia = _inertia(source, payload["inertia_kgm2"], "physics.payload.inertia_kgm2", mass, unit)
    wrenches_raw = raw.get("wrenches") or []
    if not isinstance(wrenches_raw, list) or len(wrenches_raw) > MAX_WRENCHES:
        raise ConfigError(
            source, "physics.wrenches", f"expected a list of at most {MAX_WRENCHES} [fx, fy, fz, mx, my, mz]"
        )
    wrenches = tuple(
        _vector(source, w, f"physics.wrenches[{i}]", 6, "[fx, fy, fz, mx, my, mz] (N, N m)")
        for i, w in enumerate(wrenches_raw)
    )
    stiffness = _actuator_stiffness(actuator)
    if raw.get("leg_stiffness_N_per_m") is not None:
        given = _in_range(
            source, raw["leg_stiffness_N_per_m"], "physics.leg_stiffness_N_per_m", STIFFNESS_RANGE_N_PER_M, "N/m"
        )
        if stiffness is not None and given != stiffness:
            raise ConfigError(
                source,
                "physics.leg_stiffness_N_per_m",
                f"{given:g} N/m differs from physics.actuator.stiffness_N_per_m {stiffness:g} N/m; "
                "expected one of them (or both equal)",
            )
        stiffness = given
    return Physics(unit, gravity, mass, com, inertia, wrenches, stiffness)


def _actuator_stiffness(actuator: Actuator | None) -> float | None:
    return None if actuator is None else actuator.stiffness_N_per_m


def parse_actuator(raw, key: str, source: str, default_name: str = "actuator") -> Actuator | None:
    """Validate one actuator block (None: absent) at `key` (physics.actuator, actuators[i]); ConfigError."""
    if raw is None:
        return None
    raw = checked_mapping(source, raw, key, ACTUATOR_KEYS)
    lengths = raw.get("length_m")
    if lengths is None:
        raise ConfigError(source, f"{key}.length_m", "missing; expected [retracted, extended] (m)")
    retracted, extended = _vector(source, lengths, f"{key}.length_m", 2, "[retracted, extended] (m)")
    if not 0 < retracted < extended:
        raise ConfigError(
            source,
            f"{key}.length_m",
            f"expected 0 < retracted < extended (m, joint centre to joint centre), got {lengths!r}",
        )
    values = {}
    for name in ("force_N", "speed_m_s", "resolution_m"):
        if raw.get(name) is not None:
            values[name] = _value(source, raw[name], f"{key}.{name}", 0.0, strict=True)
    if raw.get("stiffness_N_per_m") is not None:
        values["stiffness_N_per_m"] = _in_range(
            source, raw["stiffness_N_per_m"], f"{key}.stiffness_N_per_m", STIFFNESS_RANGE_N_PER_M, "N/m"
        )
    name = raw.get("name", default_name)
    if not isinstance(name, str) or not name.strip() or not name.isprintable() or any(c in name for c in "/\\"):
        raise ConfigError(
            source, f"{key}.name", f"expected a printable name usable as a folder (no / or \\), got {name!r}"
        )
    if name.strip() in (".", ".."):
        raise ConfigError(source, f"{key}.name", f"expected a name usable as a folder, got {name!r}")
    return Actuator((retracted, extended), name=name.strip(), **values)


_EXPECTED = {
    "unit_m": f"metres per design unit in [{UNIT_RANGE_M[0]:g}, {UNIT_RANGE_M[1]:g}]",
    "payload": "{mass_kg, com, inertia_kgm2}",
    "leg_stiffness_N_per_m": f"the axial stiffness of one leg (N/m) in [{STIFFNESS_RANGE_N_PER_M[0]:g}, "
    f"{STIFFNESS_RANGE_N_PER_M[1]:g}] (or physics.actuator.stiffness_N_per_m)",
    "mass_kg": f"the moving mass (kg) in [{MASS_RANGE_KG[0]:g}, {MASS_RANGE_KG[1]:g}]",
    "inertia_kgm2": "principal moments [Ixx, Iyy, Izz] about the com (kg m^2)",
}


def split_constraints(raw) -> tuple[object, dict]:
    """(the `constraints` mapping without the physical keys, the physical keys); non-mappings unchanged."""
    if not isinstance(raw, dict):
        return raw, {}
    rest = {k: v for k, v in raw.items() if k not in PHYSICS_CONSTRAINT_KEYS}
    return rest, {k: v for k, v in raw.items() if k in PHYSICS_CONSTRAINT_KEYS}


def parse_physics_limits(
    raw: dict, physics: Physics | None, source: str, actuator: Actuator | None = None
) -> PhysicalLimits:
    """Validate `constraints.leg_force_N` and `constraints.natural_frequency_hz` (the leg force's
    default: the actuator's force_N); ConfigError on any problem."""
    values = {}
    for name, bound, field in (
        ("leg_force_N", "max", "leg_force_max_N"),
        ("natural_frequency_hz", "min", "natural_frequency_min_hz"),
    ):
        if raw.get(name) is None:
            continue
        key = f"constraints.{name}"
        if physics is None:
            raise ConfigError(source, key, "needs a physics key (unit_m, payload, leg_stiffness_N_per_m)")
        spec = checked_mapping(source, raw[name], key, (bound,))
        if spec.get(bound) is None:
            raise ConfigError(source, f"{key}.{bound}", "missing; expected a number > 0")
        values[field] = _value(source, spec[bound], f"{key}.{bound}", 0.0, strict=True)
    key = "constraints.leg_force_N.max"
    if "leg_force_max_N" not in values and actuator is not None and actuator.force_N is not None:
        values["leg_force_max_N"], key = actuator.force_N, "physics.actuator.force_N"
    if "leg_force_max_N" in values:
        _check_holdable(source, physics, values["leg_force_max_N"], key)
    return PhysicalLimits(**values)


def _check_holdable(source: str, physics: Physics, force_max: float, key: str) -> None:
    """ConfigError unless six legs of |f_i| <= force_max can carry every load case's force: the legs'
    forces sum to -F (sum f_i n_i = -F, |n_i| = 1), so |F| <= 6 force_max at any design and pose."""
    forces = physics.load_cases[:, :3] + np.array([0.0, 0.0, -physics.mass_kg * physics.gravity_m_s2])
    needed = np.linalg.norm(forces, axis=1)
    case = int(np.argmax(needed))
    if needed[case] > 6 * force_max:
        what = "the weight alone" if case == 0 else f"the weight with wrench {case}"
        raise ConfigError(
            source,
            key,
            f"the payload cannot be held: {what} is a force of {needed[case]:.6g} N and six legs of "
            f"{force_max:g} N carry at most {6 * force_max:.6g} N; expected a limit of at least "
            f"{needed[case] / 6:.6g} N (or a lighter payload)",
        )
