"""The parameter table of one simulated vehicle (docs/design.md §2: REAL32 values).

PX4 names where PX4 has the parameter (so MAVSDK's get/set_takeoff_altitude and a
QGroundControl parameter list behave as with PX4), and SIM_* names for the stub's own
battery faker (thesis §4.4) and fault injection. Every value is REAL32 on the wire;
integer-valued parameters are rounded. Defaults of the speeds and battery rates come from
the shared EnergyModel so planner, companion and stub agree (acw.energy).
"""

from __future__ import annotations

from acw.energy import EnergyModel

# The table, the battery modes and the value encoding are the shared contract (acw.simparams);
# re-exported here for the stub's modules.
from acw.simparams import (  # noqa: F401
    BAT_ANY_LANDED,
    BAT_MODE_NAMES,
    BAT_NEVER,
    BAT_ON_PAD,
    BAT_STATIC,
    ParamError,
    ParamSpec,
    encode,
    f32,
    specs,
)


class Params:
    """Named values with PX4 semantics: lookup by name or index, REAL32 storage."""

    def __init__(self, energy: EnergyModel | None = None) -> None:
        self._specs = specs(energy or EnergyModel())
        self._index = {s.name: i for i, s in enumerate(self._specs)}
        self._values = [f32(s.default) for s in self._specs]

    def __len__(self) -> int:
        return len(self._specs)

    def __contains__(self, name: str) -> bool:
        return name in self._index

    def __getitem__(self, name: str) -> float:
        return self._values[self._index[name]]

    def spec(self, name: str) -> ParamSpec:
        return self._specs[self._index[name]]

    def names(self) -> list[str]:
        return [s.name for s in self._specs]

    def index_of(self, name: str) -> int:
        return self._index[name]

    def by_index(self, i: int) -> tuple[str, float]:
        return self._specs[i].name, self._values[i]

    def set(self, name: str, value: float) -> float:
        """Validate and store; returns the stored REAL32 value."""
        if name not in self._index:
            raise ParamError(f"unknown parameter {name!r}")
        v = encode(self._specs[self._index[name]], value)
        self._values[self._index[name]] = v
        return v

    def put(self, name: str, value: float) -> None:
        """Store a value the simulation itself computed (e.g. the live battery level)."""
        self._values[self._index[name]] = f32(value)
