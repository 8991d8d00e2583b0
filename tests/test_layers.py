"""The layers import only downward: model -> certify -> nlp -> study -> report -> bench -> interop -> cli.

Every `import` and `from ... import` in the package (module level or inside functions) is read
with `ast`; an import of a higher layer from a lower one fails with the offending line named.
"""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

PACKAGE = Path(__file__).parents[1] / "stewart_opt"
LAYERS = ("model", "certify", "nlp", "study", "report", "bench", "interop", "cli")


def layer_of(module: str) -> str | None:
    """The layer of a dotted module name inside stewart_opt ('stewart_opt.nlp.costs' -> 'nlp')."""
    parts = module.split(".")
    if parts[0] != "stewart_opt":
        return None
    return parts[1] if len(parts) > 1 and parts[1] in LAYERS else "top"


def absolute_module(node: ast.ImportFrom, package: str) -> str:
    """The absolute module a `from ... import` in a module of `package` reads from."""
    if not node.level:
        return node.module or ""
    base = package.split(".")[: len(package.split(".")) - node.level + 1]
    return ".".join(base + ([node.module] if node.module else []))


def imported_modules(path: Path, package: str) -> list[tuple[int, str]]:
    """(line, absolute module) of every import in the file at `path`, a module of `package`."""
    found = []
    for node in ast.walk(ast.parse(path.read_text(), str(path))):
        if isinstance(node, ast.Import):
            found += [(node.lineno, alias.name) for alias in node.names]
        elif isinstance(node, ast.ImportFrom):
            module = absolute_module(node, package)
            # `from . import costs` imports a module too: count each name as one
            names = [f"{module}.{alias.name}" for alias in node.names] if not node.module else [module]
            found += [(node.lineno, name) for name in names]
    return found


def violations(root: Path = PACKAGE) -> list[str]:
    """Every import of a higher layer, or of the top-level package, from inside a layer."""
    problems = []
    for path in sorted(root.rglob("*.py")):
        relative = path.relative_to(root.parent).with_suffix("")
        parts = list(relative.parts)
        package = ".".join(parts if parts[-1] == "__init__" else parts[:-1])
        package = package.removesuffix(".__init__")
        own = layer_of(".".join(parts))
        if own in (None, "top"):
            continue
        for line, module in imported_modules(path, package):
            target = layer_of(module)
            if target is None or target == own:
                continue
            if target == "top" or LAYERS.index(target) > LAYERS.index(own):
                problems.append(f"{path.relative_to(root.parent)}:{line}: layer {own} imports {module}")
    return problems


def test_no_lower_layer_imports_a_higher_one():
    assert violations() == []


def test_every_module_sits_in_a_layer():
    loose = [p.name for p in PACKAGE.glob("*.py") if p.name != "__init__.py"]
    assert loose == [], f"modules outside the layers {LAYERS}: {loose}"


@pytest.mark.parametrize(
    ("layer", "statement"),
    [
        ("model", "from ..nlp.costs import COSTS"),
        ("nlp", "from ..study import config"),
        ("study", "import stewart_opt.cli"),
    ],
)
def test_the_check_catches_an_upward_import(tmp_path, layer, statement):
    package = tmp_path / "stewart_opt"
    for name in LAYERS:
        (package / name).mkdir(parents=True)
        (package / name / "__init__.py").write_text("")
    (package / layer / "bad.py").write_text(f"def f():\n    {statement}\n")
    (problem,) = violations(package)
    assert problem.startswith(f"stewart_opt/{layer}/bad.py:2: layer {layer} imports ")
