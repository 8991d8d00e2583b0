"""Large sweeps: the points table is grouped (time and memory grow with points + solves, not
their product) and agrees with a per-point brute force; Ctrl-C of a 5,000-point sweep ends
within seconds with both tables written, also when a second Ctrl-C follows the first."""

import json
import math
import os
import signal
import subprocess
import sys
import time

import numpy as np
import pandas as pd
import pytest
import yaml

from stewart_opt.study.config.sweep_file import parse_sweep
from stewart_opt.study.records.sweep_tables import points_frame, solves_frame

#: end-to-end multistarts, processes, signals or clusters: left out of the quick loop
pytestmark = pytest.mark.slow

DESIGN = ("a1", "a2", "b1", "b2", "zp")


def _brute_force(sweep, solves):
    """points.parquet's rows by the definition: for each point and cost, scan every solve."""
    rows = []
    for point in sweep.points:
        for cost in point.config.costs:
            group = solves[(solves["point"] == point.index) & (solves["cost"] == cost)]
            good = group[group["success"] & group["verified_objective"].notna()]
            sense = "min" if cost == "condition_number" else "max"
            row = {"point": point.index, "cost": cost, "solves": len(group), "succeeded": int(group["success"].sum())}
            if len(good):
                values = good["verified_objective"].to_numpy()
                first = int(np.argmin(values) if sense == "min" else np.argmax(values))  # first of ties
                row |= {"best": values[first], "best_start": good["start"].iloc[first]}
                row |= {n: good[n].iloc[first] for n in DESIGN}
            else:
                row |= {"best": math.nan, "best_start": None} | dict.fromkeys(DESIGN, math.nan)
            rows.append(row)
    return pd.DataFrame(rows)


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_points_table_agrees_with_a_per_point_brute_force(seed):
    grid = "grid: {variables.zp.upper: [1.0, 2.0, 3.0, 4.0, 5.0], variables.a2.lower: [0.0, 0.1]}"
    sweep = parse_sweep(
        yaml.safe_load(f"base: {{costs: [condition_number, determinant], random_starts: {{count: 4}}}}\n{grid}\n"), "x"
    )
    rng = np.random.default_rng(seed)
    records = []
    for point in sweep.points:
        for cost in point.config.costs:
            for start in point.config.starts:
                if rng.random() < 0.2:
                    continue  # not solved yet (an interrupted sweep)
                success = bool(rng.random() < 0.7)
                value = float(np.round(rng.random(), 1))  # ties are frequent
                records.append(
                    {
                        "point": point.index,
                        "grid": point.values,
                        "cost": cost,
                        "start": start.name,
                        "status": "Solve_Succeeded" if success else "Maximum_Iterations_Exceeded",
                        "success": success,
                        "objective": value if rng.random() < 0.9 else None,
                        "design": dict(zip(DESIGN, rng.uniform(0.1, 3.0, 5))),
                        "wall_time_s": 0.1,
                    }
                )
    rng.shuffle(records)  # completion order is not task order
    solves = solves_frame(sweep, records)
    table = points_frame(sweep, solves)
    expected = _brute_force(sweep, solves)
    assert len(table) == len(sweep.points) * 2
    for column in ["point", "cost", "solves", "succeeded", "best", *DESIGN]:
        pd.testing.assert_series_equal(table[column], expected[column], check_dtype=False, check_names=False)

    def names(column):
        return [s if isinstance(s, str) else None for s in column]

    assert names(table["best_start"]) == names(expected["best_start"])
    assert table["best_start"].isna().sum() == expected["best"].isna().sum() > 0


def _lines(path):
    try:
        with open(path) as file:
            return sum(1 for _ in file)
    except FileNotFoundError:
        return 0


@pytest.mark.slow
def test_ctrl_c_twice_of_a_5000_point_sweep_stops_in_seconds_with_its_tables(tmp_path):
    zp = ", ".join(f"{v:.3f}" for v in np.linspace(1.0, 3.0, 50))
    a2 = ", ".join(f"{v:.4f}" for v in np.linspace(0.0, 0.5, 100))
    (tmp_path / "sweep.yaml").write_text(
        "name: large\nbase: {costs: [condition_number], random_starts: {count: 1, seed: 1}}\n"
        f"grid:\n  variables.zp.upper: [{zp}]\n  variables.a2.lower: [{a2}]\n"
    )
    out = tmp_path / "out"
    command = [sys.executable, "-m", "stewart_opt.cli", "sweep", str(tmp_path / "sweep.yaml"), "--out", str(out)]
    process = subprocess.Popen([*command, "--workers", "2", "--quiet"], stderr=subprocess.PIPE, text=True)
    deadline = time.monotonic() + 120
    while _lines(out / "solves.jsonl") < 100 and time.monotonic() < deadline and process.poll() is None:
        time.sleep(0.02)
    process.send_signal(signal.SIGINT)
    signalled = time.monotonic()
    time.sleep(0.3)
    process.send_signal(signal.SIGINT)  # the second one used to lose the tables
    _, err = process.communicate(timeout=120)
    stopped = time.monotonic() - signalled
    finished = _lines(out / "solves.jsonl")
    assert 100 <= finished < 5000, "the interrupt came too late to test anything"
    assert process.returncode == 130 and "Traceback" not in err, err
    assert stopped < 15, f"{stopped:.1f} s from Ctrl-C to exit"  # 49 s when every point scanned every solve
    solves = pd.read_parquet(out / "solves.parquet")
    points = pd.read_parquet(out / "points.parquet")
    assert len(solves) == finished and len(points) == 5000
    assert points["solves"].sum() == finished
    # each solved point's best is its one solve's verified value
    solved = points[points["solves"] > 0].merge(solves[["point", "verified_objective", "success"]], on="point")
    good = solved[solved["success"]]
    assert (good["best"] == good["verified_objective"]).all()
    # sweep.json grows with the grid's lists, not with the number of points (6 MB here before)
    kept = json.loads((out / "sweep.json").read_text())
    assert kept["sweep"]["points"] == 5000 and os.path.getsize(out / "sweep.json") < 20_000
    assert kept["sweep"]["first_point"]["config"]["variables"]["zp"]["upper"] == 1.0
