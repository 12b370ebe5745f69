"""Simulation controls for the dashboard: the SITL stub's battery faker and link cuts.

The same SIM_* parameters the campaigns use (sitl_stub.control), sent over MAVLink to the
stub's vehicles; absent when flying real vehicles.
"""

from __future__ import annotations

import inspect
from pathlib import Path
from typing import Any

from acw.config import Fleet
from gcs.dashboard.model import Answer


class StubSimControls:
    """SimControls over `sitl_stub.control`."""

    def __init__(self, fleet: Fleet, *, key: Path | None = None, insecure: bool = False, timeout: float = 2.0) -> None:
        self.fleet = fleet
        self.key = key
        self.insecure = insecure
        self.timeout = timeout

    async def _set(self, vehicle: str, name: str, value: float) -> Answer:
        try:
            from sitl_stub import control
        except ImportError:
            return Answer("failed", "sitl_stub.control is not available")
        try:
            v = self.fleet.by_id(vehicle)
        except (KeyError, ValueError):
            return Answer("failed", f"{vehicle} is not in the fleet file")
        fn = getattr(control, "set_param", None)
        if fn is None:
            return Answer("failed", "sitl_stub.control has no set_param")
        kwargs: dict[str, Any] = {}
        params = inspect.signature(fn).parameters
        if "timeout" in params:
            kwargs["timeout"] = self.timeout
        if "key" in params and not self.insecure and self.key is not None:
            kwargs["key"] = self.key
        try:
            result = await fn(v, name, value, **kwargs)
        except Exception as e:  # a stub that does not answer, a refused value
            return Answer("failed", f"{name}={value:g} on {vehicle}: {e or type(e).__name__}")
        return Answer("ok" if result in (None, True) or not isinstance(result, bool) else "failed",
                      f"{name}={value:g}")

    async def set_battery(self, vehicle: str, level: float) -> Answer:
        return await self._set(vehicle, "SIM_BAT_LEVEL", max(0.0, min(1.0, level)))

    async def set_link(self, vehicle: str, up: bool) -> Answer:
        return await self._set(vehicle, "SIM_LINK_CUT", 0.0 if up else 1.0)
