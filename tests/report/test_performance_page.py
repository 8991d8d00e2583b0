"""docs/performance.md: every table between its markers is the rendering of the benchmark report
it names (so no figure on the page drifts from the run that measured it)."""

import json
import shutil
from pathlib import Path

from stewart_opt.bench.performance_page import generated_blocks, rendered, source_file
from stewart_opt.cli import main

PAGE = Path(__file__).parents[2] / "docs" / "performance.md"


def test_every_generated_table_is_the_rendering_of_its_report():
    blocks = generated_blocks(PAGE)
    assert {file for file, _ in blocks} >= {
        "bench.json",
        "bench_workspace.json",
        "bench_cluster.json",
        "bench_history.json certify",
    }
    for file, body in blocks:
        assert body == rendered(PAGE, file), f"run `stewart-opt bench --page docs/performance.md` ({file})"


def test_the_page_command_rewrites_a_table_from_its_report(tmp_path):
    page = tmp_path / "performance.md"
    shutil.copy(PAGE, page)
    for source, _ in generated_blocks(PAGE):
        shutil.copy(PAGE.parent / source_file(source), tmp_path / source_file(source))
    report = json.loads((tmp_path / "bench.json").read_text())
    ours = report["solvers"]["condition_number"]["methods"]["stewart_opt (IPOPT)"]
    ours["median_time_s"] = 0.123456
    (tmp_path / "bench.json").write_text(json.dumps(report))
    assert main(["bench", "--page", str(page)]) == 0
    assert "| condition_number | 123.5 ms, 100% |" in page.read_text()
    assert dict(generated_blocks(page))["bench.json"] == rendered(page, "bench.json")
