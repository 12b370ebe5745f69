"""A scripted GCS stand-in for the companion tests: it speaks the real link layer (server
endpoint on the GCS port, planner beacons, queue transfers, permission grants, mission over)
and records every message the companion sends."""

from __future__ import annotations

import asyncio
from collections.abc import Callable
from typing import Any

from acw.dialect import mavlink
from acw.link import COMPANION_COMPID, GCS_COMPID, GCS_SYSID, Endpoint, LinkTimings, ListTransfers, codec
from acw.simclock import SimClock
from acw.tasks import Assignment

RECORDED = ("ACW_AGENT_BEACON", "ACW_TASK_RESULT", "ACW_BATTERY_ENOUGH", "ACW_BT_STATUS", "ACW_PERMISSION_REQUEST",
            "ACW_INTENT", "ACW_BLOCKED", "ACW_IMAGE_TAKEN")


class GcsStandIn:
    def __init__(self, port: int, key: bytes | None, speedup: float, *, auto_permit: bool | None = True,
                 loss_timeout: float = 5.0) -> None:
        self.loss_timeout = loss_timeout
        self.port = port
        self.key = key
        self.clock = SimClock(speedup)
        self.auto_permit = auto_permit  # True grant, False refuse, None stay silent
        self.ep: Endpoint | None = None
        self.xfer: ListTransfers | None = None
        self.received: list[tuple[str, dict[str, Any]]] = []
        self.mission_over = False
        self.plan_version = 0
        self.beaconing = True
        # Other vehicles, sent with every beacon and at once to a companion that asks to move
        # (ACW_TRAFFIC, with the echo of its last ACW_INTENT seq, as the GCS does). Tuples
        # (sysid, position, goal[, state, priority]) are fine.
        self.traffic: list[Any] = []
        self.echo: dict[tuple[int, int], int] = {}
        self.echoing = True  # False: never echo (a GCS that does not relay requests)

    async def start(self) -> GcsStandIn:
        self.ep = await Endpoint.server(("127.0.0.1", self.port), sysid=GCS_SYSID, compid=GCS_COMPID,
                                        signing_key=self.key, clock=self.clock,
                                        timings=LinkTimings(loss_timeout=self.loss_timeout), name="gcs-standin")
        self.xfer = ListTransfers(self.ep)
        for name in RECORDED:
            self.ep.subscribe(name, self._record)
        self.ep.every(1.0, self._beacon)
        return self

    async def stop(self) -> None:
        if self.xfer:
            self.xfer.close()
        if self.ep:
            await self.ep.close()
        self.ep = None

    def _record(self, msg: Any) -> None:
        f = codec.fields(msg)
        f["_src"] = (msg.get_srcSystem(), msg.get_srcComponent())
        self.received.append((msg.get_type(), f))
        if msg.get_type() == "ACW_INTENT" and self.echoing:
            self.echo[f["_src"]] = int(f["seq"])
            if int(f["state"]) == mavlink.ACW_MOVE_STATE_REQUESTING:
                self._send_traffic(f["_src"])
        if msg.get_type() == "ACW_PERMISSION_REQUEST" and self.auto_permit is not None:
            grant = codec.make("ACW_PERMISSION_GRANT", task_id=f["task_id"], agent_id=f["agent_id"],
                               granted=int(self.auto_permit))
            asyncio.get_running_loop().create_task(self.ep.send_acked(grant, f["_src"]))

    def _agents(self) -> list[tuple[int, int]]:
        assert self.ep is not None
        return [k for k, p in self.ep.peers.items() if k[1] == COMPANION_COMPID and p.alive]

    def _beacon(self) -> None:
        if not self.beaconing or self.ep is None:
            return
        for peer in self._agents():
            self.ep.send(codec.make("ACW_PLANNER_BEACON", target_system=peer[0], target_component=peer[1],
                                    time_usec=int(self.clock.now() * 1e6), plan_version=self.plan_version,
                                    mission_over=int(self.mission_over), session=1), peer)
            self._send_traffic(peer)

    def send_traffic_now(self, sysid: int) -> None:
        """The picture at once (it goes out every beacon anyway): a frame sent after it — a
        queue — finds the companion with this picture."""
        self._send_traffic((sysid, COMPANION_COMPID))

    def _send_traffic(self, peer: tuple[int, int]) -> None:
        assert self.ep is not None
        entries = [e if isinstance(e, codec.TrafficEntry) else codec.TrafficEntry(*e) for e in self.traffic]
        for msg in codec.pack_traffic(entries, peer, int(self.clock.now() * 1e6), echo_seq=self.echo.get(peer, 0)):
            self.ep.send(msg, peer)

    async def wait_agent(self, sysid: int, timeout: float = 30.0) -> tuple[int, int]:
        await self.wait_for("ACW_AGENT_BEACON", lambda f: f["_src"][0] == sysid, timeout)
        return (sysid, COMPANION_COMPID)

    async def send_queue(self, sysid: int, version: int, entries: list[Assignment]) -> None:
        assert self.xfer is not None
        self.plan_version += 1
        await self.xfer.send_queue((sysid, COMPANION_COMPID), version, entries)

    async def send_mission_over(self, sysid: int) -> None:
        self.mission_over = True
        await self.ep.send_acked(codec.make("ACW_MISSION_OVER", reason="operator"), (sysid, COMPANION_COMPID))

    async def move_human(self, human: str, pos: tuple[float, float, float]) -> None:
        """Human-target poses (thesis's Human Tracker), to every companion, a few times."""
        for _ in range(3):
            self.ep.broadcast(codec.make("ACW_HUMAN_POSE", time_usec=int(self.clock.now() * 1e6), human_id=human,
                                         x=pos[0], y=pos[1], z=pos[2]), compid=COMPANION_COMPID)
            await asyncio.sleep(0.02)

    def messages(self, name: str, pred: Callable[[dict], bool] | None = None) -> list[dict]:
        return [f for n, f in self.received if n == name and (pred is None or pred(f))]

    async def wait_for(self, name: str, pred: Callable[[dict], bool] | None = None, timeout: float = 30.0,
                       start: int = 0) -> dict:
        """The first recorded `name` message (from index `start` on) matching `pred` (wall timeout)."""
        loop = asyncio.get_running_loop()
        deadline = loop.time() + timeout
        while True:
            for n, f in self.received[start:]:
                if n == name and (pred is None or pred(f)):
                    return f
            if loop.time() > deadline:
                raise TimeoutError(f"no {name} matching within {timeout} s; got "
                                   f"{[(n, f.get('task_id')) for n, f in self.received if n != 'ACW_BT_STATUS' and n != 'ACW_AGENT_BEACON'][-10:]}")
            await asyncio.sleep(0.02)
