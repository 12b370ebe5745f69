"""What the timeline's actions may use of a run: the runner provides a RunContext.

A leaf module, so that actions.py depends on this narrow interface instead of the runner:
the operator's GCS client, the simulator's SIM_* parameters, the relay, the process
supervisor, the observation and a few runner services (the clock, progress, re-reading the
processes' files, waiting for a restarted GCS).
"""

from __future__ import annotations

from collections.abc import Awaitable, Callable
from dataclasses import dataclass
from typing import Any, Protocol

from campaign.model import Scenario
from campaign.netem import Relay
from campaign.observe import Observation
from campaign.processes import Supervisor


class Aborted(Exception):
    """The run cannot go on (start-up failed, time limit); the reason is in the report."""


class OperatorLink(Protocol):
    """The operator's GCS client, reopened across GCS restarts (campaign/control.py)."""

    async def call(self, method: str, *args: Any) -> Any: ...


class SimParams(Protocol):
    """SIM_* parameters of the stub's vehicles, each confirmed (campaign/control.py)."""

    async def set_many(self, vids: list[str], name: str, value: float) -> list[str]: ...


@dataclass
class RunContext:
    """The parts of a running campaign an action may act on."""

    scenario: Scenario
    obs: Observation
    gcs: OperatorLink
    stub: SimParams
    relay: Relay
    processes: Supervisor
    gcs_port: int  # where the GCS listens (for a separate, rogue client)
    speedup: float
    now: Callable[[], float]  # sim seconds since the timeline's 0
    say: Callable[[str], None]  # a progress line
    refresh: Callable[[], None]  # read what the processes appended to their files so far
    # After a GCS restart: reopen the runner's clients and wait until it answers (raises Aborted).
    reconnect_gcs: Callable[[], Awaitable[None]]
    mission_over_sent: bool = False  # set by mission_over: the processes must then exit 0
