"""Campaign findings of 2026-12-12 (docs/scenarios.md), each reproduced without sockets:

- a battery set by the stub's faker (100 % → 18 % in flight) must not be learned as drain;
- a battery halt reported after the replan already sent a new queue must not clear it;
- a companion's result for a planner-created Recharge must pop it from that agent's mirror.
"""

from __future__ import annotations

import pytest

from acw.energy import DrainEstimator, EnergyModel
from acw.tasks import AcwType, Assignment, Task, TaskOutcome, TaskType
from gcs.planner import Plan, Snapshot
from gcs.service import GcsService
from gcs.store import Store

MONITOR = {"id": "task_3", "type": "monitor", "human": "human_target_1", "distance": 1.5, "number": 1}


class Rec:
    def __init__(self) -> None:
        self.queues: list[tuple[str, int, tuple[str, ...]]] = []

    def send_queue(self, agent, version, queue):
        self.queues.append((agent.id, version, tuple(e.id for e in queue)))

    def send_permission(self, agent, task_id): ...
    def send_mission_over(self): ...
    def send_humans(self, humans): ...
    def forget(self, agent): ...


class Clock:
    def __init__(self) -> None:
        self.t = 0.0

    def __call__(self) -> float:
        return self.t


class RechargeFirst:
    """Toy planner: every task to uav_1, behind a `recharge_1` while uav_1 is in `low`
    (what the default policy does for a battery that is not enough, Code 5.19)."""

    def __init__(self, pad: str) -> None:
        self.pad = pad
        self.low: set[str] = set()

    def __call__(self, snapshot: Snapshot, policy: str) -> Plan:
        agents, tasks = snapshot.agents, snapshot.tasks
        queues: dict[str, tuple[Assignment, ...]] = {a.id: () for a in agents}
        work = tuple(Assignment(t, ("uav_1",)) for t in tasks)
        if "uav_1" in queues:
            head = (Assignment(Task("recharge_1", TaskType.RECHARGE, pad=self.pad, target_level=0.95), ("uav_1",)),) \
                if "uav_1" in self.low else ()
            queues["uav_1"] = head + work
        return Plan(policy, queues)


@pytest.fixture
def svc(world, planner_config, tmp_path):
    clock, out = Clock(), Rec()
    planner = RechargeFirst(next(iter(world.charging_pads)))
    s = GcsService(world, planner_config, Store(tmp_path / "gcs.db"), planner=planner, outbox=out,
                   now=clock, quiet=True)
    s.clock, s.out, s.toy = clock, out, planner  # type: ignore[attr-defined]
    s.intake(MONITOR)
    s.on_beacon("uav_1", AcwType.SAFETY, 1, 191)
    s.flush()
    return s


def events(s: GcsService, name: str) -> list[dict]:
    return [e for e in s.store.events(0, 10_000) if e.get("event") == name]


def mirror(s: GcsService, agent: str = "uav_1") -> tuple[str, ...]:
    return tuple(e.id for e in s.registry.agents[agent].queue or ())


def low_battery_replan(s: GcsService) -> tuple[int, int]:
    """uav_1 says battery-enough false; the replan sends [recharge_1, task_3]. (old, new) versions."""
    old = s.registry.agents["uav_1"].queue_version
    s.toy.low.add("uav_1")  # type: ignore[attr-defined]
    s.on_battery_enough("uav_1", False)
    s.flush()
    new = s.registry.agents["uav_1"].queue_version
    assert new > old and mirror(s) == ("recharge_1", "task_3")
    return old, new


# -- 1. learned drain ---------------------------------------------------------------------


def hover(s: GcsService, t0: int, seconds: int, level: float) -> float:
    """`seconds` of hover at the model's rate, whole-percent BATTERY_STATUS at 1 Hz."""
    for k in range(seconds):
        s.clock.t = float(t0 + k)
        level -= s.config.energy.hover_per_s
        s.on_telemetry(1, position=(-10.0, 10.0, 3.0), battery=int(level * 100 + 1e-9) / 100, landed=2)
    return level


def test_faker_drop_in_flight_is_not_learned_as_drain(svc):
    """100 % → 18 % (then back to 100 %) while airborne: a reset, not consumption."""
    hover(svc, 0, 100, 1.0)
    svc.clock.t = 100.0
    svc.on_telemetry(1, position=(-10.0, 10.0, 3.0), battery=0.18, landed=2)  # the faker's set level
    hover(svc, 101, 100, 0.18)
    svc.clock.t = 201.0
    svc.on_telemetry(1, position=(-10.0, 10.0, 3.0), battery=1.0, landed=2)  # set back, still airborne
    hover(svc, 202, 100, 1.0)
    ratio = svc.registry.telemetry[1].drain_ratio
    assert 0.7 < ratio < 1.3, ratio
    assert [(e["before"], e["after"]) for e in events(svc, "battery_jump")] == [(0.9, 0.18), (0.08, 1.0)]
    assert svc.check_energy() == []


def test_drain_ratio_is_clamped_and_a_real_faster_drain_is_still_learned():
    """9x the model (under the jump threshold) is learned, but never beyond max_ratio; a
    battery that stops draining never drives the ratio to zero."""
    fast = DrainEstimator(EnergyModel(), min_drain=0.03)
    for _ in range(200):
        assert fast.observe(0.002, 0.018)
    assert fast.ratio == pytest.approx(fast.max_ratio)
    still = DrainEstimator(EnergyModel(), min_drain=0.03)
    for _ in range(200):
        still.observe(0.002, 0.0)
    assert still.ratio == pytest.approx(still.min_ratio)


def test_jump_resets_the_window_without_learning():
    est = DrainEstimator(EnergyModel(), min_drain=0.03)
    est.observe(0.02, 0.04)  # half a window at 2x
    assert not est.observe(0.002, 0.82)  # the faker's drop
    assert est.ratio == 1.0 and est.jumps == 1
    assert est.observe(0.03, 0.03)  # a fresh window at the model's rate: the 2x half is gone
    assert est.ratio == pytest.approx(1.0)
    assert est.observe(0.001, -0.01)  # a one-percent rise is jitter, not a jump


# -- 2. queue mirror race -------------------------------------------------------------------


def test_battery_halt_of_an_older_version_leaves_the_new_queue(svc):
    """Code 5.19: the halt (cause battery) of the old queue arrives after the replan sent
    [recharge_1, task_3]; the mirror and `acw status` keep what the companion holds."""
    old, new = low_battery_replan(svc)
    svc.on_task_result("uav_1", "task_3", TaskOutcome.HALTED, "battery", queue_version=old)
    assert mirror(svc) == ("recharge_1", "task_3")
    assert svc.status()["agents"][0]["queue"] == ["recharge_1", "task_3"]
    sent = len(svc.out.queues)
    svc.request_replan("manual")
    svc.flush()
    assert len(svc.out.queues) == sent  # nothing to resend: the mirror is still true


def test_battery_halt_of_the_current_version_empties_the_mirror(svc):
    """Same halt before the replan: it refers to the queue we mirror, which the companion emptied."""
    version = svc.registry.agents["uav_1"].queue_version
    svc.on_task_result("uav_1", "task_3", TaskOutcome.HALTED, "battery", queue_version=version)
    assert mirror(svc) == ()


def test_success_of_an_older_version_does_not_edit_the_new_queue(svc):
    old, new = low_battery_replan(svc)
    svc.on_task_result("uav_1", "recharge_1", TaskOutcome.SUCCESS, queue_version=old)
    assert mirror(svc) == ("recharge_1", "task_3")


# -- 3. planned Recharge results ----------------------------------------------------------------


def test_recharge_success_pops_the_mirror_and_replans(svc):
    """Code 5.20: the companion pops recharge_1 itself and monitors; the GCS must follow."""
    old, new = low_battery_replan(svc)
    svc.toy.low.clear()  # type: ignore[attr-defined]
    sent = len(svc.out.queues)
    svc.on_task_result("uav_1", "recharge_1", TaskOutcome.SUCCESS, queue_version=new)
    assert events(svc, "task_result_ignored") == []
    assert mirror(svc) == ("task_3",)
    assert [e["id"] for e in events(svc, "task_succeeded")] == ["recharge_1"]
    assert svc.flush() is not None  # reallocating just in case (Code 4.5)
    assert len(svc.out.queues) == sent  # the plan is what it already holds: nothing sent


def test_recharge_failure_pops_the_mirror_so_the_replan_resends_it(svc):
    old, new = low_battery_replan(svc)
    svc.on_task_result("uav_1", "recharge_1", TaskOutcome.FAILURE, "flight: no pad", queue_version=new)
    assert mirror(svc) == ("task_3",)
    svc.flush()
    assert svc.out.queues[-1][2] == ("recharge_1", "task_3")


def test_recharge_result_of_another_agent_is_still_ignored(svc):
    low_battery_replan(svc)
    svc.on_beacon("uav_2", AcwType.SAFETY, 2, 191)
    svc.flush()
    svc.on_task_result("uav_2", "recharge_1", TaskOutcome.SUCCESS)
    assert mirror(svc) == ("recharge_1", "task_3")
    assert [e["agent"] for e in events(svc, "task_result_ignored")] == ["uav_2"]


def test_recharge_success_after_the_replan_dropped_it_is_ignored_with_the_versions(svc):
    """The companion says battery-enough true, then recharge_1 succeeded: the replan on the
    flag already sent [task_3], so the (older) success changes nothing and says why."""
    old, new = low_battery_replan(svc)
    svc.toy.low.clear()  # type: ignore[attr-defined]
    svc.on_battery_enough("uav_1", True)
    svc.flush()
    assert mirror(svc) == ("task_3",)
    latest = svc.registry.agents["uav_1"].queue_version
    svc.on_task_result("uav_1", "recharge_1", TaskOutcome.SUCCESS, queue_version=new)
    assert mirror(svc) == ("task_3",) and svc.flush() is None
    (ignored,) = events(svc, "task_result_ignored")
    assert f"queue version {new}" in ignored["reason"] and f"sent {latest}" in ignored["reason"]
