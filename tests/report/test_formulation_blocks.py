"""docs/formulation.md's measured figures are generated blocks: each of its views renders a value
changed in a copy of its report, and `bench --page` writes it into a copy of the page."""

import json
import shutil
from pathlib import Path

import pytest

from stewart_opt.bench.performance_page import generated_blocks, rendered, source_file
from stewart_opt.cli.main import main

PAGE = Path(__file__).parents[2] / "docs" / "formulation.md"
SLSQP, IPOPT = "stewart_opt (SLSQP, exchange)", "stewart_opt (IPOPT, exchange)"


@pytest.fixture
def copy(tmp_path):
    """The page and every report its blocks name, copied into tmp_path."""
    page = tmp_path / PAGE.name
    shutil.copy(PAGE, page)
    for source, _ in generated_blocks(PAGE):
        shutil.copy(PAGE.parent / source_file(source), tmp_path / source_file(source))
    return page


def _change(folder: Path, file: str, edit) -> None:
    report = json.loads((folder / file).read_text())
    edit(report)
    (folder / file).write_text(json.dumps(report))


def _rewritten(page: Path, source: str) -> str:
    """The block of `source` once the page command has run, after checking it was stale."""
    assert dict(generated_blocks(page))[source] != rendered(page, source)
    assert main(["bench", "--page", str(page)]) == 0
    body = dict(generated_blocks(page))[source]
    assert body == rendered(page, source)
    return body


def test_the_ipopt_view_renders_a_changed_solve(copy):
    def edit(report):
        ours = report["solvers"]["condition_number"]["methods"]["stewart_opt (IPOPT)"]
        ours.update(median_iterations=99.0, median_time_s=0.0123, retried_share=0.25)

    _change(copy.parent, "bench.json", edit)
    body = _rewritten(copy, "bench.json ipopt")
    assert "| condition_number | limited-memory | 99 | 12.3 ms | 8% | 25% | 100% | 2.320775934 |" in body


def test_the_solvers_view_renders_times_over_the_first_method(copy):
    def edit(report):
        entry = report["comparison"]["worst_condition_number"]
        entry[SLSQP]["median_time_s"], entry[IPOPT]["median_time_s"] = 0.002, 0.010

    _change(copy.parent, "bench_workspace_demo.json", edit)
    body = _rewritten(copy, "bench_workspace_demo.json solvers")
    # 10 ms over 2 ms
    assert "| worst_condition_number (33) | stewart_opt (SLSQP, exchange) | 10 | 2.0 ms | 1.00x |" in body
    assert "| worst_condition_number (33) | stewart_opt (IPOPT, exchange) | 22 | 10.0 ms | 5.00x |" in body


def test_the_failure_view_renders_the_probe_s_message(copy):
    def edit(report):
        first = next(iter(report["infeasible"]["costs"].values()))
        first["runs"][0]["failure"] = "leg_force_N max 150 N cannot be met: the least worst |f_i| is 999.9 N"

    _change(copy.parent, "bench_datasheet_h840.json", edit)
    body = _rewritten(copy, "bench_datasheet_h840.json failure")
    assert body.startswith("`leg_force_N max 150 N cannot be met: the least worst |f_i| is 999.9 N`\n")


def test_the_fallbacks_report_renders_as_its_table(copy):
    def edit(report):
        report["configs"]["configs/workspace_demo.yaml"]["ipopt"]["worst_condition_number"]["summary"]["verified"] = 7

    _change(copy.parent, "bench_fallbacks.json", edit)
    body = _rewritten(copy, "bench_fallbacks.json")
    assert "| workspace_demo.yaml | ipopt | worst_condition_number | 25 | 7 |" in body


def test_the_target_history_renders_a_changed_count_and_leaves_out_versions_without_targets(copy):
    def edit(report):
        last = [e for e in report["entries"] if e["key"] == "target six_axes_cond_M boxes"][-1]
        last["value"] = 1234

    _change(copy.parent, "bench_history.json", edit)
    body = _rewritten(copy, "bench_history.json target-history")
    assert "| 1234, " in body
    # the certification's first committed version (2026-12-16) held no targets
    assert "2026-12-16" not in body and "2026-12-24 04:03 UTC" in body
