"""The static scene a run takes place in: origin, bounds, pads, stations, tools, humans, towers.

A domain model shared by the planner, the companions, the stub and the energy model; the
YAML loader (acw.config) builds it from `world.yaml`. Pure: no I/O, no clocks.
"""

from __future__ import annotations

from dataclasses import dataclass, field

from acw.geometry import GeoOrigin, Vec3


@dataclass(frozen=True)
class Tool:
    id: str
    mass: float  # kg
    station: str


@dataclass(frozen=True)
class Tower:
    id: str
    position: Vec3
    height: float


@dataclass(frozen=True)
class World:
    """The static scene of thesis §5 in local ENU metres from `origin`."""

    origin: GeoOrigin
    bounds_min: Vec3
    bounds_max: Vec3
    charging_pads: dict[str, Vec3]
    parking_stations: dict[str, Vec3]
    tool_stations: dict[str, Vec3]
    tools: dict[str, Tool]
    humans: dict[str, Vec3]
    towers: dict[str, Tower] = field(default_factory=dict)
    source: str = "<memory>"

    def in_bounds(self, p: Vec3) -> bool:
        return all(lo <= c <= hi for c, lo, hi in zip(p, self.bounds_min, self.bounds_max))

    def tool_position(self, tool_id: str) -> Vec3:
        return self.tool_stations[self.tools[tool_id].station]

    def place(self, name: str) -> Vec3:
        """Any named place: pad, parking or tool station, human, tower."""
        for table in (self.charging_pads, self.parking_stations, self.tool_stations, self.humans):
            if name in table:
                return table[name]
        if name in self.towers:
            return self.towers[name].position
        raise KeyError(name)
