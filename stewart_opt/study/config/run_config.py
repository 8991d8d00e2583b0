"""Run configuration: the YAML schema as dataclasses, validated at load time.

YAML keys (unknown keys are errors), defaults in brackets:
  name              run name [the file's stem]; results go to results/<name>/
  variables         per design variable a1, a2, b1, b2, zp: {lower, upper} bounds (length,
                    lower >= 0, Eq. 16) [0, 10], or {value: x} to fix it
  three_points      {joints: [i, j, k]} platform joints 1..6 [1, 3, 5], or
                    {coordinates: [[x, y] x 3]} in units of the platform circumradius
  gauge             {platform_radius: r} [1.0], {base_radius: r}, or none; fixes the free scale
  costs             list of cost names [all four]
  initial_guesses   list of {name, a1, a2, b1, b2, zp} starts (any scale)
  random_starts     {count, seed [0], low [0.2], high [3.0]}: seeded uniform starts in [low, high]^5
  ipopt             IPOPT options passed through [tol 1e-8, max_iter 1000, mu_strategy adaptive]
  workspace         {translation, rotation_deg, samples, verify, scale}: poses the workspace costs
                    and the constraints are imposed on [none] (schema: study/config/workspace_config.py)
  constraints       {stroke_ratio, leg_length, joint_angle_deg, base_radius, leg_clearance} at every
                    sampled pose [none]; needs workspace
  jacobian          M [default] or J: the matrix of the workspace costs
  workspace_solver  slsqp [default] or ipopt: the solver tried first on the workspace NLPs (IPOPT
                    is the fallback either way; neutral-pose solves always use IPOPT)
  length            characteristic length L of J (length, > 0); required with jacobian: J
  certify           {gap [0.01], max_boxes [50000]}: proven bounds over the continuous workspace box
                    for every successful workspace solve (needs workspace and python-flint) [none];
                    with physics also of the largest |leg force| and the lowest first frequency
  physics           {unit_m, gravity_m_s2, payload, wrenches, leg_stiffness_N_per_m}: SI data for leg
                    forces, stiffness and natural frequencies [none]; with it the constraints may
                    also hold leg_force_N and natural_frequency_hz (schema: study/config/physics_config.py);
                    physics.actuator {length_m, force_N, speed_m_s, resolution_m, stiffness_N_per_m}
                    bounds every leg length over the workspace (with constraints.leg_length: both hold)
  actuators         a catalogue [{name, length_m, ...}, ...] of physics.actuator blocks, names distinct;
                    `run` designs for each one (study/execution/catalogue.py) [none]; needs physics, not
                    physics.actuator
Costs may be the neutral-pose ones or worst_condition_number, worst_min_singular_value,
conditioning_index, worst_leg_force, lowest_natural_frequency (these need workspace; the last
two need physics).
At least one start (an initial guess or random starts) is required; start names are unique.
The file is UTF-8 YAML with YAML 1.2 numbers (1e3 is a number); duplicate keys are errors and
its size, nesting and expanded aliases are bounded (study/config/yaml_file.py, the reader of every
YAML file). Lengths are at most MAX_LENGTH in magnitude; random starts are clipped into
the bounds; joints as T that coincide for a design within the bounds are refused.
"""

from __future__ import annotations

import dataclasses
import difflib
import functools
import math
import operator
import pickle
import reprlib
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from ...model.actuator import Actuator
from ...model.design import DESIGN_NAMES, hexagon_radius
from ...model.json_numbers import strict
from ...model.limits import PhysicalLimits, PoseLimits
from ...model.physics import Physics
from ...model.three_points import ThreePoints
from ...model.workspace import Workspace
from ...nlp.costs import COSTS, REGISTRY
from ...nlp.problems import DEFAULT_UPPER, Gauge, Variable
from ...nlp.solvers import rejected_option
from ...nlp.workspace import DEFAULT_SOLVER, SOLVERS
from ..errors import ConfigError
from .physics_config import parse_actuator, parse_physics, parse_physics_limits, split_constraints
from .workspace_config import parse_constraints, parse_workspace
from .yaml_file import read_yaml

TOP_KEYS = (
    "name",
    "variables",
    "three_points",
    "gauge",
    "costs",
    "initial_guesses",
    "random_starts",
    "ipopt",
    "workspace",
    "constraints",
    "jacobian",
    "length",
    "certify",
    "physics",
    "workspace_solver",
    "actuators",
)
#: Largest magnitude of a length (any unit): far larger ones overflow when squared in the model.
MAX_LENGTH = 1e12
#: Most starts a config may generate (each start is solved once per cost).
MAX_STARTS = 100_000
#: Longest run name in bytes (it names a folder, whose files add a suffix).
MAX_NAME_BYTES = 200


@dataclass(frozen=True)
class Start:
    """A named start design (5,), lengths in any scale."""

    name: str
    design: tuple[float, ...]


@dataclass(frozen=True)
class RunConfig:
    """A validated run configuration; `to_dict()` is the resolved form kept in the results."""

    name: str
    variables: dict[str, Variable]
    three_points: ThreePoints
    gauge: Gauge
    costs: tuple[str, ...]
    starts: tuple[Start, ...]
    ipopt: dict
    random_starts: dict | None = None
    source: str = ""
    initial_guesses: tuple[Start, ...] = field(default=())
    workspace: Workspace | None = None
    constraints: PoseLimits = PoseLimits()
    jacobian: str = "M"
    length: float | None = None
    #: the solver tried first on the workspace NLPs (nlp.workspace.SOLVERS)
    workspace_solver: str = DEFAULT_SOLVER
    #: {gap (relative, > 0), max_boxes (>= 1)} or None: certify the workspace optima.
    certify: dict | None = None
    physics: Physics | None = None
    physics_limits: PhysicalLimits = PhysicalLimits()
    #: physics.actuator: its lengths are in constraints.leg_length already (in design units)
    actuator: Actuator | None = None
    #: the `actuators` catalogue: this config once per actuator (each with its `actuator`), or ()
    catalogue: tuple[RunConfig, ...] = ()

    def to_dict(self) -> dict:
        resolved = {
            "name": self.name,
            "variables": {
                n: ({"value": v.lower} if v.fixed else {"lower": v.lower, "upper": v.upper})
                for n, v in self.variables.items()
            },
            "three_points": self.three_points.to_config(),
            "gauge": "none" if self.gauge.kind == "none" else {self.gauge.kind: self.gauge.value},
            "costs": list(self.costs),
            "initial_guesses": [{"name": s.name, **dict(zip(DESIGN_NAMES, s.design))} for s in self.initial_guesses],
            "random_starts": self.random_starts,
            "ipopt": self.ipopt,
            "starts": [{"name": s.name, **dict(zip(DESIGN_NAMES, s.design))} for s in self.starts],
            "workspace": None if self.workspace is None else self.workspace.to_config(),
            "constraints": self.constraints.to_config(),
            "jacobian": self.jacobian,
            "length": self.length,
        } | self._physics_dict()
        if self.certify is not None:
            # only when set, so that the fingerprints of configs without it do not change
            resolved["certify"] = self.certify
        if self.workspace_solver != DEFAULT_SOLVER:
            resolved["workspace_solver"] = self.workspace_solver  # likewise
        if self.catalogue:
            resolved["actuators"] = [variant.actuator.to_config() for variant in self.catalogue]
        return strict(resolved)  # an unbounded variable's upper: null, named under non_finite

    def _physics_dict(self) -> dict:
        # only configs with physics carry the key, so the records of the others are unchanged
        if self.physics is None:
            return {}
        physics = self.physics.to_config()
        if self.actuator is not None:
            physics["actuator"] = self.actuator.to_config()
        return {"physics": physics, "physics_constraints": self.physics_limits.to_config()}


class _Reader:
    """Checks values of one file, raising ConfigError(file, key path, expectation)."""

    def __init__(self, source: str):
        self.source = source

    def fail(self, key: str, expected: str):
        raise ConfigError(self.source, key, expected)

    def mapping(self, value, key: str, allowed: tuple[str, ...]) -> dict:
        if not isinstance(value, dict):
            self.fail(key or "top level", f"expected a mapping with keys from {', '.join(allowed)}, got {_kind(value)}")
        for name in value:
            if not isinstance(name, str) or name not in allowed:
                hint = difflib.get_close_matches(str(name), allowed, n=1)
                suggestion = f" (did you mean '{hint[0]}'?)" if hint else ""
                path = f"{key}.{name}" if key else str(name)
                self.fail(path, f"unknown key{suggestion}; expected one of {', '.join(allowed)}")
        return value

    def number(self, value, key: str, minimum: float | None = None, maximum: float = MAX_LENGTH) -> float:
        """A finite number in [minimum, maximum] (huge integers are refused, not overflowed)."""
        if isinstance(value, bool) or not isinstance(value, (int, float)) or not _finite(value):
            self.fail(key, f"expected a finite number, got {_show(value)}")
        if minimum is not None and value < minimum:
            self.fail(key, f"expected a number >= {minimum}, got {_show(value)}")
        if abs(value) > maximum:
            self.fail(key, f"expected a number of magnitude at most {maximum:g}, got {_show(value)}")
        return float(value)

    def integer(self, value, key: str, minimum: int, maximum: int | None = None) -> int:
        if isinstance(value, bool) or not isinstance(value, int):
            self.fail(key, f"expected an integer, got {_show(value)}")
        if value < minimum:
            self.fail(key, f"expected an integer >= {minimum}, got {_show(value)}")
        if maximum is not None and value > maximum:
            self.fail(key, f"expected an integer <= {maximum}, got {_show(value)}")
        return int(value)

    def text(self, value, key: str) -> str:
        if not isinstance(value, str) or not value.strip():
            self.fail(key, f"expected a non-empty string, got {_show(value)}")
        return value.strip()


def _finite(value) -> bool:
    try:
        return math.isfinite(value)
    except OverflowError:  # an integer beyond any float
        return False


_SHOW = reprlib.Repr()
_SHOW.maxlevel, _SHOW.maxlist, _SHOW.maxdict, _SHOW.maxstring, _SHOW.maxother = 2, 6, 6, 60, 60


def _show(value) -> str:
    """repr of a value for an error message: at most about 200 characters, whatever it holds."""
    text = _SHOW.repr(value)
    return text if len(text) <= 200 else text[:197] + "..."


def _kind(value) -> str:
    return {dict: "a mapping", list: "a list", str: "a string", type(None): "nothing"}.get(type(value), _show(value))


def _variables(reader: _Reader, raw, memo: dict | None = None) -> dict[str, Variable]:
    raw = {} if raw is None else reader.mapping(raw, "variables", DESIGN_NAMES)
    variables = {}
    for name in DESIGN_NAMES:
        spec = raw.get(name)
        variables[name] = _memoised(
            memo, f"variables.{name}", (spec,), functools.partial(_variable, reader, name, spec)
        )
    if all(v.fixed for v in variables.values()):
        reader.fail("variables", "all five design variables are fixed: leave at least one free to optimise")
    return variables


def _variable(reader: _Reader, name: str, spec) -> Variable:
    key = f"variables.{name}"
    spec = reader.mapping({} if spec is None else spec, key, ("lower", "upper", "value"))
    if "value" in spec:
        if "lower" in spec or "upper" in spec:
            reader.fail(key, "give either value (fixed) or lower/upper bounds, not both")
        value = reader.number(spec["value"], f"{key}.value")
        if value < 0:
            reader.fail(f"{key}.value", f"expected a number >= 0 (Eq. 16), got {value}")
        return Variable(value, value)
    lower = reader.number(spec.get("lower", 0.0), f"{key}.lower")
    upper = reader.number(spec.get("upper", DEFAULT_UPPER), f"{key}.upper")
    if lower < 0:
        reader.fail(f"{key}.lower", f"expected a bound >= 0 (Eq. 16), got {lower}")
    if lower > upper:
        reader.fail(key, f"expected lower <= upper, got lower {lower} > upper {upper}")
    return Variable(lower, upper)


def _memoised(memo: dict | None, kind: str, parts: tuple, compute):
    """compute(), or its result for the same raw parts seen before (memo: one per sweep).

    Only successes are kept (an error is raised again, naming its own grid point), and only
    for parts whose result depends on them alone. Parts are the same when they are the same
    objects (the base's parts no grid key touches: never written during a sweep) or pickle to
    the same bytes, which tell 1, 1.0, True, -0.0 and a key 1 from "1" apart (== and JSON do not)."""
    if memo is None:
        return compute()
    same = (kind, *map(id, parts))
    held = memo.get(same)
    if held is not None and all(map(operator.is_, held[0], parts)):  # held[0] keeps the ids in use
        return held[1]
    try:
        key = (kind, pickle.dumps(parts, protocol=5))
    except (pickle.PicklingError, TypeError, ValueError, RecursionError):
        return compute()
    if key not in memo:
        memo[key] = compute()
        memo[same] = (parts, memo[key])  # once per distinct part: the memo grows with those, not with calls
    return memo[key]


def _three_points(reader: _Reader, raw) -> ThreePoints:
    if raw is None:
        return ThreePoints()
    raw = reader.mapping(raw, "three_points", ("joints", "coordinates"))
    if len(raw) != 1:
        reader.fail("three_points", "expected exactly one of joints or coordinates")
    if "joints" in raw:
        joints = raw["joints"]
        if (
            not isinstance(joints, list)
            or len(joints) != 3
            or len(set(map(str, joints))) != 3
            or not all(isinstance(j, int) and not isinstance(j, bool) and 1 <= j <= 6 for j in joints)
        ):
            reader.fail(
                "three_points.joints", f"expected three distinct platform joints from 1..6, got {_show(joints)}"
            )
        return ThreePoints(joints=tuple(joints))
    points = raw["coordinates"]
    if not isinstance(points, list) or len(points) != 3 or not all(isinstance(p, list) and len(p) == 2 for p in points):
        reader.fail("three_points.coordinates", f"expected three [x, y] points, got {_show(points)}")
    values = [[reader.number(v, f"three_points.coordinates[{i}]") for v in p] for i, p in enumerate(points)]
    try:
        return ThreePoints(joints=None, coordinates=tuple(map(tuple, values)))
    except ValueError as error:
        reader.fail("three_points.coordinates", f"expected three non-collinear points ({error})")


#: Platform joints that meet when one side of the platform hexagon is zero: (i, j, side).
_MEETING_JOINTS = ((1, 2, "b1"), (3, 4, "b1"), (5, 6, "b1"), (2, 3, "b2"), (4, 5, "b2"), (6, 1, "b2"))


def _admissible_points(reader: _Reader, points: ThreePoints, variables: dict[str, Variable], gauge: Gauge):
    """Refuse joints as T that coincide for some design within the bounds (two joints of one
    side meet where that side is zero: M is not defined there and the NLPs degenerate near it).
    Coordinates are fixed in the platform frame and were checked for collinearity already."""
    if points.joints is None:
        return points
    for first, second, side in _MEETING_JOINTS:
        if first not in points.joints or second not in points.joints:
            continue
        other = variables["b2" if side == "b1" else "b1"]
        reachable = variables[side].lower == 0.0 and (
            gauge.kind != "platform_radius" or hexagon_radius(0.0, other.upper) >= gauge.value
        )
        if reachable:
            reader.fail(
                "three_points.joints",
                f"joints {first} and {second} coincide where {side} = 0, which the bounds allow; choose one joint "
                f"of each pair (e.g. [1, 3, 5] or [2, 4, 6]) or a lower bound > 0 on {side}",
            )
    return points


def _gauge(reader: _Reader, raw, variables: dict[str, Variable]) -> Gauge:
    scale_fixed = [n for n, v in variables.items() if v.fixed and v.lower > 0]
    if raw is None:
        # default: platform circumradius 1, unless a fixed length already sets the scale
        if scale_fixed:
            return Gauge("none")
        _check_reach(reader, "gauge", Gauge(), variables, " (the default gauge: platform_radius 1.0)")
        return Gauge()
    if raw == "none" or raw is False:
        return Gauge("none")
    raw = reader.mapping(raw, "gauge", ("platform_radius", "base_radius"))
    if len(raw) != 1:
        reader.fail("gauge", "expected exactly one of platform_radius, base_radius (or none)")
    ((kind, value),) = raw.items()
    value = reader.number(value, f"gauge.{kind}")
    if value <= 0:
        reader.fail(f"gauge.{kind}", f"expected a radius > 0, got {value}")
    if scale_fixed:
        reader.fail("gauge", f"the fixed non-zero {', '.join(scale_fixed)} already set the scale; use gauge: none")
    _check_reach(reader, f"gauge.{kind}", Gauge(kind, value), variables, "")
    return Gauge(kind, value)


def _check_reach(reader: _Reader, key: str, gauge: Gauge, variables: dict[str, Variable], which: str) -> None:
    """The gauged circumradius must be reachable within the bounds on its two sides."""
    sides = ("b1", "b2") if gauge.kind == "platform_radius" else ("a1", "a2")
    long, short = variables[sides[0]], variables[sides[1]]
    smallest, largest = hexagon_radius(long.lower, short.lower), hexagon_radius(long.upper, short.upper)
    if not smallest <= gauge.value <= largest:
        reader.fail(
            key,
            f"radius {gauge.value:g}{which} is out of reach of the bounds on {', '.join(sides)} "
            f"(they allow radii {smallest:.6g} to {largest:.6g}); change the bounds or the gauge",
        )


def _start(reader: _Reader, raw, index: int, variables: dict[str, Variable]) -> Start:
    key = f"initial_guesses[{index}]"
    raw = reader.mapping(raw, key, ("name",) + DESIGN_NAMES)
    name = reader.text(raw.get("name", f"guess{index}"), f"{key}.name")
    if not name.isprintable():  # it is printed in progress lines, tables and reports
        reader.fail(f"{key}.name", f"expected a printable name (no control codes), got {_show(name)}")
    values = []
    for variable in DESIGN_NAMES:
        if variable not in raw:
            if variables[variable].fixed:
                values.append(variables[variable].lower)
                continue
            reader.fail(f"{key}.{variable}", "missing; every start needs a1, a2, b1, b2, zp")
        value = reader.number(raw[variable], f"{key}.{variable}")
        bound = variables[variable]
        if bound.fixed:
            if value != bound.lower:
                reader.fail(f"{key}.{variable}", f"expected the fixed value {bound.lower}, got {value}")
        elif not bound.lower <= value <= bound.upper:
            reader.fail(
                f"{key}.{variable}", f"expected a value within the bounds [{bound.lower}, {bound.upper}], got {value}"
            )
        values.append(value)
    return Start(name, tuple(values))


def random_designs(count: int, seed: int, low: float, high: float) -> np.ndarray:
    """Seeded uniform starts (count, 5) in [low, high]^5."""
    return np.random.default_rng(seed).uniform(low, high, size=(count, len(DESIGN_NAMES)))


def _random_starts(
    reader: _Reader, raw, variables: dict[str, Variable] | None = None, memo: dict | None = None
) -> tuple[dict | None, list[Start]]:
    if raw is None:
        return None, []
    raw = reader.mapping(raw, "random_starts", ("count", "seed", "low", "high"))
    if "count" not in raw:
        reader.fail("random_starts.count", "missing; expected an integer >= 1")
    count = reader.integer(raw["count"], "random_starts.count", 1, MAX_STARTS)
    seed = reader.integer(raw.get("seed", 0), "random_starts.seed", 0)
    low = reader.number(raw.get("low", 0.2), "random_starts.low", 0.0)
    high = reader.number(raw.get("high", 3.0), "random_starts.high", 0.0)
    if low > high:
        reader.fail("random_starts", f"expected low <= high, got low {low} > high {high}")
    designs = _memoised(
        memo, "random_designs", (count, seed, low, high), lambda: random_designs(count, seed, low, high)
    )
    if variables is not None:
        # starts lie within the bounds (fixed values exact), whatever [low, high] is
        lower = np.array([variables[n].lower for n in DESIGN_NAMES])
        upper = np.array([variables[n].upper for n in DESIGN_NAMES])
        designs = np.clip(designs, lower, upper)
    starts = [Start(f"random{i:03d}", tuple(d)) for i, d in enumerate(designs.tolist())]  # Python floats
    return {"count": count, "seed": seed, "low": low, "high": high}, starts


def _ipopt(reader: _Reader, raw) -> dict:
    if raw is None:
        return {}
    if not isinstance(raw, dict):
        reader.fail("ipopt", f"expected a mapping of IPOPT options, got {_kind(raw)}")
    for key, value in raw.items():
        if not isinstance(key, str):
            reader.fail(f"ipopt.{key}", "expected an option name (a string)")
        if not isinstance(value, (int, float, str)) or isinstance(value, bool):
            reader.fail(f"ipopt.{key}", f"expected a number or a string, got {_show(value)}")
        if isinstance(value, float) and not math.isfinite(value):
            reader.fail(f"ipopt.{key}", f"expected a finite number, got {_show(value)}")
        if key in INTEGER_IPOPT_OPTIONS and not isinstance(value, int):
            reader.fail(f"ipopt.{key}", f"expected an integer (IPOPT's {key} is one), got {_show(value)}")
    rejected = rejected_option(raw)
    if rejected:
        reader.fail(f"ipopt.{rejected[0]}", rejected[1])
    for key, value in raw.items():
        problem = _unusable_option(key, value)
        if problem:
            reader.fail(f"ipopt.{key}", problem)
    return dict(raw)


#: IPOPT options that take an integer (IPOPT itself would silently truncate 5.5 to 5).
INTEGER_IPOPT_OPTIONS = frozenset(
    (
        "max_iter",
        "print_level",
        "file_print_level",
        "print_frequency_iter",
        "acceptable_iter",
        "max_soc",
        "max_resto_iter",
        "max_filter_resets",
        "filter_reset_trigger",
        "watchdog_shortened_iter_trigger",
        "watchdog_trial_iter_max",
        "limited_memory_max_history",
        "limited_memory_max_skipping",
        "max_refinement_steps",
        "min_refinement_steps",
        "accept_after_max_steps",
        "soc_method",
        "num_linear_variables",
        "mumps_mem_percent",
        "mumps_permuting_scaling",
        "mumps_pivot_order",
        "mumps_scaling",
    )
)


def _unusable_option(key: str, value) -> str | None:
    """Why IPOPT cannot run with this one option as given (its own range and availability
    checks, e.g. print_level 0..12 or a linear solver that is not installed), or None."""
    import casadi as ca

    from ...nlp.solvers import silenced_stdout

    x = ca.SX.sym("x")
    quiet = {"sb": "yes"} | ({} if key == "print_level" else {"print_level": 0})
    try:
        with silenced_stdout():
            solver = ca.nlpsol(
                "check", "ipopt", {"x": x, "f": (x - 1) ** 2}, {"ipopt": quiet | {key: value}, "print_time": False}
            )
            solver(x0=0)
    except RuntimeError:
        return f"IPOPT rejects the value {_show(value)} (see IPOPT's documentation of {key} for its range)"
    if solver.stats().get("return_status") == "Invalid_Option":
        if key == "linear_solver":
            return f"linear solver {_show(value)} is not available in this IPOPT (mumps is)"
        return f"IPOPT cannot use the value {_show(value)} here"
    return None


def _workspace_keys(reader: _Reader, raw: dict, costs: list) -> dict:
    """The RunConfig fields workspace, constraints, jacobian, length, checked against the costs."""
    workspace = None if raw.get("workspace") is None else parse_workspace(raw["workspace"], reader.source)
    kinematic, physical = split_constraints(raw.get("constraints"))
    constraints = parse_constraints(kinematic, reader.source)
    physics = parse_physics(raw.get("physics"), reader.source)
    actuator = None if physics is None else parse_actuator(raw["physics"].get("actuator"), "", reader.source)
    physics_limits = parse_physics_limits(physical, physics, reader.source, actuator)
    if actuator is not None:
        if workspace is None:
            reader.fail("physics.actuator", "its lengths bound every leg over the workspace; add a workspace key")
        constraints = _actuator_lengths(reader, constraints, actuator, physics.unit_m)
    if workspace is None:
        needing = next((i for i, cost in enumerate(costs) if "workspace" in REGISTRY[cost].needs), None)
        if needing is not None:
            reader.fail(f"costs[{needing}]", f"{costs[needing]} is a cost over a workspace; add a workspace key")
        if constraints.active() or physics_limits.active():
            reader.fail("constraints", "constraints are imposed on the workspace's poses; add a workspace key")
    jacobian = raw.get("jacobian", "M")
    if jacobian not in ("M", "J"):
        reader.fail("jacobian", f"expected M (three-point) or J (classical), got {_show(jacobian)}")
    length = None if raw.get("length") is None else reader.number(raw["length"], "length")
    if length is not None and length <= 0:
        reader.fail("length", f"expected a characteristic length > 0, got {length}")
    physical_cost = next((i for i, cost in enumerate(costs) if "physics" in REGISTRY[cost].needs), None)
    if physical_cost is not None and physics is None:
        reader.fail(f"costs[{physical_cost}]", f"{costs[physical_cost]} is a physical cost; add a physics key")
    if jacobian == "J" and length is None:
        reader.fail("length", "missing; jacobian: J needs the characteristic length L (length > 0)")
    certify = _certify(reader, raw.get("certify"), workspace)
    solver = raw.get("workspace_solver", DEFAULT_SOLVER)
    if solver not in SOLVERS:
        reader.fail("workspace_solver", f"expected one of {', '.join(SOLVERS)}, got {_show(solver)}")
    return {
        "workspace_solver": solver,
        "workspace": workspace,
        "constraints": constraints,
        "jacobian": jacobian,
        "length": length,
        "certify": certify,
        "physics": physics,
        "physics_limits": physics_limits,
        "actuator": actuator,
    }


def _actuator_lengths(reader: _Reader, constraints: PoseLimits, actuator: Actuator, unit_m: float) -> PoseLimits:
    """constraints with leg_length the actuator's lengths / unit_m (design units), within an
    explicit leg_length too (both limits hold: the tighter end of each wins)."""
    low, high = actuator.leg_length_limits(unit_m)
    if constraints.leg_length is not None:
        given = constraints.leg_length
        low, high = max(low, given[0]), min(high, given[1])
        if low > high:
            reader.fail(
                "physics.actuator.length_m",
                f"the actuator's leg lengths [{actuator.length_m[0]:g}, {actuator.length_m[1]:g}] m are "
                f"[{low:g}, {high:g}] design units within constraints.leg_length [{given[0]:g}, {given[1]:g}]: "
                "expected overlapping ranges",
            )
    return dataclasses.replace(constraints, leg_length=(low, high))


def _certify(reader: _Reader, raw, workspace) -> dict | None:
    """The certify key: {gap, max_boxes}, or None when absent."""
    if raw is None:
        return None
    raw = reader.mapping(raw, "certify", ("gap", "max_boxes"))
    if workspace is None:
        reader.fail("certify", "certifies results over a workspace; add a workspace key")
    if any(workspace.pivot):
        reader.fail(
            "certify",
            f"certifies rotations about the platform centre only, the workspace's pivot is {list(workspace.pivot)}: "
            "drop workspace.pivot or certify",
        )
    gap = reader.number(raw.get("gap", 0.01), "certify.gap", maximum=1e6)
    if gap <= 0:
        reader.fail("certify.gap", f"expected a relative gap > 0, got {gap}")
    max_boxes = reader.integer(raw.get("max_boxes", 50000), "certify.max_boxes", 1, 10_000_000)
    return {"gap": gap, "max_boxes": max_boxes}


def parse_config(raw, source: str = "<config>", default_name: str = "run", memo: dict | None = None) -> RunConfig:
    """Validate a YAML document (already parsed) into a RunConfig; ConfigError on any problem.

    memo: a dict shared by the calls for one sweep's grid points; the parts each depends on
    alone (a variable's bounds, three_points, ipopt, the workspace keys, the random designs)
    are checked once per distinct text, the rest (how they combine) at every call."""
    reader = _Reader(source)
    raw = reader.mapping(raw, "", TOP_KEYS)
    if raw.get("actuators") is not None:
        return _catalogue(reader, raw, default_name, memo)
    name = reader.text(raw.get("name", default_name), "name")
    if any(c in name for c in "/\\") or name in (".", "..") or not name.isprintable():
        reader.fail("name", f"expected a plain name usable as a folder (no / \\ or control codes), got {_show(name)}")
    if len(name.encode("utf-8")) > MAX_NAME_BYTES:
        reader.fail("name", f"expected a name of at most {MAX_NAME_BYTES} bytes, got {len(name.encode('utf-8'))}")
    variables = _variables(reader, raw.get("variables"), memo)
    costs = raw.get("costs", list(COSTS))
    if not isinstance(costs, list) or not costs:
        reader.fail("costs", f"expected a non-empty list of cost names from {', '.join(COSTS)}")
    known = tuple(REGISTRY)  # every cost registered by now, a user's own included
    for index, cost in enumerate(costs):
        if not isinstance(cost, str) or cost not in known:
            hint = difflib.get_close_matches(str(cost), known, n=1)
            suggestion = f" (did you mean '{hint[0]}'?)" if hint else ""
            reader.fail(f"costs[{index}]", f"unknown cost {_show(cost)}{suggestion}; valid costs: {', '.join(known)}")
    guesses_raw = raw.get("initial_guesses", [])
    if not isinstance(guesses_raw, list):
        reader.fail("initial_guesses", f"expected a list of starts, got {_kind(guesses_raw)}")
    guesses = [_start(reader, g, i, variables) for i, g in enumerate(guesses_raw)]
    names = [g.name for g in guesses]
    duplicate = next((n for n in names if names.count(n) > 1), None)
    if duplicate:
        reader.fail("initial_guesses", f"expected distinct names, '{duplicate}' appears twice")
    if len(guesses) > MAX_STARTS:
        reader.fail("initial_guesses", f"expected at most {MAX_STARTS} starts, got {len(guesses)}")
    random_spec, random = _random_starts(reader, raw.get("random_starts"), variables, memo)
    generated = {start.name for start in random}
    clash = next((i for i, g in enumerate(guesses) if g.name in generated), None)
    if clash is not None:
        reader.fail(
            f"initial_guesses[{clash}].name",
            f"{_show(guesses[clash].name)} is the name of a random start; start names must be unique",
        )
    if not guesses and not random:
        reader.fail("initial_guesses", "no starts: give initial_guesses or random_starts (count >= 1)")
    # the order of the checks is that of the fields (the first error of a document is reported)
    three_points_raw = raw.get("three_points")
    three_points = _memoised(memo, "three_points", (three_points_raw,), lambda: _three_points(reader, three_points_raw))
    gauge = _gauge(reader, raw.get("gauge"), variables)
    workspace_part = (costs, *(raw.get(key) for key in _WORKSPACE_PART))
    return RunConfig(
        name=name,
        variables=variables,
        three_points=_admissible_points(reader, three_points, variables, gauge),
        gauge=gauge,
        costs=tuple(dict.fromkeys(costs)),
        starts=tuple(guesses + random),
        ipopt=dict(_memoised(memo, "ipopt", (raw.get("ipopt"),), lambda: _ipopt(reader, raw.get("ipopt")))),
        random_starts=random_spec,
        source=source,
        initial_guesses=tuple(guesses),
        **_memoised(memo, "workspace", workspace_part, lambda: _workspace_keys(reader, raw, costs)),
    )


def _catalogue(reader: _Reader, raw: dict, default_name: str, memo: dict | None) -> RunConfig:
    """A config with `actuators`: the document once per actuator as physics.actuator, in a
    RunConfig whose `catalogue` holds them (its own fields: the first actuator's, actuator None)."""
    blocks = raw["actuators"]
    if not isinstance(blocks, list) or not blocks:
        reader.fail("actuators", f"expected a non-empty list of blocks {{name, length_m, ...}}, got {_show(blocks)}")
    if not isinstance(raw.get("physics"), dict):
        reader.fail("actuators", "an actuator's lengths are in metres: add a physics key (unit_m, payload)")
    if raw["physics"].get("actuator") is not None:
        reader.fail("actuators", "give physics.actuator (one actuator) or actuators (a catalogue), not both")
    names = []
    for index, block in enumerate(blocks):
        key = f"actuators[{index}]"
        if isinstance(block, dict) and block.get("name") is None:
            reader.fail(f"{key}.name", "missing; every actuator of a catalogue is named")
        names.append(parse_actuator(block, key, reader.source).name)
        if names.count(names[-1]) > 1:
            reader.fail(f"{key}.name", f"expected distinct names, {_show(names[-1])} appears twice")
    memo = {} if memo is None else memo
    variants = []
    for index, block in enumerate(blocks):
        document = {key: value for key, value in raw.items() if key != "actuators"}
        document["physics"] = dict(raw["physics"], actuator=block)
        try:
            variants.append(parse_config(document, reader.source, default_name, memo))
        except ConfigError as error:  # named by its place in the catalogue
            if not error.key.startswith("physics.actuator"):
                raise
            raise ConfigError(reader.source, f"actuators[{index}]{error.key[16:]}", error.expected) from None
    return dataclasses.replace(variants[0], actuator=None, catalogue=tuple(variants))


#: The top-level keys _workspace_keys reads (with the costs): its memo key.
_WORKSPACE_PART = ("workspace", "constraints", "physics", "jacobian", "length", "certify", "workspace_solver")


def one_run(config: RunConfig, command: str) -> RunConfig:
    """The config itself when it is one run; a ConfigError for an `actuators` catalogue, which only
    `stewart-opt run` designs (one run per actuator): `command` is named in the error."""
    if config.catalogue:
        raise ConfigError(
            config.source or config.name,
            "actuators",
            f"{command} takes one actuator (physics.actuator); a catalogue is designed by `stewart-opt run`",
        )
    return config


def load_config(path: str | Path) -> RunConfig:
    """Read and validate a YAML config file; ConfigError (one line: file, key, expectation)."""
    path = Path(path)
    return parse_config(read_yaml(path), str(path), default_name=path.stem)
