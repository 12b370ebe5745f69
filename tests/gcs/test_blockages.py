"""The blockage rules without sockets (gcs/service.py, docs/gcs.md "Blockages"): inspection
waypoints within the clearance of an obstacle — an airborne vehicle without a live
companion, or a reported blocker still at the blocked point — are withheld from the
planner's input, come back once the obstacle is gone, and are never marked done meanwhile."""

from __future__ import annotations

from collections.abc import Mapping

import pytest

from acw.status import ObstacleStatus
from acw.tasks import AcwType, Assignment, TaskOutcome, TaskState, TaskType
from gcs.planner import Plan, Snapshot
from gcs.service import GcsService
from gcs.store import Store
from tests.gcs.test_service import Clock, Rec

IN_AIR, ON_GROUND = 2, 1
INSPECT = {"id": "task_2", "type": "inspect", "waypoints": [[0, 0, 2], [10, 10, 2], [0, 10, 4], [10, 0, 2]]}
ALL = [(0.0, 0.0, 2.0), (10.0, 10.0, 2.0), (0.0, 10.0, 4.0), (10.0, 0.0, 2.0)]
NEAR = (10.0, 10.0, 2.0)


def owners_planner(owners: Mapping[str, str]):
    """Every task to the agent `owners` names (default uav_1), inspections with the waypoints
    the snapshot gives (so a test sees exactly what was withheld)."""

    def plan(snapshot: Snapshot, policy: str) -> Plan:
        queues: dict[str, list[Assignment]] = {a.id: [] for a in snapshot.agents}
        for t in snapshot.tasks:
            aid = owners.get(t.id, "uav_1")
            if aid in queues:
                queues[aid].append(Assignment(t, (aid,), waypoints=t.waypoints))
        return Plan(policy, {k: tuple(v) for k, v in queues.items()}, (), objective=0.0)

    return plan


@pytest.fixture
def owners() -> dict[str, str]:
    return {}


@pytest.fixture
def svc(world, planner_config, tmp_path, owners):
    clock, out = Clock(), Rec()
    s = GcsService(world, planner_config, Store(tmp_path / "gcs.db"), planner=owners_planner(owners), outbox=out,
                   now=clock, quiet=True)
    s.clock, s.out = clock, out  # type: ignore[attr-defined]
    s.on_beacon("uav_1", AcwType.INSPECTION, 1, 191)
    s.on_beacon("uav_2", AcwType.INSPECTION, 2, 191)
    s.intake(INSPECT)
    s.flush()
    return s


def wps(s: GcsService, agent: str, task: str = "task_2") -> list[tuple[float, ...]]:
    e = next((e for e in s.registry.agents[agent].queue or () if e.id == task), None)
    return [] if e is None else list(e.waypoints)


def events(s: GcsService, name: str) -> list[dict]:
    return [e for e in s.store.events(0, 10_000) if e["event"] == name]


def last_plan(s: GcsService) -> dict:
    return events(s, "plan")[-1]


def test_a_companionless_vehicle_at_a_waypoint_withholds_it_until_it_lands(svc):
    assert wps(svc, "uav_1") == ALL
    svc.on_telemetry(7, position=(10.3, 10.0, 2.2), landed=IN_AIR)  # no agent flies sysid 7
    svc.tick()
    svc.flush()
    assert wps(svc, "uav_1") == [w for w in ALL if w != NEAR]
    assert last_plan(svc)["reasons"] == ["obstacle"]
    (ev,) = events(svc, "waypoints_withheld")
    assert ev["added"] == 1 and ev["withheld"] == {"task_2": [list(NEAR)]}
    assert ev["obstacles"] == [{"sysid": 7, "cause": "no_companion", "position": [10.3, 10.0, 2.2]}]
    assert svc.status_document().obstacles == (
        ObstacleStatus(7, (10.3, 10.0, 2.2), "no_companion", (), {"task_2": (NEAR,)}),)
    svc.tick()
    assert svc.flush() is None  # nothing changed: no replan
    svc.on_telemetry(7, landed=ON_GROUND)
    svc.tick()
    svc.flush()
    assert wps(svc, "uav_1") == ALL
    assert last_plan(svc)["reasons"] == ["obstacle cleared"]
    assert svc.status_document().obstacles == ()


@pytest.mark.parametrize("where, withheld", [
    ((10.9, 10.0, 2.0), True),  # 0.9 m across, same height
    ((10.0, 10.0, 2.45), True),  # just above
    ((10.0, 10.0, 6.0), True),  # hovering 4 m above: the descent onto the point passes it
    ((10.5, 10.0, 0.8), True),  # below it: the climb away passes it
    ((11.1, 10.0, 2.0), False),  # 1.1 m across: clear at any height
    ((11.1, 10.0, 6.0), False),
])
def test_a_point_is_blocked_by_anything_in_its_column(svc, where, withheld):
    """A waypoint is reached and left vertically: a vehicle within the horizontal clearance
    of its column, at any height, is in the way."""
    svc.on_telemetry(7, position=where, landed=IN_AIR)
    assert svc.check_obstacles() is withheld
    assert (NEAR in svc.withheld.get("task_2", {})) is withheld


def test_a_vehicle_with_a_live_companion_is_no_obstacle_and_one_silent_for_30_s_is_gone(svc):
    svc.on_telemetry(2, position=NEAR, landed=IN_AIR)  # uav_2's own vehicle: it has a companion
    assert not svc.check_obstacles() and svc.withheld == {}
    svc.on_telemetry(7, position=NEAR, landed=IN_AIR)
    assert svc.check_obstacles()
    svc.clock.t = 31.0
    for a in ("uav_1", "uav_2"):
        svc.on_beacon(a, AcwType.INSPECTION, int(a[-1]), 191)
    assert svc.check_obstacles() and svc.withheld == {}  # no telemetry for 31 s: gone


def test_a_task_with_every_waypoint_withheld_waits_pending_with_the_reason(svc):
    svc.intake({"id": "task_4", "type": "inspect", "waypoints": [list(NEAR)]})
    svc.flush()
    assert wps(svc, "uav_1", "task_4") == [NEAR]
    svc.on_telemetry(7, position=NEAR, landed=IN_AIR)
    svc.tick()
    svc.flush()
    st = svc.store.get("task_4")
    assert (st.state, st.reason) == (TaskState.PENDING, "waypoints blocked by vehicle 7")
    assert last_plan(svc)["pending"] == {"task_4": "waypoints blocked by vehicle 7"}
    assert "task_4" not in [e.id for e in svc.registry.agents["uav_1"].queue]
    assert wps(svc, "uav_1") == [w for w in ALL if w != NEAR]
    svc.on_telemetry(7, position=(30.0, 30.0, 5.0))  # it flew on
    svc.tick()
    svc.flush()
    assert svc.store.get("task_4").state in (TaskState.RUNNING, TaskState.ASSIGNED)
    assert wps(svc, "uav_1", "task_4") == [NEAR] and last_plan(svc)["pending"] == {}


def test_a_withheld_waypoint_is_never_marked_done_and_is_flown_once_cleared(svc):
    svc.on_telemetry(7, position=NEAR, landed=IN_AIR)
    svc.tick()
    svc.flush()
    v = svc.registry.agents["uav_1"].queue_version
    svc.on_task_result("uav_1", "task_2", TaskOutcome.SUCCESS, queue_version=v)  # flew the three it had
    st = svc.store.get("task_2")
    assert st.state is not TaskState.SUCCEEDED and NEAR not in st.done and len(st.done) == 3
    assert events(svc, "task_progress")[-1]["remaining"] == 1
    svc.flush()
    assert svc.store.get("task_2").reason == "waypoints blocked by vehicle 7"
    svc.on_telemetry(7, position=NEAR, landed=ON_GROUND)
    svc.tick()
    svc.flush()
    assert wps(svc, "uav_1") == [NEAR]
    v = svc.registry.agents["uav_1"].queue_version
    svc.on_task_result("uav_1", "task_2", TaskOutcome.SUCCESS, queue_version=v)
    assert svc.store.get("task_2").state is TaskState.SUCCEEDED


def test_a_reported_blocker_at_the_point_withholds_it_until_it_leaves(svc):
    svc.on_telemetry(2, position=(0.5, 0.0, 2.0), landed=IN_AIR)  # uav_2 hovers next to (0, 0, 2)
    svc.on_blocked("uav_1", "task_2", 2, (0.0, 0.0, 2.0), 31.0)
    svc.flush()
    (ev,) = events(svc, "blocked")
    assert (ev["agent"], ev["blocker"], ev["task"], ev["goal"], ev["held"]) == ("uav_1", 2, "task_2", [0, 0, 2], 31.0)
    assert events(svc, "blocked_unresolved") == []
    assert set(last_plan(svc)["reasons"]) == {"obstacle", "blocked"}
    assert wps(svc, "uav_1") == ALL[1:]
    (o,) = svc.status_document().obstacles
    assert (o.sysid, o.cause, o.blocks, dict(o.withheld)) == (2, "blocker", ("uav_1",), {"task_2": (ALL[0],)})
    svc.on_telemetry(2, position=(5.0, 5.0, 4.0))  # it moved on
    svc.tick()
    svc.flush()
    assert [(e["agent"], e["blocker"], e["reason"]) for e in events(svc, "blockage_ended")] == [("uav_1", 2, "left")]
    assert wps(svc, "uav_1") == ALL and svc.blockages == {}


@pytest.mark.parametrize("owners", [{"task_5": "uav_2"}])
def test_a_live_blocker_keeps_its_own_waypoints(svc):
    svc.intake({"id": "task_5", "type": "inspect", "waypoints": [[10.4, 10, 2], [20, 20, 2]]})
    svc.flush()
    svc.on_telemetry(1, position=NEAR, landed=IN_AIR)  # uav_1 inspects (10, 10, 2), its own waypoint
    sent = len(svc.out.queues)
    svc.on_blocked("uav_2", "task_5", 1, (10.4, 10.0, 2.0), 31.0)
    svc.flush()
    assert svc.withheld == {"task_5": {(10.4, 10.0, 2.0): (1,)}}
    assert wps(svc, "uav_1") == ALL and wps(svc, "uav_2", "task_5") == [(20.0, 20.0, 2.0)]
    assert [q[0] for q in svc.out.queues[sent:]] == ["uav_2"]  # uav_1's queue untouched


@pytest.mark.parametrize("task, point, reason", [
    ("task_3", (1.5, 10.0, 3.5), "a monitoring slot cannot be withheld"),
    ("", (1.5, 10.0, 3.5), "no task (a flight to a pad or a station): there is nothing to withhold"),
    ("task_2", (5.0, 5.0, 2.0), "vehicle 2 is not within the clearance of the blocked point"),
    ("task_2", None, "the blocked point is not a position"),
])
def test_a_blockage_the_plan_cannot_resolve_is_journaled(svc, task, point, reason):
    svc.intake({"id": "task_3", "type": "monitor", "human": "human_target_1", "distance": 1.5, "number": 1})
    svc.flush()
    svc.on_telemetry(2, position=(1.5, 10.0, 3.5), landed=IN_AIR)  # clear of every waypoint's column
    svc.on_blocked("uav_1", task, 2, point, 40.0)
    (ev,) = events(svc, "blocked_unresolved")
    assert (ev["agent"], ev["blocker"], ev["task"], ev["reason"]) == ("uav_1", 2, task, reason)
    assert svc.withheld == {} and svc.flush() is not None  # a replan was still asked for
    assert last_plan(svc)["reasons"] == ["blocked"]


def test_a_blockage_ends_when_the_blocker_lands(svc):
    svc.on_telemetry(2, position=(0.5, 0.0, 2.0), landed=IN_AIR)
    svc.on_blocked("uav_1", "task_2", 2, (0.0, 0.0, 2.0), 31.0)
    svc.on_telemetry(2, position=(0.5, 0.0, 0.0), landed=ON_GROUND)
    svc.tick()
    assert [e["reason"] for e in events(svc, "blockage_ended")] == ["landed"]
    assert svc.withheld == {}


def test_withheld_deliveries_and_monitors_are_not_touched(svc):
    """Only inspection waypoints are withheld: a monitor's human or a delivery stays planned."""
    svc.intake({"id": "task_3", "type": "monitor", "human": "human_target_1", "distance": 1.5, "number": 1})
    svc.flush()
    svc.on_telemetry(7, position=(0.0, 10.0, 4.0), landed=IN_AIR)  # over the human and on (0, 10, 4)
    svc.tick()
    svc.flush()
    assert svc.withheld == {"task_2": {(0.0, 10.0, 4.0): (7,)}}
    q = svc.registry.agents["uav_1"].queue
    assert [e.id for e in q] == ["task_2", "task_3"] and q[1].type is TaskType.MONITOR


def test_a_waypoint_on_a_worker_waits_until_the_worker_has_moved(svc):
    """No drone is sent to image a point closer than flight.clear_human (1 m, 3-D) to a
    worker: the waypoint is held back, journaled, and planned again once the worker moved."""
    assert svc.move_human("human_target_2", (10.0, 0.0, 1.8)).ok  # under (10, 0, 2): 0.2 m
    svc.flush()
    assert wps(svc, "uav_1") == [w for w in ALL if w != (10.0, 0.0, 2.0)]
    (ev,) = events(svc, "waypoints_near_workers")[-1:]
    assert ev["withheld"] == [["task_2", [10.0, 0.0, 2.0], ["human_target_2"]]]
    assert svc.move_human("human_target_2", (13.0, 0.0, 1.8)).ok
    svc.flush()
    assert wps(svc, "uav_1") == ALL
    assert events(svc, "waypoints_near_workers")[-1]["withheld"] == []


def test_an_inspection_entirely_on_a_worker_is_pending_with_the_reason(svc):
    svc.intake({"id": "task_9", "type": "inspect", "waypoints": [[-5, 15, 2.5]]})  # human_target_2's head
    svc.flush()
    st = svc.store.get("task_9")
    assert st.state is TaskState.PENDING
    assert st.reason == "waypoints blocked by worker human_target_2 (closer than 1 m)"
