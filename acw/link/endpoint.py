"""An asyncio MAVLink endpoint on one UDP socket, serving many peers (docs/design.md §1).

Server mode (the GCS port): frames from every vehicle's autopilot and companion arrive on
one socket. Each peer is keyed by (sysid, compid) and remembers the address its last
authentic frame came from, so replies go to the right peer (pymavlink's mavutil only
remembers the last sender) and a peer that restarts on another port is followed.

Client mode (companions, tools): one fixed remote address; every frame goes there.

Incoming frames: parsed with pymavlink (robust parsing, reset at each datagram, so garbage
never raises and never leaks into the next datagram), signature-checked (signing.Verifier),
filtered by target, deduplicated and acknowledged when they are acknowledged messages
(reliable.AckTracker), written to the .tlog, then given to the subscribers of their type.
Nothing a peer sends can raise out of the endpoint; every refusal is counted in `stats`.

Timing is sim time (acw.simclock.SimClock) so `--speedup` shortens beacons and time-outs.
"""

from __future__ import annotations

import asyncio
import inspect
import logging
import os
import random
import socket
from collections.abc import Awaitable, Callable, Iterable
from typing import Any

from acw.dialect import ID_RANGE, mavlink
from acw.link.peer import Address, Peer, PeerKey, UnknownPeer
from acw.link.reliable import AckTracker
from acw.link.signing import Signer, Verdict, Verifier
from acw.link.stats import LinkStats
from acw.link.timings import LinkTimings
from acw.link.tlog import TlogWriter
from acw.simclock import SimClock

log = logging.getLogger(__name__)

Handler = Callable[[Any], Any]  # called with the message; may return an awaitable

# Conventions of the acw system (docs/protocol.md, "Identities").
GCS_SYSID, GCS_COMPID = 255, 190  # MAV_COMP_ID_MISSIONPLANNER
COMPANION_COMPID = 191  # MAV_COMP_ID_ONBOARD_COMPUTER; sysid = the vehicle's sysid
AUTOPILOT_COMPID = 1
RECEIVE_BUFFER = 1 << 20  # bytes asked for the socket (the kernel caps it at net.core.rmem_max)
TOOL_SYSID = 250  # operator tools (acw task, acw status, dashboard): a compid of their own each


class Endpoint:
    """One UDP socket speaking the acw dialect. Create with `await Endpoint.server(...)` or
    `await Endpoint.client(...)`; close with `await ep.close()` (or `async with`)."""

    def __init__(self, *, sysid: int, compid: int, signing_key: bytes | None,
                 clock: SimClock | None = None, timings: LinkTimings | None = None,
                 tlog: str | os.PathLike[str] | None = None, accept_unsigned: Callable[[int, int, int], bool] | None = None,
                 name: str = "") -> None:
        """`signing_key=None` means insecure (send unsigned, accept unsigned).
        `accept_unsigned(sysid, compid, msgid)` may let some unsigned frames in while signing is on
        (e.g. a stock PX4's telemetry, compid 1); by default none are."""
        self.sysid, self.compid = sysid, compid
        self.name = name or f"{sysid}/{compid}"
        self.clock = clock or SimClock()
        self.timings = timings or LinkTimings()
        self.stats = LinkStats()
        self.peers: dict[PeerKey, Peer] = {}
        self.remote: Address | None = None  # client mode
        self.signing = signing_key is not None
        self._signer = Signer(signing_key) if signing_key else None
        self._verifier = Verifier(signing_key) if signing_key else None
        self._accept_unsigned = accept_unsigned
        self._tlog = TlogWriter(tlog) if tlog else None
        self._transport: asyncio.DatagramTransport | None = None
        self._parser = mavlink.MAVLink(None)
        self._parser.robust_parsing = True
        self._client_packer: Any = None
        self._handlers: dict[str | None, list[Handler]] = {}
        self._waiters: list[tuple[str | None, Callable[[Any], bool] | None, asyncio.Future]] = []
        self._lost_handlers: list[Callable[[Peer], Any]] = []
        self._found_handlers: list[Callable[[Peer], Any]] = []
        self._tasks: set[asyncio.Task] = set()
        self._next_link_id = 1
        self.closed = False
        # Round-trip estimators by peer key (reliable.RttEstimator), used for retry intervals.
        self.rtt: dict[Any, Any] = {}
        self.acks = AckTracker(self)

    # ------------------------------------------------------------ construction

    @classmethod
    async def server(cls, bind: Address = ("0.0.0.0", 14550), **kw: Any) -> Endpoint:
        """Listen on `bind`; send to each peer where its frames come from."""
        ep = cls(**kw)
        await ep._open(local_addr=bind)
        return ep

    @classmethod
    async def client(cls, remote: Address, bind: Address = ("0.0.0.0", 0), **kw: Any) -> Endpoint:
        """Send everything to `remote` (e.g. the GCS at 127.0.0.1:14550) from `bind`."""
        ep = cls(**kw)
        ep.remote = (remote[0], int(remote[1]))
        ep._client_packer = ep._new_packer(0)
        await ep._open(local_addr=bind)
        return ep

    async def _open(self, local_addr: Address) -> None:
        loop = asyncio.get_running_loop()
        self._transport, _ = await loop.create_datagram_endpoint(lambda: _Protocol(self), local_addr=local_addr)
        sock = self._transport.get_extra_info("socket")
        try:  # room for bursts (a queue transfer, 20 vehicles' telemetry) while the loop is busy
            sock.setsockopt(socket.SOL_SOCKET, socket.SO_RCVBUF, RECEIVE_BUFFER)
        except (OSError, AttributeError):
            pass
        self._spawn(self._watchdog())

    @property
    def local_address(self) -> Address:
        """(host, port) actually bound (port 0 → the ephemeral port chosen)."""
        assert self._transport is not None
        return self._transport.get_extra_info("sockname")[:2]

    async def __aenter__(self) -> Endpoint:
        return self

    async def __aexit__(self, *exc: Any) -> None:
        await self.close()

    async def close(self) -> None:
        if self.closed:
            return
        self.closed = True
        me = asyncio.current_task()  # close() may be called from a handler's task
        tasks = [t for t in self._tasks if t is not me]
        for t in tasks:
            t.cancel()
        if tasks:
            await asyncio.gather(*tasks, return_exceptions=True)
        for _, _, fut in self._waiters:
            if not fut.done():
                fut.cancel()
        self._waiters.clear()
        self.acks.close()
        if self._transport:
            self._transport.close()
        if self._tlog:
            self._tlog.close()

    # ------------------------------------------------------------ sending

    def _new_packer(self, link_id: int) -> Any:
        mav = mavlink.MAVLink(None, srcSystem=self.sysid, srcComponent=self.compid)
        if self._signer:
            self._signer.setup(mav, link_id)
        mav.seq = random.randrange(256)
        return mav

    def send(self, msg: Any, peer: PeerKey | None = None) -> None:
        """Send `msg` to `peer` (server mode: required; client mode: ignored, goes to the remote)."""
        if self.remote is not None:
            self._send_with(self._client_packer, msg, self.remote)
            return
        if peer is None:
            raise UnknownPeer("server endpoints need the peer to send to")
        p = self.peers.get(peer)
        if p is None:
            raise UnknownPeer(f"no peer {peer} heard yet")
        self._send_with(p.packer, msg, p.address)

    def send_to(self, msg: Any, address: Address) -> None:
        """Send to an address no frame has come from yet (e.g. a vehicle's known port)."""
        self._send_with(self._client_packer or self._new_packer(0), msg, address)

    def broadcast(self, msg: Any, compid: int | None = None, alive_only: bool = True) -> int:
        """Send `msg` to every known peer (with `compid`, if given); returns how many."""
        n = 0
        for key, p in list(self.peers.items()):
            if (compid is None or key[1] == compid) and (p.alive or not alive_only):
                self._send_with(p.packer, msg, p.address)
                n += 1
        return n

    def _send_with(self, packer: Any, msg: Any, address: Address) -> None:
        if self.closed or self._transport is None:
            return
        if self._signer:
            self._signer.stamp(packer)
        buf = msg.pack(packer)
        packer.seq = (packer.seq + 1) % 256
        self._transport.sendto(buf, address)
        self.stats.frames_out += 1
        self.stats.bytes_out += len(buf)
        if self._tlog:
            self._tlog.write(buf)

    async def send_acked(self, msg: Any, peer: PeerKey | None = None, timeout: float | None = None) -> None:
        """Send an acknowledged message (one with `ack_seq`) and retry with back-off until the
        peer's ACW_ACK arrives. Raises PeerLost if the peer is silent for the loss time-out,
        TimeoutError after `timeout` sim seconds if given."""
        await self.acks.send(msg, peer, timeout=timeout)

    # ------------------------------------------------------------ receiving

    def subscribe(self, msg_type: str | None, handler: Handler) -> Callable[[], None]:
        """Call `handler(msg)` for every accepted message of `msg_type` (e.g. "ACW_TASK_RESULT";
        None = every message). Coroutine handlers run as tasks. Returns an unsubscribe function."""
        self._handlers.setdefault(msg_type, []).append(handler)

        def unsubscribe() -> None:
            try:
                self._handlers.get(msg_type, []).remove(handler)
            except ValueError:
                pass

        return unsubscribe

    def expect(self, msg_type: str | None, predicate: Callable[[Any], bool] | None = None) -> asyncio.Future:
        """A future resolved with the next accepted message of `msg_type` matching `predicate`.
        Create it *before* sending the request it answers, then await it."""
        fut = asyncio.get_running_loop().create_future()
        self._waiters.append((msg_type, predicate, fut))
        return fut

    async def wait_for(self, msg_type: str | None, predicate: Callable[[Any], bool] | None = None,
                       timeout: float | None = None) -> Any:
        """Await the next matching message; TimeoutError after `timeout` sim seconds."""
        fut = self.expect(msg_type, predicate)
        try:
            return await asyncio.wait_for(fut, None if timeout is None else self.clock.wall(timeout))
        finally:
            if not fut.done():
                fut.cancel()
            self._waiters = [w for w in self._waiters if w[2] is not fut]

    def on_peer_lost(self, handler: Callable[[Peer], Any]) -> None:
        """`handler(peer)` when a peer has been silent for the loss time-out."""
        self._lost_handlers.append(handler)

    def on_peer_found(self, handler: Callable[[Peer], Any]) -> None:
        """`handler(peer)` when a peer is heard for the first time or again after being lost."""
        self._found_handlers.append(handler)

    def peer(self, key: PeerKey) -> Peer | None:
        return self.peers.get(key)

    def is_alive(self, key: PeerKey) -> bool:
        p = self.peers.get(key)
        return bool(p and p.alive)

    def silent_for(self, key: PeerKey, since: float) -> float:
        """Sim seconds since the later of `since` and the last frame from `key`."""
        p = self.peers.get(key)
        last = max(since, p.last_seen) if p else since
        return self.clock.now() - last

    # ------------------------------------------------------------ periodic work

    def every(self, period: float, fn: Callable[[], Any]) -> asyncio.Task:
        """Call `fn()` every `period` sim seconds (beacons) until the endpoint closes; a failing
        call is logged and counted, never stops the loop."""

        async def loop() -> None:
            while True:
                try:
                    r = fn()
                    if inspect.isawaitable(r):
                        await r
                except asyncio.CancelledError:
                    raise
                except Exception:  # noqa: BLE001
                    self.stats.handler_errors += 1
                    log.exception("%s: periodic call failed", self.name)
                await self.clock.sleep(period)

        return self._spawn(loop())

    def _spawn(self, coro: Awaitable[Any]) -> asyncio.Task:
        task = asyncio.ensure_future(coro)
        self._tasks.add(task)
        task.add_done_callback(self._tasks.discard)
        return task

    async def _watchdog(self) -> None:
        period = max(self.timings.loss_timeout / 10, 0.05)
        while True:
            await self.clock.sleep(period)
            now = self.clock.now()
            for p in list(self.peers.values()):
                if p.alive and now - p.last_seen > self.timings.loss_timeout:
                    p.alive = False
                    self.stats.peers_lost += 1
                    log.info("%s: peer %s lost (silent %.1f s)", self.name, p.key, now - p.last_seen)
                    self._notify(self._lost_handlers, p)

    def _notify(self, handlers: Iterable[Callable[..., Any]], *args: Any) -> None:
        """Call each handler with `args`; coroutines become tasks; errors are counted, not raised."""
        for h in list(handlers):
            try:
                r = h(*args)
                if inspect.isawaitable(r):
                    self._spawn(self._guard(r))
            except Exception:  # noqa: BLE001 - a subscriber's bug must not break the link
                self.stats.handler_errors += 1
                log.exception("%s: handler failed", self.name)

    async def _guard(self, aw: Awaitable[Any]) -> None:
        try:
            await aw
        except asyncio.CancelledError:
            raise
        except Exception:  # noqa: BLE001
            self.stats.handler_errors += 1
            log.exception("%s: handler failed", self.name)

    # ------------------------------------------------------------ the receive path

    def _datagram(self, data: bytes, addr: Address) -> None:
        try:
            self._receive(data, addr[:2])
        except Exception:  # noqa: BLE001 - never let a datagram kill the protocol
            self.stats.internal_errors += 1
            log.exception("%s: error handling a datagram from %s", self.name, addr)

    def _receive(self, data: bytes, addr: Address) -> None:
        self.stats.datagrams_in += 1
        self.stats.bytes_in += len(data)
        p = self._parser
        p.buf = bytearray()
        p.buf_index = 0
        p.expected_length = mavlink.HEADER_LEN_V1 + 2
        p.have_prefix_error = False
        try:
            msgs = p.parse_buffer(data) or []
        except Exception:  # noqa: BLE001 - pymavlink raising on some garbage
            self.stats.bad_frames += 1
            return
        for msg in msgs:
            self._frame(msg, addr)

    def _frame(self, msg: Any, addr: Address) -> None:
        mtype = msg.get_type()
        if mtype == "BAD_DATA":
            self.stats.bad_frames += 1
            return
        if isinstance(msg, mavlink.MAVLink_unknown):
            self.stats.unknown_msgid += 1
            return
        sysid, compid = msg.get_srcSystem(), msg.get_srcComponent()
        raw = msg.get_msgbuf()
        if self._verifier:
            verdict = self._verifier.check(raw, sysid, compid)
            if verdict is not Verdict.OK:
                if verdict is Verdict.UNSIGNED and self._accept_unsigned and self._accept_unsigned(sysid, compid, msg.get_msgId()):
                    pass
                else:
                    if verdict is Verdict.UNSIGNED:
                        self.stats.unsigned += 1
                    elif verdict is Verdict.BAD_SIGNATURE:
                        self.stats.bad_signature += 1
                    else:
                        self.stats.replayed += 1
                    return
        self._touch_peer((sysid, compid), addr)
        if self._tlog:
            self._tlog.write(raw)
        if msg.get_msgId() in ID_RANGE and not self._for_us(msg):
            self.stats.not_for_us += 1
            return
        if not self.acks.incoming(msg):
            return  # a duplicate of an acknowledged message (acknowledged again)
        self.stats.frames_in += 1
        self._dispatch(msg, mtype)
        self.acks.acknowledge(msg)  # after the handlers: what they stored is stored

    def _for_us(self, msg: Any) -> bool:
        ts = getattr(msg, "target_system", 0)
        tc = getattr(msg, "target_component", 0)
        return ts in (0, self.sysid) and tc in (0, self.compid)

    def _touch_peer(self, key: PeerKey, addr: Address) -> None:
        now = self.clock.now()
        p = self.peers.get(key)
        if p is None:
            link_id = self._next_link_id
            self._next_link_id = (self._next_link_id % 255) + 1
            p = self.peers[key] = Peer(key, addr, now, now, link_id, self._new_packer(link_id))
            self._notify(self._found_handlers, p)
            return
        p.last_seen = now
        if p.address != addr:
            log.info("%s: peer %s moved %s -> %s", self.name, key, p.address, addr)
            p.address = addr
            self.stats.address_changes += 1
        if not p.alive:
            p.alive = True
            self._notify(self._found_handlers, p)

    def _dispatch(self, msg: Any, mtype: str) -> None:
        if self._waiters:
            keep = []
            for w in self._waiters:
                wtype, pred, fut = w
                if fut.done():
                    continue
                if wtype is None or wtype == mtype:
                    try:
                        ok = pred is None or pred(msg)
                    except Exception:  # noqa: BLE001
                        self.stats.handler_errors += 1
                        ok = False
                    if ok:
                        fut.set_result(msg)
                        continue
                keep.append(w)
            self._waiters = keep
        for key in (mtype, None):
            hs = self._handlers.get(key)
            if hs:
                self._notify(hs, msg)


class _Protocol(asyncio.DatagramProtocol):
    def __init__(self, ep: Endpoint) -> None:
        self.ep = ep

    def datagram_received(self, data: bytes, addr: Any) -> None:
        self.ep._datagram(data, addr)

    def error_received(self, exc: Exception) -> None:  # e.g. ICMP port unreachable on loopback
        log.debug("%s: socket error %s", self.ep.name, exc)
