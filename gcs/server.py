"""The GCS on the wire: frames of the GCS port → GcsService calls, its Outbox → frames.

Why separate from gcs/service.py: all decisions live there and are tested without
sockets; this file only decodes, encodes, and keeps the asyncio timers of Code 4.1
(beacons, time-outs, energy checks at the beacon rate).
"""

from __future__ import annotations

import asyncio
import json
import logging
import math
import random
from collections.abc import Mapping, Sequence
from dataclasses import replace
from pathlib import Path
from typing import Any

from acw import px4
from acw.config import Fleet, PlannerConfig
from acw.dialect import ID_RANGE, mavlink
from acw.geometry import Vec3
from acw.link import (
    AUTOPILOT_COMPID,
    COMPANION_COMPID,
    GCS_COMPID,
    GCS_SYSID,
    Endpoint,
    LinkTimings,
    PeerLost,
    codec,
)
from acw.link.transfer import ListTransfers, Superseded, TransferFailed
from acw.simclock import SimClock
from acw.status import BtStatus
from acw.tasks import Assignment, IntakeResult, Task, TaskType
from acw.world import World
from gcs.journal import Journal
from gcs.registry import Agent
from gcs.service import Answer, GcsService
from gcs.store import Store
from gcs.traffic import TrafficBoard

log = logging.getLogger(__name__)

# Fields each task type may carry at the wire level; anything else set is refused
# (docs/gcs.md, "unknown fields at the wire level").
_WIRE_FIELDS = {
    TaskType.INSPECT: {"waypoints"},
    TaskType.MONITOR: {"human", "distance", "number"},
    TaskType.DELIVER: {"tool", "human"},
    TaskType.RECHARGE: {"pad", "target_level"},
}
EVENTS_PER_QUERY = 50
CONNECT_SETTLE = 0.5  # beacon periods a connection-triggered replan waits for more beacons


def wire_task_dict(task: Task) -> dict[str, Any]:
    """A received intake as the dict task_from_dict validates: every field that is set.

    Setting a field the type does not take (a deliver with a distance) then fails with
    task_from_dict's "does not take parameter" reason; text garbled by invalid UTF-8 fails too.
    """
    d: dict[str, Any] = {"id": task.id, "type": task.type.value}
    if task.waypoints:
        d["waypoints"] = [list(w) for w in task.waypoints]
    elif task.type is TaskType.INSPECT:
        d["waypoints"] = []
    for f in ("human", "tool", "pad"):
        v = getattr(task, f)
        if v or f in _WIRE_FIELDS[task.type]:
            d[f] = v
    for f in ("distance", "number", "target_level"):
        v = getattr(task, f)
        if v or f in _WIRE_FIELDS[task.type]:
            d[f] = v
    return d


class GcsServer:
    def __init__(self, world: World, fleet: Fleet, config: PlannerConfig, *, db: str | Path = ":memory:",
                 port: int = 14550, bind: str = "0.0.0.0", policy: str | None = None, speedup: float = 1.0,
                 key: bytes | None = None, journal: str | Path | None = None, tlog: str | Path | None = None,
                 auto_permit: float | None = None, quiet: bool = False) -> None:
        self.world, self.fleet, self.config = world, fleet, config
        self.db, self.port, self.bind, self.policy = db, port, bind, policy
        self.clock = SimClock(speedup)
        self.key, self.journal_path, self.tlog = key, journal, tlog
        self.auto_permit, self.quiet = auto_permit, quiet
        self.session = random.getrandbits(32) or 1
        self._stop = asyncio.Event()
        self._flush_scheduled = False
        self._asking: set[int] = set()  # sysids whose request waits for its echo (sent this loop turn)
        self._picture_usec = -1  # time_usec of the last traffic picture: each picture has its own
        self._transfers: dict[str, asyncio.Task] = {}
        self._bg: set[asyncio.Task] = set()
        self.ep: Endpoint | None = None
        self.svc: GcsService | None = None
        self.lists: ListTransfers | None = None
        self.traffic = TrafficBoard()
        self.exit_code = 0

    # ------------------------------------------------------------ life cycle

    async def start(self) -> None:
        t = self.config.timing
        self.ep = await Endpoint.server(
            (self.bind, self.port), sysid=GCS_SYSID, compid=GCS_COMPID, signing_key=self.key, clock=self.clock,
            timings=LinkTimings(beacon_period=t.beacon_period, loss_timeout=t.beacon_timeout),
            tlog=str(self.tlog) if self.tlog else None, accept_unsigned=_unsigned_telemetry, name="gcs",
        )
        store = Store(self.db)
        journal = Journal(self.journal_path, store, self.clock.now)
        self.svc = GcsService(self.world, self.config, store, fleet=self.fleet, policy=self.policy, outbox=self,
                              journal=journal, now=self.clock.now, auto_permit_after=self.auto_permit,
                              quiet=self.quiet)
        self.svc.on_flush_needed = self._schedule_flush
        self.lists = ListTransfers(self.ep)
        self.lists.on_intake(self._on_intake)
        ep = self.ep
        for name, fn in (
            ("ACW_AGENT_BEACON", self._on_agent_beacon), ("ACW_TASK_RESULT", self._on_task_result),
            ("ACW_BATTERY_ENOUGH", self._on_battery_enough), ("ACW_BT_STATUS", self._on_bt_status),
            ("ACW_PERMISSION_REQUEST", self._on_permission_request), ("ACW_PERMISSION_GRANT", self._on_permit),
            ("ACW_MISSION_OVER", self._on_mission_over), ("ACW_TASK_CANCEL", self._on_cancel),
            ("ACW_HUMAN_POSE", self._on_human_pose), ("ACW_QUERY", self._on_query),
            ("ACW_INTENT", self._on_intent), ("ACW_BLOCKED", self._on_blocked),
            ("ACW_IMAGE_TAKEN", self._on_image_taken),
            ("HEARTBEAT", self._on_heartbeat), ("GLOBAL_POSITION_INT", self._on_global_position),
            ("LOCAL_POSITION_NED", self._on_local_position), ("BATTERY_STATUS", self._on_battery_status),
            ("EXTENDED_SYS_STATE", self._on_ext_state),
        ):
            ep.subscribe(name, self._guarded(fn))
        self.svc.start()
        self.svc.log("INFO", f"[Planner] Listening on {self.bind}:{self.port} "
                             f"({'signed' if self.key else 'INSECURE: signing off'}, policy {self.svc.policy}, "
                             f"speedup {self.clock.speedup:g}, db {self.db})")
        self.svc.journal.event("listening", port=self.port, signing=self.key is not None,
                               session=self.session, speedup=self.clock.speedup)
        ep.every(t.beacon_period, self._beat)

    async def run(self) -> int:
        await self.start()
        try:
            await self._stop.wait()
        finally:
            await self.close()
        return self.exit_code

    def stop(self) -> None:
        self._stop.set()

    async def close(self) -> None:
        for task in list(self._transfers.values()) + list(self._bg):
            task.cancel()
        if self.lists:
            self.lists.close()
        if self.ep:
            await self.ep.close()
        if self.svc:
            self.svc.journal.close()
            self.svc.store.close()

    @property
    def stats(self) -> dict[str, int]:
        return self.ep.stats.as_dict() if self.ep else {}

    def _guarded(self, fn: Any) -> Any:
        """Decode errors in one message must never stop the GCS (fuzzed frames)."""

        def handler(msg: Any) -> None:
            try:
                fn(msg)
            except Exception:  # noqa: BLE001
                log.exception("gcs: handling %s failed", msg.get_type())
                if self.svc:
                    self.svc.journal.event("handler_error", message=msg.get_type())

        return handler

    def _spawn(self, coro: Any) -> asyncio.Task:
        task = asyncio.ensure_future(coro)
        self._bg.add(task)
        task.add_done_callback(self._bg.discard)
        return task

    # ------------------------------------------------------------ coalesced replans

    def _schedule_flush(self) -> None:
        """Replan right after the datagrams at hand; connections wait a moment (CONNECT_SETTLE
        beacon periods) so a fleet switched on together is planned together (Code 5.12)."""
        if self._flush_scheduled:
            return
        self._flush_scheduled = True
        loop = asyncio.get_running_loop()
        assert self.svc
        if all(r == "agent_connected" for r in self.svc._replan_reasons):
            loop.call_later(self.clock.wall(CONNECT_SETTLE * self.config.timing.beacon_period), self._flush)
        else:
            loop.call_soon(self._flush)

    def _flush(self) -> None:
        self._flush_scheduled = False
        try:
            assert self.svc is not None
            self.svc.flush()
        except Exception:  # noqa: BLE001
            log.exception("gcs: replan failed")
            if self.svc:
                self.svc.journal.event("replan_error")

    # ------------------------------------------------------------ main loop (Code 4.1)

    def _beat(self) -> None:
        svc, ep = self.svc, self.ep
        assert svc and ep
        now_us = int(self.clock.now() * 1e6)
        for a in svc.registry.connected():
            try:
                ep.send(codec.make("ACW_PLANNER_BEACON", target_system=a.sysid, target_component=a.compid,
                                   time_usec=now_us, plan_version=svc.plan_version, queue_version=a.queue_version,
                                   mission_over=int(svc.mission_over), session=self.session), (a.sysid, a.compid))
            except KeyError:
                pass
        self.send_humans(svc.registry.humans)
        self.send_traffic()
        for a in svc.unsynced():
            if a.id not in self._transfers and not svc.mission_over:
                # The last transfer failed (peer silent for a while, then back): send it again.
                svc.journal.event("queue_resent", id=a.id, version=a.queue_version)
                self.send_queue(a, a.queue_version, a.queue or ())
        svc.tick()
        if svc.ended:
            self.stop()

    def send_traffic(self, only: set[int] | None = None) -> None:
        """Tell connected companions (every one, or the sysids in `only`) where the other
        vehicles are and are going, with the echo of each one's own last intent (separation).
        Every picture is built from the intents received so far, so a picture that echoes a
        request shows every move requested before it: that is all the protocol needs
        (docs/companion.md, "Separation"). Sent even when it is empty."""
        svc, ep = self.svc, self.ep
        assert svc and ep
        now = self.clock.now()
        # A picture's parts share its time_usec, and the companion tells pictures apart by it:
        # two pictures (a relay right after a beat) never share one.
        self._picture_usec = t_us = max(int(now * 1e6), self._picture_usec + 1)
        agents = svc.registry.connected()
        entries = self.traffic.picture(svc.registry.telemetry.values(), now, {a.sysid for a in agents})
        for a in agents:
            if only is not None and a.sysid not in only:
                continue
            others = [e for e in entries if e.sysid != a.sysid]
            for msg in codec.pack_traffic(others, (a.sysid, a.compid), t_us, echo_seq=self.traffic.echo(a.sysid)):
                try:
                    ep.send(msg, (a.sysid, a.compid))
                except KeyError:
                    break

    def _schedule_echo(self, sysid: int) -> None:
        """A companion asks to move: send it a picture at once (not at the next beat) — the
        echo it waits for — once per event-loop turn however many ask in it. The others see
        the request in their next picture, and none of them flies a move into it before: a
        move is flown only on a picture that echoes its own request, built after it."""
        first = not self._asking
        self._asking.add(sysid)
        if first:
            asyncio.get_running_loop().call_soon(self._echo)

    def _echo(self) -> None:
        asking, self._asking = self._asking, set()
        if self._stop.is_set() or self.svc is None or self.ep is None:
            return  # shutting down
        try:
            self.send_traffic(only=asking)
        except Exception:  # noqa: BLE001
            log.exception("gcs: traffic relay failed")
            if self.svc:
                self.svc.journal.event("handler_error", message="ACW_TRAFFIC")

    # ------------------------------------------------------------ companions

    def _peer(self, msg: Any) -> tuple[int, int]:
        return msg.get_srcSystem(), msg.get_srcComponent()

    def _agent_of(self, msg: Any) -> Agent | None:
        assert self.svc
        sysid, compid = self._peer(msg)
        a = self.svc.registry.by_sysid(sysid)
        return a if a is not None and a.compid == compid else None

    def _on_agent_beacon(self, msg: Any) -> None:
        assert self.svc
        sysid, compid = self._peer(msg)
        if compid != COMPANION_COMPID:
            return
        atype = codec.acw_type_from_wire(msg.acw_type)
        if atype is None:
            return
        agent = self.svc.on_beacon(codec.text(msg, "agent_id"), atype, sysid, compid,
                                   battery_enough=bool(msg.battery_enough), held_version=msg.queue_version,
                                   holding=codec.text(msg, "tool"), session=msg.session,
                                   current_task=codec.text(msg, "current_task"), state=msg.state)
        if agent is not None:
            self._autopilot_link(agent, codec.autopilot_link_from_wire(getattr(msg, "autopilot_link", 0)))

    def _autopilot_link(self, agent: Agent, state: str) -> None:
        """The beacon's autopilot-link state: kept in the registry, journaled when it changes."""
        assert self.svc
        was = self.svc.registry.autopilot_link(agent, state)
        if was is None:
            return
        if state == "ok":
            self.svc.log("INFO", f"[beaconCallback] {agent.id}: autopilot link ok again (was {was})")
            self.svc.journal.event("autopilot_link_recovered", id=agent.id, was=was)
        else:
            self.svc.log("WARN", f"[beaconCallback] {agent.id}: autopilot link {state.replace('_', ' ')}: "
                                 "the companion cannot fly its vehicle")
            self.svc.journal.event("autopilot_link_failed", id=agent.id, state=state, was=was)

    def _reporting_agent(self, msg: Any) -> str | None:
        """Who sent a report (a result, an image): the registered agent, else — a retry across
        a GCS restart reaches the new GCS before the companion's next beacon — the fleet
        vehicle's agent its sysid names."""
        a = self._agent_of(msg)
        return a.id if a is not None else self._fleet_agent(msg)

    def _on_task_result(self, msg: Any) -> None:
        if self.svc is None:
            return
        agent_id = self._reporting_agent(msg)
        if agent_id is None:
            return
        try:
            outcome = codec.outcome_from_wire(msg.outcome)
        except ValueError:
            return
        # From a companion not (yet) registered — e.g. a result retried across a GCS restart —
        # the service still records a success, and judges anything else as not at the front.
        self.svc.on_task_result(agent_id, codec.text(msg, "task_id"), outcome, codec.text(msg, "cause").strip().lower(),
                                queue_version=msg.queue_version)

    def _on_image_taken(self, msg: Any) -> None:
        """An inspection waypoint imaged (acknowledged by the link layer). Like a task result it
        counts from a fleet vehicle's companion not (yet) registered — a retry across a GCS
        restart reaches the new GCS before the companion's next beacon — and it is stored
        before this returns."""
        if self.svc is None:
            return
        agent_id = self._reporting_agent(msg)
        if agent_id is None:
            return
        self.svc.on_image(agent_id, codec.text(msg, "task_id"), (float(msg.wp_x), float(msg.wp_y), float(msg.wp_z)),
                          (float(msg.x), float(msg.y), float(msg.z)), queue_version=int(msg.queue_version))

    def _fleet_agent(self, msg: Any) -> str | None:
        sysid, compid = self._peer(msg)
        if compid != COMPANION_COMPID:
            return None
        return next((v.id for v in self.fleet.vehicles if v.sysid == sysid), None)

    def _on_battery_enough(self, msg: Any) -> None:
        a = self._agent_of(msg)
        if a is not None and self.svc is not None:
            self.svc.on_battery_enough(a.id, bool(msg.enough))

    def _on_bt_status(self, msg: Any) -> None:
        a = self._agent_of(msg)
        if a is None or self.svc is None:
            return
        prev = list(a.bt.states) if a.bt is not None and a.bt.tree_hash == msg.tree_hash else []
        states = codec.unpack_bt_states(msg, prev or None)
        self.svc.on_bt_status(a.id, BtStatus(int(msg.tree_hash), int(msg.node_count), tuple(states),
                                             msg.time_usec / 1e6))

    def _on_permission_request(self, msg: Any) -> None:
        a = self._agent_of(msg)
        if a is not None and self.svc is not None:
            self.svc.on_permission_request(a.id, codec.text(msg, "task_id"))

    # ------------------------------------------------------------ operator tools

    def _is_tool(self, msg: Any) -> bool:
        return self._peer(msg)[1] not in (COMPANION_COMPID, AUTOPILOT_COMPID)

    def _reply(self, peer: tuple[int, int], request_id: int, task_id: str, answer: Answer) -> None:
        msg = codec.make("ACW_INTAKE_RESULT", request_id=request_id & 0xFFFFFFFF,
                         task_id=codec.encode_text(task_id, 24, "task id", truncate=True),
                         result=int(answer.result), reason=answer.reason)
        self._spawn(self._send_acked(msg, peer))

    async def _send_acked(self, msg: Any, peer: tuple[int, int]) -> None:
        assert self.ep
        try:
            await self.ep.send_acked(msg, peer)
        except (PeerLost, TimeoutError, KeyError):
            pass

    def _on_intake(self, peer: tuple[int, int], request_id: int, task: Task) -> None:
        assert self.svc
        if peer[1] in (COMPANION_COMPID, AUTOPILOT_COMPID):
            return
        if "\ufffd" in task.id + task.human + task.tool:
            answer = Answer(IntakeResult.REJECTED, "ids must be valid UTF-8")
            self.svc.journal.event("task_rejected", id=task.id, reason=answer.reason)
        else:
            answer = self.svc.intake(wire_task_dict(task))
        self._reply(peer, request_id, task.id, answer)  # after the store committed it

    def _on_cancel(self, msg: Any) -> None:
        if not self._is_tool(msg) or self.svc is None:
            return
        tid = codec.text(msg, "task_id")
        self._reply(self._peer(msg), msg.request_id, tid, self.svc.cancel(tid))

    def _on_permit(self, msg: Any) -> None:
        if not self._is_tool(msg) or self.svc is None:
            return
        agent = codec.text(msg, "agent_id")
        if msg.granted:
            answer = self.svc.permit(agent, codec.text(msg, "task_id"))
        else:
            answer = Answer(IntakeResult.REJECTED, "refusing permission is not supported: the companion returns "
                                                   "the tool when its permission time-out expires")
        self._reply(self._peer(msg), msg.ack_seq, codec.text(msg, "task_id"), answer)

    def _on_mission_over(self, msg: Any) -> None:
        if not self._is_tool(msg) or self.svc is None:
            return
        self._reply(self._peer(msg), msg.ack_seq, "", self.svc.set_mission_over())

    def _on_intent(self, msg: Any) -> None:
        a = self._agent_of(msg)
        if a is None:
            return
        assert self.svc
        goal = (float(msg.x), float(msg.y), float(msg.z))
        change = self.traffic.on_intent(a.sysid, goal, codec.move_state_from_wire(int(msg.state)), int(msg.seq),
                                        int(msg.priority), self.clock.now())
        if change.hold is not None:
            self.svc.journal.event("separation_hold" if change.hold else "separation_clear", id=a.id)
        if change.asks:
            self._schedule_echo(a.sysid)

    def _on_blocked(self, msg: Any) -> None:
        """A companion held longer than max_hold (acknowledged by the link layer, like every
        message with an ack_seq; a retry is acknowledged again and not dispatched).

        A report about a pad (reason PAD_OCCUPIED: it holds beside, or waits on the ground
        for, a pad another vehicle stands on; NO_FREE_PAD: it waits landed at its parking
        station or beside the pad, not charging) goes to `GcsService.on_pad_blocked`: the plan gives the agent
        another pad or a later slot. A separation hold goes to `GcsService.on_blocked`."""
        a = self._agent_of(msg)
        if a is None or self.svc is None:
            return
        goal: Vec3 | None = (float(msg.x), float(msg.y), float(msg.z))
        if not all(math.isfinite(c) for c in goal):  # type: ignore[union-attr]
            goal = None  # garbled: journaled, judged unresolved
        held = float(msg.held)
        held = held if math.isfinite(held) else 0.0
        task, blocker = codec.text(msg, "task_id"), int(msg.blocker)
        reason = _BLOCKED_REASONS.get(int(getattr(msg, "reason", 0) or 0), "separation")
        if reason != "separation":
            self.svc.on_pad_blocked(a.id, task, codec.text(msg, "pad"), reason, blocker, goal, held)
            return
        self.svc.on_blocked(a.id, task, blocker, goal, held)

    def _on_human_pose(self, msg: Any) -> None:
        """From a tool, a human pose is a move request (`acw human move`), answered like an intake."""
        if not self._is_tool(msg) or self.svc is None:
            return
        hid = codec.text(msg, "human_id")
        answer = self.svc.move_human(hid, (msg.x, msg.y, msg.z))
        self._reply(self._peer(msg), msg.time_usec & 0xFFFFFFFF, hid, answer)

    def _on_query(self, msg: Any) -> None:
        assert self.svc and self.ep
        topic = codec.text(msg, "topic").strip()
        arg = codec.text(msg, "arg").strip()
        if topic in ("status", "agents", "tasks"):
            doc: Any = replace(self.svc.status_document(), link=self.ep.stats.as_dict()).to_dict()
            if topic != "status":
                doc = doc[topic]
        elif topic == "events":
            try:
                since = int(arg or 0)
            except ValueError:
                since = 0
            doc = {"events": self.svc.store.events(since, EVENTS_PER_QUERY)}
        elif topic == "plan":
            saved = self.svc.store.load_plan()
            doc = {"version": saved[0], **saved[1]} if saved else {}
        else:
            doc = {"error": f"unknown topic {topic!r} (status, agents, tasks, events, plan)"}
        text = json.dumps(doc, separators=(",", ":"), default=str)
        parts = codec.split_text(text)
        peer = self._peer(msg)
        for i, chunk in enumerate(parts):
            self.ep.send(codec.make("ACW_QUERY_REPLY", target_system=peer[0], target_component=peer[1],
                                    request_id=msg.request_id, part=i, parts=len(parts), text=chunk), peer)

    # ------------------------------------------------------------ autopilot telemetry (compid 1)

    def _vehicle(self, msg: Any) -> int | None:
        sysid, compid = self._peer(msg)
        return sysid if compid == AUTOPILOT_COMPID else None

    def _on_heartbeat(self, msg: Any) -> None:
        s = self._vehicle(msg)
        if s is not None and self.svc:
            self.svc.on_telemetry(s, armed=bool(msg.base_mode & mavlink.MAV_MODE_FLAG_SAFETY_ARMED),
                                  mode=_px4_mode(msg))

    def _on_global_position(self, msg: Any) -> None:
        s = self._vehicle(msg)
        if s is None or not self.svc:
            return
        lat, lon, alt = msg.lat / 1e7, msg.lon / 1e7, msg.alt / 1000.0
        if not (math.isfinite(lat) and math.isfinite(lon) and -90 <= lat <= 90 and -180 <= lon <= 180):
            return
        e, n, u = self.world.origin.to_enu(lat, lon, alt)
        self.svc.registry.vehicle(s).has_global = True
        self.svc.on_telemetry(s, position=(e, n, u))

    def _on_local_position(self, msg: Any) -> None:
        """Used only while no GLOBAL_POSITION_INT came: NED from the vehicle's start place."""
        s = self._vehicle(msg)
        if s is None or not self.svc:
            return
        if self.svc.registry.vehicle(s).has_global:
            return
        start = next((v.start for v in self.fleet.vehicles if v.sysid == s), (0.0, 0.0, 0.0))
        self.svc.on_telemetry(s, position=(start[0] + msg.y, start[1] + msg.x, start[2] - msg.z))

    def _on_battery_status(self, msg: Any) -> None:
        s = self._vehicle(msg)
        if s is not None and self.svc and 0 <= msg.battery_remaining <= 100:
            self.svc.on_telemetry(s, battery=msg.battery_remaining / 100.0)

    def _on_ext_state(self, msg: Any) -> None:
        s = self._vehicle(msg)
        if s is not None and self.svc:
            self.svc.on_telemetry(s, landed=msg.landed_state)

    # ------------------------------------------------------------ Outbox (what the service asks)

    def send_queue(self, agent: Agent, version: int, queue: Sequence[Assignment]) -> None:
        old = self._transfers.pop(agent.id, None)
        if old:
            old.cancel()  # a newer queue supersedes one still in transfer
        self._transfers[agent.id] = self._spawn(self._transfer(agent, version, tuple(queue)))

    async def _transfer(self, agent: Agent, version: int, queue: tuple[Assignment, ...]) -> None:
        assert self.lists and self.svc
        try:
            await self.lists.send_queue((agent.sysid, agent.compid), version, queue)
        except (Superseded, asyncio.CancelledError):
            return
        except (PeerLost, TransferFailed, codec.CodecError, KeyError) as e:
            self.svc.journal.event("queue_failed", id=agent.id, version=version, error=str(e))
            return
        finally:
            if self._transfers.get(agent.id) is asyncio.current_task():
                del self._transfers[agent.id]
        self.svc.on_queue_held(agent.id, version)

    def send_permission(self, agent: Agent, task_id: str) -> None:
        msg = codec.make("ACW_PERMISSION_GRANT", task_id=task_id, agent_id=agent.id, granted=1)
        self._spawn(self._send_acked(msg, (agent.sysid, agent.compid)))

    def send_mission_over(self) -> None:
        assert self.svc
        for a in self.svc.registry.connected():
            self._spawn(self._send_acked(codec.make("ACW_MISSION_OVER", reason="mission over"), (a.sysid, a.compid)))

    def send_humans(self, humans: Mapping[str, Vec3]) -> None:
        if not self.ep:
            return
        now_us = int(self.clock.now() * 1e6)
        for hid, (x, y, z) in humans.items():
            self.ep.broadcast(codec.make("ACW_HUMAN_POSE", time_usec=now_us, human_id=hid, x=x, y=y, z=z),
                              compid=COMPANION_COMPID)

    def forget(self, agent: Agent) -> None:
        t = self._transfers.pop(agent.id, None)
        if t:
            t.cancel()


# ACW_BLOCKED.reason on the wire → the name the service and the journal use (an unknown
# value is read as a separation hold: the one every GCS handles).
_BLOCKED_REASONS = {
    mavlink.ACW_BLOCKED_REASON_SEPARATION: "separation",
    mavlink.ACW_BLOCKED_REASON_PAD_OCCUPIED: "pad_occupied",
    mavlink.ACW_BLOCKED_REASON_NO_FREE_PAD: "no_free_pad",
}


def _px4_mode(hb: Any) -> str | None:
    """The flight mode of a PX4 HEARTBEAT by name; None when custom_mode means nothing (not PX4)."""
    if hb.autopilot != mavlink.MAV_AUTOPILOT_PX4 or not hb.base_mode & mavlink.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED:
        return None
    return px4.mode_name(hb.custom_mode)


def _unsigned_telemetry(sysid: int, compid: int, msgid: int) -> bool:
    """A stock PX4 cannot sign: its common-dialect telemetry (compid 1) is let in unsigned;
    never an acw message, never anything from a companion or a tool."""
    return compid == AUTOPILOT_COMPID and msgid not in ID_RANGE
