"""Replanning on the events of thesis §3.4 not covered by the Phase II run: a task failing at
the front of a queue (Code 4.5), a cancel, a human moved (relayed to the companions), the
learned energy model finding a running queue infeasible, and automatic permission."""

from __future__ import annotations

import asyncio
import socket

from acw.config import load_world
from acw.dialect import mavlink
from acw.link.keys import load_key
from acw.tasks import TaskOutcome
from tests.gcs.scripted import GcsProcess, ScriptedCompanion, cli

SPEEDUP = 10.0


async def test_event_replans(tmp_path, fleet, key_file, gcs_planner):
    port = fleet.gcs_port
    gcs = GcsProcess(tmp_path, port, key_file=key_file, speedup=SPEEDUP, extra=["--auto-permit", "2"], planner_config=gcs_planner).start()
    key = load_key(key_file)
    comps: list[ScriptedCompanion] = []
    try:
        await gcs.wait_event("listening")

        async def run(*args: str, expect: int = 0) -> str:
            rc, out, err = await cli(*args, port=port, key_file=key_file)
            assert rc == expect, out + err
            return out + err

        await asyncio.gather(
            run("task", "add", "deliver", "--id", "task_1", "--tool", "hammer", "--human", "human_target_2"),
            run("task", "add", "inspect", "--id", "task_2", "--wp", "0,0,2"),
            run("task", "add", "inspect", "--id", "task_3", "--wp", "5,5,2"))
        comps = [await ScriptedCompanion(fleet.by_id(a), port, key, SPEEDUP).start() for a in ("uav_1", "uav_2")]
        uav_1, uav_2 = comps
        await uav_1.wait_for(lambda c: c.ids[:1] == ["task_1"])
        await uav_2.wait_for(lambda c: c.queue != [])

        # A real failure of the task at the front: deleted, replanned.
        front = uav_2.ids[0]
        mark = gcs.mark()
        await uav_2.result(front, TaskOutcome.FAILURE, "camera failed")
        await gcs.wait_event("task_failed", lambda e: e["id"] == front, after=mark)
        await gcs.wait_event("plan", lambda e: "task_failed" in e["reasons"], after=mark)
        await uav_2.wait_for(lambda c: front not in c.ids)

        # Cancel: gone from every queue.
        other = ({"task_2", "task_3"} - {front}).pop()
        await run("task", "cancel", other)
        await asyncio.gather(*(c.wait_for(lambda c: other not in c.ids) for c in comps))

        # A human moved: relayed to the companions, replanned.
        mark = gcs.mark()
        await run("human", "move", "human_target_2", "-6", "14", "1.8")
        await gcs.wait_event("plan", lambda e: "human_moved" in e["reasons"], after=mark)
        await uav_1.wait_for(lambda c: c.humans.get("human_target_2") == (-6.0, 14.0, 1.8) or
                             abs(c.humans.get("human_target_2", (0, 0, 0))[0] + 6) < 1e-3)

        # Automatic permission after 2 sim seconds (--auto-permit).
        await uav_1.ask_permission("task_1")
        ev = await gcs.wait_event("permission_granted")
        assert ev["auto"] and ev["agent"] == "uav_1"
        await uav_1.wait_for(lambda c: c.permissions == ["task_1"])

        # Learned energy model: uav_1's autopilot reports a battery draining 20x faster than
        # planned while it flies task_1; the GCS notices the queue is no longer feasible.
        world = load_world()
        lat, lon, alt = world.origin.to_geodetic(fleet.by_id("uav_1").start)
        ap = mavlink.MAVLink(None, srcSystem=fleet.by_id("uav_1").sysid, srcComponent=1)
        sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        mark = gcs.mark()
        try:
            level = 100
            while level > 5:
                for msg in (mavlink.MAVLink_extended_sys_state_message(0, 2),
                            mavlink.MAVLink_global_position_int_message(0, int(lat * 1e7), int(lon * 1e7),
                                                                        int(alt * 1000), 3000, 0, 0, 0, 0),
                            mavlink.MAVLink_battery_status_message(0, 0, 0, 2000, [3800] * 10, -1, -1, -1, level)):
                    sock.sendto(msg.pack(ap), ("127.0.0.1", port))
                level -= 1
                await asyncio.sleep(0.05)  # 0.5 sim s: 2 %/s instead of the model's 0.1 %/s hover
                if any(e["event"] == "energy_infeasible" for e in gcs.events()[mark:]):
                    break
        finally:
            sock.close()
        ev = await gcs.wait_event("energy_infeasible", after=mark)
        assert ev["id"] == "uav_1" and ev["drain_ratio"] > 2
        await gcs.wait_event("plan", lambda e: "energy_infeasible" in e["reasons"], after=mark)
    finally:
        for c in comps:
            await c.stop()
        gcs.stop()
