"""The High-Level Planner (thesis §4.2, docs/design.md §4): a pure function snapshot → plan.

    from gcs.planner import AgentState, Snapshot, plan
    p = plan(Snapshot(agents, tasks, world, config), policy="default")
    p.queues["uav_1"]        # tuple of acw.tasks.Assignment, in execution order
    p.pending                # ((task id, reason), ...)
    p.objective              # the same documented objective for every policy

Deterministic, no I/O, never raises on odd fleets (no agents, no battery, too few agents
for a monitoring task) and never blocks: what cannot be served is pending, with the reason.
See docs/planner.md.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import replace

from acw.config import POLICIES  # defined once, with the planner config that names a policy
from acw.tasks import Assignment, TaskError, TaskType, validate_task
from gcs.planner.model import AgentState, Plan, PlannedStep, Snapshot
from gcs.planner.objective import objective
from gcs.planner.pads import replay
from gcs.planner.sim import Context, make_context

__all__ = ["AgentState", "Plan", "Snapshot", "PlannedStep", "POLICIES", "plan", "evaluate"]


def plan(snapshot: Snapshot, policy: str = "default") -> Plan:
    """Queues for every agent of `snapshot` under `policy` ("thesis" or "default").

    Pure: it does not touch the garbage collector either; the GCS calls it through
    gcs.planning.plan_snapshot, which pauses the collector around it (process-wide state).
    """
    if policy not in POLICIES:
        raise ValueError(f"unknown policy {policy!r} (choose from {', '.join(POLICIES)})")
    return _plan(snapshot, policy)


def _plan(snapshot: Snapshot, policy: str) -> Plan:
    order = {t.id: i for i, t in enumerate(snapshot.tasks)}
    snapshot, refused = _valid_only(snapshot)
    if refused:
        p = _plan(snapshot, policy)
        return replace(p, pending=tuple(sorted(p.pending + tuple(refused), key=lambda x: order.get(x[0], -1))))
    ctx = make_context(snapshot)
    if policy == "thesis":
        from gcs.planner.thesis import plan_thesis

        cursors, pending, notes = plan_thesis(snapshot, ctx)
    else:
        from gcs.planner.default import plan_default

        cursors, pending, notes = plan_default(snapshot, ctx)
    queues = {a.id: cursors[a.id].entries for a in snapshot.agents}
    return finish(snapshot, ctx, policy, queues, pending, notes)


def _valid_only(snapshot: Snapshot) -> tuple[Snapshot, list[tuple[str, str]]]:
    """Tasks that fail validation (a caller that skipped it) are left pending, not raised."""
    refused, keep = [], []
    seen: set[str] = set()
    for t in snapshot.tasks:
        if t.id in seen:
            refused.append((t.id, "invalid: duplicate task id (an update replaces the task, Code 4.2)"))
            continue
        seen.add(t.id)
        if t.type is TaskType.RECHARGE:
            refused.append((t.id, "invalid: recharge tasks are created by the planner only"))
            continue
        try:
            validate_task(t, snapshot.world, max_monitor_number=snapshot.config.max_monitor_number)
        except TaskError as e:
            refused.append((t.id, f"invalid: {e}"))
            continue
        keep.append(t)
    if not refused:
        return snapshot, []
    return replace(snapshot, tasks=tuple(keep)), refused


def evaluate(snapshot: Snapshot, queues: Mapping[str, Sequence[Assignment]], policy: str = "given") -> Plan:
    """Judge any queues (another planner's, an operator's) with the planner's objective."""
    ctx = make_context(snapshot)
    qs = {a.id: tuple(queues.get(a.id, ())) for a in snapshot.agents}
    queued = {e.id for q in qs.values() for e in q}
    pending = [(t.id, "not in any queue") for t in snapshot.tasks if t.id not in queued]
    return finish(snapshot, ctx, policy, qs, pending, [])


def finish(snapshot: Snapshot, ctx: Context, policy: str, queues: dict[str, tuple[Assignment, ...]],
           pending: list[tuple[str, str]], notes: list[tuple[str, str]], steps: list[PlannedStep] | None = None) -> Plan:
    if steps is None:
        steps = replay(ctx, snapshot, queues).steps
    total, parts = objective(snapshot, queues, steps)
    dropped = {s.task_id for s in steps if s.dropped and s.type is not TaskType.RECHARGE}
    notes = list(notes) + [(t, "an agent's battery cannot reach it (emergency recharge first)") for t in sorted(dropped)]
    order = {t.id: i for i, t in enumerate(snapshot.tasks)}
    pending = sorted(pending, key=lambda p: order.get(p[0], len(order)))
    return Plan(policy, queues, tuple(pending), tuple(steps), total, parts, tuple(notes),
                {a.id: a.type for a in snapshot.agents})
