"""What the BT nodes need from an autopilot, and the flight moves they share.

The thesis fakes its "go to" controllers with UAL's GoToWaypoint (§4.4); here the moves are
PX4 actions through MAVSDK (onboard.autopilot). Legs are flown altitude-layered when the
planner config has a `flight:` section (docs/companion.md, "Flight scheme"): climb or
descend vertically to this vehicle's own transit layer, cruise there, then descend or climb
vertically onto the target — so two vehicles' horizontal legs never share a height.

Layers cannot separate the vertical parts of legs, so each part of a leg is flown only once
it is clear of the other vehicles' paths (docs/companion.md, "Separation"; acw.separation):
the vehicle asks for it (ACW_INTENT, requesting), waits until the GCS has relayed the
request to everyone (its echo in ACW_TRAFFIC) and flies it if that picture is still clear by
the right-of-way rules; else it holds where it is. A hold is never given up: after
`flight.max_hold` it is reported to the GCS (ACW_BLOCKED), which resolves it, and again every
`max_hold` while it lasts.

Nodes see only `AutopilotPort` (onboard.ports), so tests can swap in a kinematic fake. A failed move
raises FlightError, which nodes turn into a BT FAILURE and a report — never a crash.
"""

from __future__ import annotations

import asyncio
import math
from collections.abc import Callable

from acw.geometry import Vec3, distance, horizontal_distance
from acw.separation import Clearance, MoveState, Negotiation, Step, Traffic, first_blocker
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


def announce(ctx: AgentContext, point: Vec3, state: MoveState = MoveState.MOVING) -> int:
    """Tell the GCS where this vehicle is going and how (ACW_INTENT), so the others can keep
    clear; returns the announcement's seq (the GCS echoes it in ACW_TRAFFIC)."""
    ctx.setpoint, ctx.move_state = point, state
    ctx.intent_seq = (ctx.intent_seq + 1) & 0xFFFF
    ctx.uplink.intent(point, state, ctx.intent_seq, ctx.right_of_way_priority())
    return ctx.intent_seq


async def command(ctx: AgentContext, point: Vec3, state: MoveState = MoveState.MOVING) -> None:
    """Send a set-point and announce it."""
    not_in_failsafe(ctx, "goto")
    await ctx.autopilot.goto(point)
    announce(ctx, point, state)


# Vertical moves within this many metres (horizontally) of a pad or parking station are not
# held here: take-offs and the climbs out of them, and landings at a parking station (one per
# vehicle); a hold over a spot could only deadlock two vehicles stacked above it. Pads are
# shared, so a landing on a pad is judged by its own protocol (onboard.pads: wait beside the
# pad, never over it, and ask for the descent), which keeps every waiting vehicle out of the
# column a vehicle climbs out of.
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


def checked_parts(ctx: AgentContext, legs: list[Vec3]) -> list[tuple[Vec3, Vec3]]:
    """The parts of the rest of a leg separation judges (none for moves on a pad's own spot)."""
    pos = ctx.autopilot.position
    if pos is None or not legs:
        return []
    return [(a, b) for a, b in parts_to_check(pos, legs) if not _at_pad(ctx, a, b)]


def blocker(ctx: AgentContext, legs: list[Vec3], others: list[Traffic] | None = None) -> Traffic | None:
    """The other vehicle whose path comes too close to the rest of this leg in the last
    picture (or in `others`), if any."""
    others = ctx.others() if others is None else others
    return _first_in_the_way(checked_parts(ctx, legs), others, ctx.planner.flight.clearance)


def _first_in_the_way(parts: list[tuple[Vec3, Vec3]], others: list[Traffic], clearance: Clearance) -> Traffic | None:
    for a, b in parts:
        other = first_blocker(a, b, others, clearance)
        if other is not None:
            return other
    return None


# Sim seconds between repeats of an unanswered request (the GCS echoes at once; a lost
# ACW_INTENT or ACW_TRAFFIC is repaired by the repeat).
REQUEST_REPEAT = 1.0
# Wall seconds, at most, between looks at the picture while holding or asking (0.2 sim s
# when that is shorter).
POLL = 0.05


def _guard(ctx: AgentContext, what: str) -> None:
    not_in_failsafe(ctx, what)
    if not ctx.autopilot.connected:
        raise FlightError(f"{what}: autopilot lost")


# What a hold that lasts reports: (sim seconds held, the vehicle in the way or None).
Escalation = Callable[[float, Traffic | None], None]


async def clear_to_fly(ctx: AgentContext, tag: str, legs: list[Vec3], *,
                       parts: Callable[[], list[tuple[Vec3, Vec3]]] | None = None,
                       escalate: Escalation | None = None,
                       stop: Callable[[Step, Traffic | None], bool] | None = None,
                       holding_for: str = "separation") -> float | None:
    """Return once the first part of the leg may be flown (the caller flies it); the sim
    seconds it held. The rules are acw.separation's (`judge`, driven by a `Negotiation`);
    this is the protocol around them:

    - the way is visibly taken in the last picture: hold where it is (HOLDING);
    - else ask (REQUESTING, a new seq; repeated every REQUEST_REPEAT until echoed) and judge
      the whole picture that echoes that seq: go, keep asking, or withdraw and hold;
    - holding or asking longer than `flight.max_hold`: report it (ACW_BLOCKED, acknowledged)
      and keep holding — the GCS resolves it; again every max_hold.

    Without a GCS (never heard, or lost) nobody relays and nobody can confirm: the move is
    flown when the last picture, however old, shows its way clear — on the layers alone if
    there never was one, as the thesis's drones fly home (docs/companion.md).

    Landing on a shared pad (onboard.pads) uses the same protocol with its own `parts` (the
    segments to judge, read at every look; default `checked_parts`, which leaves out vertical
    moves at pads and stations), its own report (`escalate`) and `stop`: asked at every look
    that does not clear the move, with the step and the vehicle in the way; True ends the
    wait without the move — None is returned, the vehicle holding where it is, no request up.
    `holding_for` names what the hold is for in its console line."""
    f, ap = ctx.planner.flight, ctx.autopilot
    start = ctx.clock.now()
    escalate_at = start + f.max_hold
    talk = Negotiation(f.clearance, ctx.right_of_way_priority(), ctx.sysid)
    asked_at = 0.0
    hold_logged = False
    while True:
        _guard(ctx, "separation")
        judged = parts() if parts is not None else checked_parts(ctx, legs)
        if not judged:
            break
        now = ctx.clock.now()
        if ctx.gcs_connected:
            step = talk.look(judged, ctx.others(), ctx.picture.echo, ctx.picture.rounds)
        else:
            # No GCS: nothing can confirm a move, and nothing says the others have gone: the
            # last picture stands, however old. Fly when it shows the way clear, else hold —
            # never go on into it (the battery failsafe lands the vehicle if no GCS returns).
            talk.asked_seq = None
            talk.blocker = _first_in_the_way(judged, ctx.last_known_others(), f.clearance)
            step = Step.GO if talk.blocker is None else Step.HOLD
        if step is Step.GO:
            break
        if stop is not None and stop(step, talk.blocker if step is Step.HOLD else None):
            if talk.asked_seq is not None or ctx.move_state is not MoveState.HOLDING:
                if ap.position is not None:
                    await command(ctx, ap.position, MoveState.HOLDING)  # withdraws a request that is up
            return None
        if step is Step.ASK:
            if ap.position is not None and ctx.setpoint is not None and distance(ap.position, ctx.setpoint) > LEG_TOLERANCE:
                await command(ctx, ap.position, MoveState.HOLDING)  # at rest before asking
            talk.asked(announce(ctx, legs[0], MoveState.REQUESTING), ctx.picture.rounds)
            asked_at = now
        elif step is Step.HOLD:
            if ctx.move_state is not MoveState.HOLDING and ap.position is not None:
                await command(ctx, ap.position, MoveState.HOLDING)
            if not hold_logged and talk.blocker is not None:
                hold_logged = True
                ctx.log.info(tag, f"Holding for {holding_for}: {talk.blocker.name} in the way to {_fmt(legs[-1])}")
                ctx.log.event("separation_hold", blocker=talk.blocker.name, goal=list(legs[-1]))
        elif talk.asked_seq is not None and now - asked_at >= REQUEST_REPEAT:
            asked_at = now
            ctx.uplink.intent(legs[0], MoveState.REQUESTING, talk.asked_seq, ctx.right_of_way_priority())
        if now >= escalate_at:
            escalate_at = now + f.max_hold
            if escalate is not None:
                escalate(now - start, talk.blocker)
            else:
                _escalate(ctx, tag, legs, talk.blocker, now - start)
        await asyncio.sleep(max(0.005, min(POLL, ctx.clock.wall(0.2))))
    held = ctx.clock.now() - start
    if hold_logged:
        ctx.log.event("separation_clear", held=round(held, 1), escalated=held >= f.max_hold)
    return held


def _escalate(ctx: AgentContext, tag: str, legs: list[Vec3], why: Traffic | None, held: float) -> None:
    """A hold that lasts: tell the GCS who blocks what, and keep holding (never go on)."""
    head = ctx.head()
    name = why.name if why is not None else "another vehicle"
    ctx.log.warn(tag, f"Separation: {name} still in the way to {_fmt(legs[-1])} after {held:.0f} s; "
                      "holding, asked the GCS to resolve it")
    ctx.log.event("separation_escalated", blocker=name, goal=list(legs[-1]), held=round(held, 1))
    ctx.uplink.blocked(head.id if head is not None else "", why.sysid if why is not None else 0, legs[-1], held)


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
    if ctx.battery_enough:
        ctx.forget_pad_choice()  # an emergency's own pad was its pad until it leaves it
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

    async def start_part(legs: list[Vec3]) -> None:
        """Wait until the rest of the leg is clear, then fly its first part (the deadline
        moves with holds)."""
        nonlocal deadline
        deadline += await clear_to_fly(ctx, tag, legs) or 0.0  # no `stop`: never None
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
