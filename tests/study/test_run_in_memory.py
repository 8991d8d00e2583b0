"""`stewart_opt.run(config)` without a folder: the outcome in memory, no file written, the same
records as a run into a folder; `RunOutcome` says what it holds in one short line."""

import pytest

import stewart_opt as so
from stewart_opt.study.execution.multistart import RunOutcome

CONFIG = {"name": "memory", "costs": ["condition_number", "determinant"], "random_starts": {"count": 2, "seed": 7}}


def _without_times(records):
    return sorted(({k: v for k, v in r.items() if k != "wall_time_s"} for r in records), key=lambda r: r["start"])


def test_a_run_without_a_folder_writes_nothing_and_returns_the_records(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    config = so.parse_config(CONFIG)
    outcome = so.run(config, None, progress=False)
    assert list(tmp_path.iterdir()) == []  # no results/ folder, no file anywhere here
    assert outcome.out_dir is None and not outcome.interrupted and outcome.skipped == 0
    assert len(outcome.records) == 4 and all(r["success"] for r in outcome.records)
    written = so.run(config, tmp_path / "out", progress=False)
    assert _without_times(outcome.records) == _without_times(written.records)
    assert _without_times(so.run(config, progress=False).records) == _without_times(written.records)


def test_resume_needs_a_folder():
    with pytest.raises(ValueError, match="out_dir"):
        so.run(so.parse_config(CONFIG), None, resume=True, progress=False)


def test_the_outcome_is_one_short_line():
    outcome = so.run(so.parse_config(CONFIG), None, progress=False)
    text = repr(outcome)
    assert text == "RunOutcome(4 solves, 4 succeeded, 0 resumed, 0 refuted, 0 lines skipped, in memory)"
    assert "records" in RunOutcome.__doc__ and "design units" in RunOutcome.__doc__
