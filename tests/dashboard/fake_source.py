"""An in-memory GCS stand-in for pure rendering tests only (the behaviour tests use the real GCS)."""

from __future__ import annotations

from typing import Any

from console.dashboard.model import Answer, Snapshot
from console.dashboard.source import SourceError


def phase2_status() -> dict[str, Any]:
    types = ["physical", "inspection", "safety", "safety", "safety"]
    pads = [(-10, 10), (0, 20), (10, 10), (-10, 20), (10, 20)]
    agents = []
    for i, (t, (x, y)) in enumerate(zip(types, pads), 1):
        agents.append({"id": f"uav_{i}", "type": t, "connected": True, "battery": 0.9 - 0.1 * i,
                       "battery_enough": i != 5, "queue": [], "position": [x, y, 0.0], "flight": "landed",
                       "since_beacon": 0.4, "bt_tree": "acw", "bt": {}})
    agents[0].update(queue=["task_1"], flight="in air", position=[-4.0, 7.0, 3.0], mode="Offboard", armed=True,
                     bt={"MissionOver": "failure", "IsBatteryEnough": "success", "GoNearWP": "running"})
    agents[3].update(connected=False, since_beacon=12.0)
    return {
        "agents": agents,
        "tasks": [
            {"id": "task_1", "type": "inspect", "state": "running", "agents": ["uav_1"],
             "waypoints": [[0, 0, 2], [10, 10, 2]]},
            {"id": "task_2", "type": "deliver", "state": "pending", "agents": [], "tool": "hammer",
             "human": "human_target_1", "reason": "no Physical-ACW with enough battery"},
        ],
        "humans": {"human_target_1": [0, 10, 1.85], "human_target_2": [-5, 15, 1.8], "human_target_3": [5, 20, 1.8]},
        "events": [{"seq": 1, "text": "[beaconCallback] New Agent connected: uav_1", "agent": "uav_1"},
                   {"seq": 2, "text": "[agentLost] uav_4 lost", "agent": "uav_4", "severity": "warning"}],
        "plan_version": 3,
        "plan": {"timeline": [{"agent": "uav_1", "id": "task_1", "type": "inspect", "start": 0, "finish": 40},
                              {"agent": "uav_1", "id": "recharge_uav_1", "type": "recharge", "start": 40,
                               "finish": 90}]},
    }


class FakeSource:
    def __init__(self, status: dict[str, Any] | None = None) -> None:
        self.data = status or phase2_status()
        self.up = True
        self.sent: list[tuple[str, Any]] = []
        self.answer = Answer("accepted")

    async def start(self) -> None: ...

    async def close(self) -> None: ...

    async def status(self) -> Snapshot:
        if not self.up:
            raise SourceError("fake GCS down")
        return Snapshot.from_status(self.data)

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
