"""What the dashboard shows: immutable views of the GCS's status, parsed tolerantly.

The GCS's `status()` answer is a plain dict (documented by the GCS); `Snapshot.from_status`
turns it into typed views and accepts the spellings the GCS may use for optional keys,
so a field the GCS does not send yet just shows as unknown.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace
from enum import StrEnum
from typing import Any, Iterable, Mapping

from acw.geometry import Vec3
from acw.tasks import IntakeResult, TaskType


class Severity(StrEnum):
    DEBUG = "debug"
    INFO = "info"
    WARNING = "warning"
    ERROR = "error"

    @classmethod
    def parse(cls, text: Any) -> "Severity":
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
    def parse(cls, value: Any) -> "NodeState":
        if isinstance(value, int) and not isinstance(value, bool):
            # BehaviorTree.CPP's NodeStatus numbering: IDLE 0, RUNNING 1, SUCCESS 2, FAILURE 3.
            return [cls.IDLE, cls.RUNNING, cls.SUCCESS, cls.FAILURE][value] if 0 <= value <= 3 else cls.IDLE
        key = str(value).strip().lower()
        key = {"invalid": "idle", "succeeded": "success", "failed": "failure", "skipped": "idle"}.get(key, key)
        try:
            return cls(key)
        except ValueError:
            return cls.IDLE


def _get(d: Mapping[str, Any], *names: str, default: Any = None) -> Any:
    for n in names:
        if n in d and d[n] is not None:
            return d[n]
    return default


def _vec(v: Any) -> Vec3 | None:
    if isinstance(v, Mapping):
        v = [v.get("x"), v.get("y"), v.get("z", 0.0)]
    if isinstance(v, (list, tuple)) and len(v) >= 2:
        try:
            p = tuple(float(c) for c in (list(v) + [0.0])[:3])
        except (TypeError, ValueError):
            return None
        if all(math.isfinite(c) for c in p):
            return p  # type: ignore[return-value]
    return None


def _float(v: Any) -> float | None:
    try:
        f = float(v)
    except (TypeError, ValueError):
        return None
    return f if math.isfinite(f) else None


# MAV_LANDED_STATE as the GCS reports it from EXTENDED_SYS_STATE.
LANDED_STATES = {0: "", 1: "landed", 2: "in air", 3: "taking off", 4: "landing"}


@dataclass(frozen=True)
class AgentView:
    """One agent of the fleet as the GCS sees it."""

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
    bt: Mapping[str, NodeState] = field(default_factory=dict)  # node key → state
    bt_tree: str = ""  # tree file or id the companion loaded
    route: tuple[Vec3, ...] = ()  # where its current task takes it

    @property
    def low_battery(self) -> bool:
        return self.battery_enough is False or (self.battery is not None and self.battery < 0.25)

    @classmethod
    def from_dict(cls, d: Mapping[str, Any]) -> "AgentView":
        battery = _float(_get(d, "battery", "battery_level", "battery_remaining"))
        if battery is not None and battery > 1.0:
            battery /= 100.0
        queue = tuple(str(q["id"] if isinstance(q, Mapping) else q) for q in _get(d, "queue", default=()) or ())
        flight = _get(d, "flight", "flight_state", "landed_state", "state", default="")
        if isinstance(flight, int) and not isinstance(flight, bool):
            flight = LANDED_STATES.get(flight, "")
        in_air = _get(d, "in_air")
        if not flight and in_air is not None:
            flight = "in air" if in_air else "landed"
        bt_raw = _get(d, "bt", "bt_status", "bt_nodes", default={}) or {}
        bt = _parse_bt(bt_raw)
        tree = str(_get(d, "bt_tree", "tree", default="") or "")
        if isinstance(bt_raw, Mapping) and not tree:
            tree = str(bt_raw.get("tree", "") or "")
        route = tuple(p for p in (_vec(w) for w in _get(d, "route", "waypoints", default=()) or ()) if p)
        return cls(
            id=str(d["id"]),
            type=str(_get(d, "type", default="?")),
            connected=bool(_get(d, "connected", default=False)),
            since_beacon=_float(_get(d, "since_beacon", "beacon_age", "last_beacon_age", "last_seen_s")),
            telemetry_age=_float(_get(d, "telemetry_age", "last_telemetry_age")),
            battery=battery,
            battery_enough=_get(d, "battery_enough"),
            flight=str(flight).replace("_", " ").lower(),
            mode=str(_get(d, "mode", "flight_mode", default="")),
            armed=_get(d, "armed"),
            position=_vec(_get(d, "position", "pos", "local_position")),
            queue=queue,
            current=str(_get(d, "current", "current_task", "running", default=queue[0] if queue else "") or ""),
            tool=str(_get(d, "tool", "held_tool", "holding", default="") or ""),
            waiting_permission=bool(_get(d, "waiting_permission", "permission_waiting", "permission_request",
                                         default=False)),
            bt=bt,
            bt_tree=tree,
            route=route,
        )


def _parse_bt(raw: Any) -> dict[str, NodeState]:
    """BT status as node key → state. Keys are depth-first indexes ("0", "1", …) or names."""
    if isinstance(raw, Mapping):
        nodes = raw.get("nodes", raw.get("states", raw))
        if isinstance(nodes, Mapping):
            return {str(k): NodeState.parse(v) for k, v in nodes.items() if k not in ("tree", "version")}
        raw = nodes
    if isinstance(raw, (list, tuple)):
        out: dict[str, NodeState] = {}
        for i, v in enumerate(raw):
            if isinstance(v, Mapping):
                key = str(_get(v, "uid", "index", "name", default=i))
                out[key] = NodeState.parse(_get(v, "state", "status", default="idle"))
            else:
                out[str(i)] = NodeState.parse(v)
        return out
    if isinstance(raw, str) and raw and set(raw) <= set("IRSF"):
        # Compact: one letter per node in depth-first order.
        code = {"I": NodeState.IDLE, "R": NodeState.RUNNING, "S": NodeState.SUCCESS, "F": NodeState.FAILURE}
        return {str(i): code[c] for i, c in enumerate(raw)}
    return {}


@dataclass(frozen=True)
class TaskView:
    """One task as the GCS holds it."""

    id: str
    type: str
    state: str = "pending"
    agents: tuple[str, ...] = ()
    params: Mapping[str, Any] = field(default_factory=dict)
    reason: str = ""  # why pending / failed
    priority: int | None = None
    start: float | None = None  # planned start, sim seconds from now (the plan's timeline)
    end: float | None = None

    @property
    def waypoints(self) -> tuple[Vec3, ...]:
        return tuple(p for p in (_vec(w) for w in self.params.get("waypoints", ()) or ()) if p)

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
    def from_dict(cls, d: Mapping[str, Any]) -> "TaskView":
        ttype = str(_get(d, "type", default="?"))
        params = dict(_get(d, "params", "parameters", default={}) or {})
        for k in ("waypoints", "human", "distance", "number", "tool", "pad", "target_level"):
            if k in d and k not in params:
                params[k] = d[k]
        prio = _get(d, "priority")
        if prio is None:
            try:
                prio = TaskType.parse(ttype).priority
            except ValueError:
                prio = None
        timeline = _get(d, "timeline", "eta", default={})
        if not isinstance(timeline, Mapping):
            timeline = {"end": timeline}
        start = _float(_get(d, "start", "eta_start", default=timeline.get("start")))
        end = _float(_get(d, "end", "eta_end", default=timeline.get("end")))
        return cls(
            id=str(d["id"]),
            type=ttype,
            state=str(_get(d, "state", default="pending")).lower(),
            agents=tuple(str(a) for a in _get(d, "agents", default=()) or ()),
            params=params,
            reason=str(_get(d, "reason", "pending_reason", "why", default="") or ""),
            priority=prio,
            start=start,
            end=end,
        )


@dataclass(frozen=True)
class EventView:
    """One line of the GCS's event log."""

    seq: int
    text: str
    severity: Severity = Severity.INFO
    agent: str = ""
    time: float | None = None

    @classmethod
    def from_dict(cls, d: Mapping[str, Any], default_seq: int = 0) -> "EventView":
        return cls(
            seq=int(_get(d, "seq", "id", default=default_seq)),
            text=str(_get(d, "text", "line", "message", "msg", default="")),
            severity=Severity.parse(_get(d, "severity", "level", default="info")),
            agent=str(_get(d, "agent", "agent_id", default="") or ""),
            time=_float(_get(d, "time", "t", "ts")),
        )


@dataclass(frozen=True)
class Step:
    """One entry of an agent's planned timeline (sim seconds from the last replan)."""

    agent: str
    task: str
    type: str
    start: float
    finish: float


@dataclass(frozen=True)
class Snapshot:
    """Everything the dashboard shows at one instant."""

    agents: tuple[AgentView, ...] = ()
    tasks: tuple[TaskView, ...] = ()
    humans: Mapping[str, Vec3] = field(default_factory=dict)
    events: tuple[EventView, ...] = ()
    plan_version: int | None = None
    mission_over: bool = False
    time: float | None = None  # GCS sim time
    timeline: tuple[Step, ...] = ()
    link: Mapping[str, int] = field(default_factory=dict)  # the GCS endpoint's counters

    @property
    def dropped_frames(self) -> int:
        """Frames the GCS refused for signing reasons: unsigned, forged, replayed."""
        return sum(int(self.link.get(k, 0) or 0) for k in ("unsigned", "bad_signature", "replayed"))

    def agent(self, aid: str) -> AgentView | None:
        return next((a for a in self.agents if a.id == aid), None)

    def task(self, tid: str) -> TaskView | None:
        return next((t for t in self.tasks if t.id == tid), None)

    @classmethod
    def from_status(cls, status: Mapping[str, Any]) -> "Snapshot":
        humans_raw = _get(status, "humans", "human_targets", default={}) or {}
        if isinstance(humans_raw, (list, tuple)):
            humans_raw = {h["id"]: _get(h, "position", "pos") for h in humans_raw if isinstance(h, Mapping)}
        humans = {str(k): p for k, p in ((k, _vec(v)) for k, v in humans_raw.items()) if p}
        events = tuple(
            EventView.from_dict(e, i) if isinstance(e, Mapping) else EventView(i, str(e))
            for i, e in enumerate(_get(status, "events", "log", default=()) or ())
        )
        gcs = _get(status, "gcs", "planner", default={}) or {}
        plan = _get(status, "plan", default={}) or {}
        tasks = [TaskView.from_dict(t) for t in _get(status, "tasks", default=()) or ()]
        raw_steps = plan.get("timeline", ()) if isinstance(plan, Mapping) else ()
        tasks = _with_timeline(tasks, raw_steps)
        return cls(
            agents=tuple(AgentView.from_dict(a) for a in _get(status, "agents", default=()) or ()),
            tasks=tuple(tasks),
            humans=humans,
            events=events,
            plan_version=_get(status, "plan_version", default=gcs.get("plan_version")),
            mission_over=bool(_get(status, "mission_over", default=gcs.get("mission_over", False))),
            time=_float(_get(status, "time", "sim_time", default=gcs.get("time"))),
            timeline=_steps(raw_steps),
            link=dict(status.get("link", {}) or {}) if isinstance(status.get("link"), Mapping) else {},
        )


def _steps(raw: Any) -> tuple[Step, ...]:
    out = []
    for s in raw or ():
        if not isinstance(s, Mapping):
            continue
        start, finish = _float(s.get("start")), _float(_get(s, "finish", "end"))
        if start is None:
            continue
        out.append(Step(str(s.get("agent", "")), str(_get(s, "id", "task_id", "task", default="")),
                        str(s.get("type", "")), start, finish if finish is not None else start))
    return tuple(out)


def _with_timeline(tasks: list[TaskView], timeline: Any) -> list[TaskView]:
    """Fill each task's planned start/end from the plan's per-agent timeline steps."""
    spans: dict[str, tuple[float, float]] = {}
    for step in timeline or ():
        if not isinstance(step, Mapping):
            continue
        tid = str(_get(step, "id", "task_id", "task", default=""))
        start, end = _float(step.get("start")), _float(_get(step, "finish", "end"))
        if not tid or start is None:
            continue
        s0, e0 = spans.get(tid, (start, end if end is not None else start))
        spans[tid] = (min(s0, start), max(e0, end if end is not None else start))
    out = []
    for t in tasks:
        if t.id in spans and t.start is None:
            t = replace(t, start=spans[t.id][0], end=spans[t.id][1])
        out.append(t)
    return out


@dataclass(frozen=True)
class Answer:
    """The GCS's answer to an operator action."""

    result: str  # accepted / updated / replaced / rejected / cancelled / ok / failed
    reason: str = ""

    @property
    def ok(self) -> bool:
        return self.result not in ("rejected", "failed", "error", "timeout")

    @classmethod
    def parse(cls, raw: Any) -> "Answer":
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


def tasks_of(snapshot: Snapshot, agent: AgentView) -> Iterable[TaskView]:
    for tid in agent.queue:
        t = snapshot.task(tid)
        if t:
            yield t
