"""Per-link message intervals, in sim seconds (docs/design.md §2 streams, §7 sim time).

Each link has its own table so SET_MESSAGE_INTERVAL from MAVSDK on the API link does
not change what the GCS gets, as with PX4's per-instance streams.
"""

from __future__ import annotations

from pymavlink.dialects.v20 import common as mavlink

M = mavlink
DEFAULT_INTERVALS: dict[int, float] = {
    M.MAVLINK_MSG_ID_HEARTBEAT: 1.0,
    M.MAVLINK_MSG_ID_SYS_STATUS: 1.0,
    M.MAVLINK_MSG_ID_BATTERY_STATUS: 1.0,
    M.MAVLINK_MSG_ID_EXTENDED_SYS_STATE: 1.0,
    M.MAVLINK_MSG_ID_GLOBAL_POSITION_INT: 0.2,
    M.MAVLINK_MSG_ID_LOCAL_POSITION_NED: 0.2,
    M.MAVLINK_MSG_ID_ATTITUDE: 0.2,
    M.MAVLINK_MSG_ID_GPS_RAW_INT: 1.0,
    M.MAVLINK_MSG_ID_HOME_POSITION: 2.0,
    M.MAVLINK_MSG_ID_VFR_HUD: 1.0,
    M.MAVLINK_MSG_ID_GPS_GLOBAL_ORIGIN: 10.0,
}
# Messages a client may switch on with SET_MESSAGE_INTERVAL although off by default.
OPTIONAL = {M.MAVLINK_MSG_ID_AUTOPILOT_VERSION}
MIN_INTERVAL = 0.02  # 50 Hz sim: the physics rate


class Streams:
    def __init__(self, start: float = 0.0, phase: float = 0.0) -> None:
        self.interval = dict(DEFAULT_INTERVALS)
        # Vehicles start their streams at different phases so 100 heartbeats are not one burst.
        self.next_due = {mid: start + phase * iv for mid, iv in self.interval.items()}
        self._next_any = min(self.next_due.values())  # cheap "nothing due" test every step

    def supports(self, msgid: int) -> bool:
        return msgid in DEFAULT_INTERVALS or msgid in OPTIONAL

    def set_interval(self, msgid: int, interval_us: float, now: float) -> bool:
        """MAV_CMD_SET_MESSAGE_INTERVAL semantics: -1 off, 0 default, else µs."""
        if not self.supports(msgid):
            return False
        if interval_us < 0:
            self.interval.pop(msgid, None)
            self.next_due.pop(msgid, None)
            return True
        iv = DEFAULT_INTERVALS.get(msgid, 1.0) if interval_us == 0 else max(MIN_INTERVAL, interval_us / 1e6)
        self.interval[msgid] = iv
        self.next_due[msgid] = min(self.next_due.get(msgid, now), now + iv)
        self._next_any = min(self._next_any, self.next_due[msgid])
        return True

    def get_interval_us(self, msgid: int) -> int:
        iv = self.interval.get(msgid)
        return -1 if iv is None else int(iv * 1e6)

    def due(self, now: float) -> list[int]:
        if now < self._next_any:
            return []
        out = []
        for mid, t in self.next_due.items():
            if now >= t:
                out.append(mid)
                iv = self.interval[mid]
                # Keep the cadence, but never try to catch up a backlog (after a stall).
                nt = t + iv
                self.next_due[mid] = nt if nt > now else now + iv
        self._next_any = min(self.next_due.values(), default=float("inf"))
        return out
