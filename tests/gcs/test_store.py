"""SQLite persistence: Code 4.2's update semantics survive a reopen, arrival order is kept,
counters keep growing across restarts, events are journaled."""

from __future__ import annotations

from acw.tasks import IntakeResult, Task, TaskState, TaskType
from gcs.store import Store

D = Task("task_1", TaskType.DELIVER, tool="hammer", human="human_target_1")
I = Task("task_2", TaskType.INSPECT, waypoints=((0.0, 0.0, 2.0), (10.0, 10.0, 2.0)))  # noqa: E741
M = Task("task_3", TaskType.MONITOR, human="human_target_1", distance=1.5, number=4)


def test_intake_order_update_replace_and_reopen(tmp_path):
    db = tmp_path / "gcs.db"
    s = Store(db)
    assert [s.intake(t)[0] for t in (D, I, M)] == [IntakeResult.ACCEPTED] * 3
    # Same id and type: updated in place (keeps its arrival order).
    assert s.intake(Task("task_2", TaskType.INSPECT, waypoints=((1.0, 1.0, 1.0),)))[0] is IntakeResult.UPDATED
    # Same id, other type: replaced, goes to the back like a new task.
    res, old = s.intake(Task("task_1", TaskType.MONITOR, human="human_target_2", distance=2, number=1))
    assert res is IntakeResult.REPLACED and old.task.type is TaskType.DELIVER
    s.set_state("task_3", TaskState.SUCCEEDED)
    s.close()
    s = Store(db)
    assert [t.id for t in s.tasks()] == ["task_2", "task_1"]
    assert s.get("task_2").task.waypoints == ((1.0, 1.0, 1.0),)
    assert [t.id for t in s.tasks(live_only=False)] == ["task_2", "task_3", "task_1"]
    # A finished task's id may be reused: a new task.
    assert s.intake(M)[0] is IntakeResult.ACCEPTED


def test_done_waypoints_give_the_remaining_view(tmp_path):
    s = Store(tmp_path / "gcs.db")
    s.intake(I)
    st = s.mark_done_waypoints("task_2", [(10.0, 10.0, 2.0)])
    assert st.remaining().waypoints == ((0.0, 0.0, 2.0),)
    assert st.task.waypoints == I.waypoints  # the operator's task is never overwritten


def test_counters_events_plan_humans_survive(tmp_path):
    db = tmp_path / "gcs.db"
    s = Store(db)
    assert [s.next_counter("queue_version") for _ in range(3)] == [1, 2, 3]
    s.append_event("plan", {"changed": ["uav_1"]})
    s.save_plan(4, {"queues": {"uav_1": []}})
    s.set_human("human_target_1", (1.0, 2.0, 3.0))
    s.close()
    s = Store(db)
    assert s.next_counter("queue_version") == 4
    assert s.events()[0]["event"] == "plan" and s.events()[0]["changed"] == ["uav_1"]
    assert s.load_plan() == (4, {"queues": {"uav_1": []}})
    assert s.humans() == {"human_target_1": (1.0, 2.0, 3.0)}
