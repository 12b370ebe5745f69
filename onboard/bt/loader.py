"""Load BehaviorTree.CPP v4 XML trees onto py_trees (thesis §4.3, docs/design.md §5).

The trees are written for BehaviorTree.CPP so that Groot2 opens and edits them; this module
is the thin tag-translation layer that turns them into py_trees behaviours:

    ReactiveSequence → Sequence(memory=False)     ReactiveFallback → Selector(memory=False)
    Sequence         → Sequence(memory=True)      Fallback         → Selector(memory=True)
    Inverter, ForceFailure, ForceSuccess, ForceRunning (custom), SubTree (expanded in place)

The XML is read and expanded by the shared parser (acw.bt_xml, which the dashboard uses
too, so node order and tree hash agree); leaf nodes come from a registry
(onboard.bt.nodes). Every error names the file, the line and
the node, e.g. ``onboard/trees/acw.xml:42: unknown node 'GoNearMoon' (in tree MonitorTree)``.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from pathlib import Path

import py_trees

from acw import bt_xml
from acw.bt_xml import CUSTOM_DECORATORS, GENERIC_TAGS, MODEL_KINDS  # noqa: F401  (the shared tag tables)
from acw.bt_xml import TreeXmlError as TreeLoadError
from onboard.bt.decorators import ForceFailure, ForceRunning, ForceSuccess, SubTreeNode

# A leaf factory: (instance name, XML attributes) → behaviour.
LeafFactory = Callable[[str, Mapping[str, str]], py_trees.behaviour.Behaviour]

# The py_trees behaviour of each tag of the shared tables (acw.bt_xml).
CONTROLS: dict[str, Callable[[str], py_trees.composites.Composite]] = {
    "ReactiveSequence": lambda name: py_trees.composites.Sequence(name, memory=False),
    "ReactiveFallback": lambda name: py_trees.composites.Selector(name, memory=False),
    "Sequence": lambda name: py_trees.composites.Sequence(name, memory=True),
    "SequenceWithMemory": lambda name: py_trees.composites.Sequence(name, memory=True),
    "Fallback": lambda name: py_trees.composites.Selector(name, memory=True),
}
DECORATORS: dict[str, Callable[..., py_trees.behaviour.Behaviour]] = {
    "Inverter": py_trees.decorators.Inverter,
    "ForceFailure": ForceFailure,
    "ForceSuccess": ForceSuccess,
    "ForceRunning": ForceRunning,
}
BUILTIN_LEAVES: dict[str, Callable[[str], py_trees.behaviour.Behaviour]] = {
    "AlwaysSuccess": lambda name: py_trees.behaviours.Success(name),
    "AlwaysFailure": lambda name: py_trees.behaviours.Failure(name),
}
CUSTOM_BUILTINS = CUSTOM_DECORATORS

__all__ = ["LoadedTree", "NodeInfo", "TreeLoadError", "default_tree_path", "load_tree"]


@dataclass
class NodeInfo:
    """One node of the loaded tree, in depth-first order (uid 1 is the root, as in Groot2)."""

    uid: int
    tag: str  # the XML tag / registration ID, e.g. "GoNearHuman"
    name: str  # the instance name (defaults to the tag)
    file: str
    line: int
    tree: str  # the BehaviorTree ID it was written in
    behaviour: py_trees.behaviour.Behaviour


@dataclass
class LoadedTree:
    root: py_trees.behaviour.Behaviour
    main: str
    source: str
    nodes: list[NodeInfo] = field(default_factory=list)
    model: dict[str, str] = field(default_factory=dict)  # TreeNodesModel: ID → kind

    def structure(self) -> list[tuple[int, str, str]]:
        """(uid, tag, name) of every node: what the GCS needs to draw BT status."""
        return [(n.uid, n.tag, n.name) for n in self.nodes]


def load_tree(path: str | Path, leaves: Mapping[str, tuple[str, LeafFactory]], *, main: str | None = None) -> LoadedTree:
    """Load `path` (and its includes) and build the main tree onto py_trees.

    `leaves` maps a node ID to its kind ("Action"/"Condition") and factory. Every custom
    node a tree uses must be in `leaves` and declared in the TreeNodesModel (Groot2 needs it).
    """
    doc = bt_xml.read_document(Path(path))
    built: dict[int, py_trees.behaviour.Behaviour] = {}  # uid → leaf behaviour

    def leaf(n: bt_xml.Node) -> None:
        """Check and build a leaf as the parser meets it (errors come in document order)."""
        if n.kind != bt_xml.LEAF:
            return
        tag = n.tag
        if tag in BUILTIN_LEAVES:
            built[n.uid] = BUILTIN_LEAVES[tag](n.name)
            return
        if tag not in leaves:
            raise n.error(f"unknown node {tag!r}")
        kind, factory = leaves[tag]
        if n.element.children:
            raise n.error(f"{kind.lower()} node {tag} cannot have children")
        declared = doc.model.get(tag)
        if declared is None:
            raise n.error(f"node {tag!r} is not declared in TreeNodesModel (Groot2 needs it)")
        if declared.kind != kind:
            raise n.error(f"node {tag!r} is declared as {declared.kind} but is a {kind}")
        try:
            built[n.uid] = factory(n.name, dict(n.attrs))
        except (TypeError, ValueError, KeyError) as e:
            raise n.error(f"cannot build node {tag!r}: {e}") from None

    main_id = doc.main_tree(main)
    top = bt_xml.expand(doc, main_id, leaf)
    behaviours: dict[int, py_trees.behaviour.Behaviour] = {}

    def make(n: bt_xml.Node) -> py_trees.behaviour.Behaviour:
        node: py_trees.behaviour.Behaviour
        if n.kind == bt_xml.SUBTREE_KIND:
            node = SubTreeNode(n.name, make(n.children[0]))
        elif n.kind == bt_xml.CONTROL:
            composite = CONTROLS[n.tag](n.name)
            composite.add_children([make(c) for c in n.children])
            node = composite
        elif n.kind == bt_xml.DECORATOR:
            node = DECORATORS[n.tag](name=n.name, child=make(n.children[0]))
        else:
            node = built[n.uid]
        behaviours[n.uid] = node
        return node

    root = make(top)
    nodes = [NodeInfo(n.uid, n.tag, n.name, n.file, n.line, n.tree, behaviours[n.uid]) for n in top.walk()]
    return LoadedTree(root=root, main=main_id, source=doc.source, nodes=nodes,
                      model={k: d.kind for k, d in doc.model.items()})


def default_tree_path() -> Path:
    return Path(__file__).resolve().parent.parent / "trees" / "acw.xml"
