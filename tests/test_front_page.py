"""README.md is a front page: at most 150 lines, opening with exactly the two set-up commands."""

from pathlib import Path

README = Path(__file__).parents[1] / "README.md"


def test_readme_is_a_front_page():
    lines = README.read_text().splitlines()
    assert len(lines) <= 150, f"README.md has {len(lines)} lines; figures and details belong in docs/"
    assert lines[:6] == [
        "# stewart_opt",
        "",
        "```bash",
        "pip install -e . && stewart-opt run configs/paper_fig4.yaml",
        'pip install -e ".[test]" && python -m pytest',
        "```",
    ]
