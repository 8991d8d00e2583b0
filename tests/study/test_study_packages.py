"""study/ by what it holds: config apart from execution and records, each sub-package's
`__init__` a map of its modules, and every path to a study module named in the docs or the
package's docstrings a file that exists."""

import ast
import re
from pathlib import Path

import pytest
from test_import_graph import import_graph

ROOT = Path(__file__).parents[2]
STUDY = ROOT / "stewart_opt" / "study"
SUB_PACKAGES = ("config", "execution", "records", "analysis")
#: `study/.../name.py` or `stewart_opt/study/.../name.py` in prose or code (not tests/study/...)
STUDY_PATH = re.compile(r"(?<!tests/)(?<![\w.])study/(?:[a-z_]+/)*[a-z_]+\.py\b")


def _reached(graph: dict[str, set[str]], start: str) -> set[str]:
    """Every module `start` imports, directly or through others."""
    seen, todo = set(), [start]
    while todo:
        for target in graph[todo.pop()]:
            if target not in seen:
                seen.add(target)
                todo.append(target)
    return seen


def _sub_package(module: str) -> str | None:
    parts = module.split(".")
    return parts[2] if len(parts) > 3 and parts[:2] == ["stewart_opt", "study"] else None


@pytest.mark.parametrize(("package", "allowed"), [("config", {"config"}), ("analysis", {"analysis", "records"})])
def test_a_sub_package_reaches_only_the_ones_it_may(package, allowed):
    """Parsing a config reaches no backend, socket or record; the analysis reads records only."""
    graph, _ = import_graph()
    modules = [m for m in graph if _sub_package(m) == package]
    assert modules, f"no modules in study/{package}/"
    wrong = {
        f"{module} -> {target}"
        for module in modules
        for target in _reached(graph, module)
        if _sub_package(target) not in (None, *allowed)
    }
    assert not wrong, sorted(wrong)


@pytest.mark.parametrize("package", SUB_PACKAGES)
def test_each_sub_package_init_maps_its_modules(package):
    """The `__init__` docstring names each module of its folder, and names no other."""
    folder = STUDY / package
    doc = ast.get_docstring(ast.parse((folder / "__init__.py").read_text())) or ""
    named = set(re.findall(r"`([a-z_]+\.py)`", doc))
    present = {p.name for p in folder.glob("*.py")} - {"__init__.py"}
    assert named == present, f"study/{package}/__init__.py maps {sorted(named)}, the folder holds {sorted(present)}"


def _texts():
    for path in sorted((ROOT / "docs").glob("*.md")):
        yield path, path.read_text()
    for path in sorted((ROOT / "stewart_opt").rglob("*.py")):
        yield path, path.read_text()


def test_every_study_path_named_exists():
    stale = [
        f"{path.relative_to(ROOT)}: {name}"
        for path, text in _texts()
        for name in STUDY_PATH.findall(text)
        if not (ROOT / "stewart_opt" / name).is_file()
    ]
    assert not stale, stale


def test_the_path_check_finds_a_stale_name():
    """The pattern reads both spellings, and a moved module's old path is no file."""
    text = "schema: `stewart_opt/study/sweep.py`, (study/config/run_config.py), tests/study/test_sweep.py"
    assert STUDY_PATH.findall(text) == ["study/sweep.py", "study/config/run_config.py"]
    assert not (ROOT / "stewart_opt" / "study/sweep.py").is_file()
    assert (ROOT / "stewart_opt" / "study/config/run_config.py").is_file()
