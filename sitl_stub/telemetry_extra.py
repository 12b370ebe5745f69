"""The further messages PX4 streams on its onboard (API) link, for `--rates px4`.

Built from the same point-mass state as sitl_stub.telemetry: attitude as a quaternion,
IMU, odometry, altitudes, controller targets, outputs, estimator health. Values are
plausible, not physical (the stub has no IMU or motors); clients mostly only need the
messages to arrive at PX4's rates, as they would from PX4 SITL.
"""

from __future__ import annotations

import math

from pymavlink.dialects.v20 import common as mavlink

from acw.geometry import GeoOrigin
from sitl_stub.telemetry import _i, _u, geodetic
from sitl_stub.vehicle import SimVehicle

M = mavlink
_enc = mavlink.MAVLink(None)
_NAN = float("nan")
_NO_COV = [_NAN] + [0.0] * 20  # first element NaN: covariance unknown (MAVLink convention)


def _tilt(v: SimVehicle) -> tuple[float, float, float]:
    """(roll, pitch, yaw) as sitl_stub.telemetry.attitude reports them."""
    vn, ve = v.vel[1], v.vel[0]
    c, s = math.cos(v.yaw), math.sin(v.yaw)
    fwd, right = vn * c + ve * s, -vn * s + ve * c
    return 0.05 * right, -0.05 * fwd, (v.yaw + math.pi) % (2 * math.pi) - math.pi


def _quat(roll: float, pitch: float, yaw: float) -> list[float]:
    cr, sr = math.cos(roll / 2), math.sin(roll / 2)
    cp, sp = math.cos(pitch / 2), math.sin(pitch / 2)
    cy, sy = math.cos(yaw / 2), math.sin(yaw / 2)
    return [cr * cp * cy + sr * sp * sy, sr * cp * cy - cr * sp * sy,
            cr * sp * cy + sr * cp * sy, cr * cp * sy - sr * sp * cy]


def attitude_quaternion(v: SimVehicle, boot_ms: int):
    q = _quat(*_tilt(v))
    return _enc.attitude_quaternion_encode(boot_ms, q[0], q[1], q[2], q[3], 0.0, 0.0, 0.0)


def highres_imu(v: SimVehicle, usec: int, origin: GeoOrigin):
    alt = origin.alt + v.pos[2]
    press = 1013.25 * (1 - 2.25577e-5 * alt) ** 5.25588  # hPa, standard atmosphere
    return _enc.highres_imu_encode(usec, 0.0, 0.0, -9.81, 0.0, 0.0, 0.0, 0.21, 0.0, 0.43, press, 0.0, alt, 25.0, 0x1FFF)


def odometry(v: SimVehicle, usec: int):
    e, n, u = v.pos
    q = _quat(*_tilt(v))
    return _enc.odometry_encode(usec, M.MAV_FRAME_LOCAL_NED, M.MAV_FRAME_BODY_FRD, n, e, -u, q,
                                v.vel[1], v.vel[0], -v.vel[2], 0.0, 0.0, 0.0, _NO_COV, _NO_COV, 0,
                                M.MAV_ESTIMATOR_TYPE_GPS_INS, 100)


def altitude(v: SimVehicle, usec: int, origin: GeoOrigin):
    amsl = origin.alt + v.pos[2]
    rel = v.pos[2] - v.home[2]
    return _enc.altitude_encode(usec, amsl, amsl, v.pos[2], rel, _NAN, v.pos[2] if v.in_air else 0.0)


def attitude_target(v: SimVehicle, boot_ms: int):
    return _enc.attitude_target_encode(boot_ms, 0, _quat(*_tilt(v)), 0.0, 0.0, 0.0, 0.5 if v.in_air else 0.0)


def nav_controller_output(v: SimVehicle):
    t = v.target or v.pos
    dist = math.hypot(t[0] - v.pos[0], t[1] - v.pos[1])
    bearing = math.degrees(math.atan2(t[0] - v.pos[0], t[1] - v.pos[1])) if dist > 0.01 else math.degrees(v.yaw)
    roll, pitch, _ = _tilt(v)
    return _enc.nav_controller_output_encode(math.degrees(roll), math.degrees(pitch), _i(bearing, 16), _i(bearing, 16),
                                             _u(dist), t[2] - v.pos[2], 0.0, 0.0)


def position_target_global_int(v: SimVehicle, origin: GeoOrigin, boot_ms: int):
    lat, lon, alt = geodetic(v, origin, v.target or v.pos)
    return _enc.position_target_global_int_encode(boot_ms, M.MAV_FRAME_GLOBAL_INT, 0b0000_1111_1111_1000,
                                                  _i(lat * 1e7), _i(lon * 1e7), alt, 0, 0, 0, 0, 0, 0, v.yaw, 0)


def position_target_local_ned(v: SimVehicle, boot_ms: int):
    e, n, u = v.target or v.pos
    return _enc.position_target_local_ned_encode(boot_ms, M.MAV_FRAME_LOCAL_NED, 0b0000_1111_1111_1000,
                                                 n, e, -u, 0, 0, 0, 0, 0, 0, v.yaw, 0)


def servo_output_raw(v: SimVehicle, usec: int):
    pwm = 1500 if v.in_air else (1100 if v.armed else 900)
    return _enc.servo_output_raw_encode(usec & 0xFFFFFFFF, 0, pwm, pwm, pwm, pwm, 0, 0, 0, 0)


def estimator_status(usec: int):
    flags = (M.ESTIMATOR_ATTITUDE | M.ESTIMATOR_VELOCITY_HORIZ | M.ESTIMATOR_VELOCITY_VERT | M.ESTIMATOR_POS_HORIZ_REL
             | M.ESTIMATOR_POS_HORIZ_ABS | M.ESTIMATOR_POS_VERT_ABS | M.ESTIMATOR_PRED_POS_HORIZ_REL
             | M.ESTIMATOR_PRED_POS_HORIZ_ABS)
    return _enc.estimator_status_encode(usec, flags, 0.1, 0.1, 0.1, 0.1, 0.0, 0.0, 0.5, 0.8)


def system_time(boot_ms: int, unix_usec: int):
    return _enc.system_time_encode(unix_usec, boot_ms)


def utm_global_position(v: SimVehicle, origin: GeoOrigin, unix_usec: int):
    lat, lon, alt = geodetic(v, origin)
    state = M.UTM_FLIGHT_STATE_AIRBORNE if v.in_air else M.UTM_FLIGHT_STATE_GROUND
    return _enc.utm_global_position_encode(
        unix_usec, [0] * 17 + [v.sysid], _i(lat * 1e7), _i(lon * 1e7), _i(alt * 1000), _i((v.pos[2] - v.home[2]) * 1000),
        _i(v.vel[1] * 100, 16), _i(v.vel[0] * 100, 16), _i(-v.vel[2] * 100, 16), 70, 100, 50,
        _i(lat * 1e7), _i(lon * 1e7), _i(alt * 1000), 10, state, 0x7F)


def vibration(usec: int):
    return _enc.vibration_encode(usec, 0.01, 0.01, 0.01, 0, 0, 0)


def wind_cov(v: SimVehicle, usec: int, origin: GeoOrigin):
    return _enc.wind_cov_encode(usec, 0.0, 0.0, 0.0, 0.0, 0.0, origin.alt + v.pos[2], 0.0, 0.0)
