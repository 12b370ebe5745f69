"""MAVLink 2 signing on the GCS link (DESIGN §3: unsigned, forged, replayed frames dropped).

Outgoing frames are signed by pymavlink (`MAVLink.signing`). Incoming frames are checked
here rather than by pymavlink, because pymavlink records a stream's timestamp *before*
checking the signature: one forged frame with a huge timestamp would then make every
genuine frame look replayed. Here the signature is verified first, then the timestamp.
"""

from __future__ import annotations

import hashlib
import hmac
import time

SIGNED_FLAG = 0x01
SIGNATURE_LEN = 13
EPOCH_2015 = 1420070400  # MAVLink signing timestamps count 10 µs units since 2015-01-01
NEW_STREAM_SLACK = 60 * 100_000  # a new stream may start up to one minute behind us


def now_timestamp() -> int:
    return int((time.time() - EPOCH_2015) * 100_000)


class Verifier:
    """Checks signed MAVLink 2 frames against one key, with per-stream replay protection."""

    def __init__(self, key: bytes) -> None:
        self.key = key
        self.streams: dict[tuple[int, int, int], int] = {}
        self.timestamp = now_timestamp()
        self.counts = {"ok": 0, "unsigned": 0, "badsig": 0, "replay": 0}

    def check(self, frame: bytes | bytearray) -> str:
        """'ok', 'unsigned', 'badsig' or 'replay' for one whole frame (counted)."""
        verdict = self._check(bytes(frame))
        self.counts[verdict] += 1
        return verdict

    def _check(self, frame: bytes) -> str:
        if len(frame) < 12 + SIGNATURE_LEN or frame[0] != 0xFD or not frame[2] & SIGNED_FLAG:
            return "unsigned"
        digest = hashlib.sha256(self.key + frame[:-6]).digest()[:6]
        if not hmac.compare_digest(digest, frame[-6:]):
            return "badsig"
        link_id = frame[-13]
        stamp = int.from_bytes(frame[-12:-6], "little")
        stream = (link_id, frame[5], frame[6])
        last = self.streams.get(stream)
        self.timestamp = max(self.timestamp, now_timestamp())
        if last is not None:
            if stamp <= last:
                return "replay"
        elif stamp + NEW_STREAM_SLACK < self.timestamp:
            return "replay"
        self.streams[stream] = stamp
        return "ok"


def setup_outgoing(mav, key: bytes, link_id: int) -> None:
    """Make a pymavlink MAVLink object sign what it packs."""
    mav.signing.secret_key = key
    mav.signing.link_id = link_id & 0xFF
    mav.signing.timestamp = now_timestamp()
    mav.signing.sign_outgoing = True


def refresh_outgoing(mav) -> None:
    """Keep the outgoing timestamp near the wall clock (receivers reject stale new streams)."""
    if mav.signing.sign_outgoing:
        mav.signing.timestamp = max(mav.signing.timestamp, now_timestamp())
