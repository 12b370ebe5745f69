"""Property tests (hypothesis): every plan respects capabilities, priorities, battery
feasibility with the reserve; deterministic; no task lost or duplicated."""

from __future__ import annotations

import copy
import random
from dataclasses import replace

from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from benchmarks.planner_instances import random_snapshot
from gcs.planner import evaluate, plan
from gcs.planner.default import KEEP_MARGIN_ABS, KEEP_MARGIN_REL

from .invariants import check_plan

SETTINGS = settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])


@st.composite
def snapshots(draw, world, config):
    seed = draw(st.integers(0, 2**31))
    n_agents = draw(st.integers(0, 5))
    n_tasks = draw(st.integers(0, 7))
    snap = random_snapshot(random.Random(seed), world, n_agents, n_tasks, config, max_wps=8)
    # Sometimes a harsher fleet: drained batteries, faster drain than configured.
    if draw(st.booleans()):
        agents = tuple(replace(a, battery=draw(st.floats(0.0, 0.4)), drain_ratio=draw(st.floats(0.5, 3.0)))
                       for a in snap.agents)
        snap = replace(snap, agents=agents)
    return snap


def test_default_plans_respect_every_rule(world, planner_config):
    @SETTINGS
    @given(snapshots(world, planner_config))
    def run(snap):
        p = plan(snap, "default")
        check_plan(snap, p, feasible=True)

    run()


def test_thesis_plans_respect_capabilities_priorities_and_keep_every_task(world, planner_config):
    @SETTINGS
    @given(snapshots(world, planner_config))
    def run(snap):
        check_plan(snap, plan(snap, "thesis"), feasible=False)

    run()


def test_plans_are_deterministic_and_the_objective_is_the_evaluators(world, planner_config):
    @settings(max_examples=30, deadline=None)
    @given(snapshots(world, planner_config), st.sampled_from(["thesis", "default"]))
    def run(snap, policy):
        a = plan(snap, policy)
        b = plan(copy.deepcopy(snap), policy)
        assert a.queues == b.queues and a.pending == b.pending and a.objective == b.objective
        assert a.timeline == b.timeline
        again = evaluate(snap, a.queues)
        assert abs(again.objective - a.objective) < 1e-6

    run()


def test_replanning_an_unchanged_scene_changes_nothing(world, planner_config):
    """No churn: agents holding exactly the queues of the last plan keep them, unless the
    replan found a plan clearly better than the held one (docs/planner.md: the previous
    choices are kept unless the new plan beats them by more than the keep margin; the
    search is heuristic, so starting from the held plan can reveal a better one)."""

    @settings(max_examples=40, deadline=None)
    @given(snapshots(world, planner_config))
    def run(snap):
        p = plan(snap, "default")
        held = replace(snap, agents=tuple(replace(a, queue=p.queues[a.id], running=None) for a in snap.agents))
        q = plan(held, "default")
        if q.changed_agents(p.queues):
            margin = KEEP_MARGIN_ABS + KEEP_MARGIN_REL * abs(q.objective)
            assert p.objective > q.objective + margin, (p.objective, q.objective)

    run()


def test_replans_with_held_queues_keep_every_rule(world, planner_config):
    """Agents hold an earlier plan while tasks finish or arrive: rules still hold."""

    @settings(max_examples=40, deadline=None)
    @given(snapshots(world, planner_config), st.integers(0, 2**31), st.sampled_from(["thesis", "default"]))
    def run(snap, seed, first_policy):
        rng = random.Random(seed)
        p = plan(snap, first_policy)
        gone = {t.id for t in snap.tasks if rng.random() < 0.4}
        extra = random_snapshot(rng, world, 0, 3, planner_config).tasks
        extra = tuple(replace(t, id=f"new_{t.id}") for t in extra)
        agents = tuple(replace(a, queue=tuple(e for e in p.queues[a.id] if e.id not in gone)) for a in snap.agents)
        later = replace(snap, agents=agents, tasks=tuple(t for t in snap.tasks if t.id not in gone) + extra)
        check_plan(later, plan(later, "default"), feasible=True)
        check_plan(later, plan(later, "thesis"), feasible=False)

    run()
