"""YAML whose mappings remember the line of each key, and `Where`, the `file:line` of a key, for one-line
errors (tasks files and scenarios)."""

from __future__ import annotations

from pathlib import Path

import yaml

from fndgen.errors import FndgenError


class LineLoader(yaml.SafeLoader):
    """SafeLoader whose mappings remember the line of each key (1-based)."""


class Map(dict):
    """A YAML mapping: `line` of the mapping, `key_lines[key]` of each key."""

    line = 0
    key_lines: dict


def _construct_mapping(loader, node, deep=False):
    loader.flatten_mapping(node)
    out = Map()
    out.line = node.start_mark.line + 1
    out.key_lines = {}
    for key_node, value_node in node.value:
        key = loader.construct_object(key_node, deep=True)
        if not isinstance(key, (str, int, float)):
            raise FndgenError(f"{loader.name}:{key_node.start_mark.line + 1}: a key must be a name, got {key!r}")
        if key in out:
            raise FndgenError(f"{loader.name}:{key_node.start_mark.line + 1}: duplicate key '{key}'")
        out[key] = loader.construct_object(value_node, deep=True)
        out.key_lines[key] = key_node.start_mark.line + 1
    return out


LineLoader.add_constructor(yaml.resolver.BaseResolver.DEFAULT_MAPPING_TAG, _construct_mapping)


def read(path: Path, what: str):
    """The YAML document of `path` (mappings as `Map`); `what` names the file in the read error."""
    try:
        data = Path(path).read_bytes()
    except OSError as e:
        raise FndgenError(f"{path}: cannot read {what} ({e.strerror})") from None
    try:
        text = data.decode("utf-8")
    except UnicodeDecodeError as e:
        line = data.count(b"\n", 0, e.start) + 1
        raise FndgenError(f"{path}:{line}: {what} is not UTF-8 text (byte 0x{data[e.start]:02x})") from None
    loader = LineLoader(text)
    loader.name = str(path)
    try:
        return loader.get_single_data()
    except yaml.MarkedYAMLError as e:
        mark = e.problem_mark or e.context_mark
        line = f":{mark.line + 1}" if mark else ""
        raise FndgenError(f"{path}{line}: malformed YAML: {e.problem or e.context}") from None
    except yaml.YAMLError as e:
        raise FndgenError(f"{path}: malformed YAML: {e}") from None
    finally:
        loader.dispose()


class Where:
    """`file:line` prefixes for errors about the mappings of one document (`file`: its path or a name)."""

    def __init__(self, file):
        self.file = str(file)

    def line(self, node, key=None) -> int | None:
        """The line of `key` in mapping `node` (of `node` itself without a key); None when not known."""
        if not isinstance(node, Map):
            return None
        return node.key_lines.get(key, node.line) if key is not None else node.line

    def __call__(self, node=None, key=None) -> str:
        line = self.line(node, key)
        return f"{self.file}:{line}" if line else self.file

    def fail(self, node, key, message: str):
        raise FndgenError(f"{self(node, key)}: {message}")
