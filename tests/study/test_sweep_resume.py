"""`sweep --resume` trusts nothing in solves.jsonl: every line carries the sweep's fingerprint,
lines that are not records of this sweep are skipped and counted, and a success whose value the
SVD does not give again is solved again before it enters a table. Through the CLI, in
subprocesses, on a sweep of 8 solves."""

import json
import shutil
import subprocess
import sys

import numpy as np
import pandas as pd
import pytest
import reference

from stewart_opt.study.config.sweep_file import load_sweep
from stewart_opt.study.execution.sweep import run_sweep

#: end-to-end multistarts, processes, signals or clusters: left out of the quick loop
pytestmark = pytest.mark.slow

BASE = "costs: [determinant, condition_number]\nrandom_starts: {count: 2, seed: 3}\n"
SWEEP = "name: resumed\nbase: base.yaml\ngrid: {variables.zp.upper: [1.0, 3.0]}\n"
DESIGN = ("a1", "a2", "b1", "b2", "zp")


def _sweep(folder, out, *extra):
    command = [sys.executable, "-m", "stewart_opt.cli", "sweep", str(folder / "sweep.yaml"), "--out", str(out)]
    done = subprocess.run([*command, "--quiet", *extra], capture_output=True, text=True, timeout=300)
    assert "Traceback" not in done.stderr, done.stderr
    return done.returncode, done.stderr


def _log(out):
    return [json.loads(line) for line in (out / "solves.jsonl").read_text().splitlines()]


@pytest.fixture(scope="module")
def finished(tmp_path_factory):
    """A folder with the sweep file and its finished output in out/."""
    folder = tmp_path_factory.mktemp("sweep")
    (folder / "base.yaml").write_text(BASE)
    (folder / "sweep.yaml").write_text(SWEEP)
    code, err = _sweep(folder, folder / "out")
    assert code in (0, 1), err
    return folder


@pytest.fixture
def copy(finished, tmp_path):
    shutil.copytree(finished, tmp_path / "copy")
    return tmp_path / "copy"


def test_every_line_carries_the_fingerprint_of_its_sweep(finished):
    fingerprint = json.loads((finished / "out" / "sweep.json").read_text())["fingerprint"]
    records = _log(finished / "out")
    assert len(records) == 8 and {r["fingerprint"] for r in records} == {fingerprint}


def test_without_sweep_json_another_sweeps_records_are_refused(copy):
    (copy / "out" / "sweep.json").unlink()
    (copy / "base.yaml").write_text(BASE.replace("seed: 3", "seed: 4"))  # other starts: another sweep
    code, err = _sweep(copy, copy / "out", "--resume")
    assert code == 2 and "different sweep" in err and len(err.strip().splitlines()) == 1
    assert len(_log(copy / "out")) == 8  # nothing written


def _table(out):
    solves = pd.read_parquet(out / "solves.parquet")
    return solves.drop(columns=[c for c in solves if c.endswith("time_s")])


def test_foreign_lines_in_the_log_are_skipped_and_counted(finished, copy, tmp_path):
    # another sweep (other starts, the same task names), finished in its own folder
    other = tmp_path / "other"
    shutil.copytree(copy, other)
    (other / "base.yaml").write_text(BASE.replace("seed: 3", "seed: 4"))
    shutil.rmtree(other / "out")
    run_sweep(load_sweep(other / "sweep.yaml"), other / "out", progress=False)
    mine = (copy / "out" / "solves.jsonl").read_text().splitlines()
    foreign = (other / "out" / "solves.jsonl").read_text().splitlines()
    # this sweep's log: half its own solves, then all eight of the other sweep
    (copy / "out" / "solves.jsonl").write_text("\n".join(mine[:4] + foreign) + "\n")
    code, err = _sweep(copy, copy / "out", "--resume")
    assert code in (0, 1) and "skipped 8 invalid or foreign records" in err
    # the tables are this sweep's own, as if never mixed (the missing half solved again)
    pd.testing.assert_frame_equal(_table(copy / "out"), _table(finished / "out"))
    assert not _table(copy / "out").equals(_table(other / "out"))


def test_an_edited_objective_is_refuted_by_the_svd_and_solved_again(copy):
    log = copy / "out" / "solves.jsonl"
    records = _log(copy / "out")
    edited = next(i for i, r in enumerate(records) if r["cost"] == "determinant" and r["success"])
    records[edited]["objective"] = 1e6
    log.write_text("".join(json.dumps(r) + "\n" for r in records))
    code, err = _sweep(copy, copy / "out", "--resume")
    assert code in (0, 1) and "1 successes the SVD does not confirm (solved again)" in err
    points = pd.read_parquet(copy / "out" / "points.parquet")
    for _, row in points[points["cost"] == "determinant"].iterrows():
        # |det M| of the best design by the independent numpy model: the table's value, not 1e6
        assert row["best"] == pytest.approx(np.prod(reference.singular_values([row[n] for n in DESIGN])), rel=1e-9)
        assert row["best"] < 1e3
    solves = pd.read_parquet(copy / "out" / "solves.parquet")
    assert len(solves) == 8 and solves["objective"].max() < 1e3


DAMAGE = {
    "point is text": lambda r: r | {"point": "x"},
    "a list": lambda r: [1],
    "no grid": lambda r: {k: v for k, v in r.items() if k != "grid"},
    "a point outside the grid": lambda r: r | {"point": 99},
    "the grid of another point": lambda r: r | {"grid": {"variables.zp.upper": 2.0}},
    "a design outside the bounds": lambda r: r | {"design": r["design"] | {"zp": r["grid"]["variables.zp.upper"] + 1}},
    "no fingerprint": lambda r: {k: v for k, v in r.items() if k != "fingerprint"},
}


def test_malformed_lines_are_skipped_and_counted_not_fatal(copy):
    log = copy / "out" / "solves.jsonl"
    lines = log.read_text().splitlines()
    damaged = [json.dumps(damage(json.loads(line))) for damage, line in zip(DAMAGE.values(), lines)]
    # every damaged line a task of its own (7 of the 8), and a line that is not JSON at all
    log.write_text("\n".join([*damaged, "not json {", *lines[len(damaged) :]]) + "\n")
    code, err = _sweep(copy, copy / "out", "--resume")
    assert code in (0, 1), err  # was 70 on every resume
    assert f"skipped {len(DAMAGE) + 1} invalid or foreign records, 0 successes" in err
    solves = pd.read_parquet(copy / "out" / "solves.parquet")
    assert len(solves) == 8  # the damaged lines' solves were solved again
    assert (solves["zp"] <= solves["variables.zp.upper"]).all()


WORKSPACE_SWEEP = """
base:
  costs: [worst_condition_number, conditioning_index]
  variables: {a2: {lower: 0.2}, b2: {lower: 0.2}}
  workspace: {translation: {z: [-0.1, 0.1]}, rotation_deg: {yaw: [-5, 5]}, verify: {grid: 3}}
  constraints: {stroke_ratio: 2.0}
  initial_guesses: [{name: tall, a1: 2.5, a2: 0.4, b1: 1.6, b2: 0.3, zp: 1.5}]
grid: {workspace.scale: [1.0]}
"""


def test_a_workspace_success_is_confirmed_over_its_verify_grid_and_constraints(tmp_path):
    import yaml

    from stewart_opt.study.config.sweep_file import parse_sweep
    from stewart_opt.study.records.sweep_log import confirmed

    sweep = parse_sweep(yaml.safe_load(WORKSPACE_SWEEP), "workspace sweep")
    outcome = run_sweep(sweep, tmp_path / "out", progress=False)
    config = sweep.points[0].config
    assert all(r["success"] for r in outcome.records) and len(outcome.records) == 2
    for record in outcome.records:
        assert confirmed(record, config)
        # the verified value 1% better than the SVD gives: refuted
        better = 0.99 if record["cost"] == "worst_condition_number" else 1.01
        assert not confirmed(record | {"verified_objective": record["verified_objective"] * better}, config)
        # another design with the record's values: refuted
        moved = record["design"] | {"zp": record["design"]["zp"] * 1.05}
        assert not confirmed(record | {"design": moved}, config)
    # a design that breaks the stroke limit (the legs' range over the workspace) with its own true values
    tight = parse_sweep(yaml.safe_load(WORKSPACE_SWEEP.replace("stroke_ratio: 2.0", "stroke_ratio: 1.01")), "tight")
    assert not any(confirmed(record, tight.points[0].config) for record in outcome.records)
