"""docs/bench_history.json and the views rendered from it and from the other reports: each view
shows a value changed in a copy of its JSON, the history's figures are those of the reports'
versions, and its latest version of each benchmark is the report kept in docs/ today."""

import json
from pathlib import Path

import pytest

from stewart_opt.bench.history import figures
from stewart_opt.bench.performance_page import generated_blocks, render, rendered, update_page
from stewart_opt.cli import main
from stewart_opt.study.errors import ConfigError

DOCS = Path(__file__).parents[2] / "docs"


def _page(tmp_path, source: str, report: dict) -> Path:
    """A page with one generated block of `source` ("FILE VIEW"), its JSON the given report."""
    file = source.split(" ", 1)[0]
    (tmp_path / file).write_text(json.dumps(report))
    page = tmp_path / "page.md"
    page.write_text(f"Prose.\n\n<!-- generated from {source} -->\nstale\n<!-- end generated -->\n\nMore prose.\n")
    return page


def _latest(history: dict, benchmark: str) -> list[dict]:
    entries = [e for e in history["entries"] if e["benchmark"] == benchmark]
    return [e for e in entries if e["commit"] == entries[-1]["commit"]]


def test_the_certify_history_shows_a_changed_box_count(tmp_path):
    history = json.loads((DOCS / "bench_history.json").read_text())
    for entry in _latest(history, "bench_certify.json"):
        if entry["key"] == "worst_condition_number six_axes 1 % boxes":
            entry["value"] = 12345
        if entry["key"] == "worst_condition_number six_axes 1 % s":
            entry["value"] = 6.5
        if entry["key"] == "worst_condition_number six_axes 1 % status":
            entry["value"] = "budget"
    page = _page(tmp_path, "bench_history.json certify", history)
    assert update_page(page) == 1
    text = page.read_text()
    assert "| 12345, 6.5 s (budget) |" in text and "stale" not in text
    assert text.startswith("Prose.\n\n<!-- generated from bench_history.json certify -->\n")
    assert text.endswith("<!-- end generated -->\n\nMore prose.\n")
    # every committed version is a row, oldest first
    rows = [line for line in text.splitlines() if line.startswith("| 2026-")]
    commits = list(dict.fromkeys(e["commit"] for e in history["entries"] if e["benchmark"] == "bench_certify.json"))
    assert len(rows) == len(commits) and rows == sorted(rows)


@pytest.mark.parametrize(
    ("source", "path", "value", "shown"),
    [
        ("bench.json compiled", ["compiled", "determinant", "compile_s"], 12.34, "| determinant | 12.3 s |"),
        ("bench.json process", ["memory", "peak_rss_mb"], 321.4, "(800 solves): 321 MB."),
        ("bench_batch.json", ["batch", "evaluate", "speedup"], 42.0, "| **42.00x** |"),
        ("bench_certify.json targets", ["targets", "singular_inside", "seconds"], 0.42, "| 1 | 0.42 | **met** |"),
        ("bench_certify.json growth", ["designs", 0, "boxes", "six_axes", "runs", 1, "boxes"], 3918, "1 %: 3918"),
        (
            "bench_datasheet_demo.json best",
            ["comparison", "worst_leg_force", "best_value"],
            151.25,
            "| worst_leg_force | 151.25 | 100% | 100% |",
        ),
        (
            "bench_workspace_demo.json",
            ["config"],
            "configs/other.yaml",
            "by `stewart-opt bench --workspace configs/other.yaml`.",
        ),
    ],
)
def test_a_view_renders_a_value_changed_in_its_report(tmp_path, source, path, value, shown):
    report = json.loads((DOCS / source.split(" ", 1)[0]).read_text())
    assert shown not in render(source, report, source.partition(" ")[2] or None)
    node = report
    for key in path[:-1]:
        node = node[key]
    node[path[-1]] = value
    page = _page(tmp_path, source, report)
    update_page(page)
    assert shown in page.read_text()
    assert dict(generated_blocks(page))[source] == rendered(page, source)


def test_the_growth_view_divides_each_gap_by_the_larger_one():
    report = {
        "designs": [
            {
                "cost": "c",
                "boxes": {"b": {"runs": [{"target_gap": 0.05, "boxes": 100}, {"target_gap": 0.01, "boxes": 250}]}},
            }
        ]
    }
    assert "| c | b | 5 %: 100, 1 %: 250 | 2.50x (5 -> 1 %) |" in render("x", report, "growth")


def test_a_bad_block_is_one_line_naming_the_page_the_marker_and_what_is_expected(tmp_path, capsys):
    cases = {
        "bench.json speed": ({}, r"no view 'speed' \(views: best, certify, cluster, compiled"),
        "bench_history.json": ({"entries": []}, "a history shows one view of it"),
        "bench_cluster.json": ({"cluster": {"solves": 1}}, "bench_cluster.json lacks 'grid_points'"),
        "bench_batch.json": ("{", "bench_batch.json is not JSON"),
    }
    for source, (report, expected) in cases.items():
        page = _page(tmp_path, source, report)
        if isinstance(report, str):
            (tmp_path / source).write_text(report)
        with pytest.raises(ConfigError, match=expected):
            rendered(page, source)
        before = page.read_text()
        assert main(["bench", "--page", str(page)]) == 2
        line = capsys.readouterr().err
        assert line.count("\n") == 1 and f"page.md: <!-- generated from {source} -->: " in line
        assert page.read_text() == before  # nothing rewritten


def test_the_certification_figures_are_each_runs_boxes_seconds_and_status():
    report = {
        "gap_scaling": {},
        "designs": [
            {
                "cost": "worst_condition_number",
                "boxes": {
                    "six_axes": {"runs": [{"target_gap": 0.001, "boxes": 9039, "seconds": 5.61, "status": "certified"}]}
                },
            }
        ],
        "targets": {"half": {"boxes": 1179, "seconds": 1.12}},
    }
    assert figures(report) == [
        ("worst_condition_number six_axes 0.1 % boxes", 9039),
        ("worst_condition_number six_axes 0.1 % s", 5.61),
        ("worst_condition_number six_axes 0.1 % status", "certified"),
        ("target half boxes", 1179),
        ("target half s", 1.12),
    ]


def test_the_history_ends_at_each_report_kept_today():
    # a report rerun and committed without the history written anew fails here
    history = json.loads((DOCS / "bench_history.json").read_text())
    benchmarks = dict.fromkeys(e["benchmark"] for e in history["entries"])
    assert {"bench_certify.json", "bench.json", "bench_cluster.json", "bench_workspace_demo.json"} <= set(benchmarks)
    for benchmark in benchmarks:
        latest = [(e["key"], e["value"]) for e in _latest(history, benchmark)]
        today = figures(json.loads((DOCS / benchmark).read_text()))
        assert latest == today, f"{benchmark}: run `python -m stewart_opt.bench.history docs`, then `bench --page`"


def test_the_page_shows_the_certification_before_and_after():
    body = dict(generated_blocks(DOCS / "performance.md"))["bench_history.json certify"]
    rows = [line for line in body.splitlines() if line.startswith("| 2026-")]
    assert "(budget)" in rows[0]  # the first committed certification ended on its budget
    # the last row is the report kept today, read here on its own
    report = json.loads((DOCS / "bench_certify.json").read_text())
    six_axes = report["designs"][0]["boxes"]["six_axes"]["runs"][1]
    assert six_axes["target_gap"] == 0.01
    assert f"| {six_axes['boxes']}, {six_axes['seconds']:g} s |" in rows[-1]


def test_a_report_without_a_date_is_said_committed_when_the_history_says(tmp_path):
    report = json.loads((DOCS / "bench_batch.json").read_text())
    assert "date" not in report
    page = _page(tmp_path, "bench_batch.json", report)
    update_page(page)
    assert "Measured by `stewart-opt bench --batch`.\n" in page.read_text()
    entry = {"date": "2030-01-02 03:04 UTC", "commit": "0", "subject": "s", "benchmark": "bench_batch.json"}
    other = dict(entry, date="2031-01-01 00:00 UTC", benchmark="bench_cluster.json")
    (tmp_path / "bench_history.json").write_text(
        json.dumps({"entries": [dict(entry, key="k", value=1), dict(other, key="k", value=2)]})
    )
    update_page(page)
    assert "Measured by `stewart-opt bench --batch`, the report committed 2030-01-02 03:04 UTC.\n" in page.read_text()
    report["date"] = "2029-12-31"
    (tmp_path / "bench_batch.json").write_text(json.dumps(report))
    update_page(page)
    assert "Measured 2029-12-31 by `stewart-opt bench --batch`.\n" in page.read_text()
