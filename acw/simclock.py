"""Sim time under `--speedup K` (docs/design.md §7): every process runs K times faster than the wall.

This is an edge module (it reads the monotonic clock); the domain core never calls it.
"""

from __future__ import annotations

import asyncio
import time


class SimClock:
    def __init__(self, speedup: float = 1.0, start: float = 0.0) -> None:
        if speedup <= 0:
            raise ValueError("speedup must be > 0")
        self.speedup = speedup
        self._wall0 = time.monotonic()
        self._sim0 = start

    def now(self) -> float:
        """Sim seconds since the clock started."""
        return self._sim0 + (time.monotonic() - self._wall0) * self.speedup

    def wall(self, sim_seconds: float) -> float:
        """Wall seconds that `sim_seconds` of sim time take."""
        return sim_seconds / self.speedup

    async def sleep(self, sim_seconds: float) -> None:
        await asyncio.sleep(max(0.0, sim_seconds) / self.speedup)

    def boot_ms(self) -> int:
        """time_boot_ms for MAVLink messages, in sim time."""
        return int(self.now() * 1000) & 0xFFFFFFFF
