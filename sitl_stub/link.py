"""One UDP link of one vehicle: PX4's partner locking, signing, and fault injection.

PX4 SITL sends to a fixed address until the first datagram arrives from a peer, then
replies go to that peer (docs/design.md §2). The stub locks only on a datagram that carried a
valid frame (signed, on a signed link) other than SIM_* parameter traffic, so noise from
another port or a passing `acw sitl-ctl` cannot take the link.
Faults (SIM_LINK_CUT, SIM_PKT_LOSS, SIM_LATENCY_MS) act on whole datagrams, both ways.
While a link is cut it still obeys the SIM_* parameter protocol so a cut can be undone
over MAVLink; those replies go only to the requester.
"""

from __future__ import annotations

import asyncio
import logging
import random
import socket
from collections.abc import Callable
from dataclasses import dataclass, field

from pymavlink.dialects.v20 import common as mavlink

from acw.link.signing import Signer, Verdict, Verifier

log = logging.getLogger("acw.sitl")

Addr = tuple[str, int]
DATAGRAM_MAX = 1400  # bytes of queued frames per datagram (under a 1500-byte MTU, as PX4)
Handler = Callable[[object, "Link", Addr, bool], None]


@dataclass
class LinkFault:
    cut: bool = False
    loss: float = 0.0  # probability 0..1
    delay: float = 0.0  # wall seconds


@dataclass
class LinkStats:
    rx_datagrams: int = 0
    rx_frames: int = 0
    rx_bad: int = 0  # garbage, bad CRC, truncated
    rx_rejected: int = 0  # unsigned / bad signature / replayed on a signed link
    rx_dropped: int = 0  # by fault injection
    tx_frames: int = 0
    tx_datagrams: int = 0  # per destination
    tx_dropped: int = 0  # datagrams dropped by fault injection
    errors: int = 0  # handler exceptions (should stay 0)


@dataclass
class Link(asyncio.DatagramProtocol):
    name: str  # "gcs" or "api"
    vehicle: str
    sysid: int
    bind: Addr
    default_dest: Addr
    handler: Handler
    key: bytes | None = None  # signing on (GCS link) when set
    outs: list[Addr] = field(default_factory=list)
    link_id: int = 0
    fault: LinkFault = field(default_factory=LinkFault)
    stats: LinkStats = field(default_factory=LinkStats)
    partner: Addr | None = None
    transport: asyncio.DatagramTransport | None = None
    rng: random.Random = field(default_factory=random.Random)

    def __post_init__(self) -> None:
        self.tx = mavlink.MAVLink(None, srcSystem=self.sysid, srcComponent=1)
        self.rx = mavlink.MAVLink(None, srcSystem=self.sysid, srcComponent=1)
        self.rx.robust_parsing = True
        self.verifier = Verifier(self.key) if self.key else None
        self.signer = Signer(self.key) if self.key else None
        if self.signer:
            self.signer.setup(self.tx, self.link_id)
        self.on_lock: Callable[[Link, Addr], None] | None = None
        self._pending: list[bytes] = []
        self._pending_len = 0

    # ------------------------------------------------------------------ asyncio

    async def open(self) -> None:
        loop = asyncio.get_running_loop()
        await loop.create_datagram_endpoint(lambda: self, local_addr=self.bind)

    def connection_made(self, transport) -> None:  # type: ignore[override]
        self.transport = transport
        sock = transport.get_extra_info("socket")
        if sock is not None:  # room for bursts (a GCS's PARAM_REQUEST_LIST, a fuzzer)
            try:
                sock.setsockopt(socket.SOL_SOCKET, socket.SO_RCVBUF, 1 << 20)
            except OSError:
                pass

    def close(self) -> None:
        if self.transport:
            self.transport.close()
            self.transport = None

    def error_received(self, exc: Exception) -> None:
        # ICMP port unreachable when nobody listens yet: normal for UDP, not an error.
        pass

    # ------------------------------------------------------------------ sending

    def destinations(self) -> list[Addr]:
        first = self.partner or self.default_dest
        return [first] + [o for o in self.outs if o != first]

    def send(self, msg, reply_to: Addr | None = None, bypass: bool = False) -> None:
        """Pack once. Streamed traffic (no reply_to) is queued and leaves with `flush()` at the
        end of the sim step, several frames per datagram as PX4 does on UDP; answers
        (reply_to) leave at once, to the partner (or default), the --out peers and reply_to."""
        if self.transport is None:
            return
        try:
            if self.signer:
                self.signer.stamp(self.tx)
            data = msg.pack(self.tx)
        except Exception:  # a value out of its field's range: a bug, but never a crash
            self.stats.errors += 1
            if self.stats.errors <= 5:
                log.exception("%s/%s: cannot pack %s", self.vehicle, self.name, msg.get_type())
            return
        self.tx.seq = (self.tx.seq + 1) & 0xFF
        self.stats.tx_frames += 1
        if bypass:
            if reply_to:
                self.transport.sendto(data, reply_to)
            return
        if reply_to is None:
            if self._pending_len + len(data) > DATAGRAM_MAX:
                self.flush()
            self._pending.append(data)
            self._pending_len += len(data)
            return
        dests = self.destinations()
        if reply_to not in dests:
            dests.append(reply_to)
        self._emit(data, dests)

    def flush(self) -> None:
        if self._pending:
            data = b"".join(self._pending)
            self._pending.clear()
            self._pending_len = 0
            self._emit(data, self.destinations())

    def _emit(self, data: bytes, dests: list[Addr]) -> None:
        f = self.fault
        for d in dests:
            if f.cut or (f.loss and self.rng.random() < f.loss):
                self.stats.tx_dropped += 1
            elif f.delay > 0:
                asyncio.get_running_loop().call_later(f.delay, self._sendto, data, d)
            elif self.transport is not None:
                self.transport.sendto(data, d)
            self.stats.tx_datagrams += 1

    def _sendto(self, data: bytes, dest: Addr) -> None:
        if self.transport is not None:
            self.transport.sendto(data, dest)

    # ------------------------------------------------------------------ receiving

    def datagram_received(self, data: bytes, addr: Addr) -> None:  # type: ignore[override]
        self.stats.rx_datagrams += 1
        f = self.fault
        if f.cut:
            self._process(data, addr, control_only=True)
            return
        if f.loss and self.rng.random() < f.loss:
            self.stats.rx_dropped += 1
            return
        if f.delay > 0:
            asyncio.get_running_loop().call_later(f.delay, self._process, data, addr, False)
            return
        self._process(data, addr, False)

    def _process(self, data: bytes, addr: Addr, control_only: bool) -> None:
        try:
            msgs = self._parse(data)
        except Exception:  # pymavlink should never raise with robust parsing; be sure
            self.stats.rx_bad += 1
            return
        accepted = False
        for m in msgs:
            if m.get_msgId() < 0 or m.get_type() in ("BAD_DATA", "UNKNOWN"):
                self.stats.rx_bad += 1
                continue
            if self.verifier is not None and self.verifier.check_msg(m) is not Verdict.OK:
                self.stats.rx_rejected += 1
                continue
            self.stats.rx_frames += 1
            if control_only and not is_control(m):
                self.stats.rx_dropped += 1
                continue
            # SIM_* parameter traffic (acw sitl-ctl) never locks the partner: the control
            # tool's throw-away port must not take the GCS's telemetry.
            accepted = accepted or not is_control(m)
            try:
                self.handler(m, self, addr, control_only)
            except Exception:
                self.stats.errors += 1
                log.exception("%s/%s: error handling %s", self.vehicle, self.name, m.get_type())
        if accepted and not control_only and self.partner is None and addr not in self.outs:
            self.partner = addr  # PX4 partner locking
            if self.on_lock:
                self.on_lock(self, addr)

    def _parse(self, data: bytes) -> list:
        # Each datagram is parsed on its own: a truncated frame must not swallow the next one.
        p = self.rx
        p.buf = bytearray()
        p.buf_index = 0
        p.expected_length = mavlink.HEADER_LEN_V1 + 2
        return p.parse_buffer(data) or []


def is_control(msg) -> bool:
    """The fault-injection control channel: SIM_* parameter reads and writes."""
    t = msg.get_type()
    if t not in ("PARAM_SET", "PARAM_REQUEST_READ"):
        return False
    pid = msg.param_id
    if isinstance(pid, bytes):
        pid = pid.decode("ascii", "replace")
    return str(pid).startswith("SIM_")
