"""`GcsClient`: the one way operator tools talk to a running GCS (CLI, dashboard, campaigns).

Why one class: every front end gets the same signed exchanges, time-outs and answers.
Each call is one exchange answered by the GCS (ACW_INTAKE_RESULT or ACW_QUERY_REPLY);
`NoAnswer` when none arrives within `timeout` wall seconds.

    async with GcsClient("127.0.0.1", 14550, key=load_key()) as gcs:
        reply = await gcs.add_task({"id": "task_1", "type": "deliver", "tool": "hammer",
                                    "human": "human_target_1"})
        if not reply.ok: print(reply.reason)
        status = await gcs.status()                  # docs/gcs.md "Status document"
        async for event in gcs.events():            # the journal, as it grows
            ...
"""

from __future__ import annotations

import argparse
import asyncio
import json
import os
import random
from collections.abc import AsyncIterator, Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from acw.link import GCS_COMPID, GCS_SYSID, TOOL_SYSID, Endpoint, LinkTimings, PeerLost, codec
from acw.link.transfer import ListTransfers, TransferFailed
from acw.tasks import IntakeResult, Task, TaskType

GCS = (GCS_SYSID, GCS_COMPID)


class GcsError(RuntimeError):
    """A request that cannot even be sent (e.g. an id too long for its MAVLink field)."""


class NoAnswer(TimeoutError):
    """The GCS did not answer in time (not running, wrong port, wrong key)."""


@dataclass(frozen=True)
class Reply:
    result: IntakeResult
    reason: str
    task_id: str = ""

    @property
    def ok(self) -> bool:
        return self.result is not IntakeResult.REJECTED


def task_from_any(data: Mapping[str, Any] | Task) -> Task:
    """A Task from the operator's dict without validating it: the GCS validates and says why."""
    if isinstance(data, Task):
        return data
    try:
        ttype = TaskType.parse(str(data.get("type", "")))
    except ValueError as e:
        raise GcsError(str(e)) from None
    try:
        return Task(
            str(data.get("id", "")), ttype,
            waypoints=tuple(tuple(float(c) for c in w) for w in data.get("waypoints", ()) or ()),  # type: ignore[misc]
            human=str(data.get("human", "")), distance=float(data.get("distance", 0.0) or 0.0),
            number=int(data.get("number", 0) or 0), tool=str(data.get("tool", "")),
        )
    except (TypeError, ValueError) as e:
        raise GcsError(f"invalid task: {e}") from None


class GcsClient:
    def __init__(self, host: str = "127.0.0.1", port: int = 14550, *, key: bytes | None = None,
                 timeout: float = 5.0, compid: int | None = None) -> None:
        self.address = (host, int(port))
        self.key = key
        self.timeout = timeout
        self.compid = compid or random.randint(200, 254)
        self.ep: Endpoint | None = None
        self.lists: ListTransfers | None = None

    @classmethod
    def from_args(cls, args: argparse.Namespace) -> GcsClient:
        """From the operator CLI's --gcs/--key/--insecure/--timeout (and $ACW_GCS)."""
        addr = getattr(args, "gcs", None)
        if addr is None:
            env = os.environ.get("ACW_GCS", "127.0.0.1:14550")
            host, _, port = env.rpartition(":")
            addr = (host or "127.0.0.1", int(port))
        key = None
        if not getattr(args, "insecure", False):
            from acw.link.keys import KeyError_, load_key

            try:
                key = load_key(getattr(args, "key", None))
            except KeyError_ as e:
                raise GcsError(str(e)) from None
        return cls(addr[0], addr[1], key=key, timeout=getattr(args, "timeout", 5.0))

    async def __aenter__(self) -> GcsClient:
        await self.open()
        return self

    async def __aexit__(self, *exc: Any) -> None:
        await self.close()

    async def open(self) -> None:
        # The tool's clock runs at 1x: its time-outs are wall seconds whatever the GCS's speedup.
        self.ep = await Endpoint.client(self.address, sysid=TOOL_SYSID, compid=self.compid, signing_key=self.key,
                                        timings=LinkTimings(retry=0.1, retry_max=0.5, loss_timeout=self.timeout),
                                        name="acw-tool")
        self.lists = ListTransfers(self.ep)

    async def close(self) -> None:
        if self.lists:
            self.lists.close()
        if self.ep:
            await self.ep.close()

    # ------------------------------------------------------------ exchanges

    def _expect_result(self, pred: Any) -> asyncio.Future:
        assert self.ep
        return self.ep.expect("ACW_INTAKE_RESULT", pred)

    async def _await(self, fut: asyncio.Future, what: str, sender: asyncio.Task | None = None) -> Reply:
        try:
            msg = await asyncio.wait_for(asyncio.shield(fut), self.timeout)
        except TimeoutError:
            raise NoAnswer(f"no answer to {what} from {self.address[0]}:{self.address[1]} within "
                           f"{self.timeout:g} s (is `acw gcs` running there, with the same key?)") from None
        finally:
            if not fut.done():
                fut.cancel()
            if sender is not None and not sender.done():
                sender.cancel()
        return Reply(codec.intake_result_from_wire(msg.result), codec.text(msg, "reason"), codec.text(msg, "task_id"))

    async def _acked(self, msg: Any) -> None:
        assert self.ep
        try:
            await self.ep.send_acked(msg, None)
        except (PeerLost, TimeoutError, asyncio.CancelledError):
            pass

    async def add_task(self, task: Mapping[str, Any] | Task) -> Reply:
        """Task intake (Code 4.2): ACCEPTED, UPDATED, REPLACED or REJECTED with the reason."""
        assert self.ep and self.lists
        t = task_from_any(task)
        rid = self.ep.acks.next_seq()
        try:
            codec.task_to_items(t)
        except codec.CodecError as e:
            return Reply(IntakeResult.REJECTED, str(e), t.id)
        fut = self._expect_result(lambda m: m.request_id == rid)

        async def send() -> None:
            try:
                await self.lists.send_intake(GCS, t, rid)  # type: ignore[union-attr]
            except (PeerLost, TransferFailed, asyncio.CancelledError):
                pass

        return await self._await(fut, f"task {t.id}", asyncio.ensure_future(send()))

    async def cancel_task(self, task_id: str) -> Reply:
        assert self.ep
        try:
            msg = codec.make("ACW_TASK_CANCEL", target_system=GCS[0], target_component=GCS[1],
                             request_id=self.ep.acks.next_seq(), task_id=task_id)
        except codec.CodecError as e:
            return Reply(IntakeResult.REJECTED, str(e), task_id)
        fut = self._expect_result(lambda m: m.request_id == msg.request_id)
        return await self._await(fut, f"cancel {task_id}", asyncio.ensure_future(self._acked(msg)))

    async def move_human(self, human_id: str, position: Sequence[float]) -> Reply:
        """`acw human move`: an ACW_HUMAN_POSE sent to the GCS; time_usec carries the request id."""
        assert self.ep
        rid = self.ep.acks.next_seq()
        x, y, z = (float(c) for c in position)
        try:
            msg = codec.make("ACW_HUMAN_POSE", time_usec=rid, human_id=human_id, x=x, y=y, z=z)
        except codec.CodecError as e:
            return Reply(IntakeResult.REJECTED, str(e), human_id)
        fut = self._expect_result(lambda m: m.request_id == rid)

        async def send() -> None:  # not an acknowledged message: repeat until answered
            while True:
                self.ep.send(msg)  # type: ignore[union-attr]
                await asyncio.sleep(0.3)

        return await self._await(fut, f"human move {human_id}", asyncio.ensure_future(send()))

    async def permit(self, agent_id: str, task_id: str = "") -> Reply:
        """Grant `agent_id` permission to hand over its tool (the one it waits for)."""
        assert self.ep
        try:
            msg = codec.make("ACW_PERMISSION_GRANT", target_system=GCS[0], target_component=GCS[1],
                             task_id=task_id, agent_id=agent_id, granted=1)
        except codec.CodecError as e:
            return Reply(IntakeResult.REJECTED, str(e), task_id)
        msg.ack_seq = 0
        fut = self._expect_result(lambda m: m.request_id == msg.ack_seq and msg.ack_seq != 0)
        return await self._await(fut, f"permit {agent_id}", asyncio.ensure_future(self._acked(msg)))

    async def mission_over(self, reason: str = "operator") -> Reply:
        assert self.ep
        msg = codec.make("ACW_MISSION_OVER", target_system=GCS[0], target_component=GCS[1], reason=reason)
        msg.ack_seq = 0
        fut = self._expect_result(lambda m: m.request_id == msg.ack_seq and msg.ack_seq != 0)
        return await self._await(fut, "mission over", asyncio.ensure_future(self._acked(msg)))

    async def query(self, topic: str = "status", arg: str = "") -> Any:
        """Any ACW_QUERY topic (status, agents, tasks, events, plan) as decoded JSON."""
        assert self.ep
        ep = self.ep
        loop = asyncio.get_running_loop()
        deadline = loop.time() + self.timeout
        while True:
            rid = ep.acks.next_seq()
            parts: dict[int, Any] = {}
            done = loop.create_future()

            def on_part(m: Any, rid: int = rid, parts: dict = parts, done: asyncio.Future = done) -> None:
                if m.request_id == rid and not done.done():
                    parts[m.part] = m
                    if len(parts) >= m.parts:
                        done.set_result(None)

            unsub = ep.subscribe("ACW_QUERY_REPLY", on_part)
            try:
                ep.send(codec.make("ACW_QUERY", target_system=GCS[0], target_component=GCS[1], request_id=rid,
                                   topic=topic, arg=arg))
                left = deadline - loop.time()
                if left <= 0:
                    raise NoAnswer(f"no answer to query {topic!r} from {self.address[0]}:{self.address[1]} within "
                                   f"{self.timeout:g} s (is `acw gcs` running there, with the same key?)")
                try:
                    await asyncio.wait_for(done, min(left, 1.0))
                except TimeoutError:
                    continue  # lost parts: ask again
                return json.loads(codec.join_text(list(parts.values())))
            finally:
                unsub()

    async def status(self) -> dict[str, Any]:
        """The status document (docs/gcs.md): {"gcs", "agents", "tasks", "pending", "humans", ...}."""
        return await self.query("status")

    async def events(self, since: int = 0, poll: float = 0.5) -> AsyncIterator[dict[str, Any]]:
        """The GCS's journal from sequence number `since` on, then as it grows (polling)."""
        while True:
            doc = await self.query("events", str(since))
            evs = doc.get("events", [])
            for e in evs:
                since = max(since, int(e.get("seq", since)))
                yield e
            if len(evs) < 50:
                await asyncio.sleep(poll)


def load_client_key(path: Path | None = None, insecure: bool = False) -> bytes | None:
    """The signing key a tool uses (None when insecure)."""
    if insecure:
        return None
    from acw.link.keys import load_key

    return load_key(path)


__all__ = ["GcsClient", "Reply", "NoAnswer", "GcsError", "task_from_any", "load_client_key"]
