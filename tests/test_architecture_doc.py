"""docs/architecture.md is true to the tree: every module of the package is named on the page
(as `layer/module.py` or `layer/package/module.py`, or by its file name in the layer's line of the core
modules), modules of a layer's sub-packages too."""

import re
from pathlib import Path

ROOT = Path(__file__).parents[1]


def test_every_module_is_placed_in_the_architecture_page():
    page = (ROOT / "docs" / "architecture.md").read_text()
    named = set(re.findall(r"`([a-z_]+(?:/[a-z_]+)+\.py)`", page))
    core = {}  # layer -> file names in its "- layer: ..." line of the core modules
    for layer, text in re.findall(r"^- ([a-z]+): (.*?)(?=^- |\n\n)", page, re.S | re.M):
        core.setdefault(layer, set()).update(re.findall(r"`([a-z_]+\.py)`", text))
    missing = []
    for path in sorted((ROOT / "stewart_opt").glob("*/**/*.py")):
        relative = path.relative_to(ROOT / "stewart_opt").as_posix()
        layer, name = relative.split("/")[0], path.name
        if name == "__init__.py":
            continue
        if relative not in named and name not in core.get(layer, set()):
            missing.append(relative)
    assert not missing, f"modules named nowhere in docs/architecture.md: {', '.join(missing)}"
