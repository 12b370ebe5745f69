"""BT status: every node's state after a tick, in Groot's four colours (idle, running, success,
failure), for the GCS (ACW_BT_STATUS, on change) and for the per-run transition log.

Node order is the loader's depth-first order (uid 1 = root, SubTree nodes included), the
order Groot2 numbers nodes in; `tree_hash` identifies the tree so the GCS can match
indices to nodes by loading the same XML (`structure_text`).
"""

from __future__ import annotations

from typing import Callable

from py_trees.common import Status

from acw.link import codec
from onboard.bt.loader import LoadedTree
from onboard.log import TransitionLog

IDLE, RUNNING, SUCCESS, FAILURE = 0, 1, 2, 3  # ACW_BT_NODE_STATUS
_WIRE = {Status.INVALID: IDLE, Status.RUNNING: RUNNING, Status.SUCCESS: SUCCESS, Status.FAILURE: FAILURE}
NAMES = {IDLE: "IDLE", RUNNING: "RUNNING", SUCCESS: "SUCCESS", FAILURE: "FAILURE"}


def structure_text(tree: LoadedTree) -> str:
    """One line per node, depth-first: `uid tag name` (what tree_hash is computed over)."""
    return "\n".join(f"{uid} {tag} {name}" for uid, tag, name in tree.structure())


def tree_hash(tree: LoadedTree) -> int:
    return codec.tree_hash(structure_text(tree))


class StatusTracker:
    """Compares node states tick to tick; logs transitions and reports changes."""

    def __init__(self, tree: LoadedTree, log: TransitionLog, now: Callable[[], float]) -> None:
        self.tree = tree
        self.log = log
        self.now = now
        self.hash = tree_hash(tree)
        self.states = [IDLE] * len(tree.nodes)
        self.changed = True  # send the first status

    def snapshot(self) -> list[int]:
        return [_WIRE[n.behaviour.status] for n in self.tree.nodes]

    def update(self) -> bool:
        """After a tick: record transitions; True if any node changed state."""
        new = self.snapshot()
        t = self.now()
        any_change = False
        for i, (old, cur) in enumerate(zip(self.states, new)):
            if old != cur:
                n = self.tree.nodes[i]
                self.log.write(t, n.uid, n.name, NAMES[old], NAMES[cur])
                any_change = True
        self.states = new
        self.changed = self.changed or any_change
        return any_change

    def active_branch(self) -> list[str]:
        """Names of the RUNNING nodes, root first: the branch the tree is in."""
        return [n.name for n, s in zip(self.tree.nodes, self.states) if s == RUNNING]
