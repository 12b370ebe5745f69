"""Which PX4 the stub answers as (`acw sitl --px4-profile current|v1.15`).

PX4 releases differ in what a client can observe: which COMMAND_INT frames DO_REPOSITION
takes, whether takeoff and reposition are accepted on the ground, the SYS_STATUS bits, the
AUTOPILOT_VERSION capabilities, how integer parameters travel. One frozen record per
profile; the vehicle, the command handlers and the telemetry read it, nothing else.

`current` is what upstream PX4 main (SIH quadrotor, 2026-03) showed on the wire. `v1.15`
is the stub's earlier model of PX4 v1.15, kept for clients written against it.
"""

from __future__ import annotations

from dataclasses import dataclass

from pymavlink.dialects.v20 import common as mavlink

from acw.px4 import RESULT_UNSUPPORTED_MAV_FRAME

M = mavlink
AMSL, RELATIVE = "amsl", "relative"


@dataclass(frozen=True)
class Px4Profile:
    name: str
    # DO_REPOSITION as COMMAND_INT: the frames taken, with their altitude reference;
    # any other frame gets `bad_frame_result`.
    reposition_frames: dict[int, str]
    bad_frame_result: int
    reposition_on_ground: bool  # ACCEPTED landed (and disarmed): mode Hold, nothing moves
    takeoff_disarmed: bool  # NAV_TAKEOFF disarmed: ACCEPTED, mode Takeoff (flies once armed)
    hold_after_landing: bool  # Land/RTL → Hold once the vehicle is disarmed on the ground
    sys_status: tuple[int, int, int]  # present, enabled, health (when healthy and armable)
    status_hz: float  # SYS_STATUS and EXTENDED_SYS_STATE stream rate
    capabilities: int  # AUTOPILOT_VERSION.capabilities
    flight_sw_version: int  # AUTOPILOT_VERSION.flight_sw_version (major, minor, patch, type)
    int_params_bytewise: bool  # PX4's integer parameters as MAV_PARAM_TYPE_INT32, bytes in the float


def _version(major: int, minor: int, patch: int, kind: int) -> int:
    return (major << 24) | (minor << 16) | (patch << 8) | kind


_S = M  # short alias for the bit names below
_OLD_SENSORS = (
    _S.MAV_SYS_STATUS_SENSOR_3D_GYRO | _S.MAV_SYS_STATUS_SENSOR_3D_ACCEL | _S.MAV_SYS_STATUS_SENSOR_3D_MAG
    | _S.MAV_SYS_STATUS_SENSOR_ABSOLUTE_PRESSURE | _S.MAV_SYS_STATUS_SENSOR_GPS
    | _S.MAV_SYS_STATUS_SENSOR_ANGULAR_RATE_CONTROL | _S.MAV_SYS_STATUS_SENSOR_ATTITUDE_STABILIZATION
    | _S.MAV_SYS_STATUS_SENSOR_YAW_POSITION | _S.MAV_SYS_STATUS_SENSOR_Z_ALTITUDE_CONTROL
    | _S.MAV_SYS_STATUS_SENSOR_XY_POSITION_CONTROL | _S.MAV_SYS_STATUS_SENSOR_MOTOR_OUTPUTS
    | _S.MAV_SYS_STATUS_AHRS | _S.MAV_SYS_STATUS_SENSOR_BATTERY
)
_OLD_ALL = _OLD_SENSORS | _S.MAV_SYS_STATUS_PREARM_CHECK

CURRENT = Px4Profile(
    name="current",
    reposition_frames={M.MAV_FRAME_GLOBAL_INT: AMSL},
    bad_frame_result=RESULT_UNSUPPORTED_MAV_FRAME,
    reposition_on_ground=True,
    takeoff_disarmed=True,
    hold_after_landing=True,
    # As measured: present/enabled without PREARM_CHECK (enabled adds RC_RECEIVER), health
    # with it; MAVSDK's is_armable reads the health bit.
    sys_status=(0x0300402F, 0x0301402F, 0x1320C83F),
    status_hz=5.0,
    # 0xe8ff: MISSION_FLOAT/INT, PARAM_FLOAT, COMMAND_INT, PARAM_ENCODE_BYTEWISE, FTP,
    # SET_ATTITUDE_TARGET, SET_POSITION_TARGET_LOCAL_NED, FLIGHT_TERMINATION, MAVLINK2,
    # MISSION_FENCE, MISSION_RALLY; no SET_POSITION_TARGET_GLOBAL_INT bit.
    capabilities=0xE8FF,
    flight_sw_version=_version(1, 17, 0, 0),  # main: a development build (type 0)
    int_params_bytewise=True,
)

V1_15 = Px4Profile(
    name="v1.15",
    reposition_frames={M.MAV_FRAME_GLOBAL: AMSL, M.MAV_FRAME_GLOBAL_INT: AMSL,
                       M.MAV_FRAME_GLOBAL_RELATIVE_ALT: RELATIVE, M.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT: RELATIVE},
    bad_frame_result=M.MAV_RESULT_UNSUPPORTED,
    reposition_on_ground=False,
    takeoff_disarmed=False,
    hold_after_landing=False,
    sys_status=(_OLD_ALL, _OLD_ALL, _OLD_ALL),
    status_hz=1.0,
    capabilities=0x219F,
    flight_sw_version=_version(1, 15, 0, 255),  # official release
    int_params_bytewise=False,
)

PROFILES: dict[str, Px4Profile] = {p.name: p for p in (CURRENT, V1_15)}


def profile(name: str) -> Px4Profile:
    """The profile called `name`; ValueError naming the choices otherwise."""
    try:
        return PROFILES[name]
    except KeyError:
        raise ValueError(f"unknown PX4 profile {name!r} (choose one of: {', '.join(PROFILES)})") from None
