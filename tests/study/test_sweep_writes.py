"""A sweep's own failures are said in its own terms: a front naming a column points.parquet will
not have is refused before any solve, and a full disk (/dev/full takes no byte) names the file
that could not be written and where the finished solves are (solves.jsonl, not runs.jsonl)."""

import json
import subprocess
import sys

import pandas as pd
import pytest
import yaml

from stewart_opt.study.config.sweep_file import front_columns, load_sweep, parse_sweep
from stewart_opt.study.errors import ConfigError
from stewart_opt.study.execution.sweep import run_sweep

#: end-to-end multistarts, processes, signals or clusters: left out of the quick loop
pytestmark = pytest.mark.slow

BASE = "costs: [determinant]\nrandom_starts: {count: 2, seed: 3}\n"
SWEEP = "name: writes\nbase: base.yaml\ngrid: {variables.zp.upper: [1.0, 3.0]}\n"


def _sweep(folder, *extra):
    command = [sys.executable, "-m", "stewart_opt.cli", "sweep", str(folder / "sweep.yaml"), "--out"]
    done = subprocess.run(
        [*command, str(folder / "out"), "--quiet", *extra], capture_output=True, text=True, timeout=300
    )
    assert "Traceback" not in done.stderr and len(done.stderr.strip().splitlines()) <= 1, done.stderr
    return done.returncode, done.stderr


def test_a_bad_front_column_is_refused_before_any_solve(tmp_path):
    (tmp_path / "base.yaml").write_text(BASE)
    (tmp_path / "sweep.yaml").write_text(SWEEP + "front: {x: variables.zp.uper, y: best}\n")
    code, err = _sweep(tmp_path)
    assert code == 2 and "front.x" in err and "did you mean 'variables.zp.upper'" in err, err
    assert not (tmp_path / "out").exists()  # reported after every solve before
    # a workspace index is a column only where a workspace cost is swept
    document = yaml.safe_load(SWEEP.replace("base.yaml", "{}")) | {"base": yaml.safe_load(BASE)}
    with pytest.raises(ConfigError, match="front.y"):
        parse_sweep(document | {"front": {"x": "zp", "y": "workspace.max_stroke_ratio"}}, "neutral")
    parse_sweep(document | {"front": {"x": "zp", "y": "cond_M", "y_sense": "max"}}, "neutral")


WORKSPACE_BASE = {
    "costs": ["worst_condition_number", "determinant"],
    "variables": {"a2": {"lower": 0.2}, "b2": {"lower": 0.2}},
    "workspace": {"translation": {"z": [-0.1, 0.1]}, "verify": {"grid": 3}},
    "initial_guesses": [{"name": "tall", "a1": 2.5, "a2": 0.4, "b1": 1.6, "b2": 0.3, "zp": 1.5}],
}


def test_every_numeric_column_of_a_real_points_table_may_be_a_front_axis(tmp_path):
    document = {"base": WORKSPACE_BASE, "grid": {"workspace.scale": [1.0]}}
    sweep = parse_sweep(document | {"front": {"x": "workspace.max_stroke_ratio", "y": "best"}}, "workspace")
    outcome = run_sweep(sweep, tmp_path / "out", progress=False)
    points = pd.read_parquet(outcome.points_path)
    numeric = [c for c in points.columns if points[c].dtype.kind in "fiub"]
    allowed = front_columns(sweep.keys, WORKSPACE_BASE["costs"])
    assert numeric and set(numeric) <= set(allowed), set(numeric) - set(allowed)


def test_a_full_solves_log_is_named_with_what_is_kept(tmp_path):
    (tmp_path / "base.yaml").write_text(BASE)
    (tmp_path / "sweep.yaml").write_text(SWEEP)
    (tmp_path / "out").mkdir()
    (tmp_path / "out" / "solves.jsonl").symlink_to("/dev/full")
    code, err = _sweep(tmp_path)
    assert code == 4, err
    assert f"{tmp_path / 'out' / 'solves.jsonl'}: no space left on the device; no solve had finished" in err
    assert "runs.jsonl" not in err


def test_full_tables_are_named_and_the_solves_kept(tmp_path):
    (tmp_path / "base.yaml").write_text(BASE)
    (tmp_path / "sweep.yaml").write_text(SWEEP)
    out = tmp_path / "out"
    run_sweep(load_sweep(tmp_path / "sweep.yaml"), out, progress=False)
    before = pd.read_parquet(out / "solves.parquet")
    lines = (out / "solves.jsonl").read_text().splitlines()
    (out / "solves.jsonl").write_text("\n".join(lines[:-1]) + "\n")  # one solve left to do
    (out / ".solves.parquet.tmp").symlink_to("/dev/full")
    code, err = _sweep(tmp_path, "--resume")
    assert code == 4, err
    log = out / "solves.jsonl"
    assert f"{out / 'solves.parquet'}: no space left on the device; the 4 finished solves are in {log}" in err
    assert "runs.jsonl" not in err
    # the solve is in the log, the table from before is whole, no temporary file left
    assert len([json.loads(line) for line in log.read_text().splitlines()]) == 4
    pd.testing.assert_frame_equal(pd.read_parquet(out / "solves.parquet"), before)
    assert not (out / ".solves.parquet.tmp").exists()
