"""What a command handler (sitl_stub.commands) may touch of the vehicle's autopilot.

A leaf module so the handlers need not import the autopilot that dispatches to them:
sitl_stub.autopilot.Autopilot is the one implementation.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Protocol

from acw.geometry import GeoOrigin
from acw.world import World
from sitl_stub.link import Addr, Link
from sitl_stub.streams import Streams
from sitl_stub.vehicle import SimVehicle


class CommandTarget(Protocol):
    vehicle: SimVehicle
    world: World
    origin: GeoOrigin
    streams: dict[str, Streams]  # by link name ("gcs", "api")
    now: Callable[[], float]  # sim seconds

    def say(self, severity: int, text: str) -> None:
        """Queue a STATUSTEXT for every link."""
        ...

    def send_now(self, mid: int, link: Link, addr: Addr) -> bool:
        """Send message `mid` at once to `addr` on `link`; False if the stub has no such message."""
        ...
