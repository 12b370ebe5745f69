"""The replan-time shortcuts change no number: legs memoised by EnergyModel, trials skipped by
lower bound; the GCS adapter pauses the garbage collector (the pure planner does not)."""

import gc
import math
import random
from dataclasses import replace

import pytest

import gcs.planner as P
from acw.config import load_planner, load_world
from acw.energy import EnergyModel
from benchmarks.planner_instances import random_snapshot
from gcs.planner import plan
from gcs.planner.default import Builder
from gcs.planner.routes import route_time
from gcs.planner.sim import make_context
from gcs.planning import plan_snapshot


def _direct(m: EnergyModel, a, b):
    """The formulas as written before the memo (path length, flight time)."""
    horiz = math.hypot(b[0] - a[0], b[1] - a[1])
    if m.transit_low is not None and m.transit_high is not None and horiz > m.transit_direct_within:
        climb = lambda z: max(abs(m.transit_low - z), abs(m.transit_high - z))  # noqa: E731
        return (climb(a[2]) + horiz + climb(b[2]),
                horiz / m.cruise_speed + (climb(a[2]) + climb(b[2])) / m.climb_speed)
    return math.dist(a, b), max(horiz / m.cruise_speed, abs(b[2] - a[2]) / m.climb_speed)


def test_memoised_legs_equal_the_formulas():
    rng = random.Random(3)
    for m in (EnergyModel(), EnergyModel(transit_low=4.0, transit_high=9.4), load_planner().energy):
        pts = [(rng.uniform(-30, 30), rng.uniform(-30, 30), rng.uniform(0, 10)) for _ in range(20)]
        pts += [(0, 0, 2), (0.0, 0.0, 2.0), (0.5, 0.0, 1.0)]
        for _ in range(2):  # cold, then from the memo
            for a in pts:
                for b in pts:
                    length, t = _direct(m, a, b)
                    assert m.path_length(a, b) == length and m.flight_time(a, b) == t
                    assert m.flight(a, b, 0.3) == (m.per_metre * length + m.hover(t, 0.3), t)
        assert m.flight_time(list(pts[0]), list(pts[1])) == _direct(m, pts[0], pts[1])[1]  # unhashable
        assert m == replace(m) and hash(m) == hash(replace(m)) and "_legs" not in repr(m)


def test_plan_snapshot_pauses_and_restores_gc_state():
    world, config = load_world(), load_planner()
    snap = random_snapshot(random.Random(1), world, 5, 10, config)
    seen = []
    real = P.plan

    def spy(s, policy):
        seen.append(gc.isenabled())
        return real(s, policy)

    P.plan = spy
    try:
        assert gc.isenabled()
        assert plan_snapshot(snap, "default") == real(snap, "default")
        assert gc.isenabled() and seen == [False]
        gc.disable()
        try:
            plan_snapshot(snap, "default")
            assert not gc.isenabled()
        finally:
            gc.enable()
    finally:
        P.plan = real


def test_the_pure_planner_leaves_the_collector_alone(monkeypatch):
    def refuse() -> None:
        raise AssertionError("gcs.planner switched the garbage collector")

    monkeypatch.setattr(gc, "disable", refuse)
    monkeypatch.setattr(gc, "enable", refuse)
    world, config = load_world(), load_planner()
    snap = random_snapshot(random.Random(1), world, 5, 10, config)
    for policy in ("default", "thesis"):
        plan(snap, policy)
    assert gc.isenabled()


def _plans(snaps, policy="default"):
    out = []
    for s in snaps:
        p = plan(s, policy)
        held = replace(s, agents=tuple(replace(a, queue=p.queues[a.id]) for a in s.agents))
        out += [p, plan(held, policy)]
    return [(p.queues, p.objective, p.breakdown, p.timeline, p.pending, p.warnings) for p in out]


def test_pruning_by_lower_bound_changes_no_plan(monkeypatch):
    """pick() skips trials whose lower bound cannot beat the best so far: the plans (first and
    held, small and 5 x 10 with long inspections and low batteries) are those without it."""
    world, config = load_world(), load_planner()
    rng = random.Random(5010)
    snaps = [random_snapshot(rng, world, 5, 10, config, max_wps=8, spread=50.0) for _ in range(25)]
    snaps += [random_snapshot(rng, world, 3, 5, config) for _ in range(25)]
    pruned = _plans(snaps)
    monkeypatch.setattr(Builder, "lower_bound", lambda self, task, choice, cursors: -math.inf)
    assert _plans(snaps) == pruned


def _varied(rng: random.Random, snap):
    """`snap` with the agents' drain ratios, tools held and batteries shaken up (the bounds'
    payload, drain and recharge cases)."""
    tools = sorted(snap.world.tools)
    agents = tuple(replace(a, drain_ratio=rng.choice((1.0, 0.6, 1.7)), battery=rng.choice((a.battery, 0.2, 0.97)),
                           holding=rng.choice(("", "", *tools))) for a in snap.agents)
    return replace(snap, agents=agents)


def _check_bounds(snaps) -> tuple[int, int]:
    """Every option of every task, along the greedy build: the bound is at most what apply()
    adds, and inf only for options apply() refuses. (checked, refused-by-bound)."""
    checked = infinite = 0
    for snap in snaps:
        b = Builder(snap, make_context(snap))
        cursors = b.start()
        for task in b.tasks:
            for choice in b.all_options(task, cursors):
                got = b.apply(task, choice, cursors)
                bound = b.lower_bound(task, choice, cursors)
                if bound == math.inf:
                    assert got is None, (task, choice, got)
                    infinite += 1
                elif got is not None and bound > -math.inf:
                    assert bound <= got[1], (task, choice, bound, got[1])
                    checked += 1
            best = b.pick(task, cursors, b.greedy_options(task, cursors)[0])
            if best is not None:
                cursors = best[1][0]
    return checked, infinite


def test_lower_bound_is_below_every_trial(world, planner_config):
    rng = random.Random(77)
    snaps = [random_snapshot(rng, world, 5, 10, planner_config, max_wps=8, spread=50.0) for _ in range(30)]
    checked, _ = _check_bounds(snaps)
    assert checked > 100


@pytest.mark.parametrize("fragment", [True, False])
def test_lower_bound_holds_for_held_plans_tools_drains_and_long_tours(world, planner_config, fragment):
    """Replans (previous choices, running tasks), payloads, learned drains, low and full
    batteries, and tours past PAIR_BOUND_TOUR (pairs bounded the O(1) way). With fragmentation
    an inspection is never refused for its battery (it is cut around recharges): the bounds'
    battery cases (inf) are those of deliveries and monitoring, and of every task without it."""
    from gcs.planner.default import PAIR_BOUND_TOUR

    planner_config = replace(planner_config, fragment=fragment)
    rng = random.Random(78)
    snaps = []
    for i in range(40):
        snap = _varied(rng, random_snapshot(rng, world, 5, 6, planner_config, max_wps=PAIR_BOUND_TOUR + 6, spread=50.0))
        if i % 2:
            p = plan(snap)
            snap = replace(snap, agents=tuple(replace(a, queue=p.queues[a.id]) for a in snap.agents))
        snaps.append(snap)
    checked, infinite = _check_bounds(snaps)
    assert checked > 300 and (infinite > 0 or fragment)


def _plain_pick(self, task, cursors, options):
    """Builder.pick before the kept-first scan and the lower bounds: every option in order."""
    from gcs.planner.default import KEEP_MARGIN_ABS, KEEP_MARGIN_REL

    prev = self.prev_choice(task)
    best = kept = None
    for choice in options:
        got = self.apply(task, choice, cursors)
        if got is None:
            continue
        if best is None or got[1] < best[1][1] - 1e-9:
            best = (choice, got)
        if choice == prev:
            kept = (choice, got)
    if best is not None and kept is not None:
        margin = KEEP_MARGIN_ABS + KEEP_MARGIN_REL * abs(best[1][1])
        if kept[1][1] <= best[1][1] + margin:
            return kept
    return best


def test_kept_first_pick_changes_no_plan(monkeypatch, world, planner_config):
    """pick() tries the previous choice first and skips the trials whose bound cannot displace
    it (falling back to the plain scan when the kept choice wins by too little): the plans,
    first and held, are those of trying every option in order."""
    rng = random.Random(5011)
    snaps = [random_snapshot(rng, world, 5, 10, planner_config, max_wps=8, spread=50.0) for _ in range(20)]
    snaps += [_varied(rng, random_snapshot(rng, world, 5, 8, planner_config, max_wps=14, spread=50.0)) for _ in range(15)]
    snaps += [random_snapshot(rng, world, 3, 5, planner_config) for _ in range(15)]
    fast = _plans(snaps)
    monkeypatch.setattr(Builder, "pick", _plain_pick)
    assert _plans(snaps) == fast


def test_row_and_inspection_shortcuts_keep_the_numbers():
    """EnergyModel.flight_times is flight_time per point, and an inspection's estimate (whose
    loop writes model.flight and model.hover out) is the sum of those calls."""
    from acw.energy import estimate
    from acw.tasks import Assignment, Task, TaskType

    world = load_world()
    rng = random.Random(12)
    for m in (EnergyModel(), EnergyModel(transit_low=4.0, transit_high=9.4).scaled(1.3), load_planner().energy):
        pts = [(rng.uniform(-30, 30), rng.uniform(-30, 30), rng.uniform(0, 10)) for _ in range(9)]
        start = (1.0, -2.0, 0.5)
        assert m.flight_times(start, pts) == [m.flight_time(start, p) for p in pts]
        assert m.flight_times(list(start), pts) == [m.flight_time(start, p) for p in pts]  # unhashable
        for holding in ("", *sorted(world.tools)):
            load = world.tools[holding].mass if holding else 0.0
            e = t = 0.0
            here = start
            for p in pts:
                de, dt = m.flight(here, p, load)
                e, t, here = e + (de + m.hover(m.work_time, load)), t + (dt + m.work_time), p
            got = estimate(m, Assignment(Task("t", TaskType.INSPECT, waypoints=tuple(pts))), start, world, holding=holding)
            assert (got.energy, got.duration, got.end) == (e, t, pts[-1])


def test_short_tour_splits_are_the_exhaustive_optimum():
    """balanced_split on short tours (pairs, and trios with the bounded search) finds the
    least (latest, total) finish over every agent order and every cut of the tour."""
    import itertools

    from gcs.planner.routes import EXHAUSTIVE_TOUR, balanced_split, chain

    model = load_planner().energy
    rng = random.Random(11)
    for _ in range(60):
        n = rng.randint(2, EXHAUSTIVE_TOUR)
        wps = [(rng.uniform(-40, 40), rng.uniform(-40, 40), rng.uniform(1, 10)) for _ in range(n)]
        starts = [((rng.uniform(-40, 40), rng.uniform(-40, 40), 0.0), rng.uniform(0, 60)) for _ in range(rng.choice((2, 3)))]
        tour = chain(wps)

        def finish(a: int, piece, starts=starts) -> float:
            pos, t0 = starts[a]
            return t0 + min(route_time(model, pos, piece), route_time(model, pos, piece[::-1]))

        k = min(len(starts), n)
        best = min(
            (max(fs), sum(fs))
            for agents in itertools.permutations(range(len(starts)), k)
            for cuts in itertools.combinations(range(1, n), k - 1)
            for fs in [[finish(a, tour[i:j]) for a, i, j in zip(agents, (0, *cuts), (*cuts, n))]]
        )
        shares = balanced_split(wps, starts, model, tour)
        fs = [starts[a][1] + route_time(model, starts[a][0], s) for a, s in enumerate(shares) if s]
        assert abs(max(fs) - best[0]) < 1e-6 and abs(sum(fs) - best[1]) < 1e-6
