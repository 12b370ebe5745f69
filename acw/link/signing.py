"""MAVLink 2 message signing: stamping outgoing frames and checking incoming ones.

Outgoing frames are signed by pymavlink itself (`MAVLink.signing`); `Signer` only keeps
the 48-bit timestamp (10 µs ticks since 2015-01-01, as the MAVLink spec says) monotonic
across all the links of an endpoint, so a restarted process still signs newer than before.

Incoming frames are checked here, not by pymavlink, because pymavlink records a stream's
timestamp *before* checking the signature: one forged frame with a far-future timestamp
would then lock the real sender out. `Verifier` checks the signature first and only then
the timestamp, and says why a frame was refused (and counts its verdicts, for processes
like the SITL stub that report them without an endpoint's statistics).
"""

from __future__ import annotations

import hashlib
import hmac
import time
from enum import Enum

MAVLINK_V2_MARKER = 0xFD
IFLAG_SIGNED = 0x01
SIGNATURE_LEN = 13  # link id (1) + timestamp (6) + signature (6)
_EPOCH_2015 = 1420070400.0
TICKS_PER_SECOND = 100_000
# A stream never seen before is accepted only if its timestamp is at most this old (the
# spec's one minute): replays of frames captured earlier are refused even after a restart.
NEW_STREAM_WINDOW = 60 * TICKS_PER_SECOND


def now_ticks() -> int:
    """The signing clock: 10 µs units since 2015-01-01 00:00 UTC."""
    return int((time.time() - _EPOCH_2015) * TICKS_PER_SECOND)


class Signer:
    """Configures pymavlink packers to sign with `key`, timestamps monotonic across links."""

    def __init__(self, key: bytes) -> None:
        if len(key) != 32:
            raise ValueError("a MAVLink signing key is 32 bytes")
        self.key = key
        self._last = 0

    def setup(self, mav, link_id: int) -> None:
        """Make packer `mav` (a pymavlink MAVLink object) sign its frames on `link_id`.

        Also stamped once: pymavlink starts at timestamp 0, which receivers refuse as a stale
        new stream, and a packer that is never stamped again still counts up from now."""
        mav.signing.secret_key = self.key
        mav.signing.sign_outgoing = True
        mav.signing.link_id = link_id & 0xFF
        self.stamp(mav)

    def stamp(self, mav) -> None:
        """Call right before packing a frame with `mav`."""
        # pymavlink adds 1 per frame it signs: never go below where it got to.
        ts = max(self._last + 1, now_ticks(), mav.signing.timestamp)
        mav.signing.timestamp = ts
        self._last = ts


class Verdict(Enum):
    OK = "ok"
    UNSIGNED = "unsigned"
    BAD_SIGNATURE = "bad_signature"
    REPLAY = "replay"


class Verifier:
    """Checks signatures and refuses replays, per stream (link id, sysid, compid)."""

    def __init__(self, key: bytes) -> None:
        self.key = key
        self.streams: dict[tuple[int, int, int], int] = {}
        self.counts: dict[Verdict, int] = dict.fromkeys(Verdict, 0)

    def check(self, frame: bytes | bytearray, sysid: int, compid: int) -> Verdict:
        """The verdict on one whole frame from (sysid, compid), counted in `counts`."""
        verdict = self._check(frame, sysid, compid)
        self.counts[verdict] += 1
        return verdict

    def check_msg(self, msg) -> Verdict:
        """`check` for a message pymavlink parsed (its raw frame and its sender)."""
        return self.check(msg.get_msgbuf(), msg.get_srcSystem(), msg.get_srcComponent())

    def _check(self, frame: bytes | bytearray, sysid: int, compid: int) -> Verdict:
        if len(frame) < 12 + SIGNATURE_LEN or frame[0] != MAVLINK_V2_MARKER or not frame[2] & IFLAG_SIGNED:
            return Verdict.UNSIGNED
        expected = hashlib.sha256(self.key + bytes(frame[:-6])).digest()[:6]
        if not hmac.compare_digest(expected, bytes(frame[-6:])):
            return Verdict.BAD_SIGNATURE
        link_id = frame[-13]
        ts = int.from_bytes(frame[-12:-6], "little")
        stream = (link_id, sysid, compid)
        last = self.streams.get(stream)
        if last is not None:
            if ts <= last:
                return Verdict.REPLAY
        elif ts + NEW_STREAM_WINDOW < now_ticks():
            return Verdict.REPLAY
        self.streams[stream] = ts
        return Verdict.OK
