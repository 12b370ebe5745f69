"""The task model (thesis §3.1, Table 4.2), shared by GCS, companion, stub and tools.

A `Task` is what an operator asks for; an `Assignment` is one entry of an agent's queue:
the task plus what the planner decided for that agent (Table 4.1's "extra parameters":
the agents chosen, this agent's waypoint subset and order, formation and slot).
Validation lives here so every entry point (CLI, MAVLink intake, snapshot files,
scenario files) refuses the same inputs with the same reasons.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, field, replace
from enum import IntEnum, StrEnum
from typing import Any

from acw.geometry import Vec3
from acw.world import World

# Task, agent, human, tool and pad ids travel as MAVLink char[24] fields (docs/protocol.md).
MAX_ID_LEN = 24


class AcwType(StrEnum):
    PHYSICAL = "physical"
    INSPECTION = "inspection"
    SAFETY = "safety"

    @classmethod
    def parse(cls, text: str) -> AcwType:
        """Accept `physical`, `Physical` and the thesis's `PhysicalACW` spellings."""
        key = str(text).strip().lower().removesuffix("acw").removesuffix("-").removesuffix("_")
        aliases = {"inspect": "inspection"}
        key = aliases.get(key, key)
        try:
            return cls(key)
        except ValueError:
            raise ValueError(f"unknown ACW type {text!r} (choose from physical, inspection, safety)") from None

    @property
    def thesis_name(self) -> str:
        return {"physical": "PhysicalACW", "inspection": "InspectionACW", "safety": "SafetyACW"}[self.value]


class TaskType(StrEnum):
    INSPECT = "inspect"
    MONITOR = "monitor"
    DELIVER = "deliver"
    RECHARGE = "recharge"  # created by the planner only (thesis's future work)

    @classmethod
    def parse(cls, text: str) -> TaskType:
        key = str(text).strip().lower()
        key = {"delivertool": "deliver", "deliver_tool": "deliver", "i": "inspect", "m": "monitor", "d": "deliver"}.get(key, key)
        try:
            return cls(key)
        except ValueError:
            raise ValueError(f"unknown task type {text!r} (choose from inspect, monitor, deliver)") from None

    @property
    def priority(self) -> int:
        """Thesis §3.1: Deliver > Inspect > Monitor. Recharges are placed by the planner."""
        return {"deliver": 3, "inspect": 2, "monitor": 1, "recharge": 0}[self.value]

    @property
    def thesis_name(self) -> str:
        return {"deliver": "DeliverTool", "inspect": "Inspect", "monitor": "Monitor", "recharge": "Recharge"}[self.value]


def can_execute(agent: AcwType, task: TaskType) -> bool:
    """Capabilities (thesis §3.1.3): only Physical-ACWs deliver tools."""
    return task is not TaskType.DELIVER or agent is AcwType.PHYSICAL


class TaskState(StrEnum):
    PENDING = "pending"
    ASSIGNED = "assigned"
    RUNNING = "running"
    SUCCEEDED = "succeeded"
    FAILED = "failed"
    CANCELLED = "cancelled"

    @property
    def final(self) -> bool:
        return self in (TaskState.SUCCEEDED, TaskState.FAILED, TaskState.CANCELLED)


class TaskOutcome(IntEnum):
    """How the companion ended a task (the task result message)."""

    SUCCESS = 0
    FAILURE = 1
    HALTED = 2  # preempted by a replan or the emergency protocol; cause says which


class IntakeResult(IntEnum):
    """The GCS's answer to a task intake (Code 4.2)."""

    ACCEPTED = 0
    UPDATED = 1
    REPLACED = 2
    REJECTED = 3
    CANCELLED = 4


class TaskError(ValueError):
    """A task was refused; the message is the reason shown to the operator."""


@dataclass(frozen=True)
class Task:
    id: str
    type: TaskType
    waypoints: tuple[Vec3, ...] = ()
    human: str = ""
    distance: float = 0.0
    number: int = 0
    tool: str = ""
    pad: str = ""  # recharge only
    target_level: float = 0.0  # recharge only

    @property
    def priority(self) -> int:
        return self.type.priority

    def describe(self) -> str:
        """One line in the thesis's style, e.g. `task_3: Monitor (1.5, 4) human_target_1`."""
        if self.type is TaskType.INSPECT:
            pts = " ".join(f"({_n(x)}, {_n(y)}, {_n(z)})" for x, y, z in self.waypoints)
            return f"{self.id}: Inspect {pts}"
        if self.type is TaskType.MONITOR:
            return f"{self.id}: Monitor ({_n(self.distance)}, {self.number}) {self.human}"
        if self.type is TaskType.DELIVER:
            return f"{self.id}: Deliver {self.tool} -> {self.human}"
        return f"{self.id}: Recharge at {self.pad} to {self.target_level:.0%}"

    def to_dict(self) -> dict[str, Any]:
        d: dict[str, Any] = {"id": self.id, "type": self.type.value}
        if self.type is TaskType.INSPECT:
            d["waypoints"] = [list(w) for w in self.waypoints]
        elif self.type is TaskType.MONITOR:
            d.update(human=self.human, distance=self.distance, number=self.number)
        elif self.type is TaskType.DELIVER:
            d.update(tool=self.tool, human=self.human)
        else:
            d.update(pad=self.pad, target_level=self.target_level)
        return d


def _n(v: float) -> str:
    return f"{v:g}"


# Which keys each operator-facing task type takes (the `type` and `id` keys aside).
TASK_FIELDS: dict[TaskType, frozenset[str]] = {
    TaskType.INSPECT: frozenset({"waypoints"}),
    TaskType.MONITOR: frozenset({"human", "distance", "number"}),
    TaskType.DELIVER: frozenset({"tool", "human"}),
    TaskType.RECHARGE: frozenset({"pad", "target_level"}),
}


def check_id(value: Any, what: str = "task id") -> str:
    if not isinstance(value, str) or not value.strip():
        raise TaskError(f"{what} must be a non-empty string")
    if len(value.encode()) > MAX_ID_LEN:
        raise TaskError(f"{what} {value!r} is longer than {MAX_ID_LEN} bytes")
    if any(ord(c) < 32 for c in value):
        raise TaskError(f"{what} {value!r} contains control characters")
    return value


def task_from_dict(
    data: Mapping[str, Any], world: World, *, max_monitor_number: int = 8, allow_recharge: bool = False
) -> Task:
    """Parse and validate an operator's task. Raises TaskError with the precise reason."""
    if not isinstance(data, Mapping):
        raise TaskError(f"a task must be a mapping, got {type(data).__name__}")
    if "type" not in data:
        raise TaskError("missing parameter 'type'")
    try:
        ttype = TaskType.parse(data["type"])
    except ValueError as e:
        raise TaskError(str(e)) from None
    if ttype is TaskType.RECHARGE and not allow_recharge:
        raise TaskError("recharge tasks are created by the planner only")
    if "id" not in data:
        raise TaskError("missing parameter 'id'")
    tid = check_id(data["id"])
    allowed = TASK_FIELDS[ttype]
    extra = sorted(set(data) - allowed - {"id", "type"})
    if extra:
        raise TaskError(f"{ttype.value} task does not take parameter {extra[0]!r} (it takes: {', '.join(sorted(allowed))})")
    missing = sorted(allowed - set(data))
    if missing:
        raise TaskError(f"{ttype.value} task is missing parameter {missing[0]!r}")
    if ttype is TaskType.INSPECT:
        task = Task(tid, ttype, waypoints=_waypoints(data["waypoints"]))
    elif ttype is TaskType.MONITOR:
        task = Task(tid, ttype, human=str(data["human"]), distance=_number(data["distance"], "distance"),
                    number=_integer(data["number"], "number"))
    elif ttype is TaskType.DELIVER:
        task = Task(tid, ttype, tool=str(data["tool"]), human=str(data["human"]))
    else:
        task = Task(tid, ttype, pad=str(data["pad"]), target_level=_number(data["target_level"], "target_level"))
    validate_task(task, world, max_monitor_number=max_monitor_number)
    return task


def _number(v: Any, name: str) -> float:
    if isinstance(v, bool):  # YAML's `yes`/`true` is not a distance or a coordinate
        raise TaskError(f"{name} must be a number, got {v!r}")
    if not isinstance(v, (int, float)):
        try:
            v = float(v)
        except (TypeError, ValueError):
            raise TaskError(f"{name} must be a number, got {v!r}") from None
    if not math.isfinite(v):
        raise TaskError(f"{name} must be finite, got {v!r}")
    return float(v)


def _integer(v: Any, name: str) -> int:
    if isinstance(v, bool):
        raise TaskError(f"{name} must be an integer, got {v!r}")
    if isinstance(v, float) and v.is_integer():
        return int(v)
    if isinstance(v, int):
        return v
    try:
        return int(str(v))
    except ValueError:
        raise TaskError(f"{name} must be an integer, got {v!r}") from None


def _waypoints(v: Any) -> tuple[Vec3, ...]:
    if not isinstance(v, (list, tuple)):
        raise TaskError(f"waypoints must be a list of [x, y, z], got {type(v).__name__}")
    out: list[Vec3] = []
    for i, w in enumerate(v):
        if not isinstance(w, (list, tuple)) or len(w) != 3:
            raise TaskError(f"waypoint {i + 1} must be [x, y, z], got {w!r}")
        x, y, z = (_number(c, f"waypoint {i + 1} coordinate") for c in w)
        out.append((x, y, z))
    return tuple(out)


def validate_task(task: Task, world: World, *, max_monitor_number: int = 8) -> None:
    """Refuse a task the world or the fleet cannot do (unknown tool or human, waypoint out of
    bounds, bad distance or number, …), each with its own reason; tests/planner/test_validation.py
    lists them all."""
    check_id(task.id)
    if task.type is TaskType.INSPECT:
        if not task.waypoints:
            raise TaskError("inspect task needs at least one waypoint")
        for i, w in enumerate(task.waypoints):
            if len(w) != 3 or not all(isinstance(c, (int, float)) and math.isfinite(c) for c in w):
                raise TaskError(f"waypoint {i + 1} has a NaN or infinite coordinate")
            if not world.in_bounds(w):
                raise TaskError(
                    f"waypoint {i + 1} ({_n(w[0])}, {_n(w[1])}, {_n(w[2])}) is outside the world's bounds "
                    f"{list(world.bounds_min)}..{list(world.bounds_max)}"
                )
    elif task.type is TaskType.MONITOR:
        _check_human(task.human, world)
        if not math.isfinite(task.distance) or task.distance <= 0:
            raise TaskError(f"monitoring distance must be > 0, got {task.distance:g}")
        if task.number < 1:
            raise TaskError(f"monitoring number must be at least 1, got {task.number}")
        if task.number > max_monitor_number:
            raise TaskError(f"monitoring number {task.number} is above the maximum of {max_monitor_number}")
    elif task.type is TaskType.DELIVER:
        if task.tool not in world.tools:
            raise TaskError(f"unknown tool {task.tool!r} (known: {', '.join(sorted(world.tools))})")
        _check_human(task.human, world)
    else:
        if task.pad not in world.charging_pads:
            raise TaskError(f"unknown charging pad {task.pad!r}")
        if not 0 < task.target_level <= 1:
            raise TaskError(f"recharge target level must be in (0, 1], got {task.target_level:g}")


def _check_human(hid: str, world: World) -> None:
    if hid not in world.humans:
        raise TaskError(f"unknown human {hid!r} (known: {', '.join(sorted(world.humans))})")


def merge_task(existing: Task | None, new: Task) -> IntakeResult:
    """Code 4.2's update semantics: which answer a task intake gets.

    Same id and type → UPDATED (parameters replaced); same id, other type → REPLACED
    (the GCS warns that the old task is deleted); otherwise ACCEPTED.
    """
    if existing is None:
        return IntakeResult.ACCEPTED
    return IntakeResult.UPDATED if existing.type is new.type else IntakeResult.REPLACED


@dataclass(frozen=True)
class Assignment:
    """One queue entry: the task and the planner's decisions for this agent (Table 4.1)."""

    task: Task
    agents: tuple[str, ...] = ()  # every agent chosen for the task (inspect, monitor)
    waypoints: tuple[Vec3, ...] = ()  # inspect: this agent's subset, in flying order
    formation: str = ""  # monitor: formation name (acw.formations)
    slot: int = 0  # monitor: this agent's slot in the formation
    meta: Mapping[str, Any] = field(default_factory=dict, compare=False)

    @property
    def id(self) -> str:
        return self.task.id

    @property
    def type(self) -> TaskType:
        return self.task.type

    def with_task(self, task: Task) -> Assignment:
        return replace(self, task=task)

    def to_dict(self) -> dict[str, Any]:
        d = self.task.to_dict()
        if self.agents:
            d["agents"] = list(self.agents)
        if self.task.type is TaskType.INSPECT:
            d["assigned_waypoints"] = [list(w) for w in self.waypoints]
        if self.task.type is TaskType.MONITOR:
            d.update(formation=self.formation, slot=self.slot)
        return d
