"""The companion's side of the GCS ↔ companion protocol (docs/design.md §3, docs/protocol.md).

A client endpoint (acw.link) to the GCS port, sysid = the vehicle's sysid, compid 191.
Inbound callbacks only write the blackboard (thesis §4.3.1); outbound messages are the
agent beacon (1 Hz, with the state of the autopilot link: `autopilot_link_state`), BT status, and the acknowledged task results, images taken,
battery-enough changes and permission requests — retried by the link layer, never blocking the tree.
"""

from __future__ import annotations

import asyncio
import random
from collections.abc import Callable
from typing import Any

from acw.dialect import mavlink
from acw.link import COMPANION_COMPID, GCS_COMPID, GCS_SYSID, Endpoint, LinkTimings, ListTransfers, PeerLost, codec
from acw.link.transfer import QUEUE
from acw.separation import HoldReason
from acw.simclock import SimClock
from acw.tasks import TaskOutcome
from onboard.context import AgentContext
from onboard.emergency import planner_heard

GCS: tuple[int, int] = (GCS_SYSID, GCS_COMPID)

AGENT_STATES = {
    "idle": mavlink.ACW_AGENT_STATE_IDLE,
    "working": mavlink.ACW_AGENT_STATE_WORKING,
    "recharging": mavlink.ACW_AGENT_STATE_RECHARGING,
    "emergency": mavlink.ACW_AGENT_STATE_EMERGENCY,
    "mission_over": mavlink.ACW_AGENT_STATE_MISSION_OVER,
}


def autopilot_link_state(ap: Any) -> str:
    """What the beacon says of the companion's own autopilot link (acw.status.AUTOPILOT_LINK_STATES),
    read from the adapter: its `link_failed` reason (the telemetry watchdog's starts with
    "telemetry frozen", onboard/autopilot.py) or else its `connected`."""
    failed = str(getattr(ap, "link_failed", "") or "")
    if failed:
        return "telemetry_frozen" if failed.startswith("telemetry frozen") else "failed"
    return "ok" if getattr(ap, "connected", False) else "lost"


class GcsLink:
    """Implements onboard.ports.Uplink over the acw link layer."""

    def __init__(self, ctx: AgentContext, gcs: tuple[str, int], sysid: int, key: bytes | None, clock: SimClock,
                 *, tlog: str | None = None) -> None:
        self.ctx = ctx
        self.gcs = gcs
        self.sysid = sysid
        self.key = key
        self.clock = clock
        self.tlog = tlog
        self.session = random.getrandbits(32)
        self.ep: Endpoint | None = None
        self.xfer: ListTransfers | None = None
        self._pending: set[asyncio.Task] = set()
        self.on_bt_status_due: Callable[[], None] | None = None
        # Set (and replaced by a fresh one) at every planner beacon: what a message given up
        # on waits for before it is sent again.
        self._heard = asyncio.Event()

    async def start(self) -> None:
        t = self.ctx.planner.timing
        timings = LinkTimings(beacon_period=t.beacon_period, loss_timeout=t.beacon_timeout)
        self.ep = await Endpoint.client(self.gcs, sysid=self.sysid, compid=COMPANION_COMPID, signing_key=self.key,
                                        clock=self.clock, timings=timings, tlog=self.tlog,
                                        name=f"{self.ctx.agent_id}/companion")
        self.xfer = ListTransfers(self.ep)
        self.xfer.on_queue(self._on_queue)
        self.ep.subscribe("ACW_PLANNER_BEACON", self._on_planner_beacon)
        self.ep.subscribe("ACW_HUMAN_POSE", self._on_human_pose)
        self.ep.subscribe("ACW_PERMISSION_GRANT", self._on_permission)
        self.ep.subscribe("ACW_MISSION_OVER", self._on_mission_over)
        self.ep.subscribe("ACW_TRAFFIC", self._on_traffic)
        self.ep.every(t.beacon_period, self.send_beacon)

    async def close(self, flush_timeout: float = 3.0) -> None:
        """Give pending acknowledged messages (task results…) a moment, then close."""
        if self._pending:
            await asyncio.wait(list(self._pending), timeout=flush_timeout)
        for task in list(self._pending):
            task.cancel()
        if self.xfer is not None:
            self.xfer.close()
        if self.ep is not None:
            await self.ep.close()

    # -- inbound (callbacks write the blackboard only) ----------------------------

    def _from_gcs(self, msg: Any) -> bool:
        return (msg.get_srcSystem(), msg.get_srcComponent()) == GCS

    def _on_queue(self, peer: Any, version: int, entries: list) -> None:
        if tuple(peer) != GCS:
            return
        if self.ctx.mission_over:
            self.ctx.log.event("queue_ignored", version=version, reason="mission over")
            return
        self.ctx.set_queue(version, entries)

    def _on_planner_beacon(self, msg: Any) -> None:
        if not self._from_gcs(msg):
            return
        planner_heard(self.ctx)
        heard, self._heard = self._heard, asyncio.Event()
        heard.set()
        if msg.mission_over and not self.ctx.mission_over:
            self._mission_over("planner beacon")

    def _on_mission_over(self, msg: Any) -> None:
        if self._from_gcs(msg) and not self.ctx.mission_over:
            self._mission_over(codec.text(msg, "reason") or "mission over")

    def _mission_over(self, why: str) -> None:
        self.ctx.mission_over = True
        self.ctx.log.info("missionOverCB", f"Mission over received ({why})")
        self.ctx.log.event("mission_over", reason=why)

    def _on_human_pose(self, msg: Any) -> None:
        hid = codec.text(msg, "human_id")
        if hid:
            self.ctx.humans[hid] = (float(msg.x), float(msg.y), float(msg.z))

    def _on_traffic(self, msg: Any) -> None:
        if not self._from_gcs(msg):
            return
        self.ctx.picture.add_part(int(msg.time_usec), int(msg.part), int(msg.parts), int(msg.echo_seq),
                                  codec.unpack_traffic(msg), self.sysid, self.clock.now())

    def _on_permission(self, msg: Any) -> None:
        agent = codec.text(msg, "agent_id")
        if agent and agent != self.ctx.agent_id:
            return
        task = codec.text(msg, "task_id")
        granted = bool(msg.granted)
        self.ctx.permissions[task] = granted
        self.ctx.log.info("permissionCB", f"Operator {'granted' if granted else 'refused'} the hand-over of {task}")
        self.ctx.log.event("permission", task=task, granted=granted)

    def forget_queue_version(self) -> None:
        """After the emergency protocol emptied the queue, take the GCS's next queue whatever
        its version: a restarted GCS may count from 1 again."""
        if self.xfer is not None:
            self.xfer.forget(GCS, QUEUE)

    # -- outbound ------------------------------------------------------------------

    def send_beacon(self) -> None:
        if self.ep is None:
            return
        ctx = self.ctx
        head = ctx.head()
        self.ep.send(codec.make(
            "ACW_AGENT_BEACON", agent_id=ctx.agent_id, acw_type=codec.acw_type_to_wire(ctx.acw_type),
            state=AGENT_STATES[ctx.state_name()], queue_version=ctx.queue_version & 0xFFFFFFFF,
            battery_enough=int(ctx.battery_enough), tool=ctx.held_tool, current_task=head.id if head else "",
            session=self.session, time_usec=int(self.clock.now() * 1e6),
            autopilot_link=codec.autopilot_link_to_wire(autopilot_link_state(ctx.autopilot))))
        self.intent(ctx.setpoint, ctx.move_state, ctx.intent_seq, ctx.right_of_way_priority())

    def intent(self, goal: Any, state: Any, seq: int, priority: int) -> None:
        """Where this vehicle is going and whether it flies, holds or asks to (ACW_INTENT): on
        every set-point and with the beacon."""
        if self.ep is None:
            return
        x, y, z = goal if goal is not None else (codec.NAN, codec.NAN, codec.NAN)
        self.ep.send(codec.make("ACW_INTENT", time_usec=int(self.clock.now() * 1e6), x=x, y=y, z=z,
                                state=int(state), seq=seq & 0xFFFF, priority=max(0, min(255, priority))))

    def send_bt_status(self, states: list[int], tree_hash: int) -> None:
        if self.ep is None:
            return
        for msg in codec.pack_bt_states(states, tree_hash, int(self.clock.now() * 1e6)):
            self.ep.send(msg)

    def _acked(self, what: str, msg: Any, *, again_when_heard: bool = False) -> None:
        """Send `msg` acknowledged in the background; `again_when_heard`: after the link layer
        gave up on the GCS, send it again (a new ack_seq) at the next planner beacon."""
        if self.ep is None:
            return
        ep = self.ep

        async def send() -> None:
            while True:
                try:
                    await ep.send_acked(msg, GCS)
                    return
                except (PeerLost, TimeoutError) as e:
                    self.ctx.log.event("uplink_lost", message=what, error=str(e),
                                       **({"again": "when the GCS is heard"} if again_when_heard else {}))
                    if not again_when_heard:
                        return
                except asyncio.CancelledError:
                    raise
                except Exception as e:  # noqa: BLE001 - a send must never take the agent down
                    self.ctx.log.event("uplink_error", message=what, error=repr(e))
                    return
                await self._heard.wait()

        task = asyncio.get_running_loop().create_task(send())
        self._pending.add(task)
        task.add_done_callback(self._pending.discard)

    def task_result(self, task_id: str, queue_version: int, outcome: TaskOutcome, cause: str) -> None:
        self._acked("ACW_TASK_RESULT", codec.make(
            "ACW_TASK_RESULT", task_id=task_id, queue_version=queue_version & 0xFFFFFFFF, outcome=int(outcome),
            cause=cause))

    def battery_enough(self, enough: bool, task_id: str, remaining: float, required: float) -> None:
        self._acked("ACW_BATTERY_ENOUGH", codec.make(
            "ACW_BATTERY_ENOUGH", enough=int(enough), task_id=task_id, remaining=float(remaining),
            required=float(required)))

    def blocked(self, task_id: str, blocker: int, goal: Any, held: float,
                reason: HoldReason = HoldReason.SEPARATION, pad: str = "") -> None:
        """A hold that lasts (ACW_BLOCKED): for separation, for an occupied pad, or landed at
        the parking station for want of a free pad (`reason`, `pad`: docs/companion.md)."""
        self._acked("ACW_BLOCKED", codec.make(
            "ACW_BLOCKED", task_id=task_id, blocker=blocker & 0xFF, x=float(goal[0]), y=float(goal[1]),
            z=float(goal[2]), held=float(held), reason=int(reason), pad=pad.encode()[:24]))

    def image_taken(self, task_id: str, waypoint: Any, position: Any) -> None:
        """An inspection waypoint imaged (ACW_IMAGE_TAKEN): `waypoint` as the task plans it (the
        GCS matches it to the task's own), `position` where the vehicle was (None: unknown).

        Unlike the other acknowledged messages it outlives a lost GCS: the GCS stores every
        image, so that nobody flies to the waypoint again, and this companion forgets its
        images with its queue (emergency protocol, restart). Given up on (PeerLost), it is sent
        again once the GCS is heard (its next planner beacon), until the link closes."""
        x, y, z = position if position is not None else (codec.NAN, codec.NAN, codec.NAN)
        msg = codec.make(
            "ACW_IMAGE_TAKEN", task_id=task_id, queue_version=self.ctx.queue_version & 0xFFFFFFFF,
            wp_x=float(waypoint[0]), wp_y=float(waypoint[1]), wp_z=float(waypoint[2]), x=float(x), y=float(y),
            z=float(z), time_usec=int(self.clock.now() * 1e6))
        self._acked("ACW_IMAGE_TAKEN", msg, again_when_heard=True)

    def permission_request(self, task_id: str, tool: str, human: str) -> None:
        self._acked("ACW_PERMISSION_REQUEST", codec.make(
            "ACW_PERMISSION_REQUEST", task_id=task_id, agent_id=self.ctx.agent_id, tool=tool, human=human))
