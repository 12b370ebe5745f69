"""BT status: every node's state after a tick, in Groot's four colours (idle, running, success,
failure), for the GCS (ACW_BT_STATUS, on change) and for the per-run transition log.

Node order is the shared parser's depth-first order (acw.bt_xml: uid 1 = root, SubTree
nodes included), the order Groot2 numbers nodes in; `tree_hash` identifies the tree so
the GCS and the dashboard can match indices to nodes by parsing the same XML with the same
parser (`acw.bt_xml.tree_hash`).
"""

from __future__ import annotations

from collections.abc import Callable

from py_trees.common import Status

from acw import bt_xml
from onboard.bt.loader import LoadedTree
from onboard.log import TransitionLog

IDLE, RUNNING, SUCCESS, FAILURE = 0, 1, 2, 3  # ACW_BT_NODE_STATUS
_WIRE = {Status.INVALID: IDLE, Status.RUNNING: RUNNING, Status.SUCCESS: SUCCESS, Status.FAILURE: FAILURE}
NAMES = {IDLE: "IDLE", RUNNING: "RUNNING", SUCCESS: "SUCCESS", FAILURE: "FAILURE"}


def structure_text(tree: LoadedTree) -> str:
    """One line per node, depth-first: `uid tag name` (what tree_hash is computed over)."""
    return bt_xml.structure_text(tree.structure())


def tree_hash(tree: LoadedTree) -> int:
    """The hash the dashboard computes from the same XML (`acw.bt_xml.tree_hash`)."""
    return bt_xml.hash_structure(tree.structure())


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
