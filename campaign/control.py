"""The runner's two levers: the operator's (GcsClient) and the simulator's (SIM_* params).

Operator actions go through `console.client.GcsClient`, the same signed exchanges as the
`acw task …` commands, so a campaign tests the real intake path. Simulator faults go to the
stub as PARAM_SET of its documented SIM_* parameters (battery faker, link cut, packet loss),
sent from the runner's telemetry socket: the stub treats that address as an extra output,
so the control traffic never steals PX4's partner lock from the GCS.
"""

from __future__ import annotations

import asyncio
import time
from typing import Any

from pymavlink.dialects.v20 import common as mavlink2

from acw.config import Fleet

# SIM_BAT_MODE values (sitl_stub/params.py): the scenario's names → the stub's numbers.
BATTERY_MODE = {"static": 0, "pad": 1, "anywhere": 2, "never": 3}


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
    """PARAM_SET of SIM_* parameters on each vehicle's GCS link, confirmed by PARAM_VALUE."""

    def __init__(self, fleet: Fleet, transport_getter: Any, key: bytes | None = None) -> None:
        self.fleet = fleet
        self.get_transport = transport_getter
        self.mav = mavlink2.MAVLink(None, srcSystem=255, srcComponent=190)
        if key is not None:
            self.mav.signing.secret_key = key
            self.mav.signing.link_id = 200
            self.mav.signing.sign_outgoing = True
            self.mav.signing.timestamp = int((time.time() - 1420070400) * 100000)
        self.values: dict[tuple[int, str], float] = {}
        self._changed = asyncio.Event()

    def on_param_value(self, sysid: int, name: str, value: float) -> None:
        """Fed by the telemetry listener with every PARAM_VALUE it sees."""
        self.values[(sysid, name)] = value
        self._changed.set()

    async def set(self, vid: str, name: str, value: float, attempts: int = 6) -> bool:
        v = self.fleet.by_id(vid)
        dest = ("127.0.0.1", v.stub_gcs_port)
        for _ in range(attempts):
            if self.mav.signing.sign_outgoing:
                self.mav.signing.timestamp = max(self.mav.signing.timestamp + 1,
                                                 int((time.time() - 1420070400) * 100000))
            msg = self.mav.param_set_encode(v.sysid, 1, name.encode(), float(value),
                                            mavlink2.MAV_PARAM_TYPE_REAL32)
            self.values.pop((v.sysid, name), None)
            self.get_transport().sendto(msg.pack(self.mav), dest)
            deadline = asyncio.get_running_loop().time() + 0.5
            while asyncio.get_running_loop().time() < deadline:
                if (v.sysid, name) in self.values:
                    return True
                self._changed.clear()
                try:
                    await asyncio.wait_for(self._changed.wait(), 0.1)
                except asyncio.TimeoutError:
                    pass
        return False

    async def set_many(self, vids: list[str], name: str, value: float) -> list[str]:
        """Set on several vehicles; returns those that did not confirm."""
        results = await asyncio.gather(*(self.set(v, name, value) for v in vids))
        return [v for v, ok in zip(vids, results) if not ok]
