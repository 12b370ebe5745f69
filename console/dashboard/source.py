"""The dashboard's view of the GCS: snapshots, events and operator actions.

Widgets and screens only ever see this protocol, so the app runs the same against the
real GCS client (gcs_source.py), a replayed session or a fake in rendering tests.
Every call may raise `SourceError` when the GCS does not answer; the app then shows
"GCS lost" and keeps polling until it answers again.
"""

from __future__ import annotations

from typing import Any, Protocol, runtime_checkable

from acw.geometry import Vec3
from console.dashboard.model import Answer, DashboardState


class SourceError(Exception):
    """The GCS did not answer (timed out, refused, not running)."""


@runtime_checkable
class DashboardSource(Protocol):
    """What the dashboard needs from a GCS."""

    async def start(self) -> None:
        """Open the connection (must not fail when the GCS is not up yet)."""

    async def close(self) -> None:
        """Release sockets and tasks."""

    async def status(self) -> DashboardState:
        """A fresh snapshot; raises SourceError if the GCS is silent."""

    async def add_task(self, task: dict[str, Any]) -> Answer:
        """Send a task intake (the dict of `acw.tasks.task_from_dict`); the GCS's answer."""

    async def cancel_task(self, task_id: str) -> Answer: ...

    async def move_human(self, human: str, position: Vec3) -> Answer: ...

    async def permit(self, agent: str) -> Answer:
        """Grant the tool hand-over the agent is waiting for."""

    async def mission_over(self) -> Answer: ...


@runtime_checkable
class SimControls(Protocol):
    """Simulation controls (the SITL stub's fault injection), absent on real vehicles."""

    async def set_battery(self, vehicle: str, level: float) -> Answer:
        """Set the vehicle's battery level (fraction 0..1)."""

    async def set_link(self, vehicle: str, up: bool) -> Answer:
        """Cut (up=False) or restore the vehicle's links."""
