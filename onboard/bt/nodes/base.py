"""Base classes of the leaf nodes: conditions (instant) and asynchronous actions.

An action's work is a coroutine started when the node starts RUNNING. Each tick polls it:
RUNNING while it works, SUCCESS/FAILURE when it ends. When a reactive parent preempts the
node, the coroutine is cancelled and the node prints the thesis's ``[X] halt requested``.
Flight errors become FAILURE (and a journal entry), never an exception out of the tree.
"""

from __future__ import annotations

import asyncio
from collections.abc import Mapping
from typing import TYPE_CHECKING

import py_trees
from py_trees.common import Status

from onboard.ports import FlightError

if TYPE_CHECKING:
    from onboard.context import AgentContext


class ConditionNode(py_trees.behaviour.Behaviour):
    KIND = "Condition"

    def __init__(self, name: str, ctx: AgentContext, attrs: Mapping[str, str] | None = None) -> None:
        super().__init__(name)
        self.ctx = ctx
        self.attrs = dict(attrs or {})

    def check(self) -> bool:
        raise NotImplementedError

    def update(self) -> Status:
        try:
            return Status.SUCCESS if self.check() else Status.FAILURE
        except Exception as e:  # a condition must never take the tree down
            self.ctx.log.error(self.name, f"condition raised {e!r}")
            return Status.FAILURE


class AsyncAction(py_trees.behaviour.Behaviour):
    KIND = "Action"
    # Whether starting this node means working on the head task (for HALTED reports).
    TASK_NODE = True

    def __init__(self, name: str, ctx: AgentContext, attrs: Mapping[str, str] | None = None) -> None:
        super().__init__(name)
        self.ctx = ctx
        self.attrs = dict(attrs or {})
        self._job: asyncio.Task | None = None
        self._read = False  # the current job's outcome was read by update()

    @property
    def tag(self) -> str:
        return self.name

    async def run(self) -> bool:
        """The node's work; True → SUCCESS, False → FAILURE."""
        raise NotImplementedError

    def on_halt(self) -> None:
        """Called once when a parent halts the node while it runs."""

    def initialise(self) -> None:
        if self.TASK_NODE:
            self.ctx.mark_started()
        job = asyncio.get_running_loop().create_task(self.run(), name=f"bt:{self.name}")
        job.add_done_callback(self._retrieve)
        self._job = job
        self._read = False

    def _retrieve(self, job: asyncio.Task) -> None:
        """Every job's outcome is read, even when the node is halted or the tree is no longer
        ticked (the vehicle's failsafe): no error is left unretrieved, each one is journaled."""
        if job.cancelled():
            return
        exc = job.exception()
        if exc is not None and job is not self._job:
            self.ctx.log.event("flight_failure" if isinstance(exc, FlightError) else "node_error",
                               node=self.tag, error=str(exc), after_halt=True)

    def update(self) -> Status:
        job = self._job
        if job is None:
            return Status.FAILURE
        if not job.done():
            return Status.RUNNING
        self._read = True
        if job.cancelled():
            return Status.FAILURE
        exc = job.exception()
        return self._outcome(exc, job)

    def _outcome(self, exc: BaseException | None, job: asyncio.Task) -> Status:
        if isinstance(exc, FlightError):
            self.ctx.flight_failed(self.tag, exc)
            return Status.FAILURE
        if exc is not None:
            self.ctx.log.error(self.tag, f"node failed: {exc!r}")
            self.ctx.log.event("node_error", node=self.tag, error=repr(exc))
            return Status.FAILURE
        return Status.SUCCESS if job.result() is not False else Status.FAILURE

    def terminate(self, new_status: Status) -> None:
        job_running = self._job is not None and not self._job.done()
        if new_status == Status.INVALID and self.status == Status.RUNNING and job_running:
            self.ctx.log.info(self.tag, "halt requested")
            self.ctx.log.event("halt", node=self.tag)
            try:
                self.on_halt()
            except Exception as e:  # halting must not fail
                self.ctx.log.error(self.tag, f"halt raised {e!r}")
        job, self._job = self._job, None
        if job is not None and not job.done():
            job.cancel()
        elif job is not None and not self._read and not job.cancelled() and job.exception() is not None:
            # Ended with an error in the same tick a reactive parent halted it (its own
            # condition changed when it gave up): the failure is still reported.
            self._read = True
            self._outcome(job.exception(), job)
