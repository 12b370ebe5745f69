"""The replan-time memos change no number: legs memoised by EnergyModel, GC state restored."""

import gc
import math
import random
from dataclasses import replace

from acw.config import load_planner, load_world
from acw.energy import EnergyModel

from benchmarks.planner_instances import random_snapshot
from gcs.planner import plan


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


def test_plan_restores_gc_state():
    world, config = load_world(), load_planner()
    snap = random_snapshot(random.Random(1), world, 5, 10, config)
    assert gc.isenabled()
    plan(snap)
    assert gc.isenabled()
    gc.disable()
    try:
        plan(snap)
        assert not gc.isenabled()
    finally:
        gc.enable()
