"""A run's results read back: results.json and runs.jsonl records, each checked once where it is
read, the best record of a cost, and optional dependencies named by their extra.
"""

from __future__ import annotations

import importlib
import json
import sys
from pathlib import Path

from ...model.design import MAX_LENGTH
from ..errors import ConfigError
from .run_records import RESULTS_FILE, RUNS_FILE, finite_number, read_runs, valid_record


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
    return value is None or finite_number(value)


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
    if not (record.get("failure") is None or isinstance(record["failure"], str)):
        return False
    if "certified" in record and not _readable_certified(record):
        return False
    workspace = record.get("workspace")
    if workspace is None:
        return True
    if not isinstance(workspace, dict):
        return False
    if not all(_optional_number(workspace.get(key)) for key in WORKSPACE_NUMBERS):
        return False
    leg_range = workspace.get("leg_range")
    return leg_range is None or (
        isinstance(leg_range, list)
        and len(leg_range) == 6
        and all(isinstance(row, list) and len(row) == 2 and all(map(_optional_number, row)) for row in leg_range)
    )


#: The numbers of a record's workspace summary that tables print.
WORKSPACE_NUMBERS = ("worst_cond_M", "worst_cond_J", "min_clearance")


def _readable_certified(record: dict) -> bool:
    """Whether a record's `certified` block is as `certification.certify_record` writes it, in
    what tables print of it: one cond_M or cond_J bound {upper: number or null}, a whole number
    of boxes, a printable status (and `covers`, where it says), and certified_feasible true,
    false or null."""
    certified = record["certified"]
    if not isinstance(certified, dict) or record.get("certified_feasible") not in (True, False, None):
        return False
    conds = [certified[key] for key in ("cond_M", "cond_J") if key in certified]
    if len(conds) != 1 or not isinstance(conds[0], dict) or not _optional_number(conds[0].get("upper")):
        return False
    boxes, texts = certified.get("boxes"), (certified.get("status"), certified.get("covers", ""))
    if not isinstance(boxes, int) or isinstance(boxes, bool):
        return False
    return all(isinstance(text, str) and text.isprintable() for text in texts)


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


def _known_costs() -> set[str]:
    from ...nlp.costs import COSTS, WORKSPACE_COSTS

    return {*COSTS, *WORKSPACE_COSTS}


def _minimises(cost: str) -> bool:
    from ...nlp.costs import COSTS, WORKSPACE_COSTS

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
