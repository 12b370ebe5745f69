"""Inspection progress without sockets (gcs/service.py `on_image`, docs/gcs.md "Inspection
progress"): every image is matched to the task's waypoint, stored done at once and journaled;
a replan is asked for only when somebody else would fly to it; the last image ends the task;
bad reports change nothing; every later plan leaves the done waypoints out."""

from __future__ import annotations

import struct

import pytest

from acw.tasks import AcwType, IntakeResult, TaskOutcome, TaskState
from gcs.service import GcsService
from gcs.store import Store
from tests.gcs.test_blockages import ALL, IN_AIR, INSPECT, NEAR, events, owners_planner, wps
from tests.gcs.test_service import Clock, Rec

W1, W2, W3, W4 = ALL


def f32(p: tuple[float, ...]) -> tuple[float, ...]:
    """A point as ACW_IMAGE_TAKEN carries it (float32)."""
    return tuple(struct.unpack("<3f", struct.pack("<3f", *p)))


@pytest.fixture
def owners() -> dict[str, str]:
    return {}


@pytest.fixture
def svc(world, planner_config, tmp_path, owners):
    """uav_1 and uav_2 connected, task_2 (4 waypoints) planned whole for uav_1 (`owners` moves it)."""
    clock, out = Clock(), Rec()
    s = GcsService(world, planner_config, Store(tmp_path / "gcs.db"), planner=owners_planner(owners), outbox=out,
                   now=clock, quiet=True)
    s.clock, s.out, s.owners = clock, out, owners  # type: ignore[attr-defined]
    s.on_beacon("uav_1", AcwType.INSPECTION, 1, 191)
    s.on_beacon("uav_2", AcwType.INSPECTION, 2, 191)
    s.intake(INSPECT)
    s.flush()
    return s


def version(s: GcsService, agent: str) -> int:
    return s.registry.agents[agent].queue_version


def test_an_own_image_is_stored_at_once_and_replans_nothing(svc, tmp_path):
    svc.on_image("uav_1", "task_2", f32(W2), (10.2, 9.9, 2.1), queue_version=version(svc, "uav_1"))
    # Durable when the handler returns: another connection to the file sees it.
    assert Store(tmp_path / "gcs.db").get("task_2").done == (W2,)
    (ev,) = events(svc, "image")
    assert ev == {**ev, "agent": "uav_1", "task": "task_2", "waypoint": list(W2), "position": [10.2, 9.9, 2.1],
                  "new": True, "done": 1, "remaining": 3, "replan": ""}
    assert svc.flush() is None  # the inspector moves on by itself
    # The next replan, whatever asks for it, plans only what is left.
    svc.request_replan("manual")
    svc.flush()
    assert wps(svc, "uav_1") == [W1, W3, W4]
    st = svc.status_document().task("task_2")
    assert (st.waypoints_total, st.waypoints_done, st.done) == (4, 1, (W2,))


def test_the_nearest_waypoint_within_a_millimetre_is_matched(world, planner_config, tmp_path):
    """float32 cannot carry 10.1 exactly: the image still names the task's own waypoint."""
    s = GcsService(world, planner_config, Store(tmp_path / "gcs.db"), planner=owners_planner({}), now=Clock(),
                   quiet=True)
    exact = (10.1, 0.3, 2.7)
    s.intake({"id": "task_7", "type": "inspect", "waypoints": [list(exact), [10.1, 0.3, 2.702]]})
    assert f32(exact) != exact
    s.on_image("uav_1", "task_7", f32(exact))
    assert s.store.get("task_7").done == (exact,)
    s.on_image("uav_1", "task_7", (10.1, 0.3, 2.7035))  # 1.5 mm from the second: not it
    assert s.store.get("task_7").done == (exact,)
    (ignored,) = events(s, "image_ignored")
    assert ignored["reason"] == "no waypoint of the task within 0.001 m"


def test_an_image_of_a_waypoint_planned_for_another_agent_replans(svc):
    svc.on_image("uav_1", "task_2", W1, queue_version=version(svc, "uav_1"))
    svc.owners["task_2"] = "uav_2"  # e.g. uav_1 went to recharge: its waypoints go to uav_2
    svc.request_replan("battery_enough_false")
    svc.flush()
    assert wps(svc, "uav_2") == [W2, W3, W4] and wps(svc, "uav_1") == []
    # uav_1's image of W2, taken before it left, arrives late (a retry): uav_2 must not fly there.
    svc.out.queues.clear()
    svc.on_image("uav_1", "task_2", W2, queue_version=version(svc, "uav_1") - 1)
    assert events(svc, "image")[-1]["replan"] == "planned for uav_2"
    svc.flush()
    assert events(svc, "plan")[-1]["reasons"] == ["image"]
    assert wps(svc, "uav_2") == [W3, W4]
    assert [q[0] for q in svc.out.queues] == ["uav_2"]


def test_an_image_older_than_the_queue_its_agent_holds_replans(svc):
    """A companion that emptied its queue (or restarted) forgets its images: the queue the GCS
    sent it since may hold the waypoint, and it would fly there again."""
    old = version(svc, "uav_1")
    svc.on_task_result("uav_1", "task_2", TaskOutcome.HALTED, "planner_lost", queue_version=old)
    svc.flush()  # the same task again, in a new queue version
    assert version(svc, "uav_1") > old and wps(svc, "uav_1") == ALL
    svc.on_image("uav_1", "task_2", W3, queue_version=old)
    assert events(svc, "image")[-1]["replan"] == f"uav_1 was since sent queue version {version(svc, 'uav_1')}"
    svc.flush()
    assert wps(svc, "uav_1") == [W1, W2, W4]


def test_the_last_image_ends_the_task_and_its_late_result_is_harmless(svc, tmp_path):
    v = version(svc, "uav_1")
    for w in ALL[:3]:
        svc.on_image("uav_1", "task_2", w, queue_version=v)
    assert svc.flush() is None and svc.store.get("task_2").state is TaskState.RUNNING
    svc.on_image("uav_1", "task_2", W4, queue_version=v)  # then the inspector is killed: no result
    assert Store(tmp_path / "gcs.db").get("task_2").state is TaskState.SUCCEEDED
    (done,) = events(svc, "task_succeeded")
    assert done == {**done, "id": "task_2", "agent": "uav_1", "by": "images"}
    assert svc.registry.agents["uav_1"].queue == ()  # it pops the task itself
    svc.out.queues.clear()
    svc.flush()
    assert events(svc, "plan")[-1]["reasons"] == ["task_succeeded"] and svc.out.queues == []
    # The result that may still come changes nothing.
    svc.on_task_result("uav_1", "task_2", TaskOutcome.SUCCESS, queue_version=v)
    assert svc.flush() is None and svc.store.get("task_2").state is TaskState.SUCCEEDED
    assert events(svc, "task_result_ignored")[-1]["reason"] == "the task already succeeded"
    assert len(events(svc, "task_succeeded")) == 1
    st = svc.status_document().task("task_2")
    assert (st.waypoints_total, st.waypoints_done, st.done) == (4, 4, tuple(ALL))


@pytest.mark.parametrize("task, waypoint, reason", [
    ("task_9", W1, "unknown task"),
    ("task_2", (50.0, 50.0, 2.0), "no waypoint of the task within 0.001 m"),
    ("task_2", (float("nan"), 0.0, 2.0), "no waypoint of the task within 0.001 m"),
    ("task_1", W1, "not an inspection (deliver)"),
    ("task_3", W1, "the task already cancelled"),
])
def test_bad_images_are_journaled_and_change_nothing(svc, task, waypoint, reason):
    svc.intake({"id": "task_1", "type": "deliver", "tool": "hammer", "human": "human_target_2"})
    svc.intake({**INSPECT, "id": "task_3"})
    svc.cancel("task_3")
    svc.flush()
    before = [(t.id, t.state, t.done) for t in svc.store.tasks(live_only=False)]
    svc.on_image("uav_1", task, waypoint)
    (ev,) = events(svc, "image_ignored")
    assert (ev["agent"], ev["task"], ev["reason"]) == ("uav_1", task, reason)
    assert [(t.id, t.state, t.done) for t in svc.store.tasks(live_only=False)] == before
    assert svc.flush() is None and events(svc, "image") == []


def test_a_repeated_image_is_journaled_not_replanned(svc):
    svc.on_image("uav_2", "task_2", W1)
    svc.flush()  # planned for uav_1: replanned
    svc.on_image("uav_2", "task_2", W1)
    assert events(svc, "image")[-1]["new"] is False
    assert svc.flush() is None and svc.store.get("task_2").done == (W1,)


def test_a_restarted_companion_gets_a_queue_without_its_images(svc):
    for w in (W1, W2):
        svc.on_image("uav_1", "task_2", w, queue_version=version(svc, "uav_1"))
    svc.on_beacon("uav_1", AcwType.INSPECTION, 1, 191, session=98)
    svc.on_beacon("uav_1", AcwType.INSPECTION, 1, 191, session=99)  # a new session: restarted
    assert events(svc, "agent_restarted")
    svc.flush()
    assert wps(svc, "uav_1") == [W3, W4]
    assert events(svc, "queue_sent")[-1]["id"] == "uav_1"


def test_a_success_about_an_older_queue_counts_that_queues_share(svc):
    """A success that crossed a newer queue covers the share of the queue it is about, not the
    newer one's (which may hold more)."""
    svc.on_telemetry(7, position=(10.3, 10.0, 2.2), landed=IN_AIR)  # a companion-less vehicle at W2
    svc.tick()
    svc.flush()
    old = version(svc, "uav_1")
    assert wps(svc, "uav_1") == [W1, W3, W4]
    svc.on_telemetry(7, landed=1)  # gone: W2 comes back, to uav_1, in a newer queue
    svc.tick()
    svc.flush()
    assert version(svc, "uav_1") > old and wps(svc, "uav_1") == ALL
    svc.on_task_result("uav_1", "task_2", TaskOutcome.SUCCESS, queue_version=old)
    st = svc.store.get("task_2")
    assert st.state is not TaskState.SUCCEEDED and set(st.done) == {W1, W3, W4}
    assert events(svc, "task_progress")[-1]["remaining"] == 1


def test_after_a_gcs_restart_a_success_counts_only_the_images(svc, world, planner_config, tmp_path, owners):
    """The restarted GCS does not know the queue a retried result is about: the images say
    what the inspector did, the rest stays to do."""
    old = version(svc, "uav_1")
    svc.on_image("uav_1", "task_2", W1, queue_version=old)
    svc.store.close()
    s = GcsService(world, planner_config, Store(tmp_path / "gcs.db"), planner=owners_planner(owners), now=Clock(),
                   quiet=True)
    s.start()
    s.on_task_result("uav_1", "task_2", TaskOutcome.SUCCESS, queue_version=old)  # before uav_1's beacon
    st = s.store.get("task_2")
    assert st.state is not TaskState.SUCCEEDED and st.done == (W1,)
    assert events(s, "task_progress")[-1]["remaining"] == 3
    for w in (W2, W3, W4):
        s.on_image("uav_1", "task_2", w, queue_version=old)
    assert s.store.get("task_2").state is TaskState.SUCCEEDED


def test_progress_composes_with_withheld_waypoints(svc):
    """An inspector planned without a withheld waypoint, whose images cover part of its share:
    its success leaves the task open until the withheld one is flown too."""
    v = version(svc, "uav_1")
    svc.on_image("uav_1", "task_2", W1, queue_version=v)
    svc.on_telemetry(7, position=(10.3, 10.0, 2.2), landed=IN_AIR)  # a companion-less vehicle at W2 = NEAR
    svc.tick()
    svc.flush()
    assert NEAR == W2 and wps(svc, "uav_1") == [W3, W4]
    v = version(svc, "uav_1")
    svc.on_image("uav_1", "task_2", W3, queue_version=v)
    svc.on_task_result("uav_1", "task_2", TaskOutcome.SUCCESS, queue_version=v)
    st = svc.store.get("task_2")
    assert st.state is not TaskState.SUCCEEDED and set(st.done) == {W1, W3, W4}
    assert events(svc, "task_progress")[-1]["remaining"] == 1
    svc.on_telemetry(7, landed=1)  # the obstacle lands: W2 comes back, alone
    svc.tick()
    svc.flush()
    assert wps(svc, "uav_1") == [W2]
    svc.on_image("uav_1", "task_2", W2, queue_version=version(svc, "uav_1"))
    assert svc.store.get("task_2").state is TaskState.SUCCEEDED


def test_an_update_keeps_the_progress_of_the_waypoints_it_keeps(svc):
    svc.on_image("uav_1", "task_2", W1)
    svc.on_image("uav_1", "task_2", W2)
    answer = svc.intake({**INSPECT, "waypoints": [list(W2), list(W3), [5.0, 5.0, 2.0]]})
    assert answer.result is IntakeResult.UPDATED
    assert svc.store.get("task_2").done == (W2,)
    svc.flush()
    assert wps(svc, "uav_1") == [W3, (5.0, 5.0, 2.0)]
    # An update to waypoints that are all imaged already: nothing left to fly.
    answer = svc.intake({**INSPECT, "waypoints": [list(W2)]})
    assert answer.result is IntakeResult.UPDATED and "already imaged: the task succeeded" in answer.reason
    assert svc.store.get("task_2").state is TaskState.SUCCEEDED


def test_a_restarted_gcs_ends_a_task_imaged_whole(world, planner_config, tmp_path):
    """A database where every waypoint is done but the task is still open (an older GCS): the
    restarted GCS ends it instead of planning it whole again."""
    db = Store(tmp_path / "gcs.db")
    s = GcsService(world, planner_config, db, planner=owners_planner({}), now=Clock(), quiet=True)
    s.intake(INSPECT)
    db.mark_done_waypoints("task_2", ALL)
    db.close()
    s = GcsService(world, planner_config, Store(tmp_path / "gcs.db"), planner=owners_planner({}), now=Clock(),
                   quiet=True)
    s.start()
    assert s.store.get("task_2").state is TaskState.SUCCEEDED
    assert events(s, "gcs_started")[-1]["recovered"] == []
