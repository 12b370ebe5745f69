"""The companion test rig: the real SITL stub (in this process, so tests can read the vehicle's
state), a scripted GCS stand-in on the real link layer, and `acw agent` as a real process
flying the stub through MAVSDK over real UDP. Ports come from the `port_offset` fixture."""

from __future__ import annotations

import asyncio
import math
import os
import signal
import sys
from collections.abc import Callable
from dataclasses import replace
from pathlib import Path
from typing import Any

import pytest
import yaml
from gcs_standin import GcsStandIn  # tests/onboard is on sys.path (no __init__.py)

from acw.config import fleet_to_dict, parse_planner
from acw.journal import read_records
from acw.link.codec import unpack_bt_states
from acw.link.keys import load_key
from acw.simctl import set_param
from onboard.bt.loader import default_tree_path, load_tree
from onboard.bt.nodes import registry
from onboard.bt.status import tree_hash
from sitl_stub.server import Stub, StubConfig

TREE = load_tree(default_tree_path(), registry(None))  # node order of ACW_BT_STATUS


class _Msg:
    """codec.unpack_bt_states wants message attributes; the stand-in records dicts."""

    def __init__(self, f: dict[str, Any]) -> None:
        self.node_count, self.first, self.states = f["node_count"], f["first"], f["states"]


SPEEDUP = 20.0
# At K=20 the thesis's 5 s planner time-out is 0.25 wall seconds: a busy 2-core machine stalls
# longer than that. The tests give the link 20 sim seconds (1 wall second) instead.
BEACON_TIMEOUT = 20.0
REPO = Path(__file__).resolve().parents[2]


class Rig:
    def __init__(self, world, fleet, planner_config, key_file: Path, tmp: Path, speedup: float = SPEEDUP) -> None:
        self.world, self.fleet, self.planner = world, fleet, planner_config
        self.key_file, self.key = key_file, load_key(key_file)
        self.tmp, self.speedup = tmp, speedup
        self.vehicle = fleet.vehicles[0]
        self.stub: Stub | None = None
        self.gcs: GcsStandIn | None = None
        self.proc: asyncio.subprocess.Process | None = None
        self.journal = tmp / "agent.jsonl"
        self.bt_log = tmp / "bt.log"
        self.out = tmp / "agent.out"
        self.fleet_file = tmp / "fleet.yaml"
        self.fleet_file.write_text(yaml.safe_dump(fleet_to_dict(fleet)))
        self.planner_file = tmp / "planner.yaml"
        data = yaml.safe_load((REPO / "config" / "planner.yaml").read_text())
        data["timing"]["beacon_timeout"] = BEACON_TIMEOUT
        self.planner_file.write_text(yaml.safe_dump(data))
        self.planner = parse_planner(data, self.planner_file)

    async def start(self, *, permit: bool | None = True, agent_args: list[str] | None = None,
                    battery: float | None = None, params: dict[str, float] | None = None) -> Rig:
        self.stub = await Stub(StubConfig(self.world, self.fleet, key=self.key, speedup=self.speedup,
                                          vehicles=1)).start()
        if battery is not None:  # before the companion starts (Code 5.1's initial state)
            self.sim.set_param("SIM_BAT_LEVEL", battery)
        for name, value in (params or {}).items():  # SIM_* knobs the vehicle has from the start
            self.sim.set_param(name, value)
        self.gcs = await self.start_gcs(permit)
        await self.start_agent(agent_args or [])
        await self.gcs.wait_agent(self.vehicle.sysid, timeout=30)
        await self.wait_event("ready", timeout=30)
        return self

    async def start_gcs(self, permit: bool | None = True) -> GcsStandIn:
        self.gcs = await GcsStandIn(self.fleet.gcs_port, self.key, self.speedup, auto_permit=permit,
                                    loss_timeout=BEACON_TIMEOUT).start()
        return self.gcs

    async def start_agent(self, extra: list[str]) -> None:
        cmd = [sys.executable, "-m", "onboard", "--id", self.vehicle.id, "--fleet", str(self.fleet_file),
               "--speedup", str(self.speedup), "--key", str(self.key_file), "--journal", str(self.journal),
               "--bt-log", str(self.bt_log), "--planner-config", str(self.planner_file), *extra]
        self._out = open(self.out, "wb")
        env = dict(os.environ, PYTHONPATH=str(REPO))
        self.proc = await asyncio.create_subprocess_exec(*cmd, stdout=self._out, stderr=asyncio.subprocess.STDOUT,
                                                         cwd=REPO, env=env)

    async def stop(self) -> None:
        if self.proc and self.proc.returncode is None:
            self.proc.send_signal(signal.SIGTERM)
            try:
                await asyncio.wait_for(self.proc.wait(), 10)
            except TimeoutError:
                self.proc.kill()
                await self.proc.wait()
        if getattr(self, "_out", None):
            self._out.close()
        if self.gcs:
            await self.gcs.stop()
        if self.stub:
            await self.stub.stop()

    # -- what happened ---------------------------------------------------------------

    def events(self, name: str | None = None) -> list[dict[str, Any]]:
        return read_records(self.journal, name)

    def lines(self) -> list[str]:
        return [e["text"] for e in self.events("console")]

    def lines_since(self, mark: int) -> list[str]:
        return [e["text"] for e in self.events()[mark:] if e["event"] == "console"]

    def mark(self) -> int:
        """Position in the journal, to wait only for what happens next."""
        return len(self.events())

    async def wait_event(self, name: str, pred: Callable[[dict], bool] | None = None, *, timeout: float = 60.0,
                         since: int = 0) -> dict[str, Any]:
        loop = asyncio.get_running_loop()
        deadline = loop.time() + timeout
        while True:
            for rec in self.events()[since:]:
                if rec["event"] == name and (pred is None or pred(rec)):
                    return rec
            if self.proc and self.proc.returncode is not None and name != "stop":
                raise AssertionError(f"agent exited ({self.proc.returncode}) waiting for {name}:\n{self.tail()}")
            if loop.time() > deadline:
                raise TimeoutError(f"no {name} event within {timeout} s:\n{self.tail()}")
            await asyncio.sleep(0.05)

    async def wait_line(self, text: str, *, timeout: float = 60.0, since: int = 0) -> dict[str, Any]:
        return await self.wait_event("console", lambda r: text in r["text"], timeout=timeout, since=since)

    def tail(self, n: int = 40) -> str:
        return "\n".join(self.lines()[-n:])

    # -- the tree, as the GCS sees it (ACW_BT_STATUS) ------------------------------------

    def running_nodes(self, msg: dict[str, Any] | None = None) -> list[str]:
        """Names of the RUNNING nodes (root first) in the last BT status the GCS received."""
        msg = msg or self.gcs.messages("ACW_BT_STATUS")[-1]
        assert msg["tree_hash"] == tree_hash(TREE) and msg["node_count"] == len(TREE.nodes)
        states = unpack_bt_states(_Msg(msg))
        return [n.name for n, st in zip(TREE.nodes, states) if st == 1]

    async def wait_running(self, *names: str, timeout: float = 30.0) -> list[str]:
        """Wait until the GCS's view of the tree has all `names` RUNNING; the running branch."""
        start = 0
        loop = asyncio.get_running_loop()
        deadline = loop.time() + timeout
        while True:
            msgs = self.gcs.messages("ACW_BT_STATUS")
            for m in msgs[start:]:
                branch = self.running_nodes(m)
                if all(n in branch for n in names):
                    return branch
            start = len(msgs)
            if loop.time() > deadline:
                raise TimeoutError(f"{names} not all RUNNING within {timeout} s; last: {self.running_nodes()}")
            await asyncio.sleep(0.05)

    # -- the vehicle, as the stub sees it --------------------------------------------------

    @property
    def sim(self):
        return self.stub.vehicle(self.vehicle.id)

    def distance_to(self, p) -> float:
        return math.hypot(self.sim.pos[0] - p[0], self.sim.pos[1] - p[1])

    async def set_param(self, name: str, value: float) -> float:
        """The stub's battery faker, over MAVLink (PARAM_SET on the vehicle's GCS link)."""
        return await set_param(self.vehicle, name, value, key=self.key)


@pytest.fixture
async def rig(world, fleet, planner_config, key_file, tmp_path, request):
    start = getattr(request, "param", None)  # parametrize(indirect) with a start place
    if start:
        v = replace(fleet.vehicles[0], start=world.place(start), start_place=start)
        fleet = replace(fleet, vehicles=(v, *fleet.vehicles[1:]))
    r = Rig(world, fleet, planner_config, key_file, tmp_path)
    try:
        yield r
    finally:
        await r.stop()
