"""Keeping vehicles apart: does the move I am about to make cross another vehicle's?

Flight layers (acw.config.FlightLayers) keep cruising vehicles apart by construction: each
cruises at a height of its own. What layers cannot separate are the vertical parts of a leg
(the climb from a waypoint to the layer, the descent onto the next one) and the vehicles
hovering at a task below the layers: a descent passes through every lower layer. So each
companion learns where the others are and where they are going (the GCS relays it, message
ACW_TRAFFIC, docs/companion.md "Separation") and asks this module, before each part of a
leg, whether the part is clear. A move is a straight segment from where the vehicle is to
its set-point; another vehicle is the segment from where it is to its own set-point (or
just its position when the set-point is unknown). The test ignores timing on purpose: it
asks whether the two swept paths come close, which is conservative and needs no clocks.

Checking a picture is not enough on its own: two companions looking at pictures that are a
second old could each find the way clear and start at once. So a move is first *requested*
(announced, not flown), and flown only once the GCS has relayed the request to everyone and
the picture that echoes it is still clear (`judge`, the right-of-way rules of
docs/companion.md, "Separation"). Every picture that shows a move in flight was built after
the move's request reached the GCS, so a later request always sees it.

Pure geometry and rules: no sockets, no clocks.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Sequence
from dataclasses import dataclass
from enum import IntEnum

from acw.geometry import Vec3, horizontal_distance


@dataclass(frozen=True)
class Clearance:
    """How close two swept paths may come: both gaps must be breached for a conflict, so
    two layers `vertical` metres or more apart never conflict however they cross."""

    horizontal: float = 1.0
    vertical: float = 0.5


class MoveState(IntEnum):
    """What a vehicle's announced set-point means (the dialect's ACW_MOVE_STATE)."""

    MOVING = 0  # flying a move that was relayed to everyone before it started
    HOLDING = 1  # holding where it is: the set-point is its own position
    REQUESTING = 2  # wants to fly to the set-point, waits for the GCS's relay and a clear picture
    NO_COMPANION = 3  # relay only: airborne, companion silent — an obstacle going where it was last sent
    # Relay only: standing on the ground (its autopilot says landed). Below every transit layer,
    # so no cruise meets it; in the way of a descent onto where it stands (a shared pad).
    LANDED = 4


class HoldReason(IntEnum):
    """Why a companion reports a hold that lasts (the dialect's ACW_BLOCKED_REASON)."""

    SEPARATION = 0  # another vehicle's path is in the way of a move
    PAD_OCCUPIED = 1  # the pad to land on is taken: holding beside it at the transit layer
    NO_FREE_PAD = 2  # battery not enough, no pad free: landed at the parking station, not charging


@dataclass(frozen=True)
class Traffic:
    """Another vehicle as its companion sees it: where it is and where it is going."""

    name: str
    position: Vec3
    goal: Vec3 | None = None  # its current set-point; None: unknown, only the position counts
    state: MoveState = MoveState.MOVING
    priority: int = 0  # its task's priority (acw.tasks.TaskType.priority): right of way
    sysid: int = 0

    @property
    def path(self) -> tuple[Vec3, Vec3]:
        return self.position, self.goal if self.goal is not None else self.position


def has_right_of_way(priority: int, sysid: int, other_priority: int, other_sysid: int) -> bool:
    """Who goes first when two requested moves cross: the higher task priority, then the
    lower system id. A strict total order, so of two vehicles exactly one has it."""
    return (priority, -sysid) > (other_priority, -other_sysid)


def _z_window(a: Vec3, b: Vec3, lo: float, hi: float) -> tuple[float, float] | None:
    """The parameter range [s0, s1] ⊂ [0, 1] of a → b whose height lies in [lo, hi]."""
    dz = b[2] - a[2]
    if abs(dz) < 1e-9:
        return (0.0, 1.0) if lo <= a[2] <= hi else None
    s0, s1 = (lo - a[2]) / dz, (hi - a[2]) / dz
    if s0 > s1:
        s0, s1 = s1, s0
    s0, s1 = max(0.0, s0), min(1.0, s1)
    return (s0, s1) if s0 <= s1 else None


def _point(a: Vec3, b: Vec3, s: float) -> tuple[float, float]:
    return a[0] + (b[0] - a[0]) * s, a[1] + (b[1] - a[1]) * s


def _point_segment_2d(p: tuple[float, float], a: tuple[float, float], b: tuple[float, float]) -> float:
    dx, dy = b[0] - a[0], b[1] - a[1]
    n = dx * dx + dy * dy
    s = 0.0 if n < 1e-12 else max(0.0, min(1.0, ((p[0] - a[0]) * dx + (p[1] - a[1]) * dy) / n))
    return math.hypot(p[0] - a[0] - s * dx, p[1] - a[1] - s * dy)


def _cross(o: tuple[float, float], a: tuple[float, float], b: tuple[float, float]) -> float:
    return (a[0] - o[0]) * (b[1] - o[1]) - (a[1] - o[1]) * (b[0] - o[0])


def segment_gap_2d(a0: tuple[float, float], a1: tuple[float, float],
                   b0: tuple[float, float], b1: tuple[float, float]) -> float:
    """Smallest distance between two segments of the plane (0 when they cross)."""
    d1, d2 = _cross(b0, b1, a0), _cross(b0, b1, a1)
    d3, d4 = _cross(a0, a1, b0), _cross(a0, a1, b1)
    if ((d1 > 0) != (d2 > 0)) and ((d3 > 0) != (d4 > 0)) and d1 and d2 and d3 and d4:
        return 0.0
    return min(_point_segment_2d(a0, b0, b1), _point_segment_2d(a1, b0, b1),
               _point_segment_2d(b0, a0, a1), _point_segment_2d(b1, a0, a1))


def conflicts(a0: Vec3, a1: Vec3, b0: Vec3, b1: Vec3, clearance: Clearance) -> bool:
    """Whether paths a0 → a1 and b0 → b1 come within the clearance of each other.

    Each path is cut to the part whose height is within `vertical` of the other path's
    height range; the horizontal gap of those parts decides. Exact for the level and
    vertical segments of layered flight, conservative for slanted ones."""
    v = clearance.vertical
    lo_b, hi_b = min(b0[2], b1[2]) - v, max(b0[2], b1[2]) + v
    lo_a, hi_a = min(a0[2], a1[2]) - v, max(a0[2], a1[2]) + v
    wa = _z_window(a0, a1, lo_b + 1e-9, hi_b - 1e-9)
    wb = _z_window(b0, b1, lo_a + 1e-9, hi_a - 1e-9)
    if wa is None or wb is None:
        return False
    gap = segment_gap_2d(_point(a0, a1, wa[0]), _point(a0, a1, wa[1]),
                         _point(b0, b1, wb[0]), _point(b0, b1, wb[1]))
    return gap < clearance.horizontal


def spot_taken(spot: Vec3, others: Iterable[Traffic], clearance: Clearance, below: float) -> Traffic | None:
    """Who has a landing spot (a pad) now, if anyone: the first vehicle standing on it, taking
    off from it or landing on it (within `clearance.horizontal` of the spot and lower than
    `below`, the lowest transit layer), or whose set-point is over it at any height (going
    down onto it, holding over it, climbing out of it). A vehicle only cruising across the
    spot's column at its layer does not take the spot: it is judged, like any other path,
    when a descent onto the spot is asked for (`judge`)."""
    for other in others:
        low = other.position[2] < below and horizontal_distance(other.position, spot) < clearance.horizontal
        over = other.goal is not None and horizontal_distance(other.goal, spot) < clearance.horizontal
        if low or over:
            return other
    return None


def first_blocker(start: Vec3, goal: Vec3, others: Iterable[Traffic], clearance: Clearance) -> Traffic | None:
    """The first other vehicle whose path comes too close to start → goal, else None."""
    for other in others:
        b0, b1 = other.path
        if conflicts(start, goal, b0, b1, clearance):
            return other
    return None


@dataclass(frozen=True)
class Verdict:
    """`judge`'s answer for a requested move."""

    go: bool  # fly it now
    blocker: Traffic | None = None  # who is in the way (None when go)
    # Not go, but keep the request up: every vehicle in the way is itself only requesting,
    # and this one has the right of way over each, so they withdraw and this one goes next.
    keep_request: bool = False


def judge(parts: Sequence[tuple[Vec3, Vec3]], others: Iterable[Traffic], clearance: Clearance,
          priority: int, sysid: int) -> Verdict:
    """The right-of-way rules for a requested move (its `parts`: the segments that must be
    clear) against a picture that already shows the request to everyone:

    1. Nobody's path comes within the clearance: go.
    2. Someone's does, and each of them is only requesting, with less right of way than this
       vehicle (`has_right_of_way`): keep the request and wait — they withdraw on this same
       picture, and the next one is clear.
    3. Otherwise (a vehicle moving, holding, without companion, or a requester with more
       right of way in the way): withdraw and hold where it is.

    A move in flight is never stopped: its request was relayed before it started, so every
    request made since has seen it and yielded (rule 3)."""
    blocking: list[Traffic] = []
    for other in others:
        b0, b1 = other.path
        if any(conflicts(a, b, b0, b1, clearance) for a, b in parts):
            blocking.append(other)
    if not blocking:
        return Verdict(True)
    yields_to_me = all(o.state is MoveState.REQUESTING and has_right_of_way(priority, sysid, o.priority, o.sysid)
                       for o in blocking)
    return Verdict(False, blocking[0], keep_request=yields_to_me)


class Step(IntEnum):
    """What a `Negotiation` says to do next."""

    HOLD = 0  # hold where it is (announce HOLDING): the way is taken
    ASK = 1  # announce the move as REQUESTING with a new seq, then call `asked`
    WAIT = 2  # nothing new: keep holding or keep the request up, look again later
    GO = 3  # fly it (announce MOVING)


@dataclass
class Negotiation:
    """One move's negotiation, as a pure state machine: the companion (onboard.flight) and
    the proofs of the rules (tests/core/test_right_of_way.py) drive the same one. Feed it
    each look at the picture; it answers with a `Step`."""

    clearance: Clearance
    priority: int
    sysid: int
    asked_seq: int | None = None  # our request's seq while one is up
    judged: int = -1  # the picture (its round count) last judged or current when we asked
    blocker: Traffic | None = None  # who keeps us waiting

    def look(self, parts: Sequence[tuple[Vec3, Vec3]], others: Sequence[Traffic], echo: int, rounds: int) -> Step:
        """`others` and `echo` from the latest whole picture, `rounds` its count."""
        if self.asked_seq is None:
            for other in others:
                b0, b1 = other.path
                if any(conflicts(a, b, b0, b1, self.clearance) for a, b in parts):
                    self.blocker = other
                    return Step.HOLD
            return Step.ASK
        if echo != self.asked_seq or rounds <= self.judged:
            return Step.WAIT
        self.judged = rounds
        verdict = judge(parts, others, self.clearance, self.priority, self.sysid)
        if verdict.go:
            return Step.GO
        self.blocker = verdict.blocker
        if verdict.keep_request:
            return Step.WAIT
        self.asked_seq = None
        return Step.HOLD

    def asked(self, seq: int, rounds: int) -> None:
        """The request went out with `seq` while the picture had `rounds`."""
        self.asked_seq, self.judged = seq, rounds
