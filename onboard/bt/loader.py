"""Load BehaviorTree.CPP v4 XML trees onto py_trees (thesis §4.3, DESIGN §5).

The trees are written for BehaviorTree.CPP so that Groot2 opens and edits them; this module
is the thin tag-translation layer that turns them into py_trees behaviours:

    ReactiveSequence → Sequence(memory=False)     ReactiveFallback → Selector(memory=False)
    Sequence         → Sequence(memory=True)      Fallback         → Selector(memory=True)
    Inverter, ForceFailure, ForceSuccess, ForceRunning (custom), SubTree (expanded in place)

Leaf nodes come from a registry (onboard.bt.nodes). Every error names the file, the line and
the node, e.g. ``onboard/trees/acw.xml:42: unknown node 'GoNearMoon' (in tree MonitorTree)``.
"""

from __future__ import annotations

import xml.etree.ElementTree as ET
import xml.parsers.expat as pyexpat
from dataclasses import dataclass, field
from pathlib import Path
from typing import Callable, Mapping

import py_trees

from onboard.bt.decorators import ForceFailure, ForceRunning, ForceSuccess, SubTreeNode

# A leaf factory: (instance name, XML attributes) → behaviour.
LeafFactory = Callable[[str, Mapping[str, str]], py_trees.behaviour.Behaviour]

CONTROLS = {
    "ReactiveSequence": lambda name: py_trees.composites.Sequence(name, memory=False),
    "ReactiveFallback": lambda name: py_trees.composites.Selector(name, memory=False),
    "Sequence": lambda name: py_trees.composites.Sequence(name, memory=True),
    "SequenceWithMemory": lambda name: py_trees.composites.Sequence(name, memory=True),
    "Fallback": lambda name: py_trees.composites.Selector(name, memory=True),
}
DECORATORS = {
    "Inverter": py_trees.decorators.Inverter,
    "ForceFailure": ForceFailure,
    "ForceSuccess": ForceSuccess,
    "ForceRunning": ForceRunning,
}
BUILTIN_LEAVES = {
    "AlwaysSuccess": lambda name: py_trees.behaviours.Success(name),
    "AlwaysFailure": lambda name: py_trees.behaviours.Failure(name),
}
# BT.CPP's explicit spelling: <Action ID="X"/>, <Condition ID="X"/>, ...
GENERIC_TAGS = ("Action", "Condition", "Control", "Decorator")
# Custom decorators that BT.CPP does not know: they must be declared for Groot2.
CUSTOM_BUILTINS = {"ForceRunning"}
MODEL_KINDS = ("Action", "Condition", "Control", "Decorator", "SubTree")


class TreeLoadError(ValueError):
    """A tree file is malformed or uses an unknown node; names the file, line and node."""

    def __init__(self, file: str | Path, line: int | None, problem: str, node: str = "") -> None:
        self.file, self.line, self.node, self.problem = str(file), line, node, problem
        where = f"{self.file}:{line}" if line else self.file
        super().__init__(f"{where}: {problem}")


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


@dataclass
class _Doc:
    trees: dict[str, tuple[ET.Element, str]]  # ID → (element, file)
    model: dict[str, tuple[str, str, int]]  # ID → (kind, file, line)
    lines: dict[int, int]  # id(element) → line
    main: str
    root_file: str


def _parse_xml(path: Path) -> tuple[ET.Element, dict[int, int]]:
    """Parse keeping each element's line number (ElementTree alone drops them)."""
    try:
        text = path.read_bytes()
    except OSError as e:
        raise TreeLoadError(path, None, f"cannot read tree file: {e.strerror or e}") from None
    lines: dict[int, int] = {}
    builder = ET.TreeBuilder()
    expat = pyexpat.ParserCreate()

    def start(tag: str, attrs: dict[str, str]) -> None:
        lines[id(builder.start(tag, attrs))] = expat.CurrentLineNumber

    expat.StartElementHandler = start
    expat.EndElementHandler = builder.end
    expat.CharacterDataHandler = builder.data
    try:
        expat.Parse(text, True)
    except pyexpat.ExpatError as e:
        raise TreeLoadError(path, e.lineno, f"malformed XML: {pyexpat.ErrorString(e.code)} (column {e.offset + 1})") from None
    return builder.close(), lines


def _read(path: Path, doc: _Doc | None, seen: set[Path]) -> _Doc:
    path = Path(path)
    real = path.resolve()
    if real in seen:
        raise TreeLoadError(path, None, "file includes itself")
    seen.add(real)
    root, lines = _parse_xml(path)
    if root.tag != "root":
        raise TreeLoadError(path, lines.get(id(root)), f"the document element must be <root>, got <{root.tag}>", root.tag)
    fmt = root.get("BTCPP_format")
    if fmt != "4":
        raise TreeLoadError(path, lines.get(id(root)), f"expected BTCPP_format=\"4\", got {fmt!r}", "root")
    if doc is None:
        doc = _Doc({}, {}, {}, root.get("main_tree_to_execute", ""), str(path))
    doc.lines.update(lines)
    for child in root:
        line = lines.get(id(child))
        if child.tag == "BehaviorTree":
            tid = child.get("ID")
            if not tid:
                raise TreeLoadError(path, line, "<BehaviorTree> without an ID", "BehaviorTree")
            if tid in doc.trees:
                raise TreeLoadError(path, line, f"tree {tid!r} is defined twice", tid)
            if len(child) != 1:
                raise TreeLoadError(path, line, f"tree {tid!r} must have exactly one root node, has {len(child)}", tid)
            doc.trees[tid] = (child, str(path))
        elif child.tag == "TreeNodesModel":
            for decl in child:
                dline = lines.get(id(decl))
                if decl.tag not in MODEL_KINDS:
                    raise TreeLoadError(path, dline, f"unknown declaration <{decl.tag}> in TreeNodesModel", decl.tag)
                nid = decl.get("ID")
                if not nid:
                    raise TreeLoadError(path, dline, f"<{decl.tag}> declaration without an ID", decl.tag)
                doc.model[nid] = (decl.tag, str(path), dline or 0)
        elif child.tag == "include":
            inc = child.get("path")
            if not inc:
                raise TreeLoadError(path, line, "<include> without a path", "include")
            _read(path.parent / inc, doc, seen)
        else:
            raise TreeLoadError(path, line, f"unexpected element <{child.tag}> under <root>", child.tag)
    return doc


def load_tree(path: str | Path, leaves: Mapping[str, tuple[str, LeafFactory]], *, main: str | None = None) -> LoadedTree:
    """Load `path` (and its includes) and build the main tree onto py_trees.

    `leaves` maps a node ID to its kind ("Action"/"Condition") and factory. Every custom
    node a tree uses must be in `leaves` and declared in the TreeNodesModel (Groot2 needs it).
    """
    doc = _read(Path(path), None, set())
    main_id = main or doc.main
    if not main_id:
        if len(doc.trees) == 1:
            main_id = next(iter(doc.trees))
        else:
            raise TreeLoadError(doc.root_file, None, "no main_tree_to_execute and more than one tree")
    if main_id not in doc.trees:
        raise TreeLoadError(doc.root_file, None, f"main tree {main_id!r} is not defined", main_id)
    out = LoadedTree(root=None, main=main_id, source=doc.root_file,  # type: ignore[arg-type]
                     model={k: v[0] for k, v in doc.model.items()})
    counter = [0]

    def build(el: ET.Element, tree_id: str, file: str, stack: tuple[str, ...]) -> py_trees.behaviour.Behaviour:
        line = doc.lines.get(id(el), 0)
        tag = el.tag
        if tag in GENERIC_TAGS:
            if not el.get("ID"):
                raise TreeLoadError(file, line, f"<{tag}> without an ID", tag)
            tag = el.get("ID", "")
        name = el.get("name") or tag
        fail = lambda problem: TreeLoadError(file, line, f"{problem} (in tree {tree_id})", tag)  # noqa: E731
        counter[0] += 1
        info = NodeInfo(counter[0], tag, name, file, line, tree_id, None)  # type: ignore[arg-type]
        out.nodes.append(info)
        children = list(el)
        if tag == "SubTree" or el.tag == "SubTree":
            sid = el.get("ID")
            if not sid:
                raise fail("<SubTree> without an ID")
            if sid not in doc.trees:
                raise fail(f"unknown subtree {sid!r}")
            if sid in stack:
                raise fail(f"subtree {sid!r} includes itself")
            if children:
                raise fail("a <SubTree> has no children")
            info.name = el.get("name") or sid
            sub_el, sub_file = doc.trees[sid]
            inner = build(sub_el[0], sid, sub_file, stack + (sid,))
            node: py_trees.behaviour.Behaviour = SubTreeNode(info.name, inner)
        elif tag in CONTROLS:
            if not children:
                raise fail(f"control node {tag} needs at least one child")
            node = CONTROLS[tag](name)
            node.add_children([build(c, tree_id, file, stack) for c in children])
        elif tag in DECORATORS:
            if len(children) != 1:
                raise fail(f"decorator {tag} needs exactly one child, has {len(children)}")
            if tag in CUSTOM_BUILTINS and tag not in doc.model:
                raise fail(f"custom decorator {tag!r} is not declared in TreeNodesModel (Groot2 needs it)")
            node = DECORATORS[tag](name=name, child=build(children[0], tree_id, file, stack))
        elif tag in BUILTIN_LEAVES:
            node = BUILTIN_LEAVES[tag](name)
        elif tag in leaves:
            kind, factory = leaves[tag]
            if children:
                raise fail(f"{kind.lower()} node {tag} cannot have children")
            declared = doc.model.get(tag)
            if declared is None:
                raise fail(f"node {tag!r} is not declared in TreeNodesModel (Groot2 needs it)")
            if declared[0] != kind:
                raise fail(f"node {tag!r} is declared as {declared[0]} but is a {kind}")
            try:
                node = factory(name, dict(el.attrib))
            except (TypeError, ValueError, KeyError) as e:
                raise fail(f"cannot build node {tag!r}: {e}") from None
        else:
            raise fail(f"unknown node {tag!r}")
        info.behaviour = node
        return node

    main_el, main_file = doc.trees[main_id]
    out.root = build(main_el[0], main_id, main_file, (main_id,))
    return out


def default_tree_path() -> Path:
    return Path(__file__).resolve().parent.parent / "trees" / "acw.xml"
