"""Acknowledged messages: retry with back-off until ACW_ACK, and recognise duplicates.

Every message of the dialect with an `ack_seq` field (task result, battery-enough change,
intake result, task cancel, permission request/grant, mission over) is acknowledged:

    sender                                   receiver
      │── ACW_TASK_RESULT ack_seq=n ─────────►│ new (src, msgid, n): dispatch, then ACK
      │◄──────────────── ACW_ACK msgid, n ────│
      │   (no ACK after retry s: re-send, interval × backoff up to retry_max)
      │── ACW_TASK_RESULT ack_seq=n ─────────►│ seen before: ACK again, do not dispatch
      │   (peer silent for the loss time-out: PeerLost)

Sequence numbers start at a random 32-bit value per process, so a restarted sender is not
mistaken for duplicates of its previous life; each receiver remembers the last 1024
(msgid, seq) per peer.
"""

from __future__ import annotations

import asyncio
import random
from collections import OrderedDict
from collections.abc import Iterator
from typing import Any, Protocol

from acw.dialect import mavlink
from acw.link.peer import Address, Peer, PeerKey, PeerLost
from acw.link.stats import LinkStats
from acw.link.timings import LinkTimings
from acw.simclock import SimClock

ACKED_MESSAGE_IDS: frozenset[int] = frozenset(
    msgid for msgid, cls in mavlink.mavlink_map.items() if "ack_seq" in cls.fieldnames and cls.msgname != "ACW_ACK"
)
"""Ids of the messages that are acknowledged (every dialect message with ack_seq)."""

DEDUP_WINDOW = 1024


class AckLink(Protocol):
    """What acknowledged messages need of their endpoint (acw.link.endpoint.Endpoint is one):
    its clock and timings, counters, peers, per-peer round-trip estimators, and sending."""

    clock: SimClock
    timings: LinkTimings
    stats: LinkStats
    peers: dict[PeerKey, Peer]
    remote: Address | None
    rtt: dict[Any, Any]  # peer key (or ("remote",)) → RttEstimator

    def send(self, msg: Any, peer: PeerKey | None = None) -> None: ...

    def silent_for(self, key: PeerKey, since: float) -> float: ...


class RttEstimator:
    """Smoothed round-trip time to one peer (RFC 6298), in wall seconds.

    Retry intervals start at srtt + 4·rttvar instead of the configured `retry`, so a fast
    link (loopback, Wi-Fi) repairs a loss in milliseconds; `retry` (sim seconds) stays the
    upper bound, `min_wall` the lower one. Samples come only from exchanges answered on
    their first try (Karn's rule), so retries never shrink the estimate.
    """

    def __init__(self) -> None:
        self.srtt: float | None = None
        self.rttvar = 0.0
        self.samples = 0

    def sample(self, rtt: float) -> None:
        if rtt < 0:
            return
        self.samples += 1
        if self.srtt is None:
            self.srtt, self.rttvar = rtt, rtt / 2
        else:
            self.rttvar = 0.75 * self.rttvar + 0.25 * abs(self.srtt - rtt)
            self.srtt = 0.875 * self.srtt + 0.125 * rtt

    def rto(self, ceiling: float, floor: float) -> float:
        if self.srtt is None:
            return max(ceiling, floor)
        return max(floor, min(ceiling, self.srtt + 4 * self.rttvar))


def rtt_of(ep: AckLink, peer: PeerKey | None) -> RttEstimator:
    """The estimator for `peer` (client endpoints: the remote's), created on first use."""
    key = peer if peer is not None else ("remote",)
    est = ep.rtt.get(key)
    if est is None:
        est = ep.rtt[key] = RttEstimator()
    return est


FLAT_TRIES = 3  # tries at the base interval before backing off: random loss is not congestion


def backoff_delays(ep: AckLink, peer: PeerKey | None = None) -> Iterator[float]:
    """Wall-second retry intervals: the peer's RTO (at most `retry`) for the first
    FLAT_TRIES tries, then ×backoff after each unanswered one, capped at `retry_max`
    (sim seconds), never under `min_wall`."""
    t = ep.timings
    interval = rtt_of(ep, peer).rto(ep.clock.wall(t.retry), t.min_wall)
    cap = max(ep.clock.wall(t.retry_max), t.min_wall)
    for _ in range(FLAT_TRIES - 1):
        yield interval
    while True:
        yield interval
        interval = min(interval * t.backoff, cap)


class AckTracker:
    """Both halves of acknowledged messages for one endpoint (created by the Endpoint)."""

    def __init__(self, ep: AckLink) -> None:
        self.ep = ep
        self._seq = random.getrandbits(32)
        self._pending: dict[tuple[int, int], asyncio.Future] = {}  # (msgid, seq) → ACK future
        self._seen: dict[PeerKey, OrderedDict[tuple[int, int], None]] = {}

    def next_seq(self) -> int:
        self._seq = (self._seq + 1) & 0xFFFFFFFF
        return self._seq

    async def send(self, msg: Any, peer: PeerKey | None, timeout: float | None = None) -> None:
        ep = self.ep
        msgid = msg.get_msgId() if hasattr(msg, "get_msgId") else msg.id
        if msgid not in ACKED_MESSAGE_IDS:
            raise ValueError(f"{msg.get_type()} is not an acknowledged message")
        msg.ack_seq = self.next_seq()
        if peer is not None:
            msg.target_system, msg.target_component = peer
        key = (msgid, msg.ack_seq)
        fut = asyncio.get_running_loop().create_future()
        self._pending[key] = fut
        start = ep.clock.now()
        delays = backoff_delays(ep, peer)
        tries = 0
        loop = asyncio.get_running_loop()
        try:
            while True:
                if tries:
                    ep.stats.retries += 1
                tries += 1
                sent = loop.time()
                ep.send(msg, peer)
                try:
                    await asyncio.wait_for(asyncio.shield(fut), next(delays))
                    if tries == 1:
                        rtt_of(ep, peer).sample(loop.time() - sent)
                    return
                except TimeoutError:
                    pass
                if timeout is not None and ep.clock.now() - start > timeout:
                    raise TimeoutError(f"no ACW_ACK for {msg.get_type()} after {timeout:g} s")
                if peer is not None and ep.silent_for(peer, start) > ep.timings.loss_timeout:
                    raise PeerLost(f"peer {peer} silent for {ep.timings.loss_timeout:g} s, "
                                   f"{msg.get_type()} not acknowledged")
                heard = max([start, *(p.last_seen for p in ep.peers.values())])
                if peer is None and ep.clock.now() - heard > ep.timings.loss_timeout:
                    raise PeerLost(f"no answer from {ep.remote} for {ep.timings.loss_timeout:g} s")
        finally:
            self._pending.pop(key, None)
            if not fut.done():
                fut.cancel()

    def incoming(self, msg: Any) -> bool:
        """Handle the acknowledgement side of an incoming message; False = do not dispatch it.
        A new acknowledged message is acknowledged only after its dispatch (`acknowledge`):
        what the handler stores is stored before the sender hears it was received. A
        duplicate is acknowledged again at once (it was handled), and not dispatched."""
        msgid = msg.get_msgId()
        if msgid == mavlink.MAVLINK_MSG_ID_ACW_ACK:
            fut = self._pending.get((msg.acked_msgid, msg.ack_seq))
            if fut is not None and not fut.done():
                fut.set_result(None)
            return True  # also visible to subscribers (benchmarks, dashboards)
        if msgid not in ACKED_MESSAGE_IDS:
            return True
        src = (msg.get_srcSystem(), msg.get_srcComponent())
        seen = self._seen.setdefault(src, OrderedDict())
        key = (msgid, msg.ack_seq)
        if key in seen:
            self.ep.stats.duplicates += 1
            self.acknowledge(msg)
            return False
        seen[key] = None
        if len(seen) > DEDUP_WINDOW:
            seen.popitem(last=False)
        return True

    def acknowledge(self, msg: Any) -> None:
        """Send the ACW_ACK of an acknowledged message (after its dispatch); nothing for others."""
        msgid = msg.get_msgId()
        if msgid not in ACKED_MESSAGE_IDS:
            return
        src = (msg.get_srcSystem(), msg.get_srcComponent())
        self.ep.send(mavlink.MAVLink_acw_ack_message(src[0], src[1], msgid, msg.ack_seq), src)

    def close(self) -> None:
        for fut in self._pending.values():
            if not fut.done():
                fut.cancel()
        self._pending.clear()
