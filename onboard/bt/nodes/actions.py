"""Action nodes (thesis §4.3.2-4.3.4, §4.4).

"Go near" actions fly with PX4 actions (the thesis's UAL GoToWaypoint); the low-level
controllers the thesis fakes (take image, monitor, pick, drop, deliver) keep the vehicle
where it is for `timing.faked_controller` sim seconds (10 s) and then succeed. Console lines
are the thesis's (Codes 5.1-5.9).
"""

from __future__ import annotations

import asyncio

from acw.geometry import Vec3
from acw.tasks import TaskOutcome, TaskType
from onboard.bt.nodes.base import AsyncAction
from onboard.context import FULL_LEVEL, MAX_PAD_LANDINGS
from onboard.flight import command, fly_to, land_here, not_in_failsafe, wait_until
from onboard.pads import approach_pad, claim_pad, land_at_station, wait_parked
from onboard.ports import FlightError


def _controller_time(ctx) -> float:
    return ctx.planner.timing.faked_controller


class GoNearWP(AsyncAction):
    async def run(self) -> bool:
        ctx = self.ctx
        wp = ctx.next_waypoint()
        if wp is None:
            entry = ctx.head()
            if entry is not None and entry.type is TaskType.INSPECT:
                # A queue re-sent the task with only waypoints this drone has already imaged
                # (a GCS that restarted before it stored the last images): the task is done, say so — never
                # hover at the last one waiting for a waypoint that will not come.
                ctx.log.info(self.tag, "INSPECT TASK FINISHED (true): every assigned waypoint already imaged")
                ctx.finish_task(entry, TaskOutcome.SUCCESS)
            return False
        # The waypoint is re-read while flying: a new queue that keeps the task but hands this
        # waypoint to another drone re-targets the flight instead of flying on to it.
        target = lambda: self.ctx.next_waypoint() or wp  # noqa: E731
        await fly_to(self.ctx, self.tag, target, self.ctx.planner.thresholds.near_waypoint / 2, "Moving near WP...")
        return True


class GoNearHuman(AsyncAction):
    """Fly to the formation slot (monitor) or the hand-over point (deliver), following the human."""

    async def run(self) -> bool:
        if self.ctx.human_target() is None:
            return False

        def target() -> Vec3:
            got = self.ctx.human_target() or self.ctx.position
            assert got is not None  # flying: the autopilot reports a position
            return got

        await fly_to(self.ctx, self.tag, target, self.ctx.planner.thresholds.near_human_extra / 2,
                     "Moving near HT...")
        return True


class GoNearToolStation(AsyncAction):
    async def run(self) -> bool:
        p = self.ctx.tool_station_point()
        if p is None:
            return False
        await fly_to(self.ctx, self.tag, p, self.ctx.planner.thresholds.near_waypoint / 2, "Moving near Tool...")
        return True


class GoNearChargingPad(AsyncAction):
    """Fly over the pad once it is free (onboard.pads: beside it at the transit layer, wait
    there while another vehicle has it, then over it); Recharge then lands on it.

    After Recharge gave up on the pad (it touched down off the charging area MAX_PAD_LANDINGS
    times) the vehicle stays landed where it is: the node waits, RUNNING, without flying, until
    a new queue or another pad lets it try again — never a climb back in a loop. Landed at its
    parking station for want of a free pad, it waits there too (`onboard.pads.wait_parked`)."""

    TASK_NODE = False

    async def run(self) -> bool:
        ctx = self.ctx
        name, pad = ctx.charging_pad()
        if ctx.pad_given_up == name and not ctx.autopilot.in_air:
            ctx.log.warn(self.tag, f"Not trying {name} again: staying landed {ctx.off_pad(pad) or 0.0:.1f} m off it")
            await wait_until(ctx, lambda: ctx.pad_given_up != ctx.charging_pad()[0] or ctx.autopilot.in_air,
                             float("inf"), "pad given up", poll=1.0)
            return False  # tried again from the start (the pad, the vehicle's state) at the next tick
        if ctx.parked_for_pad and not ctx.autopilot.in_air:
            await wait_parked(ctx, self.tag)
            return False  # a pad is free, or a new queue: from the start at the next tick
        return await approach_pad(ctx, self.tag)


class TakeImage(AsyncAction):
    """Hover at the waypoint while the (faked) camera controller works; the last image ends the task.

    Every image is reported to the GCS at once (ACW_IMAGE_TAKEN), the last one before the
    task's result: the GCS stores the waypoint done, so that a halted, killed or recharging
    inspector's images are not taken again by whoever gets its waypoints next."""

    async def run(self) -> bool:
        ctx = self.ctx
        entry, wp = ctx.head(), ctx.next_waypoint()
        if entry is None or wp is None:
            return False
        ctx.log.info(self.tag, "Calling Lower-level controllers...")
        await ctx.clock.sleep(_controller_time(ctx))
        # A new queue may have come during the hover: the same task's entry (a replan keeps it,
        # as a new object) is the one this image belongs to and the one to finish.
        head = ctx.head()
        if head is not None and head is not entry and (head.id, head.type) == (entry.id, entry.type):
            entry = head
        ctx.visited.setdefault((entry.id, entry.type.value), []).append(wp)
        image = {"task": entry.id, "waypoint": list(wp), "position": list(ctx.position or wp), "t": ctx.clock.now()}
        ctx.images.append(image)
        ctx.log.event("image", **image)
        ctx.uplink.image_taken(entry.id, wp, ctx.position)
        if ctx.next_waypoint() is None:
            ctx.log.info(self.tag, "INSPECT TASK FINISHED (true)")
            ctx.finish_task(entry, TaskOutcome.SUCCESS)
        return True


class MonitorHumanTarget(AsyncAction):
    """Hold the formation slot around the human and follow the human; never ends (§5.1)."""

    async def run(self) -> bool:
        ctx = self.ctx
        ctx.log.info(self.tag, "Calling Lower-level controllers...")
        goal = None
        while True:
            target = ctx.human_target()
            if target is None:
                return False
            not_in_failsafe(ctx, "monitor")
            if goal is None or max(abs(a - b) for a, b in zip(goal, target)) > 0.3:
                goal = target
                await command(ctx, goal)
            await asyncio.sleep(max(0.01, ctx.clock.wall(0.5)))

    def on_halt(self) -> None:
        self.ctx.log.info(self.tag, "MONITOR TASK FINISHED (false)")


class PickTool(AsyncAction):
    async def run(self) -> bool:
        ctx = self.ctx
        entry = ctx.head()
        if entry is None or entry.type is not TaskType.DELIVER:
            return False
        ctx.log.info(self.tag, "Calling Lower-level controllers...")
        await ctx.clock.sleep(_controller_time(ctx))
        ctx.set_held_tool(entry.task.tool)
        ctx.log.event("tool_picked", tool=entry.task.tool, task=entry.id)
        ctx.log.info(self.tag, "PICK TOOL FINISHED")
        return True

    def on_halt(self) -> None:
        self.ctx.log.info(self.tag, "PICK TOOL FINISHED")


class DropTool(AsyncAction):
    """Leave the held tool at its station (not needed by the task, or a refused hand-over)."""

    TASK_NODE = False

    async def run(self) -> bool:
        ctx = self.ctx
        tool = ctx.held_tool
        if not tool:
            return True
        ctx.log.info(self.tag, "Calling Lower-level controllers...")
        await ctx.clock.sleep(_controller_time(ctx))
        ctx.set_held_tool("")
        ctx.log.event("tool_dropped", tool=tool)
        ctx.log.info(self.tag, "DROP TOOL FINISHED")
        return True


class DeliverTool(AsyncAction):
    """Ask the operator's permission through the GCS and wait; hand the tool over, or give up
    after `timing.delivery_permission_timeout` and keep the tool (DropToolTree returns it)."""

    async def run(self) -> bool:
        ctx = self.ctx
        entry = ctx.head()
        if entry is None or entry.type is not TaskType.DELIVER or ctx.held_tool != entry.task.tool:
            return False
        ctx.log.info(self.tag, "Calling Lower-level controllers")
        # A grant may come ahead of the request (the GCS's auto-permit, an early operator): keep it.
        ctx.log.info(self.tag, f"Asking the operator's permission to hand {entry.task.tool} to {entry.task.human}")
        ctx.log.event("permission_request", task=entry.id, tool=entry.task.tool, human=entry.task.human)
        ctx.uplink.permission_request(entry.id, entry.task.tool, entry.task.human)
        timeout = ctx.planner.timing.delivery_permission_timeout
        try:
            await wait_until(ctx, lambda: entry.id in ctx.permissions, timeout, "permission", poll=0.5)
        except FlightError as e:
            if ctx.vehicle_failsafe() or not ctx.autopilot.connected:
                raise
            ctx.log.warn(self.tag, f"No permission from the operator ({e}): returning the tool")
            ctx.log.info(self.tag, "DELIVER TOOL TASK FINISHED (false)")
            ctx.finish_task(entry, TaskOutcome.FAILURE, "permission timed out")
            return False
        if not ctx.permissions.get(entry.id):
            ctx.log.warn(self.tag, "The operator refused the hand-over: returning the tool")
            ctx.log.info(self.tag, "DELIVER TOOL TASK FINISHED (false)")
            ctx.permissions.pop(entry.id, None)
            ctx.finish_task(entry, TaskOutcome.FAILURE, "permission refused")
            return False
        await ctx.clock.sleep(_controller_time(ctx))
        ctx.permissions.pop(entry.id, None)
        ctx.set_held_tool("")
        ctx.log.event("tool_delivered", tool=entry.task.tool, human=entry.task.human, task=entry.id)
        ctx.log.info(self.tag, "DELIVER TOOL TASK FINISHED (true)")
        ctx.finish_task(entry, TaskOutcome.SUCCESS)
        return True


class Recharge(AsyncAction):
    """Land on the pad, disarm and charge: to the Recharge task's target, else until full.

    The thesis lands on the pad and lets the battery faker charge it (§4.4); the stub does the
    same with its SIM_BAT_* model.
    """

    TASK_NODE = False

    async def run(self) -> bool:
        ctx = self.ctx
        entry = ctx.head() if ctx.head_is(TaskType.RECHARGE) else None
        if entry is not None:
            ctx.mark_started()
        if not await self.land_on_pad():
            return False  # parked at the station: GoNearChargingPad waits there for a pad
        ctx.log.info(self.tag, "Charging...")
        ctx.log.event("charging", pad=ctx.charging_pad()[0], battery=ctx.battery)
        target = entry.task.target_level if entry is not None else FULL_LEVEL
        while (ctx.battery or 0.0) < target:
            not_in_failsafe(ctx, "charging")
            if ctx.autopilot.in_air:
                # Lifted while "charging": a take-off that a node halted a moment ago had
                # already commanded (seen: a new queue halted GoNearWP's take-off from the pad,
                # this node found the vehicle still down, and it then hovered over the pad
                # for 540 s). Never wait for a charge in the air: land again.
                ctx.log.warn(self.tag, "In the air while charging (a take-off already under way): landing again")
                ctx.log.event("charging_airborne", pad=ctx.charging_pad()[0], position=list(ctx.position or ()))
                if not await self.land_on_pad():
                    return False
                continue
            await asyncio.sleep(max(0.01, ctx.clock.wall(1.0)))
        if entry is not None:
            ctx.log.info(self.tag, "RECHARGE FINISHED")
            ctx.finish_task(entry, TaskOutcome.SUCCESS)
        return True

    async def land_on_pad(self) -> bool:
        """Land on a free pad, then judge where the vehicle touched down (not during the
        descent, in which a real autopilot drifts): within the pad's charging area
        (`thresholds.pad_radius`) it is on the pad. Each landing is asked for and cleared on a
        whole, current picture (onboard.pads.claim_pad: wait beside the pad while another
        vehicle has it). Off it: reported (`pad_missed`), back over the pad and down again, at
        most MAX_PAD_LANDINGS touch-downs in all; then a BT failure with the reason, the
        vehicle left landed and disarmed (GoNearChargingPad does not take it up again).
        False: no pad to land on, the vehicle landed at its parking station instead."""
        ctx, tag = self.ctx, self.tag
        ap = ctx.autopilot
        radius = ctx.planner.thresholds.pad_radius
        name, pad = ctx.charging_pad()
        ctx.pad_landing = name  # IsNearChargingPad leaves the judgement to this node meanwhile
        try:
            for landing in range(1, MAX_PAD_LANDINGS + 1):
                name, pad = ctx.charging_pad()
                off = ctx.off_pad(pad)
                if ap.in_air or off is None or off > radius:  # on the ground on the pad: nothing to claim
                    got = await claim_pad(ctx, tag)
                    if got is None:
                        return False
                    name, pad = got
                    ctx.pad_landing = name
                await land_here(ctx, tag)
                off = ctx.off_pad(pad)
                if off is not None and off <= radius:
                    ctx.pad_given_up = ""
                    ctx.landed_on_pad = name
                    if ctx.pad_refused == name:
                        ctx.pad_refused = ""  # landed on it after all
                    return True
                shown = "?" if off is None else f"{off:.1f}"
                ctx.log.warn(tag, f"Landed {shown} m off {name} (charging area {radius:.1f} m), "
                                  f"landing {landing} of {MAX_PAD_LANDINGS}")
                ctx.log.event("pad_missed", pad=name, off=None if off is None else round(off, 2), landing=landing,
                              position=list(ctx.position or ()))
            ctx.pad_given_up = name
            raise FlightError(f"landed off {name} {MAX_PAD_LANDINGS} times (last {shown} m off, "
                              f"charging area {radius:.1f} m)")
        finally:
            ctx.pad_landing = ""

    def on_halt(self) -> None:
        self.ctx.pad_landing = ""  # at once: the coroutine's own clean-up runs after this tick


class BackToStation(AsyncAction):
    """Mission over (§4.3.1): empty the queue, fly to the parking station, land."""

    TASK_NODE = False

    async def run(self) -> bool:
        ctx = self.ctx
        ctx.log.info(self.tag, "Emptying the Queue...")
        ctx.empty_queue("mission_over")
        await land_at_station(ctx, self.tag)
        return True
