"""A sweep file: a grid of dotted keys into a base run config, validated into one run config per grid point.

Sweep file (YAML), unknown keys are errors:
  name    sweep name [the file's stem]
  base    a run config: a path relative to the sweep file, or the config itself (a mapping)
  grid    {dotted.key: [value, ...]}: keys into the base config (e.g. variables.a2.lower,
          three_points.joints, random_starts.count); the cartesian product is swept, in the
          order the keys are given, the last key fastest
  front   {x: COLUMN, y: COLUMN, x_sense: min|max [min], y_sense: min|max [min]}: two
          columns of points.parquet whose non-dominated points the front figure shows
          (the column `best` stands for the cost's best verified value, in the cost's sense)

Running it: study/execution/sweep.py.
"""

from __future__ import annotations

import copy
import difflib
import functools
import hashlib
import itertools
import json
import math
from dataclasses import dataclass
from pathlib import Path

from ...model.design import DESIGN_NAMES
from ...model.indices import SCALAR_INDEX_NAMES
from ..errors import ConfigError
from .run_config import RunConfig, Start, parse_config
from .yaml_file import read_yaml

SWEEP_KEYS = ("name", "base", "grid", "front")
#: Most grid points a sweep may have (a typo such as a 10^6-long list is an input error, not a run).
MAX_POINTS = 100_000
SENSES = ("min", "max")
_CANONICAL = {"sort_keys": True, "separators": (",", ":"), "default": str}


@dataclass(frozen=True)
class GridPoint:
    """One point of the grid: its values {dotted key: value} and the run config they give."""

    index: int
    values: dict
    config: RunConfig


@dataclass(frozen=True)
class Front:
    """Two columns of points.parquet and the sense of each (min or max)."""

    x: str
    y: str
    x_sense: str = "min"
    y_sense: str = "min"


@dataclass(frozen=True)
class Sweep:
    """A validated sweep: the grid and one RunConfig per grid point."""

    name: str
    source: str
    grid: dict[str, list]
    points: tuple[GridPoint, ...]
    front: Front | None = None

    @property
    def keys(self) -> list[str]:
        return list(self.grid)

    def tasks(self) -> list[tuple[int, str, Start]]:
        """(grid point, cost, start) for every task, point-major, then cost, then start."""
        return [(p.index, cost, start) for p in self.points for cost in p.config.costs for start in p.config.starts]

    def to_dict(self) -> dict:
        """The sweep as kept in DIR/sweep.json: name, grid, front, the number of grid points and
        the first point's values and resolved config (each point is the base config with its grid
        values set; the fingerprint covers every point's resolved config). Its size grows with the
        grid's lists, not with their product (every point's config was 132 MB at 100,000 points)."""
        first = self.points[0]
        return {
            "name": self.name,
            "grid": self.grid,
            "front": None if self.front is None else vars(self.front),
            "points": len(self.points),
            "first_point": {"values": first.values, "config": first.config.to_dict()},
        }

    def fingerprint(self) -> str:
        """sha256 of the resolved grid points: equal exactly when every task is the same."""
        return self._fingerprint

    @functools.cached_property
    def _fingerprint(self) -> str:
        # the JSON text of the list of points, hashed point by point (a large grid is never one string)
        digest = hashlib.sha256(b"[")
        for position, p in enumerate(self.points):
            point = {"values": p.values, "config": p.config.to_dict()}
            digest.update((b"," if position else b"") + json.dumps(point, **_CANONICAL).encode())
        digest.update(b"]")
        return digest.hexdigest()


def _point_document(base: dict, values: dict, source: str) -> dict:
    """The base document with the grid values set; the parts no key touches are the base's own
    (not copied: parse_config reads and never writes them), those on a key's path are copies."""
    root = dict(base)
    copied = {id(root)}  # nodes of this point's document, written freely
    for key, value in values.items():
        node = root
        parts = key.split(".")
        for depth, part in enumerate(parts[:-1]):
            child = node.get(part)
            if child is None:
                child = {}
            elif not isinstance(child, dict):
                where = ".".join(parts[: depth + 1])
                raise ConfigError(source, f"grid.{key}", f"{where} is not a mapping in the base config")
            elif id(child) not in copied:
                child = dict(child)
            copied.add(id(child))
            node[part] = child
            node = child
        node[parts[-1]] = copy.deepcopy(value)
    return root


def _label(values: dict) -> str:
    return ", ".join(f"{k}={json.dumps(v)}" for k, v in values.items())


#: Numeric scalars of a solve record that points.parquet carries for the best solve: those of
#: every record, then those of a workspace cost's record and its indices (workspace.*).
RECORD_COLUMNS = (
    "objective",
    "iterations",
    "wall_time_s",
    *SCALAR_INDEX_NAMES,
    "nlp_objective",
    "objective_mismatch",
    "attempts",
    "warm_start",
)
WORKSPACE_RECORD_COLUMNS = ("exchange_rounds", "constraint_violation", "verify_time_s") + tuple(
    f"workspace.{key}"
    for key in (
        "poses",
        "worst_cond_M",
        "mean_cond_M",
        "conditioning_index",
        "worst_min_sigma_M",
        "worst_cond_J",
        "mean_cond_J",
        "length",
        "max_stroke_ratio",
        "max_base_angle_deg",
        "max_platform_angle_deg",
        "min_clearance",
        "base_radius",
    )
)


def front_columns(keys: list[str], costs) -> tuple[str, ...]:
    """The numeric columns of points.parquet a front may name, known before any solve."""
    from ...nlp.costs import WORKSPACE_COSTS

    columns = ("best", "point", "solves", "succeeded", *keys, *DESIGN_NAMES, *RECORD_COLUMNS)
    if any(cost in WORKSPACE_COSTS for cost in costs):
        columns += WORKSPACE_RECORD_COLUMNS
    return tuple(dict.fromkeys(columns))


def _front(raw, source: str, keys: list[str], costs=()) -> Front | None:
    if raw is None:
        return None
    allowed = ("x", "y", "x_sense", "y_sense")
    if not isinstance(raw, dict) or any(k not in allowed for k in raw) or not {"x", "y"} <= set(raw):
        raise ConfigError(source, "front", "expected a mapping with x and y (columns), optional x_sense, y_sense")
    for axis in ("x", "y"):
        if not isinstance(raw[axis], str) or not raw[axis]:
            raise ConfigError(source, f"front.{axis}", f"expected a column name, got {raw[axis]!r:.200}")
        columns = front_columns(keys, costs)
        if raw[axis] not in columns:
            # refused here, not after every solve when the figure is drawn
            hint = difflib.get_close_matches(raw[axis], columns, n=1)
            suggestion = f" (did you mean {hint[0]!r}?)" if hint else ""
            raise ConfigError(
                source,
                f"front.{axis}",
                f"no column {raw[axis]!r:.100} in points.parquet{suggestion}; expected one of {', '.join(columns)}",
            )
        sense = raw.get(f"{axis}_sense", "min")
        if sense not in SENSES:
            raise ConfigError(source, f"front.{axis}_sense", f"expected min or max, got {sense!r:.200}")
    return Front(raw["x"], raw["y"], raw.get("x_sense", "min"), raw.get("y_sense", "min"))


def parse_sweep(raw, source: str = "<sweep>", base_dir: Path | None = None, default_name: str = "sweep") -> Sweep:
    """Validate a sweep document (already parsed) into a Sweep; ConfigError on any problem.

    base_dir: where a `base` path is looked up [the current directory].
    """
    if not isinstance(raw, dict):
        raise ConfigError(source, "top level", f"expected a mapping with keys from {', '.join(SWEEP_KEYS)}")
    unknown = [k for k in raw if k not in SWEEP_KEYS]
    if unknown:
        raise ConfigError(source, str(unknown[0])[:200], f"unknown key; expected one of {', '.join(SWEEP_KEYS)}")
    name = raw.get("name", default_name)
    if not isinstance(name, str) or not name.strip() or any(c in name for c in "/\\\0") or len(name) > 255:
        raise ConfigError(source, "name", f"expected a plain name usable as a folder, got {name!r:.200}")
    if "base" not in raw:
        raise ConfigError(source, "base", "missing; expected a run config file (relative to this file) or a mapping")
    base = raw["base"]
    if isinstance(base, str):
        path = (base_dir or Path(".")) / base
        base_source = str(path)
        base_raw = read_yaml(path, base_source)
        default_base_name = path.stem
    elif isinstance(base, dict):
        base_raw, base_source, default_base_name = base, f"{source} (base)", name
    else:
        raise ConfigError(source, "base", f"expected a file name or a mapping, got {base!r:.200}")
    if not isinstance(base_raw, dict):
        raise ConfigError(base_source, "top level", "expected a run config (a mapping)")
    grid = raw.get("grid")
    if not isinstance(grid, dict) or not grid:
        raise ConfigError(source, "grid", "expected a mapping {dotted.key: [values]} with at least one key")
    for key, values in grid.items():
        if not isinstance(key, str) or not all(key.split(".")):
            raise ConfigError(source, f"grid.{key!s:.200}", "expected a dotted key into the base config")
        if not isinstance(values, list) or not values:
            raise ConfigError(source, f"grid.{key}", f"expected a non-empty list of values, got {values!r:.200}")
    size = math.prod(len(v) for v in grid.values())
    if size > MAX_POINTS:
        raise ConfigError(source, "grid", f"expected at most {MAX_POINTS} grid points, got {size}")
    keys = list(grid)
    points = []
    memo: dict = {}  # the parts of the points' documents that repeat are checked once (parse_config)
    # each value with its `key=value` text, made once per value rather than once per point
    labelled = [[(value, _label({key: value})) for value in values] for key, values in grid.items()]
    for index, combination in enumerate(itertools.product(*labelled)):
        values = dict(zip(keys, (value for value, _ in combination)))
        point_raw = _point_document(base_raw, values, source)
        where = f"{base_source} at grid point {index} ({', '.join(text for _, text in combination)})"
        config = parse_config(point_raw, where, default_base_name, memo)
        if config.catalogue:  # a point is one run: its catalogue's runs would be left out
            raise ConfigError(where, "actuators", "a sweep's point is one run: give physics.actuator, not a catalogue")
        points.append(GridPoint(index, values, config))
    return Sweep(
        name.strip(),
        source,
        {k: list(v) for k, v in grid.items()},
        tuple(points),
        _front(raw.get("front"), source, keys, {cost for p in points for cost in p.config.costs}),
    )


def load_sweep(path: str | Path) -> Sweep:
    """Read and validate a sweep file; ConfigError (one line: file, key, expectation)."""
    path = Path(path)
    return parse_sweep(read_yaml(path), str(path), path.parent, path.stem)
