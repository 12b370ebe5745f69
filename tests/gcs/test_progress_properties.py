"""Waypoint progress with the real planner (hypothesis): whatever the images, their order, the
agents that took them, the results and the replans between them, no queue the GCS sends ever
holds a waypoint already done, and every waypoint not done is planned for somebody (or the
task is pending with a reason) — a long inspection cut around recharges included."""

from __future__ import annotations

from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from acw.tasks import AcwType, TaskOutcome, TaskState, TaskType
from gcs.service import GcsService
from gcs.store import Store
from tests.gcs.test_images import f32
from tests.gcs.test_service import Clock, Rec

# 30 waypoints along a 60 m row, 4 m up: more than one battery for one inspector.
ROW = [(-30.0 + 2.0 * i, -20.0, 4.0) for i in range(30)]
TASK = {"id": "row", "type": "inspect", "waypoints": [list(w) for w in ROW]}

step = st.one_of(
    st.tuples(st.just("image"), st.sampled_from(["uav_1", "uav_2", "uav_3"]), st.integers(0, len(ROW) - 1)),
    st.tuples(st.just("success"), st.sampled_from(["uav_1", "uav_2", "uav_3"]), st.just(0)),
    st.tuples(st.just("halt"), st.sampled_from(["uav_1", "uav_2", "uav_3"]), st.just(0)),
    st.tuples(st.just("replan"), st.just(""), st.just(0)),
)


def _queued(s: GcsService) -> list[tuple[float, ...]]:
    return [tuple(w) for a in s.registry.connected() for e in a.queue or () if e.id == "row" for w in e.waypoints]


def test_no_queue_ever_holds_a_done_waypoint(world, planner_config, tmp_path_factory):
    @settings(max_examples=30, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
    @given(st.lists(step, min_size=1, max_size=25))
    def run(steps):
        db = tmp_path_factory.mktemp("progress") / "gcs.db"
        s = GcsService(world, planner_config, Store(db), outbox=Rec(), now=Clock(), quiet=True)
        for n in (1, 2, 3):
            s.on_beacon(f"uav_{n}", AcwType.INSPECTION, n, 191)
        s.intake(TASK)
        s.flush()
        for kind, agent, i in steps:
            before = {a.id: a.queue_version for a in s.registry.connected()}
            version = s.registry.agents[agent].queue_version if agent else None
            if kind == "image":
                s.on_image(agent, "row", f32(ROW[i]), queue_version=version)
            elif kind == "success":
                s.on_task_result(agent, "row", TaskOutcome.SUCCESS, queue_version=version)
            elif kind == "halt":
                s.on_task_result(agent, "row", TaskOutcome.HALTED, "replan", queue_version=version)
            else:
                s.request_replan("manual")
            s.flush()
            st_ = s.store.get("row")
            done = set(st_.done)
            # A queue sent now holds no done waypoint (the inspector's own queue, not resent
            # after its image, still lists it: the companion moved past it by itself).
            for a in s.registry.connected():
                if a.queue_version != before.get(a.id):
                    again = done & {tuple(w) for e in a.queue or () if e.id == "row" for w in e.waypoints}
                    assert not again, f"{a.id} sent done waypoints again: {sorted(again)}"
            queued = [w for w in _queued(s) if w not in done]
            if st_.state.final:
                assert st_.state is TaskState.SUCCEEDED and done == set(ROW)
                continue
            left = [w for w in ROW if w not in done]
            # Everything left is planned once (parts across recharges included), or the task waits.
            assert sorted(queued) == sorted(left) or "row" in {t for t, _ in s.last_plan.pending}, \
                (len(queued), len(left))

    run()


def test_parts_of_one_inspection_are_popped_one_at_a_time(world, planner_config, tmp_path):
    """A finished part leaves the agent's other parts of the task in the mirror."""
    from dataclasses import replace

    config = replace(planner_config, energy=replace(planner_config.energy, hover_per_s=0.004))  # short batteries
    s = GcsService(world, config, Store(tmp_path / "gcs.db"), outbox=Rec(), now=Clock(), quiet=True)
    s.on_beacon("uav_1", AcwType.INSPECTION, 1, 191)
    s.intake(TASK)
    s.flush()
    q = s.registry.agents["uav_1"].queue
    parts = [e for e in q if e.id == "row"]
    assert len(parts) >= 2 and any(e.type is TaskType.RECHARGE for e in q)
    for w in parts[0].waypoints:
        s.on_image("uav_1", "row", f32(w), queue_version=s.registry.agents["uav_1"].queue_version)
    s.on_task_result("uav_1", "row", TaskOutcome.SUCCESS, queue_version=s.registry.agents["uav_1"].queue_version)
    left = [e for e in s.registry.agents["uav_1"].queue or () if e.id == "row"]
    assert left and left[0].waypoints == parts[1].waypoints
    assert not s.store.get("row").state.final
