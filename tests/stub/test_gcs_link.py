"""The signed GCS link through pymavlink: heartbeats, ACKs, parameters, the battery faker,
signing (unsigned / forged / replayed frames dropped and counted) and NACKs."""

from __future__ import annotations

import asyncio
import math

import pytest
from pymavlink.dialects.v20 import common as M
from stubkit import GcsSocket, running_stub

from acw.link.signing import Signer, Verdict
from acw.px4 import decode as decode_custom_mode
from acw.simctl import ControlError, ParamClient, set_param
from sitl_stub.px4 import Mode

pytestmark = pytest.mark.timeout(60)


async def test_heartbeats_streams_and_signing(world, fleet, key, gcs):
    async with running_stub(world, fleet, key=key):
        seen: dict[int, set[str]] = {}

        def collect(m) -> bool:
            seen.setdefault(m.get_srcSystem(), set()).add(m.get_type())
            return all(len(seen.get(v.sysid, ())) >= 9 for v in fleet.vehicles)

        await gcs.wait_for(collect, 10)
        assert sorted(seen) == [v.sysid for v in fleet.vehicles]
        hb = await gcs.wait_for(lambda m: m.get_type() == "HEARTBEAT" and m.get_srcSystem() == 3)
        assert hb.get_srcComponent() == 1 and hb.type == M.MAV_TYPE_QUADROTOR
        assert hb.autopilot == M.MAV_AUTOPILOT_PX4 and hb.base_mode & M.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED
        assert decode_custom_mode(hb.custom_mode) == Mode.HOLD.value
        hb = await gcs.wait_for(lambda m: m.get_type() == "HEARTBEAT" and m.system_status == M.MAV_STATE_STANDBY)
        st = await gcs.wait_for(lambda m: m.get_type() == "SYS_STATUS"
                                and m.onboard_control_sensors_health & M.MAV_SYS_STATUS_PREARM_CHECK)
        for bit in (M.MAV_SYS_STATUS_SENSOR_3D_GYRO, M.MAV_SYS_STATUS_SENSOR_3D_ACCEL, M.MAV_SYS_STATUS_SENSOR_3D_MAG,
                    M.MAV_SYS_STATUS_SENSOR_GPS):
            assert st.onboard_control_sensors_present & st.onboard_control_sensors_health & bit
        assert gcs.rejected == 0  # everything the stub sent was validly signed


async def test_global_and_local_positions_agree(world, fleet, key, gcs):
    async with running_stub(world, fleet, key=key):
        v = fleet.vehicles[1]
        g = await gcs.wait_for(lambda m: m.get_type() == "GLOBAL_POSITION_INT" and m.get_srcSystem() == v.sysid)
        loc = await gcs.wait_for(lambda m: m.get_type() == "LOCAL_POSITION_NED" and m.get_srcSystem() == v.sysid)
        e, n, u = world.origin.to_enu(g.lat / 1e7, g.lon / 1e7, g.alt / 1000)
        assert math.dist((e, n, u), v.start) < 0.02
        assert (loc.x, loc.y, -loc.z) == pytest.approx((v.start[1], v.start[0], v.start[2]), abs=1e-3)
        home = await gcs.wait_for(lambda m: m.get_type() == "HOME_POSITION" and m.get_srcSystem() == v.sysid)
        assert (home.latitude, home.longitude) == (g.lat, g.lon)


async def test_commands_get_one_ack_each_with_px4_results(world, fleet, key, gcs):
    async with running_stub(world, fleet, key=key) as stub:
        v = fleet.vehicles[0]
        nan = float("nan")
        await stub.wait_until(lambda: stub.vehicle(v.id).ready(), 10)  # PX4's boot-time checks
        assert await gcs.command(v, M.MAV_CMD_COMPONENT_ARM_DISARM, 1) == M.MAV_RESULT_ACCEPTED
        assert await gcs.command(v, M.MAV_CMD_COMPONENT_ARM_DISARM, 1) == M.MAV_RESULT_ACCEPTED  # resend
        assert await gcs.command(v, M.MAV_CMD_NAV_TAKEOFF, nan, 0, 0, nan, nan, nan, nan) == M.MAV_RESULT_ACCEPTED
        await stub.wait_until(lambda: stub.vehicle(v.id).mode is Mode.HOLD and stub.vehicle(v.id).in_air, 10)
        assert stub.vehicle(v.id).z == pytest.approx(2.5, abs=0.06)  # MIS_TAKEOFF_ALT
        assert await gcs.command(v, M.MAV_CMD_COMPONENT_ARM_DISARM, 0) == M.MAV_RESULT_DENIED  # flying
        assert await gcs.command(v, 31337) == M.MAV_RESULT_UNSUPPORTED
        assert await gcs.command(v, M.MAV_CMD_DO_SET_MODE, 1, 3, 0) == M.MAV_RESULT_DENIED  # POSCTL, no RC
        assert await gcs.command(v, M.MAV_CMD_DO_SET_MODE, 1, 6, 0) == M.MAV_RESULT_TEMPORARILY_REJECTED  # no setpoints
        assert await gcs.command(v, M.MAV_CMD_DO_REPOSITION, -1, 1, 0, nan, 1000, 1000, nan) == M.MAV_RESULT_DENIED
        assert await gcs.command(v, M.MAV_CMD_DO_SET_MODE, nan, nan, nan) == M.MAV_RESULT_UNSUPPORTED
        # DO_REPOSITION as COMMAND_INT, MAV_FRAME_GLOBAL_INT (AMSL: the world's ground is at origin.alt)
        lat, lon, amsl = world.origin.to_geodetic((-8.0, 12.0, 4.0))
        gcs.drain()
        gcs.send(gcs.tx.command_int_encode(v.sysid, 1, M.MAV_FRAME_GLOBAL_INT, M.MAV_CMD_DO_REPOSITION,
                                           0, 0, -1, 1, 0, nan, int(lat * 1e7), int(lon * 1e7), amsl), v)
        ack = await gcs.wait_for(lambda m: m.get_type() == "COMMAND_ACK" and m.command == M.MAV_CMD_DO_REPOSITION)
        assert ack.result == M.MAV_RESULT_ACCEPTED and ack.target_system == 255 and ack.target_component == 190
        await stub.wait_until(lambda: math.dist(stub.vehicle(v.id).pos, (-8.0, 12.0, 4.0)) < 0.05, 10)
        # AUTOPILOT_VERSION on request
        gcs.drain()
        gcs.send(gcs.tx.command_long_encode(v.sysid, 1, M.MAV_CMD_REQUEST_MESSAGE, 0, 148, 0, 0, 0, 0, 0, 0), v)
        av = await gcs.wait_for(lambda m: m.get_type() == "AUTOPILOT_VERSION")  # PX4: the message, then the ACK
        ack = await gcs.wait_for(lambda m: m.get_type() == "COMMAND_ACK")
        assert ack.command == M.MAV_CMD_REQUEST_MESSAGE and ack.result == M.MAV_RESULT_ACCEPTED
        assert av.capabilities & M.MAV_PROTOCOL_CAPABILITY_MAVLINK2
        assert await gcs.command(v, M.MAV_CMD_REQUEST_MESSAGE, 397) == M.MAV_RESULT_UNSUPPORTED


async def test_parameters_read_set_list(world, fleet, key, gcs):
    async with running_stub(world, fleet, key=key) as stub:
        v = fleet.vehicles[2]
        gcs.send(gcs.tx.param_request_read_encode(v.sysid, 1, b"MIS_TAKEOFF_ALT", -1), v)
        pv = await gcs.wait_for(lambda m: m.get_type() == "PARAM_VALUE" and m.param_id == "MIS_TAKEOFF_ALT")
        assert pv.param_value == pytest.approx(2.5) and pv.param_type == M.MAV_PARAM_TYPE_REAL32
        gcs.send(gcs.tx.param_set_encode(v.sysid, 1, b"MIS_TAKEOFF_ALT", 4.0, M.MAV_PARAM_TYPE_REAL32), v)
        pv = await gcs.wait_for(lambda m: m.get_type() == "PARAM_VALUE" and m.param_id == "MIS_TAKEOFF_ALT")
        assert pv.param_value == 4.0 and stub.vehicle(v.id).params["MIS_TAKEOFF_ALT"] == 4.0
        # NaN and out of range are refused: the echo carries the unchanged value
        for bad in (float("nan"), 1e6):
            gcs.send(gcs.tx.param_set_encode(v.sysid, 1, b"MIS_TAKEOFF_ALT", bad, M.MAV_PARAM_TYPE_REAL32), v)
            pv = await gcs.wait_for(lambda m: m.get_type() == "PARAM_VALUE" and m.param_id == "MIS_TAKEOFF_ALT")
            assert pv.param_value == 4.0
        gcs.send(gcs.tx.param_request_list_encode(v.sysid, 1), v)
        names = set()
        count = len(stub.vehicle(v.id).params)
        await gcs.wait_for(lambda m: m.get_type() == "PARAM_VALUE" and (names.add(m.param_id) or len(names) == count))
        assert {"SIM_BAT_LEVEL", "SIM_LINK_CUT", "COM_OF_LOSS_T"} <= names


async def test_battery_faker_visible_in_battery_status(world, fleet, key, gcs):
    async with running_stub(world, fleet, key=key) as stub:
        v = fleet.vehicles[0]
        assert await set_param(v, "SIM_BAT_MODE", 3, key=key) == 3  # never recharge
        assert await set_param(v, "SIM_BAT_LEVEL", 0.42, key=key) == pytest.approx(0.42)
        bs = await gcs.wait_for(lambda m: m.get_type() == "BATTERY_STATUS" and m.get_srcSystem() == v.sysid
                                and m.battery_remaining == 42, 5)
        assert bs.charge_state == M.MAV_BATTERY_CHARGE_STATE_OK
        await set_param(v, "SIM_BAT_MODE", 1, key=key)  # on its pad: charges
        await gcs.wait_for(lambda m: m.get_type() == "BATTERY_STATUS" and m.get_srcSystem() == v.sysid
                           and m.charge_state == M.MAV_BATTERY_CHARGE_STATE_CHARGING and m.battery_remaining > 42, 5)
        await set_param(v, "SIM_BAT_LEVEL", 0.0, key=key)
        await stub.run_for(0.1)
        assert stub.vehicle(v.id).dead
        # (Messages sent before the kill may still be queued: wait for the new state.)
        await gcs.wait_for(lambda m: m.get_type() == "HEARTBEAT" and m.get_srcSystem() == v.sysid
                           and m.system_status == M.MAV_STATE_EMERGENCY, 5)
        await gcs.wait_for(lambda m: m.get_type() == "SYS_STATUS" and m.get_srcSystem() == v.sysid
                           and not m.onboard_control_sensors_health & M.MAV_SYS_STATUS_PREARM_CHECK, 5)
        await gcs.wait_for(lambda m: m.get_type() == "BATTERY_STATUS" and m.get_srcSystem() == v.sysid
                           and m.charge_state == M.MAV_BATTERY_CHARGE_STATE_FAILED, 5)
        assert any(e["event"] == "battery_dead" for e in stub.journal.events)
        with pytest.raises(ControlError):
            await set_param(v, "SIM_BAT_LEVEL", 2.0, key=key)  # refused locally: out of range


async def test_unsigned_forged_and_replayed_frames_are_dropped(world, fleet, key, gcs):
    async with running_stub(world, fleet, key=key) as stub:
        v = fleet.vehicles[0]
        link = stub.link(v.id, "gcs")
        arm = M.MAVLink(None, 255, 190).command_long_encode(v.sysid, 1, 400, 0, 1, 0, 0, 0, 0, 0, 0)
        gcs.send_raw(arm.pack(M.MAVLink(None, 255, 190)), v.stub_gcs_port)  # unsigned
        forged_tx = M.MAVLink(None, 255, 190)
        Signer(bytes(32)).setup(forged_tx, 7)  # wrong key
        gcs.send_raw(arm.pack(forged_tx), v.stub_gcs_port)
        good = gcs.send(gcs.tx.param_request_read_encode(v.sysid, 1, b"SIM_BAT_MODE", -1), v)
        await gcs.wait_for(lambda m: m.get_type() == "PARAM_VALUE")
        gcs.send_raw(good, v.stub_gcs_port)  # replay
        await stub.wait_until(lambda: link.stats.rx_rejected >= 3, 5)
        counts = link.verifier.counts
        assert counts[Verdict.UNSIGNED] == 1 and counts[Verdict.BAD_SIGNATURE] == 1 and counts[Verdict.REPLAY] == 1
        assert not stub.vehicle(v.id).armed


async def test_insecure_stub_talks_unsigned(world, fleet, port_offset):
    g = await GcsSocket.open(fleet.gcs_port, None)
    try:
        async with running_stub(world, fleet, key=None, boot_ready=0.0):
            hb = await g.wait_for(lambda m: m.get_type() == "HEARTBEAT", 5)
            assert not hb.get_signed()
            assert await g.command(fleet.vehicles[0], 400, 1) == M.MAV_RESULT_ACCEPTED
    finally:
        g.close()


async def test_control_client_sets_many_at_once(world, fleet, key, gcs):
    async with running_stub(world, fleet, key=key) as stub:
        async with ParamClient(key) as c:
            results = await asyncio.gather(*(c.set(v, "SIM_PKT_LOSS", 10.0 * v.sysid) for v in fleet.vehicles))
        assert results == [10.0 * v.sysid for v in fleet.vehicles]
        assert stub.link("uav_3", "api").fault.loss == pytest.approx(0.3)


async def test_partner_locking_and_out(world, fleet, key, port_offset):
    """Before any peer speaks the GCS link sends to the fleet's GCS port (and --out); the first
    valid frame from a peer fixes where it sends from then on, as PX4 does."""
    default = await GcsSocket.open(fleet.gcs_port, key)
    extra = await GcsSocket.open(0, key)
    peer = await GcsSocket.open(0, key, link_id=9)
    out_port = extra.transport.get_extra_info("sockname")[1]
    try:
        async with running_stub(world, fleet, key=key, vehicles=1, outs=[("127.0.0.1", out_port)]) as stub:
            v = fleet.vehicles[0]
            await default.wait_for(lambda m: m.get_type() == "HEARTBEAT", 5)
            await extra.wait_for(lambda m: m.get_type() == "HEARTBEAT", 5)
            # Garbage and unsigned frames do not lock the link; a SIM_* control read neither.
            peer.send_raw(b"\xfd\x09garbage", v.stub_gcs_port)
            peer.send(peer.tx.param_request_read_encode(v.sysid, 1, b"SIM_BAT_MODE", -1), v)
            await peer.wait_for(lambda m: m.get_type() == "PARAM_VALUE", 5)
            assert stub.link(v.id, "gcs").partner is None
            peer.send(peer.tx.heartbeat_encode(M.MAV_TYPE_GCS, M.MAV_AUTOPILOT_INVALID, 0, 0, 0), v)
            await stub.wait_until(lambda: stub.link(v.id, "gcs").partner is not None, 5)
            assert stub.link(v.id, "gcs").partner[1] == peer.transport.get_extra_info("sockname")[1]
            await peer.wait_for(lambda m: m.get_type() == "HEARTBEAT", 5)
            await extra.wait_for(lambda m: m.get_type() == "HEARTBEAT", 5)  # --out keeps getting it
            # The --out peer can command the vehicle too.
            await stub.wait_until(lambda: stub.vehicle(v.id).ready(), 10)
            assert await extra.command(v, M.MAV_CMD_COMPONENT_ARM_DISARM, 1) == M.MAV_RESULT_ACCEPTED
            default.drain()
            await stub.run_for(3.0)
            assert not [m for m in default.drain() if m.get_type() == "HEARTBEAT"]  # no longer its partner
    finally:
        for s in (default, extra, peer):
            s.close()


async def test_set_message_interval_per_link(world, fleet, key, gcs):
    async with running_stub(world, fleet, key=key, vehicles=1) as stub:
        v = fleet.vehicles[0]
        assert await gcs.command(v, M.MAV_CMD_SET_MESSAGE_INTERVAL, M.MAVLINK_MSG_ID_GLOBAL_POSITION_INT, 50_000) == 0
        assert stub.autopilot(v.id).streams["gcs"].get_interval_us(33) == 50_000
        assert stub.autopilot(v.id).streams["api"].get_interval_us(33) == 200_000  # the API link keeps its own
        gcs.drain()
        t0 = stub.sim_time
        times = []
        await gcs.wait_for(lambda m: m.get_type() == "GLOBAL_POSITION_INT" and (times.append(m.time_boot_ms) or len(times) >= 41), 10)
        span = (times[-1] - times[0]) / 1000.0
        assert span == pytest.approx(2.0, abs=0.1)  # 20 Hz of sim time
        assert await gcs.command(v, M.MAV_CMD_SET_MESSAGE_INTERVAL, M.MAVLINK_MSG_ID_HEARTBEAT, -1) == 0
        await stub.run_for(0.1)
        gcs.drain()
        await stub.run_for(3.0)
        assert not [m for m in gcs.drain() if m.get_type() == "HEARTBEAT"]
        assert await gcs.command(v, M.MAV_CMD_SET_MESSAGE_INTERVAL, 0, 0) == 0
        await gcs.wait_for(lambda m: m.get_type() == "HEARTBEAT", 5)
        assert await gcs.command(v, M.MAV_CMD_SET_MESSAGE_INTERVAL, 12345, 1000) == M.MAV_RESULT_UNSUPPORTED
        assert t0 >= 0
