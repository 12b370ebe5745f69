"""The readable vehicle table the stub prints every few seconds (README demo)."""

from __future__ import annotations

from collections.abc import Iterable

from sitl_stub.vehicle import IN_AIR, LANDING, ON_GROUND, TAKING_OFF, SimVehicle

_LANDED = {ON_GROUND: "on ground", IN_AIR: "in air", TAKING_OFF: "taking off", LANDING: "landing"}


def table(sim_time: float, vehicles: Iterable[SimVehicle], links: dict[str, str], lag: float = 0.0) -> str:
    head = f"--- sim t={sim_time:8.1f}s" + (f"  (behind by {lag:.2f}s)" if lag > 0.05 else "")
    lines = [head, f"{'vehicle':<10}{'sys':>4}  {'mode':<9}{'state':<11}{'armed':<7}{'position (E, N, U) m':<24}{'battery':>8}  link"]
    for v in vehicles:
        pos = "({:6.1f}, {:6.1f}, {:5.1f})".format(*v.pos)
        bat = "DEAD" if v.dead else f"{v.level * 100:5.1f}%" + ("+" if v.charging else " ")
        lines.append(
            f"{v.id:<10}{v.sysid:>4}  {v.mode.name:<9}{_LANDED.get(v.landed_state, '?'):<11}"
            f"{'yes' if v.armed else 'no':<7}{pos:<24}{bat:>8}  {links.get(v.id, '')}"
        )
    return "\n".join(lines)
