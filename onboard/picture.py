"""The traffic picture a companion judges its moves on (docs/companion.md, "Separation").

The GCS relays every airborne vehicle in ACW_TRAFFIC: one picture, in as many messages as it
takes (8 vehicles each), all with the picture's time. A picture is used only once all its
parts have arrived, and it replaces the previous one whole: a vehicle absent from it is not
airborne any more. Each picture also echoes the last set-point of ours the GCS held when it
built it — the proof a requested move needs before it is flown (acw.separation.judge).

A leaf module of plain data: the link (onboard.gcs_link) feeds it, the flight moves
(onboard.flight) read it; no sockets, no clocks (callers pass `now`).
"""

from __future__ import annotations

from dataclasses import dataclass, field

from acw.link.codec import TrafficEntry


@dataclass
class TrafficPicture:
    entries: list[TrafficEntry] = field(default_factory=list)
    at: float | None = None  # sim time the last whole picture arrived
    echo: int = -1  # its echo of our last set-point's seq (-1: no picture yet)
    rounds: int = 0  # whole pictures received: a judge waits for a newer one than it judged
    _time_usec: int = -1
    _parts: dict[int, list[TrafficEntry]] = field(default_factory=dict)

    def add_part(self, time_usec: int, part: int, parts: int, echo: int, entries: list[TrafficEntry],
                 own_sysid: int, now: float) -> bool:
        """One ACW_TRAFFIC message; True when it completed a picture."""
        if parts < 1 or not 0 <= part < parts:
            return False  # garbled: ignore, the next picture repairs it
        if time_usec != self._time_usec:
            self._time_usec, self._parts = time_usec, {}
        self._parts[part] = [e for e in entries if e.sysid != own_sysid]
        if len(self._parts) < parts:
            return False
        self.entries = [e for k in sorted(self._parts) for e in self._parts[k]]
        self.at, self.echo, self.rounds = now, echo, self.rounds + 1
        self._parts = {}
        return True

    def fresh(self, now: float, stale_after: float) -> list[TrafficEntry]:
        """The entries, if the picture is recent enough to trust (else none)."""
        if self.at is None or now - self.at > stale_after:
            return []
        return list(self.entries)
