"""The link layer's timings: beacons, loss time-out and the retry back-off."""

from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class LinkTimings:
    """Link-health and retry timings, in sim seconds (scaled by --speedup)."""

    beacon_period: float = 1.0
    loss_timeout: float = 5.0  # a peer silent this long is declared lost
    retry: float = 0.25  # first retry of acknowledged messages and list transfers
    retry_max: float = 1.0  # back-off cap (at least 5 tries per loss time-out)
    backoff: float = 2.0  # retry interval factor after each silent retry
    # Retries never come faster than this many wall seconds, whatever the speedup: the
    # network does not get faster with the simulation.
    min_wall: float = 0.01
