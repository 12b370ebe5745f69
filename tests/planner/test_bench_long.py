"""benchmarks/bench_long.py's instances, lower bound and plan checks, on small instances
(no timing: the benchmark itself measures time)."""

from __future__ import annotations

import functools
import itertools
import math
import random
from dataclasses import replace

import pytest

from acw.tasks import AcwType, Task, TaskType, validate_task
from acw.world import World
from benchmarks.bench_long import image_times, inspector_cap, makespan_bound, measure, progressed, timeline_problems
from benchmarks.planner_instances import LONG_ORIGIN, LONG_TYPES, long_inspection
from gcs.planner import AgentState, Snapshot, plan
from gcs.planner.thesis import inspector_count


def one_pad_world() -> World:
    return World(LONG_ORIGIN, (-100.0, -100.0, 0.0), (100.0, 100.0, 40.0), {"pad_1": (0.0, 0.0, 0.0)}, {}, {}, {}, {})


def lone(wps, battery: float = 1.0, config=None) -> Snapshot:
    """One Inspection-ACW on the only pad, one inspection of `wps`."""
    agent = AgentState("uav_1", AcwType.INSPECTION, (0.0, 0.0, 0.0), battery=battery, home_pad="pad_1")
    return Snapshot((agent,), (Task("inspect_1", TaskType.INSPECT, waypoints=tuple(wps)),), one_pad_world(),
                    config)


def route_time(model, start, order) -> float:
    t, here = 0.0, start
    for w in order:
        t += model.flight_time(here, w) + model.work_time
        here = w
    return t


@pytest.mark.parametrize("seed", range(8))
def test_instances_are_seeded_in_range_and_valid(seed, planner_config):
    inst = long_inspection(seed, planner_config)
    assert inst == long_inspection(seed, planner_config)  # the same seed draws the same instance
    snap = inst.snapshot
    assert 3 <= len(snap.agents) <= 10 and 50 <= inst.waypoints <= 500 and 1 <= len(snap.world.charging_pads) <= 5
    assert all(a.type in LONG_TYPES for a in snap.agents)
    for t in snap.tasks:
        validate_task(t, snap.world)  # inside the world's bounds, well formed
        assert len(t.waypoints) >= 7
    # Enough inspections that every agent may inspect (at most 3 inspectors each).
    assert sum(inspector_count(len(t.waypoints), len(snap.agents)) for t in snap.tasks) >= len(snap.agents)
    pads = list(snap.world.charging_pads.values())
    for a in snap.agents:
        assert min(math.dist(a.position, p) for p in pads) <= 5.0, a
    assert len({w for t in snap.tasks for w in t.waypoints}) == inst.waypoints  # no waypoint twice


def test_given_sizes_are_kept(planner_config):
    inst = long_inspection(3, planner_config, agents=10, waypoints=500, pads=2, layout="grid")
    s = inst.snapshot
    assert (len(s.agents), inst.waypoints, len(s.world.charging_pads), inst.layout) == (10, 500, 2, "grid")


def test_flights_are_symmetric(planner_config):
    """The bound counts each leg once: flight(a, b) == flight(b, a), layered or straight."""
    model = planner_config.energy
    rng = random.Random(5)
    for _ in range(200):
        a = (rng.uniform(-30, 30), rng.uniform(-30, 30), rng.uniform(0, 15))
        b = (a[0] + rng.choice([0.0, 0.5, rng.uniform(-20, 20)]), a[1] + rng.uniform(-1, 1), rng.uniform(0, 15))
        assert model.flight(a, b) == pytest.approx(model.flight(b, a), rel=1e-12)


def test_bound_is_exact_for_a_lone_agent_on_a_short_line(planner_config):
    """Pad → a → b with battery to spare: the spanning tree is the route, so bound = makespan."""
    snap = lone([(10.0, 0.0, 5.0), (20.0, 0.0, 5.0)], config=planner_config)
    model = planner_config.energy
    exact = route_time(model, (0.0, 0.0, 0.0), snap.tasks[0].waypoints)
    bound = makespan_bound(snap)
    assert bound.value == pytest.approx(exact, rel=1e-9) and bound.charge == 0
    _, m = measure(snap)
    assert m.makespan == pytest.approx(exact, rel=1e-9)


@pytest.mark.parametrize("seed", range(6))
def test_bound_is_below_every_route_of_a_lone_agent(seed, planner_config):
    """Against every order of 6 waypoints (battery to spare): the best route is never below the bound."""
    rng = random.Random(seed)
    wps = [(round(rng.uniform(-25, 25), 1), round(rng.uniform(-25, 25), 1), rng.choice([3.0, 6.0, 9.0]))
           for _ in range(6)]
    snap = lone(wps, config=planner_config)
    best = min(route_time(planner_config.energy, (0.0, 0.0, 0.0), order) for order in itertools.permutations(wps))
    assert makespan_bound(snap).value <= best + 1e-9


@pytest.mark.parametrize("seed", range(12))
def test_bound_is_below_the_best_plan_of_a_small_fleet(seed, planner_config):
    """2-3 agents on or over 1-2 pads, 4-6 waypoints in one or two inspections, battery to spare:
    every way to share them (at most max_inspectors per task, the rule the bound assumes) and
    order them finishes no earlier than the bound."""
    rng = random.Random(seed)
    n_wp, n = rng.randint(4, 6), rng.randint(2, 3)
    cx, cy = rng.uniform(-40, 40), rng.uniform(-40, 40)
    wps = [(round(cx + rng.uniform(-8, 8), 1), round(cy + rng.uniform(-8, 8), 1), rng.choice([3.0, 5.0, 9.0, 12.0]))
           for _ in range(n_wp)]
    pads = {f"pad_{i + 1}": (round(rng.uniform(-30, 30), 1), round(rng.uniform(-30, 30), 1), 0.0)
            for i in range(rng.randint(1, 2))}
    at = list(pads.values())
    agents = tuple(AgentState(f"uav_{i + 1}", AcwType.INSPECTION, at[i % len(at)] if rng.random() < 0.5
                              else (at[i % len(at)][0] + 2.0, at[i % len(at)][1], 2.0)) for i in range(n))
    cut = rng.randint(0, n_wp - 2)
    parts = [wps[:cut], wps[cut:]] if cut else [wps]
    tasks = tuple(Task(f"inspect_{j + 1}", TaskType.INSPECT, waypoints=tuple(ws)) for j, ws in enumerate(parts))
    snap = Snapshot(agents, tasks, replace(one_pad_world(), charging_pads=pads), planner_config)
    model = planner_config.energy
    owner = [j for j, ws in enumerate(parts) for _ in ws]
    caps = [inspector_cap(len(ws), n, planner_config) for ws in parts]

    @functools.cache
    def best(i: int, share: tuple) -> float:
        return min((route_time(model, agents[i].position, order) for order in itertools.permutations(share)),
                   default=0.0)

    optimum = min(
        max(best(i, tuple(w for w, m in zip(wps, mask) if m == i)) for i in range(n))
        for mask in itertools.product(range(n), repeat=n_wp)
        if all(len({m for m, o in zip(mask, owner) if o == j}) <= caps[j] for j in range(len(parts))))
    assert makespan_bound(snap).value <= optimum + 1e-9


def test_charge_term_counts_what_must_be_charged_and_no_more(planner_config):
    """Starting at 0.2 the agent must charge first: the bound counts at least the charge the
    work needs beyond the battery, and stays below the plan's makespan (recharge, then fly)."""
    wps = [(4.0 * i, 4.0, 5.0) for i in range(1, 9)]
    snap = lone(wps, battery=0.2, config=planner_config)
    bound = makespan_bound(snap)
    model = planner_config.energy
    images = len(wps) * model.hover(model.work_time)
    assert bound.charge >= images - (0.2 - model.reserve) - 1e-12 > 0
    p, m = measure(snap)
    assert m.makespan is not None and not m.problems, m
    assert any(s.type is TaskType.RECHARGE for s in p.timeline)
    assert bound.value <= m.makespan + 1e-6
    assert bound.value >= bound.charge / model.charge_per_s  # the charging time is in it


@pytest.mark.parametrize("seed", range(4))
def test_bound_below_the_planner_on_small_instances(seed, planner_config):
    """Small instances the planner completes: no timeline problem, the bound below the makespan."""
    inst = long_inspection(seed, planner_config, agents=3, waypoints=24, pads=2)
    p, m = measure(inst.snapshot)
    assert m.makespan is not None, (inst.describe(), p.pending)
    assert m.problems == (), m.problems
    assert makespan_bound(inst.snapshot).value <= m.makespan + 1e-6


def test_timeline_checks_catch_a_battery_below_the_reserve(planner_config):
    inst = long_inspection(0, planner_config, agents=3, waypoints=24, pads=2)
    p = plan(inst.snapshot)
    assert timeline_problems(inst.snapshot, p) == []
    i = next(k for k, s in enumerate(p.timeline) if s.type is TaskType.INSPECT)
    bad = replace(p, timeline=p.timeline[:i] + (replace(p.timeline[i], battery_after=0.05),) + p.timeline[i + 1:])
    got = timeline_problems(inst.snapshot, bad)
    assert any("below the reserve" in g for g in got) and any("battery" in g for g in got), got


def test_progressed_snapshot_removes_the_images_taken(planner_config):
    inst = long_inspection(2, planner_config, agents=3, waypoints=24, pads=2)
    snap = inst.snapshot
    p = plan(snap)
    times = image_times(snap, p)
    at = (times[9] + times[10]) / 2
    later = progressed(snap, p, at)
    assert sum(len(t.waypoints) for t in later.tasks) == inst.waypoints - 10
    for before, after in zip(snap.agents, later.agents):
        assert len(after.queue) <= len(p.queues[before.id])
        assert 0 < after.battery <= max(before.battery, planner_config.recharge_target) + 1e-9
    assert plan(later).pending == ()  # still plannable as the GCS would pass it
