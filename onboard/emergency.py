"""The emergency protocol, checked every tick (thesis §3.2, §3.3, §4.3.1, Code 4.8 steps 10.1-10.2).

- Battery: with the shared energy model (acw.energy, the planner's very numbers), can the ACW
  finish its current task and still reach its pad with the reserve? If not: flag false, tell
  the GCS, empty the queue — the tree then flies to the pad (the halt comes from `Idle`, not
  from `IsBatteryEnough`, as §5.1 notes), a free one if that is taken (onboard.pads). Flag
  true again once charged to the planner's recharge target.
- Planner beacon silent for `timing.beacon_timeout`: empty the queue (recharge meanwhile);
  the GCS heard again → rejoin (the link callback sets gcs_connected) and take the new queue.
- The vehicle's own failsafe (PX4 RTL/LAND on critical battery, an empty battery, a lost
  autopilot) is reported and left alone: the tree stops commanding until it is over.
"""

from __future__ import annotations

from acw.energy import battery_enough, estimate, nearest_pad, trip_to_pad
from onboard.context import AgentContext


def required_energy(ctx: AgentContext) -> float:
    """What the current task plus the trip to the pad and the reserve need (for the report)."""
    pos, model, world = ctx.position, ctx.planner.energy, ctx.world
    if pos is None:
        return 0.0
    head, here, held, need = ctx.head(), pos, ctx.held_tool, 0.0
    if head is not None and head.type.value != "recharge":
        est = estimate(model, head, here, world, holding=held, battery=ctx.battery or 0.0, humans=ctx.humans)
        need, here, held = est.energy, est.end, est.holding
    found = nearest_pad(world, here, ctx.free_pads())
    payload = world.tools[held].mass if held in world.tools else 0.0
    trip = trip_to_pad(model, here, found[1], payload) if found else 0.0
    return need + trip + model.reserve


def check_battery(ctx: AgentContext) -> None:
    b, pos = ctx.battery, ctx.position
    if b is None or pos is None:
        return
    head = ctx.head()
    if ctx.battery_enough:
        # Holding beside a taken pad, a Recharge is no longer a flight that ends on a charge:
        # the battery must keep the trip down and the reserve, as with no task at all — below
        # that the emergency flight goes to a free pad or the parking station (onboard.pads).
        judged = None if ctx.waiting_for_pad else head
        ok = battery_enough(ctx.planner.energy, judged, pos, b, ctx.world, holding=ctx.held_tool,
                            free_pads=ctx.free_pads(), humans=ctx.humans)
        if ok:
            return
        required = required_energy(ctx)
        ctx.battery_enough = False
        ctx.log.warn("isBatteryEnough", "Advertising that battery_enough_ = false")
        ctx.log.event("battery_enough", enough=False, battery=round(b, 4), required=round(required, 4),
                      task=head.id if head else "")
        ctx.uplink.battery_enough(False, head.id if head else "", b, required)
        ctx.empty_queue("battery")
    elif b >= ctx.planner.recharge_target and not ctx.autopilot.in_air:
        # Back only once on the ground (charged on the pad): a flag restored in the air, with
        # the battery just at the target, let the GCS resend a task this check refuses again
        # at once — a queue storm seen on PX4 SIH. Landed, the next refusal is a recharge away.
        ctx.battery_enough = True
        ctx.pad_refused = ""  # the emergency is over (the pad it chose stays its pad until it takes off)
        ctx.log.warn("isBatteryEnough", "Advertising that battery_enough_ = true")
        ctx.log.event("battery_enough", enough=True, battery=round(b, 4), required=0.0, task="")
        ctx.uplink.battery_enough(True, head.id if head else "", b, 0.0)


def check_planner_beacon(ctx: AgentContext) -> None:
    """Only once the planner has been heard: before that the ACW simply waits (Code 5.1)."""
    if ctx.last_planner_beacon is None or not ctx.gcs_connected:
        return
    silent = ctx.clock.now() - ctx.last_planner_beacon
    if silent > ctx.planner.timing.beacon_timeout:
        ctx.gcs_connected = False
        ctx.planner_was_lost = True
        ctx.log.warn("checkBeaconTimeout", "Beacon timeout. Disconnection detected. Emptying the task queue.")
        ctx.log.event("planner_lost", silent=round(silent, 2))
        ctx.empty_queue("planner_lost")


def planner_heard(ctx: AgentContext) -> None:
    """Link callback for every planner beacon."""
    ctx.last_planner_beacon = ctx.clock.now()
    if not ctx.gcs_connected:
        ctx.gcs_connected = True
        if not ctx.planner_was_lost:
            ctx.log.info("beaconCallback", "Planner connected")
            ctx.log.event("planner_found")
        else:
            ctx.log.info("beaconCallback", "Planner heard again: rejoining the mission")
            ctx.log.event("planner_rejoined")


def failsafe_reason(ap: object) -> str:
    """Why the vehicle is not the companion's to command now ("" if it is). Stable texts (no
    battery percentage), so one episode reads as one reason."""
    reason = str(getattr(ap, "failsafe", "") or "")
    battery = getattr(ap, "battery", None)
    if not reason and battery is not None and battery <= 0.0:
        reason = "battery empty"
    critical = getattr(ap, "critical_level", 0.0)
    if not reason and battery is not None and battery <= critical:
        # PX4 lands on critical battery: commanding anything now would fight it.
        reason = f"battery critical (at or below {critical:.0%})"
    link_failed = str(getattr(ap, "link_failed", "") or "")
    if not reason and link_failed:
        reason = f"autopilot link failed: {link_failed}"
    if not reason and not getattr(ap, "connected", False):
        reason = "autopilot lost"
    return reason


def check_failsafe(ctx: AgentContext) -> bool:
    """True while the vehicle's own failsafe (or a lost autopilot) rules: do not tick the tree.
    Reported once per episode (the first reason; a reason that changes within the episode —
    critical battery, then PX4's LAND mode — is the same episode), the queue emptied once."""
    ap = ctx.autopilot
    reason = failsafe_reason(ap)
    if reason:
        if not ctx.failsafe_reported:
            ctx.failsafe_reported = reason
            ctx.log.warn("Failsafe", f"The vehicle's own failsafe took over ({reason}): not fighting it")
            ctx.log.event("failsafe", reason=reason, battery=ap.battery, in_air=ap.in_air,
                          position=list(ap.position) if ap.position else None)
            head = ctx.head()
            if ctx.battery_enough:
                ctx.battery_enough = False
                ctx.uplink.battery_enough(False, head.id if head else "", ap.battery or 0.0, 1.0)
            ctx.empty_queue("failsafe")
        return True
    if ctx.failsafe_reported:
        ctx.log.info("Failsafe", "Failsafe over: the companion takes the vehicle back")
        ctx.log.event("failsafe_over")
        ctx.failsafe_reported = ""
    return False
