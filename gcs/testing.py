"""Test doubles for the GCS tests and benchmarks: a scripted companion on the real link layer,
`acw gcs` run as a process with its journal read back, the operator CLI run as a process.

Why scripted: the GCS tests decide when a task ends, when a battery fails and when an
agent dies, without depending on the onboard companion's flight timing. It beacons like
the real one (ACW_AGENT_BEACON at 1 Hz), takes queues through the real list transfer,
and reports results/images/battery/permission with acknowledged messages.
"""

from __future__ import annotations

import asyncio
import json
import os
import random
import signal
import subprocess
import sys
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any, NamedTuple

from acw.config import Vehicle
from acw.link import COMPANION_COMPID, GCS_COMPID, GCS_SYSID, Endpoint, LinkTimings, codec
from acw.link.transfer import ListTransfers
from acw.separation import MoveState
from acw.simclock import SimClock
from acw.tasks import Assignment, TaskOutcome

GCS = (GCS_SYSID, GCS_COMPID)
ROOT = Path(__file__).resolve().parents[1]
PY = sys.executable


class Picture(NamedTuple):
    """One whole ACW_TRAFFIC picture as a scripted companion received it."""

    beacons: int  # ACW_PLANNER_BEACONs received before it
    echo: int  # its echo_seq
    time_usec: int  # the picture's time: the same in every companion's copy of one picture
    entries: list[codec.TrafficEntry]


class ScriptedCompanion:
    def __init__(self, vehicle: Vehicle, gcs_port: int, key: bytes | None, speedup: float) -> None:
        self.v = vehicle
        self.gcs = ("127.0.0.1", gcs_port)
        self.key = key
        self.clock = SimClock(speedup)
        self.queue: list[Assignment] = []
        self.version = 0
        self.received: list[tuple[int, list[str]]] = []  # every queue delivered (version, ids)
        self.received_at: dict[int, float] = {}  # version -> wall time (time.time()) it was held whole
        self.battery_enough = True
        self.session = random.getrandbits(32) or 1
        self.mission_over = False
        self.permissions: list[str] = []
        self.humans: dict[str, tuple[float, float, float]] = {}
        self.traffic: dict[int, codec.TrafficEntry] = {}  # the last whole picture (ACW_TRAFFIC), by sysid
        self.echo_seq: int | None = None  # its echo of our intent's seq (None: no picture yet)
        # Every whole picture in arrival order. One relayed at once (not at the beat) follows
        # the previous picture with no planner beacon in between: the beat sends the beacon first.
        self.pictures: list[Picture] = []
        self._parts: tuple[int, list[codec.TrafficEntry]] = (-1, [])
        self._intent: tuple[tuple[float, float, float], MoveState, int, int] | None = None
        self.planner_beacons = 0
        self.changed = asyncio.Event()
        self.ep: Endpoint | None = None
        self.beaconing = True

    async def start(self) -> ScriptedCompanion:
        self.ep = await Endpoint.client(self.gcs, bind=("127.0.0.1", 0), sysid=self.v.sysid, compid=COMPANION_COMPID,
                                        signing_key=self.key, clock=self.clock, timings=LinkTimings(),
                                        name=f"scripted-{self.v.id}")
        self.lists = ListTransfers(self.ep)
        self.lists.on_queue(self._on_queue)
        self.ep.subscribe("ACW_PLANNER_BEACON", self._on_planner_beacon)
        self.ep.subscribe("ACW_MISSION_OVER", self._on_mission_over)
        self.ep.subscribe("ACW_PERMISSION_GRANT", self._on_permission)
        self.ep.subscribe("ACW_HUMAN_POSE", self._on_human)
        self.ep.subscribe("ACW_TRAFFIC", self._on_traffic)
        self.ep.every(1.0, self._beacon)
        return self

    async def stop(self) -> None:
        """Like killing the companion: it just goes silent."""
        if self.ep:
            self.lists.close()
            await self.ep.close()
            self.ep = None

    def _beacon(self) -> None:
        if not self.beaconing or self.ep is None:
            return
        self.ep.send(codec.make(
            "ACW_AGENT_BEACON", agent_id=self.v.id, acw_type=codec.acw_type_to_wire(self.v.type),
            state=0, queue_version=self.version, battery_enough=int(self.battery_enough), tool="",
            current_task=self.queue[0].id if self.queue else "", session=self.session,
            time_usec=int(self.clock.now() * 1e6)))
        self._send_intent()

    def _poke(self) -> None:
        self.changed.set()
        self.changed = asyncio.Event()

    def _on_queue(self, peer: Any, version: int, entries: list[Assignment]) -> None:
        self.received_at[version] = time.time()
        self.queue = list(entries)
        self.version = version
        self.received.append((version, [e.id for e in entries]))
        self._poke()

    def _on_planner_beacon(self, msg: Any) -> None:
        self.planner_beacons += 1
        if msg.mission_over and not self.mission_over:
            self._on_mission_over(msg)

    def _on_mission_over(self, msg: Any) -> None:
        if self.mission_over:
            return
        self.mission_over = True
        self.queue = []
        # BackToStation then the process ends (Code 5.23): stop beaconing after a while.
        asyncio.get_running_loop().call_later(self.clock.wall(2.0), self._land_and_exit)
        self._poke()

    def _land_and_exit(self) -> None:
        self.beaconing = False

    def _on_human(self, msg: Any) -> None:
        self.humans[codec.text(msg, "human_id")] = (msg.x, msg.y, msg.z)
        self._poke()

    def _on_traffic(self, msg: Any) -> None:
        """A picture's parts share its time_usec; it counts once its last part arrived."""
        if msg.part == 0 or msg.time_usec != self._parts[0]:
            self._parts = (msg.time_usec, [])
        self._parts[1].extend(codec.unpack_traffic(msg))
        if msg.part + 1 < msg.parts:
            return
        entries = self._parts[1]
        self.traffic = {e.sysid: e for e in entries}
        self.echo_seq = int(msg.echo_seq)
        self.pictures.append(Picture(self.planner_beacons, self.echo_seq, int(msg.time_usec), entries))
        self._poke()

    def intent(self, goal: tuple[float, float, float], state: MoveState = MoveState.MOVING, seq: int = 0,
               priority: int = 0) -> None:
        """Announce a set-point, as the companion's flight code does (ACW_INTENT, then with
        every beacon)."""
        self._intent = (goal, state, seq, priority)
        self._send_intent()

    def _send_intent(self) -> None:
        if self._intent is None or self.ep is None:
            return
        goal, state, seq, priority = self._intent
        self.ep.send(codec.make("ACW_INTENT", time_usec=int(self.clock.now() * 1e6), x=goal[0], y=goal[1],
                                z=goal[2], state=int(state), seq=seq & 0xFFFF, priority=priority))

    async def blocked(self, task_id: str, blocker: int, goal: tuple[float, float, float], held: float) -> None:
        """Report a hold longer than max_hold (ACW_BLOCKED); returns once the GCS acknowledged it."""
        assert self.ep
        await self.ep.send_acked(codec.make("ACW_BLOCKED", target_system=GCS[0], target_component=GCS[1],
                                            task_id=task_id, blocker=blocker, x=goal[0], y=goal[1], z=goal[2],
                                            held=held))

    def _on_permission(self, msg: Any) -> None:
        self.permissions.append(codec.text(msg, "task_id"))
        self._poke()

    @property
    def ids(self) -> list[str]:
        return [e.id for e in self.queue]

    async def wait_for(self, pred: Callable[[ScriptedCompanion], bool], timeout: float = 10.0) -> None:
        deadline = time.monotonic() + timeout
        while not pred(self):
            left = deadline - time.monotonic()
            if left <= 0:
                raise AssertionError(f"{self.v.id}: condition not met in {timeout} s; queue {self.ids}, "
                                     f"received {self.received[-3:]}")
            try:
                await asyncio.wait_for(self.changed.wait(), min(left, 0.2))
            except TimeoutError:
                pass

    async def wait_queue(self, ids: list[str], timeout: float = 10.0) -> None:
        await self.wait_for(lambda c: c.ids == ids, timeout)

    async def result(self, task_id: str, outcome: TaskOutcome = TaskOutcome.SUCCESS, cause: str = "") -> None:
        assert self.ep
        if outcome is TaskOutcome.SUCCESS:
            self.queue = [e for e in self.queue if e.id != task_id]  # the companion pops it (Code 4.5)
        await self.ep.send_acked(codec.make("ACW_TASK_RESULT", target_system=GCS[0], target_component=GCS[1],
                                            task_id=task_id, queue_version=self.version, outcome=int(outcome),
                                            cause=cause))

    async def image(self, task_id: str, waypoint: tuple[float, float, float],
                    position: tuple[float, float, float] | None = None) -> None:
        """Report an inspection waypoint imaged (ACW_IMAGE_TAKEN, as TakeImage does); returns once
        the GCS acknowledged it."""
        assert self.ep
        x, y, z = position if position is not None else waypoint
        await self.ep.send_acked(codec.make("ACW_IMAGE_TAKEN", target_system=GCS[0], target_component=GCS[1],
                                            task_id=task_id, queue_version=self.version, wp_x=waypoint[0],
                                            wp_y=waypoint[1], wp_z=waypoint[2], x=x, y=y, z=z,
                                            time_usec=int(self.clock.now() * 1e6)))

    async def battery(self, enough: bool) -> None:
        assert self.ep
        self.battery_enough = enough
        if not enough:
            halted = self.queue[:1]
            self.queue = []  # emergency protocol: empty the queue, recharge
            for e in halted:
                await self.result(e.id, TaskOutcome.HALTED, "battery")
        await self.ep.send_acked(codec.make("ACW_BATTERY_ENOUGH", target_system=GCS[0], target_component=GCS[1],
                                            enough=int(enough), remaining=0.5, required=0.6))

    async def ask_permission(self, task_id: str) -> None:
        assert self.ep
        await self.ep.send_acked(codec.make("ACW_PERMISSION_REQUEST", target_system=GCS[0], target_component=GCS[1],
                                            task_id=task_id, agent_id=self.v.id, tool="hammer",
                                            human="human_target_2"))


# ---------------------------------------------------------------- the GCS process


class GcsProcess:
    """`acw gcs` as a real process, with its journal read back as it grows."""

    def __init__(self, tmp: Path, port: int, *, key_file: Path | None, speedup: float, policy: str = "thesis",
                 db: Path | None = None, extra: list[str] | None = None, planner_config: Path | None = None) -> None:
        self.tmp, self.port, self.key_file, self.speedup = tmp, port, key_file, speedup
        self.db = db or tmp / "gcs.db"
        self.journal = tmp / f"journal-{port}-{time.monotonic_ns()}.jsonl"
        self.args = [PY, "-m", "acw_cli", "gcs", "--port", str(port), "--db", str(self.db), "--policy", policy,
                     "--speedup", str(speedup), "--journal", str(self.journal), "--tlog", str(tmp / "gcs.tlog")]
        self.args += ["--key", str(key_file)] if key_file else ["--insecure"]
        if planner_config:
            self.args += ["--planner-config", str(planner_config)]
        self.args += extra or []
        self.proc: subprocess.Popen | None = None
        self._seen = 0

    def start(self) -> GcsProcess:
        self.out = open(self.tmp / f"gcs-{self.port}.out", "ab")
        self.proc = subprocess.Popen(self.args, stdout=self.out, stderr=subprocess.STDOUT, cwd=ROOT)
        return self

    def events(self) -> list[dict[str, Any]]:
        if not self.journal.exists():
            return []
        out = []
        for line in self.journal.read_text().splitlines():
            try:
                out.append(json.loads(line))
            except ValueError:
                pass
        return out

    async def wait_event(self, name: str, pred: Callable[[dict], bool] = lambda e: True, timeout: float = 15.0,
                         after: int = 0) -> dict[str, Any]:
        """The first journal event `name` (index >= after) matching pred."""
        deadline = time.monotonic() + timeout
        while True:
            evs = self.events()
            for e in evs[after:]:
                if e.get("event") == name and pred(e):
                    return e
            if self.proc and self.proc.poll() is not None and name != "gcs_exit":
                raise AssertionError(f"acw gcs exited with {self.proc.returncode}; output:\n{self.output()}")
            if time.monotonic() > deadline:
                raise AssertionError(f"no journal event {name!r} in {timeout} s; last: {evs[-5:]}")
            await asyncio.sleep(0.02)

    def mark(self) -> int:
        return len(self.events())

    def output(self) -> str:
        return (self.tmp / f"gcs-{self.port}.out").read_text(errors="replace")

    def kill9(self) -> None:
        assert self.proc
        os.kill(self.proc.pid, signal.SIGKILL)
        self.proc.wait()

    def stop(self) -> None:
        if self.proc and self.proc.poll() is None:
            self.proc.terminate()
            try:
                self.proc.wait(5)
            except subprocess.TimeoutExpired:
                self.proc.kill()
                self.proc.wait()
        if getattr(self, "out", None):
            self.out.close()


async def cli(*args: str, port: int, key_file: Path | None, timeout: float = 5.0) -> tuple[int, str, str]:
    """Run the real operator CLI (`acw ...`) without blocking the event loop."""
    conn = ["--gcs", f"127.0.0.1:{port}", "--timeout", str(timeout)]
    conn += ["--key", str(key_file)] if key_file else ["--insecure"]
    p = await asyncio.create_subprocess_exec(PY, "-m", "acw_cli", *args, *conn, cwd=ROOT,
                                             stdout=asyncio.subprocess.PIPE, stderr=asyncio.subprocess.PIPE)
    out, err = await p.communicate()
    return p.returncode or 0, out.decode(), err.decode()
