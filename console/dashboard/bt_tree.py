"""The structure of a BehaviorTree.CPP v4 XML tree, for the BT view.

The companion sends node states keyed by the node's depth-first index in the expanded
tree (SubTree nodes included, like Groot2's UIDs) or by the node's name; `state_of`
accepts both. The XML files are the shared truth and `acw.bt_xml` the shared parser: the
companion's loader numbers its nodes with it too, so the indices agree by construction.
"""

from __future__ import annotations

from collections.abc import Iterator, Mapping
from dataclasses import dataclass, field
from pathlib import Path

from acw import bt_xml
from acw.bt_xml import TreeXmlError as BTParseError
from console.dashboard.model import NodeState

__all__ = ["BTNode", "BTParseError", "find_tree_file", "parse_tree", "state_of"]

# How the view marks a node: the parser's kinds, leaves by their declared (or spelled) kind.
_KINDS = {bt_xml.CONTROL: "control", bt_xml.DECORATOR: "decorator", bt_xml.SUBTREE_KIND: "subtree"}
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
    children: list[BTNode] = field(default_factory=list)

    def walk(self) -> Iterator[BTNode]:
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


def _kind(n: bt_xml.Node) -> str:
    if n.kind in _KINDS:
        return _KINDS[n.kind]
    spelled = n.element.tag if n.element.tag in bt_xml.GENERIC_TAGS else n.declared
    return _MODEL_KINDS.get(spelled or "", "action")


def _step(el: bt_xml.Element) -> str:
    return el.get("name") or el.tag


def parse_tree(xml: str | Path, main: str | None = None) -> BTNode:
    """Parse a BehaviorTree.CPP v4 document (text or file) into its expanded main tree.

    The top node stands for the BehaviorTree itself (index -1); its child is the root, index 0
    (the companion's uid 1)."""
    doc = bt_xml.read_document(xml) if isinstance(xml, Path) else bt_xml.parse_document(xml)
    main_id = doc.main_tree(main)
    root = bt_xml.expand(doc, main_id)

    def view(n: bt_xml.Node, path: str) -> BTNode:
        node = BTNode(tag=n.tag, name=n.name, kind=_kind(n), index=n.uid - 1, path=path)
        if n.kind == bt_xml.SUBTREE_KIND:
            node.children = [view(c, f"{path}/{n.subtree}") for c in n.children]
        else:
            node.children = [view(c, f"{path}/{_step(c.element)}[{i}]") for i, c in enumerate(n.children)]
        return node

    top = BTNode(tag="BehaviorTree", name=main_id, kind="subtree", index=-1, path=main_id)
    top.children.append(view(root, f"{main_id}/{_step(root.element)}[0]"))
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
