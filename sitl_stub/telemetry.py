"""The MAVLink messages a PX4 vehicle streams, built from a SimVehicle's state.

Local ENU (the stub's frame, from the world origin) becomes NED for LOCAL_POSITION_NED
(x north, y east, z down) and geodetic for GLOBAL_POSITION_INT via GeoOrigin (pymap3d),
so that what MAVSDK reports and what goto_location asks for agree exactly.
"""

from __future__ import annotations

import math
import struct

import numpy as np
import pymap3d
from pymavlink.dialects.v20 import common as mavlink

from acw.geometry import GeoOrigin
from sitl_stub import px4
from sitl_stub.battery import voltage
from sitl_stub.vehicle import SimVehicle

_enc = mavlink.MAVLink(None)  # only its *_encode constructors are used (no state)


def _i(x: float, bits: int = 32) -> int:
    """x as a signed integer field, clamped (a value out of range must never fail a pack)."""
    lim = 1 << (bits - 1)
    if not math.isfinite(x):
        return 0
    return max(-lim, min(lim - 1, int(round(x))))


def _u(x: float, bits: int = 16) -> int:
    if not math.isfinite(x):
        return 0
    return max(0, min((1 << bits) - 1, int(round(x))))
_UINT16_MAX = 0xFFFF
_NAN = float("nan")


def geodetic(v: SimVehicle, origin: GeoOrigin, pos=None) -> tuple[float, float, float]:
    """(lat, lon, alt) of the vehicle (or of pos), via pymap3d; cached while it stays put
    (pymap3d costs ~0.3 ms a call: 100 idle vehicles would spend a third of the CPU here)."""
    p = (v.pos[0], v.pos[1], v.pos[2]) if pos is None else tuple(pos)
    cache = v.geo_cache
    hit = cache.get(p)
    if hit is None:
        if len(cache) > 4:
            cache.clear()
        hit = cache[p] = origin.to_geodetic(p)
    return hit


def prefill_geodetic(vehicles: list[SimVehicle], origin: GeoOrigin) -> None:
    """Convert several vehicles' positions in one vectorised pymap3d call (about the cost of
    one scalar call), so a fleet in flight does not pay a conversion per message."""
    todo = [v for v in vehicles if (v.pos[0], v.pos[1], v.pos[2]) not in v.geo_cache]
    if len(todo) < 2:
        return  # one scalar call later costs the same
    e = np.array([v.pos[0] for v in todo])
    n = np.array([v.pos[1] for v in todo])
    u = np.array([v.pos[2] for v in todo])
    lat, lon, alt = pymap3d.enu2geodetic(e, n, u, origin.lat, origin.lon, origin.alt)
    for i, v in enumerate(todo):
        if len(v.geo_cache) > 4:
            v.geo_cache.clear()
        v.geo_cache[(v.pos[0], v.pos[1], v.pos[2])] = (float(lat[i]), float(lon[i]), float(alt[i]))


def heartbeat(v: SimVehicle) -> mavlink.MAVLink_heartbeat_message:
    base = mavlink.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED | (mavlink.MAV_MODE_FLAG_SAFETY_ARMED if v.armed else 0)
    # PX4 also sets the auto/guided/stabilize bits for its auto modes; clients use custom_mode.
    base |= mavlink.MAV_MODE_FLAG_STABILIZE_ENABLED | mavlink.MAV_MODE_FLAG_GUIDED_ENABLED | mavlink.MAV_MODE_FLAG_AUTO_ENABLED
    return _enc.heartbeat_encode(
        mavlink.MAV_TYPE_QUADROTOR, mavlink.MAV_AUTOPILOT_PX4, base, v.mode.custom_mode, v.system_status(), 3
    )


def sys_status(v: SimVehicle, drop_rate: int = 0) -> mavlink.MAVLink_sys_status_message:
    # The bits of the vehicle's PX4 profile; PREARM_CHECK healthy only when armable (so
    # MAVSDK's is_armable is false during the boot-time checks), battery unhealthy when critical.
    present, enabled, health = v.profile.sys_status
    if v.level < v.params["BAT_CRIT_THR"] or v.dead:
        health &= ~px4.BATTERY_BIT
    if not v.armable():
        health &= ~px4.PREARM
    return _enc.sys_status_encode(
        present, enabled, health, 250, _u(voltage(v.level) * 1000), _i(v.current_a * 100, 16),
        _i(v.level * 100, 8), min(drop_rate, 10000), 0, 0, 0, 0, 0,
    )


def battery_status(v: SimVehicle) -> mavlink.MAVLink_battery_status_message:
    p = v.params
    if v.dead:
        state = mavlink.MAV_BATTERY_CHARGE_STATE_FAILED
    elif v.charging:
        state = mavlink.MAV_BATTERY_CHARGE_STATE_CHARGING
    elif v.level < p["BAT_EMERGEN_THR"]:
        state = mavlink.MAV_BATTERY_CHARGE_STATE_EMERGENCY
    elif v.level < p["BAT_CRIT_THR"]:
        state = mavlink.MAV_BATTERY_CHARGE_STATE_CRITICAL
    elif v.level < p["BAT_LOW_THR"]:
        state = mavlink.MAV_BATTERY_CHARGE_STATE_LOW
    else:
        state = mavlink.MAV_BATTERY_CHARGE_STATE_OK
    volts = [_u(voltage(v.level) * 1000)] + [_UINT16_MAX] * 9
    capacity_mah = 5000
    return _enc.battery_status_encode(
        0, mavlink.MAV_BATTERY_FUNCTION_ALL, mavlink.MAV_BATTERY_TYPE_LIPO, 0x7FFF, volts,
        _i(v.current_a * 100, 16), _i((1.0 - v.level) * capacity_mah), -1, _i(v.level * 100, 8),
        0, state,
    )


def extended_sys_state(v: SimVehicle) -> mavlink.MAVLink_extended_sys_state_message:
    return _enc.extended_sys_state_encode(mavlink.MAV_VTOL_STATE_UNDEFINED, v.landed_state)


def global_position_int(v: SimVehicle, origin: GeoOrigin, boot_ms: int) -> mavlink.MAVLink_global_position_int_message:
    lat, lon, alt = geodetic(v, origin)
    rel = v.pos[2] - v.home[2]
    hdg = math.degrees(v.yaw) % 360 * 100
    return _enc.global_position_int_encode(
        boot_ms, _i(lat * 1e7), _i(lon * 1e7), _i(alt * 1000), _i(rel * 1000),
        _i(v.vel[1] * 100, 16), _i(v.vel[0] * 100, 16), _i(-v.vel[2] * 100, 16), _u(hdg),
    )


def local_position_ned(v: SimVehicle, boot_ms: int) -> mavlink.MAVLink_local_position_ned_message:
    e, n, u = v.pos
    return _enc.local_position_ned_encode(boot_ms, n, e, -u, v.vel[1], v.vel[0], -v.vel[2])


def attitude(v: SimVehicle, boot_ms: int) -> mavlink.MAVLink_attitude_message:
    # A multirotor tilts toward its acceleration; a small pitch/roll from velocity is enough.
    vn, ve = v.vel[1], v.vel[0]
    c, s = math.cos(v.yaw), math.sin(v.yaw)
    fwd, right = vn * c + ve * s, -vn * s + ve * c
    return _enc.attitude_encode(boot_ms, 0.05 * right, -0.05 * fwd, _wrap(v.yaw), 0.0, 0.0, 0.0)


def _wrap(a: float) -> float:
    return (a + math.pi) % (2 * math.pi) - math.pi


def home_position(v: SimVehicle, origin: GeoOrigin, time_usec: int) -> mavlink.MAVLink_home_position_message:
    lat, lon, alt = geodetic(v, origin, v.home)
    e, n, u = v.home
    return _enc.home_position_encode(
        _i(lat * 1e7), _i(lon * 1e7), _i(alt * 1000), n, e, -u,
        [1.0, 0.0, 0.0, 0.0], _NAN, _NAN, _NAN, time_usec,
    )


def gps_raw_int(v: SimVehicle, origin: GeoOrigin, time_usec: int) -> mavlink.MAVLink_gps_raw_int_message:
    lat, lon, alt = geodetic(v, origin)
    speed = math.hypot(v.vel[0], v.vel[1])
    cog = math.degrees(math.atan2(v.vel[0], v.vel[1])) % 360 * 100 if speed > 0.1 else _UINT16_MAX
    return _enc.gps_raw_int_encode(
        time_usec, mavlink.GPS_FIX_TYPE_3D_FIX, _i(lat * 1e7), _i(lon * 1e7),
        _i(alt * 1000), 70, 100, _u(speed * 100), _u(cog), 12,
    )


def gps_global_origin(origin: GeoOrigin, time_usec: int) -> mavlink.MAVLink_gps_global_origin_message:
    """The stub's local frame is the world origin for every vehicle (not PX4's boot point)."""
    return _enc.gps_global_origin_encode(
        int(round(origin.lat * 1e7)), int(round(origin.lon * 1e7)), int(round(origin.alt * 1000)), time_usec
    )


def vfr_hud(v: SimVehicle, origin: GeoOrigin) -> mavlink.MAVLink_vfr_hud_message:
    speed = math.hypot(v.vel[0], v.vel[1])
    return _enc.vfr_hud_encode(speed, speed, _i(math.degrees(v.yaw) % 360, 16), 50 if v.in_air else 0,
                               origin.alt + v.pos[2], v.vel[2])


def autopilot_version(v: SimVehicle) -> mavlink.MAVLink_autopilot_version_message:
    return _enc.autopilot_version_encode(
        v.profile.capabilities, v.profile.flight_sw_version, 0, 0, 0, [0] * 8, [0] * 8, [0] * 8, 0x26AC, 0x0011,
        0x4143570000000000 + v.sysid,
    )


STATUSTEXT_CHUNK = 50  # characters per STATUSTEXT frame


def statustext(severity: int, text: str, text_id: int = 0) -> list[mavlink.MAVLink_statustext_message]:
    """One STATUSTEXT, or for a text longer than one frame the MAVLink 2 chunks: the same
    `id` (text_id, non-zero) and chunk_seq 0, 1, ...; a text filling its last chunk exactly
    gets an empty closing chunk, so receivers know it ended."""
    raw = text.encode("ascii", "replace")
    if len(raw) <= STATUSTEXT_CHUNK:
        return [_enc.statustext_encode(severity, raw, 0, 0)]
    parts = [raw[i:i + STATUSTEXT_CHUNK] for i in range(0, len(raw), STATUSTEXT_CHUNK)]
    if len(parts[-1]) == STATUSTEXT_CHUNK:
        parts.append(b"")
    return [_enc.statustext_encode(severity, part, text_id & 0xFFFF or 1, seq & 0xFF) for seq, part in enumerate(parts)]


def command_ack(command: int, result: int, target_system: int, target_component: int) -> mavlink.MAVLink_command_ack_message:
    return _enc.command_ack_encode(command & 0xFFFF, result, 0, 0, target_system, target_component)


def param_value(name: str, value: float, count: int, index: int,
                bytewise_int: bool = False) -> mavlink.MAVLink_param_value_message:
    """PARAM_VALUE; bytewise_int: an integer parameter as PX4 sends it, MAV_PARAM_TYPE_INT32
    with the int32's bytes in the float field (PARAM_ENCODE_BYTEWISE)."""
    if bytewise_int:
        as_float = struct.unpack("<f", struct.pack("<i", int(value)))[0]
        return _enc.param_value_encode(name.encode("ascii"), as_float, mavlink.MAV_PARAM_TYPE_INT32, count, index)
    return _enc.param_value_encode(name.encode("ascii"), value, mavlink.MAV_PARAM_TYPE_REAL32, count, index)
