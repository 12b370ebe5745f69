"""What the BT nodes need from an autopilot, and the flight moves they share.

The thesis fakes its "go to" controllers with UAL's GoToWaypoint (§4.4); here the moves are
PX4 actions through MAVSDK (onboard.autopilot). Legs are flown altitude-layered when the
planner config has a `flight:` section (docs/companion.md, "Flight scheme"): climb or
descend vertically to this vehicle's own transit layer, cruise there, then descend or climb
vertically onto the target — so two vehicles' horizontal legs never share a height.

Layers cannot separate the vertical parts of legs, so each part waits until it is clear of
the other vehicles' paths (docs/companion.md, "Separation"; acw.separation): before a climb
or descent the vehicle holds where it is, and a vehicle cruising at its own layer (where
holding is always safe) also stops mid-leg when another's path comes to cross its own.
Every set-point is announced to the GCS (ACW_INTENT), which relays them to the others.

Nodes see only `AutopilotPort` (onboard.ports), so tests can swap in a kinematic fake. A failed move
raises FlightError, which nodes turn into a BT FAILURE and a report — never a crash.
"""

from __future__ import annotations

import asyncio
import math
from collections.abc import Callable

from acw.geometry import Vec3, distance, horizontal_distance
from acw.separation import Traffic, first_blocker
from onboard.context import AgentContext
from onboard.ports import FlightError


async def wait_until(
    ctx: AgentContext, cond: Callable[[], bool], timeout: float, what: str, poll: float = 0.2
) -> None:
    """Wait (sim seconds) until cond() holds; FlightError on time-out or failsafe."""
    deadline = ctx.clock.now() + timeout
    while not cond():
        ap = ctx.autopilot
        if ctx.vehicle_failsafe():
            raise FlightError(f"{what}: vehicle failsafe ({ctx.vehicle_failsafe()})")
        if not ap.connected:
            raise FlightError(f"{what}: autopilot lost")
        if ctx.clock.now() > deadline:
            raise FlightError(f"{what}: timed out after {timeout:.0f} s")
        await asyncio.sleep(max(0.01, ctx.clock.wall(poll)))


def not_in_failsafe(ctx: AgentContext, what: str) -> None:
    """Before every command: while the vehicle's own failsafe owns it (PX4 landing it on a
    critical battery, RTL…) nothing is sent — no land, disarm, hold or goto — even by a node
    the tree no longer ticks; FlightError instead."""
    reason = ctx.vehicle_failsafe()
    if reason:
        raise FlightError(f"{what}: vehicle failsafe ({reason}), not fighting it")


async def retry_pause(ctx: AgentContext) -> None:
    """After a failed flight, wait a little before commanding again (still preemptible)."""
    wait = ctx.flight_retry_at - ctx.clock.now()
    if wait > 0:
        await ctx.clock.sleep(wait)


# A leg's intermediate point (top of the climb, end of the cruise) is reached within this.
LEG_TOLERANCE = 0.3


def transit_path(layer: float | None, direct_within: float, a: Vec3 | None, b: Vec3) -> list[Vec3]:
    """The set-points of a leg a → b, the last one b: straight (no layer, a short hop) or
    up/down to the layer over a, across at the layer, then down/up onto b. Points already
    reached (a vehicle cruising at its layer) are left out."""
    if layer is None or a is None or horizontal_distance(a, b) <= direct_within:
        return [b]
    points: list[Vec3] = [(a[0], a[1], layer), (b[0], b[1], layer), b]
    while len(points) > 1 and distance(a, points[0]) <= LEG_TOLERANCE:
        points.pop(0)
    return points


def announce(ctx: AgentContext, point: Vec3) -> None:
    """Tell the GCS where this vehicle is going (ACW_INTENT), so the others can keep clear."""
    ctx.setpoint = point
    ctx.uplink.intent(point, ctx.holding)


async def command(ctx: AgentContext, point: Vec3) -> None:
    """Send a set-point and announce it."""
    not_in_failsafe(ctx, "goto")
    await ctx.autopilot.goto(point)
    announce(ctx, point)


# Vertical moves within this many metres (horizontally) of a pad or parking station are not
# held: vehicles take off and land there on spots of their own (one pad per vehicle,
# docs/design.md §4), and a hold over a shared spot could only deadlock two vehicles stacked above it.
PAD_ZONE = 2.0


def _at_pad(ctx: AgentContext, a: Vec3, b: Vec3) -> bool:
    spots = list(ctx.world.charging_pads.values()) + list(ctx.world.parking_stations.values())
    return any(horizontal_distance(a, s) <= PAD_ZONE and horizontal_distance(b, s) <= PAD_ZONE for s in spots)


def parts_to_check(pos: Vec3, legs: list[Vec3]) -> list[tuple[Vec3, Vec3]]:
    """The parts of the rest of a leg that must be clear before flying its first part.

    A climb or descent is judged alone. A cruise is judged with what follows it — the
    descent at its end — so a vehicle never arrives over a spot it cannot go down to: it
    waits at its layer where it is, out of the way of whoever must leave that spot."""
    parts: list[tuple[Vec3, Vec3]] = []
    prev = pos
    for k, point in enumerate(legs):
        if k == 0 and _level(pos, point):
            prev = (pos[0], pos[1], point[2])  # a cruise is level: judge it at its height
        parts.append((prev, point))
        if k == 0 and not _level(pos, point):
            break
        prev = point
    return parts


def blocker(ctx: AgentContext, legs: list[Vec3]) -> Traffic | None:
    """The other vehicle whose path comes too close to the rest of this leg, if any."""
    pos, f = ctx.autopilot.position, ctx.planner.flight
    if pos is None or f.max_hold <= 0 or not legs:
        return None
    others = ctx.others()
    if not others:
        return None
    for a, b in parts_to_check(pos, legs):
        if _at_pad(ctx, a, b):
            continue
        other = first_blocker(a, b, others, f.clearance)
        if other is not None:
            return other
    return None


async def hold_until_clear(ctx: AgentContext, tag: str, legs: list[Vec3]) -> tuple[float, bool]:
    """Hold where the vehicle is while another vehicle's path crosses the rest of the leg.

    Returns (sim seconds held, whether it gave up after `max_hold` — two vehicles each in
    the other's way, which a hold cannot solve, must not wait for ever)."""
    other = blocker(ctx, legs)
    if other is None:
        return 0.0, False
    ap, f = ctx.autopilot, ctx.planner.flight
    start = ctx.clock.now()
    ctx.holding = True
    ctx.log.info(tag, f"Holding for separation: {other.name} in the way to {_fmt(legs[-1])}")
    ctx.log.event("separation_hold", blocker=other.name, goal=list(legs[-1]))
    gave_up = False
    try:
        if ap.position is not None:
            await command(ctx, ap.position)
        while other is not None:
            await asyncio.sleep(max(0.01, ctx.clock.wall(0.2)))
            not_in_failsafe(ctx, "separation hold")
            if not ap.connected:
                raise FlightError("autopilot lost")
            if ctx.clock.now() - start > f.max_hold:
                ctx.log.warn(tag, f"Separation: {other.name} still in the way after {f.max_hold:.0f} s; going on")
                gave_up = True
                break
            other = blocker(ctx, legs)
    finally:
        ctx.holding = False
    held = ctx.clock.now() - start
    ctx.log.event("separation_clear", held=round(held, 1), gave_up=gave_up)
    return held, gave_up


def _level(a: Vec3 | None, b: Vec3) -> bool:
    """A move that stays at one height: a cruise, where holding mid-way is safe."""
    return a is not None and abs(a[2] - b[2]) < LEG_TOLERANCE


def travel_timeout(ctx: AgentContext, a: Vec3 | None, b: Vec3) -> float:
    """A generous bound on a flight a → b: twice the model's time (layered legs included,
    acw.energy) plus 30 s."""
    if a is None:
        return 120.0
    return 2.0 * ctx.planner.energy.flight_time(a, b) + 30.0


async def ensure_airborne(ctx: AgentContext, tag: str) -> None:
    """Arm and take off to the take-off altitude if the vehicle is on the ground."""
    ap = ctx.autopilot
    if ap.in_air:
        return
    await retry_pause(ctx)
    ctx.log.info(tag, "Calling take_off")
    ctx.landed_on_pad = ""  # leaving the pad: nearness is judged from the position again
    alt = ctx.planner.thresholds.takeoff_altitude
    ground = ap.position[2] if ap.position else 0.0
    not_in_failsafe(ctx, "take-off")
    if ap.position is not None:
        announce(ctx, (ap.position[0], ap.position[1], ground + alt))
    await ap.takeoff(alt)
    await wait_until(ctx, lambda: ap.in_air and ap.position is not None and ap.position[2] >= ground + alt - 0.5,
                     60.0, "take-off")


async def fly_to(
    ctx: AgentContext,
    tag: str,
    target: Callable[[], Vec3] | Vec3,
    tolerance: float,
    line: str,
    *,
    horizontal: bool = False,
    retarget: float = 0.5,
) -> None:
    """Take off if needed, then fly to `target` (through this vehicle's layer, see
    transit_path) until within `tolerance` metres.

    `target` may be a function (a moving human): the leg is re-planned from where the vehicle
    is when the target moves by more than `retarget` metres.
    """
    ap = ctx.autopilot
    get = target if callable(target) else (lambda: target)  # type: ignore[assignment]
    await retry_pause(ctx)
    await ensure_airborne(ctx, tag)
    ctx.log.info(tag, line)
    layer, direct = ctx.transit_altitude, ctx.planner.flight.direct_within
    goal = get()
    deadline = ctx.clock.now() + travel_timeout(ctx, ap.position, goal)
    measure = horizontal_distance if horizontal else distance
    forced = False  # this part of the leg was started after giving up a hold: no more holds

    async def start_part(legs: list[Vec3]) -> None:
        """Hold until the rest of the leg is clear, then fly its first part (the deadline
        moves with holds)."""
        nonlocal deadline, forced
        held, forced = await hold_until_clear(ctx, tag, legs)
        deadline += held
        await command(ctx, legs[0])

    legs = transit_path(layer, direct, ap.position, goal)
    await start_part(legs)
    while True:
        pos = ap.position
        if pos is not None and measure(pos, goal) <= tolerance:
            return
        not_in_failsafe(ctx, "flight")
        if not ap.connected:
            raise FlightError("autopilot lost")
        if ctx.clock.now() > deadline:
            raise FlightError(f"did not reach {_fmt(goal)} in time")
        if not ap.in_air and not ap.armed:
            # Landed under us (a goto accepted in the last metre of a preempted landing, then
            # PX4's auto-disarm): take off again rather than wait for the time-out.
            await ensure_airborne(ctx, tag)
            legs = transit_path(layer, direct, ap.position, goal)
            deadline = ctx.clock.now() + travel_timeout(ctx, ap.position, goal)
            await start_part(legs)
            continue
        if len(legs) > 1 and pos is not None and distance(pos, legs[0]) <= LEG_TOLERANCE:
            legs.pop(0)
            await start_part(legs)
        elif not forced and _level(pos, legs[0]) and blocker(ctx, legs) is not None:
            await start_part(legs)  # stop mid-cruise until the crossing path has passed
        new = get()
        if distance(new, goal) > retarget:
            goal = new
            legs = transit_path(layer, direct, ap.position, goal)
            deadline = ctx.clock.now() + travel_timeout(ctx, ap.position, goal)
            await start_part(legs)
        await asyncio.sleep(max(0.01, ctx.clock.wall(0.2)))


async def land_here(ctx: AgentContext, tag: str) -> None:
    """Land where the vehicle is and disarm (the stub charges only landed and disarmed).

    Neither the land nor the disarm is sent while the vehicle's own failsafe owns it: a
    failsafe that begins during the descent ends this with FlightError, not a disarm."""
    ap = ctx.autopilot
    if ap.in_air:
        not_in_failsafe(ctx, "land")
        ctx.log.info(tag, "Calling land")
        if ap.position is not None:
            announce(ctx, (ap.position[0], ap.position[1], 0.0))
        await ap.land()
        await wait_until(ctx, lambda: not ap.in_air, 90.0, "landing")
    if ap.armed:
        not_in_failsafe(ctx, "disarm")
        try:
            await ap.disarm()
        except FlightError:
            pass  # PX4 disarms by itself shortly after landing
        await wait_until(ctx, lambda: not ap.armed, 30.0, "disarm")


def _fmt(p: Vec3) -> str:
    return "(" + ", ".join(f"{c:.1f}" if math.isfinite(c) else "nan" for c in p) + ")"
