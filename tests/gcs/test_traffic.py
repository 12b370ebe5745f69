"""The traffic relay for separation and the blockage rules, end to end (gcs/traffic.py,
gcs/service.py; docs/gcs.md "Traffic relay" and "Blockages"): the real stub's telemetry
joined with scripted companions' ACW_INTENT by a real `acw gcs` process.

- Every connected companion gets a picture (ACW_TRAFFIC) every beat, empty or not, with the
  echo of its own last intent seq; never itself. Vehicles standing on the ground are in it as
  LANDED, at their position, without a set-point (pads are shared).
- A request is echoed to its companion at once, and every picture built after it shows it to
  the others.
- An airborne vehicle without a companion stays in the picture as NO_COMPANION, with the last
  set-point its companion announced.
- ACW_BLOCKED is acknowledged and journaled; an inspection waypoint within the clearance of a
  hovering companion-less vehicle is left out of the plan until the vehicle has landed.
"""

from __future__ import annotations

import asyncio
import json
import math

import pytest

from acw.dialect import mavlink
from acw.link import codec
from acw.link.keys import load_key
from acw.separation import MoveState
from sitl_stub.server import Stub, StubConfig
from tests.gcs.scripted import GcsProcess, ScriptedCompanion, cli

pytestmark = pytest.mark.timeout(120)

SPEEDUP = 10.0


def off_beat(c: ScriptedCompanion, start: int, pred) -> list:
    """The pictures (from index `start`) matching pred that came with no planner beacon since
    the previous picture: relayed at once, not at the beat (which sends the beacon first)."""
    return [p for i, p in enumerate(c.pictures) if i >= max(1, start)
            and p.beacons == c.pictures[i - 1].beacons and pred(p)]


def entry(p, sysid: int):
    return next((e for e in p.entries if e.sysid == sysid), None)


async def test_relays_every_airborne_vehicle_with_state_priority_and_echo(tmp_path, world, fleet, key_file,
                                                                         gcs_planner):
    key = load_key(key_file)
    gcs = GcsProcess(tmp_path, fleet.gcs_port, key_file=key_file, speedup=SPEEDUP, planner_config=gcs_planner).start()
    comps: list[ScriptedCompanion] = []
    try:
        await gcs.wait_event("listening")
        async with Stub(StubConfig(world, fleet, key=key, speedup=SPEEDUP, vehicles=3)) as stub:
            comps = [await ScriptedCompanion(fleet.by_id(a), fleet.gcs_port, key, SPEEDUP).start()
                     for a in ("uav_1", "uav_2")]
            uav_1, uav_2 = comps
            flyer, lone = stub.vehicle("uav_2"), stub.vehicle("uav_3")  # uav_3: no companion
            s1, s2, s3 = (fleet.by_id(a).sysid for a in ("uav_1", "uav_2", "uav_3"))
            # Everyone on the ground: each companion gets a picture every beat, the others in it
            # as LANDED where they stand (their pads), companion or not.
            await uav_1.wait_for(lambda c: len(c.pictures) >= 3 and len(c.pictures[-1].entries) == 2, timeout=20)
            assert all(p.echo == 0 and s1 not in {e.sysid for e in p.entries} for p in uav_1.pictures)
            grounded = {e.sysid: e for e in uav_1.pictures[-1].entries}
            assert sorted(grounded) == [s2, s3]
            for s, vid in ((s2, "uav_2"), (s3, "uav_3")):
                assert (grounded[s].state, grounded[s].goal) == (MoveState.LANDED, None)
                assert math.dist(grounded[s].position, fleet.by_id(vid).start) < 0.2
            await stub.wait_until(lambda: flyer.ready() and lone.ready())  # PX4 refuses arming before
            assert flyer.arm(stub.now()) == 0 and flyer.takeoff(4.0) == 0
            goal = (5.0, 5.0, 4.0)
            await uav_1.wait_for(lambda c: s2 in c.traffic and c.traffic[s2].position[2] > 3.0, timeout=20)
            # Announced now, not before the climb: an intent older than 3 sim s (0.3 s wall
            # here) is stale, and the real companion repeats it every beacon.
            uav_2.intent(goal, MoveState.MOVING, seq=1, priority=2)
            await uav_1.wait_for(lambda c: c.traffic[s2].state is MoveState.MOVING, timeout=20)
            e = uav_1.traffic[s2]
            assert math.dist(e.position[:2], flyer.pos[:2]) < 0.5
            assert e.goal == pytest.approx(goal) and (e.state, e.priority) == (MoveState.MOVING, 2)
            await uav_2.wait_for(lambda c: c.echo_seq == 1)
            # The flyer is never its own traffic; uav_1 and uav_3 stand on their pads, LANDED.
            await stub.run_for(3)
            assert all(s2 not in {e.sysid for e in p.entries} for p in uav_2.pictures) and s1 not in uav_1.traffic
            assert {s: e.state for s, e in uav_2.traffic.items()} == {s1: MoveState.LANDED, s3: MoveState.LANDED}

            # A request is echoed to its companion at once (off the beat); every picture built
            # after it shows it to the others.
            n1, n2 = len(uav_1.pictures), len(uav_2.pictures)
            request = (5.0, 5.0, 2.0)
            uav_2.intent(request, MoveState.REQUESTING, seq=2, priority=2)
            await uav_2.wait_for(lambda c: off_beat(c, n2, lambda p: p.echo == 2))
            echoed = next(p for p in uav_2.pictures[n2:] if p.echo == 2)  # the first picture echoing seq 2
            assert all(p.echo < 2 for p in uav_2.pictures[n2:] if p.time_usec < echoed.time_usec)
            await uav_1.wait_for(lambda c: any(p.time_usec > echoed.time_usec for p in c.pictures[n1:]))
            later = [p for p in uav_1.pictures[n1:] if p.time_usec > echoed.time_usec]
            assert all(entry(p, s2).state is MoveState.REQUESTING and entry(p, s2).goal == pytest.approx(request)
                       for p in later)
            # Intents in a burst: the echo follows the last seq.
            for seq in (3, 4, 5):
                uav_2.intent(request, MoveState.MOVING, seq=seq, priority=2)
            await uav_2.wait_for(lambda c: c.echo_seq == 5)
            await stub.run_for(2)
            assert uav_2.echo_seq == 5 and uav_1.traffic[s2].state is MoveState.MOVING

            # A vehicle flying without a companion is relayed as NO_COMPANION.
            assert lone.arm(stub.now()) == 0 and lone.takeoff(3.0) == 0
            for c in (uav_1, uav_2):  # LANDED until it is airborne
                await c.wait_for(lambda c: c.traffic[s3].state is MoveState.NO_COMPANION, timeout=20)
            assert (uav_1.traffic[s3].state, uav_1.traffic[s3].goal) == (MoveState.NO_COMPANION, None)
            # A companion that dies leaves its vehicle in the picture, going where it was last sent.
            await uav_2.stop()
            await uav_1.wait_for(lambda c: s2 in c.traffic and c.traffic[s2].state is MoveState.NO_COMPANION,
                                 timeout=20)
            assert uav_1.traffic[s2].goal == pytest.approx(request) and uav_1.traffic[s2].priority == 2
            await gcs.wait_event("agent_lost", lambda e: e["id"] == "uav_2")
            await stub.run_for(2)
            assert uav_1.traffic[s2].state is MoveState.NO_COMPANION  # still airborne: never dropped

            # A hold is journaled once, and its end too.
            mark = gcs.mark()
            here = (-10.0, 10.0, 0.0)
            uav_1.intent(here, MoveState.HOLDING, seq=1)
            await gcs.wait_event("separation_hold", lambda e: e["id"] == "uav_1", after=mark)
            uav_1.intent(here, MoveState.MOVING, seq=2)
            await gcs.wait_event("separation_clear", lambda e: e["id"] == "uav_1", after=mark)
            assert sum(e["event"] == "separation_hold" for e in gcs.events()[mark:]) == 1
    finally:
        for c in comps:
            await c.stop()
        gcs.stop()
        await asyncio.sleep(0)


def planned_waypoints(c: ScriptedCompanion, task_id: str) -> list[tuple[float, ...]]:
    e = next((e for e in c.queue if e.id == task_id), None)
    return [] if e is None else [tuple(w) for w in (e.waypoints or e.task.waypoints)]


async def test_blocked_is_acknowledged_and_the_plan_goes_around_a_companionless_vehicle(
        tmp_path, world, fleet, key_file, gcs_planner):
    key = load_key(key_file)
    gcs = GcsProcess(tmp_path, fleet.gcs_port, key_file=key_file, speedup=SPEEDUP, planner_config=gcs_planner).start()
    comps: list[ScriptedCompanion] = []
    try:
        await gcs.wait_event("listening")
        async with Stub(StubConfig(world, fleet, key=key, speedup=SPEEDUP, vehicles=2)) as stub:
            uav_1 = await ScriptedCompanion(fleet.by_id("uav_1"), fleet.gcs_port, key, SPEEDUP).start()
            comps = [uav_1]
            lone = stub.vehicle("uav_2")  # flies without a companion
            s2 = fleet.by_id("uav_2").sysid
            await gcs.wait_event("agent_connected", lambda e: e["id"] == "uav_1")
            await stub.wait_until(lone.ready)
            assert lone.arm(stub.now()) == 0 and lone.takeoff(4.0) == 0
            await stub.wait_until(lambda: lone.pos[2] > 3.9, timeout=20)  # hovering over its pad (0, 20)
            near, far = (0.3, 20.0, 4.2), (10.0, 0.0, 2.0)
            for args in (("--id", "task_1", "--wp", "0.3,20,4.2", "--wp", "10,0,2"),
                         ("--id", "task_2", "--wp", "0,20.4,3.9")):
                code, out, err = await cli("task", "add", "inspect", *args, port=fleet.gcs_port, key_file=key_file)
                assert code == 0, err
            # The waypoint next to the hovering vehicle is not planned; the other one is.
            await uav_1.wait_for(lambda c: planned_waypoints(c, "task_1") == [far], timeout=20)
            assert "task_2" not in uav_1.ids
            withheld = await gcs.wait_event("waypoints_withheld", lambda e: "task_2" in e["withheld"])
            assert withheld["withheld"] == {"task_1": [list(near)], "task_2": [[0.0, 20.4, 3.9]]}
            code, out, err = await cli("status", "--json", port=fleet.gcs_port, key_file=key_file)
            assert code == 0, err
            doc = json.loads(out)
            (o,) = doc["obstacles"]
            assert (o["sysid"], o["cause"]) == (s2, "no_companion")
            assert o["withheld"] == {"task_1": [list(near)], "task_2": [[0.0, 20.4, 3.9]]}
            assert {"id": "task_2", "reason": f"waypoints blocked by vehicle {s2}"} in doc["pending"]

            # ACW_BLOCKED is acknowledged (send_acked returns) and journaled.
            mark = gcs.mark()
            await uav_1.blocked("task_1", s2, near, 31.5)
            ev = await gcs.wait_event("blocked", after=mark)
            assert (ev["agent"], ev["blocker"], ev["task"], ev["held"]) == ("uav_1", s2, "task_1", 31.5)
            assert ev["goal"] == pytest.approx(list(near))
            await gcs.wait_event("plan", lambda e: "blocked" in e["reasons"], after=mark)
            assert not any(e["event"] == "blocked_unresolved" for e in gcs.events()[mark:])

            # A hold beside an occupied pad says so (ACW_BLOCKED's reason and pad): journaled
            # with the pad, and a replan for it at once (GcsService.on_pad_blocked).
            mark = gcs.mark()
            pad = world.charging_pads["charging_station_2"]
            await uav_1.ep.send_acked(codec.make(
                "ACW_BLOCKED", target_system=255, target_component=190, task_id="recharge_1", blocker=s2,
                x=pad[0], y=pad[1], z=pad[2], held=30.5, reason=mavlink.ACW_BLOCKED_REASON_PAD_OCCUPIED,
                pad="charging_station_2"))
            ev = await gcs.wait_event("pad_blocked", after=mark)
            assert (ev["agent"], ev["pad"], ev["reason"], ev["blocker"], ev["task"]) == (
                "uav_1", "charging_station_2", "pad_occupied", s2, "recharge_1")
            await gcs.wait_event("plan", lambda e: "pad_blocked" in e["reasons"], after=mark)

            # Once the vehicle has landed, both tasks are planned again, whole.
            mark = gcs.mark()
            assert lone.land() == 0
            await uav_1.wait_for(lambda c: sorted(planned_waypoints(c, "task_1")) == sorted([near, far])
                                 and planned_waypoints(c, "task_2") == [(0.0, 20.4, 3.9)], timeout=30)
            # (each waypoint is released once the vehicle is out of its clearance on the way down)
            await gcs.wait_event("plan", lambda e: "obstacle cleared" in e["reasons"] and e["pending"] == {},
                                 after=mark)
            ended = await gcs.wait_event("blockage_ended", after=mark)
            # It left the point on its way down (or had landed by the next check).
            assert (ended["agent"], ended["blocker"]) == ("uav_1", s2) and ended["reason"] in ("left", "landed")
    finally:
        for c in comps:
            await c.stop()
        gcs.stop()
        await asyncio.sleep(0)
