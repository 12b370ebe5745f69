"""The structure of a BehaviorTree.CPP v4 XML tree, for the BT view.

The companion sends node states keyed by the node's depth-first index in the expanded
tree (SubTree nodes included, like Groot2's UIDs) or by the node's name; `state_of`
accepts both. Parsing here needs no onboard code: the XML files are the shared truth.
"""

from __future__ import annotations

import xml.etree.ElementTree as ET
from dataclasses import dataclass, field
from pathlib import Path
from typing import Iterator, Mapping

from console.dashboard.model import NodeState

CONTROL_TAGS = {"Sequence", "ReactiveSequence", "Fallback", "ReactiveFallback", "Parallel", "SequenceWithMemory",
                "IfThenElse", "WhileDoElse", "Switch2", "Switch3", "Switch4"}
DECORATOR_TAGS = {"Inverter", "ForceFailure", "ForceSuccess", "ForceRunning", "Repeat", "RetryUntilSuccessful",
                  "KeepRunningUntilFailure", "Timeout", "Delay", "RunOnce"}
_MODEL_KINDS = {"Action": "action", "Condition": "condition", "Control": "control", "Decorator": "decorator",
                "SubTree": "subtree"}


@dataclass
class BTNode:
    """One node of the expanded tree."""

    tag: str  # XML tag (ReactiveSequence, Action id, SubTree, …)
    name: str  # the name attribute, else the tag / subtree id
    kind: str  # control / decorator / condition / action / subtree
    index: int = 0  # depth-first index in the expanded tree
    path: str = ""  # "MainTree/ReactiveFallback[0]/…"
    children: list["BTNode"] = field(default_factory=list)

    def walk(self) -> Iterator["BTNode"]:
        yield self
        for c in self.children:
            yield from c.walk()

    @property
    def reactive(self) -> bool:
        return self.tag.startswith("Reactive")

    def label(self) -> str:
        if self.kind == "condition":
            return f"{self.name}?" if not self.name.endswith("?") else self.name
        if self.tag in ("Fallback", "ReactiveFallback"):
            return f"? {self.name}" if self.name != self.tag else f"? {self.tag}"
        if self.tag in ("Sequence", "ReactiveSequence", "SequenceWithMemory"):
            return f"→ {self.name}" if self.name != self.tag else f"→ {self.tag}"
        if self.kind == "subtree":
            return f"▸ {self.name}"
        return self.name


class BTParseError(ValueError):
    pass


def _kinds_from_model(root: ET.Element) -> dict[str, str]:
    kinds: dict[str, str] = {}
    for model in root.iter("TreeNodesModel"):
        for el in model:
            if el.get("ID"):
                kinds[el.get("ID", "")] = _MODEL_KINDS.get(el.tag, "action")
    return kinds


def _guess_kind(tag: str) -> str:
    if tag in CONTROL_TAGS:
        return "control"
    if tag in DECORATOR_TAGS:
        return "decorator"
    if tag.startswith(("Is", "Has", "Need")) or tag in ("Idle", "MissionOver"):
        return "condition"
    return "action"


def parse_tree(xml: str | Path, main: str | None = None) -> BTNode:
    """Parse a BehaviorTree.CPP v4 document (text or file) into its expanded main tree."""
    text = Path(xml).read_text() if isinstance(xml, Path) else xml
    try:
        root = ET.fromstring(text)
    except ET.ParseError as e:
        raise BTParseError(f"invalid tree XML: {e}") from None
    trees = {t.get("ID", ""): t for t in root.iter("BehaviorTree")}
    if not trees:
        raise BTParseError("no <BehaviorTree> in the XML")
    main = main or root.get("main_tree_to_execute") or next(iter(trees))
    if main not in trees:
        raise BTParseError(f"main tree {main!r} not found (trees: {', '.join(trees)})")
    kinds = _kinds_from_model(root)
    counter = [0]

    def build(el: ET.Element, path: str, stack: tuple[str, ...]) -> BTNode:
        tag = el.tag
        if tag in ("Action", "Condition", "Control", "Decorator") and el.get("ID"):
            tag_id = el.get("ID", tag)
            kind = _MODEL_KINDS[tag]
            tag = tag_id
        elif tag == "SubTree":
            kind = "subtree"
        else:
            kind = kinds.get(tag) or _guess_kind(tag)
        name = el.get("name") or (el.get("ID") if el.tag == "SubTree" else None) or tag
        node = BTNode(tag=tag, name=name, kind=kind, index=counter[0], path=path)
        counter[0] += 1
        if el.tag == "SubTree":
            sub = el.get("ID", "")
            if sub in stack:
                raise BTParseError(f"subtree {sub!r} includes itself")
            if sub not in trees:
                raise BTParseError(f"unknown subtree {sub!r}")
            body = list(trees[sub])
            if body:
                node.children.append(build(body[0], f"{path}/{sub}", stack + (sub,)))
        else:
            for i, child in enumerate(el):
                node.children.append(build(child, f"{path}/{child.get('name') or child.tag}[{i}]", stack))
        return node

    body = list(trees[main])
    if not body:
        raise BTParseError(f"tree {main!r} is empty")
    top = BTNode(tag="BehaviorTree", name=main, kind="subtree", index=-1, path=main)
    top.children.append(build(body[0], f"{main}/{body[0].get('name') or body[0].tag}[0]", (main,)))
    return top


def state_of(node: BTNode, states: Mapping[str, NodeState], offset: int = 0) -> NodeState:
    """The node's state from a status keyed by depth-first index (+ offset), path or name."""
    for key in (str(node.index + offset), node.path, node.name):
        if key in states:
            return states[key]
    return NodeState.IDLE


def find_tree_file(tree: str, directory: Path) -> Path | None:
    """The XML file for a tree name the companion reports (file stem or BehaviorTree ID)."""
    if not directory.is_dir():
        return None
    if tree:
        cand = directory / (tree if tree.endswith(".xml") else f"{tree}.xml")
        if cand.is_file():
            return cand
    files = sorted(directory.glob("*.xml"))
    for f in files:
        try:
            if tree and f'ID="{tree}"' in f.read_text():
                return f
        except OSError:
            continue
    for f in files:
        if f.stem in ("main", "main_tree", "acw", "agent"):
            return f
    return files[0] if files else None
