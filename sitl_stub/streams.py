"""Per-link message intervals, in sim seconds (docs/design.md §2 streams, §7 sim time).

Each link has its own table so SET_MESSAGE_INTERVAL from MAVSDK on the API link does
not change what the GCS gets, as with PX4's per-instance streams. Two rate sets
(`acw sitl --rates`): `light` (the default: what acw needs, ~25 frames/s a link) and
`px4` (the API link streams as PX4's onboard MAVLink instance does, ~440 frames/s over
25 messages; the GCS link keeps the light set).
"""

from __future__ import annotations

from pymavlink.dialects.v20 import common as mavlink

M = mavlink
LIGHT: dict[int, float] = {
    M.MAVLINK_MSG_ID_HEARTBEAT: 1.0,
    M.MAVLINK_MSG_ID_SYS_STATUS: 1.0,  # both status rates: the PX4 profile's (current: 5 Hz)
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
# PX4's onboard mode (mavlink_main.cpp, MAVLINK_MODE_ONBOARD), for the messages the stub
# can build. ATTITUDE's 100 Hz is two frames per 50 Hz physics step.
PX4_ONBOARD: dict[int, float] = {
    M.MAVLINK_MSG_ID_HEARTBEAT: 1.0,
    M.MAVLINK_MSG_ID_SYS_STATUS: 0.2,
    M.MAVLINK_MSG_ID_BATTERY_STATUS: 2.0,
    M.MAVLINK_MSG_ID_EXTENDED_SYS_STATE: 0.2,
    M.MAVLINK_MSG_ID_GLOBAL_POSITION_INT: 0.02,
    M.MAVLINK_MSG_ID_LOCAL_POSITION_NED: 1 / 30,
    M.MAVLINK_MSG_ID_ATTITUDE: 0.01,
    M.MAVLINK_MSG_ID_GPS_RAW_INT: 0.1,
    M.MAVLINK_MSG_ID_HOME_POSITION: 2.0,
    M.MAVLINK_MSG_ID_VFR_HUD: 0.1,
    M.MAVLINK_MSG_ID_GPS_GLOBAL_ORIGIN: 10.0,
    M.MAVLINK_MSG_ID_ATTITUDE_QUATERNION: 0.02,
    M.MAVLINK_MSG_ID_HIGHRES_IMU: 0.02,
    M.MAVLINK_MSG_ID_ODOMETRY: 1 / 30,
    M.MAVLINK_MSG_ID_ALTITUDE: 0.1,
    M.MAVLINK_MSG_ID_ATTITUDE_TARGET: 0.1,
    M.MAVLINK_MSG_ID_NAV_CONTROLLER_OUTPUT: 0.1,
    M.MAVLINK_MSG_ID_POSITION_TARGET_GLOBAL_INT: 0.1,
    M.MAVLINK_MSG_ID_POSITION_TARGET_LOCAL_NED: 0.1,
    M.MAVLINK_MSG_ID_SERVO_OUTPUT_RAW: 0.1,
    M.MAVLINK_MSG_ID_ESTIMATOR_STATUS: 1.0,
    M.MAVLINK_MSG_ID_SYSTEM_TIME: 1.0,
    M.MAVLINK_MSG_ID_UTM_GLOBAL_POSITION: 1.0,
    M.MAVLINK_MSG_ID_VIBRATION: 2.0,
    M.MAVLINK_MSG_ID_WIND_COV: 0.1,
}
RATE_SETS = ("light", "px4")
# Messages a client may switch on with SET_MESSAGE_INTERVAL although off by default.
OPTIONAL = {M.MAVLINK_MSG_ID_AUTOPILOT_VERSION} | set(PX4_ONBOARD)
MIN_INTERVAL = 0.01  # 100 Hz sim (several frames of one message in a 50 Hz physics step)
MAX_BURST = 4  # frames of one message per step at most (never a backlog's worth)
BURST_BELOW = 0.02  # only messages faster than the physics step send several frames a step


def default_intervals(rates: str = "light", link: str = "api", status_hz: float = 1.0) -> dict[int, float]:
    """The starting table of a link: `rates` is a RATE_SETS name, status_hz the PX4
    profile's SYS_STATUS / EXTENDED_SYS_STATE rate."""
    if rates not in RATE_SETS:
        raise ValueError(f"unknown rate set {rates!r} (choose one of: {', '.join(RATE_SETS)})")
    table = dict(PX4_ONBOARD if rates == "px4" and link == "api" else LIGHT)
    table[M.MAVLINK_MSG_ID_SYS_STATUS] = table[M.MAVLINK_MSG_ID_EXTENDED_SYS_STATE] = 1.0 / status_hz
    return table


class Streams:
    def __init__(self, start: float = 0.0, phase: float = 0.0, defaults: dict[int, float] | None = None) -> None:
        self.defaults = dict(LIGHT if defaults is None else defaults)
        self.interval = dict(self.defaults)
        # Vehicles start their streams at different phases so 100 heartbeats are not one burst.
        self.next_due = {mid: start + phase * min(iv, 1.0) for mid, iv in self.interval.items()}
        self._next_any = min(self.next_due.values())  # cheap "nothing due" test every step

    def supports(self, msgid: int) -> bool:
        return msgid in self.defaults or msgid in LIGHT or msgid in OPTIONAL

    def set_interval(self, msgid: int, interval_us: float, now: float) -> bool:
        """MAV_CMD_SET_MESSAGE_INTERVAL semantics: -1 off, 0 default, else µs."""
        if not self.supports(msgid):
            return False
        if interval_us < 0:
            self.interval.pop(msgid, None)
            self.next_due.pop(msgid, None)
            return True
        iv = self.defaults.get(msgid, 1.0) if interval_us == 0 else max(MIN_INTERVAL, interval_us / 1e6)
        self.interval[msgid] = iv
        self.next_due[msgid] = min(self.next_due.get(msgid, now), now + iv)
        self._next_any = min(self._next_any, self.next_due[msgid])
        return True

    def get_interval_us(self, msgid: int) -> int:
        iv = self.interval.get(msgid)
        return -1 if iv is None else int(round(iv * 1e6))

    def due(self, now: float) -> list[int]:
        """The messages to send this step; a message faster than the step appears several
        times (at most MAX_BURST)."""
        if now < self._next_any:
            return []
        out = []
        for mid, t in self.next_due.items():
            if now >= t:
                iv = self.interval[mid]
                nt, k = t + iv, 1
                while nt <= now and k < MAX_BURST and iv < BURST_BELOW:
                    nt, k = nt + iv, k + 1
                out.extend([mid] * k)
                # Keep the cadence, but never try to catch up a backlog (after a stall).
                self.next_due[mid] = nt if nt > now else now + iv
        self._next_any = min(self.next_due.values(), default=float("inf"))
        return out
