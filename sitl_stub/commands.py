"""COMMAND_LONG / COMMAND_INT → the vehicle, with PX4's results (docs/design.md §2).

Every command addressed to the autopilot gets exactly one COMMAND_ACK (sent by the
caller); the handlers are idempotent because MAVSDK resends a command it saw no ACK for.
Unset parameters arrive as NaN. Unknown commands are UNSUPPORTED, impossible ones DENIED
or TEMPORARILY_REJECTED, and a handler that fails anyway answers FAILED.
"""

from __future__ import annotations

import logging
import math
from collections.abc import Callable
from dataclasses import dataclass

from pymavlink.dialects.v20 import common as mavlink

from sitl_stub.command_target import CommandTarget
from sitl_stub.link import Addr, Link
from sitl_stub.profile import AMSL, RELATIVE
from sitl_stub.px4 import FORCE_MAGIC, Mode
from sitl_stub.vehicle import ACCEPTED, DENIED, FAILED

log = logging.getLogger("acw.sitl")
M = mavlink
UNSUPPORTED = M.MAV_RESULT_UNSUPPORTED
INT32_MAX = 2**31 - 1
AMSL_FRAMES = {M.MAV_FRAME_GLOBAL, M.MAV_FRAME_GLOBAL_INT}
RELATIVE_FRAMES = {M.MAV_FRAME_GLOBAL_RELATIVE_ALT, M.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT}


@dataclass
class Command:
    """One command, uniform over COMMAND_LONG and COMMAND_INT."""

    command: int
    p: list[float]  # param1..param7 (index 0..6); COMMAND_INT x/y already in degrees
    frame: int | None = None  # COMMAND_INT only
    is_int: bool = False


def from_long(msg) -> Command:
    return Command(msg.command, [msg.param1, msg.param2, msg.param3, msg.param4, msg.param5, msg.param6, msg.param7])


def from_int(msg) -> Command:
    x = float("nan") if msg.x == INT32_MAX else msg.x / 1e7
    y = float("nan") if msg.y == INT32_MAX else msg.y / 1e7
    return Command(msg.command, [msg.param1, msg.param2, msg.param3, msg.param4, x, y, msg.z], msg.frame, True)


def _finite(x: float) -> bool:
    return isinstance(x, (int, float)) and math.isfinite(x)


def execute(ap: CommandTarget, c: Command, link: Link, addr: Addr) -> int:
    """Run one command; returns its MAV_RESULT (never raises)."""
    fn = HANDLERS.get(c.command)
    if fn is None:
        return UNSUPPORTED
    try:
        return fn(ap, c, link, addr)
    except Exception:
        log.exception("%s: command %d failed", ap.vehicle.id, c.command)
        return FAILED


def _arm_disarm(ap: CommandTarget, c: Command, link: Link, addr: Addr) -> int:
    v, now = ap.vehicle, ap.now()
    force = _finite(c.p[1]) and int(c.p[1]) == FORCE_MAGIC
    if c.p[0] == 1.0:
        return v.arm(now, force)
    if c.p[0] == 0.0:
        return v.disarm(force)
    return DENIED


def _takeoff(ap: CommandTarget, c: Command, link: Link, addr: Addr) -> int:
    v = ap.vehicle
    alt = c.p[6]
    rel = None
    if _finite(alt):
        if c.is_int and c.frame in RELATIVE_FRAMES:
            rel = alt + v.home[2]
        else:
            rel = alt - ap.origin.alt  # PX4: NAV_TAKEOFF param7 is AMSL; the ground is z = 0
        if rel < 0.5:
            rel = None  # an altitude below the vehicle: PX4 falls back to MIS_TAKEOFF_ALT
    return v.takeoff(rel)


def _land(ap: CommandTarget, c: Command, link: Link, addr: Addr) -> int:
    return ap.vehicle.land()


def _rtl(ap: CommandTarget, c: Command, link: Link, addr: Addr) -> int:
    return ap.vehicle.rtl()


def _loiter(ap: CommandTarget, c: Command, link: Link, addr: Addr) -> int:
    return ap.vehicle.hold()


def _reposition(ap: CommandTarget, c: Command, link: Link, addr: Addr) -> int:
    v = ap.vehicle
    # COMMAND_INT: the frames the PX4 profile takes (current PX4: MAV_FRAME_GLOBAL_INT only,
    # anything else COMMAND_UNSUPPORTED_MAV_FRAME); COMMAND_LONG's altitude is AMSL.
    ref = v.profile.reposition_frames.get(c.frame if c.frame is not None else -1) if c.is_int else AMSL
    if ref is None:
        return v.profile.bad_frame_result
    lat, lon, alt = c.p[4], c.p[5], c.p[6]
    cur_lat, cur_lon, cur_alt = ap.origin.to_geodetic((v.pos[0], v.pos[1], v.pos[2]))
    if _finite(alt) and ref == RELATIVE:
        alt = ap.origin.to_geodetic(v.home)[2] + alt
    has_xy = _finite(lat) and _finite(lon)
    if has_xy and not (-90 <= lat <= 90 and -180 <= lon <= 180):
        return DENIED
    e, n, u = ap.origin.to_enu(lat if has_xy else cur_lat, lon if has_xy else cur_lon, alt if _finite(alt) else cur_alt)
    target = (e if has_xy else None, n if has_xy else None, u if _finite(alt) else None)
    if has_xy and not ap.world.in_bounds((e, n, max(0.0, min(u, ap.world.bounds_max[2])))):
        ap.say(M.MAV_SEVERITY_WARNING, "Reposition denied: outside the world")
        return DENIED
    speed = c.p[0] if _finite(c.p[0]) and c.p[0] > 0 else None
    return v.reposition(target, speed)


def _set_mode(ap: CommandTarget, c: Command, link: Link, addr: Addr) -> int:
    base, main, sub = c.p[0], c.p[1], c.p[2]
    if not (_finite(base) and int(base) & M.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED and _finite(main)):
        return UNSUPPORTED
    mode = Mode.from_main_sub(int(main), int(sub) if _finite(sub) else 0)
    if mode is None:
        ap.say(M.MAV_SEVERITY_WARNING, "Mode not available in the stub")
        return DENIED
    return ap.vehicle.set_mode(mode, ap.now())


def _change_speed(ap: CommandTarget, c: Command, link: Link, addr: Addr) -> int:
    speed = c.p[1]
    if not _finite(speed):
        return DENIED
    return ap.vehicle.change_speed(speed)


def _set_home(ap: CommandTarget, c: Command, link: Link, addr: Addr) -> int:
    v = ap.vehicle
    if c.p[0] == 1.0:
        return v.set_home()
    lat, lon, alt = c.p[4], c.p[5], c.p[6]
    if not (_finite(lat) and _finite(lon) and _finite(alt)):
        return DENIED
    return v.set_home(ap.origin.to_enu(lat, lon, alt))


def _set_message_interval(ap: CommandTarget, c: Command, link: Link, addr: Addr) -> int:
    if not (_finite(c.p[0]) and _finite(c.p[1])):
        return DENIED
    ok = ap.streams[link.name].set_interval(int(c.p[0]), c.p[1], ap.now())
    return ACCEPTED if ok else UNSUPPORTED


def _get_message_interval(ap: CommandTarget, c: Command, link: Link, addr: Addr) -> int:
    if not _finite(c.p[0]):
        return DENIED
    mid = int(c.p[0])
    link.send(M.MAVLink_message_interval_message(mid & 0xFFFF, ap.streams[link.name].get_interval_us(mid)), reply_to=addr)
    return ACCEPTED


def _request_message(ap: CommandTarget, c: Command, link: Link, addr: Addr) -> int:
    if not _finite(c.p[0]):
        return DENIED
    return ACCEPTED if ap.send_now(int(c.p[0]), link, addr) else UNSUPPORTED


def _request_capabilities(ap: CommandTarget, c: Command, link: Link, addr: Addr) -> int:
    ap.send_now(M.MAVLINK_MSG_ID_AUTOPILOT_VERSION, link, addr)
    return ACCEPTED


HANDLERS: dict[int, Callable[..., int]] = {
    M.MAV_CMD_COMPONENT_ARM_DISARM: _arm_disarm,
    M.MAV_CMD_NAV_TAKEOFF: _takeoff,
    M.MAV_CMD_NAV_LAND: _land,
    M.MAV_CMD_NAV_RETURN_TO_LAUNCH: _rtl,
    M.MAV_CMD_NAV_LOITER_UNLIM: _loiter,
    M.MAV_CMD_DO_REPOSITION: _reposition,
    M.MAV_CMD_DO_SET_MODE: _set_mode,
    M.MAV_CMD_DO_CHANGE_SPEED: _change_speed,
    M.MAV_CMD_DO_SET_HOME: _set_home,
    M.MAV_CMD_SET_MESSAGE_INTERVAL: _set_message_interval,
    M.MAV_CMD_GET_MESSAGE_INTERVAL: _get_message_interval,
    M.MAV_CMD_REQUEST_MESSAGE: _request_message,
    M.MAV_CMD_REQUEST_AUTOPILOT_CAPABILITIES: _request_capabilities,
}
