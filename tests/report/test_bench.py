"""The benchmark runs end to end with tiny sizes and reports well-formed numbers (no speed asserted)."""

import json
import math
import subprocess
import sys

import pytest

from stewart_opt import COSTS

#: end-to-end multistarts, processes, signals or clusters: left out of the quick loop
pytestmark = pytest.mark.slow


def test_bench_smoke(tmp_path):
    out = tmp_path / "bench.json"
    result = subprocess.run(
        [
            sys.executable,
            "-m",
            "stewart_opt.cli",
            "bench",
            "--starts",
            "1",
            "--process-starts",
            "2",
            "--parallel-starts",
            "4",
            "--memory-starts",
            "1",
            "--json",
            str(out),
        ],
        capture_output=True,
        text=True,
        timeout=600,
    )
    assert result.returncode == 0, result.stderr
    assert "median-time ratio baseline / ours" in result.stdout
    report = json.loads(out.read_text())
    assert set(report["solvers"]) == set(COSTS)
    for entry in report["solvers"].values():
        assert len(entry["methods"]) == 3
        for stats in entry["methods"].values():
            assert 0.0 <= stats["reached_best_share"] <= 1.0
            assert stats["median_time_s"] > 0 and math.isfinite(stats["best_value"])
        assert all(r > 0 for r in entry["median_time_ratio_baseline_over_ours"].values())
    assert report["parallel"]["identical_results"] is True
    assert report["memory"]["peak_rss_mb"] > 0 and report["whole_process"]["ratio_slsqp_over_ours"] > 0
    assert report["throughput"]["designs_per_second"]["numpy_loop"] > 0


WORKSPACE_CONFIG = """
name: bench_smoke
costs: [worst_condition_number]
workspace:
  translation: {x: [-0.05, 0.05]}
  rotation_deg: {roll: [-3, 3]}
  samples: corners
  verify: {grid: 3}
constraints:
  stroke_ratio: 2
  joint_angle_deg: {base: 60, platform: 60}
  base_radius: {max: 2}
initial_guesses:
  - {name: fig4a, a1: 3.464, a2: 0, b1: 1.732, b2: 0, zp: 1.732}
  - {name: other, a1: 2.0, a2: 0.7, b1: 1.7, b2: 0.1, zp: 1.0}
"""


@pytest.mark.slow
def test_workspace_bench_smoke(tmp_path):
    """bench --workspace --scaling on a two-axis box (5 corners, then a 3 x 3 grid): all three methods
    from the same starts, judged alike; the scaling rows carry poses, times and peak memory."""
    config = tmp_path / "ws.yaml"
    config.write_text(WORKSPACE_CONFIG)
    out = tmp_path / "ws_bench.json"
    arguments = ["--workspace", str(config), "--scaling", "--scaling-grids", "3", "--repeat", "2", "--json", str(out)]
    result = subprocess.run(
        [sys.executable, "-m", "stewart_opt.cli", "bench", *arguments], capture_output=True, text=True, timeout=600
    )
    assert result.returncode == 0, result.stderr
    assert "median-time ratio SLSQP-FD / ours" in result.stdout and "SLSQP exact / ours" in result.stdout
    report = json.loads(out.read_text())
    assert report["starts"] == 2 and report["repeat"] == 2 and "the least of 2 runs" in result.stdout
    entry = report["comparison"]["worst_condition_number"]
    assert entry["poses"] == 5  # 2^2 box corners and the neutral pose
    ours, theirs = entry["stewart_opt (IPOPT, exchange)"], entry["SLSQP-FD epigraph (scipy, numpy SVD)"]
    exact = entry["SLSQP exact gradients (scipy, numpy SVD)"]
    for stats in (ours, theirs, exact):
        assert 0.0 <= stats["reached_best_share"] <= stats["feasible_share"] <= 1.0
        assert stats["median_time_s"] > 0
    best = entry["best_value"]
    assert math.isfinite(best) and best >= 1.0
    assert min(v for v in (ours["best_value"], theirs["best_value"], exact["best_value"]) if v is not None) == best
    assert entry["median_time_ratio_exact_baseline_over_ours"] > 0
    assert [row["poses"] for row in report["scaling"]] == [5, 9]
    for row in report["scaling"]:
        assert row["peak_rss_mb"] > 0 and row["costs"]["worst_condition_number"]["median_time_s"] > 0
    assert report["scaling"][1]["pose_ratio"] == 9 / 5


def test_bench_scaling_needs_a_workspace_config(tmp_path):
    result = subprocess.run(
        [sys.executable, "-m", "stewart_opt.cli", "bench", "--scaling"], capture_output=True, text=True, timeout=120
    )
    assert result.returncode == 2 and "--workspace" in result.stderr and len(result.stderr.strip().splitlines()) == 1
