"""Separation (docs/companion.md, "Separation"): a real companion flying the stub holds at
its layer while the GCS's relayed traffic (ACW_TRAFFIC from the stand-in) puts another
vehicle in the column it must descend through at the end of its leg — before it cruises
there, so it never waits over a spot another vehicle must leave — announces its set-points
(ACW_INTENT), flies a part of a leg only once the GCS has echoed its request, and never
gives a hold up: after `max_hold` it reports the blockage (ACW_BLOCKED) and keeps holding."""

from __future__ import annotations

import pytest
import yaml

from acw.dialect import mavlink
from acw.tasks import Assignment, Task, TaskType

pytestmark = pytest.mark.timeout(120)

WAYPOINT = (4.0, 0.0, 2.0)  # away from pads and stations, where vertical moves are never held
# Another vehicle hovering in the column over the waypoint, between this vehicle's layer
# (3.5 m, instance 0) and the waypoint: the cruise at 3.5 m is clear (0.5 m above it), the
# descent is not.
IN_THE_WAY = (99, (4.2, 0.0, 2.9), None)
ELSEWHERE = (99, (30.0, 30.0, 3.0), None)


def inspect_one() -> Assignment:
    return Assignment(Task("task_1", TaskType.INSPECT, waypoints=(WAYPOINT,)), agents=("uav_1",),
                      waypoints=(WAYPOINT,))


async def test_holds_its_layer_until_the_column_is_clear(rig) -> None:
    await rig.start()
    rig.gcs.traffic = [IN_THE_WAY]
    await rig.gcs.send_queue(rig.vehicle.sysid, 1, [inspect_one()])
    hold = await rig.wait_event("separation_hold", timeout=60)
    assert hold["blocker"] == "vehicle 99"
    assert hold["goal"] == list(WAYPOINT)
    await rig.gcs.wait_for("ACW_INTENT", lambda f: f["state"] == mavlink.ACW_MOVE_STATE_HOLDING)
    # Held at its layer where the leg starts, not over the occupied column: no cruise, no
    # descent, no image, for as long as the other stays.
    await rig.stub.run_for(10)
    assert rig.distance_to(WAYPOINT) > 10
    assert abs(rig.sim.pos[2] - 3.5) < 0.3, rig.sim.pos
    assert not rig.events("image")
    rig.gcs.traffic = [ELSEWHERE]
    image = await rig.wait_event("image", timeout=60)
    assert image["waypoint"] == list(WAYPOINT)
    clear = rig.events("separation_clear")[0]
    assert clear["held"] >= 10
    # The descent was asked for, then announced as flown, before the image.
    intents = [f for name, f in rig.gcs.received if name == "ACW_INTENT"
               and abs(f["z"] - WAYPOINT[2]) < 1e-3 and abs(f["x"] - WAYPOINT[0]) < 1e-3]
    states = [f["state"] for f in intents]
    assert mavlink.ACW_MOVE_STATE_REQUESTING in states and mavlink.ACW_MOVE_STATE_MOVING in states
    assert states.index(mavlink.ACW_MOVE_STATE_REQUESTING) < states.index(mavlink.ACW_MOVE_STATE_MOVING)
    result = await rig.gcs.wait_for("ACW_TASK_RESULT", lambda f: f["task_id"] == "task_1")
    assert result["outcome"] == 0


async def test_a_hold_is_never_given_up_it_is_reported(rig) -> None:
    data = yaml.safe_load(rig.planner_file.read_text())
    data["flight"]["max_hold"] = 6.0
    rig.planner_file.write_text(yaml.safe_dump(data))
    await rig.start()
    rig.gcs.traffic = [IN_THE_WAY]  # stays until the test moves it
    await rig.gcs.send_queue(rig.vehicle.sysid, 1, [inspect_one()])
    await rig.wait_event("separation_hold", timeout=60)
    first = await rig.gcs.wait_for("ACW_BLOCKED", lambda f: True, timeout=60)
    assert first["blocker"] == 99 and first["task_id"] == "task_1"
    assert (first["x"], first["y"], first["z"]) == pytest.approx(WAYPOINT) and first["held"] >= 6.0
    # Reported again while it lasts, and the vehicle keeps holding: no descent, no image.
    await rig.gcs.wait_for("ACW_BLOCKED", lambda f: f["held"] >= 12.0, timeout=60)
    assert rig.distance_to(WAYPOINT) > 10 and abs(rig.sim.pos[2] - 3.5) < 0.3, rig.sim.pos
    assert not rig.events("image") and not rig.events("separation_clear")
    await rig.wait_line("holding, asked the GCS to resolve it")
    rig.gcs.traffic = [ELSEWHERE]
    await rig.wait_event("image", timeout=60)
    assert rig.events("separation_clear")[0]["escalated"] is True


async def test_no_move_without_the_gcs_echo_of_its_request(rig) -> None:
    """A GCS that never relays the request (no echo): the way looks clear, but the vehicle
    does not fly the cruise and descent it asked for — it holds and reports."""
    data = yaml.safe_load(rig.planner_file.read_text())
    data["flight"]["max_hold"] = 6.0
    rig.planner_file.write_text(yaml.safe_dump(data))
    await rig.start()
    rig.gcs.echoing = False
    rig.gcs.traffic = [ELSEWHERE]
    await rig.gcs.send_queue(rig.vehicle.sysid, 1, [inspect_one()])
    await rig.gcs.wait_for("ACW_INTENT", lambda f: f["state"] == mavlink.ACW_MOVE_STATE_REQUESTING, timeout=60)
    blocked = await rig.gcs.wait_for("ACW_BLOCKED", lambda f: True, timeout=60)
    assert blocked["blocker"] == 0  # nobody in the way: the request was never confirmed
    assert rig.distance_to(WAYPOINT) > 10 and not rig.events("image")
    rig.gcs.echoing = True
    await rig.wait_event("image", timeout=60)
