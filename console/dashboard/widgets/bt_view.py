"""The selected agent's behaviour tree, live, in Groot's colours."""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path

from rich.text import Text
from textual.widgets import Tree
from textual.widgets.tree import TreeNode

from console.dashboard.bt_tree import BTNode, BTParseError, find_tree_file, parse_tree, state_of
from console.dashboard.fmt import NODE_STYLES
from console.dashboard.model import DashboardAgent, NodeState

KIND_MARK = {"condition": "◇ ", "action": "■ ", "decorator": "◆ ", "control": "", "subtree": ""}


class BTView(Tree[BTNode]):
    """Tree structure from the XML, node colours from the companion's BT status."""

    BORDER_TITLE = "Behaviour tree"

    def __init__(self, trees_dir: Path, **kwargs) -> None:
        super().__init__("no agent selected", **kwargs)
        self.trees_dir = trees_dir
        self.show_root = True
        self.guide_depth = 2
        self._tree_key: str | None = None
        self._root: BTNode | None = None
        self._states: Mapping[str, NodeState] = {}
        self._cache: dict[str, BTNode | None] = {}
        self.agent_id = ""
        self._followed = None
        self._offset = 0

    def _load(self, tree: str) -> BTNode | None:
        if tree not in self._cache:
            path = find_tree_file(tree, self.trees_dir)
            try:
                self._cache[tree] = parse_tree(path) if path else None
            except (BTParseError, OSError):
                self._cache[tree] = None
        return self._cache[tree]

    def state(self, node: BTNode) -> NodeState:
        return state_of(node, self._states, self._offset)

    def _label(self, node: BTNode) -> Text:
        st = self.state(node)
        t = Text(KIND_MARK.get(node.kind, ""), style="dim")
        label = node.label()
        if node.reactive and label[:2] in ("? ", "→ "):
            # Reactive control nodes are magenta in the thesis's figures (Fig. 4.2c).
            t.append(label[:2], style="bold magenta")
            label = label[2:]
        t.append(label, style=NODE_STYLES[st])
        if st is not NodeState.IDLE:
            t.append(f"  {st.value}", style="dim")
        return t

    def show(self, agent: DashboardAgent | None) -> None:
        if agent is None:
            if self._tree_key is not None or self.agent_id:
                self._tree_key, self.agent_id, self._root = None, "", None
                self.reset("no agent selected")
            return
        key = f"{agent.id}:{agent.bt_tree}"
        self._states = agent.bt
        if key != self._tree_key:
            self._tree_key, self.agent_id = key, agent.id
            self._root = self._load(agent.bt_tree)
            self.reset(f"{agent.id}: " + (self._root.name if self._root else "no tree loaded"), self._root)
            if self._root:
                self._add_tree_children(self.root, self._root)
                self.root.expand_all()
        self._offset = self._index_offset()
        self._check_count(agent)
        self._recolour(self.root)
        self._follow_running()

    def _check_count(self, agent: DashboardAgent) -> None:
        """Warn when the companion's tree is not the XML we draw (other node count)."""
        subtitle = agent.id
        if self._root and self._states and all(k.isdigit() for k in self._states):
            n = sum(1 for node in self._root.walk() if node.index >= 0)
            if len(self._states) not in (n, n + 1):
                subtitle += f" · ⚠ companion tree has {len(self._states)} nodes, {self.trees_dir.name}/ has {n}"
        self.border_subtitle = subtitle

    def _index_offset(self) -> int:
        """0 when state i is node index i; 1 when the list counts from Groot2's uid 1 with a slot 0."""
        if not self._root or not self._states or not all(k.isdigit() for k in self._states):
            return 0
        n = sum(1 for node in self._root.walk() if node.index >= 0)
        return 1 if len(self._states) == n + 1 else 0

    def _follow_running(self) -> None:
        """Keep the deepest running node in view (the branch being executed)."""
        deepest, depth = None, -1

        def visit(tnode, d: int) -> None:
            nonlocal deepest, depth
            if tnode.data is not None and self.state(tnode.data) is NodeState.RUNNING and d > depth:
                deepest, depth = tnode, d
            for c in tnode.children:
                visit(c, d + 1)

        visit(self.root, 0)
        if deepest is not None and deepest is not self._followed:
            self._followed = deepest
            self.call_after_refresh(self.scroll_to_node, deepest, animate=False)

    # Not named `_add_children`: that would override textual's DOMNode._add_children (widgets).
    def _add_tree_children(self, tnode: TreeNode[BTNode], bnode: BTNode) -> None:
        for child in bnode.children:
            if child.children:
                self._add_tree_children(tnode.add(self._label(child), child, expand=True), child)
            else:
                tnode.add_leaf(self._label(child), child)

    def _recolour(self, tnode) -> None:
        if tnode.data is not None and tnode is not self.root:
            label = self._label(tnode.data)
            if str(label) != str(tnode.label) or label.spans != getattr(tnode.label, "spans", None):
                tnode.set_label(label)
        for c in tnode.children:
            self._recolour(c)

    def states_by_name(self) -> dict[str, NodeState]:
        """Node name → state as currently shown (for tests and the screenshot)."""
        if not self._root:
            return {}
        return {n.name: self.state(n) for n in self._root.walk() if n.index >= 0}
