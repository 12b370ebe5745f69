"""The default policy's own rules: recharges in the queue, one pad per vehicle, balanced
inspection routes, slots that minimise travel, no churn, odd fleets."""

from __future__ import annotations

from dataclasses import replace

import pytest

from acw.tasks import AcwType, Task, TaskType
from gcs.planner import AgentState, Snapshot, plan
from gcs.planner.routes import balanced_split, round_robin, route_time
from gcs.planner.sim import home_pads

from .invariants import check_plan

WPS = ((0, 0, 2), (10, 10, 2), (0, 10, 2), (10, 0, 2))


def agent(i, type_="safety", **kw):
    return AgentState(f"uav_{i}", AcwType.parse(type_), kw.pop("position", (10.0 * i - 30, 10.0, 0.0)),
                      home_pad=kw.pop("home_pad", f"charging_station_{i}"), **kw)


def test_low_battery_gets_a_planned_recharge_before_the_task(world, planner_config):
    snap = Snapshot((agent(1, "inspection", battery=0.2),), (Task("t", TaskType.INSPECT, waypoints=WPS),),
                    world, planner_config)
    p = plan(snap, "default")
    q = p.queues["uav_1"]
    assert [e.type for e in q] == [TaskType.RECHARGE, TaskType.INSPECT]
    assert q[0].task.pad == "charging_station_1" and q[0].task.target_level == planner_config.recharge_target
    check_plan(snap, p, feasible=True)
    # The thesis policy only looks at the flag: it queues the task and the battery fails it.
    t = plan(snap, "thesis")
    assert [e.id for e in t.queues["uav_1"]] == ["t"]
    assert any(s.dropped for s in t.timeline) and t.objective > p.objective


def test_faster_learned_drain_changes_the_plan(world, planner_config):
    base = Snapshot((agent(1, "inspection", battery=0.45),), (Task("t", TaskType.INSPECT, waypoints=WPS),),
                    world, planner_config)
    assert [e.type for e in plan(base, "default").queues["uav_1"]] == [TaskType.INSPECT]
    fast = replace(base, agents=(replace(base.agents[0], drain_ratio=3.0),))
    assert [e.type for e in plan(fast, "default").queues["uav_1"]] == [TaskType.RECHARGE, TaskType.INSPECT]


def test_no_battery_anywhere_never_blocks(world, planner_config):
    agents = tuple(agent(i, battery=0.0, battery_enough=False) for i in range(1, 4))
    tasks = (Task("d", TaskType.DELIVER, tool="hammer", human="human_target_1"),
             Task("m", TaskType.MONITOR, human="human_target_1", distance=2.0, number=2))
    snap = Snapshot(agents, tasks, world, planner_config)
    t = plan(snap, "thesis")
    assert dict(t.pending) == {"d": "no Physical-ACW connected", "m": "no agent with enough battery"}
    d = plan(snap, "default")
    assert dict(d.pending)["d"].startswith("no Physical-ACW connected")
    check_plan(snap, d, feasible=True)


def test_monitoring_asks_more_agents_than_exist(world, planner_config):
    snap = Snapshot((agent(1), agent(2)), (Task("m", TaskType.MONITOR, human="human_target_1", distance=2.0, number=5),),
                    world, planner_config)
    for policy in ("thesis", "default"):
        p = plan(snap, policy)
        assert p.queue_ids() == {"uav_1": ["m"], "uav_2": ["m"]}
        assert p.warnings == (("m", "2 of 5 requested agents available"),)
        assert {e.formation for q in p.queues.values() for e in q} == {"pair"}


def test_one_pad_per_vehicle(world, planner_config):
    agents = tuple(AgentState(f"a{i}", AcwType.SAFETY, (0.0, 0.0, 5.0)) for i in range(5))
    pads = home_pads(Snapshot(agents, (), world, planner_config))
    assert sorted(pads.values()) == sorted(world.charging_pads)


def test_balanced_split_beats_round_robin_on_the_longest_route(planner_config):
    m = planner_config.energy
    wps = [(0, 0, 2), (2, 0, 2), (4, 0, 2), (40, 0, 2), (42, 0, 2), (44, 0, 2)]
    starts = [((0.0, -5.0, 0.0), 0.0), ((42.0, -5.0, 0.0), 0.0)]
    longest = lambda shares: max(route_time(m, s[0], r) for s, r in zip(starts, shares))  # noqa: E731
    bal = balanced_split(wps, starts, m)
    assert sorted(w for r in bal for w in r) == sorted(wps)
    assert longest(bal) < 0.6 * longest(round_robin(wps, 2))


def test_slots_minimise_travel(world, planner_config):
    # Two agents already east and west of the human: each keeps its own side.
    h = world.humans["human_target_1"]
    east, west = (h[0] + 2, h[1], 3.85), (h[0] - 2, h[1], 3.85)
    snap = Snapshot((agent(1, position=west), agent(2, position=east)),
                    (Task("m", TaskType.MONITOR, human="human_target_1", distance=2.0, number=2),), world, planner_config)
    q = plan(snap, "default").queues
    assert q["uav_2"][0].slot == 0 and q["uav_1"][0].slot == 1  # slot 0 faces east


@pytest.mark.parametrize("scene", ["phase2_code5_12", "phase2_code5_16", "phase1_code5_1"])
def test_no_churn_after_a_task_succeeds_as_expected(scene, load_scene):
    """Code 5.14/5.15: the agent that finishes first reports success where and with the
    battery the plan predicted; the replan keeps every other queue, and its own rest."""
    snap = load_scene(scene)
    p = plan(snap, "default")
    holders = {}
    for aid, q in p.queues.items():
        for e in q:
            holders.setdefault(e.id, []).append(aid)
    single = [s for s in p.timeline if s.type not in (TaskType.MONITOR, TaskType.RECHARGE) and len(holders[s.task_id]) == 1]
    first = min(single, key=lambda s: (s.finish, s.agent))
    done = first.task_id
    agents = []
    for a in snap.agents:
        q = p.queues[a.id]
        if a.id == first.agent:
            rest = tuple(e for e in q if e.id != done)
            agents.append(replace(a, position=first.end, battery=first.battery_after, queue=rest, running=None))
        else:
            agents.append(replace(a, queue=q, running=None))
    after = replace(snap, agents=tuple(agents), tasks=tuple(t for t in snap.tasks if t.id != done))
    q = plan(after, "default")
    expected = {aid: tuple(e for e in queue if e.id != done) for aid, queue in p.queues.items()}
    assert q.changed_agents(expected) == []


def test_unknown_policy_is_refused(world, planner_config):
    with pytest.raises(ValueError, match="unknown policy"):
        plan(Snapshot((), (), world, planner_config), "fastest")
