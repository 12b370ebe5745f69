"""The default policy against the exhaustive optimum (benchmarks/exhaustive.py) on tiny
instances, and against the thesis policy on the same instances."""

from __future__ import annotations

import random
import statistics

from benchmarks.exhaustive import solve
from benchmarks.planner_instances import random_snapshot
from gcs.planner import plan


def test_default_is_near_the_exhaustive_optimum_on_tiny_instances(world, planner_config):
    rng = random.Random(20261212)
    ratios = []
    for _ in range(40):
        snap = random_snapshot(rng, world, rng.randint(1, 3), rng.randint(1, 4), planner_config)
        best, _, _ = solve(snap)
        got = plan(snap, "default").objective
        assert best <= got + 1e-6, "the exhaustive solver searches a superset of the default's choices"
        ratios.append(got / best)
    within = sum(r <= 1.05 for r in ratios) / len(ratios)
    assert within >= 0.9, (within, max(ratios))


def test_exhaustive_choices_rebuild_to_its_objective(world, planner_config):
    from gcs.planner.default import Builder
    from gcs.planner.sim import make_context

    rng = random.Random(7)
    for _ in range(10):
        snap = random_snapshot(rng, world, 3, 3, planner_config)
        best, choices, _ = solve(snap)
        b = Builder(snap, make_context(snap))
        assert abs(b.total(b.build(choices)) - best) < 1e-6


def test_default_beats_thesis_on_average(world, planner_config):
    rng = random.Random(99)
    ratios = []
    for _ in range(40):
        snap = random_snapshot(rng, world, 3, 5, planner_config)
        ratios.append(plan(snap, "thesis").objective / plan(snap, "default").objective)
    assert statistics.mean(ratios) > 1.1
