"""The runner's two levers: the operator's (GcsClient) and the simulator's (SIM_* params).

Operator actions go through `console.client.GcsClient`, the same signed exchanges as the
`acw task …` commands, so a campaign tests the real intake path. Simulator faults go to the
stub as PARAM_SET of its documented SIM_* parameters (battery faker, link cut, packet loss),
sent from the runner's telemetry socket: the stub treats that address as an extra output,
so the control traffic never steals PX4's partner lock from the GCS.
"""

from __future__ import annotations

import asyncio
from collections.abc import Callable
from typing import Any

from acw.config import Fleet
from acw.simctl import ControlError, ParamClient
from acw.simparams import BATTERY_MODES

# SIM_BAT_MODE values: the scenario's names → the stub's numbers (the shared contract).
BATTERY_MODE = BATTERY_MODES
# The runner's identity on the stub's GCS links (MAV_COMP_ID_MISSIONPLANNER, its own signing stream).
RUNNER_COMPID, RUNNER_LINK_ID = 190, 200
ATTEMPT_WALL = 0.5  # wall seconds to wait for the echo before sending again


class GcsControl:
    """A GcsClient that survives GCS restarts (it is reopened when the GCS comes back)."""

    def __init__(self, host: str, port: int, key: bytes | None, timeout: float = 5.0) -> None:
        self.host, self.port, self.key, self.timeout = host, port, key, timeout
        self.client: Any = None

    async def _get(self) -> Any:
        if self.client is None:
            from console.client import GcsClient

            self.client = GcsClient(self.host, self.port, key=self.key, timeout=self.timeout)
            await self.client.open()
        return self.client

    async def reset(self) -> None:
        if self.client is not None:
            try:
                await self.client.close()
            except Exception:
                pass
            self.client = None

    async def call(self, method: str, *args: Any) -> Any:
        c = await self._get()
        return await getattr(c, method)(*args)

    async def close(self) -> None:
        await self.reset()


class StubControl:
    """PARAM_SET of SIM_* parameters on each vehicle's GCS link, confirmed by PARAM_VALUE.

    The shared `acw.simctl.ParamClient`, sending from the runner's telemetry socket; the
    telemetry listener feeds it the PARAM_VALUE echoes (`on_param_value`)."""

    def __init__(self, fleet: Fleet, transport_getter: Callable[[], Any], key: bytes | None = None) -> None:
        self.fleet = fleet
        self.get_transport = transport_getter
        self.client = ParamClient(key, compid=RUNNER_COMPID, link_id=RUNNER_LINK_ID,
                                  sender=lambda data, addr: self.get_transport().sendto(data, addr))

    def on_param_value(self, sysid: int, name: str, value: float) -> None:
        """Fed by the telemetry listener with every PARAM_VALUE it sees."""
        self.client.on_param_value(sysid, name, value)

    async def set(self, vid: str, name: str, value: float, attempts: int = 6) -> bool:
        """True once the stub echoed the value; False if it did not answer or refused it."""
        try:
            await self.client.set(self.fleet.by_id(vid), name, float(value),
                                  timeout=attempts * ATTEMPT_WALL, retry=ATTEMPT_WALL)
        except ControlError:
            return False
        return True

    async def set_many(self, vids: list[str], name: str, value: float) -> list[str]:
        """Set on several vehicles; returns those that did not confirm."""
        results = await asyncio.gather(*(self.set(v, name, value) for v in vids))
        return [v for v, ok in zip(vids, results) if not ok]
