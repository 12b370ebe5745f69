"""A queue that re-sends an inspection with only waypoints the drone has already imaged (a
replan that hands the rest to another drone before the GCS heard of the last image): the
companion reports the task done at once — it neither images a waypoint twice nor hovers at
the last one for ever (a hovering drone blocks the others' separation)."""

from __future__ import annotations

import pytest

from acw.tasks import Assignment, Task, TaskType

pytestmark = pytest.mark.timeout(120)

A, B = (4.0, 0.0, 2.0), (4.0, 30.0, 2.0)


def inspect(*assigned) -> Assignment:
    return Assignment(Task("task_1", TaskType.INSPECT, waypoints=(A, B)), agents=("uav_1", "uav_2"),
                      waypoints=tuple(assigned))


async def test_a_resent_inspection_already_imaged_is_reported_done(rig) -> None:
    await rig.start()
    await rig.gcs.send_queue(rig.vehicle.sysid, 1, [inspect(A, B)])
    first = await rig.wait_event("image", timeout=60)
    assert first["waypoint"] == list(A)
    await rig.gcs.send_queue(rig.vehicle.sysid, 2, [inspect(A)])  # B given to another drone
    result = await rig.gcs.wait_for("ACW_TASK_RESULT", lambda f: f["task_id"] == "task_1", timeout=60)
    assert result["outcome"] == 0 and result["queue_version"] == 2
    assert [e["waypoint"] for e in rig.events("image")] == [list(A)]
    await rig.wait_line("every assigned waypoint already imaged")
