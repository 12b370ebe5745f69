"""The decorators BehaviorTree.CPP has and py_trees spells differently (or lacks)."""

from __future__ import annotations

import py_trees
from py_trees.common import Status


class ForceRunning(py_trees.decorators.Decorator):
    """RUNNING whatever the child returns (thesis §4.3.1): the mission tree never ends by itself."""

    def update(self) -> Status:
        return Status.RUNNING


class ForceFailure(py_trees.decorators.Decorator):
    """BT.CPP ForceFailure: RUNNING while the child runs, FAILURE once it ends."""

    def update(self) -> Status:
        return Status.RUNNING if self.decorated.status == Status.RUNNING else Status.FAILURE


class ForceSuccess(py_trees.decorators.Decorator):
    """BT.CPP ForceSuccess: RUNNING while the child runs, SUCCESS once it ends."""

    def update(self) -> Status:
        return Status.RUNNING if self.decorated.status == Status.RUNNING else Status.SUCCESS


class SubTreeNode(py_trees.decorators.Decorator):
    """A BT.CPP SubTree: passes its tree's status through, and shows up as a node (as in Groot2)."""

    def update(self) -> Status:
        return self.decorated.status
