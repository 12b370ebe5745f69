"""The companion's two ports, as the blackboard and the BT nodes see them: the autopilot
(`AutopilotPort`, whose failed moves raise `FlightError`) and the GCS (`Uplink`).

A leaf module: the blackboard (onboard.context) holds one of each, the flight moves
(onboard.flight) drive the autopilot, and the implementations (onboard.autopilot over
MAVSDK, onboard.gcs_link over the acw link, kinematic fakes in tests) plug in here.
"""

from __future__ import annotations

from typing import Protocol

from acw.geometry import Vec3
from acw.separation import HoldReason, MoveState
from acw.tasks import TaskOutcome


class FlightError(RuntimeError):
    """A flight command was denied, timed out, or the vehicle is lost or in failsafe."""


class AutopilotPort(Protocol):
    position: Vec3 | None  # local ENU metres from the world origin
    battery: float | None  # 0..1
    in_air: bool
    armed: bool
    connected: bool
    failsafe: str  # "" unless the vehicle's own failsafe has taken over (critical battery, RTL…)

    async def takeoff(self, altitude: float) -> None: ...

    async def goto(self, target: Vec3) -> None: ...

    async def land(self) -> None: ...

    async def disarm(self) -> None: ...


class Uplink(Protocol):
    """Messages to the GCS (acknowledged and retried by the link layer)."""

    def task_result(self, task_id: str, queue_version: int, outcome: TaskOutcome, cause: str) -> None: ...

    def battery_enough(self, enough: bool, task_id: str, remaining: float, required: float) -> None: ...

    def permission_request(self, task_id: str, tool: str, human: str) -> None: ...

    def intent(self, goal: Vec3 | None, state: MoveState, seq: int, priority: int) -> None: ...

    def blocked(self, task_id: str, blocker: int, goal: Vec3, held: float,
                reason: HoldReason = HoldReason.SEPARATION, pad: str = "") -> None: ...

    def image_taken(self, task_id: str, waypoint: Vec3, position: Vec3 | None) -> None: ...


class NullUplink:
    """No GCS (unit tests, or before the link is up): messages are only journaled."""

    def task_result(self, task_id: str, queue_version: int, outcome: TaskOutcome, cause: str) -> None:
        pass

    def battery_enough(self, enough: bool, task_id: str, remaining: float, required: float) -> None:
        pass

    def permission_request(self, task_id: str, tool: str, human: str) -> None:
        pass

    def intent(self, goal: Vec3 | None, state: MoveState, seq: int, priority: int) -> None:
        pass

    def blocked(self, task_id: str, blocker: int, goal: Vec3, held: float,
                reason: HoldReason = HoldReason.SEPARATION, pad: str = "") -> None:
        pass

    def image_taken(self, task_id: str, waypoint: Vec3, position: Vec3 | None) -> None:
        pass
