"""PX4 conventions the stub imitates (DESIGN §2): custom modes, sensor bits, versions.

PX4 packs its flight mode into HEARTBEAT.custom_mode as ``main << 16 | sub << 24``;
MAVSDK, QGroundControl and MAVProxy decode it that way, so the stub must too.
"""

from __future__ import annotations

from enum import Enum

from pymavlink.dialects.v20 import common as mavlink

# PX4 main modes (px4_custom_mode.h) and the sub modes of AUTO.
MAIN_MANUAL, MAIN_ALTCTL, MAIN_POSCTL, MAIN_AUTO, MAIN_ACRO, MAIN_OFFBOARD, MAIN_STABILIZED = 1, 2, 3, 4, 5, 6, 7
SUB_READY, SUB_TAKEOFF, SUB_LOITER, SUB_MISSION, SUB_RTL, SUB_LAND = 1, 2, 3, 4, 5, 6


class Mode(Enum):
    """The flight modes the stub flies, as PX4 (main, sub) pairs."""

    HOLD = (MAIN_AUTO, SUB_LOITER)
    TAKEOFF = (MAIN_AUTO, SUB_TAKEOFF)
    LAND = (MAIN_AUTO, SUB_LAND)
    RTL = (MAIN_AUTO, SUB_RTL)
    OFFBOARD = (MAIN_OFFBOARD, 0)

    @property
    def custom_mode(self) -> int:
        main, sub = self.value
        return (main << 16) | (sub << 24)

    @classmethod
    def from_main_sub(cls, main: int, sub: int) -> "Mode | None":
        """The stub's mode for a DO_SET_MODE request, or None if it does not fly it."""
        if main == MAIN_OFFBOARD:
            return cls.OFFBOARD
        if main == MAIN_AUTO:
            return {SUB_LOITER: cls.HOLD, SUB_TAKEOFF: cls.TAKEOFF, SUB_LAND: cls.LAND, SUB_RTL: cls.RTL}.get(sub)
        return None


def decode_custom_mode(custom_mode: int) -> tuple[int, int]:
    return (custom_mode >> 16) & 0xFF, (custom_mode >> 24) & 0xFF


# SYS_STATUS sensor bits. MAVSDK's health needs gyro/accel/mag present+healthy and GPS
# present+healthy (global and local position ok); PREARM_CHECK healthy means armable.
SENSORS = (
    mavlink.MAV_SYS_STATUS_SENSOR_3D_GYRO
    | mavlink.MAV_SYS_STATUS_SENSOR_3D_ACCEL
    | mavlink.MAV_SYS_STATUS_SENSOR_3D_MAG
    | mavlink.MAV_SYS_STATUS_SENSOR_ABSOLUTE_PRESSURE
    | mavlink.MAV_SYS_STATUS_SENSOR_GPS
    | mavlink.MAV_SYS_STATUS_SENSOR_ANGULAR_RATE_CONTROL
    | mavlink.MAV_SYS_STATUS_SENSOR_ATTITUDE_STABILIZATION
    | mavlink.MAV_SYS_STATUS_SENSOR_YAW_POSITION
    | mavlink.MAV_SYS_STATUS_SENSOR_Z_ALTITUDE_CONTROL
    | mavlink.MAV_SYS_STATUS_SENSOR_XY_POSITION_CONTROL
    | mavlink.MAV_SYS_STATUS_SENSOR_MOTOR_OUTPUTS
    | mavlink.MAV_SYS_STATUS_AHRS
    | mavlink.MAV_SYS_STATUS_SENSOR_BATTERY
)
PREARM = mavlink.MAV_SYS_STATUS_PREARM_CHECK
BATTERY_BIT = mavlink.MAV_SYS_STATUS_SENSOR_BATTERY

# AUTOPILOT_VERSION: what the stub claims to speak (PX4 v1.15.0, official release).
CAPABILITIES = (
    mavlink.MAV_PROTOCOL_CAPABILITY_MISSION_FLOAT
    | mavlink.MAV_PROTOCOL_CAPABILITY_PARAM_FLOAT
    | mavlink.MAV_PROTOCOL_CAPABILITY_MISSION_INT
    | mavlink.MAV_PROTOCOL_CAPABILITY_COMMAND_INT
    | mavlink.MAV_PROTOCOL_CAPABILITY_PARAM_ENCODE_BYTEWISE
    | mavlink.MAV_PROTOCOL_CAPABILITY_SET_POSITION_TARGET_LOCAL_NED
    | mavlink.MAV_PROTOCOL_CAPABILITY_SET_POSITION_TARGET_GLOBAL_INT
    | mavlink.MAV_PROTOCOL_CAPABILITY_MAVLINK2
)
FLIGHT_SW_VERSION = (1 << 24) | (15 << 16) | (0 << 8) | 255

# Magic number that forces arm/disarm (MAVSDK kill / arm_force).
FORCE_MAGIC = 21196
