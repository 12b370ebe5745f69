"""PX4 conventions the stub imitates (docs/design.md §2): the modes it flies, sensor bits, versions.

The custom_mode encoding (main << 16 | sub << 24) and PX4's mode numbers are in acw.px4,
shared with the GCS, which names the modes vehicles report.
"""

from __future__ import annotations

from enum import Enum

from pymavlink.dialects.v20 import common as mavlink

from acw import px4
from acw.px4 import MAIN_AUTO, MAIN_OFFBOARD, SUB_LAND, SUB_LOITER, SUB_RTL, SUB_TAKEOFF


class Mode(Enum):
    """The flight modes the stub flies, as PX4 (main, sub) pairs."""

    HOLD = (MAIN_AUTO, SUB_LOITER)
    TAKEOFF = (MAIN_AUTO, SUB_TAKEOFF)
    LAND = (MAIN_AUTO, SUB_LAND)
    RTL = (MAIN_AUTO, SUB_RTL)
    OFFBOARD = (MAIN_OFFBOARD, 0)

    @property
    def custom_mode(self) -> int:
        return px4.encode(*self.value)

    @classmethod
    def from_main_sub(cls, main: int, sub: int) -> Mode | None:
        """The stub's mode for a DO_SET_MODE request, or None if it does not fly it."""
        if main == MAIN_OFFBOARD:
            return cls.OFFBOARD
        if main == MAIN_AUTO:
            return {SUB_LOITER: cls.HOLD, SUB_TAKEOFF: cls.TAKEOFF, SUB_LAND: cls.LAND, SUB_RTL: cls.RTL}.get(sub)
        return None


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
