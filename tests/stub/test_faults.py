"""Fault injection at run time over MAVLink: link cut (MAVSDK loses the system and gets it
back), packet loss, latency; the control channel keeps working through a cut; offboard
loss failover."""

from __future__ import annotations

import asyncio
import contextlib
import time

import pytest
from pymavlink.dialects.v20 import common as M
from stubkit import mavsdk_drone, running_stub

from acw.simctl import ParamClient
from sitl_stub.px4 import Mode

pytestmark = pytest.mark.timeout(90)


async def connection_changes(system, want: bool, timeout: float) -> float:
    """Wall seconds until MAVSDK reports is_connected == want (a cheap state read, polled)."""
    t0 = time.monotonic()
    while await system.is_connected() != want:
        if time.monotonic() - t0 > timeout:
            raise TimeoutError(f"MAVSDK is_connected never became {want}")
        await asyncio.sleep(0.05)
    return time.monotonic() - t0


async def test_link_cut_loses_and_regains_mavsdk(world, fleet, key, gcs):
    async with running_stub(world, fleet, key=key, vehicles=2) as stub:
        v = fleet.vehicles[1]
        async with mavsdk_drone(v) as d, ParamClient(key) as ctl:
            assert await d.system.is_connected()
            await ctl.set(v, "SIM_LINK_CUT", 1)  # answered although the link is now cut
            assert stub.link(v.id, "api").fault.cut and stub.link(v.id, "gcs").fault.cut
            await connection_changes(d.system, False, 10)
            tx = stub.link(v.id, "api").stats.tx_dropped
            assert tx > 0
            # The other vehicle is untouched; the cut one is silent on the GCS link too.
            gcs.drain()
            hbs: list[int] = []
            await gcs.wait_for(lambda m: m.get_type() == "HEARTBEAT" and (hbs.append(m.get_srcSystem()) or hbs.count(1) >= 3), 5)
            assert v.sysid not in hbs
            assert await ctl.get(v, "SIM_LINK_CUT") == 1
            await ctl.set(v, "SIM_LINK_CUT", 0)
            await connection_changes(d.system, True, 10)
            assert await d.first(d.telemetry.subscribe_health_all_ok)
            # A timed cut restores itself (SIM_CUT_FOR, sim seconds: 100 s = 5 s wall at 20x,
            # longer than MAVSDK's 3 s heartbeat timeout).
            await ctl.set(v, "SIM_CUT_FOR", 100)
            await connection_changes(d.system, False, 10)
            await connection_changes(d.system, True, 10)
            assert not stub.link(v.id, "gcs").fault.cut
            kinds = [e["event"] for e in stub.journal.events if e.get("vehicle") == v.id]
            assert kinds.count("link_cut") == 2 and kinds.count("link_restored") == 2


async def test_packet_loss_and_latency(world, fleet, key, gcs):
    async with running_stub(world, fleet, key=key, vehicles=1, speedup=10) as stub:
        v = fleet.vehicles[0]
        async with ParamClient(key) as ctl:
            await gcs.wait_for(lambda m: m.get_type() == "HEARTBEAT", 5)
            link = stub.link(v.id, "gcs")
            await ctl.set(v, "SIM_PKT_LOSS", 50)
            before = (link.stats.tx_datagrams, link.stats.tx_dropped)
            await stub.run_for(10)
            sent = link.stats.tx_datagrams - before[0]
            dropped = link.stats.tx_dropped - before[1]
            assert sent > 50 and 0.3 < dropped / sent < 0.7
            await ctl.set(v, "SIM_PKT_LOSS", 0)
            await ctl.set(v, "SIM_LATENCY_MS", 3000)  # 3 sim s = 0.3 s wall at 10x, each way
            gcs.drain()
            t0 = time.monotonic()
            gcs.send(gcs.tx.command_long_encode(v.sysid, 1, 400, 0, 1, 0, 0, 0, 0, 0, 0), v)
            await gcs.wait_for(lambda m: m.get_type() == "COMMAND_ACK", 5)
            rtt = time.monotonic() - t0
            assert 0.55 < rtt < 1.5
            await ctl.set(v, "SIM_LATENCY_MS", 0)
            # SIM_LINK_MASK = 2: faults only on the API link, the GCS link stays clean.
            await ctl.set(v, "SIM_LINK_MASK", 2)
            await ctl.set(v, "SIM_LINK_CUT", 1)
            assert stub.link(v.id, "api").fault.cut and not link.fault.cut
            await gcs.wait_for(lambda m: m.get_type() == "HEARTBEAT", 5)


async def test_offboard_loss_fails_over_to_hold(world, fleet, key, gcs):
    async with running_stub(world, fleet, key=key, vehicles=1) as stub:
        v = fleet.vehicles[0]
        sim = stub.vehicle(v.id)
        await stub.wait_until(sim.ready, 30)  # PX4 refuses to arm during its boot-time checks
        assert await gcs.command(v, 400, 1) == 0
        assert await gcs.command(v, 22, *[float("nan")] * 7) == 0
        await stub.wait_until(lambda: sim.mode is Mode.HOLD and sim.in_air, 10)
        stop = asyncio.Event()

        async def stream() -> None:  # position setpoints at 20 Hz wall, like MAVSDK
            while not stop.is_set():
                gcs.send(gcs.tx.set_position_target_local_ned_encode(
                    0, v.sysid, 1, M.MAV_FRAME_LOCAL_NED, 0b110111111000, 12.0, -8.0, -3.0,
                    0, 0, 0, 0, 0, 0, 0, 0), v)
                with contextlib.suppress(asyncio.TimeoutError):
                    await asyncio.wait_for(stop.wait(), 0.05)

        task = asyncio.create_task(stream())
        await stub.wait_until(lambda: sim.setpoint.pos[0] is not None, 5)
        assert await gcs.command(v, M.MAV_CMD_DO_SET_MODE, 1, 6, 0) == 0
        await stub.wait_until(lambda: abs(sim.pos[1] - 12.0) < 0.05 and abs(sim.pos[0] + 8.0) < 0.05, 20)
        assert sim.mode is Mode.OFFBOARD
        stop.set()
        await task
        await stub.wait_until(lambda: sim.mode is not Mode.OFFBOARD, 5)
        assert sim.mode is Mode.HOLD and sim.in_air  # COM_OBL_RC_ACT = 5: Hold
        assert any(e["event"] == "offboard_lost" for e in stub.journal.events)
