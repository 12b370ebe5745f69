"""Every image is reported to the GCS as it is taken (ACW_IMAGE_TAKEN, acknowledged), the last
one before the task's result: the GCS stores inspection progress image by image, so a
halted or killed inspector's images are not taken again."""

from __future__ import annotations

import math

import pytest
from gcs_standin import GcsStandIn

from acw.link.lossy import LossyRelay
from acw.tasks import Assignment, Task, TaskType

pytestmark = pytest.mark.timeout(120)

WAYPOINTS = ((4.0, 0.0, 2.0), (4.1, 3.3, 2.7), (0.0, 3.0, 2.0))


async def test_every_image_is_reported_before_the_result(rig) -> None:
    await rig.start()
    task = Task("task_1", TaskType.INSPECT, waypoints=WAYPOINTS)
    await rig.gcs.send_queue(rig.vehicle.sysid, 3, [Assignment(task, agents=("uav_1",), waypoints=WAYPOINTS)])
    result = await rig.gcs.wait_for("ACW_TASK_RESULT", lambda f: f["task_id"] == "task_1", timeout=90)
    assert result["outcome"] == 0
    images = rig.gcs.messages("ACW_IMAGE_TAKEN")
    assert [m["task_id"] for m in images] == ["task_1"] * 3 and {m["queue_version"] for m in images} == {3}
    # The planned waypoints, in flying order (float32: within a millimetre).
    sent = [(m["wp_x"], m["wp_y"], m["wp_z"]) for m in images]
    assert all(math.dist(got, want) < 1e-3 for got, want in zip(sent, WAYPOINTS, strict=True))
    # Where the vehicle was: at the waypoint (the companion images within near_waypoint of it).
    near = rig.planner.thresholds.near_waypoint
    assert all(math.dist((m["x"], m["y"], m["z"]), w) <= near for m, w in zip(images, WAYPOINTS))
    # What the companion journaled is what the GCS heard, once each, all before the result.
    assert [tuple(e["waypoint"]) for e in rig.events("image")] == list(WAYPOINTS)
    order = [n for n, f in rig.gcs.received if n in ("ACW_IMAGE_TAKEN", "ACW_TASK_RESULT")]
    assert order == ["ACW_IMAGE_TAKEN"] * 3 + ["ACW_TASK_RESULT"]


async def test_an_image_the_gcs_never_acknowledged_is_sent_again_once_it_is_heard(rig) -> None:
    """The GCS falls silent while the drone images (the link cut both ways): the link layer
    gives up on the image (PeerLost), the companion keeps it and sends it again at the first
    planner beacon after the link is back — the GCS learns the waypoint is done."""
    gcs_port = rig.fleet.gcs_port
    relay: LossyRelay | None = None

    async def behind_relay(permit: bool | None = True) -> GcsStandIn:
        nonlocal relay
        rig.gcs = await GcsStandIn(0, rig.key, rig.speedup, auto_permit=permit,
                                   loss_timeout=rig.planner.timing.beacon_timeout).start()
        relay = LossyRelay(rig.gcs.ep.local_address, 0.0, 0.0, bind=("127.0.0.1", gcs_port))
        await relay.start()
        return rig.gcs

    rig.start_gcs = behind_relay  # type: ignore[method-assign]
    try:
        await rig.start()
        task = Task("task_1", TaskType.INSPECT, waypoints=WAYPOINTS[:1])
        await rig.gcs.send_queue(rig.vehicle.sysid, 1, [Assignment(task, agents=("uav_1",), waypoints=WAYPOINTS[:1])])
        await rig.wait_running("TakeImage", timeout=60)
        relay.loss_up = relay.loss_down = 1.0  # the GCS silent, and deaf to the companion
        lost = await rig.wait_event("uplink_lost", lambda e: e["message"] == "ACW_IMAGE_TAKEN", timeout=60)
        assert lost["again"] == "when the GCS is heard"
        assert rig.gcs.messages("ACW_IMAGE_TAKEN") == []
        relay.loss_up = relay.loss_down = 0.0
        got = await rig.gcs.wait_for("ACW_IMAGE_TAKEN", timeout=30)
        assert got["task_id"] == "task_1" and math.dist((got["wp_x"], got["wp_y"], got["wp_z"]), WAYPOINTS[0]) < 1e-3
    finally:
        if relay is not None:
            relay.close()
