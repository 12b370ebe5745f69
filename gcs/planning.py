"""Where the service calls the pure planner (gcs/planner): only what must stay at the edge.

The service builds the planner's own `Snapshot` and reads its `Plan` directly; this module
keeps the process-wide part of the call (the garbage collector paused around it) and the
shape of a planner as the service takes it, so tests can hand the service a toy planner.
"""

from __future__ import annotations

import gc
from collections.abc import Callable, Iterator
from contextlib import contextmanager

from acw.status import TimelineStep
from gcs import planner
from gcs.planner import Plan, PlannedStep, Snapshot

# What GcsService calls to replan: snapshot, policy name -> plan.
Planner = Callable[[Snapshot, str], Plan]


@contextmanager
def collector_paused() -> Iterator[None]:
    """No cyclic garbage collection inside the block (the collector's state is restored).

    Why: a replan allocates many short-lived tuples (freed by reference counting) whose
    count still triggers collections, and a full one walks the whole service heap: those
    were most of the replan-time outliers. Here and not in gcs.planner because the switch
    is process-wide state, and the planner is a pure function of its snapshot.
    """
    collecting = gc.isenabled()
    if collecting:
        gc.disable()
    try:
        yield
    finally:
        if collecting:
            gc.enable()


def plan_snapshot(snapshot: Snapshot, policy: str) -> Plan:
    """gcs.planner.plan(snapshot, policy) as the service runs it: with the collector paused
    (benchmarks/bench_planner.py times this call). The service's default `Planner`."""
    with collector_paused():
        return planner.plan(snapshot, policy)


def timeline_step(s: PlannedStep) -> TimelineStep:
    """One planned step as the status document's `plan.timeline` entry."""
    return TimelineStep(s.agent, s.task_id, s.type, s.start, s.served, s.finish, s.battery_after, s.energy,
                        s.pad, s.dropped, s.end)
