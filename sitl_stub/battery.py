"""The battery faker of thesis §4.4, with the energy model of acw.energy.

Drains only in the air: per second hovering, per metre flown and per second per kg of
payload, all multiplied by a scale factor; recharges only when landed and disarmed, and
(in the default mode) only on a charging pad. The level, rates and mode are parameters
(SIM_BAT_*) that any MAVLink client can change at run time. Pure: no clock, no I/O.
"""

from __future__ import annotations

from dataclasses import dataclass

from sitl_stub.params import BAT_ANY_LANDED, BAT_NEVER, BAT_ON_PAD, BAT_STATIC, Params


@dataclass
class BatteryStep:
    """What one step did (for telemetry: charging flag, current)."""

    drained: float = 0.0
    charged: float = 0.0


def step_battery(
    p: Params, level: float, dt: float, *, in_air: bool, metres: float, landed_disarmed: bool, on_pad: bool
) -> tuple[float, BatteryStep]:
    """The new level after dt sim seconds, and what happened."""
    mode = int(p["SIM_BAT_MODE"])
    out = BatteryStep()
    if mode == BAT_STATIC:
        return level, out
    if in_air:
        drain = p["SIM_BAT_HOVER"] * dt + p["SIM_BAT_PER_M"] * metres + p["SIM_BAT_PER_KG"] * p["SIM_PAYLOAD_KG"] * dt
        out.drained = drain * p["SIM_BAT_SCALE"]
        return max(0.0, level - out.drained), out
    charging = landed_disarmed and level < 1.0 and (
        (mode == BAT_ON_PAD and on_pad) or mode == BAT_ANY_LANDED
    )
    if charging and mode != BAT_NEVER:
        out.charged = min(1.0 - level, p["SIM_BAT_CHARGE"] * dt)
        return level + out.charged, out
    return level, out


def voltage(level: float) -> float:
    """A 4S LiPo's voltage for a level (only for display; clients read the percentage)."""
    return 4 * (3.5 + 0.7 * max(0.0, min(1.0, level)))
