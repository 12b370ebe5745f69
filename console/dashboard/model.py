"""What the dashboard shows: immutable views of the GCS's status document.

The GCS's document is parsed by `acw.status.StatusDocument.from_dict` (the one schema the
GCS writes); `DashboardState.from_status` turns it into what the widgets draw: one
`DashboardAgent` per fleet row, one `DashboardTask` per task row (with its planned span),
the plan's `TimelineBar`s, and the event log lines the sources add (`EventView`).
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping
from dataclasses import dataclass, field
from enum import StrEnum
from typing import Any

from acw.geometry import Vec3
from acw.status import AgentStatus, StatusDocument, TaskStatus, TimelineStep
from acw.tasks import IntakeResult


class Severity(StrEnum):
    DEBUG = "debug"
    INFO = "info"
    WARNING = "warning"
    ERROR = "error"

    @classmethod
    def parse(cls, text: Any) -> Severity:
        key = str(text or "info").strip().lower()
        key = {"warn": "warning", "err": "error", "critical": "error", "fatal": "error"}.get(key, key)
        try:
            return cls(key)
        except ValueError:
            return cls.INFO

    @property
    def rank(self) -> int:
        return ["debug", "info", "warning", "error"].index(self.value)


class NodeState(StrEnum):
    """Groot's four node states."""

    IDLE = "idle"
    RUNNING = "running"
    SUCCESS = "success"
    FAILURE = "failure"

    @classmethod
    def parse(cls, value: Any) -> NodeState:
        if isinstance(value, int) and not isinstance(value, bool):
            # BehaviorTree.CPP's NodeStatus numbering: IDLE 0, RUNNING 1, SUCCESS 2, FAILURE 3.
            return [cls.IDLE, cls.RUNNING, cls.SUCCESS, cls.FAILURE][value] if 0 <= value <= 3 else cls.IDLE
        key = str(value).strip().lower()
        key = {"invalid": "idle", "succeeded": "success", "failed": "failure", "skipped": "idle"}.get(key, key)
        try:
            return cls(key)
        except ValueError:
            return cls.IDLE


def _vec(v: Any) -> Vec3 | None:
    """A task parameter's point ([x, y, z] numbers), None when it is not one."""
    if isinstance(v, (list, tuple)) and len(v) == 3 and all(
            isinstance(c, (int, float)) and not isinstance(c, bool) for c in v):
        return (float(v[0]), float(v[1]), float(v[2]))
    return None


# MAV_LANDED_STATE as the GCS reports it from EXTENDED_SYS_STATE.
LANDED_STATES = {0: "", 1: "landed", 2: "in air", 3: "taking off", 4: "landing"}


@dataclass(frozen=True)
class DashboardAgent:
    """One agent of the fleet as its row, map marker and BT view show it."""

    id: str
    type: str = "?"
    connected: bool = False
    since_beacon: float | None = None  # seconds since the last agent beacon
    telemetry_age: float | None = None  # seconds since the autopilot's last telemetry
    battery: float | None = None  # fraction 0..1
    battery_enough: bool | None = None
    flight: str = ""  # landed / taking off / in air / landing
    mode: str = ""
    armed: bool | None = None
    position: Vec3 | None = None
    queue: tuple[str, ...] = ()
    current: str = ""  # the task being executed (the queue's first)
    tool: str = ""
    waiting_permission: bool = False
    bt: Mapping[str, NodeState] = field(default_factory=dict)  # node key (depth-first index) → state
    bt_tree: str = ""  # tree file or id the companion loaded ("": the trees directory's)
    route: tuple[Vec3, ...] = ()  # where its current task takes it
    autopilot_link: str = "ok"  # the companion's link to its autopilot (acw.status.AUTOPILOT_LINK_STATES)

    @property
    def autopilot_warning(self) -> str:
        """Why the companion cannot fly its vehicle ("" when it can, or is not connected)."""
        if not self.connected or self.autopilot_link == "ok":
            return ""
        return {"telemetry_frozen": "AP FROZEN", "lost": "AP LOST"}.get(self.autopilot_link, "AP FAILED")

    @property
    def low_battery(self) -> bool:
        return self.battery_enough is False or (self.battery is not None and self.battery < 0.25)

    @classmethod
    def of(cls, a: AgentStatus) -> DashboardAgent:
        states = a.bt.states if a.bt is not None else ()
        return cls(
            id=a.id,
            type=a.type.value,
            connected=a.connected,
            since_beacon=a.last_beacon_age,
            telemetry_age=a.telemetry_age,
            battery=a.battery,
            battery_enough=a.battery_enough,
            flight=LANDED_STATES.get(a.landed_state, ""),
            mode=a.mode or "",
            armed=a.armed,
            position=a.position,
            queue=a.queue,
            current=a.queue[0] if a.queue else "",
            tool=a.holding,
            waiting_permission=bool(a.permission_waiting),
            bt={str(i): NodeState.parse(v) for i, v in enumerate(states)},
            autopilot_link=a.autopilot_link,
        )


@dataclass(frozen=True)
class DashboardTask:
    """One task as its row shows it."""

    id: str
    type: str
    state: str = "pending"
    agents: tuple[str, ...] = ()
    params: Mapping[str, Any] = field(default_factory=dict)
    reason: str = ""  # why pending / failed
    priority: int | None = None
    start: float | None = None  # planned start, sim seconds from the last replan (the plan's timeline)
    end: float | None = None
    waypoints_total: int = 0  # inspections: the operator's waypoints and those imaged (acw.status)
    waypoints_done: int = 0
    done: tuple[Vec3, ...] = ()

    @property
    def waypoints(self) -> tuple[Vec3, ...]:
        return tuple(p for p in (_vec(w) for w in self.params.get("waypoints", ()) or ()) if p)

    @property
    def open_waypoints(self) -> tuple[Vec3, ...]:
        """The waypoints not imaged yet."""
        done = set(self.done)
        return tuple(w for w in self.waypoints if w not in done)

    def describe_params(self) -> str:
        p = self.params
        if self.type == "inspect":
            wps = self.waypoints
            return " ".join(f"({x:g},{y:g},{z:g})" for x, y, z in wps[:4]) + (f" +{len(wps) - 4}" if len(wps) > 4 else "")
        if self.type == "monitor":
            return f"{p.get('human', '?')} d={p.get('distance', '?')} n={p.get('number', '?')}"
        if self.type == "deliver":
            return f"{p.get('tool', '?')} → {p.get('human', '?')}"
        if self.type == "recharge":
            return f"{p.get('pad', '?')}"
        return ", ".join(f"{k}={v}" for k, v in p.items())

    def as_form_data(self) -> dict[str, Any]:
        """The task as the intake dict, to prefill the edit form."""
        keep = {"inspect": ("waypoints",), "monitor": ("human", "distance", "number"), "deliver": ("tool", "human")}
        d: dict[str, Any] = {"id": self.id, "type": self.type}
        d.update({k: self.params[k] for k in keep.get(self.type, ()) if k in self.params})
        return d

    @classmethod
    def of(cls, t: TaskStatus, span: tuple[float, float] | None = None) -> DashboardTask:
        return cls(t.id, t.type.value, t.state.value, t.agents, dict(t.params), t.reason, t.type.priority,
                   span[0] if span else None, span[1] if span else None, t.waypoints_total, t.waypoints_done, t.done)


@dataclass(frozen=True)
class EventView:
    """One line of the GCS's event log."""

    seq: int
    text: str
    severity: Severity = Severity.INFO
    agent: str = ""
    time: float | None = None


@dataclass(frozen=True)
class TimelineBar:
    """One bar of the timeline: an entry of an agent's planned timeline (sim seconds from
    the last replan)."""

    agent: str
    task: str
    type: str
    start: float
    finish: float


@dataclass(frozen=True)
class DashboardState:
    """Everything the dashboard shows at one instant."""

    agents: tuple[DashboardAgent, ...] = ()
    tasks: tuple[DashboardTask, ...] = ()
    humans: Mapping[str, Vec3] = field(default_factory=dict)
    events: tuple[EventView, ...] = ()
    plan_version: int | None = None
    mission_over: bool = False
    time: float | None = None  # GCS sim time
    timeline: tuple[TimelineBar, ...] = ()
    link: Mapping[str, int] = field(default_factory=dict)  # the GCS endpoint's counters

    @property
    def dropped_frames(self) -> int:
        """Frames the GCS refused for signing reasons: unsigned, forged, replayed."""
        return sum(int(self.link.get(k, 0) or 0) for k in ("unsigned", "bad_signature", "replayed"))

    def agent(self, aid: str) -> DashboardAgent | None:
        return next((a for a in self.agents if a.id == aid), None)

    def task(self, tid: str) -> DashboardTask | None:
        return next((t for t in self.tasks if t.id == tid), None)

    @classmethod
    def from_status(cls, status: Any) -> DashboardState:
        """From the GCS's status document (raises acw.status.StatusError when it is not one)."""
        return cls.of(StatusDocument.from_dict(status))

    @classmethod
    def of(cls, doc: StatusDocument) -> DashboardState:
        spans = _spans(doc.plan.timeline)
        return cls(
            agents=tuple(DashboardAgent.of(a) for a in doc.agents),
            tasks=tuple(DashboardTask.of(t, spans.get(t.id)) for t in doc.tasks),
            humans=dict(doc.humans),
            plan_version=doc.gcs.plan_version,
            mission_over=doc.gcs.mission_over,
            time=doc.gcs.time,
            timeline=tuple(TimelineBar(s.agent, s.task_id, s.type.value, s.start, s.finish) for s in doc.plan.timeline),
            link=dict(doc.link or {}),
        )


def _spans(timeline: Iterable[TimelineStep]) -> dict[str, tuple[float, float]]:
    """Each task's planned (first start, last finish) over every agent's timeline steps."""
    spans: dict[str, tuple[float, float]] = {}
    for step in timeline:
        s0, e0 = spans.get(step.task_id, (step.start, step.finish))
        spans[step.task_id] = (min(s0, step.start), max(e0, step.finish))
    return spans


@dataclass(frozen=True)
class Answer:
    """The GCS's answer to an operator action."""

    result: str  # accepted / updated / replaced / rejected / cancelled / ok / failed
    reason: str = ""

    @property
    def ok(self) -> bool:
        return self.result not in ("rejected", "failed", "error", "timeout")

    @classmethod
    def parse(cls, raw: Any) -> Answer:
        """Accept an IntakeResult, a (result, reason) pair, a dict or an object with .result/.reason."""
        if isinstance(raw, Answer):
            return raw
        reason = ""
        if isinstance(raw, Mapping):
            reason = str(raw.get("reason", "") or "")
            raw = raw.get("result", raw.get("ok", "ok"))
        elif isinstance(raw, tuple) and len(raw) == 2:
            raw, reason = raw
        elif hasattr(raw, "result"):
            reason = str(getattr(raw, "reason", "") or "")
            raw = raw.result
        if isinstance(raw, bool):
            return cls("ok" if raw else "failed", reason)
        if raw is None:
            return cls("ok", reason)
        if isinstance(raw, int):
            try:
                return cls(IntakeResult(raw).name.lower(), reason)
            except ValueError:
                return cls(str(raw), reason)
        return cls(str(getattr(raw, "name", raw)).lower(), reason)


def tasks_of(snapshot: DashboardState, agent: DashboardAgent) -> Iterable[DashboardTask]:
    for tid in agent.queue:
        t = snapshot.task(tid)
        if t:
            yield t
