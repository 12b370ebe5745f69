"""The GCS status document (`acw status --json`, `GcsClient.status()`), as one typed schema.

Why here, in the core: the GCS builds it, the dashboard and the campaign runner read it;
one definition keeps the writer and every reader on the same fields. Pure: no I/O.

    doc = StatusDocument.from_dict(json.loads(text))   # raises StatusError naming the field
    doc.gcs.plan_version, doc.agent("uav_1").queue, doc.task("task_1").state
    doc.pending                                         # derived: the tasks in state pending
    json.dumps(doc.to_dict())                           # docs/gcs.md "Status document"

`to_dict()` gives exactly the documented JSON shape (plus `"version": STATUS_VERSION`);
`from_dict(to_dict())` gives back an equal document. A document without `"version"` is
read as version 1 (GCS builds before the key existed); another version is refused.

Types:
- `StatusDocument`: version, gcs (`GcsInfo`), agents (`AgentStatus`), tasks (`TaskStatus`),
  humans (id -> Vec3), permissions (`PermissionWait`), plan (`PlanSummary`), obstacles
  (`ObstacleStatus`: vehicles the planner plans around; absent in an older GCS's document), link
  (endpoint counters, only in the document the server sends; None otherwise);
  `pending` (`PendingTask`) is derived from `tasks`.
- `TaskStatus` of an inspection counts its waypoints and those done (`waypoints_total`,
  `waypoints_done`) and lists the done ones (`done`); an older GCS's document has only the
  count, as `done_waypoints`.
- `AgentStatus.bt` is a `BtStatus` (the companion's last ACW_BT_STATUS) or None (`{}`).
- `AgentStatus.autopilot_link` is one of `AUTOPILOT_LINK_STATES` (the companion's beacon);
  a document without it (an older GCS) reads as "ok".
- `PlanSummary.timeline` holds `TimelineStep`s: the planner's estimate, sim seconds
  after `PlanSummary.time`.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any, TypeVar

from acw.geometry import Vec3
from acw.tasks import AcwType, TaskState, TaskType

STATUS_VERSION = 1

# The companion's link to its own autopilot, as its beacon tells (ACW_AUTOPILOT_LINK):
# "ok"; "lost" (MAVSDK sees no heartbeat); "telemetry_frozen" (the companion's watchdog: the
# vehicle is seen but sends no position, the link is failed until positions return);
# "failed" (otherwise unusable: a stuck MAVSDK call). Anything but "ok" is an operator warning.
AUTOPILOT_LINK_OK = "ok"
AUTOPILOT_LINK_STATES = (AUTOPILOT_LINK_OK, "lost", "telemetry_frozen", "failed")

T = TypeVar("T")


class StatusError(ValueError):
    """The document lacks a field or has one of the wrong type; the message names it
    as a path, e.g. `agents[2].battery`."""


# -- field readers: each names the path of the field it refuses ---------------------------


def _obj(v: Any, path: str) -> Mapping[str, Any]:
    if not isinstance(v, Mapping):
        raise StatusError(f"{path or 'document'}: expected an object, got {type(v).__name__}")
    return v


def _field(d: Mapping[str, Any], key: str, path: str) -> Any:
    if key not in d:
        raise StatusError(f"{_join(path, key)}: missing")
    return d[key]


def _join(path: str, key: str) -> str:
    return f"{path}.{key}" if path else key


def _str(v: Any, path: str) -> str:
    if not isinstance(v, str):
        raise StatusError(f"{path}: expected a string, got {v!r}")
    return v


def _int(v: Any, path: str) -> int:
    if isinstance(v, bool) or not isinstance(v, int):
        raise StatusError(f"{path}: expected an integer, got {v!r}")
    return v


def _float(v: Any, path: str) -> float:
    # Not checked for finiteness: the writer's estimates are taken as they are (JSON Infinity).
    if isinstance(v, bool) or not isinstance(v, (int, float)):
        raise StatusError(f"{path}: expected a number, got {v!r}")
    return v  # kept as given (an int stays an int) so the round trip is exact


def _bool(v: Any, path: str) -> bool:
    if not isinstance(v, bool):
        raise StatusError(f"{path}: expected true or false, got {v!r}")
    return v


def _opt(read: Callable[[Any, str], T]) -> Callable[[Any, str], T | None]:
    def reader(v: Any, path: str) -> T | None:
        return None if v is None else read(v, path)
    return reader


def _list(v: Any, path: str) -> Sequence[Any]:
    if not isinstance(v, (list, tuple)):
        raise StatusError(f"{path}: expected a list, got {type(v).__name__}")
    return v


def _vec(v: Any, path: str) -> Vec3:
    items = _list(v, path)
    if len(items) != 3:
        raise StatusError(f"{path}: expected [x, y, z], got {len(items)} numbers")
    return (_float(items[0], f"{path}[0]"), _float(items[1], f"{path}[1]"), _float(items[2], f"{path}[2]"))


def _enum(kind: Callable[[str], T], v: Any, path: str) -> T:
    try:
        return kind(_str(v, path))
    except ValueError:
        raise StatusError(f"{path}: unknown value {v!r}") from None


def _get(d: Mapping[str, Any], key: str, path: str, read: Callable[[Any, str], T]) -> T:
    return read(_field(d, key, path), _join(path, key))


# -- the document ------------------------------------------------------------------------


@dataclass(frozen=True)
class GcsInfo:
    """The GCS itself: policy, plan counter, mission state, sim time, counters."""

    policy: str
    plan_version: int
    mission_over: bool
    time: float  # GCS sim seconds
    replans: int
    queues_sent: int

    def to_dict(self) -> dict[str, Any]:
        return {"policy": self.policy, "plan_version": self.plan_version, "mission_over": self.mission_over,
                "time": self.time, "replans": self.replans, "queues_sent": self.queues_sent}

    @classmethod
    def from_dict(cls, v: Any, path: str = "gcs") -> GcsInfo:
        d = _obj(v, path)
        return cls(_get(d, "policy", path, _str), _get(d, "plan_version", path, _int),
                   _get(d, "mission_over", path, _bool), _get(d, "time", path, _float),
                   _get(d, "replans", path, _int), _get(d, "queues_sent", path, _int))


@dataclass(frozen=True)
class BtStatus:
    """A companion's last ACW_BT_STATUS: Groot node states (0 idle, 1 running, 2 success,
    3 failure) in the tree's depth-first order."""

    tree_hash: int
    node_count: int
    states: tuple[int, ...] = ()
    time: float | None = None  # the companion's sim time of the message; None: not sent

    def to_dict(self) -> dict[str, Any]:
        d: dict[str, Any] = {"tree_hash": self.tree_hash, "node_count": self.node_count, "states": list(self.states)}
        if self.time is not None:
            d["time"] = self.time
        return d

    @classmethod
    def from_dict(cls, v: Any, path: str = "bt") -> BtStatus | None:
        """None for `{}` (no BT status received yet)."""
        d = _obj(v, path)
        if not d:
            return None
        states = _get(d, "states", path, _list)
        return cls(_get(d, "tree_hash", path, _int), _get(d, "node_count", path, _int),
                   tuple(_int(s, f"{path}.states[{i}]") for i, s in enumerate(states)),
                   _opt(_float)(d.get("time"), _join(path, "time")))


@dataclass(frozen=True)
class AgentStatus:
    """One vehicle of the fleet file, or another agent that connected."""

    id: str
    type: AcwType
    connected: bool
    sysid: int
    battery: float | None  # 0..1 from BATTERY_STATUS; None: no telemetry yet
    battery_enough: bool | None  # the companion's flag; None: not connected
    queue: tuple[str, ...]  # task ids of the queue last sent
    queue_version: int
    held_version: int  # last queue version the companion acknowledged whole
    position: Vec3 | None
    landed_state: int  # MAV_LANDED_STATE
    armed: bool
    mode: str | None  # PX4 flight mode name; None until a PX4 HEARTBEAT came
    telemetry_age: float | None  # sim seconds since any autopilot message
    holding: str  # tool id held, "" when empty-handed
    last_beacon_age: float | None
    drain_ratio: float
    permission_waiting: str  # task id waiting for the operator's permission, ""
    bt: BtStatus | None = None
    autopilot_link: str = AUTOPILOT_LINK_OK  # one of AUTOPILOT_LINK_STATES; "ok" when not connected

    @property
    def autopilot_link_ok(self) -> bool:
        return self.autopilot_link == AUTOPILOT_LINK_OK

    def to_dict(self) -> dict[str, Any]:
        return {
            "id": self.id, "type": self.type.value, "connected": self.connected, "sysid": self.sysid,
            "battery": self.battery, "battery_enough": self.battery_enough, "queue": list(self.queue),
            "queue_version": self.queue_version, "held_version": self.held_version,
            "position": list(self.position) if self.position is not None else None,
            "landed_state": self.landed_state, "armed": self.armed, "mode": self.mode,
            "telemetry_age": self.telemetry_age, "holding": self.holding,
            "last_beacon_age": self.last_beacon_age, "drain_ratio": self.drain_ratio,
            "permission_waiting": self.permission_waiting, "bt": self.bt.to_dict() if self.bt else {},
            "autopilot_link": self.autopilot_link,
        }

    @classmethod
    def from_dict(cls, v: Any, path: str = "agent") -> AgentStatus:
        d = _obj(v, path)
        queue = _get(d, "queue", path, _list)
        return cls(
            id=_get(d, "id", path, _str),
            type=_enum(AcwType, _field(d, "type", path), _join(path, "type")),
            connected=_get(d, "connected", path, _bool),
            sysid=_get(d, "sysid", path, _int),
            battery=_get(d, "battery", path, _opt(_float)),
            battery_enough=_get(d, "battery_enough", path, _opt(_bool)),
            queue=tuple(_str(q, f"{path}.queue[{i}]") for i, q in enumerate(queue)),
            queue_version=_get(d, "queue_version", path, _int),
            held_version=_get(d, "held_version", path, _int),
            position=_get(d, "position", path, _opt(_vec)),
            landed_state=_get(d, "landed_state", path, _int),
            armed=_get(d, "armed", path, _bool),
            mode=_get(d, "mode", path, _opt(_str)),
            telemetry_age=_get(d, "telemetry_age", path, _opt(_float)),
            holding=_get(d, "holding", path, _str),
            last_beacon_age=_get(d, "last_beacon_age", path, _opt(_float)),
            drain_ratio=_get(d, "drain_ratio", path, _float),
            permission_waiting=_get(d, "permission_waiting", path, _str),
            bt=BtStatus.from_dict(_field(d, "bt", path), _join(path, "bt")),
            autopilot_link=_autopilot_link(d.get("autopilot_link", AUTOPILOT_LINK_OK), _join(path, "autopilot_link")),
        )


def _autopilot_link(v: Any, path: str) -> str:
    state = _str(v, path)
    if state not in AUTOPILOT_LINK_STATES:
        raise StatusError(f"{path}: unknown value {v!r}, expected one of {', '.join(AUTOPILOT_LINK_STATES)}")
    return state


@dataclass(frozen=True)
class TaskStatus:
    """One task of the database, finished ones included.

    Inspections carry their progress: `waypoints_total` (the operator's waypoints),
    `waypoints_done` and `done` (those reported imaged, ACW_IMAGE_TAKEN or a result, in the
    task's order); 0, 0, () for other types. A document without them (an older GCS) reads
    the count from its `done_waypoints` and the total from `params`, with no done list."""

    id: str
    type: TaskType
    state: TaskState
    agents: tuple[str, ...]
    arrival: int  # order of arrival
    reason: str  # why pending / failed / cancelled
    params: Mapping[str, Any]  # the task as acw.tasks.Task.to_dict() writes it
    waypoints_total: int = 0
    waypoints_done: int = 0
    done: tuple[Vec3, ...] = ()

    def to_dict(self) -> dict[str, Any]:
        return {"id": self.id, "type": self.type.value, "state": self.state.value, "agents": list(self.agents),
                "arrival": self.arrival, "reason": self.reason, "params": dict(self.params),
                "waypoints_total": self.waypoints_total, "waypoints_done": self.waypoints_done,
                "done": [list(w) for w in self.done]}

    @classmethod
    def from_dict(cls, v: Any, path: str = "task") -> TaskStatus:
        d = _obj(v, path)
        agents = _get(d, "agents", path, _list)
        params = dict(_get(d, "params", path, _obj))
        planned = params.get("waypoints")
        total = d.get("waypoints_total", len(planned) if isinstance(planned, (list, tuple)) else 0)
        count = d.get("waypoints_done", d.get("done_waypoints", 0))  # done_waypoints: an older GCS's name
        done = _list(d.get("done", []), _join(path, "done"))
        return cls(
            id=_get(d, "id", path, _str),
            type=_enum(TaskType, _field(d, "type", path), _join(path, "type")),
            state=_enum(TaskState, _field(d, "state", path), _join(path, "state")),
            agents=tuple(_str(a, f"{path}.agents[{i}]") for i, a in enumerate(agents)),
            arrival=_get(d, "arrival", path, _int),
            reason=_get(d, "reason", path, _str),
            params=params,
            waypoints_total=_int(total, _join(path, "waypoints_total")),
            waypoints_done=_int(count, _join(path, "waypoints_done")),
            done=tuple(_vec(w, f"{path}.done[{i}]") for i, w in enumerate(done)),
        )


@dataclass(frozen=True)
class PendingTask:
    id: str
    reason: str

    def to_dict(self) -> dict[str, Any]:
        return {"id": self.id, "reason": self.reason}


@dataclass(frozen=True)
class PermissionWait:
    """A companion waiting for the operator's permission to deliver."""

    agent: str
    task: str

    def to_dict(self) -> dict[str, Any]:
        return {"agent": self.agent, "task": self.task}

    @classmethod
    def from_dict(cls, v: Any, path: str = "permission") -> PermissionWait:
        d = _obj(v, path)
        return cls(_get(d, "agent", path, _str), _get(d, "task", path, _str))


@dataclass(frozen=True)
class ObstacleStatus:
    """A vehicle the planner plans around (docs/gcs.md, "Blockages"): airborne without a
    live companion (`cause` "no_companion"), or reported by blocked companions and still at
    the point they wait for ("blocker", `blocks` names them). `withheld`: the inspection
    waypoints within the clearance of it, left out of the plan (task id -> waypoints)."""

    sysid: int
    position: Vec3
    cause: str
    blocks: tuple[str, ...] = ()
    withheld: Mapping[str, tuple[Vec3, ...]] = field(default_factory=dict)

    def to_dict(self) -> dict[str, Any]:
        return {"sysid": self.sysid, "position": list(self.position), "cause": self.cause,
                "blocks": list(self.blocks), "withheld": {k: [list(w) for w in v] for k, v in self.withheld.items()}}

    @classmethod
    def from_dict(cls, v: Any, path: str = "obstacle") -> ObstacleStatus:
        d = _obj(v, path)
        blocks = _get(d, "blocks", path, _list)
        withheld = _get(d, "withheld", path, _obj)
        return cls(
            sysid=_get(d, "sysid", path, _int),
            position=_get(d, "position", path, _vec),
            cause=_get(d, "cause", path, _str),
            blocks=tuple(_str(a, f"{path}.blocks[{i}]") for i, a in enumerate(blocks)),
            withheld={_str(k, f"{path}.withheld"): tuple(_vec(w, f"{path}.withheld.{k}[{i}]")
                                                         for i, w in enumerate(_list(ws, f"{path}.withheld.{k}")))
                      for k, ws in withheld.items()},
        )


@dataclass(frozen=True)
class TimelineStep:
    """One entry of one agent's estimated timeline (the planner's step), sim seconds
    after the replan."""

    agent: str
    task_id: str
    type: TaskType
    start: float  # when the agent begins this entry
    served: float  # when the task's effect happens
    finish: float  # end of the entry
    battery_after: float
    energy: float
    pad: str = ""  # recharge only
    dropped: str = ""  # non-empty: the agent cannot do it (battery); why
    end: Vec3 = (0.0, 0.0, 0.0)  # where the agent is when the entry ends

    def to_dict(self) -> dict[str, Any]:
        return {"agent": self.agent, "task_id": self.task_id, "type": self.type.value, "start": self.start,
                "served": self.served, "finish": self.finish, "battery_after": self.battery_after,
                "energy": self.energy, "pad": self.pad, "dropped": self.dropped, "end": list(self.end)}

    @classmethod
    def from_dict(cls, v: Any, path: str = "step") -> TimelineStep:
        d = _obj(v, path)
        return cls(
            agent=_get(d, "agent", path, _str),
            task_id=_get(d, "task_id", path, _str),
            type=_enum(TaskType, _field(d, "type", path), _join(path, "type")),
            start=_get(d, "start", path, _float),
            served=_get(d, "served", path, _float),
            finish=_get(d, "finish", path, _float),
            battery_after=_get(d, "battery_after", path, _float),
            energy=_get(d, "energy", path, _float),
            pad=_get(d, "pad", path, _str),
            dropped=_get(d, "dropped", path, _str),
            end=_get(d, "end", path, _vec),
        )


@dataclass(frozen=True)
class PlanSummary:
    """The last replan: when (GCS sim time), its objective, timeline and pending reasons."""

    time: float | None = None  # None: no replan yet
    objective: float | None = None
    timeline: tuple[TimelineStep, ...] = ()
    pending: Mapping[str, str] = field(default_factory=dict)  # task id -> reason

    def to_dict(self) -> dict[str, Any]:
        return {"time": self.time, "objective": self.objective, "timeline": [s.to_dict() for s in self.timeline],
                "pending": dict(self.pending)}

    @classmethod
    def from_dict(cls, v: Any, path: str = "plan") -> PlanSummary:
        d = _obj(v, path)
        steps = _get(d, "timeline", path, _list)
        pending = _get(d, "pending", path, _obj)
        return cls(
            time=_get(d, "time", path, _opt(_float)),
            objective=_get(d, "objective", path, _opt(_float)),
            timeline=tuple(TimelineStep.from_dict(s, f"{path}.timeline[{i}]") for i, s in enumerate(steps)),
            pending={_str(k, f"{path}.pending"): _str(r, f"{path}.pending.{k}") for k, r in pending.items()},
        )


@dataclass(frozen=True)
class StatusDocument:
    """The whole `acw status --json` document."""

    gcs: GcsInfo
    agents: tuple[AgentStatus, ...] = ()
    tasks: tuple[TaskStatus, ...] = ()
    humans: Mapping[str, Vec3] = field(default_factory=dict)
    permissions: tuple[PermissionWait, ...] = ()
    plan: PlanSummary = field(default_factory=PlanSummary)
    obstacles: tuple[ObstacleStatus, ...] = ()
    link: Mapping[str, int] | None = None  # the GCS endpoint's counters (added by the server)
    version: int = STATUS_VERSION

    @property
    def pending(self) -> tuple[PendingTask, ...]:
        """The tasks waiting for an agent, with the reason (derived from `tasks`)."""
        return tuple(PendingTask(t.id, t.reason) for t in self.tasks if t.state is TaskState.PENDING)

    def agent(self, agent_id: str) -> AgentStatus | None:
        return next((a for a in self.agents if a.id == agent_id), None)

    def task(self, task_id: str) -> TaskStatus | None:
        return next((t for t in self.tasks if t.id == task_id), None)

    def to_dict(self) -> dict[str, Any]:
        d: dict[str, Any] = {
            "version": self.version,
            "gcs": self.gcs.to_dict(),
            "agents": [a.to_dict() for a in self.agents],
            "tasks": [t.to_dict() for t in self.tasks],
            "pending": [p.to_dict() for p in self.pending],
            "humans": {k: list(v) for k, v in self.humans.items()},
            "permissions": [p.to_dict() for p in self.permissions],
            "plan": self.plan.to_dict(),
            "obstacles": [o.to_dict() for o in self.obstacles],
        }
        if self.link is not None:
            d["link"] = dict(self.link)
        return d

    @classmethod
    def from_dict(cls, v: Any) -> StatusDocument:
        """Parse a status document; raises StatusError naming the first bad or missing field."""
        d = _obj(v, "")
        version = _int(d.get("version", 1), "version")
        if version != STATUS_VERSION:
            raise StatusError(f"version: this reader knows status version {STATUS_VERSION}, got {version}")
        agents = _get(d, "agents", "", _list)
        tasks = _get(d, "tasks", "", _list)
        humans = _get(d, "humans", "", _obj)
        permissions = _get(d, "permissions", "", _list)
        _get(d, "pending", "", _list)  # derived from tasks: only checked for presence
        link = d.get("link")
        obstacles = _list(d.get("obstacles", []), "obstacles")  # absent from an older GCS's document
        return cls(
            gcs=GcsInfo.from_dict(_field(d, "gcs", "")),
            agents=tuple(AgentStatus.from_dict(a, f"agents[{i}]") for i, a in enumerate(agents)),
            tasks=tuple(TaskStatus.from_dict(t, f"tasks[{i}]") for i, t in enumerate(tasks)),
            humans={_str(k, "humans"): _vec(p, f"humans.{k}") for k, p in humans.items()},
            permissions=tuple(PermissionWait.from_dict(p, f"permissions[{i}]") for i, p in enumerate(permissions)),
            plan=PlanSummary.from_dict(_field(d, "plan", "")),
            obstacles=tuple(ObstacleStatus.from_dict(o, f"obstacles[{i}]") for i, o in enumerate(obstacles)),
            link=None if link is None else {_str(k, "link"): _int(n, f"link.{k}")
                                            for k, n in _obj(link, "link").items()},
            version=version,
        )
