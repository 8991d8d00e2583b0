"""Results as DataFrames: one row per solve, flat columns, the same from results.json, runs.jsonl
and a sweep's solves.parquet."""

import json
import sys

import numpy as np
import pytest

from stewart_opt.interop.tables import load_results
from stewart_opt.study.config.run_config import parse_config
from stewart_opt.study.errors import ConfigError
from stewart_opt.study.execution.multistart import run
from stewart_opt.study.records.results_file import MissingExtra, best_record, optional_module

pd = pytest.importorskip("pandas", reason="pandas is not installed (pip install -e '.[tables]')")

DESIGN = ("a1", "a2", "b1", "b2", "zp")
LEADING = ("cost", "start", "status", "success", "objective", "verified_objective", *DESIGN)


@pytest.fixture(scope="module")
def run_dir(tmp_path_factory):
    config = parse_config(
        {
            "name": "tables",
            "costs": ["condition_number", "determinant"],
            "initial_guesses": [
                {"name": "fig4a", "a1": 3.464, "a2": 0.0, "b1": 1.732, "b2": 0.0, "zp": 1.732},
                {"name": "other", "a1": 1.3, "a2": 0.4, "b1": 0.7, "b2": 0.9, "zp": 1.1},
            ],
        }
    )
    directory = tmp_path_factory.mktemp("run")
    run(config, directory, progress=False)
    return directory


def _runs(directory):
    return json.loads((directory / "results.json").read_text())["runs"]


def test_one_row_per_solve_with_flat_columns(run_dir):
    frame = load_results(run_dir)
    records = _runs(run_dir)
    assert len(frame) == len(records) == 4
    assert tuple(frame.columns[: len(LEADING)]) == LEADING
    for column in ("cond_M", "cond_J", "det_M", "min_sigma_M", "iterations", "wall_time_s", "sigma_M_9"):
        assert column in frame.columns
    for column in frame.columns:
        assert not frame[column].map(lambda v: isinstance(v, list | dict | tuple)).any(), column
    for (_, row), record in zip(frame.iterrows(), records):
        assert (row["cost"], row["start"], row["status"]) == (record["cost"], record["start"], record["status"])
        assert row["success"] == record["success"]
        assert [row[n] for n in DESIGN] == [record["design"][n] for n in DESIGN]
        assert row["objective"] == record["objective"]
        # neutral-pose costs are verified by SVD at their one pose: the verified value is the objective
        assert row["verified_objective"] == record["objective"]
        assert row["sigma_M_1"] == record["sigma_M"][0] and row["wall_time_s"] == record["wall_time_s"]
    assert frame["success"].dtype == bool and frame["objective"].dtype == float


def test_runs_jsonl_alone_reads_the_same(run_dir, tmp_path):
    (tmp_path / "runs.jsonl").write_text((run_dir / "runs.jsonl").read_text())
    partial = load_results(tmp_path).sort_values(["cost", "start"]).reset_index(drop=True)
    whole = load_results(run_dir).sort_values(["cost", "start"]).reset_index(drop=True)
    pd.testing.assert_frame_equal(partial[list(LEADING)], whole[list(LEADING)])


def test_workspace_records_keep_their_verified_value_and_indices(tmp_path):
    record = {
        "cost": "worst_condition_number",
        "start": "s",
        "status": "Solve_Succeeded",
        "success": True,
        "objective": 3.0,
        "verified_objective": 3.2,
        "design": dict(zip(DESIGN, [3.4, 0.1, 1.7, 0.1, 1.6])),
        "worst_pose": {"x": 0.1, "y": 0.0, "z": -0.1, "roll": 5.0, "pitch": 0.0, "yaw": 0.0},
        "exchange_rounds": 2,
        "workspace": {"worst_cond_M": 3.2, "leg_range": [[1.0, 2.0]] * 6, "min_clearance": 0.05},
    }
    (tmp_path / "results.json").write_text(json.dumps({"config": {}, "runs": [record]}))
    row = load_results(tmp_path).iloc[0]
    assert row["verified_objective"] == 3.2 and row["objective"] == 3.0
    assert row["workspace.worst_cond_M"] == 3.2 and row["workspace.min_clearance"] == 0.05
    assert row["worst_pose.roll"] == 5.0 and row["exchange_rounds"] == 2
    assert "workspace.leg_range" not in row.index  # per-leg arrays stay in results.json


def test_a_sweep_directory_reads_its_solves_table(tmp_path):
    solves = pd.DataFrame(
        {
            "workspace.scale": [0.5, 1.0],
            "cost": ["worst_condition_number"] * 2,
            "start": ["a", "a"],
            "success": [True, False],
            "objective": [2.5, np.nan],
            "a1": [3.0, 3.1],
        }
    )
    solves.to_parquet(tmp_path / "solves.parquet")
    pd.testing.assert_frame_equal(load_results(tmp_path), solves)


def test_best_record_is_the_verified_best_successful_one():
    records = [
        {"cost": "determinant", "success": True, "objective": 1.0},
        {"cost": "determinant", "success": False, "objective": 9.0},
        {"cost": "determinant", "success": True, "objective": 1.2},
        {"cost": "condition_number", "success": True, "objective": 0.5},
        {"cost": "worst_condition_number", "success": True, "objective": 2.0, "verified_objective": 2.6},
        {"cost": "worst_condition_number", "success": True, "objective": 2.2, "verified_objective": 2.4},
    ]
    assert best_record(records, "determinant")["objective"] == 1.2  # maximised
    assert best_record(records, "worst_condition_number")["verified_objective"] == 2.4  # minimised, verified
    assert best_record(records, "min_singular_value") is None
    with pytest.raises(ValueError, match="unknown cost"):
        best_record(records, "nonsense")


def test_bad_directory_is_a_one_line_config_error(tmp_path):
    with pytest.raises(ConfigError, match="results.json") as error:
        load_results(tmp_path / "nothing")
    assert "\n" not in str(error.value)
    (tmp_path / "results.json").write_text("{not json")
    with pytest.raises(ConfigError, match="not valid JSON"):
        load_results(tmp_path)


def test_missing_pandas_names_the_extra_in_one_line(monkeypatch):
    monkeypatch.setitem(sys.modules, "pandas", None)  # what an environment without pandas gives
    with pytest.raises(MissingExtra) as error:
        optional_module("pandas", "tables")
    assert str(error.value) == 'pandas is not installed; install it with: pip install -e ".[tables]"'


def test_a_real_sweep_reads_with_the_run_columns(tmp_path):
    from stewart_opt.cli.main import main

    sweep = tmp_path / "sweep.yaml"
    sweep.write_text(
        "base:\n  costs: [determinant]\n"
        "  initial_guesses: [{name: fig4a, a1: 3.464, a2: 0.0, b1: 1.732, b2: 0.0, zp: 1.732}]\n"
        "grid:\n  variables.zp.upper: [2.0, 3.0]\n"
    )
    assert main(["sweep", str(sweep), "--out", str(tmp_path / "out"), "--quiet"]) == 0
    frame = load_results(tmp_path / "out")
    assert len(frame) == 2 and set(LEADING) <= set(frame.columns)
    assert list(frame["variables.zp.upper"]) == [2.0, 3.0]
    assert frame["success"].all() and np.all(frame["zp"] <= frame["variables.zp.upper"] + 1e-9)
