"""What the planner reads (a `Snapshot`) and what it returns (a `Plan`).

The planner is a pure function of a snapshot: the GCS service builds a `Snapshot` from
its registry (`GcsService.snapshot`), calls `gcs.planner.plan` (through
`gcs.planning.plan_snapshot`), and reads the `Plan` as it is. `PlannedStep` is one entry
of the plan's estimated timeline. Nothing here does I/O or reads a clock.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

from acw.config import PlannerConfig
from acw.geometry import Vec3
from acw.tasks import AcwType, Assignment, Task, TaskType
from acw.world import World


@dataclass(frozen=True)
class AgentState:
    """One connected agent as the GCS knows it when it replans (Code 4.3's database row)."""

    id: str
    type: AcwType
    position: Vec3
    battery: float = 1.0  # 0..1, from BATTERY_STATUS
    battery_enough: bool = True  # the companion's own flag (Code 4.4)
    queue: tuple[Assignment, ...] = ()  # the queue as last sent (finished tasks removed)
    holding: str = ""  # tool id held, "" when empty-handed
    drain_ratio: float = 1.0  # learned by acw.energy.DrainEstimator: >1 drains faster
    # The task it is executing. None: the first entry of `queue` (the thesis's assumption,
    # Code 4.7's "task that was being executed according to the previous plan"); "": idle.
    running: str | None = None
    # The pad it holds: claimed first (connection order) when free. The GCS passes the pad of
    # the Recharge it flies or charges on, else the pad it is landed on; "": the planner picks.
    home_pad: str = ""
    # The pad it stands on now (landed within its charging area), "" if none: it holds that pad
    # until its first entry starts, for ever when it has none (gcs.planner.pads).
    on_pad: str = ""

    @property
    def running_id(self) -> str:
        if self.running is not None:
            return self.running
        return self.queue[0].id if self.queue else ""

    def running_entry(self) -> Assignment | None:
        rid = self.running_id
        for entry in self.queue:
            if entry.id == rid:
                return entry
        return None


@dataclass(frozen=True)
class Snapshot:
    """Everything a replan depends on: agents in connection order, tasks in arrival order."""

    agents: tuple[AgentState, ...]
    tasks: tuple[Task, ...]
    world: World
    config: PlannerConfig = field(default_factory=PlannerConfig)
    humans: Mapping[str, Vec3] | None = None  # run-time positions; None: the world's

    def human_positions(self) -> dict[str, Vec3]:
        out = dict(self.world.humans)
        if self.humans:
            out.update(self.humans)
        return out

    def agent(self, agent_id: str) -> AgentState:
        for a in self.agents:
            if a.id == agent_id:
                return a
        raise KeyError(agent_id)


@dataclass(frozen=True)
class PlannedStep:
    """One entry of one agent's estimated timeline, in sim seconds from the replan."""

    agent: str
    task_id: str
    type: TaskType
    start: float  # when the agent begins this entry
    served: float  # when the task's effect happens: image taken, tool handed, slot reached
    finish: float  # end of the entry (monitoring: end of the budgeted horizon)
    battery_after: float
    energy: float  # battery drained by this entry (0 while charging)
    pad: str = ""  # recharge only
    dropped: str = ""  # non-empty: the agent cannot do it (battery); why
    end: Vec3 = (0.0, 0.0, 0.0)  # where the agent is when the entry ends
    landed: float = 0.0  # recharge: when it touches down on its pad (it holds the pad until `finish`)


@dataclass(frozen=True)
class Plan:
    """A queue per agent, tasks left pending with the reason, the timeline, the objective."""

    policy: str
    queues: dict[str, tuple[Assignment, ...]]  # every snapshot agent, in connection order
    pending: tuple[tuple[str, str], ...] = ()  # (task id, reason), in arrival order
    timeline: tuple[PlannedStep, ...] = ()
    objective: float = 0.0  # docs/planner.md: lower is better, same formula for every policy
    breakdown: Mapping[str, float] = field(default_factory=dict)
    warnings: tuple[tuple[str, str], ...] = ()  # (task id, note), e.g. monitoring under-staffed
    agent_types: Mapping[str, AcwType] = field(default_factory=dict)

    def queue_ids(self) -> dict[str, list[str]]:
        return {aid: [e.id for e in q] for aid, q in self.queues.items()}

    def changed_agents(self, old_queues: Mapping[str, Sequence[Assignment]]) -> list[str]:
        """Agents whose queue differs from `old_queues` (so only those are sent a new one)."""
        return [aid for aid, q in self.queues.items() if tuple(old_queues.get(aid, ())) != q]

    def steps_of(self, agent_id: str) -> list[PlannedStep]:
        return [s for s in self.timeline if s.agent == agent_id]

    def to_dict(self) -> dict[str, Any]:
        return {
            "policy": self.policy,
            "queues": {aid: [_entry_dict(e) for e in q] for aid, q in self.queues.items()},
            "pending": [{"id": t, "reason": r} for t, r in self.pending],
            "warnings": [{"id": t, "note": r} for t, r in self.warnings],
            "objective": round(self.objective, 6),
            "breakdown": {k: round(v, 6) for k, v in self.breakdown.items()},
            "timeline": [
                {"agent": s.agent, "id": s.task_id, "type": s.type.value, "start": round(s.start, 3),
                 "served": round(s.served, 3), "finish": round(s.finish, 3),
                 "battery_after": round(s.battery_after, 4),
                 **({"pad": s.pad, "landed": round(s.landed, 3)} if s.pad else {}),
                 **({"dropped": s.dropped} if s.dropped else {})}
                for s in self.timeline
            ],
        }


def _entry_dict(e: Assignment) -> dict[str, Any]:
    d = e.to_dict()
    if e.task.type is TaskType.INSPECT and not e.waypoints:
        d["assigned_waypoints"] = d["waypoints"]
    return d
