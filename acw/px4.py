"""PX4 flight modes on the wire: HEARTBEAT.custom_mode = main << 16 | sub << 24.

One table (PX4's px4_custom_mode.h) for the SITL stub, which encodes the modes it flies,
and the GCS, which names the mode each vehicle reports, so both read custom_mode the way
MAVSDK and QGroundControl do. Pure: no I/O.
"""

from __future__ import annotations

# Main modes and the sub modes of AUTO, as numbered by PX4.
MAIN_MANUAL, MAIN_ALTCTL, MAIN_POSCTL, MAIN_AUTO, MAIN_ACRO, MAIN_OFFBOARD, MAIN_STABILIZED = 1, 2, 3, 4, 5, 6, 7
MAIN_RATTITUDE = 8
SUB_READY, SUB_TAKEOFF, SUB_LOITER, SUB_MISSION, SUB_RTL, SUB_LAND = 1, 2, 3, 4, 5, 6
SUB_FOLLOW_TARGET, SUB_PRECLAND = 8, 9

# MAV_RESULT_COMMAND_UNSUPPORTED_MAV_FRAME (newer than pymavlink's common.xml): current PX4
# answers it to a COMMAND_INT whose frame the command does not take (DO_REPOSITION: only
# MAV_FRAME_GLOBAL_INT).
RESULT_UNSUPPORTED_MAV_FRAME = 9

# Names as the GCS reports them (QGroundControl's, but "Hold" and "RTL" as PX4's docs say).
MAIN_NAMES = {
    MAIN_MANUAL: "Manual", MAIN_ALTCTL: "Altitude", MAIN_POSCTL: "Position", MAIN_ACRO: "Acro",
    MAIN_OFFBOARD: "Offboard", MAIN_STABILIZED: "Stabilized", MAIN_RATTITUDE: "Rattitude",
}
AUTO_NAMES = {
    SUB_READY: "Ready", SUB_TAKEOFF: "Takeoff", SUB_LOITER: "Hold", SUB_MISSION: "Mission", SUB_RTL: "RTL",
    SUB_LAND: "Land", SUB_FOLLOW_TARGET: "Follow Me", SUB_PRECLAND: "Precision Land",
}


def encode(main: int, sub: int = 0) -> int:
    """HEARTBEAT.custom_mode of PX4 mode (main, sub)."""
    return ((main & 0xFF) << 16) | ((sub & 0xFF) << 24)


def decode(custom_mode: int) -> tuple[int, int]:
    """(main, sub) of a PX4 HEARTBEAT.custom_mode."""
    return (custom_mode >> 16) & 0xFF, (custom_mode >> 24) & 0xFF


def mode_name(custom_mode: int) -> str:
    """The flight mode's name ("Hold", "Offboard", "Takeoff", "Land", "RTL", "Mission", ...);
    a mode this table does not know reads "PX4 main.sub"."""
    main, sub = decode(custom_mode)
    name = AUTO_NAMES.get(sub) if main == MAIN_AUTO else MAIN_NAMES.get(main)
    return name or f"PX4 {main}.{sub}"
