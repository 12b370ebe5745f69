"""YAML loading that remembers line numbers, so a bad scenario is refused with its line.

`load(text)` returns ordinary dicts and lists (subclasses `LDict`, `LList`) that also carry
the line of the node and of each key or item; duplicate keys are refused, since a silently
overwritten step is the worst kind of scenario bug.
"""

from __future__ import annotations

from typing import Any

import yaml


class MarkedError(ValueError):
    """A problem at a line of the YAML text (1-based; 0 when unknown)."""

    def __init__(self, line: int, reason: str) -> None:
        self.line, self.reason = line, reason
        super().__init__(f"line {line}: {reason}" if line else reason)


class LDict(dict):
    """A mapping with `line` (of the mapping) and `key_lines[key]` (of each key)."""

    line: int = 0

    def __init__(self) -> None:
        super().__init__()
        self.key_lines: dict[Any, int] = {}

    def line_of(self, key: Any) -> int:
        return self.key_lines.get(key, self.line)


class LList(list):
    """A sequence with `line` and `item_lines[i]`."""

    line: int = 0

    def __init__(self) -> None:
        super().__init__()
        self.item_lines: list[int] = []

    def line_of(self, i: int) -> int:
        return self.item_lines[i] if 0 <= i < len(self.item_lines) else self.line


class _Loader(yaml.SafeLoader):
    pass


def _map(loader: _Loader, node: yaml.MappingNode) -> LDict:
    loader.flatten_mapping(node)
    d = LDict()
    d.line = node.start_mark.line + 1
    for k_node, v_node in node.value:
        key = loader.construct_object(k_node, deep=True)
        line = k_node.start_mark.line + 1
        try:
            hash(key)
        except TypeError:
            raise MarkedError(line, "a mapping key must be a plain value") from None
        if key in d:
            raise MarkedError(line, f"duplicate key {key!r} (first at line {d.key_lines[key]})")
        d[key] = loader.construct_object(v_node, deep=True)
        d.key_lines[key] = line
    return d


def _seq(loader: _Loader, node: yaml.SequenceNode) -> LList:
    out = LList()
    out.line = node.start_mark.line + 1
    for item in node.value:
        out.append(loader.construct_object(item, deep=True))
        out.item_lines.append(item.start_mark.line + 1)
    return out


_Loader.add_constructor("tag:yaml.org,2002:map", _map)
_Loader.add_constructor("tag:yaml.org,2002:seq", _seq)


def load(text: str) -> Any:
    """Parse YAML text; invalid YAML raises MarkedError with the line and the parser's reason."""
    try:
        return yaml.load(text, Loader=_Loader)  # noqa: S506 - a SafeLoader subclass
    except MarkedError:
        raise
    except yaml.YAMLError as e:
        mark = getattr(e, "problem_mark", None) or getattr(e, "context_mark", None)
        problem = getattr(e, "problem", None) or str(e)
        context = getattr(e, "context", None)
        reason = f"invalid YAML: {problem}" + (f" ({context})" if context else "")
        raise MarkedError(mark.line + 1 if mark else 0, reason) from None
