"""The traffic relay for separation (gcs/traffic.py, docs/companion.md "Separation"): the GCS
joins the real stub's telemetry (positions, landed state) with each companion's ACW_INTENT
and sends every companion the other airborne vehicles (ACW_TRAFFIC) — never itself, never a
landed vehicle — and journals when a companion holds for another."""

from __future__ import annotations

import asyncio
import math

import pytest

from acw.link.keys import load_key
from sitl_stub.server import Stub, StubConfig
from tests.gcs.scripted import GcsProcess, ScriptedCompanion

pytestmark = pytest.mark.timeout(120)

SPEEDUP = 10.0


async def test_relays_airborne_vehicles_with_their_set_points(tmp_path, world, fleet, key_file, gcs_planner):
    key = load_key(key_file)
    gcs = GcsProcess(tmp_path, fleet.gcs_port, key_file=key_file, speedup=SPEEDUP, planner_config=gcs_planner).start()
    comps: list[ScriptedCompanion] = []
    try:
        await gcs.wait_event("listening")
        async with Stub(StubConfig(world, fleet, key=key, speedup=SPEEDUP, vehicles=2)) as stub:
            comps = [await ScriptedCompanion(fleet.by_id(a), fleet.gcs_port, key, SPEEDUP).start()
                     for a in ("uav_1", "uav_2")]
            uav_1, uav_2 = comps
            flyer = stub.vehicle("uav_2")
            s1, s2 = fleet.by_id("uav_1").sysid, fleet.by_id("uav_2").sysid
            # Both on the ground: nobody is traffic.
            await stub.run_for(3)
            assert uav_1.traffic == {} and uav_2.traffic == {}
            await stub.wait_until(flyer.ready)  # PX4's boot-time health checks refuse arming until then
            assert flyer.arm(stub.now()) == 0 and flyer.takeoff(4.0) == 0
            goal = (5.0, 5.0, 4.0)
            uav_2.intent(goal)
            await uav_1.wait_for(lambda c: s2 in c.traffic and c.traffic[s2][0][2] > 3.0, timeout=20)
            pos, relayed_goal = uav_1.traffic[s2]
            assert math.dist(pos[:2], flyer.pos[:2]) < 0.5
            assert relayed_goal == pytest.approx(goal)
            # The flyer is told about nobody: it is not its own traffic, uav_1 is landed.
            await stub.run_for(3)
            assert uav_2.traffic == {}
            assert s1 not in uav_1.traffic
            # A hold is journaled once, and its end too.
            mark = gcs.mark()
            uav_2.intent(goal, holding=True)
            await gcs.wait_event("separation_hold", lambda e: e["id"] == "uav_2", after=mark)
            uav_2.intent(goal, holding=False)
            await gcs.wait_event("separation_clear", lambda e: e["id"] == "uav_2", after=mark)
            assert sum(e["event"] == "separation_hold" for e in gcs.events()[mark:]) == 1
    finally:
        for c in comps:
            await c.stop()
        gcs.stop()
        await asyncio.sleep(0)
