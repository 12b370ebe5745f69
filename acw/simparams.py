"""The SITL stub's parameter contract: names, ranges, battery modes and the value encoding.

Shared by the stub (which stores and obeys the parameters) and by every tool that sets
them at run time (`acw sitl-ctl`, the dashboard, the campaign runner, through
`acw.simctl`). PX4 names where PX4 has the parameter (so MAVSDK's
get/set_takeoff_altitude and a QGroundControl parameter list behave as with PX4), and
SIM_* names for the stub's own battery faker and fault injection. Every value is REAL32
on the wire; integer-valued parameters are rounded. Defaults of the speeds and battery
rates come from the shared EnergyModel so planner, companion and stub agree.

Pure: no sockets, no clocks.
"""

from __future__ import annotations

import math
import struct
from dataclasses import dataclass

from acw.energy import EnergyModel


@dataclass(frozen=True)
class ParamSpec:
    name: str
    default: float
    lo: float
    hi: float
    doc: str
    integer: bool = False


class ParamError(ValueError):
    """A PARAM_SET the vehicle refuses (unknown name, NaN, out of range)."""


# Battery modes (SIM_BAT_MODE): when the faker recharges a landed, disarmed vehicle.
BAT_STATIC, BAT_ON_PAD, BAT_ANY_LANDED, BAT_NEVER = 0, 1, 2, 3
# The names scenarios and tools use for them (`battery_mode: pad`).
BATTERY_MODES: dict[str, int] = {"static": BAT_STATIC, "pad": BAT_ON_PAD, "anywhere": BAT_ANY_LANDED,
                                 "never": BAT_NEVER}
# How the stub's journal shows a mode in its `param` events (kept as the journal always wrote it).
BAT_MODE_NAMES: dict[int, str] = {BAT_STATIC: "static", BAT_ON_PAD: "pad", BAT_ANY_LANDED: "landed",
                                  BAT_NEVER: "never"}

# The run-time controls the tools use by name.
SIM_BAT_LEVEL, SIM_BAT_MODE, SIM_LINK_CUT = "SIM_BAT_LEVEL", "SIM_BAT_MODE", "SIM_LINK_CUT"
SIM_CMD_FAULT = "SIM_CMD_FAULT"
# SIM_CMD_FAULT values: flight commands answered normally, refused (MAV_RESULT_DENIED), never answered.
CMD_FAULT_NONE, CMD_FAULT_DENY, CMD_FAULT_SILENT = 0, 1, 2
# The flight commands SIM_CMD_FAULT applies to (MAV_CMD numbers: arm/disarm 400, take-off 22,
# land 21, RTL 20, loiter 17, reposition 192, set mode 176, change speed 178). Message
# requests and intervals stay answered, so a client still connects.
FLIGHT_COMMANDS = frozenset({400, 22, 21, 20, 17, 192, 176, 178})


def specs(energy: EnergyModel) -> list[ParamSpec]:
    """The table, in PARAM_REQUEST_LIST order."""
    e = energy
    return [
        # --- PX4 parameters the stub honours
        ParamSpec("MIS_TAKEOFF_ALT", 2.5, 0.5, 100.0, "takeoff altitude above ground when the command gives none, m"),
        ParamSpec("RTL_RETURN_ALT", 10.0, 0.0, 100.0, "RTL climbs to at least this height above home, m"),
        ParamSpec("RTL_DESCEND_ALT", 5.0, 0.0, 100.0, "unused by the stub, kept for clients that read it"),
        ParamSpec("MPC_XY_CRUISE", e.cruise_speed, 0.1, 20.0, "horizontal speed of Hold/reposition/RTL, m/s"),
        ParamSpec("MPC_XY_VEL_MAX", max(e.cruise_speed, 5.0), 0.1, 20.0, "horizontal speed limit (offboard), m/s"),
        ParamSpec("MPC_Z_VEL_MAX_UP", e.climb_speed, 0.1, 10.0, "climb speed limit, m/s"),
        ParamSpec("MPC_Z_VEL_MAX_DN", e.climb_speed, 0.1, 10.0, "descent speed limit, m/s"),
        ParamSpec("MPC_LAND_SPEED", min(0.7, e.climb_speed), 0.1, 10.0, "final landing descent speed, m/s"),
        ParamSpec("MPC_ACC_HOR", 3.0, 0.1, 20.0, "horizontal acceleration limit, m/s^2"),
        ParamSpec("MPC_ACC_UP_MAX", 4.0, 0.1, 20.0, "vertical acceleration limit, m/s^2"),
        ParamSpec("NAV_ACC_RAD", 0.5, 0.05, 10.0, "unused by the stub (PX4 acceptance radius), m"),
        ParamSpec("COM_OF_LOSS_T", 1.0, 0.0, 60.0, "offboard setpoints older than this are lost, s"),
        ParamSpec("COM_OBL_RC_ACT", 5, 0, 7, "offboard loss action: 3 RTL, 4 Land, 5 Hold (others: Hold)", True),
        ParamSpec("COM_DISARM_LAND", 2.0, -1.0, 20.0, "auto-disarm this long after landing, s (<0: never)"),
        ParamSpec("COM_DISARM_PRFLT", 10.0, -1.0, 60.0, "auto-disarm if armed on ground without takeoff, s (<0: never)"),
        ParamSpec("BAT_LOW_THR", 0.15, 0.0, 0.5, "low battery warning level (fraction)"),
        ParamSpec("BAT_CRIT_THR", 0.07, 0.0, 0.5, "critical level: failsafe lands where it is, arming refused (fraction)"),
        ParamSpec("BAT_EMERGEN_THR", 0.05, 0.0, 0.5, "emergency level: BATTERY_STATUS says EMERGENCY below it (fraction)"),
        ParamSpec("SYS_AUTOSTART", 10016, 0, 1e6, "airframe id (10016 = PX4 SITL iris), informational", True),
        # --- battery faker
        ParamSpec("SIM_BAT_LEVEL", 1.0, 0.0, 1.0, "battery level now (fraction); setting it overrides the model"),
        ParamSpec("SIM_BAT_MODE", BAT_ON_PAD, 0, 3, "0 static, 1 recharge on a pad, 2 recharge anywhere landed, 3 never recharge", True),
        ParamSpec("SIM_BAT_SCALE", 1.0, 0.0, 100.0, "multiplies every drain (1 = the energy model)"),
        ParamSpec("SIM_BAT_HOVER", e.hover_per_s, 0.0, 1.0, "drain per second in the air (fraction/s)"),
        ParamSpec("SIM_BAT_PER_M", e.per_metre, 0.0, 1.0, "extra drain per metre flown (fraction/m)"),
        ParamSpec("SIM_BAT_PER_KG", e.per_kg_s, 0.0, 1.0, "extra drain per second per kg of payload (fraction/(kg s))"),
        ParamSpec("SIM_BAT_CHARGE", e.charge_per_s, 0.0, 1.0, "charge gained per second when charging (fraction/s)"),
        ParamSpec("SIM_BAT_PAD_R", 0.5, 0.0, 10.0, "a vehicle within this horizontal distance of a pad is on it, m"),
        ParamSpec("SIM_PAYLOAD_KG", 0.0, 0.0, 20.0, "payload carried (a tool), kg"),
        ParamSpec("SIM_LAND_DRIFT", 0.0, 0.0, 10.0, "horizontal drift (east) during a LAND descent, m in all by touch-down"),
        # --- fault injection (links of this vehicle)
        ParamSpec("SIM_LINK_CUT", 0, 0, 1, "1 cuts this vehicle's links both ways, 0 restores", True),
        ParamSpec("SIM_CUT_FOR", 0.0, 0.0, 86400.0, "cut the links for this many sim seconds, then restore"),
        ParamSpec("SIM_LINK_MASK", 3, 1, 3, "links the faults apply to: 1 GCS link, 2 API link, 3 both", True),
        ParamSpec("SIM_PKT_LOSS", 0.0, 0.0, 100.0, "datagrams dropped at random, % (each direction)"),
        ParamSpec("SIM_LATENCY_MS", 0.0, 0.0, 10000.0, "added one-way delay, sim ms"),
        ParamSpec("SIM_CMD_FAULT", CMD_FAULT_NONE, 0, 2, "flight commands (arm, take-off, land, RTL, reposition, "
                  "mode, speed): 0 answered, 1 refused with MAV_RESULT_DENIED, 2 never answered", True),
    ]


def f32(x: float) -> float:
    """x as the REAL32 the wire carries, so a PARAM_VALUE echo compares equal."""
    return float(struct.unpack("<f", struct.pack("<f", x))[0])


def encode(spec: ParamSpec, value: object) -> float:
    """The REAL32 value a PARAM_SET of `value` stores, or ParamError if the vehicle refuses it."""
    if not isinstance(value, (int, float)) or not math.isfinite(value):
        raise ParamError(f"{spec.name}: value must be a finite number, got {value!r}")
    v = float(round(value)) if spec.integer else float(value)
    if not spec.lo <= v <= spec.hi:
        raise ParamError(f"{spec.name}: {v:g} is outside [{spec.lo:g}, {spec.hi:g}]")
    return f32(v)


class ParamTable:
    """The specs by name (the defaults depend on the energy model; names and ranges do not)."""

    def __init__(self, energy: EnergyModel | None = None) -> None:
        self.specs = specs(energy or EnergyModel())
        self.index = {s.name: i for i, s in enumerate(self.specs)}

    def __contains__(self, name: object) -> bool:
        return name in self.index

    def names(self) -> list[str]:
        return [s.name for s in self.specs]

    def spec(self, name: str) -> ParamSpec:
        """The spec of `name`, or ParamError for a name the stub does not have."""
        i = self.index.get(name)
        if i is None:
            raise ParamError(f"unknown parameter {name!r}")
        return self.specs[i]

    def encode(self, name: str, value: object) -> float:
        return encode(self.spec(name), value)
