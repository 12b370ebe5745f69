"""The service's decisions without sockets: Code 4.2 intake, Code 4.3/4.6 registry,
Code 4.4/4.5 feedback, replan diffing (a replan that changes nothing sends nothing),
mission over, permissions, persistence across a restart."""

from __future__ import annotations

import pytest

from acw.tasks import AcwType, Assignment, IntakeResult, Task, TaskOutcome, TaskState, TaskType
from gcs.planner import Plan, Snapshot
from gcs.service import GcsService
from gcs.store import Store


def fake_planner(snapshot: Snapshot, policy: str) -> Plan:
    """Deterministic toy: delivers to the first physical agent, the rest to every agent able."""
    agents, tasks = snapshot.agents, snapshot.tasks
    queues: dict[str, list[Assignment]] = {a.id: [] for a in agents if a.battery_enough}
    pending = {}
    ok = [a for a in agents if a.battery_enough]
    for t in sorted(tasks, key=lambda t: -t.priority):
        if t.type is TaskType.DELIVER:
            phys = [a for a in ok if a.type is AcwType.PHYSICAL]
            if not phys:
                pending[t.id] = "no physical agent"
                continue
            queues[phys[0].id].append(Assignment(t, (phys[0].id,)))
        else:
            chosen = ok[: max(1, t.number)] if t.type is TaskType.MONITOR else ok[:1]
            if not chosen:
                pending[t.id] = "no agent with battery"
            for a in chosen:
                queues[a.id].append(Assignment(t, tuple(c.id for c in chosen), waypoints=t.waypoints))
    return Plan(policy, {k: tuple(v) for k, v in queues.items()}, tuple(pending.items()), objective=0.0)


class Rec:
    def __init__(self) -> None:
        self.queues: list[tuple[str, int, tuple[str, ...]]] = []
        self.perms: list[tuple[str, str]] = []
        self.over = 0

    def send_queue(self, agent, version, queue):
        self.queues.append((agent.id, version, tuple(e.id for e in queue)))

    def send_permission(self, agent, task_id):
        self.perms.append((agent.id, task_id))

    def send_mission_over(self):
        self.over += 1

    def send_humans(self, humans):
        pass

    def forget(self, agent):
        pass


class Clock:
    def __init__(self) -> None:
        self.t = 0.0

    def __call__(self) -> float:
        return self.t


DELIVER = {"id": "task_1", "type": "deliver", "tool": "hammer", "human": "human_target_2"}
INSPECT = {"id": "task_2", "type": "inspect", "waypoints": [[0, 0, 2], [10, 10, 2], [0, 10, 4], [10, 0, 2]]}
MONITOR = {"id": "task_3", "type": "monitor", "human": "human_target_1", "distance": 1.5, "number": 4}


@pytest.fixture
def svc(world, planner_config, tmp_path):
    clock, out = Clock(), Rec()
    s = GcsService(world, planner_config, Store(tmp_path / "gcs.db"), planner=fake_planner, outbox=out,
                   now=clock, quiet=True)
    s.clock, s.out = clock, out  # type: ignore[attr-defined]
    return s


def connect(s, n=5):
    types = [AcwType.PHYSICAL, AcwType.INSPECTION, AcwType.SAFETY, AcwType.SAFETY, AcwType.SAFETY]
    for i in range(n):
        s.on_beacon(f"uav_{i + 1}", types[i], i + 1, 191)
    s.flush()


def test_intake_before_agents_is_pending_and_persisted(svc, tmp_path):
    for t in (DELIVER, INSPECT, MONITOR):
        assert svc.intake(t).result is IntakeResult.ACCEPTED
    assert svc.flush() is None  # no agents: Code 4.7 step 2
    assert [t.state for t in svc.store.tasks()] == [TaskState.PENDING] * 3
    again = Store(tmp_path / "gcs.db")
    assert [t.id for t in again.tasks()] == ["task_1", "task_2", "task_3"]


def test_invalid_task_rejected_with_reason_and_nothing_changes(svc):
    connect(svc)
    svc.intake(DELIVER)
    svc.flush()
    sent = len(svc.out.queues)
    a = svc.intake({"id": "task_9", "type": "deliver", "tool": "spanner", "human": "human_target_1"})
    assert a.result is IntakeResult.REJECTED and "unknown tool" in a.reason
    a = svc.intake({"id": "task_9", "type": "monitor", "human": "human_target_1", "distance": 1, "number": 0})
    assert a.result is IntakeResult.REJECTED and "at least 1" in a.reason
    assert svc.flush() is None and len(svc.out.queues) == sent
    assert [t.id for t in svc.store.tasks()] == ["task_1"]


def test_update_and_replace_code_4_2(svc):
    svc.intake(MONITOR)
    assert svc.intake({**MONITOR, "number": 5}).result is IntakeResult.UPDATED
    assert svc.store.get("task_3").task.number == 5
    assert svc.intake({**INSPECT, "id": "task_3"}).result is IntakeResult.REPLACED
    assert svc.store.get("task_3").task.type is TaskType.INSPECT


def test_replan_sends_only_changed_queues(svc):
    svc.intake(DELIVER)
    svc.intake(MONITOR)
    connect(svc)
    first = {aid: q for aid, _, q in svc.out.queues}
    assert first["uav_1"] == ("task_1", "task_3")
    svc.out.queues.clear()
    svc.request_replan("manual")
    svc.flush()
    assert svc.out.queues == []  # nothing changed: nothing sent
    svc.intake(INSPECT)
    svc.flush()
    assert [q[0] for q in svc.out.queues] == ["uav_1"]  # toy planner: inspect to the first agent


def test_new_agent_gets_a_queue_and_others_untouched(svc):
    svc.intake(DELIVER)
    connect(svc, 1)
    svc.out.queues.clear()
    svc.on_beacon("uav_2", AcwType.INSPECTION, 2, 191)
    svc.flush()
    assert [q[0] for q in svc.out.queues] == ["uav_2"]


def test_timeout_removes_and_returning_agent_is_new(svc):
    svc.intake(MONITOR)
    connect(svc)
    svc.clock.t = 3.0
    for i in (1, 2, 3, 5):
        svc.on_beacon(f"uav_{i}", AcwType.SAFETY, i, 191)
    svc.clock.t = 6.0
    assert svc.check_timeouts() == ["uav_4"]
    svc.out.queues.clear()
    svc.flush()
    svc.on_beacon("uav_4", AcwType.SAFETY, 4, 191)
    svc.flush()
    assert ("uav_4", svc.registry.agents["uav_4"].queue_version, ("task_3",)) in svc.out.queues


def test_task_result_code_4_5(svc):
    svc.intake(DELIVER)
    svc.intake(MONITOR)
    connect(svc)
    svc.out.queues.clear()
    # Planned halt of a task that is not at the front: no replan.
    svc.on_task_result("uav_1", "task_3", TaskOutcome.HALTED, "replan")
    assert svc.flush() is None
    # Battery halt: no replan (the battery-enough callback does it).
    svc.on_task_result("uav_2", "task_3", TaskOutcome.FAILURE, "battery")
    assert svc.flush() is None
    assert svc.store.get("task_3").state is not TaskState.FAILED
    # Success: removed and replanned.
    svc.on_task_result("uav_1", "task_1", TaskOutcome.SUCCESS)
    assert svc.store.get("task_1").state is TaskState.SUCCEEDED
    assert svc.flush() is not None
    # A real failure of the front task: deleted and replanned.
    svc.on_task_result("uav_3", "task_3", TaskOutcome.FAILURE, "controller failed")
    assert svc.store.get("task_3").state is TaskState.FAILED
    svc.flush()
    assert all(q == () for _, _, q in svc.out.queues[-4:])


def test_battery_enough_code_4_4(svc):
    svc.intake(MONITOR)
    connect(svc)
    svc.out.queues.clear()
    svc.on_battery_enough("uav_2", False)
    svc.on_battery_enough("uav_3", False)
    svc.flush()  # one coalesced replan (Code 5.19)
    assert svc.replans == 2
    assert sorted(q[0] for q in svc.out.queues if q[2] == ()) == ["uav_2", "uav_3"]
    svc.out.queues.clear()
    svc.on_battery_enough("uav_2", False)  # repeated: nothing
    assert svc.flush() is None
    svc.on_battery_enough("uav_2", True)
    svc.flush()
    sent = [q[0] for q in svc.out.queues]
    assert "uav_2" in sent and "uav_3" not in sent  # uav_3 still holds its empty queue


def test_permission_manual_and_auto(svc):
    svc.intake(DELIVER)
    connect(svc, 1)
    assert not svc.permit("uav_3").ok
    svc.on_permission_request("uav_1", "task_1")
    assert svc.permit("uav_1").ok and svc.out.perms == [("uav_1", "task_1")]
    svc.auto_permit_after = 2.0
    svc.on_permission_request("uav_1", "task_7")
    svc.check_permissions()
    assert len(svc.out.perms) == 1
    svc.clock.t = 2.5
    svc.check_permissions()
    assert len(svc.out.perms) == 2


def test_permission_nobody_asked_for_is_refused(svc):
    svc.intake(DELIVER)
    connect(svc, 1)
    answer = svc.permit("uav_1")  # flying to the human, its front task the delivery: it has not asked yet
    assert not answer.ok and "has not asked for permission" in answer.reason
    assert svc.out.perms == [] and not svc.permissions and not svc.granted
    svc.on_permission_request("uav_1", "task_1")
    wrong = svc.permit("uav_1", "task_9")
    assert not wrong.ok and "task_1, not task_9" in wrong.reason and svc.permissions  # still waiting
    assert svc.permit("uav_1", "task_1").ok and svc.out.perms == [("uav_1", "task_1")]
    svc.on_permission_request("uav_1", "task_1")  # asked again after the grant: answered at once
    assert svc.out.perms == [("uav_1", "task_1"), ("uav_1", "task_1")] and not svc.permissions


def test_mission_over_waits_for_agents(svc):
    svc.intake(MONITOR)
    connect(svc, 2)
    svc.set_mission_over()
    assert svc.out.over == 1
    assert svc.intake(DELIVER).result is IntakeResult.REJECTED
    assert not svc.check_end()
    svc.clock.t = 10.0
    svc.tick()
    assert svc.ended


def test_status_shape(svc):
    svc.intake(MONITOR)
    connect(svc)
    st = svc.status()
    a = st["agents"][0]
    assert {"id", "type", "connected", "battery", "battery_enough", "queue"} <= set(a)
    assert st["tasks"][0]["agents"] == ["uav_1", "uav_2", "uav_3", "uav_4"]
    assert st["tasks"][0]["state"] in ("running", "assigned")


def test_status_mode_and_telemetry_age(svc):
    """Per agent: the autopilot's flight mode and the sim seconds since its last telemetry
    (None until any came); a message without a mode keeps the last one."""
    connect(svc, 2)
    a1, a2 = svc.status()["agents"][:2]
    assert (a1["mode"], a1["telemetry_age"]) == (None, None)
    svc.clock.t = 10.0
    svc.on_telemetry(1, armed=True, mode="Offboard")
    svc.clock.t = 12.5
    svc.on_telemetry(1, battery=0.8)
    svc.clock.t = 14.0
    a1, a2 = svc.status()["agents"][:2]
    assert (a1["mode"], a1["telemetry_age"], a1["armed"]) == ("Offboard", 1.5, True)
    assert (a2["mode"], a2["telemetry_age"]) == (None, None)


def test_whole_percent_telemetry_at_the_planned_drain_is_not_drift(svc):
    """BATTERY_STATUS reports whole percents: hovering exactly as planned must not look faster."""
    svc.intake(MONITOR)
    connect(svc, 1)
    exact = 1.0
    for k in range(600):  # 600 s of hover at the model's 0.1 %/s, sampled at 1 Hz
        svc.clock.t = float(k)
        exact -= svc.config.energy.hover_per_s
        svc.on_telemetry(1, position=(-10.0, 10.0, 3.0), battery=int(exact * 100) / 100, landed=2)
        assert svc.check_energy() == []
    ratio = svc.registry.telemetry[1].drain_ratio
    assert 0.7 < ratio < 1.3, ratio


def test_result_from_an_agent_not_registered_yet(svc):
    """A success retried across a GCS restart counts; a failure cannot be judged (not at the front)."""
    svc.intake(DELIVER)
    svc.intake(MONITOR)
    svc.on_task_result("uav_1", "task_1", TaskOutcome.SUCCESS)
    assert svc.store.get("task_1").state is TaskState.SUCCEEDED
    svc.on_task_result("uav_2", "task_3", TaskOutcome.FAILURE, "lost")
    assert svc.store.get("task_3").state is TaskState.PENDING


def test_an_agent_keeps_the_pad_it_recharges_on_or_stands_on(world, planner_config, tmp_path):
    """One pad per vehicle without churn: the planner is told the pad each agent holds (the
    pad of the Recharge at the front of its queue, else the pad it is landed on), so a replan
    never moves a charging vehicle to another pad because another came near (`stress`)."""
    seen: list[dict[str, str]] = []

    def recording(snapshot: Snapshot, policy: str) -> Plan:
        seen.append({a.id: a.home_pad for a in snapshot.agents})
        return fake_planner(snapshot, policy)

    clock = Clock()
    s = GcsService(world, planner_config, Store(tmp_path / "gcs.db"), planner=recording, outbox=Rec(),
                   now=clock, quiet=True)
    connect(s, 3)
    pad3, pad5 = world.charging_pads["charging_station_3"], world.charging_pads["charging_station_5"]
    s.on_telemetry(2, position=(pad3[0] + 0.3, pad3[1], 0.0), landed=1)  # landed on pad 3
    s.on_telemetry(3, position=(pad3[0], pad3[1], 4.0), landed=2)  # flying over it: holds nothing
    recharge = Assignment(Task("recharge_1", TaskType.RECHARGE, pad="charging_station_5", target_level=0.95),
                          agents=("uav_1",))
    s.registry.agents["uav_1"].queue = (recharge,)
    s.on_telemetry(1, position=(pad5[0] + 5, pad5[1], 4.0), landed=2)
    s.intake(INSPECT)
    s.flush()
    assert seen[-1] == {"uav_1": "charging_station_5", "uav_2": "charging_station_3", "uav_3": ""}
