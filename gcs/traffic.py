"""The traffic picture the GCS relays so companions can keep apart (docs/companion.md,
"Separation"; the rules themselves are acw.separation).

A companion knows only its own vehicle. The GCS sees every vehicle's autopilot telemetry
(positions) and hears every companion's ACW_INTENT (set-point, move state, seq, priority),
so it is the natural place to join the two and tell each companion about the others: once
a beacon period, and at once whenever a companion's intent changes (the server coalesces
those relays to one per event-loop turn).

What the picture holds, and why:
- Every airborne vehicle heard from in the last `SEEN_WITHIN` (30 s). A vehicle whose
  telemetry is late is still somewhere in the air; leaving it out would tell the others the
  way is clear.
- Every vehicle standing on the ground heard from in that time, as LANDED at its position
  (no set-point), with or without a companion: pads are shared, and a companion must see
  who stands on the pad it wants to land on (docs/companion.md, "Pads"). The ground is
  below every transit layer, so a LANDED entry is in the way of a descent onto where it
  stands and of no cruise. A landed vehicle whose companion is *requesting* a move is
  relayed as requesting instead: a move from the ground must be seen by everyone before it
  starts, like any other request.
- With its companion's move state and priority, or, when no connected agent flies that
  vehicle (its companion dead, restarting, never connected: the registry's beacon time-out
  decides, the one notion of a live agent), the state NO_COMPANION with the last set-point it announced: PX4 keeps flying to the last goto
  target after its companion dies, then hovers there. Never dropped while airborne.
- Each recipient's picture carries `echo(sysid)`, the last ACW_INTENT seq the board holds
  for it: a companion flies a requested move only on a picture that echoes its request,
  i.e. one built after the GCS had it.

The same facts feed the planner (docs/gcs.md, "Blockages"): `companionless` and
`withheld_waypoints` say which vehicles are obstacles and which inspection waypoints lie
within the clearance of one; gcs/service.py decides what to do about them.

No sockets, no clocks: callers pass `now` (sim seconds).
"""

from __future__ import annotations

import math
from collections.abc import Collection, Iterable, Mapping, Sequence
from dataclasses import dataclass

from acw.geometry import Vec3, horizontal_distance
from acw.link.codec import TrafficEntry
from acw.separation import Clearance, MoveState
from gcs.registry import Telemetry

# A holding flag older than this (sim seconds) is no longer listed as holding (status).
STALE_AFTER = 3.0
# A vehicle heard from within this (sim seconds) is still in the air somewhere (relayed, and
# an obstacle to the planner when no companion flies it); older, it is gone.
SEEN_WITHIN = 30.0
# Without EXTENDED_SYS_STATE, a vehicle this high (metres) counts as airborne.
AIRBORNE_HEIGHT = 0.5


def airborne(t: Telemetry, now: float) -> bool:
    """Heard from within SEEN_WITHIN and in the air (landed state, else its height)."""
    if t.position is None or t.last_seen is None or now - t.last_seen > SEEN_WITHIN:
        return False
    return t.in_air if t.landed else t.position[2] > AIRBORNE_HEIGHT


@dataclass
class Intent:
    """A companion's last ACW_INTENT."""

    goal: Vec3 | None
    state: MoveState
    seq: int
    priority: int
    at: float  # sim time received


@dataclass(frozen=True)
class IntentChange:
    """What a new ACW_INTENT asks of the GCS: `asks` when it requests a move (first time or
    a repeat: the companion waits for a picture echoing it, owed at once); `hold` True / False
    when the companion started / stopped holding (worth a journal line), else None."""

    asks: bool
    hold: bool | None = None


class TrafficBoard:
    """The latest intent of every vehicle, joined with telemetry into ACW_TRAFFIC entries."""

    def __init__(self) -> None:
        self.intents: dict[int, Intent] = {}

    def on_intent(self, sysid: int, goal: Vec3 | None, state: MoveState, seq: int, priority: int,
                  now: float) -> IntentChange:
        """Record a companion's intent (a non-finite goal is "none")."""
        if goal is not None and not all(math.isfinite(c) for c in goal):
            goal = None
        before = self.intents.get(sysid)
        self.intents[sysid] = Intent(goal, state, seq, priority, now)
        was_holding = before is not None and before.state is MoveState.HOLDING
        holding = state is MoveState.HOLDING
        return IntentChange(state is MoveState.REQUESTING, holding if holding != was_holding else None)

    def echo(self, sysid: int) -> int:
        """The last ACW_INTENT seq received from that vehicle's companion (0: none)."""
        i = self.intents.get(sysid)
        return i.seq if i is not None else 0

    def picture(self, vehicles: Iterable[Telemetry], now: float, live: Collection[int]) -> list[TrafficEntry]:
        """Every vehicle heard from within SEEN_WITHIN, by sysid: airborne ones with their
        companion's intent (NO_COMPANION without a live one), landed ones as LANDED (or as
        requesting, when their companion asks to move). `live`: the sysids flown by a
        connected agent."""
        out: list[TrafficEntry] = []
        for t in sorted(vehicles, key=lambda v: v.sysid):
            if t.position is None or t.last_seen is None or now - t.last_seen > SEEN_WITHIN:
                continue
            intent = self.intents.get(t.sysid)
            # The companion is alive while the GCS holds it connected (its beacons, the one
            # notion of a live agent): its last intent stands, however late the repeat is
            # (a loaded machine at 10x delays 1 Hz repeats by sim seconds).
            fresh = intent is not None and t.sysid in live
            if not airborne(t, now):
                requesting = fresh and intent is not None and intent.state is MoveState.REQUESTING
                if not requesting:
                    out.append(TrafficEntry(t.sysid, t.position, None, MoveState.LANDED, 0))
                    continue
            if intent is None:
                out.append(TrafficEntry(t.sysid, t.position, None, MoveState.NO_COMPANION, 0))
            else:
                out.append(TrafficEntry(t.sysid, t.position, intent.goal,
                                        intent.state if fresh else MoveState.NO_COMPANION, intent.priority))
        return out

    def holding(self, now: float) -> list[int]:
        """Vehicles whose companion says it is holding for another one."""
        return sorted(s for s, i in self.intents.items() if i.state is MoveState.HOLDING and now - i.at <= STALE_AFTER)


# ---------------------------------------------------------------- obstacles to the planner


@dataclass(frozen=True)
class Obstacle:
    """A vehicle the planner must plan around (docs/gcs.md, "Blockages"): airborne without a
    live companion (`cause` "no_companion": it goes nowhere the GCS can tell it to), or one
    that blocked companions reported and that is still at the point they wait for
    ("blocker"; `blocks`: those agents)."""

    sysid: int
    position: Vec3
    cause: str
    blocks: tuple[str, ...] = ()


def near(a: Vec3, b: Vec3, clearance: Clearance) -> bool:
    """Whether a vehicle at `a` is in the way of point `b`: within the horizontal clearance of
    the vertical column through it, at any height. A point is reached and left vertically
    (a descent from the layer, a climb back to it), so a vehicle hovering above or below a
    waypoint blocks it as surely as one hovering at it."""
    return horizontal_distance(a, b) < clearance.horizontal


def companionless(vehicles: Iterable[Telemetry], live: Collection[int], now: float) -> list[Obstacle]:
    """Airborne vehicles no connected agent flies, at their last position, by sysid."""
    return [Obstacle(t.sysid, t.position, "no_companion") for t in sorted(vehicles, key=lambda v: v.sysid)
            if t.sysid not in live and t.position is not None and airborne(t, now)]


def withheld_waypoints(tasks: Iterable[tuple[str, Sequence[Vec3]]], obstacles: Sequence[Obstacle],
                       clearance: Clearance, own: Mapping[int, Collection[tuple[str, Vec3]]] | None = None,
                       ) -> dict[str, dict[Vec3, tuple[int, ...]]]:
    """For each task (id, waypoints still to do), the waypoints within the clearance of an
    obstacle, each with the sysids of the obstacles near it. `own`: per obstacle sysid, the
    (task id, waypoint) pairs that vehicle is itself assigned — a live blocker inspecting a
    waypoint is not kept from its own work (it leaves once done)."""
    own = own or {}
    out: dict[str, dict[Vec3, tuple[int, ...]]] = {}
    for tid, waypoints in tasks:
        for w in waypoints:
            by = tuple(o.sysid for o in obstacles
                       if (tid, w) not in own.get(o.sysid, ()) and near(w, o.position, clearance))
            if by:
                out.setdefault(tid, {})[w] = by
    return out
