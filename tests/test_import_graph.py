"""The package's import graph has no circle and no module imports another's private name.

Every `import` and `from ... import` (module level or inside a function) is read with `ast`. A
package's `__init__` importing its own submodules is its map, not a dependency, and is left out
of the circles; an underscore name imported from another module of stewart_opt is a private one.
"""

from __future__ import annotations

import ast
from pathlib import Path

from test_layers import absolute_module

PACKAGE = Path(__file__).parents[1] / "stewart_opt"


def _modules(root: Path = PACKAGE) -> dict[str, tuple[Path, bool]]:
    """Dotted module name -> (file, whether it is a package's __init__)."""
    found = {}
    for path in sorted(root.rglob("*.py")):
        parts = list(path.relative_to(root.parent).with_suffix("").parts)
        is_package = parts[-1] == "__init__"
        found[".".join(parts[:-1] if is_package else parts)] = (path, is_package)
    return found


def _imports(name: str, path: Path, is_package: bool, modules, root: Path) -> tuple[set[str], list[str]]:
    """(the stewart_opt modules `name` imports, the private names it imports from other modules)."""
    package = name if is_package else name.rsplit(".", 1)[0]
    targets, private = set(), []
    for node in ast.walk(ast.parse(path.read_text(), str(path))):
        if isinstance(node, ast.Import):
            targets |= {alias.name for alias in node.names if alias.name in modules}
        elif isinstance(node, ast.ImportFrom):
            module = absolute_module(node, package)
            if module.split(".")[0] != "stewart_opt":
                continue
            for alias in node.names:
                if f"{module}.{alias.name}" in modules:  # `from . import costs`: a module
                    targets.add(f"{module}.{alias.name}")
                    continue
                targets.add(module)
                if alias.name.startswith("_"):
                    private.append(f"{path.relative_to(root.parent)}:{node.lineno}: {alias.name} from {module}")
    return {t for t in targets if t in modules and t != name}, private


def import_graph(root: Path = PACKAGE) -> tuple[dict[str, set[str]], list[str]]:
    """(module -> the modules it imports, without a package's imports of its own submodules;
    every private name imported across modules)."""
    modules = _modules(root)
    assert modules, f"no modules under {root}"
    graph, private = {}, []
    for name, (path, is_package) in modules.items():
        targets, names = _imports(name, path, is_package, modules, root)
        graph[name] = {t for t in targets if not (is_package and t.startswith(name + "."))}
        private += names
    return graph, private


def circles(graph: dict[str, set[str]]) -> list[list[str]]:
    """The strongly connected components of more than one module (Tarjan's algorithm, iterative)."""
    index, low, on_stack, stack, found = {}, {}, set(), [], []
    for root in graph:
        if root in index:
            continue
        work = [(root, iter(sorted(graph[root])))]
        index[root] = low[root] = len(index)
        stack.append(root)
        on_stack.add(root)
        while work:
            node, children = work[-1]
            child = next(children, None)
            if child is not None:
                if child not in index:
                    index[child] = low[child] = len(index)
                    stack.append(child)
                    on_stack.add(child)
                    work.append((child, iter(sorted(graph[child]))))
                elif child in on_stack:
                    low[node] = min(low[node], index[child])
                continue
            work.pop()
            if work:
                low[work[-1][0]] = min(low[work[-1][0]], low[node])
            if low[node] == index[node]:
                component = []
                while True:
                    member = stack.pop()
                    on_stack.discard(member)
                    component.append(member)
                    if member == node:
                        break
                if len(component) > 1:
                    found.append(sorted(component))
    return found


def test_no_import_circle():
    graph, _ = import_graph()
    assert len(graph) > 100 and circles(graph) == []


def test_no_private_name_imported_across_modules():
    _, private = import_graph()
    assert private == []


def test_the_checks_fail_on_a_circle_and_a_private_import(tmp_path):
    """The graph finds what the tests above exclude: a circle of two modules, a private name."""
    package = tmp_path / "stewart_opt"
    (package / "nlp").mkdir(parents=True)
    (package / "__init__.py").write_text("")
    (package / "nlp" / "__init__.py").write_text("from . import a, b\n")
    (package / "nlp" / "a.py").write_text("from .b import _hidden\n")
    (package / "nlp" / "b.py").write_text("def _hidden():\n    from . import a\n")
    graph, private = import_graph(package)
    assert circles(graph) == [["stewart_opt.nlp.a", "stewart_opt.nlp.b"]]
    assert private == ["stewart_opt/nlp/a.py:1: _hidden from stewart_opt.nlp.b"]
