"""Pads as a scheduled resource: one vehicle per pad at a time, more vehicles than pads.

A pad is a physical landing spot, so a Recharge holds its pad from touch-down until the
vehicle takes off for its next entry (when nothing follows: for ever, an idle vehicle stays
on it; with shared pads, until it is charged full and leaves for its parking station), and a vehicle standing on a pad at replan time holds it until its first entry
starts. `replay` walks every agent's queue together, in time order, and books the pads:
a vehicle that arrives at a booked pad waits over it (hovering: the wait drains the
battery) until the vehicle before it leaves — first come, first served, so no two bookings
of a pad ever overlap. `choose=True` (the default policy's last pass) also moves each
Recharge to the pad where it is charged soonest, among those reached with the reserve
left; its own pad while that one is free on arrival.

The companion holds over a pad another vehicle stands on (it never lands on it), so the
waits planned here are the ones it will fly; the GCS replans when a hold lasts.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field, replace

from acw.energy import FULL_LEVEL
from acw.tasks import Assignment, TaskType
from gcs.planner.model import PlannedStep, Snapshot
from gcs.planner.sim import (
    Context,
    Cursor,
    PadCheck,
    as_step,
    pad_wait,
    payload,
    recharge_number,
    recharge_task,
    start_cursor,
    step,
)

NEVER = math.inf  # a booking with no end: the vehicle stays on the pad
# A vehicle at most this high (m) at replan time stands on the ground (stations and pads are at 0).
GROUND_Z = 0.5
# Sim seconds a vehicle charged full on a shared pad takes to leave it (take-off and climb out).
IDLE_TAKEOFF = 15.0


@dataclass(frozen=True)
class Booking:
    """One vehicle on one pad from `start` (touch-down) to `end` (take-off; NEVER: it stays)."""

    pad: str
    agent: str
    start: float
    end: float


@dataclass
class _Walk:
    """One agent's progress through its queue during the joint replay."""

    cur: Cursor
    queue: tuple[Assignment, ...]
    entries: list[Assignment] = field(default_factory=list)  # as flown (a moved recharge: its new pad)
    steps: list[PlannedStep] = field(default_factory=list)
    i: int = 0
    dropped: str = ""
    waited: float = 0.0  # seconds spent waiting for taken pads


@dataclass
class Schedule:
    """The joint replay: each agent's final cursor and steps, and every pad booking."""

    cursors: dict[str, Cursor]
    steps: list[PlannedStep]  # agent by agent, in queue order (as sim.timeline)
    bookings: list[Booking]
    queues: dict[str, tuple[Assignment, ...]]  # as flown: choose=True may have moved recharges
    waited: float = 0.0  # seconds the vehicles spent waiting for taken pads, in all


def replay(ctx: Context, snap: Snapshot, queues: Mapping[str, Sequence[Assignment]], *,
           choose: bool = False, pad_check: PadCheck = "nearest") -> Schedule:
    """The timeline of finished queues, pads booked in time.

    An entry the battery cannot do safely (`pad_check`: "nearest" like the companion, "home"
    as the planner plans) starts the companion's emergency protocol: it and everything after
    it is dropped (thesis §4.3.1), so plans that ignore the battery pay for it in the
    objective; so is a recharge whose wait for its pad would take the battery below the
    reserve. Entries after a monitoring task never start (monitoring ends only when the
    operator says so, §5.1)."""
    walks = {a.id: _Walk(start_cursor(a), tuple(queues.get(a.id, ()))) for a in snap.agents}
    order = {a.id: n for n, a in enumerate(snap.agents)}
    free_at: dict[str, float] = {p: 0.0 for p in ctx.world.charging_pads}
    bookings: list[Booking] = []
    for aid, pad in ctx.standing.items():
        # On it until its first entry starts (at once), for ever if it has none; a first
        # recharge on this very pad books it itself.
        q = walks[aid].queue if aid in walks else ()
        if aid in walks and not (q and q[0].type is TaskType.RECHARGE and q[0].task.pad == pad):
            end = 0.0 if q else _idle_end(ctx, aid, 0.0, walks[aid].cur.battery)
            bookings.append(Booking(pad, aid, 0.0, end))
            free_at[pad] = max(free_at[pad], end)
    while True:
        live = [w for w in walks.values() if w.i < len(w.queue)]
        if not live:
            break
        # The next event: the walk whose next entry begins (a recharge: reaches its pad) first.
        w = min(live, key=lambda w: (_event_time(ctx, w), order[w.cur.agent]))
        entry = w.queue[w.i]
        w.i += 1
        if not w.dropped and w.cur.monitoring:
            w.dropped = "queued after a monitoring task, which never ends"
        if w.dropped:
            _drop(w, entry)
            continue
        if entry.type is TaskType.RECHARGE:
            following = w.queue[w.i] if w.i < len(w.queue) else None
            _recharge(ctx, w, entry, free_at, bookings, choose, pad_check, following)
            continue
        got = step(ctx, w.cur, entry, pad_check=pad_check)
        if got is None:
            w.dropped = "battery not enough for this entry and the trip to a pad (emergency recharge)"
            _drop(w, entry)
            continue
        w.cur = got
        w.entries.append(entry)
        w.steps.append(as_step(w.cur.agent, entry, got.trace[-1]))
    return Schedule({aid: w.cur for aid, w in walks.items()}, [s for w in walks.values() for s in w.steps],
                    bookings, {aid: tuple(w.entries) if choose else w.queue for aid, w in walks.items()},
                    sum(w.waited for w in walks.values()))


def _event_time(ctx: Context, w: _Walk) -> float:
    entry = w.queue[w.i]
    if entry.type is not TaskType.RECHARGE or w.dropped or entry.task.pad not in ctx.world.charging_pads:
        return w.cur.time
    model = ctx.models[w.cur.agent]
    return w.cur.time + model.flight_time(w.cur.pos, ctx.world.charging_pads[entry.task.pad])


def _drop(w: _Walk, entry: Assignment) -> None:
    c = w.cur
    w.entries.append(entry)
    w.steps.append(PlannedStep(c.agent, entry.id, entry.type, c.time, c.time, c.time, c.battery, 0.0,
                               dropped=w.dropped, end=c.pos))


def _recharge(ctx: Context, w: _Walk, entry: Assignment, free_at: dict[str, float], bookings: list[Booking],
              choose: bool, pad_check: PadCheck, following: Assignment | None) -> None:
    """Book a pad for `entry`: its own, or (choose) the one where the charge ends soonest among
    those from which the entry that follows is still safe."""
    last = following is None
    cur, given = w.cur, entry.task.pad
    model = ctx.models[cur.agent]
    held = payload(ctx, cur.holding)
    candidates = [given] + (sorted(p for p in ctx.world.charging_pads if p != given)
                            if choose and ctx.shared_pads else [])
    best: tuple[float, str, float, float] | None = None  # (departure, pad, wait, what the wait drains)
    for pad in candidates:
        at = ctx.world.charging_pads.get(pad)
        if at is None:
            continue
        drain, flight = model.flight(cur.pos, at, held)
        arrival = cur.time + flight
        wait = max(0.0, free_at[pad] - arrival)
        if wait == math.inf:
            continue
        arrive = cur.battery - drain
        # Its own pad: the planner's rule (reaching it is enough: the entry before checked the
        # reserve). Another pad: the reserve must be left on arrival.
        if arrive < (0.0 if pad == given else model.reserve - 1e-9):
            continue
        # A vehicle on the ground (a first entry: parked at a station, or landed anywhere)
        # waits there, not drained, and takes off when the pad will be free on arrival; one in
        # the air holds beside the pad, or lands beside it (sim.pad_wait).
        grounded = not w.entries and cur.pos[2] <= GROUND_Z
        waits = pad_wait(ctx, cur.agent, pad, arrive, wait, held, grounded=grounded)
        if waits is None:
            continue
        hover, wait = waits
        level = arrive - hover
        # A moved recharge charges to the full level: the level lowered for what follows was
        # counted from its own pad (retarget), and the part after it now starts elsewhere.
        target = entry.task.target_level if pad == given else ctx.recharge_target
        departure = arrival + wait + model.charge_time(level, target)
        if pad == given and wait == 0.0:
            best = (departure, pad, wait, hover)
            break  # free on arrival: never moved (no churn)
        if pad != given and following is not None and not _safe_after(ctx, cur, entry, pad, following, pad_check):
            continue
        if best is None or departure < best[0] - 1e-9:
            best = (departure, pad, wait, hover)
    if best is None:
        w.dropped = "no pad is free before the battery would fall below the reserve"
        _drop(w, entry)
        return
    _, pad, wait, hover = best
    w.waited += wait
    if pad != given:
        entry = Assignment(recharge_task(recharge_number(entry.id), pad, ctx.recharge_target), agents=entry.agents)
    waited = cur if wait == 0.0 else cur._replace(time=cur.time + wait, battery=cur.battery - hover,
                                                  energy=cur.energy + hover)
    got = step(ctx, waited, entry, pad_check=pad_check)
    if got is None:
        w.dropped = "cannot reach a pad (emergency recharge)"
        _drop(w, entry)
        return
    start, served, finish, level, drained, end = got.trace[-1]
    landed = start + model.flight_time(cur.pos, ctx.world.charging_pads[pad])
    if wait:  # the wait belongs to this entry: it starts when the vehicle leaves for the pad
        got = got._replace(trace=got.trace[:-1] + ((cur.time, served, finish, level, drained + hover, end),))
    w.cur = got
    w.entries.append(entry)
    w.steps.append(_with_landing(as_step(cur.agent, entry, got.trace[-1]), landed))
    end_time = _idle_end(ctx, cur.agent, finish, level) if last else finish
    bookings.append(Booking(pad, cur.agent, landed, end_time))
    free_at[pad] = max(free_at[pad], end_time)


def _idle_end(ctx: Context, agent: str, since: float, level: float) -> float:
    """When a vehicle left idle on a pad at `since` with `level` takes off from it: never
    when pads are not shared (it charges there for ever), else once charged full (the
    companion then rests at its parking station, docs/companion.md "Pads")."""
    if not ctx.shared_pads:
        return NEVER
    return since + ctx.models[agent].charge_time(level, FULL_LEVEL) + IDLE_TAKEOFF


def _safe_after(ctx: Context, cur: Cursor, entry: Assignment, pad: str, following: Assignment,
                pad_check: PadCheck) -> bool:
    """Whether `following` is still safe after `entry` moved to `pad` (it starts from there)."""
    moved = Assignment(recharge_task(recharge_number(entry.id), pad, ctx.recharge_target), agents=entry.agents)
    there = step(ctx, cur, moved, pad_check=pad_check)
    return there is not None and step(ctx, there, following, pad_check=pad_check) is not None


def _with_landing(s: PlannedStep, landed: float) -> PlannedStep:
    return replace(s, landed=landed)
