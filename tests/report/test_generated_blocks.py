"""Every generated block of README.md and docs/*.md is the rendering of the JSON it names, and each
of README's example outputs is what its command prints today (so no figure on a page is stale)."""

import json
from pathlib import Path

import pytest

from stewart_opt.bench.front_page import EXAMPLES, printed, shown
from stewart_opt.bench.performance_page import generated_blocks, rendered, update_page

ROOT = Path(__file__).parents[2]
PAGES = [ROOT / "README.md", *sorted((ROOT / "docs").glob("*.md"))]


@pytest.mark.parametrize("page", [p for p in PAGES if generated_blocks(p)], ids=lambda p: p.name)
def test_every_generated_block_is_the_rendering_of_its_json(page):
    for file, body in generated_blocks(page):
        assert body == rendered(page, file), f"{page.name}: run `stewart-opt bench --page {page.name}` ({file})"


def test_readme_shows_every_example_from_its_json():
    named = {file for file, _ in generated_blocks(ROOT / "README.md")}
    assert named == {f"docs/{file}" for file in EXAMPLES}


@pytest.mark.parametrize("file", sorted(EXAMPLES))
def test_each_example_still_prints_what_its_json_holds(file):
    report = json.loads((ROOT / "docs" / file).read_text())
    assert report["argv"] == EXAMPLES[file] and report["date"]
    now = dict(report, stdout=printed(EXAMPLES[file], cwd=ROOT))
    assert shown(now) == shown(report), (
        "run `python -m stewart_opt.bench.front_page docs`, then `bench --page README.md`"
    )


def test_a_changed_figure_is_rendered_into_the_page(tmp_path):
    (tmp_path / "docs").mkdir()
    page = tmp_path / "README.md"
    page.write_text((ROOT / "README.md").read_text())
    report = json.loads((ROOT / "docs" / "front_evaluate.json").read_text())
    assert "cond(M)        2.933521992" in report["stdout"]
    report["stdout"] = report["stdout"].replace("cond(M)        2.933521992", "cond(M)        9.999999999")
    (tmp_path / "docs" / "front_evaluate.json").write_text(json.dumps(report))
    (tmp_path / "docs" / "front_workspace_demo.json").write_text(
        (ROOT / "docs" / "front_workspace_demo.json").read_text()
    )
    with pytest.raises(AssertionError):
        test_every_generated_block_is_the_rendering_of_its_json(page)
    assert update_page(page) == 2
    assert "cond(M)        9.999999999" in page.read_text()
    test_every_generated_block_is_the_rendering_of_its_json(page)
