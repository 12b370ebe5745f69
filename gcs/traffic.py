"""The traffic picture the GCS relays so companions can keep apart (docs/companion.md,
"Separation"; the test itself is acw.separation).

A companion knows only its own vehicle. The GCS sees every vehicle's autopilot telemetry
(positions) and hears every companion's ACW_INTENT (set-points), so it is the natural
place to join the two and tell each companion about the others, once a beacon period.
Only airborne vehicles with fresh telemetry are relayed: a landed vehicle is on a pad or a
station, where separation does not apply, and a silent one's position is a guess.

No sockets, no clocks: callers pass `now` (sim seconds).
"""

from __future__ import annotations

import math
from collections.abc import Iterable
from dataclasses import dataclass

from acw.geometry import Vec3
from acw.link.codec import TrafficEntry
from gcs.registry import Telemetry

# Telemetry or intents older than this (sim seconds) are not relayed.
STALE_AFTER = 3.0
# Without EXTENDED_SYS_STATE, a vehicle this high (metres) counts as airborne.
AIRBORNE_HEIGHT = 0.5


@dataclass
class Intent:
    goal: Vec3 | None
    holding: bool
    at: float


class TrafficBoard:
    """The latest set-point of every vehicle, joined with telemetry into ACW_TRAFFIC entries."""

    def __init__(self) -> None:
        self.intents: dict[int, Intent] = {}

    def on_intent(self, sysid: int, goal: Vec3 | None, holding: bool, now: float) -> bool:
        """Record a companion's set-point; True when its holding flag changed (worth a journal line)."""
        if goal is not None and not all(math.isfinite(c) for c in goal):
            goal = None
        before = self.intents.get(sysid)
        self.intents[sysid] = Intent(goal, holding, now)
        return (before.holding if before else False) != holding

    def picture(self, vehicles: Iterable[Telemetry], now: float) -> list[TrafficEntry]:
        """Every airborne, recently seen vehicle: (sysid, position, set-point or None)."""
        out: list[TrafficEntry] = []
        for t in sorted(vehicles, key=lambda v: v.sysid):
            if t.position is None or t.last_seen is None or now - t.last_seen > STALE_AFTER:
                continue
            airborne = t.in_air if t.landed else t.position[2] > AIRBORNE_HEIGHT
            if not airborne:
                continue
            intent = self.intents.get(t.sysid)
            goal = intent.goal if intent is not None and now - intent.at <= STALE_AFTER else None
            out.append((t.sysid, t.position, goal))
        return out

    def holding(self, now: float) -> list[int]:
        """Vehicles whose companion says it is holding for another one (status, dashboard)."""
        return sorted(s for s, i in self.intents.items() if i.holding and now - i.at <= STALE_AFTER)
