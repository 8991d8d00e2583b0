"""What `run --resume` keeps of DIR/runs.jsonl: every line checked before it enters a table.

A line is kept only if it is a whole record this toolbox wrote for this config
(`results_file.readable_record`: types, a known cost, printable names, a parsing `certified`
block), of one of the config's costs and starts, with a design within the config's bounds.
Lines that fail are skipped and counted. A success is then checked as a sweep checks its own
(`sweep_log.confirmed`): the SVD at its design must give its objective again (for a workspace
cost also its verified value and its constraints); one it does not confirm is refuted and solved
again. A success of a config with `certify` is certified again at its design; a `certified`
block that differs from the new one is refuted too, and the new one replaces it.
"""

from __future__ import annotations

from dataclasses import dataclass

from ...model.json_numbers import NON_FINITE
from ..config.run_config import RunConfig
from .results_file import readable_record
from .run_records import valid_record
from .sweep_log import confirmed, within_bounds

#: Keys of a `certified` block that say how long the certification took, not what it proved.
_TIMING_KEYS = ("seconds",)


@dataclass(frozen=True)
class Resumed:
    """What a resumed run keeps of DIR/runs.jsonl."""

    records: list[dict]  # checked records of this config, one per (cost, start)
    invalid: int  # lines skipped: not JSON, not a readable record, another config's, another task's
    refuted: int  # successes the SVD (or a new certification) does not confirm
    corrected: list[dict]  # kept records whose certified block was replaced (to log again)


def resumed_records(config: RunConfig, fingerprint: str, lines: list, broken: int) -> Resumed:
    """The records a resumed run keeps, one per (cost, start): the last good line of each.

    lines: the JSON values of runs.jsonl's lines; broken: how many lines were not JSON. A task
    whose last line is refuted is left out (so it is solved again) and counted once.
    """
    starts = {start.name for start in config.starts}
    kept: dict[tuple[str, str], dict] = {}
    refuted: set[tuple[str, str]] = set()
    invalid = broken
    for value in lines:
        if not (valid_record(value, fingerprint) and readable_record(value)):
            invalid += 1
            continue
        key = value["cost"], value["start"]
        if value["cost"] not in config.costs or value["start"] not in starts:
            invalid += 1
            continue
        if not within_bounds(value["design"], config):
            invalid += 1
            continue
        if value["success"] and not confirmed(value, config):
            refuted.add(key)
            kept.pop(key, None)
            continue
        refuted.discard(key)
        kept[key] = value
    records = list(kept.values())
    corrected = [record for record in records if config.certify is not None and _recertified(record, config)]
    return Resumed(records, invalid, len(refuted) + len(corrected), corrected)


def _without_timing(value):
    if isinstance(value, dict):
        return {k: _without_timing(v) for k, v in value.items() if k not in _TIMING_KEYS}
    if isinstance(value, list):
        return [_without_timing(v) for v in value]
    return value


def _recertified(record: dict, config: RunConfig) -> bool:
    """Certify a resumed success again (as the run did); True when its stored block differed."""
    from ...nlp.costs import WORKSPACE_COSTS
    from .certification import certify_record, merged, named_under

    if not record["success"] or record["cost"] not in WORKSPACE_COSTS:
        return False
    fresh = certify_record(config, record["design"])
    keys = [key for key in fresh if key != NON_FINITE]
    stored = {key: record.get(key) for key in keys}
    names = named_under(record, keys)
    replaced = merged(record, fresh)
    record.clear()
    record.update(replaced)  # in place: the kept list holds this record
    differs = _without_timing(stored) != _without_timing({key: fresh[key] for key in keys})
    # a block written before non-finite numbers were named holds their nulls alone: its values decide
    return differs or (bool(names) and names != fresh.get(NON_FINITE, {}))
