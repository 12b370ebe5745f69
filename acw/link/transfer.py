"""List transfers: a task queue (GCS → companion) or a task intake (tool → GCS) that arrives
whole or not at all, over a lossy link. Modelled on the MAVLink mission protocol:

    sender                                            receiver
      │── ACW_LIST_COUNT kind, version v, count n ──────►│ (re-sent with back-off until answered)
      │◄── ACW_LIST_REQUEST v, first f, mask m ──────────│ asks for every missing item of a window
      │── ACW_LIST_ENTRY / _WAYPOINTS / _AGENTS v, seq ─►│ one frame per requested item
      │        ... the receiver re-requests what is still missing ...
      │◄── ACW_LIST_ACK v, ACCEPTED ─────────────────────│ all n items decoded: delivered once
      │── ACW_LIST_COUNT v (only if the ACK was lost) ──►│ v already held: ACK again

- The receiver delivers a list only when all its items are in and decode (codec), so a
  list is never half-applied. A transfer making no progress for the loss time-out is
  dropped (nothing delivered).
- A newer version from the same sender supersedes one in transfer on both sides: the
  sender stops serving the old one (requests for it get ACK NOT_SERVING, its `send` raises
  Superseded), the receiver drops the old items.
- When idle, the receiver takes any version other than the one it holds (a restarted GCS
  may count from 1 again); while a transfer runs, only a newer version (serial-number
  order) interrupts it. A stale COUNT of an old version then fails on NOT_SERVING and
  changes nothing.
"""

from __future__ import annotations

import asyncio
import logging
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

from acw.dialect import mavlink
from acw.link import codec
from acw.link.peer import PeerKey, PeerLost
from acw.link.reliable import backoff_delays, rtt_of
from acw.tasks import Assignment, Task

if TYPE_CHECKING:
    from acw.link.endpoint import Endpoint

log = logging.getLogger(__name__)

QUEUE = mavlink.ACW_LIST_KIND_QUEUE
INTAKE = mavlink.ACW_LIST_KIND_INTAKE
_ITEM_TYPES = ("ACW_LIST_ENTRY", "ACW_LIST_WAYPOINTS", "ACW_LIST_AGENTS")
MASK_BITS = 64


class TransferFailed(RuntimeError):
    """The receiver refused the list (ACW_LIST_RESULT_INVALID / ABORTED)."""

    def __init__(self, result: int, message: str) -> None:
        super().__init__(message)
        self.result = result


class Superseded(RuntimeError):
    """A newer version was sent to the same peer before this one was acknowledged."""


def newer(a: int, b: int) -> bool:
    """Version a is newer than b in uint32 serial-number order (survives wrap-around)."""
    return a != b and ((a - b) & 0xFFFFFFFF) < 0x80000000


@dataclass
class _Outgoing:
    peer: PeerKey
    kind: int
    version: int
    items: list[Any]
    done: asyncio.Future
    activity: int = 0  # bumped by every request from the receiver
    count_sent: float | None = None  # loop time of the first COUNT, until its answer


@dataclass
class _Incoming:
    peer: PeerKey
    kind: int
    version: int
    count: int
    items: dict[int, Any] = field(default_factory=dict)
    progress: asyncio.Event = field(default_factory=asyncio.Event)
    task: asyncio.Task | None = None
    request_sent: float | None = None  # loop time of a first-try request, until its first item


Delivered = Callable[[PeerKey, int, Any], Any]
"""handler(peer, version, payload): payload is list[Assignment] (queue) or Task (intake)."""


class ListTransfers:
    """Sends and receives lists over one endpoint (both roles at once; one per endpoint).

    window: items requested at a time (≤ 64); retries follow the endpoint's LinkTimings.
    """

    def __init__(self, ep: Endpoint, *, window: int = 32) -> None:
        if not 1 <= window <= MASK_BITS:
            raise ValueError(f"window must be 1..{MASK_BITS}")
        self.ep = ep
        self.window = window
        self._out: dict[tuple[PeerKey, int], _Outgoing] = {}
        self._in: dict[tuple[PeerKey, int], _Incoming] = {}
        self._held: dict[tuple[PeerKey, int], int] = {}
        self._handlers: dict[int, list[Delivered]] = {QUEUE: [], INTAKE: []}
        self._unsubs = [
            ep.subscribe("ACW_LIST_COUNT", self._on_count),
            ep.subscribe("ACW_LIST_REQUEST", self._on_request),
            ep.subscribe("ACW_LIST_ACK", self._on_ack),
            *(ep.subscribe(t, self._on_item) for t in _ITEM_TYPES),
        ]

    def close(self) -> None:
        for u in self._unsubs:
            u()
        for inc in self._in.values():
            if inc.task:
                inc.task.cancel()
        for out in self._out.values():
            if not out.done.done():
                out.done.cancel()

    # ------------------------------------------------------------ sender side

    async def send_queue(self, peer: PeerKey, version: int, entries: Sequence[Assignment]) -> None:
        """Transfer `entries` as queue `version` to `peer` (a companion); returns once the
        companion acknowledged it whole. Raises Superseded, TransferFailed or PeerLost."""
        await self.send_items(peer, QUEUE, version, codec.entries_to_items(entries, QUEUE))

    async def send_intake(self, peer: PeerKey, task: Task, request_id: int | None = None) -> int:
        """Transfer `task` to the GCS `peer`; returns the request id (its version), which the
        GCS echoes in its ACW_INTAKE_RESULT."""
        rid = request_id if request_id is not None else self.ep.acks.next_seq()
        await self.send_items(peer, INTAKE, rid, codec.task_to_items(task))
        return rid

    async def send_items(self, peer: PeerKey, kind: int, version: int, items: list[Any]) -> None:
        ep = self.ep
        version &= 0xFFFFFFFF
        for it in items:
            it.target_system, it.target_component = peer
            it.version = version
            it.list_kind = kind
        old = self._out.get((peer, kind))
        if old and not old.done.done():
            old.done.set_exception(Superseded(f"list version {old.version} superseded by {version}"))
            old.done.exception()  # mark retrieved: the old sender may already be gone
        out = _Outgoing(peer, kind, version, items, asyncio.get_running_loop().create_future())
        self._out[(peer, kind)] = out
        count = mavlink.MAVLink_acw_list_count_message(peer[0], peer[1], kind, version, len(items))
        start = ep.clock.now()
        out.count_sent = asyncio.get_running_loop().time()
        delays = backoff_delays(ep, peer)
        seen = -1
        try:
            while True:
                if seen < 0 or out.activity == seen:  # first COUNT, or the receiver said nothing since the last
                    if seen >= 0:
                        ep.stats.retries += 1
                        out.count_sent = None  # Karn: an answer now may be to either COUNT
                    ep.send(count, peer)
                else:
                    delays = backoff_delays(ep, peer)  # it is working: start the back-off afresh
                seen = out.activity
                try:
                    await asyncio.wait_for(asyncio.shield(out.done), next(delays))
                    return out.done.result()
                except TimeoutError:
                    pass
                if ep.silent_for(peer, start) > ep.timings.loss_timeout:
                    raise PeerLost(f"peer {peer} silent for {ep.timings.loss_timeout:g} s during list transfer")
        finally:
            if self._out.get((peer, kind)) is out:
                del self._out[(peer, kind)]

    def _on_request(self, msg: Any) -> None:
        peer = (msg.get_srcSystem(), msg.get_srcComponent())
        out = self._out.get((peer, msg.list_kind))
        if out is None or out.version != msg.version or out.done.done():
            self.ep.send(mavlink.MAVLink_acw_list_ack_message(
                peer[0], peer[1], msg.list_kind, msg.version, mavlink.ACW_LIST_RESULT_NOT_SERVING), peer)
            return
        out.activity += 1
        if out.count_sent is not None:  # first answer to our first COUNT: one RTT sample
            rtt_of(self.ep, peer).sample(asyncio.get_running_loop().time() - out.count_sent)
            out.count_sent = None
        mask = msg.mask
        for bit in range(MASK_BITS):
            if mask >> bit & 1:
                i = msg.first + bit
                if i < len(out.items):
                    self.ep.send(out.items[i], peer)

    def _on_ack(self, msg: Any) -> None:
        peer = (msg.get_srcSystem(), msg.get_srcComponent())
        inc = self._in.get((peer, msg.list_kind))
        if inc is not None and inc.version == msg.version and msg.result == mavlink.ACW_LIST_RESULT_NOT_SERVING:
            assert inc.task is not None  # set right after the transfer is registered
            inc.task.cancel()  # the sender dropped this version: receive nothing
            return
        out = self._out.get((peer, msg.list_kind))
        if out is None or out.version != msg.version or out.done.done():
            return
        if msg.result == mavlink.ACW_LIST_RESULT_ACCEPTED:
            out.done.set_result(None)
        else:
            name = mavlink.enums["ACW_LIST_RESULT"][msg.result].name if msg.result in mavlink.enums["ACW_LIST_RESULT"] else str(msg.result)
            out.done.set_exception(TransferFailed(msg.result, f"peer {peer} refused list version {msg.version}: {name}"))

    # ------------------------------------------------------------ receiver side

    def on_queue(self, handler: Delivered) -> None:
        """`handler(peer, version, entries)` once per queue received whole (companion side)."""
        self._handlers[QUEUE].append(handler)

    def on_intake(self, handler: Delivered) -> None:
        """`handler(peer, request_id, task)` once per task intake received (GCS side)."""
        self._handlers[INTAKE].append(handler)

    def held_version(self, peer: PeerKey, kind: int = QUEUE) -> int | None:
        """Version of the last list received whole from `peer` (None = none yet)."""
        return self._held.get((peer, kind))

    def forget(self, peer: PeerKey, kind: int = QUEUE) -> None:
        """Forget the version last received whole from `peer`, so its next COUNT starts a
        transfer even with that same version (instead of being ACKed as already held).

        For a receiver that dropped what it held (the companion's emergency protocol empties
        its queue): a sender that restarted may count from 1 again and reuse the version."""
        self._held.pop((peer, kind), None)

    def _on_count(self, msg: Any) -> None:
        peer = (msg.get_srcSystem(), msg.get_srcComponent())
        key = (peer, msg.list_kind)
        if msg.list_kind not in self._handlers:
            return
        cur = self._in.get(key)
        if cur is not None:
            if cur.version == msg.version:
                cur.progress.set()  # the sender is still there: request again now
                return
            if not newer(msg.version, cur.version):
                return  # a stale COUNT while a newer transfer runs
            assert cur.task is not None  # set right after the transfer is registered
            cur.task.cancel()
            del self._in[key]
        elif self._held.get(key) == msg.version:
            self._send_ack(peer, msg.list_kind, msg.version, mavlink.ACW_LIST_RESULT_ACCEPTED)
            return
        inc = _Incoming(peer, msg.list_kind, msg.version, msg.count)
        self._in[key] = inc
        inc.task = self.ep._spawn(self._receive(inc))

    def _on_item(self, msg: Any) -> None:
        peer = (msg.get_srcSystem(), msg.get_srcComponent())
        inc = self._in.get((peer, msg.list_kind))
        if inc is None or inc.version != msg.version or msg.seq >= inc.count or msg.seq in inc.items:
            return
        inc.items[msg.seq] = msg
        if inc.request_sent is not None:  # first item answering a first-try request
            rtt_of(self.ep, peer).sample(asyncio.get_running_loop().time() - inc.request_sent)
            inc.request_sent = None
        inc.progress.set()

    async def _receive(self, inc: _Incoming) -> None:
        ep = self.ep
        key = (inc.peer, inc.kind)
        last_progress = ep.clock.now()
        delays = backoff_delays(ep, inc.peer)
        retrying = False
        loop = asyncio.get_running_loop()
        try:
            while len(inc.items) < inc.count:
                missing = [i for i in range(inc.count) if i not in inc.items]
                first = missing[0]
                mask = 0
                for i in missing[:self.window]:
                    if i - first >= MASK_BITS:
                        break
                    mask |= 1 << (i - first)
                wanted = {i for i in missing[:self.window] if i - first < MASK_BITS}
                inc.request_sent = None if retrying else loop.time()
                ep.send(mavlink.MAVLink_acw_list_request_message(
                    inc.peer[0], inc.peer[1], inc.kind, inc.version, first, mask), inc.peer)
                deadline = loop.time() + next(delays)
                got_any = False
                while not wanted <= inc.items.keys():
                    inc.progress.clear()
                    left = deadline - loop.time()
                    if left <= 0:
                        break
                    try:
                        await asyncio.wait_for(inc.progress.wait(), left)
                        got_any = True
                        # The answer to a request comes as one burst: once items flow, a
                        # short pause means the rest were lost, so ask again soon.
                        deadline = min(deadline, loop.time() + self._gap(inc.peer))
                    except TimeoutError:
                        break
                if got_any or wanted <= inc.items.keys():
                    last_progress = ep.clock.now()
                    delays = backoff_delays(ep, inc.peer)
                    retrying = False
                else:
                    ep.stats.retries += 1
                    retrying = True
                    # Give up only when the sender has been silent too (no items, no COUNT
                    # retries, no beacons) for the loss time-out: it is gone.
                    if ep.silent_for(inc.peer, last_progress) > ep.timings.loss_timeout:
                        log.info("%s: list %s from %s abandoned (%d/%d items)", ep.name, inc.version, inc.peer,
                                 len(inc.items), inc.count)
                        return
            self._finish(inc)
        finally:
            if self._in.get(key) is inc:
                del self._in[key]

    def _gap(self, peer: PeerKey) -> float:
        """How long a pause in a burst of items means the rest were lost (wall s)."""
        t = self.ep.timings
        rto = rtt_of(self.ep, peer).rto(self.ep.clock.wall(t.retry), t.min_wall)
        return max(t.min_wall / 2, min(rto / 2, self.ep.clock.wall(t.retry) / 5))

    def _finish(self, inc: _Incoming) -> None:
        items = [inc.items[i] for i in range(inc.count)]
        try:
            payload: Any = codec.items_to_entries(items) if inc.kind == QUEUE else codec.items_to_task(items)
        except Exception as e:  # noqa: BLE001 - CodecError, or garbage we did not foresee
            log.warning("%s: list %s from %s is invalid: %s", self.ep.name, inc.version, inc.peer, e)
            self._send_ack(inc.peer, inc.kind, inc.version, mavlink.ACW_LIST_RESULT_INVALID)
            return
        self._held[(inc.peer, inc.kind)] = inc.version
        self._send_ack(inc.peer, inc.kind, inc.version, mavlink.ACW_LIST_RESULT_ACCEPTED)
        self.ep._notify(self._handlers[inc.kind], inc.peer, inc.version, payload)

    def _send_ack(self, peer: PeerKey, kind: int, version: int, result: int) -> None:
        self.ep.send(mavlink.MAVLink_acw_list_ack_message(peer[0], peer[1], kind, version, result), peer)
