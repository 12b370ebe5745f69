"""Simulation controls for the dashboard: the SITL stub's battery faker and link cuts.

The same SIM_* parameters the campaigns use, set through the shared client
`acw.simctl.set_param` (a signed PARAM_SET on the vehicle's GCS link, answered by the
PARAM_VALUE echo; it works while the vehicle's links are cut). Absent when flying real
vehicles.
"""

from __future__ import annotations

from acw.config import Fleet
from acw.simctl import set_param
from acw.simparams import SIM_BAT_LEVEL, SIM_LINK_CUT
from console.dashboard.model import Answer


class StubSimControls:
    """SimControls over `acw.simctl`."""

    def __init__(self, fleet: Fleet, *, key: bytes | None, host: str = "127.0.0.1", timeout: float = 3.0) -> None:
        self.fleet = fleet
        self.key = key
        self.host = host
        self.timeout = timeout

    async def _set(self, vehicle: str, name: str, value: float) -> Answer:
        if vehicle not in self.fleet.ids():
            return Answer("failed", f"{vehicle} is not in the fleet file")
        try:
            echo = await set_param(self.fleet.by_id(vehicle), name, value, key=self.key, host=self.host,
                                   timeout=self.timeout)
        except Exception as e:  # the stub did not answer or refused the value (ControlError, OSError)
            return Answer("failed", f"{name}={value:g} on {vehicle}: {e or type(e).__name__}")
        return Answer("ok", f"{name}={echo:g}")

    async def set_battery(self, vehicle: str, level: float) -> Answer:
        return await self._set(vehicle, SIM_BAT_LEVEL, max(0.0, min(1.0, level)))

    async def set_link(self, vehicle: str, up: bool) -> Answer:
        return await self._set(vehicle, SIM_LINK_CUT, 0.0 if up else 1.0)
