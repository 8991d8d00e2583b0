"""Parameter sweeps: the grid, its configs, the tables, resume after any interruption."""

import json
import signal
import subprocess
import sys
import time

import numpy as np
import pandas as pd
import pytest
import reference
import yaml

from stewart_opt.cli import main
from stewart_opt.study.config.sweep_file import load_sweep, parse_sweep
from stewart_opt.study.errors import ConfigError
from stewart_opt.study.execution.sweep import run_sweep
from stewart_opt.study.records.sweep_log import SOLVES_LOG
from stewart_opt.study.records.sweep_tables import non_dominated

#: end-to-end multistarts, processes, signals or clusters: left out of the quick loop
pytestmark = pytest.mark.slow

BASE = """
name: base_run
costs: [condition_number, determinant]
random_starts: {count: 3, seed: 7}
"""

SWEEP = """
name: small
base: base.yaml
grid:
  variables.a2.lower: [0.0, 0.6]
  variables.zp.upper: [0.8, 10.0]
front: {x: variables.zp.upper, y: best}
"""


def _write(folder, sweep=SWEEP, base=BASE):
    (folder / "base.yaml").write_text(base)
    (folder / "sweep.yaml").write_text(sweep)
    return folder / "sweep.yaml"


def _tables(out):
    solves = pd.read_parquet(out / "solves.parquet")
    points = pd.read_parquet(out / "points.parquet")
    timing = [c for c in solves if c.endswith("time_s")]
    return solves.drop(columns=timing), points.drop(columns=[c for c in points if c.endswith("time_s")])


def test_grid_is_the_cartesian_product_applied_to_the_base(tmp_path):
    sweep = load_sweep(_write(tmp_path))
    assert sweep.keys == ["variables.a2.lower", "variables.zp.upper"]
    assert [tuple(p.values.values()) for p in sweep.points] == [(0.0, 0.8), (0.0, 10.0), (0.6, 0.8), (0.6, 10.0)]
    for point in sweep.points:
        assert point.config.variables["a2"].lower == point.values["variables.a2.lower"]
        assert point.config.variables["zp"].upper == point.values["variables.zp.upper"]
        assert point.config.variables["a2"].upper == 10.0  # untouched keys keep the base's values
        assert point.config.costs == ("condition_number", "determinant")
    assert len(sweep.tasks()) == 4 * 2 * 3
    # the same sweep given inline is the same sweep
    inline = yaml.safe_load(SWEEP) | {"base": yaml.safe_load(BASE)}
    assert parse_sweep(inline, "inline").fingerprint() == sweep.fingerprint()


def test_workspace_keys_can_be_swept(tmp_path):
    base = BASE + "workspace: {translation: {x: [-0.1, 0.1]}, rotation_deg: {yaw: [-5, 5]}}\n"
    sweep = """
base: base.yaml
grid:
  workspace.scale: [0.5, 1.0, 2.0]
  constraints.stroke_ratio: [1.6, 2.4]
"""
    swept = load_sweep(_write(tmp_path, sweep, base))
    assert [(p.config.workspace.scale, p.config.constraints.stroke_ratio) for p in swept.points] == [
        (s, r) for s in (0.5, 1.0, 2.0) for r in (1.6, 2.4)
    ]
    assert swept.points[0].config.workspace.translation["x"] == (-0.1, 0.1)


@pytest.mark.parametrize(
    "sweep, key",
    [
        ("base: base.yaml\ngrid: {variables.a2.lower: 0.5}\n", "grid.variables.a2.lower"),
        ("base: base.yaml\ngrid: {}\n", "grid"),
        ("base: base.yaml\ngrid: {variables.a2.lower: [0.5]}\nsteps: 3\n", "steps"),
        ("grid: {variables.a2.lower: [0.5]}\n", "base"),
        ("base: missing.yaml\ngrid: {variables.a2.lower: [0.5]}\n", "file not found"),
        ("base: base.yaml\ngrid: {costs.x: [1]}\n", "grid.costs.x"),
        ("base: base.yaml\ngrid: {variables.a2.lower: [0.5, -1.0]}\n", "grid point 1"),
        ("base: base.yaml\ngrid: {variables.a2.lower: [0.5]}\nfront: {x: a}\n", "front"),
    ],
)
def test_bad_sweeps_are_one_line_errors_naming_the_key(tmp_path, capsys, sweep, key):
    path = _write(tmp_path, sweep)
    with pytest.raises(ConfigError) as error:
        load_sweep(path)
    assert key in str(error.value) and "\n" not in str(error.value)
    assert main(["sweep", str(path), "--out", str(tmp_path / "out")]) == 2
    err = capsys.readouterr().err
    assert len(err.strip().splitlines()) == 1 and "Traceback" not in err


@pytest.fixture(scope="module")
def uninterrupted(tmp_path_factory):
    folder = tmp_path_factory.mktemp("whole")
    outcome = run_sweep(load_sweep(_write(folder)), folder / "out", workers=1, progress=False)
    return folder / "out", outcome


def test_tables_hold_every_solve_and_the_best_of_each_point(uninterrupted):
    out, outcome = uninterrupted
    solves = pd.read_parquet(out / "solves.parquet")
    points = pd.read_parquet(out / "points.parquet")
    assert len(solves) == 24 and len(points) == 8
    for column in (
        "point",
        "variables.a2.lower",
        "variables.zp.upper",
        "cost",
        "start",
        "status",
        "success",
        "objective",
        "verified_objective",
        "a1",
        "a2",
        "b1",
        "b2",
        "zp",
        "wall_time_s",
    ):
        assert column in solves.columns
    assert (solves["a2"] >= solves["variables.a2.lower"] - 1e-9).all()
    assert (solves["zp"] <= solves["variables.zp.upper"] + 1e-9).all()
    # the best of each point and cost, recomputed from the solves table
    good = solves[solves["success"]]
    for _, row in points.iterrows():
        group = good[(good["point"] == row["point"]) & (good["cost"] == row["cost"])]
        expected = group["verified_objective"].min() if row["sense"] == "min" else group["verified_objective"].max()
        assert row["best"] == expected or (np.isnan(expected) and np.isnan(row["best"]))
        assert row["succeeded"] == len(group)
    # and the best cond(M) design, checked with the independent numpy model at T = B1, B3, B5
    best = points[points["cost"] == "condition_number"]
    assert best["succeeded"].min() >= 1
    for _, row in best.iterrows():
        sigma = reference.singular_values([row[n] for n in ("a1", "a2", "b1", "b2", "zp")])
        assert row["best"] == pytest.approx(sigma[0] / sigma[-1], rel=1e-9)
    assert (out / "sweep_best.png").exists() is False  # figures come from the CLI
    assert not outcome.interrupted and outcome.skipped == 0


def test_non_dominated_agrees_with_pymoo():
    nds = pytest.importorskip("pymoo.util.nds.non_dominated_sorting")
    rng = np.random.default_rng(3)
    values = np.round(rng.uniform(0, 1, size=(60, 2)), 1)  # ties included
    for senses in (("min", "min"), ("min", "max"), ("max", "max")):
        signed = values * np.array([1 if s == "min" else -1 for s in senses])
        fronts = nds.NonDominatedSorting().do(signed)
        expected = np.zeros(len(values), bool)
        expected[fronts[0]] = True
        assert (non_dominated(values, senses) == expected).all()
    assert not non_dominated([[np.nan, 0.0], [1.0, 1.0]], ("min", "min"))[0]


def _lines(path):
    return len(path.read_text().splitlines()) if path.exists() else 0


@pytest.mark.parametrize("signum", [signal.SIGINT, signal.SIGTERM, signal.SIGKILL])
def test_interrupted_and_resumed_sweep_ends_with_the_same_tables(tmp_path, uninterrupted, signum):
    sweep = _write(tmp_path)
    out = tmp_path / "out"
    command = [sys.executable, "-m", "stewart_opt.cli", "sweep", str(sweep), "--out", str(out), "--workers", "1"]
    process = subprocess.Popen(command, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    deadline = time.monotonic() + 60
    while _lines(out / SOLVES_LOG) < 4 and time.monotonic() < deadline and process.poll() is None:
        time.sleep(0.01)
    process.send_signal(signum)
    _, err = process.communicate(timeout=60)
    finished = [json.loads(line) for line in (out / SOLVES_LOG).read_text().splitlines() if line.endswith("}")]
    assert 4 <= len(finished) < 24, "interrupt came too late to test anything"
    if signum != signal.SIGKILL:
        assert process.returncode == 130 and "Traceback" not in err
        # the tables of an interrupted sweep hold exactly the finished solves
        assert len(pd.read_parquet(out / "solves.parquet")) == len(finished)
    assert main(["sweep", str(sweep), "--out", str(out), "--resume", "--quiet"]) in (0, 1)
    resumed, whole = _tables(out), _tables(uninterrupted[0])
    pd.testing.assert_frame_equal(resumed[0], whole[0])
    pd.testing.assert_frame_equal(resumed[1], whole[1])
    # no finished solve was solved again: the records from before the interrupt are kept as they were
    kept = {(r["point"], r["cost"], r["start"]): r["wall_time_s"] for r in finished}
    solves = pd.read_parquet(out / "solves.parquet")
    for _, row in solves.iterrows():
        key = (row["point"], row["cost"], row["start"])
        if key in kept:
            assert row["wall_time_s"] == kept[key]


def test_resume_refuses_a_different_sweep_and_mends_a_torn_line(tmp_path, capsys):
    sweep = _write(tmp_path)
    out = tmp_path / "out"
    assert main(["sweep", str(sweep), "--out", str(out), "--quiet"]) in (0, 1)
    log = out / SOLVES_LOG
    lines = log.read_text().splitlines()
    log.write_text("\n".join(lines[:-2]) + "\n" + lines[-2][:25])  # last record lost, one torn
    assert main(["sweep", str(sweep), "--out", str(out), "--resume", "--quiet"]) in (0, 1)
    records = [json.loads(line) for line in log.read_text().splitlines()]
    assert len(records) == 24 and len({(r["point"], r["cost"], r["start"]) for r in records}) == 24
    capsys.readouterr()
    (tmp_path / "base.yaml").write_text(BASE.replace("seed: 7", "seed: 8"))
    assert main(["sweep", str(sweep), "--out", str(out), "--resume", "--quiet"]) == 2
    assert "different sweep" in capsys.readouterr().err


WORKSPACE_BASE = """
costs: [worst_condition_number]
variables:
  a1: {lower: 0.5, upper: 4.0}
  a2: {lower: 0.2, upper: 4.0}
  b1: {lower: 0.5, upper: 4.0}
  b2: {lower: 0.2, upper: 4.0}
  zp: {lower: 0.5, upper: 4.0}
workspace: {translation: {z: [-0.1, 0.1]}, rotation_deg: {yaw: [-5, 5]}, verify: {grid: 3}}
initial_guesses: [{name: tall, a1: 2.5, a2: 0.4, b1: 1.6, b2: 0.3, zp: 1.5}]
"""


def test_a_workspace_sweep_scales_the_workspace_and_bounds_the_stroke(tmp_path):
    sweep = "base: base.yaml\ngrid:\n  workspace.scale: [0.5, 1.0]\n  constraints.stroke_ratio: [2.0]\n"
    outcome = run_sweep(load_sweep(_write(tmp_path, sweep, WORKSPACE_BASE)), tmp_path / "out", progress=False)
    solves = pd.read_parquet(tmp_path / "out" / "solves.parquet")
    assert list(solves["workspace.scale"]) == [0.5, 1.0]
    assert list(solves["constraints.stroke_ratio"]) == [2.0, 2.0]
    assert "workspace.max_stroke_ratio" in solves.columns
    for record in outcome.records:
        scale = record["grid"]["workspace.scale"]
        design = [record["design"][n] for n in ("a1", "a2", "b1", "b2", "zp")]
        base, platform = reference.joints(design)
        # the legs over the scaled verify grid (the corners are among its poses), by the numpy model
        lengths = np.array(
            [
                np.linalg.norm(reference.leg_vectors(base, platform, [0, 0, design[4] + dz, 0, 0, yaw]), axis=1)
                for dz in (-0.1 * scale, 0.0, 0.1 * scale)
                for yaw in np.radians([-5 * scale, 0.0, 5 * scale])
            ]
        )
        ratio = lengths.max(axis=0) / lengths.min(axis=0)
        assert record["workspace"]["stroke_ratio"] == pytest.approx(list(ratio), rel=1e-9)
        if record["success"]:
            assert ratio.max() <= 2.0 * (1 + 1e-6)


def test_the_sweep_command_ends_with_the_best_of_each_grid_point(uninterrupted, tmp_path, capsys):
    out, _ = uninterrupted
    folder = out.parent
    assert main(["sweep", str(folder / "sweep.yaml"), "--out", str(out), "--resume", "--quiet"]) == 0
    printed = capsys.readouterr().out
    assert "best per grid point and cost" in printed
    points = pd.read_parquet(out / "points.parquet")
    rows = [line.split() for line in printed.splitlines() if line.split()[:1] in ([str(p)] for p in range(8))]
    assert len(rows) == len(points) == 8
    for row, (_, point) in zip(rows, points.iterrows()):
        assert row[3] == point["cost"] and float(row[4]) == pytest.approx(point["best"], rel=1e-7)
