"""BehaviorTree.CPP v4 XML trees, read into a neutral tree of nodes: the one parser.

The companion builds its py_trees from this (onboard.bt.loader) and the dashboard draws its
BT view from it (console.dashboard.bt_tree), so both number the nodes the same way: node
order and `tree_hash` come from `expand` here, and the 2-bit node states of ACW_BT_STATUS
line up by construction.

Three steps:

- `read_document(path)`: the XML of a file and its `<include>`s as written (`Element`s with
  their file and line), the `<BehaviorTree>`s by ID and the TreeNodesModel's declarations;
- `expand(doc)`: the main tree with every SubTree expanded in place, as `Node`s numbered
  depth-first from uid 1 (the root, as in Groot2; SubTree nodes included), each classified by
  THE tag tables below; structural errors are raised while expanding;
- `structure_text` / `tree_hash`: what identifies the expanded tree on the wire.

Every error names the file, the line and the node, e.g.
``onboard/trees/acw.xml:42: unknown node 'GoNearMoon' (in tree MonitorTree)``.
Pure: it reads files, nothing else.
"""

from __future__ import annotations

import xml.etree.ElementTree as ET
import xml.parsers.expat as pyexpat
from collections.abc import Callable, Iterator, Mapping
from dataclasses import dataclass, field
from pathlib import Path

from acw.link import codec

# ---------------------------------------------------------------- the tag tables

# Control nodes acw's trees may use (the companion maps each onto a py_trees composite).
CONTROL_TAGS = frozenset({"ReactiveSequence", "ReactiveFallback", "Sequence", "SequenceWithMemory", "Fallback"})
# Decorators (one child each).
DECORATOR_TAGS = frozenset({"Inverter", "ForceFailure", "ForceSuccess", "ForceRunning"})
# Leaves BT.CPP provides itself: they need no TreeNodesModel declaration.
BUILTIN_LEAF_TAGS = frozenset({"AlwaysSuccess", "AlwaysFailure"})
# Decorators that BT.CPP does not know: they must be declared in the TreeNodesModel for Groot2.
CUSTOM_DECORATORS = frozenset({"ForceRunning"})
# BT.CPP's explicit spelling: <Action ID="X"/>, <Condition ID="X"/>, ...
GENERIC_TAGS = ("Action", "Condition", "Control", "Decorator")
# What a TreeNodesModel may declare.
MODEL_KINDS = ("Action", "Condition", "Control", "Decorator", "SubTree")
SUBTREE = "SubTree"

# Node.kind values.
CONTROL, DECORATOR, SUBTREE_KIND, LEAF = "control", "decorator", "subtree", "leaf"


class TreeXmlError(ValueError):
    """A tree file is malformed or uses a node wrongly; names the file, line and node."""

    def __init__(self, file: str | Path, line: int | None, problem: str, node: str = "") -> None:
        self.file, self.line, self.node, self.problem = str(file), line, node, problem
        where = f"{self.file}:{line}" if line else self.file
        super().__init__(f"{where}: {problem}")


# ---------------------------------------------------------------- the document as written


@dataclass(frozen=True)
class Element:
    """One XML element as written, with where it was written."""

    tag: str
    attrs: Mapping[str, str]
    file: str
    line: int
    children: tuple[Element, ...] = ()

    def get(self, key: str, default: str | None = None) -> str | None:
        return self.attrs.get(key, default)


@dataclass(frozen=True)
class Declaration:
    """One TreeNodesModel entry: a node ID and its kind (Action, Condition, ...)."""

    id: str
    kind: str
    file: str
    line: int


@dataclass(frozen=True)
class TreeDef:
    """One <BehaviorTree>: its ID and its single root element."""

    id: str
    root: Element
    file: str
    line: int


@dataclass
class Document:
    """A tree file and its includes."""

    source: str  # the file that was read (includes are relative to it)
    main: str  # its main_tree_to_execute ("" when absent)
    trees: dict[str, TreeDef] = field(default_factory=dict)
    model: dict[str, Declaration] = field(default_factory=dict)

    def main_tree(self, main: str | None = None) -> str:
        """The ID of the tree to execute: `main`, else the declared one, else the only one."""
        main_id = main or self.main
        if not main_id:
            if len(self.trees) == 1:
                main_id = next(iter(self.trees))
            else:
                raise TreeXmlError(self.source, None, "no main_tree_to_execute and more than one tree")
        if main_id not in self.trees:
            raise TreeXmlError(self.source, None, f"main tree {main_id!r} is not defined", main_id)
        return main_id


def _parse_xml(data: bytes, file: str) -> Element:
    """Parse keeping each element's line number (ElementTree alone drops them)."""
    lines: dict[int, int] = {}
    builder = ET.TreeBuilder()
    expat = pyexpat.ParserCreate()

    def start(tag: str, attrs: dict[str, str]) -> None:
        lines[id(builder.start(tag, attrs))] = expat.CurrentLineNumber

    expat.StartElementHandler = start
    expat.EndElementHandler = builder.end
    expat.CharacterDataHandler = builder.data
    try:
        expat.Parse(data, True)
    except pyexpat.ExpatError as e:
        raise TreeXmlError(file, e.lineno, f"malformed XML: {pyexpat.ErrorString(e.code)} (column {e.offset + 1})") from None

    def convert(el: ET.Element) -> Element:
        return Element(el.tag, dict(el.attrib), file, lines.get(id(el), 0), tuple(convert(c) for c in el))

    return convert(builder.close())


def read_document(path: str | Path) -> Document:
    """Read a tree file and, recursively, the files it includes."""
    return _read(Path(path), None, set())


def parse_document(text: str | bytes, file: str | Path = "<string>") -> Document:
    """`read_document` for XML already in memory (`file` names it; includes are relative to it)."""
    data = text.encode("utf-8") if isinstance(text, str) else text
    return _read(Path(file), None, set(), data)


def _read(path: Path, doc: Document | None, seen: set[Path], data: bytes | None = None) -> Document:
    real = path.resolve()
    if real in seen:
        raise TreeXmlError(path, None, "file includes itself")
    seen.add(real)
    if data is None:
        try:
            data = path.read_bytes()
        except OSError as e:
            raise TreeXmlError(path, None, f"cannot read tree file: {e.strerror or e}") from None
    file = str(path)
    root = _parse_xml(data, file)
    if root.tag != "root":
        raise TreeXmlError(path, root.line, f"the document element must be <root>, got <{root.tag}>", root.tag)
    fmt = root.get("BTCPP_format")
    if fmt != "4":
        raise TreeXmlError(path, root.line, f"expected BTCPP_format=\"4\", got {fmt!r}", "root")
    if doc is None:
        doc = Document(file, root.get("main_tree_to_execute", "") or "")
    for child in root.children:
        line = child.line or None
        if child.tag == "BehaviorTree":
            tid = child.get("ID")
            if not tid:
                raise TreeXmlError(path, line, "<BehaviorTree> without an ID", "BehaviorTree")
            if tid in doc.trees:
                raise TreeXmlError(path, line, f"tree {tid!r} is defined twice", tid)
            if len(child.children) != 1:
                raise TreeXmlError(path, line, f"tree {tid!r} must have exactly one root node, has {len(child.children)}", tid)
            doc.trees[tid] = TreeDef(tid, child.children[0], file, child.line)
        elif child.tag == "TreeNodesModel":
            for decl in child.children:
                dline = decl.line or None
                if decl.tag not in MODEL_KINDS:
                    raise TreeXmlError(path, dline, f"unknown declaration <{decl.tag}> in TreeNodesModel", decl.tag)
                nid = decl.get("ID")
                if not nid:
                    raise TreeXmlError(path, dline, f"<{decl.tag}> declaration without an ID", decl.tag)
                doc.model[nid] = Declaration(nid, decl.tag, file, decl.line)
        elif child.tag == "include":
            inc = child.get("path")
            if not inc:
                raise TreeXmlError(path, line, "<include> without a path", "include")
            _read(path.parent / inc, doc, seen)
        else:
            raise TreeXmlError(path, line, f"unexpected element <{child.tag}> under <root>", child.tag)
    return doc


# ---------------------------------------------------------------- the expanded tree


@dataclass
class Node:
    """One node of the expanded main tree; uids are depth-first from 1 (the root)."""

    uid: int
    tag: str  # the registration ID (generic spellings resolved), e.g. "GoNearWP", "SubTree"
    name: str  # the instance name: the name attribute, else the subtree ID / the tag
    kind: str  # CONTROL, DECORATOR, SUBTREE_KIND or LEAF
    tree: str  # the BehaviorTree ID it was written in
    element: Element  # as written (XML tag, attributes, file, line)
    declared: str | None = None  # the TreeNodesModel kind of `tag` (Action, Condition, ...), if declared
    children: list[Node] = field(default_factory=list)

    @property
    def file(self) -> str:
        return self.element.file

    @property
    def line(self) -> int:
        return self.element.line

    @property
    def attrs(self) -> Mapping[str, str]:
        return self.element.attrs

    @property
    def subtree(self) -> str:
        """The ID of the tree a SubTree node expands ("" for other nodes)."""
        return (self.element.get("ID") or "") if self.kind == SUBTREE_KIND else ""

    def walk(self) -> Iterator[Node]:
        """This node and all below it, depth-first (uid order)."""
        yield self
        for c in self.children:
            yield from c.walk()

    def error(self, problem: str) -> TreeXmlError:
        """An error about this node: file, line, node, and the tree it is in."""
        return TreeXmlError(self.file, self.line, f"{problem} (in tree {self.tree})", self.tag)


def classify(tag: str, xml_tag: str) -> str:
    """The kind of a node by its resolved tag (and the tag it was written with)."""
    if tag == SUBTREE or xml_tag == SUBTREE:
        return SUBTREE_KIND
    if tag in CONTROL_TAGS:
        return CONTROL
    if tag in DECORATOR_TAGS:
        return DECORATOR
    return LEAF


def expand(doc: Document, main: str | None = None, visit: Callable[[Node], None] | None = None) -> Node:
    """The main tree with its SubTrees expanded, numbered depth-first from uid 1.

    Raises TreeXmlError for what is wrong whatever the leaves are (a generic tag without an
    ID, a SubTree that is unknown, recursive or has children, a control without children, a
    decorator without exactly one child, an undeclared custom decorator). `visit(node)` is
    called on each node before its children are expanded (a caller's own checks of leaves
    then fail in document order too)."""
    main_id = doc.main_tree(main)
    counter = [0]

    def build(el: Element, tree_id: str, stack: tuple[str, ...]) -> Node:
        tag = el.tag
        if tag in GENERIC_TAGS:
            if not el.get("ID"):
                raise TreeXmlError(el.file, el.line, f"<{tag}> without an ID", tag)
            tag = el.get("ID") or ""
        counter[0] += 1
        kind = classify(tag, el.tag)
        decl = doc.model.get(tag)
        node = Node(counter[0], tag, el.get("name") or tag, kind, tree_id, el, decl.kind if decl else None)
        children = el.children
        if kind == SUBTREE_KIND:
            sid = el.get("ID")
            if not sid:
                raise node.error("<SubTree> without an ID")
            if sid not in doc.trees:
                raise node.error(f"unknown subtree {sid!r}")
            if sid in stack:
                raise node.error(f"subtree {sid!r} includes itself")
            if children:
                raise node.error("a <SubTree> has no children")
            node.name = el.get("name") or sid
        elif kind == CONTROL:
            if not children:
                raise node.error(f"control node {tag} needs at least one child")
        elif kind == DECORATOR:
            if len(children) != 1:
                raise node.error(f"decorator {tag} needs exactly one child, has {len(children)}")
            if tag in CUSTOM_DECORATORS and tag not in doc.model:
                raise node.error(f"custom decorator {tag!r} is not declared in TreeNodesModel (Groot2 needs it)")
        if visit is not None:
            visit(node)
        if kind == SUBTREE_KIND:
            sub = doc.trees[node.subtree]
            node.children.append(build(sub.root, sub.id, stack + (sub.id,)))
        elif kind != LEAF:  # a leaf's elements, if any, are not nodes (`visit` may refuse them)
            node.children.extend(build(c, tree_id, stack) for c in children)
        return node

    return build(doc.trees[main_id].root, main_id, (main_id,))


def load(path: str | Path, main: str | None = None, visit: Callable[[Node], None] | None = None) -> Node:
    """`expand(read_document(path), main, visit)`."""
    return expand(read_document(path), main, visit)


# ---------------------------------------------------------------- identity on the wire


def structure(root: Node) -> list[tuple[int, str, str]]:
    """(uid, tag, name) of every node, depth-first: the indices ACW_BT_STATUS refers to."""
    return [(n.uid, n.tag, n.name) for n in root.walk()]


def structure_text(nodes: list[tuple[int, str, str]]) -> str:
    """One line per node, depth-first: `uid tag name` (what tree_hash is computed over)."""
    return "\n".join(f"{uid} {tag} {name}" for uid, tag, name in nodes)


def hash_structure(nodes: list[tuple[int, str, str]]) -> int:
    """The 32-bit hash of a (uid, tag, name) list (ACW_BT_STATUS.tree_hash)."""
    return codec.tree_hash(structure_text(nodes))


def tree_hash(root: Node) -> int:
    """The 32-bit hash of the expanded tree's structure (ACW_BT_STATUS.tree_hash)."""
    return hash_structure(structure(root))
