"""The `px4` suite's rig: PX4 SITL (SIH) + `acw gcs` + `acw agent --id uav_1`, all real
processes on PX4's own ports, driven through the operator CLI. Every process is stopped in
the finalizer, PX4 last (the companion lands the vehicle first)."""

from __future__ import annotations

import asyncio
import json
import time
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import pytest
import yaml

from acw.config import load_world
from acw.link.keys import generate_key
from acw.status import StatusDocument
from acw.world import World
from campaign.ports import PortLease, lease
from gcs.testing import GcsProcess, cli
from tests.px4.px4kit import AgentProcess, Home, Px4Sitl, fleet_file, planner_file, px4_binary, world_around

GCS_PORT = 14550


class Mission:
    """One run: PX4 instance 0, the GCS, the companion of uav_1, the operator CLI."""

    def __init__(self, tmp: Path, binary: Path) -> None:
        self.tmp, self.binary = tmp, binary
        self.px4: Px4Sitl | None = None
        self.gcs: GcsProcess | None = None
        self.agent: AgentProcess | None = None
        self.home: Home | None = None
        self.world: World | None = None
        self._lease: PortLease | None = None

    async def start(self, *, energy: dict[str, float] | None = None) -> Mission:
        # PX4's ports are fixed: hold acw's offset 0 (GCS 14550, API 14540, PX4's 14580/18570).
        self._lease = lease(1, preferred=0)
        self.px4 = Px4Sitl(self.binary, self.tmp).start()
        self.home = self.px4.wait_ready()
        world_path, fleet_path, planner_path = self.tmp / "world.yaml", self.tmp / "fleet.yaml", self.tmp / "planner.yaml"
        world_path.write_text(yaml.safe_dump(world_around(self.home)))
        fleet_path.write_text(yaml.safe_dump(fleet_file()))
        planner_path.write_text(yaml.safe_dump(planner_file(energy)))
        self.world = load_world(world_path)
        self.key = generate_key(self.tmp / "signing.key")
        files = ["--world", str(world_path), "--fleet", str(fleet_path)]
        self.gcs = GcsProcess(self.tmp, GCS_PORT, key_file=self.key, speedup=1.0, planner_config=planner_path,
                              extra=files).start()
        await self.gcs.wait_event("listening")
        self.agent = AgentProcess(self.tmp, ["--id", "uav_1", *files, "--planner-config", str(planner_path),
                                             "--key", str(self.key)]).start()
        await self.agent.wait_event("ready", timeout=90)
        await self.wait_status(lambda d: bool(d.agents) and d.agents[0].connected, "uav_1 connected", timeout=30)
        return self

    # -- the operator's side ----------------------------------------------------------

    async def acw(self, *args: str, timeout: float = 10.0) -> tuple[int, str, str]:
        return await cli(*args, port=GCS_PORT, key_file=self.key, timeout=timeout)

    async def ok(self, *args: str) -> str:
        rc, out, err = await self.acw(*args)
        assert rc == 0, f"acw {' '.join(args)} exited {rc}: {out}{err}"
        return out

    async def status(self) -> StatusDocument:
        return StatusDocument.from_dict(json.loads(await self.ok("status", "--json")))

    async def wait_status(self, pred: Any, what: str, timeout: float = 120.0) -> StatusDocument:
        deadline = time.monotonic() + timeout
        while True:
            doc = await self.status()
            if pred(doc):
                return doc
            if time.monotonic() > deadline:
                raise AssertionError(f"status never showed {what} within {timeout} s: {doc.to_dict()}")
            await asyncio.sleep(1.0)

    def task_state(self, doc: StatusDocument, tid: str) -> str:
        found = [t for t in doc.tasks if t.id == tid]
        return found[0].state.value if found else "absent"

    # -- teardown -----------------------------------------------------------------------

    def stop(self) -> dict[str, int | None]:
        codes: dict[str, int | None] = {}
        try:
            if self.agent:
                codes["agent"] = self.agent.stop()
        finally:
            try:
                if self.gcs:
                    self.gcs.stop()
                    codes["gcs"] = self.gcs.proc.returncode if self.gcs.proc else None
            finally:
                try:
                    if self.px4:
                        self.px4.stop()
                finally:
                    if self._lease:
                        self._lease.release()
        return codes

    def diagnostics(self) -> str:
        parts = []
        if self.agent:
            parts.append("--- companion journal (console) ---\n" + self.agent.tail(60))
        if self.px4:
            parts.append("--- px4.out (tail) ---\n" + "\n".join(self.px4.output().splitlines()[-60:]))
        return "\n".join(parts)


@pytest.fixture
def mission(tmp_path: Path, request: pytest.FixtureRequest) -> Iterator[Mission]:
    binary = px4_binary()
    assert binary is not None  # the module's skipif guards this
    m = Mission(tmp_path, binary)
    try:
        yield m
    finally:
        m.stop()
        rep = getattr(request.node, "rep_call", None)
        if rep is not None and rep.failed:
            print(m.diagnostics())


@pytest.hookimpl(hookwrapper=True)
def pytest_runtest_makereport(item: pytest.Item, call: pytest.CallInfo[None]) -> Iterator[None]:
    """Remember the call's outcome so the fixture can print the logs of a failed run."""
    outcome = yield
    rep = outcome.get_result()
    if rep.when == "call":
        item.rep_call = rep  # type: ignore[attr-defined]
