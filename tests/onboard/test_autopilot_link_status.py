"""The companion's autopilot link reaches the operator: a real companion (`acw agent`) flies the
real stub through MAVSDK and beacons to a real GCS (`acw gcs`).

- The stub cuts only the API link (SIM_LINK_MASK 2, set over the vehicle's GCS link as
  `acw sitl-ctl` does): the companion no longer hears its autopilot (MAVSDK loses it) while the
  GCS still hears the companion.
- The stub stops streaming positions alone (heartbeats go on): the companion's watchdog calls
  the telemetry frozen.

Each time the GCS's status document (`GcsClient.status()`, `acw status`) shows the agent's
autopilot link as not ok within a bounded time, the GCS journals the change once, and the
document says "ok" again once the fault is undone."""

from __future__ import annotations

import asyncio
import time
from collections.abc import Callable
from typing import Any

import pytest
import yaml

from acw.simparams import SIM_LINK_CUT
from console.client import GcsClient
from gcs.testing import GcsProcess, cli
from sitl_stub import autopilot as stub_autopilot
from sitl_stub.server import Stub, StubConfig

pytestmark = pytest.mark.timeout(240)
GLOBAL_POSITION_INT = 33

API_LINK = 2  # SIM_LINK_MASK: the faults apply to the companion's link only
# Wall seconds for the companion to notice (MAVSDK's heartbeat time-out, or the adapter's
# TELEMETRY_STALE watchdog), beacon it and the GCS to show it, on a loaded machine.
NOTICE = 30.0
# Sim seconds of planner/beacon silence before either side gives up on the other: long enough
# that a stalled 2-core machine does not lose the companion in the middle of the test.
BEACON_TIMEOUT = 120.0


async def agent_when(client: GcsClient, aid: str, pred: Callable[[dict[str, Any]], bool],
                     timeout: float) -> dict[str, Any]:
    """The agent's entry of the first status document that satisfies pred (polled)."""
    deadline = time.monotonic() + timeout
    while True:
        a = next(x for x in (await client.status())["agents"] if x["id"] == aid)
        if pred(a):
            return a
        if time.monotonic() > deadline:
            raise AssertionError(f"{aid} never matched within {timeout} s; last: {a}")
        await asyncio.sleep(0.1)


async def warned(client: GcsClient, rig: Any, gcs: GcsProcess, mark: int, state: str) -> None:
    """The document, the journal and `acw status` all say the autopilot link is `state`."""
    aid = rig.vehicle.id
    a = await agent_when(client, aid, lambda a: a["autopilot_link"] != "ok", NOTICE)
    assert a["autopilot_link"] == state
    assert a["connected"]  # the companion is still heard: only its autopilot link is down
    failed = await gcs.wait_event("autopilot_link_failed", lambda e: e["id"] == aid, after=mark)
    assert failed["state"] == state and failed["was"] == "ok"
    code, out, err = await cli("status", port=rig.fleet.gcs_port, key_file=rig.key_file)
    assert code == 0, err
    assert f"WARNING: autopilot link {state.replace('_', ' ')}" in out


async def cleared(client: GcsClient, rig: Any, gcs: GcsProcess, mark: int) -> None:
    aid = rig.vehicle.id
    a = await agent_when(client, aid, lambda a: a["autopilot_link"] == "ok", NOTICE)
    assert a["connected"]
    await gcs.wait_event("autopilot_link_recovered", lambda e: e["id"] == aid, after=mark)
    code, out, err = await cli("status", port=rig.fleet.gcs_port, key_file=rig.key_file)
    assert code == 0 and "WARNING" not in out, out + err


async def test_autopilot_link_faults_show_in_status_and_clear(rig, tmp_path, monkeypatch) -> None:
    data = yaml.safe_load(rig.planner_file.read_text())
    data["timing"]["beacon_timeout"] = BEACON_TIMEOUT
    rig.planner_file.write_text(yaml.safe_dump(data))
    aid = rig.vehicle.id
    rig.stub = await Stub(StubConfig(rig.world, rig.fleet, key=rig.key, speedup=rig.speedup, vehicles=1)).start()
    gcs = GcsProcess(tmp_path, rig.fleet.gcs_port, key_file=rig.key_file, speedup=rig.speedup,
                     planner_config=rig.planner_file).start()
    try:
        await gcs.wait_event("listening")
        await rig.start_agent([])
        await rig.wait_event("ready", timeout=60)
        async with GcsClient("127.0.0.1", rig.fleet.gcs_port, key=rig.key, timeout=5) as client:
            a = await agent_when(client, aid, lambda a: a["connected"], 30)
            assert a["autopilot_link"] == "ok"
            mark = gcs.mark()

            # Nothing comes over a cut link, heartbeats neither: MAVSDK's heartbeat time-out
            # (shorter than the watchdog's TELEMETRY_STALE) loses the vehicle.
            await rig.set_param("SIM_LINK_MASK", API_LINK)
            await rig.set_param(SIM_LINK_CUT, 1)
            await warned(client, rig, gcs, mark, "lost")
            await rig.set_param(SIM_LINK_CUT, 0)
            await cleared(client, rig, gcs, mark)

            # Heartbeats go on, positions stop (both links): the companion's watchdog.
            second = gcs.mark()
            build = stub_autopilot.Autopilot._build
            monkeypatch.setattr(stub_autopilot.Autopilot, "_build",
                                lambda self, mid: None if mid == GLOBAL_POSITION_INT else build(self, mid))
            await warned(client, rig, gcs, second, "telemetry_frozen")
            assert rig.events("telemetry_frozen")  # the companion's own journal says why
            monkeypatch.setattr(stub_autopilot.Autopilot, "_build", build)
            await cleared(client, rig, gcs, second)
        # One event when it turned on, one when it cleared: not one per beacon.
        changes = [(e["event"], e.get("state", e.get("was"))) for e in gcs.events()[mark:]
                   if e.get("event", "").startswith("autopilot_link_") and e.get("id") == aid]
        assert changes == [("autopilot_link_failed", "lost"), ("autopilot_link_recovered", "lost"),
                           ("autopilot_link_failed", "telemetry_frozen"),
                           ("autopilot_link_recovered", "telemetry_frozen")], changes
    finally:
        gcs.stop()
