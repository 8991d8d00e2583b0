"""Results as tables: one pandas DataFrame row per solve, flat columns.

pandas is an optional dependency (the `tables` extra); it is imported only when a table is
asked for, so the core run does not need it.
"""

from __future__ import annotations

import importlib
import json
import math
import sys
from pathlib import Path

from ..model.design import DESIGN_NAMES, MAX_LENGTH
from .errors import ConfigError
from .records import RESULTS_FILE, RUNS_FILE, read_runs, valid_record

#: A sweep's table of solves (already flat), read as it is.
SWEEP_SOLVES_FILE = "solves.parquet"

#: The leading columns, in this order; every other scalar of a record follows.
LEADING_COLUMNS = (
    "cost",
    "start",
    "status",
    "success",
    "objective",
    "verified_objective",
    *DESIGN_NAMES,
    "cond_M",
    "cond_J",
    "det_M",
    "mean_sigma_M",
    "min_sigma_M",
    "singular",
    "iterations",
    "wall_time_s",
)


class MissingExtra(ModuleNotFoundError):
    """An optional dependency is missing; str() is the one line saying which extra to install."""


def optional_module(name: str, extra: str):
    """Import `name`, or raise MissingExtra naming the package extra that provides it."""
    try:
        return importlib.import_module(name)
    except ModuleNotFoundError:
        package = name.split(".")[0]
        message = f'{package} is not installed; install it with: pip install -e ".[{extra}]"'
        raise MissingExtra(message, name=package) from None


def _optional_number(value) -> bool:
    return value is None or (isinstance(value, (int, float)) and not isinstance(value, bool) and math.isfinite(value))


def readable_record(record) -> bool:
    """Whether a results.json record is one this toolbox wrote (`records.valid_record`): of a
    known cost, a design within MAX_LENGTH, printable start and status (no control codes), a finite
    verified_objective or none, and a workspace summary (if any) whose leg_range is six
    [min, max] rows of numbers or nulls."""
    if not valid_record(record) or record["cost"] not in _known_costs():
        return False
    if max(record["design"].values()) > MAX_LENGTH:  # as a config's bounds: beyond, lengths overflow
        return False
    if not (record["start"].isprintable() and record["status"].isprintable()):  # printed by view and export
        return False
    if not _optional_number(record.get("verified_objective")):
        return False
    workspace = record.get("workspace")
    if workspace is None:
        return True
    if not isinstance(workspace, dict):
        return False
    leg_range = workspace.get("leg_range")
    return leg_range is None or (
        isinstance(leg_range, list)
        and len(leg_range) == 6
        and all(isinstance(row, list) and len(row) == 2 and all(map(_optional_number, row)) for row in leg_range)
    )


def _checked_config(config, source: str) -> dict:
    if config is None:
        return {}
    if not isinstance(config, dict):
        raise ConfigError(source, "config", f"expected the run's config as a mapping, got {type(config).__name__}")
    costs = config.get("costs")
    if costs is not None and not (isinstance(costs, list) and all(isinstance(c, str) for c in costs)):
        raise ConfigError(source, "config.costs", f"expected a list of cost names, got {str(costs)[:80]}")
    unknown = [cost for cost in costs or [] if cost not in _known_costs()]
    if unknown:
        raise ConfigError(
            source, "config.costs", f"unknown cost {unknown[0][:60]!r}; expected this toolbox's cost names"
        )
    return config


def read_records(directory: str | Path) -> tuple[dict, list[dict]]:
    """(resolved config, records) of a results directory (or of its results.json).

    results.json when it exists, else the solves finished so far in runs.jsonl (config {}).
    Checked once, here, for every reader: records that are not `readable_record` are skipped
    (and counted on stderr); a config that is not a mapping, or costs that are not a list of
    names, is a ConfigError, as is a directory with neither file.
    """
    path = Path(directory)
    results = path if path.is_file() else path / RESULTS_FILE
    if results.is_file():
        source = str(results)
        try:
            payload = json.loads(results.read_text())
        except json.JSONDecodeError as error:
            raise ConfigError(source, "", f"not valid JSON ({error.msg} at line {error.lineno})") from None
        except RecursionError:
            raise ConfigError(source, "", "not a results file (nested too deeply)") from None
        if not isinstance(payload, dict) or not isinstance(payload.get("runs"), list):
            raise ConfigError(source, "runs", "expected a results.json with a list of runs")
        config = _checked_config(payload.get("config"), source)
        records = [record for record in payload["runs"] if readable_record(record)]
        if len(records) < len(payload["runs"]):
            print(f"{source}: skipped {len(payload['runs']) - len(records)} invalid records", file=sys.stderr)
        return config, records
    if (path / RUNS_FILE).is_file():
        return {}, [record for record in read_runs(path) if readable_record(record)]
    raise ConfigError(str(path), "", f"expected a results directory holding {RESULTS_FILE} or {RUNS_FILE}")


def records_frame(records: list[dict]):
    """DataFrame (one row per record) of results.json records; see `load_results` for the columns."""
    pd = optional_module("pandas", "tables")
    rows = []
    for record in records:
        row = {key: value for key, value in record.items() if key not in ("design", "sigma_M", "workspace")}
        row.update(record.get("design") or {})
        # A neutral-pose record is verified by SVD at its one pose: its verified value is its objective.
        row.setdefault("verified_objective", record.get("objective"))
        for index, sigma in enumerate(record.get("sigma_M") or [], 1):
            row[f"sigma_M_{index}"] = sigma
        workspace = record.get("workspace")
        if isinstance(workspace, dict):
            row.update({f"workspace.{key}": value for key, value in workspace.items()})
        rows.append(row)
    frame = pd.json_normalize(rows, sep=".") if rows else pd.DataFrame(columns=list(LEADING_COLUMNS))
    # Flat means scalars only: per-pose arrays stay in results.json.
    listed = [c for c in frame.columns if frame[c].map(lambda v: isinstance(v, list | tuple)).any()]
    frame = frame.drop(columns=listed)
    leading = [c for c in LEADING_COLUMNS if c in frame.columns]
    return frame[leading + [c for c in frame.columns if c not in leading]]


def load_results(directory: str | Path):
    """pandas DataFrame of a results directory, one row per solve, flat columns.

    A run directory (results.json or runs.jsonl): columns cost, start, status, success,
    objective, verified_objective, a1, a2, b1, b2, zp (design, in its unit), cond_M, cond_J,
    det_M, mean_sigma_M, min_sigma_M, singular, iterations, wall_time_s, then every other
    scalar of the records (sigma_M_1..9, start_design.a1.., workspace.* indices, ...).
    A sweep directory (DIR/solves.parquet) is read as written, with the same column names.
    Needs pandas (`pip install -e ".[tables]"`).
    """
    pd = optional_module("pandas", "tables")
    path = Path(directory)
    if path.is_dir() and (path / SWEEP_SOLVES_FILE).is_file():
        return pd.read_parquet(path / SWEEP_SOLVES_FILE)
    _, records = read_records(path)
    return records_frame(records)


def _known_costs() -> set[str]:
    from ..nlp.costs import COSTS
    from ..nlp.workspace_costs import WORKSPACE_COSTS

    return {*COSTS, *WORKSPACE_COSTS}


def _minimises(cost: str) -> bool:
    from ..nlp.costs import COSTS
    from ..nlp.workspace_costs import WORKSPACE_COSTS

    if cost in COSTS:
        return COSTS[cost].sense == "minimise"
    if cost in WORKSPACE_COSTS:
        return WORKSPACE_COSTS[cost] == "min"
    raise ValueError(f"unknown cost {cost!r}; expected one of {', '.join([*COSTS, *WORKSPACE_COSTS])}")


def best_record(records: list[dict], cost: str) -> dict | None:
    """The verified best successful record of `cost` (by verified_objective, else objective), or None."""
    minimise = _minimises(cost)

    def value(record):
        verified = record.get("verified_objective")
        return record.get("objective") if verified is None else verified

    candidates = [r for r in records if r.get("cost") == cost and r.get("success") and value(r) is not None]
    if not candidates:
        return None
    return (min if minimise else max)(candidates, key=value)
