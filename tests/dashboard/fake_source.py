"""An in-memory GCS stand-in for pure rendering tests only (the behaviour tests use the real GCS)."""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path
from typing import Any

from acw.status import AgentStatus, BtStatus, GcsInfo, PlanSummary, StatusDocument, TaskStatus, TimelineStep
from acw.tasks import AcwType, TaskState, TaskType
from console.dashboard.bt_tree import find_tree_file, parse_tree
from console.dashboard.model import Answer, DashboardState, EventView, Severity
from console.dashboard.source import SourceError

TREES = Path(__file__).resolve().parents[2] / "onboard" / "trees"


def bt_states(by_name: dict[str, int]) -> BtStatus:
    """A BT status of the default tree with the named nodes in the given Groot states."""
    path = find_tree_file("", TREES)
    assert path is not None
    nodes = sorted((n for n in parse_tree(path).walk() if n.index >= 0), key=lambda n: n.index)
    return BtStatus(1, len(nodes), tuple(by_name.get(n.name, 0) for n in nodes), 0.0)


def _step(agent: str, task: str, type_: TaskType, start: float, finish: float) -> TimelineStep:
    return TimelineStep(agent, task, type_, start, start, finish, 0.5, 0.1)


def phase2_document() -> StatusDocument:
    types = [AcwType.PHYSICAL, AcwType.INSPECTION, AcwType.SAFETY, AcwType.SAFETY, AcwType.SAFETY]
    pads = [(-10, 10), (0, 20), (10, 10), (-10, 20), (10, 20)]
    agents = []
    for i, (t, (x, y)) in enumerate(zip(types, pads), 1):
        agents.append(AgentStatus(
            id=f"uav_{i}", type=t, connected=True, sysid=i, battery=round(0.9 - 0.1 * i, 4), battery_enough=i != 5,
            queue=(), queue_version=0, held_version=0, position=(float(x), float(y), 0.0), landed_state=1,
            armed=False, mode=None, telemetry_age=0.3, holding="", last_beacon_age=0.4, drain_ratio=1.0,
            permission_waiting=""))
    agents[0] = replace(agents[0], queue=("task_1",), landed_state=2, position=(-4.0, 7.0, 3.0), mode="Offboard",
                        armed=True, bt=bt_states({"MissionOver": 3, "IsBatteryEnough": 2, "GoNearWP": 1}))
    agents[3] = replace(agents[3], connected=False, battery_enough=None, last_beacon_age=12.0)
    return StatusDocument(
        gcs=GcsInfo("default", 3, False, 50.0, 3, 4),
        agents=tuple(agents),
        tasks=(
            TaskStatus("task_1", TaskType.INSPECT, TaskState.RUNNING, ("uav_1",), 1, "",
                       {"id": "task_1", "type": "inspect", "waypoints": [[0, 0, 2], [10, 10, 2]]},
                       waypoints_total=2, waypoints_done=1, done=((10.0, 10.0, 2.0),)),
            TaskStatus("task_2", TaskType.DELIVER, TaskState.PENDING, (), 2, "no Physical-ACW with enough battery",
                       {"id": "task_2", "type": "deliver", "tool": "hammer", "human": "human_target_1"}),
        ),
        humans={"human_target_1": (0.0, 10.0, 1.85), "human_target_2": (-5.0, 15.0, 1.8),
                "human_target_3": (5.0, 20.0, 1.8)},
        plan=PlanSummary(40.0, 12.0, (_step("uav_1", "task_1", TaskType.INSPECT, 0.0, 40.0),
                                      _step("uav_1", "recharge_uav_1", TaskType.RECHARGE, 40.0, 90.0)),
                         {"task_2": "no Physical-ACW with enough battery"}),
    )


def phase2_status() -> dict[str, Any]:
    """The phase-2 fleet as the GCS's status document (JSON data)."""
    return phase2_document().to_dict()


PHASE2_EVENTS = (EventView(1, "[beaconCallback] New Agent connected: uav_1", agent="uav_1"),
                 EventView(2, "[agentLost] uav_4 lost", Severity.WARNING, agent="uav_4"))


class FakeSource:
    def __init__(self, status: dict[str, Any] | None = None) -> None:
        self.data = status or phase2_status()
        self.events: tuple[EventView, ...] = PHASE2_EVENTS  # what a journal would add
        self.up = True
        self.sent: list[tuple[str, Any]] = []
        self.answer = Answer("accepted")

    async def start(self) -> None: ...

    async def close(self) -> None: ...

    async def status(self) -> DashboardState:
        if not self.up:
            raise SourceError("fake GCS down")
        return replace(DashboardState.from_status(self.data), events=self.events)

    async def _act(self, what: str, arg: Any) -> Answer:
        if not self.up:
            raise SourceError("fake GCS down")
        self.sent.append((what, arg))
        return self.answer

    async def add_task(self, task): return await self._act("add_task", task)
    async def cancel_task(self, task_id): return await self._act("cancel_task", task_id)
    async def move_human(self, human, position): return await self._act("move_human", (human, position))
    async def permit(self, agent): return await self._act("permit", agent)
    async def mission_over(self): return await self._act("mission_over", None)
