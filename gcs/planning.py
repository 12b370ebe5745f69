"""The one place the service meets the pure planner (gcs/planner, issue 3).

Why: the service only needs "queues per agent, pending reasons, objective"; building the
snapshot and reading the plan back is kept here so a change of the planner's API touches
one file, and tests can hand the service any callable with the same shape.
"""

from __future__ import annotations

import gc
from contextlib import contextmanager
from dataclasses import dataclass, field
from typing import Any, Callable, Iterator, Mapping, Sequence

from acw.config import PlannerConfig, World
from acw.geometry import Vec3
from acw.tasks import AcwType, Assignment, Task


@dataclass(frozen=True)
class AgentView:
    """What the service knows of one connected agent when it replans."""

    id: str
    type: AcwType
    position: Vec3
    battery: float
    battery_enough: bool
    queue: tuple[Assignment, ...]
    holding: str = ""
    drain_ratio: float = 1.0
    running: str | None = None  # task the companion runs; None = the queue's first entry
    home_pad: str = ""  # the pad it holds now (recharging or standing on it); "": the planner picks


@dataclass(frozen=True)
class PlanView:
    queues: dict[str, tuple[Assignment, ...]]
    pending: dict[str, str] = field(default_factory=dict)  # task id -> reason
    objective: float | None = None
    timeline: list[dict[str, Any]] = field(default_factory=list)


Planner = Callable[[Sequence[AgentView], Sequence[Task], World, Mapping[str, Vec3], PlannerConfig, str], PlanView]


def core_planner(agents: Sequence[AgentView], tasks: Sequence[Task], world: World,
                 humans: Mapping[str, Vec3], config: PlannerConfig, policy: str) -> PlanView:
    """Adapter onto gcs.planner.plan(snapshot, policy)."""
    from gcs import planner as P  # issue 3's package

    states = []
    for a in agents:
        kwargs: dict[str, Any] = dict(
            id=a.id, type=a.type, position=a.position, battery=a.battery,
            battery_enough=a.battery_enough, queue=a.queue, holding=a.holding,
            drain_ratio=a.drain_ratio, running=a.running, home_pad=a.home_pad,
        )
        fields = getattr(P.AgentState, "__dataclass_fields__", {})
        kwargs = {k: v for k, v in kwargs.items() if not fields or k in fields}
        states.append(P.AgentState(**kwargs))
    snap_fields = getattr(P.Snapshot, "__dataclass_fields__", {})
    skw: dict[str, Any] = dict(agents=tuple(states), tasks=tuple(tasks), world=world, humans=dict(humans), config=config)
    skw = {k: v for k, v in skw.items() if not snap_fields or k in snap_fields}
    plan = plan_snapshot(P.Snapshot(**skw), policy)
    return from_plan(plan)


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


def plan_snapshot(snapshot: Any, policy: str) -> Any:
    """gcs.planner.plan(snapshot, policy) as the service runs it: with the collector paused
    (benchmarks/bench_planner.py times this call)."""
    from gcs import planner as P

    with collector_paused():
        return P.plan(snapshot, policy)


def from_plan(plan: Any) -> PlanView:
    queues = {aid: tuple(q) for aid, q in dict(plan.queues).items()}
    pending: dict[str, str] = {}
    for p in getattr(plan, "pending", ()) or ():
        if isinstance(p, str):
            pending[p] = ""
        elif isinstance(p, tuple):
            pending[str(p[0])] = str(p[1]) if len(p) > 1 else ""
        else:
            tid = getattr(p, "task_id", None) or getattr(p, "id", None) or getattr(getattr(p, "task", None), "id", "?")
            pending[str(tid)] = str(getattr(p, "reason", ""))
    if isinstance(getattr(plan, "pending", None), Mapping):
        pending = {str(k): str(v) for k, v in plan.pending.items()}
    timeline = []
    for e in getattr(plan, "timeline", ()) or ():
        if hasattr(e, "__dataclass_fields__"):
            timeline.append({k: _plain(getattr(e, k)) for k in e.__dataclass_fields__})
        elif isinstance(e, Mapping):
            timeline.append({k: _plain(v) for k, v in e.items()})
    obj = getattr(plan, "objective", None)
    try:
        obj = float(obj) if obj is not None and not isinstance(obj, Mapping) else obj
    except (TypeError, ValueError):
        obj = None
    return PlanView(queues, pending, obj, timeline)


def _plain(v: Any) -> Any:
    if isinstance(v, (str, int, float, bool)) or v is None:
        return v
    if isinstance(v, (list, tuple)):
        return [_plain(x) for x in v]
    if isinstance(v, Mapping):
        return {str(k): _plain(x) for k, x in v.items()}
    return str(v)
