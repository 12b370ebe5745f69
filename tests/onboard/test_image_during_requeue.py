"""An image whose hover a new queue interrupts (the same task re-sent, as a new object): the
image counts for the entry the companion now holds, and the part it ends is popped — no
waypoint is imaged twice (seen in long_inspection: the visited list was cleared by finishing
the old entry object, and the new one's waypoint was imaged again)."""

from __future__ import annotations

import asyncio

from acw.tasks import Assignment, Task, TaskOutcome, TaskType
from onboard.bt.nodes.actions import TakeImage
from tests.onboard.test_blackboard import RecordingUplink, ctx  # noqa: F401  (the fixture)


class Uplink(RecordingUplink):
    def image_taken(self, *a) -> None:
        self.sent.append(("image", *a))


def test_a_queue_received_during_the_hover_keeps_the_image_and_pops_the_new_entry(ctx):  # noqa: F811
    ctx.uplink = Uplink()
    wps = ((0.0, 0.0, 2.0), (10.0, 10.0, 2.0))
    task = Task("t_i", TaskType.INSPECT, waypoints=wps)
    ctx.set_queue(1, [Assignment(task, waypoints=wps)])
    ctx.visited[("t_i", "inspect")] = [wps[0]]  # the first image is done
    ctx.autopilot.position = wps[1]
    node = TakeImage("TakeImage", ctx)
    recharge = Assignment(Task("recharge_1", TaskType.RECHARGE, pad="charging_station_1", target_level=0.9))

    async def run() -> bool:
        hover = asyncio.ensure_future(node.run())
        await asyncio.sleep(0)
        # Mid-hover the GCS re-sends the task with a recharge after it, the share without the
        # waypoint it already has done (a replan plans only what is left).
        ctx.set_queue(2, [Assignment(task, waypoints=wps[1:]), recharge])
        return await asyncio.wait_for(hover, 30)

    assert asyncio.run(run())
    images = [m for m in ctx.uplink.sent if m[0] == "image"]
    assert len(images) == 1
    results = [m for m in ctx.uplink.sent if m[0] == "task_result"]
    assert results and results[0][1] == "t_i" and results[0][3] is TaskOutcome.SUCCESS
    # The inspection is off the queue (the new entry, not a stale object), the recharge is next.
    assert [e.id for e in ctx.queue] == ["recharge_1"]
