"""Landing on a pad other vehicles use too (docs/companion.md, "Pads").

A pad is one landing spot for one vehicle at a time, and the planner sends vehicles to pads
that are other vehicles' at other times. The GCS relays the vehicles standing on the ground
too (ACW_TRAFFIC, state LANDED), so the picture shows who is on a pad; a companion lands on
one only when a whole, current picture says it is free — asked for and echoed like every
move (onboard.flight.clear_to_fly), never on a stale picture:

1. Fly to the pad's waiting point: beside the pad (`wait_distance`, out of the clearance of
   anything in its charging area) at the vehicle's transit layer. Never over the pad: the
   vehicle standing on it must always be able to climb out to its own layer.
2. There, ask for the rest — the cruise over the pad, judged with the descent to the ground
   — and hold until a picture that echoes the request shows it clear; then cruise over.
3. Over the pad, ask for the descent alone (`claim_descent`) and land only on a picture that
   echoes it and shows the column clear. Taken meanwhile: back to the waiting point.

A hold for a pad is never given up and never ends in landing anyway: after `max_hold` it is
reported (ACW_BLOCKED, PAD_OCCUPIED) and again every `max_hold`. What a companion does when
its pad is taken depends on why it wants a pad:
- a planner Recharge, battery enough: hold beside the pad (the GCS replans it to another pad
  or a later slot) — or, not yet in the air, wait on the ground where it is
  (`wait_on_ground`); the battery check keeps running and counts the hold as no task at all;
- battery not enough (the emergency): the nearest free pad the battery reaches instead, else
  its parking station or the ground beside the pad it wanted, the nearer, where it lands —
  safe, not charging — and reports it (NO_FREE_PAD) every max_hold (reaching neither, it
  holds beside the nearest pad it reaches); one detour;
- idle (it wants to top up on its own pad): its parking station, landed, until the pad is
  free or a new queue comes. With the pads shared in time (planner config `shared_pads`) an
  idle vehicle takes no pad at all: it rests at its parking station, and one that stands on
  a pad charges to full there and then leaves for its station (`rest_at_station`).
Without a GCS the last whole picture stands, as for every move.
"""

from __future__ import annotations

import math
from collections.abc import Callable

from acw.energy import nearest_pad, trip_to_pad
from acw.geometry import Vec3, horizontal_distance
from acw.separation import HoldReason, Step, Traffic, spot_taken
from acw.tasks import TaskType
from onboard.context import TRAFFIC_STALE, AgentContext
from onboard.flight import (
    clear_to_fly,
    command,
    ensure_airborne,
    fly_to,
    land_here,
    travel_timeout,
    wait_until,
)
from onboard.ports import FlightError

# Ground spots tried round a pad (beside_spot), BESIDE_STEP radians apart, on each of two rings.
BESIDE_SPOTS, BESIDE_STEP = 6, math.pi / 3
# Sim seconds between looks at the picture while parked for want of a pad.
PARKED_POLL = 1.0
# Battery fraction an emergency flight to a free pad must leave above the critical level (the
# energy model's flight is already a worst case: the highest layer at both ends).
REACH_MARGIN = 0.01

# Why a vehicle wants a pad (`purpose`).
RECHARGE, EMERGENCY, IDLE = "recharge", "emergency", "idle"


def purpose(ctx: AgentContext) -> str:
    """Why the vehicle wants a pad: a battery emergency, a planner Recharge, or idle time."""
    if not ctx.battery_enough:
        return EMERGENCY
    return RECHARGE if ctx.head_is(TaskType.RECHARGE) else IDLE


def wait_distance(ctx: AgentContext) -> float:
    """How far beside a pad a vehicle waits for it: beyond the clearance of every vehicle in
    the pad's charging area, so the one standing there can always climb out."""
    return ctx.planner.pad_wait_distance


def hover_height(ctx: AgentContext, pad: Vec3) -> float:
    """Where a vehicle waits beside a pad and arrives over it: its transit layer (without
    layers, the take-off altitude above the pad)."""
    top = pad[2] + ctx.planner.thresholds.takeoff_altitude
    return top if ctx.transit_altitude is None else max(ctx.transit_altitude, top)


def waiting_point(ctx: AgentContext, pad: Vec3) -> Vec3:
    """Beside the pad at the hover height, on the side the vehicle comes from."""
    pos = ctx.position or pad
    dx, dy = pos[0] - pad[0], pos[1] - pad[1]
    n = math.hypot(dx, dy)
    if n < 0.1:
        dx, dy, n = 1.0, 0.0, 1.0
    d = wait_distance(ctx)
    return (pad[0] + d * dx / n, pad[1] + d * dy / n, hover_height(ctx, pad))


def _low(ctx: AgentContext) -> float:
    """Below this height a vehicle at a pad stands on it, takes off from it or lands on it."""
    if ctx.transit_altitude is not None:
        return ctx.planner.flight.base
    return ctx.planner.thresholds.takeoff_altitude + ctx.planner.flight.clear_vertical


def taken_by(ctx: AgentContext, name: str, others: list[Traffic] | None = None) -> Traffic | None:
    """The vehicle that has pad `name` in the picture to decide by (acw.separation.spot_taken)."""
    pad = ctx.world.charging_pads[name]
    return spot_taken(pad, ctx.known_others() if others is None else others, ctx.planner.flight.clearance, _low(ctx))


def nearest_free_pad(ctx: AgentContext, *, within_reach: bool = True) -> str | None:
    """The nearest pad nobody has in the picture to decide by and (`within_reach`) the battery
    still reaches (`reaches`), if any."""
    pos, others = ctx.position, ctx.known_others()
    free = [n for n in ctx.world.charging_pads if taken_by(ctx, n, others) is None
            and (not within_reach or reaches(ctx, ctx.world.charging_pads[n]))]
    found = nearest_pad(ctx.world, pos, free) if pos is not None and free else None
    return found[0] if found else None


def reaches(ctx: AgentContext, pad: Vec3) -> bool:
    """Whether the flight from here down onto `pad` (acw.energy) leaves the battery above the
    autopilot's critical level, where PX4 would land the vehicle wherever it is, with
    REACH_MARGIN to spare. A free pad farther than that is no refuge: the parking station,
    landed, is (an emergency that begins far from every pad is the battery's own failsafe)."""
    pos, battery = ctx.position, ctx.battery
    if pos is None or battery is None:
        return True
    payload = ctx.world.tools[ctx.held_tool].mass if ctx.held_tool in ctx.world.tools else 0.0
    critical = float(getattr(ctx.autopilot, "critical_level", 0.0) or 0.0)
    return battery - trip_to_pad(ctx.planner.energy, pos, pad, payload) >= critical + REACH_MARGIN


def over(ctx: AgentContext, pad: Vec3) -> bool:
    """In the air over the pad (IsNearChargingPad's test in the air)."""
    pos = ctx.position
    return pos is not None and ctx.autopilot.in_air and horizontal_distance(pos, pad) <= ctx.planner.thresholds.near_pad


# ---------------------------------------------------------------- getting a pad


async def claim_pad(ctx: AgentContext, tag: str) -> tuple[str, Vec3] | None:
    """Get over a free pad with its descent cleared (the caller lands at once): the pad. None:
    the vehicle landed at its parking station instead (`ctx.parked_for_pad`)."""
    leave = False
    while True:
        name, pad = ctx.charging_pad()
        if leave or not over(ctx, pad):
            if not await approach_pad(ctx, tag, leave=leave):
                return None
            leave = False
            continue  # over the pad wanted now (approach may have chosen another)
        if await claim_descent(ctx, tag, name, pad):
            return name, pad
        who = taken_by(ctx, name)
        ctx.log.info(tag, f"{name} taken meanwhile ({who.name if who else 'its column is not clear'}): "
                          "back to wait beside it")
        leave = True


async def claim_descent(ctx: AgentContext, tag: str, name: str, pad: Vec3) -> bool:
    """Over the pad: ask for the descent from here onto it; True on a picture that echoes the
    ask and shows the column clear (land now), False when it is taken — the vehicle holding
    where it is, no request up (it must leave the column)."""
    pos = ctx.position
    if pos is None:
        raise FlightError("landing: no position")

    def down() -> list[tuple[Vec3, Vec3]]:
        here = ctx.position or pos
        return [(here, (here[0], here[1], pad[2]))]

    held = await clear_to_fly(ctx, tag, [(pos[0], pos[1], pad[2])], parts=down,
                              stop=lambda step, who: step is Step.HOLD, holding_for=name)
    return held is not None


async def approach_pad(ctx: AgentContext, tag: str, *, leave: bool = False) -> bool:
    """Fly beside the pad to land on (`ctx.charging_pad()`), wait there until it is free and
    cruise over it: True, the vehicle over the pad. False: it landed at its parking station
    instead (idle, or an emergency with no pad free). `leave`: the vehicle is over a pad that
    turned out taken — go to the waiting point first even so."""
    while True:
        name, pad = ctx.charging_pad()
        why = purpose(ctx)
        if why == IDLE and ctx.idle_on_shared_pads():
            await rest_at_station(ctx, tag, name)
            return False
        if why != RECHARGE:
            who = taken_by(ctx, name)
            # An emergency that began while the vehicle waited for a taken pad: the nearest
            # free pad, not the one it would go to by default (its own, perhaps far); and one
            # whose pad the battery no longer reaches, the nearest it does.
            began_waiting = why == EMERGENCY and bool(ctx.pad_refused) and not ctx.pad_choice
            too_far = why == EMERGENCY and not reaches(ctx, pad)
            holds = ctx.pad_hold == name and why == EMERGENCY  # reaching no other: it waits for this one
            if (who is not None or began_waiting or too_far) and not holds:
                # The pad it reports it could not have: in an emergency the one it waited
                # for (the planner's), else the one it wanted now.
                refused = ctx.pad_refused if why == EMERGENCY and ctx.pad_refused else name
                who = taken_by(ctx, refused) or who
                state = "out of reach" if who is None and too_far else f"taken{_by(who)}"
                other, hold = emergency_pad(ctx) if why == EMERGENCY else (None, False)
                if other is None:
                    await park(ctx, tag, refused, who, state)
                    return False
                if other != name or hold:
                    then = "waiting beside it" if other == refused else f"{'waiting beside' if hold else 'flying to'} {other}"
                    ctx.log.warn(tag, f"{refused} is {state}: battery not enough, {then} instead")
                    ctx.log.event("pad_chosen", pad=other, instead_of=refused, blocker=who.name if who else "",
                                  hold=hold)
                ctx.pad_choice, ctx.pad_refused = other, refused
                ctx.pad_hold = other if hold else ""
                if ctx.pad_landing:
                    ctx.pad_landing = other  # Recharge, if it is the node landing, lands there now
                if other != name:
                    continue
        if over(ctx, pad) and not leave:
            return True
        if why == RECHARGE and ctx.planner.shared_pads and not ctx.autopilot.in_air and taken_by(ctx, name) is not None:
            await wait_on_ground(ctx, tag, name)  # the planner books it later: no hover meanwhile
            continue
        leave = False
        point = waiting_point(ctx, pad)
        pos = ctx.position
        near = ctx.planner.thresholds.near_waypoint / 2  # a place to wait at, not a spot to hit
        if pos is None or not ctx.autopilot.in_air or math.dist(pos, point) > near:
            await fly_to(ctx, tag, point, near, "Moving to recharging station")
        if ctx.charging_pad()[0] != name:
            continue
        if await _wait_beside(ctx, tag, name, pad, why):
            return True


async def _wait_beside(ctx: AgentContext, tag: str, name: str, pad: Vec3, why: str) -> bool:
    """At the waiting point: ask for the cruise over the pad judged with the descent onto
    it, hold until cleared, then fly the cruise. False: stopped waiting (the pad to land on
    changed, or — not for a planner Recharge — the pad is taken): the caller decides again."""
    top = (pad[0], pad[1], hover_height(ctx, pad))
    ground = (pad[0], pad[1], pad[2])

    def parts() -> list[tuple[Vec3, Vec3]]:
        here = ctx.position or top
        return [((here[0], here[1], top[2]), top), (top, ground)]

    def stop(step: Step, who: Traffic | None) -> bool:
        if ctx.charging_pad()[0] != name or purpose(ctx) != why:
            return True
        taken = taken_by(ctx, name) is not None
        ctx.waiting_for_pad = name if taken else ""  # the battery check counts the hold (onboard.emergency)
        if taken:
            ctx.pad_refused = name  # an emergency now goes to the nearest free pad
        return taken and why != RECHARGE and ctx.pad_hold != name

    try:
        held = await clear_to_fly(ctx, tag, [top, ground], parts=parts, escalate=_reporter(ctx, tag, name, ground),
                                  stop=stop, holding_for=name)
    finally:
        ctx.waiting_for_pad = ""
    if held is None:
        return False
    await command(ctx, top)
    await wait_until(ctx, lambda: ctx.position is not None
                     and horizontal_distance(ctx.position, pad) <= ctx.planner.thresholds.near_pad / 2,
                     travel_timeout(ctx, ctx.position, top), "flight over the pad")
    return True


def _reporter(ctx: AgentContext, tag: str, name: str, ground: Vec3) -> Callable[[float, Traffic | None], None]:
    """What a hold beside a pad reports after max_hold, and again every max_hold: the pad is
    taken (PAD_OCCUPIED, its occupant), or another vehicle's path is in the way (SEPARATION)."""

    def report(held: float, blocker: Traffic | None) -> None:
        head = ctx.head()
        task = head.id if head is not None else ""
        who = taken_by(ctx, name)
        if who is not None:
            ctx.log.warn(tag, f"{name} still taken by {who.name} after {held:.0f} s: holding beside it, "
                              "asked the GCS for another pad or a later slot")
            ctx.log.event("pad_blocked", pad=name, blocker=who.name, held=round(held, 1), task=task)
            ctx.uplink.blocked(task, who.sysid, ground, held, HoldReason.PAD_OCCUPIED, name)
            return
        shown = blocker.name if blocker is not None else "another vehicle"
        ctx.log.warn(tag, f"Separation: {shown} still in the way to {name} after {held:.0f} s; "
                          "holding, asked the GCS to resolve it")
        ctx.log.event("separation_escalated", blocker=shown, goal=list(ground), held=round(held, 1))
        ctx.uplink.blocked(task, blocker.sysid if blocker is not None else 0, ground, held)

    return report


def _by(who: Traffic | None) -> str:
    return f" by {who.name}" if who is not None else ""


def emergency_pad(ctx: AgentContext) -> tuple[str | None, bool]:
    """Where an emergency goes when its pad is taken or out of reach, and whether it may hold
    beside that pad while it is taken: the nearest free pad it reaches; else (None) its
    parking station, if it reaches it; else — it reaches neither — the nearest pad it does
    reach, to hold beside until it is free (hovering there costs far less than a flight it
    cannot finish); reaching no pad at all, the nearest free one all the same, its best
    chance (the battery's failsafe lands it short if it must).

    One detour only: a pad it chose itself that is taken when it gets there sends it to its
    parking station (if it reaches it), not on to yet another pad — pads far apart would have
    it fly from one taken pad to another until the battery gives out. "Its parking station"
    in an emergency is the nearer landing spot of `emergency_spot`: beside the pad it wanted,
    when that is nearer than the station."""
    station_in_reach = reaches(ctx, emergency_spot(ctx, ctx.charging_pad()[0])[1])
    if ctx.pad_choice and taken_by(ctx, ctx.pad_choice) is not None and station_in_reach:
        return None, False
    other = nearest_free_pad(ctx)
    if other is not None or station_in_reach:
        return other, False
    pos = ctx.position
    near = [n for n, p in ctx.world.charging_pads.items() if reaches(ctx, p)]
    found = nearest_pad(ctx.world, pos, near) if pos is not None and near else None
    if found is not None:
        return found[0], True
    return nearest_free_pad(ctx, within_reach=False), False


# ---------------------------------------------------------------- the parking station


async def land_at_station(ctx: AgentContext, tag: str) -> None:
    """Fly to the parking station (at the take-off altitude over it) and land there."""
    name, station = ctx.parking_station()
    pos = ctx.position
    near = ctx.planner.thresholds.near_pad
    if not (pos is not None and not ctx.autopilot.in_air and abs(pos[0] - station[0]) <= near
            and abs(pos[1] - station[1]) <= near):
        await ensure_airborne(ctx, tag)
        alt = ctx.planner.thresholds.takeoff_altitude
        await fly_to(ctx, tag, (station[0], station[1], station[2] + alt), near / 2, "Moving to station",
                     horizontal=True)
    await land_here(ctx, tag)
    ctx.log.event("at_station", station=name, position=list(ctx.position or station))


async def rest_at_station(ctx: AgentContext, tag: str, name: str) -> None:
    """Idle with the pads shared in time: land at the parking station and rest there (no
    pad taken for idle time, AgentContext.resting); from a pad, once charged full. A station
    the battery does not reach with the reserve left (`rest_spot`) is no place to rest: the
    ground beside the nearest pad is."""
    station, spot = rest_spot(ctx)
    left = ctx.pad_under()
    ctx.log.info(tag, f"Idle: leaving {left} for {station}, the pad is for booked recharges" if left
                 else f"Idle: resting at {station} (pads are booked by the planner)")
    ctx.log.event("rest_at_station", station=station, pad=left or name, battery=ctx.battery)
    if station == ctx.parking_station()[0]:
        await land_at_station(ctx, tag)
    else:
        await land_beside(ctx, tag, spot, ctx.world.charging_pads.get(station.removeprefix("beside ")))


def rest_spot(ctx: AgentContext) -> tuple[str, Vec3]:
    """Where an idle vehicle rests with the pads shared: its parking station, when the flight
    there leaves the reserve; else the nearer of that station and the ground beside the pad
    nearest to it (`emergency_spot`). Why: along a line the stations are at the vehicles' own
    pads, and an idle vehicle may be far from its own — seen in long_inspection, drones at
    37-41 % flew 300-500 m towards their stations and PX4's critical-battery failsafe landed
    them in the field."""
    name, station = ctx.parking_station()
    pos, battery = ctx.position, ctx.battery
    if pos is None or battery is None:
        return name, station
    if battery - trip_to_pad(ctx.planner.energy, pos, station) >= ctx.planner.energy.reserve:
        return name, station
    found = nearest_pad(ctx.world, pos)
    return emergency_spot(ctx, found[0]) if found is not None else (name, station)


def emergency_spot(ctx: AgentContext, name: str) -> tuple[str, Vec3]:
    """Where an emergency with no pad free lands to wait, not charging: the nearest of its
    parking station, the ground beside pad `name` and the ground beside the pad nearest to
    the vehicle, each beside spot at the pad's waiting point (out of the clearance of
    anything on the pad, `wait_distance`). Why beside a pad: the stations are at the
    vehicles' own pads, and along a line a vehicle may be far from its own; seen in
    long_inspection, a drone at 17 % flew 350 m to its station, and back when the pad it had
    left came free, until PX4's critical-battery failsafe landed it in the field. Why the
    nearest pad too: `name` is the pad it waited for, which may be far from the pad it
    turned to (seen: a drone at pad 1 flew 525 m towards pad 2 to land beside it)."""
    station_name, station = ctx.parking_station()
    pos = ctx.position
    if pos is None:
        return station_name, station
    spots = [(station_name, station)]
    found = nearest_pad(ctx.world, pos)
    for pad_name in dict.fromkeys([name] + ([found[0]] if found is not None else [])):
        pad = ctx.world.charging_pads.get(pad_name)
        if pad is not None:
            spots.append((f"beside {pad_name}", beside_spot(ctx, pad)))
    # The station wins a tie: it is the vehicle's own landing spot.
    return min(spots, key=lambda s: horizontal_distance(pos, s[1]))


def beside_spot(ctx: AgentContext, pad: Vec3) -> Vec3:
    """A ground spot beside `pad` to land at and wait: `wait_distance` from it on the side
    the vehicle comes from (below the waiting point), else — that spot taken in the picture
    (a vehicle standing there, landing or holding over it, acw.separation.spot_taken) — the
    first free one turning round the pad by BESIDE_STEP, then as many again twice as far.
    All taken: the first, whose descent is then asked for like any other (`land_beside`).
    Why: every vehicle coming from one side has the same waiting point; seen in
    long_inspection, two drones landed beside a pad 0.24 m apart."""
    first = waiting_point(ctx, pad)
    base = math.atan2(first[1] - pad[1], first[0] - pad[0])
    others = ctx.known_others()
    d = wait_distance(ctx)
    for ring in (1, 2):
        for k in range(BESIDE_SPOTS):
            turn = (k + 1) // 2 * BESIDE_STEP * (1 if k % 2 else -1)
            spot = (pad[0] + ring * d * math.cos(base + turn), pad[1] + ring * d * math.sin(base + turn), pad[2])
            if spot_taken(spot, others, ctx.planner.flight.clearance, _low(ctx)) is None:
                return spot
    return (first[0], first[1], pad[2])


async def land_beside(ctx: AgentContext, tag: str, spot: Vec3, pad: Vec3 | None = None) -> None:
    """Fly to the ground spot `spot` (at the hover height over it) and land there, the
    descent asked for as onto a pad (`claim_descent`); taken meanwhile, the next free spot
    beside `pad` (`beside_spot`), and after BESIDE_SPOTS tries a hold over the last one until
    its column is clear (escalated as every hold). Landed within `pad_wait_distance` of it
    already, it stays: a take-off to move a few metres is a climb into the column other
    vehicles hold in beside the pad (seen: a drone parked beside a pad in an emergency took
    off again when a new queue came, was held under a vehicle waiting above it for 230 s and
    reached the critical battery level in the air)."""
    near = ctx.planner.thresholds.near_waypoint / 2
    pos = ctx.position
    if pos is not None and not ctx.autopilot.in_air and horizontal_distance(pos, spot) <= ctx.planner.pad_wait_distance:
        await land_here(ctx, tag)  # disarmed, if it is not yet
        return
    for attempt in range(BESIDE_SPOTS + 1):
        pos = ctx.position
        if pos is None or not ctx.autopilot.in_air or horizontal_distance(pos, spot) > near:
            await ensure_airborne(ctx, tag)
            await fly_to(ctx, tag, (spot[0], spot[1], hover_height(ctx, spot)), near, "Moving beside the pad")
        if attempt == BESIDE_SPOTS or pad is None:
            await clear_to_fly(ctx, tag, [spot])  # holds, escalating, until the column is clear
            break
        if await claim_descent(ctx, tag, "the ground beside the pad", spot):
            break
        spot = beside_spot(ctx, pad)
    await land_here(ctx, tag)


async def park(ctx: AgentContext, tag: str, name: str, who: Traffic | None, state: str) -> None:
    """The pad is taken and the vehicle will not hold for it (idle; an emergency with no pad
    free): land at the parking station (an emergency: or beside a pad, the nearest,
    `emergency_spot`; idle, beside the nearest pad when the station is out of reach,
    `rest_spot`) — safe, not charging — and wait there (`wait_parked`). An emergency reports
    it to the GCS at once (ACW_BLOCKED, NO_FREE_PAD)."""
    emergency = purpose(ctx) == EMERGENCY
    station, spot = emergency_spot(ctx, name) if emergency else rest_spot(ctx)
    where = station if station.startswith("beside ") else f"at {station}"
    if emergency:
        ctx.log.warn(tag, f"{name} is {state} and no pad is free within reach: landing {where} (not charging)")
    else:
        ctx.log.info(tag, f"{name} is {state}: landing {where} until it is free")
    ctx.log.event("parked", station=station, pad=name, blocker=who.name if who else "", emergency=emergency)
    if station == ctx.parking_station()[0]:
        await land_at_station(ctx, tag)
    else:
        await land_beside(ctx, tag, spot, ctx.world.charging_pads.get(station.removeprefix("beside ")))
    ctx.parked_for_pad = name
    if emergency:
        _report_parked(ctx, name, who.sysid if who else 0, 0.0)


def _report_parked(ctx: AgentContext, name: str, blocker: int, held: float) -> None:
    here = ctx.position or ctx.parking_station()[1]
    ctx.uplink.blocked("", blocker, here, held, HoldReason.NO_FREE_PAD, name)


async def wait_on_ground(ctx: AgentContext, tag: str, name: str) -> None:
    """A planner Recharge on a pad another vehicle stands on, this one still on the ground:
    wait there — landed, nothing drained, as the planner's replay counts it — until a recent
    picture shows the pad free, the pad to land on changes (a new queue) or the purpose does
    (a battery emergency). Reported to the GCS (ACW_BLOCKED, PAD_OCCUPIED) every max_hold."""
    start = ctx.clock.now()
    report_at = start + ctx.planner.flight.max_hold
    who = taken_by(ctx, name)
    ctx.log.info(tag, f"{name} taken{_by(who)}: waiting on the ground until it is free")
    ctx.log.event("pad_wait_ground", pad=name, blocker=who.name if who else "")
    while not ctx.autopilot.in_air and ctx.charging_pad()[0] == name and purpose(ctx) == RECHARGE:
        now = ctx.clock.now()
        fresh = ctx.gcs_connected and ctx.picture.at is not None and now - ctx.picture.at <= TRAFFIC_STALE
        who = taken_by(ctx, name)
        if fresh and who is None:
            ctx.log.info(tag, f"{name} is free: flying there")
            return
        if now >= report_at and who is not None:
            report_at = now + ctx.planner.flight.max_hold
            head = ctx.head()
            ctx.log.event("pad_blocked", pad=name, blocker=who.name, held=round(now - start, 1),
                          task=head.id if head is not None else "")
            ctx.uplink.blocked(head.id if head is not None else "", who.sysid, ctx.world.charging_pads[name],
                               now - start, HoldReason.PAD_OCCUPIED, name)
        await ctx.clock.sleep(PARKED_POLL)


async def wait_parked(ctx: AgentContext, tag: str) -> None:
    """Landed at the parking station for want of a pad: wait until a pad is free in a recent
    picture (idle: its own; an emergency: any it reaches — it becomes the pad chosen) or a new
    queue comes (the planner's pad). An emergency repeats its report every max_hold meanwhile."""
    start = ctx.clock.now()
    report_at = start + ctx.planner.flight.max_hold
    wanted = ctx.parked_for_pad
    while ctx.parked_for_pad and not ctx.autopilot.in_air:
        now = ctx.clock.now()
        emergency = purpose(ctx) == EMERGENCY
        # Only a recent picture can show a pad freed: without a GCS the last one stands.
        if ctx.gcs_connected and ctx.picture.at is not None and now - ctx.picture.at <= TRAFFIC_STALE:
            free = nearest_free_pad(ctx) if emergency else (wanted if taken_by(ctx, wanted) is None else None)
            if free is not None:
                ctx.log.info(tag, f"{free} is free: flying there")
                ctx.log.event("unparked", pad=free, waited=round(now - start, 1))
                if emergency and free != ctx.charging_pad()[0]:
                    ctx.pad_choice, ctx.pad_refused, ctx.pad_hold = free, wanted, ""
                ctx.parked_for_pad = ""
                return
        if emergency and now >= report_at:
            report_at = now + ctx.planner.flight.max_hold
            who = taken_by(ctx, wanted)
            _report_parked(ctx, wanted, who.sysid if who is not None else 0, now - start)
        await ctx.clock.sleep(PARKED_POLL)
