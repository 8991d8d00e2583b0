"""bench --batch on a few designs and starts: its report checks the batches against their loops
(what is asserted are the values, never the times)."""

from stewart_opt.bench.batch import batch_benchmark, format_batch
from stewart_opt.cli.main import build_parser


def test_the_batch_report_finds_the_batches_equal_to_their_loops():
    report = batch_benchmark(designs=200, starts=3, repeat=1, workers=2)
    entry = report["batch"]
    assert entry["evaluate"]["designs"] == 200 and entry["evaluate"]["max_relative_difference"] <= 1e-12
    assert entry["evaluate"]["same_singular_flags"]
    assert entry["workspace_evaluate"]["max_relative_difference"] <= 1e-12
    assert entry["solve_many"]["same_results_serial"] and entry["solve_many"]["same_results_workers"]
    assert entry["solve_many"]["verified_successes"] == 3
    lines = format_batch(report).splitlines()
    assert [line.split(",")[0] for line in lines] == ["evaluate_designs", "evaluate_designs_over_poses", "solve_many"]


def test_bench_batch_is_an_option_of_the_command():
    args = build_parser().parse_args(["bench", "--batch", "--json", "out.json"])
    assert args.batch and args.json == "out.json"
