"""PX4 conventions the stub imitates (docs/design.md §2): the modes it flies, sensor bits.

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


# SYS_STATUS bits the stub changes at run time (the rest are per PX4 profile,
# sitl_stub.profile): PREARM_CHECK healthy = armable (MAVSDK's is_armable), battery health.
PREARM = mavlink.MAV_SYS_STATUS_PREARM_CHECK
BATTERY_BIT = mavlink.MAV_SYS_STATUS_SENSOR_BATTERY

# Magic number that forces arm/disarm (MAVSDK kill / arm_force).
FORCE_MAGIC = 21196
