"""What the GCS says about each autopilot, from the real stub's telemetry: the PX4 flight mode
decoded from HEARTBEAT.custom_mode and the sim seconds since the last telemetry, in
`acw status --json`, and as the dashboard shows them."""

from __future__ import annotations

import asyncio
import time
from collections.abc import Callable
from typing import Any

import pytest

from acw.link.keys import load_key
from acw.status import AgentStatus
from console.client import GcsClient
from console.dashboard import fmt
from console.dashboard.model import DashboardAgent
from sitl_stub.server import Stub, StubConfig
from tests.gcs.scripted import GcsProcess

pytestmark = pytest.mark.timeout(120)

SPEEDUP = 10.0


async def agent_when(client: GcsClient, aid: str, pred: Callable[[dict[str, Any]], bool],
                     timeout: float = 15.0) -> dict[str, Any]:
    """The agent's entry of the first status document that satisfies pred (polled)."""
    deadline = time.monotonic() + timeout
    while True:
        a = next(x for x in (await client.status())["agents"] if x["id"] == aid)
        if pred(a):
            return a
        if time.monotonic() > deadline:
            raise AssertionError(f"{aid} never matched; last: {a}")
        await asyncio.sleep(0.05)


async def test_mode_and_telemetry_age_from_the_stub(tmp_path, world, fleet, key_file, gcs_planner):
    key = load_key(key_file)
    gcs = GcsProcess(tmp_path, fleet.gcs_port, key_file=key_file, speedup=SPEEDUP, planner_config=gcs_planner).start()
    try:
        await gcs.wait_event("listening")
        async with GcsClient("127.0.0.1", fleet.gcs_port, key=key, timeout=5) as client:
            before = next(a for a in (await client.status())["agents"] if a["id"] == "uav_1")
            assert before["mode"] is None and before["telemetry_age"] is None  # nothing heard yet
            async with Stub(StubConfig(world, fleet, key=key, speedup=SPEEDUP, vehicles=2)) as stub:
                a = await agent_when(client, "uav_1", lambda a: a["mode"] == "Hold")
                assert 0 <= a["telemetry_age"] < 3  # streams at 1..5 Hz sim
                view = DashboardAgent.of(AgentStatus.from_dict(a))
                assert view.mode == "Hold" and "Hold" in fmt.flight(view) and " ap " not in fmt.link(view).plain

                sim = stub.vehicle("uav_1")
                await stub.wait_until(sim.ready)  # PX4's boot-time health checks refuse arming until then
                assert sim.arm(stub.sim_time) == 0 and sim.takeoff(40.0) == 0
                await agent_when(client, "uav_1", lambda a: a["mode"] == "Takeoff")
                await agent_when(client, "uav_1", lambda a: a["mode"] == "Hold" and a["landed_state"] == 2)
                assert sim.land() == 0
                await agent_when(client, "uav_1", lambda a: a["mode"] == "Land")
                assert sim.rtl() == 0
                await agent_when(client, "uav_1", lambda a: a["mode"] == "RTL")
            # The stub is gone: the last mode stays, its age grows (sim seconds of the GCS).
            a = await agent_when(client, "uav_1", lambda a: a["telemetry_age"] > 5)
            assert a["mode"] == "RTL"
            view = DashboardAgent.of(AgentStatus.from_dict(a))
            assert " ap " in fmt.link(view).plain  # the dashboard flags the silent autopilot
    finally:
        gcs.stop()
