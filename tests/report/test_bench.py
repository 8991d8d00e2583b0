"""The benchmark runs end to end with tiny sizes and reports well-formed numbers (no speed asserted)."""

import json
import math
import subprocess
import sys

from stewart_opt import COSTS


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
