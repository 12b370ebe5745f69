"""The default policy's own rules: recharges in the queue, one pad per vehicle, balanced
inspection routes, slots that minimise travel, no churn, odd fleets."""

from __future__ import annotations

from dataclasses import replace

import pytest

from acw.energy import EnergyModel
from acw.tasks import AcwType, Task, TaskType
from gcs.planner import AgentState, Snapshot, evaluate, plan
from gcs.planner.routes import balanced_split, chain, round_robin, route_time
from gcs.planner.sim import home_pads
from tests.planner.invariants import assert_pad_slots_apart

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
    # Charged to what the inspection needs (recharge target "needed"), not full.
    assert q[0].task.pad == "charging_station_1" and 0.2 < q[0].task.target_level < planner_config.recharge_target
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


def test_balanced_split_beats_round_robin_on_the_longest_route():
    m = EnergyModel()  # straight legs: the bound below is about the split, not the flight scheme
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


def advance_to_first_success(snap, p):
    """The snapshot when the plan's first task ends as predicted, or None when another agent
    would then be half-way through a task (the snapshot cannot say how far it got)."""
    steps = [s for s in p.timeline if s.type not in (TaskType.MONITOR, TaskType.RECHARGE)]
    if not steps:
        return None, None
    done = min(steps, key=lambda s: (s.finish, s.agent))
    t = done.finish
    agents = []
    for a in snap.agents:
        mine = p.steps_of(a.id)
        q = p.queues[a.id]
        if a.id == done.agent:
            k = next(i for i, s in enumerate(mine) if s is done)
            agents.append(replace(a, position=done.end, battery=done.battery_after, queue=q[k + 1:], running=None))
            continue
        active = [s for s in mine if s.start <= t < s.finish]
        if not active:
            if any(s.start < t for s in mine):
                return None, None
            agents.append(replace(a, queue=q, running=None))
            continue
        s = active[0]
        if s.type is not TaskType.MONITOR or s.served > t or s is not mine[0]:
            return None, None
        before = a.battery
        level = before - s.energy * (t - s.start) / (s.finish - s.start)
        agents.append(replace(a, position=s.end, battery=level, queue=q, running=None))
    holders = [aid for aid, q in p.queues.items() if any(e.id == done.task_id for e in q)]
    tasks = snap.tasks if len(holders) > 1 else tuple(t_ for t_ in snap.tasks if t_.id != done.task_id)
    return replace(snap, agents=tuple(agents), tasks=tasks), done


@pytest.mark.parametrize("scene", ["phase1_code5_1", "phase1_code5_2a", "phase1_code5_4", "phase2_code5_14"])
def test_no_churn_after_a_task_succeeds_as_expected(scene, load_scene):
    """Codes 5.2, 5.14: the first task ends where and with the battery the plan predicted;
    the replan keeps every queue (minus that task)."""
    snap = load_scene(scene)
    p = plan(snap, "default")
    after, done = advance_to_first_success(snap, p)
    assert after is not None, "scene chosen so that the others are idle or holding slots"
    q = plan(after, "default")
    expected = {}
    for aid, queue in p.queues.items():
        if aid == done.agent:
            k = next(i for i, s in enumerate(p.steps_of(aid)) if s is done)
            expected[aid] = queue[k + 1:]
        else:
            expected[aid] = queue
    assert q.changed_agents(expected) == []


def test_unknown_policy_is_refused(world, planner_config):
    with pytest.raises(ValueError, match="unknown policy"):
        plan(Snapshot((), (), world, planner_config), "fastest")


def test_an_unvalidated_bad_task_is_pending_not_raised(world, planner_config):
    bad = Task("m", TaskType.MONITOR, human="nobody", distance=2.0, number=1)
    ok = Task("i", TaskType.INSPECT, waypoints=WPS)
    snap = Snapshot((agent(1),), (bad, ok), world, planner_config)
    for policy in ("thesis", "default"):
        p = plan(snap, policy)
        assert p.pending[0][0] == "m" and p.pending[0][1].startswith("invalid: unknown human 'nobody'")
        assert p.queue_ids() == {"uav_1": ["i"]}


def test_more_agents_than_pads_share_them_in_time(world, planner_config):
    """8 vehicles at 22 %, 5 pads: every vehicle given a task recharges before it, more of them
    than there are pads, the pads booked one vehicle at a time (a vehicle waits for, or is sent
    to, a pad that is free when it arrives). Whether all 8 fly or some take two tasks is the
    objective's choice."""
    agents = tuple(AgentState(f"a{i}", AcwType.SAFETY, (float(i), 0.0, 5.0), battery=0.22) for i in range(8))
    tasks = tuple(Task(f"i{j}", TaskType.INSPECT, waypoints=((float(j), 30.0, 5.0),)) for j in range(8))
    snap = Snapshot(agents, tasks, world, replace(planner_config, shared_pads=True))
    pads = home_pads(snap)
    assert len(pads) == 8 and set(pads.values()) == set(world.charging_pads)  # shared by the last three
    # Not shared: the last three get no pad, and no planned recharge.
    assert len(home_pads(replace(snap, config=replace(planner_config, shared_pads=False)))) == len(world.charging_pads)
    p = plan(snap, "default")
    check_plan(snap, p, feasible=True)
    assert not p.pending
    used = [(aid, e.task.pad) for aid, q in p.queues.items() for e in q if e.type is TaskType.RECHARGE]
    assert all(q[0].type is TaskType.RECHARGE for q in p.queues.values() if q)
    assert len(used) == sum(1 for q in p.queues.values() if q) > len(world.charging_pads)
    assert_pad_slots_apart(p)
    # Three vehicles had to wait for a pad or take another: some charge later than others.
    charged = sorted(s.finish for s in p.timeline if s.type is TaskType.RECHARGE)
    assert charged[-1] > charged[0] + 1.0


def test_run_time_human_positions_move_the_slots(world, planner_config):
    task = Task("m", TaskType.MONITOR, human="human_target_1", distance=2.0, number=1)
    base = Snapshot((agent(1),), (task,), world, planner_config)
    moved = replace(base, humans={"human_target_1": (30.0, 30.0, 1.8)})
    for policy in ("thesis", "default"):
        a, b = plan(base, policy), plan(moved, policy)
        assert a.timeline[0].end != b.timeline[0].end
        assert b.timeline[0].end[:2] == (32.0, 30.0)  # slot 0 faces east, 2 m away


@pytest.mark.parametrize("arriving", [False, True])
def test_a_100_waypoint_inspection_is_split_validly(world, planner_config, arriving):
    """Long inspections take the fast split (pointer sweep, not every cut): still every
    waypoint exactly once, each share a contiguous run of the chained tour (flown in order),
    at most 3 inspectors, priorities kept, the timeline what evaluate() replays."""
    from benchmarks.bench_planner import large_inspection_snapshot

    # A frugal battery: 100 waypoints in 3 shares must fit one charge whatever the flight
    # scheme (else the inspection is pending, which is not what this test is about).
    config = replace(planner_config, energy=replace(planner_config.energy, hover_per_s=0.0003, per_metre=0.0001))
    snap = large_inspection_snapshot(world, config, 100, arriving)
    p = plan(snap, "default")
    assert p == plan(snap, "default")  # deterministic
    task = next(t for t in snap.tasks if t.id == "task_4")
    shares = [e.waypoints for q in p.queues.values() for e in q if e.id == "task_4"]
    assert 1 <= len(shares) <= 3 and all(shares)
    assert sorted(w for s in shares for w in s) == sorted(task.waypoints)
    tour = chain(task.waypoints)
    for s in shares:
        i = tour.index(s[0])
        run = tour[i : i + len(s)] if tour[i : i + len(s)] == list(s) else tour[i - len(s) + 1 : i + 1][::-1]
        assert run == list(s), "a share is not a contiguous piece of the tour"
    rank = {TaskType.DELIVER: 0, TaskType.INSPECT: 1, TaskType.MONITOR: 2}
    for q in p.queues.values():
        kinds = [rank[e.type] for e in q if e.type is not TaskType.RECHARGE]
        assert kinds == sorted(kinds)
    assert not p.pending
    assert evaluate(snap, p.queues).objective == pytest.approx(p.objective)
    check_plan(snap, p, feasible=True)
