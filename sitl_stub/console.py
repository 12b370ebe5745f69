"""The readable vehicle table the stub prints every few seconds (README demo), and below it
who stands on which charging pad."""

from __future__ import annotations

from collections.abc import Iterable, Mapping, Sequence

from sitl_stub.vehicle import IN_AIR, LANDING, ON_GROUND, TAKING_OFF, SimVehicle

_LANDED = {ON_GROUND: "on ground", IN_AIR: "in air", TAKING_OFF: "taking off", LANDING: "landing"}


def table(sim_time: float, vehicles: Iterable[SimVehicle], links: dict[str, str], lag: float = 0.0,
          pads: Mapping[str, Sequence[SimVehicle]] | None = None) -> str:
    head = f"--- sim t={sim_time:8.1f}s" + (f"  (behind by {lag:.2f}s)" if lag > 0.05 else "")
    lines = [head, f"{'vehicle':<10}{'sys':>4}  {'mode':<9}{'state':<11}{'armed':<7}{'position (E, N, U) m':<24}{'battery':>8}  link"]
    for v in vehicles:
        pos = "({:6.1f}, {:6.1f}, {:5.1f})".format(*v.pos)
        bat = "DEAD" if v.dead else f"{v.level * 100:5.1f}%" + ("+" if v.charging else " ")
        lines.append(
            f"{v.id:<10}{v.sysid:>4}  {v.mode.name:<9}{_LANDED.get(v.landed_state, '?'):<11}"
            f"{'yes' if v.armed else 'no':<7}{pos:<24}{bat:>8}  {links.get(v.id, '')}"
        )
    if pads is not None:
        lines.append(pad_line(pads))
    return "\n".join(lines)


def pad_line(pads: Mapping[str, Sequence[SimVehicle]]) -> str:
    """Who stands on which pad: `pads: charging_station_1 uav_1(1) | charging_station_2 free | …`,
    a pad with two or more vehicles marked SHARED."""
    parts = []
    for name, on_it in pads.items():
        who = ", ".join(f"{v.id}({v.sysid})" for v in on_it) or "free"
        parts.append(f"{name} {who}" + (" SHARED" if len(on_it) > 1 else ""))
    return "pads: " + " | ".join(parts)
