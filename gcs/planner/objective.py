"""The objective every plan is judged by, whatever policy made it (docs/planner.md).

    J = Σ_tasks w(type) · C(task)            priority-weighted service times (s)
      + ENERGY_WEIGHT · Σ_agents drain (%)   battery spent, in percent of a battery
      + Σ_interrupted w(type) · INTERRUPT_S  running tasks taken off their agent
    (lower is better)

C(task): Deliver, the hand-over; Inspect, the last image of the last inspector; Monitor,
the mean over the *requested* slots of the time each slot is first held, an empty slot
counting PENDING_S. A task no agent serves (not queued, or dropped by the battery) counts
PENDING_S. Weights follow the thesis's priorities (§3.1): Deliver 3, Inspect 2, Monitor 1.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence

from acw.tasks import Assignment, Task, TaskType
from gcs.planner.model import PlannedStep, Snapshot

WEIGHTS = {TaskType.DELIVER: 3.0, TaskType.INSPECT: 2.0, TaskType.MONITOR: 1.0, TaskType.RECHARGE: 0.0}
PENDING_S = 1000.0  # what an unserved task (or empty monitoring slot) counts, in seconds
INTERRUPT_S = 10.0  # what taking a running task off its agent counts, in seconds
ENERGY_WEIGHT = 1.0  # per percent of a battery drained


def task_term(task: Task, served: Sequence[float], parts_expected: int | None = None) -> float:
    """w · C for one task from the served times of its (undropped) entries."""
    w = WEIGHTS[task.type]
    if task.type is TaskType.MONITOR:
        n = max(1, task.number)
        got = sorted(served)[:n]
        return w * (sum(got) + (n - len(got)) * PENDING_S) / n
    if not served or (parts_expected is not None and len(served) < parts_expected):
        return w * PENDING_S
    return w * max(served)


def interruption_term(snap: Snapshot, queues: Mapping[str, Sequence[Assignment]]) -> float:
    """A running task that is no longer the agent's first entry was interrupted."""
    live = {t.id: t for t in snap.tasks}
    total = 0.0
    for a in snap.agents:
        run = a.running_entry()
        if run is None:
            continue
        task = live.get(run.id)
        if task is None and run.type is not TaskType.RECHARGE:
            continue  # finished or cancelled: nothing to interrupt
        q = queues.get(a.id, ())
        kept = bool(q) and q[0].id == run.id and q[0].type is run.type
        if not kept:
            total += WEIGHTS[run.type] * INTERRUPT_S
    return total


def objective(snap: Snapshot, queues: Mapping[str, Sequence[Assignment]], steps: Sequence[PlannedStep]) -> tuple[float, dict[str, float]]:
    served: dict[str, list[float]] = {}
    parts: dict[str, int] = {}
    energy = 0.0
    for s in steps:
        energy += s.energy
        if s.type is TaskType.RECHARGE:
            continue
        parts[s.task_id] = parts.get(s.task_id, 0) + 1
        if not s.dropped:
            served.setdefault(s.task_id, []).append(s.served)
    completion = pending = 0.0
    for t in snap.tasks:
        term = task_term(t, served.get(t.id, []), parts.get(t.id))
        unserved = (t.type is not TaskType.MONITOR and term == WEIGHTS[t.type] * PENDING_S) or (
            t.type is TaskType.MONITOR and not served.get(t.id)
        )
        if unserved:
            pending += term
        else:
            completion += term
    e = ENERGY_WEIGHT * 100.0 * energy
    intr = interruption_term(snap, queues)
    total = completion + pending + e + intr
    return total, {"completion": completion, "pending": pending, "energy": e, "interruption": intr}
