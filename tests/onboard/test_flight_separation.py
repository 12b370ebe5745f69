"""Separation (docs/companion.md, "Separation"): a real companion flying the stub holds at
its layer while the GCS's relayed traffic (ACW_TRAFFIC from the stand-in) puts another
vehicle in the column it must descend through at the end of its leg — before it cruises
there, so it never waits over a spot another vehicle must leave — announces its set-points
(ACW_INTENT), and goes on when the way is clear, or after `max_hold` when it never clears."""

from __future__ import annotations

import pytest
import yaml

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
    await rig.gcs.wait_for("ACW_INTENT", lambda f: f["holding"] == 1)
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
    assert clear["held"] >= 10 and clear["gave_up"] is False
    # The descent was announced to the GCS before it was flown.
    await rig.gcs.wait_for("ACW_INTENT", lambda f: f["holding"] == 0 and abs(f["z"] - WAYPOINT[2]) < 1e-3
                           and abs(f["x"] - WAYPOINT[0]) < 1e-3)
    result = await rig.gcs.wait_for("ACW_TASK_RESULT", lambda f: f["task_id"] == "task_1")
    assert result["outcome"] == 0


async def test_gives_up_holding_after_max_hold(rig) -> None:
    data = yaml.safe_load(rig.planner_file.read_text())
    data["flight"]["max_hold"] = 6.0
    rig.planner_file.write_text(yaml.safe_dump(data))
    await rig.start()
    rig.gcs.traffic = [IN_THE_WAY]  # never moves away
    await rig.gcs.send_queue(rig.vehicle.sysid, 1, [inspect_one()])
    await rig.wait_event("separation_hold", timeout=60)
    clear = await rig.wait_event("separation_clear", timeout=60)
    assert clear["gave_up"] is True and 6.0 <= clear["held"] < 10.0
    await rig.wait_line("still in the way after 6 s; going on")
    await rig.wait_event("image", timeout=60)
