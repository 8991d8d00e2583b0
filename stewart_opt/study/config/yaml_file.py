"""The one YAML reader of the toolbox: every file it reads (run configs, sweeps, architectures,
workspace files) goes through `read_yaml`.

Hardened against hostile or careless files: UTF-8 only, at most MAX_FILE_BYTES, nesting at most
MAX_DEPTH, at most MAX_EXPANDED_NODES values once aliases are expanded (a "billion laughs" file
is small but expands without bound), duplicate keys are errors (PyYAML silently keeps the last),
and YAML 1.2 exponent floats (`2e0`, `1.0e300` are numbers, not the strings PyYAML 1.1 makes of
them). Every problem is a ConfigError naming the file, one line.
"""

from __future__ import annotations

import re
import reprlib
from pathlib import Path

import yaml

from ..errors import ConfigError

#: Limits of a YAML file: bytes, nesting depth, and nodes once every alias is expanded.
MAX_FILE_BYTES = 1_000_000
MAX_DEPTH = 64
MAX_EXPANDED_NODES = 100_000
#: YAML 1.2 floats, so that 1e3 (no dot) is a number as users expect, not the string "1e3".
_FLOAT_1_2 = re.compile(r"^[-+]?(?:\.[0-9]+|[0-9]+(?:\.[0-9]*)?)[eE][-+]?[0-9]+$")

_SHOW = reprlib.Repr()
_SHOW.maxlevel, _SHOW.maxlist, _SHOW.maxdict, _SHOW.maxstring, _SHOW.maxother = 2, 6, 6, 60, 60


def _show(value) -> str:
    text = _SHOW.repr(value)
    return text if len(text) <= 200 else text[:197] + "..."


class HardenedLoader(yaml.SafeLoader):
    """SafeLoader with YAML 1.2 exponent floats, duplicate keys as errors and bounded size."""

    def __init__(self, stream):
        super().__init__(stream)
        self._depth = 0

    def compose_node(self, parent, index):
        self._depth += 1
        try:
            if self._depth > MAX_DEPTH:
                mark = self.peek_event().start_mark
                raise yaml.composer.ComposerError(None, None, f"nested deeper than {MAX_DEPTH} levels", mark)
            return super().compose_node(parent, index)
        finally:
            self._depth -= 1

    def get_single_node(self):
        node = super().get_single_node()
        sizes: dict[int, int] = {}

        def size(item) -> int:
            # nodes reached through aliases count each time: the size of the expanded document
            if id(item) not in sizes:
                children = []
                if isinstance(item, yaml.SequenceNode):
                    children = item.value
                elif isinstance(item, yaml.MappingNode):
                    children = [part for pair in item.value for part in pair]
                total = 1
                for child in children:
                    total += size(child)
                    if total > MAX_EXPANDED_NODES:
                        break
                sizes[id(item)] = total
            return sizes[id(item)]

        if node is not None and size(node) > MAX_EXPANDED_NODES:
            raise yaml.composer.ComposerError(
                None, None, f"more than {MAX_EXPANDED_NODES} values once its aliases are expanded", node.start_mark
            )
        return node

    def construct_mapping(self, node, deep=False):
        if isinstance(node, yaml.MappingNode):
            seen = set()
            for key_node, _ in node.value:
                if key_node.tag == "tag:yaml.org,2002:merge":
                    continue
                key = self.construct_object(key_node, deep=True)
                try:
                    duplicate = key in seen
                    seen.add(key)
                except TypeError:
                    continue  # an unhashable key: the constructor reports it
                if duplicate:
                    raise yaml.constructor.ConstructorError(
                        None, None, f"duplicate key {_show(key)}", key_node.start_mark
                    )
        return super().construct_mapping(node, deep)


HardenedLoader.add_implicit_resolver("tag:yaml.org,2002:float", _FLOAT_1_2, list("-+0123456789."))


def parse_yaml(text: str, source: str = "<yaml>"):
    """The parsed document of YAML text, with the limits above; ConfigError naming `source`."""
    try:
        return yaml.load(text, Loader=HardenedLoader)  # noqa: S506 (a SafeLoader subclass)
    except RecursionError:
        raise ConfigError(source, "", f"malformed YAML: nested too deeply (at most {MAX_DEPTH} levels)") from None
    except yaml.YAMLError as error:
        mark = getattr(error, "problem_mark", None)
        where = f" at line {mark.line + 1}, column {mark.column + 1}" if mark else ""
        problem = getattr(error, "problem", None) or "invalid YAML"
        raise ConfigError(source, "", f"malformed YAML{where}: {problem}") from None


def read_yaml(path: str | Path, source: str | None = None):
    """The parsed document of a YAML file; ConfigError (one line naming the file) if it cannot
    be read, is not UTF-8, is too large, nested too deeply, expands too far or repeats a key."""
    path = Path(path)
    source = str(path) if source is None else source
    try:
        with open(path, "rb") as file:
            data = file.read(MAX_FILE_BYTES + 1)
    except FileNotFoundError:
        raise ConfigError(source, "", "file not found") from None
    except IsADirectoryError:
        raise ConfigError(source, "", "expected a YAML file, got a directory") from None
    except OSError as error:
        raise ConfigError(source, "", f"cannot read the file ({error.strerror or error})") from None
    if len(data) > MAX_FILE_BYTES:
        raise ConfigError(source, "", f"expected a YAML file of at most {MAX_FILE_BYTES} bytes")
    try:
        text = data.decode("utf-8")
    except UnicodeDecodeError as error:
        raise ConfigError(source, "", f"expected UTF-8 text, byte {error.start} is not ({_show(data[:8])})") from None
    return parse_yaml(text, source)
