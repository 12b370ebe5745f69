"""A companion that cannot have its pad (ACW_BLOCKED with a pad reason, gcs/service.py
`on_pad_blocked`): the GCS journals it, replans at once, and no longer keeps the pad found
taken as that agent's own while the vehicle named stands on it — so the real planner books
the recharge where it is served soonest — and keeps it again once that vehicle has left."""

from __future__ import annotations

from dataclasses import replace

import pytest

from acw.tasks import AcwType, TaskType
from gcs.service import GcsService
from gcs.store import Store
from tests.gcs.test_service import Clock, Rec

IN_AIR, ON_GROUND = 2, 1
PAD = "charging_station_1"


@pytest.fixture
def svc(world, planner_config, tmp_path):
    clock, out = Clock(), Rec()
    s = GcsService(world, replace(planner_config, shared_pads=True), Store(tmp_path / "gcs.db"), outbox=out,
                   now=clock, quiet=True)
    s.on_beacon("uav_1", AcwType.PHYSICAL, 1, 191)
    s.on_beacon("uav_2", AcwType.INSPECTION, 2, 191)  # idle: it cannot deliver
    s.on_telemetry(1, position=(-10.0, 5.0, 3.0), battery=0.2, landed=IN_AIR)
    s.on_telemetry(2, position=(5.0, 0.0, 0.0), battery=0.99, landed=ON_GROUND)
    s.intake({"id": "task_1", "type": "deliver", "tool": "allen_wrench", "human": "human_target_1"})
    s.flush()
    return s


def queue(s: GcsService, agent: str) -> list:
    return list(s.registry.agents[agent].queue or ())


def events(s: GcsService, name: str) -> list[dict]:
    return [e for e in s.store.events(0, 10_000) if e["event"] == name]


def held_pad(s: GcsService, agent: str) -> str:
    snap = s.snapshot(list(s.registry.agents.values()), [])
    return next(a.home_pad for a in snap.agents if a.id == agent)


def test_a_reported_taken_pad_is_no_longer_kept_while_its_occupant_stands_on_it(svc, world):
    q = queue(svc, "uav_1")
    assert q and q[0].type is TaskType.RECHARGE  # 20 %: it recharges first
    pad = q[0].task.pad
    assert held_pad(svc, "uav_1") == pad
    # uav_2, idle, lands on that very pad: uav_1 holds beside it and reports it after max_hold.
    svc.on_telemetry(2, position=world.charging_pads[pad], landed=ON_GROUND)
    plans = len(events(svc, "plan"))
    svc.on_pad_blocked("uav_1", q[0].id, pad, "pad_occupied", 2, world.charging_pads[pad], 30.0)
    (ev,) = events(svc, "pad_blocked")
    assert (ev["agent"], ev["pad"], ev["reason"], ev["blocker"]) == ("uav_1", pad, "pad_occupied", 2)
    assert held_pad(svc, "uav_1") == ""  # the planner chooses its pad again
    svc.flush()
    got = events(svc, "plan")
    assert len(got) > plans and got[-1]["reasons"] == ["pad_blocked"]
    # The new plan still recharges it first, and never on the pad uav_2 stands on before it leaves.
    q = queue(svc, "uav_1")
    assert q and q[0].type is TaskType.RECHARGE and q[0].task.pad != pad
    # uav_2 takes off: the pad is free again, and a Recharge on it is kept as uav_1's own.
    svc.on_telemetry(2, position=world.charging_pads[pad][:2] + (4.0,), landed=IN_AIR)
    assert held_pad(svc, "uav_1") == q[0].task.pad
    svc.refused_pads["uav_1"] = (q[0].task.pad, 2)  # a report about a pad uav_2 does not stand on
    assert held_pad(svc, "uav_1") == q[0].task.pad and "uav_1" not in svc.refused_pads


def test_a_report_about_an_unknown_agent_or_pad_changes_nothing(svc):
    before = len(events(svc, "plan"))
    svc.on_pad_blocked("uav_9", "", PAD, "pad_occupied", 2, None, 30.0)
    assert not events(svc, "pad_blocked") and not svc.refused_pads
    svc.on_pad_blocked("uav_1", "", "no_such_pad", "no_free_pad", 0, None, 30.0)
    assert [e["pad"] for e in events(svc, "pad_blocked")] == ["no_such_pad"] and not svc.refused_pads
    svc.flush()
    assert len(events(svc, "plan")) == before + 1  # a replan all the same: the agent wants a pad
