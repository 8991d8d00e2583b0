"""docs/api.md lists every public name, with prose a reader sees on GitHub too, and every
public name has a docstring of its own."""

import inspect
import re
from pathlib import Path

import stewart_opt as so

PAGE = (Path(__file__).parents[1] / "docs" / "api.md").read_text()


def test_the_api_page_lists_every_public_name_and_nothing_else():
    listed = re.findall(r"^::: stewart_opt\.(\w+)$", PAGE, re.M)
    assert sorted(listed) == sorted(so.__all__)
    assert len(listed) == len(set(listed))


def test_every_public_name_is_in_the_pages_text_not_only_in_its_stubs():
    text = re.sub(r"^::: .*$", "", PAGE, flags=re.M)
    missing = [name for name in so.__all__ if not re.search(rf"\b{name}\b", text)]
    assert not missing


def test_every_public_name_has_its_own_docstring():
    missing = []
    for name in so.__all__:
        value = getattr(so, name)
        if not (inspect.isclass(value) or inspect.isfunction(value)):
            continue  # constants (COSTS, DESIGN_NAMES) and CasADi Functions are documented by the page
        doc = value.__dict__.get("__doc__") if inspect.isclass(value) else value.__doc__
        # a dataclass without a docstring gets its signature as one
        if not doc or doc.startswith(f"{value.__name__}("):
            missing.append(name)
    assert not missing
