"""The stub answers as current PX4 (upstream main, SIH quad) does on the wire, and as its
earlier model with `px4_profile="v1.15"`: DO_REPOSITION frames, takeoff disarmed, the boot
(UNINIT, arming refused with a chunked STATUSTEXT until ready), SYS_STATUS bits and rates,
capabilities, HOME reset at arming, Hold after landing, INT32 parameters, stream rate sets.
Rates are counted over windows of sim time with wide ranges (a loaded machine drops nothing
on localhost but may stall)."""

from __future__ import annotations

import struct
from collections import Counter

import pytest
from pymavlink.dialects.v20 import common as M
from stubkit import GcsSocket, running_stub

from acw.px4 import RESULT_UNSUPPORTED_MAV_FRAME
from acw.px4 import decode as decode_mode
from sitl_stub.px4 import Mode

pytestmark = pytest.mark.timeout(90)
NAN = float("nan")


def _of(v, kind: str):
    return lambda m: m.get_type() == kind and m.get_srcSystem() == v.sysid


async def _reposition_int(gcs, v, frame: int, lat: float, lon: float, alt: float) -> int:
    gcs.drain()
    gcs.send(gcs.tx.command_int_encode(v.sysid, 1, frame, M.MAV_CMD_DO_REPOSITION, 0, 0, -1, 1, 0, NAN,
                                       int(lat * 1e7), int(lon * 1e7), alt), v)
    ack = await gcs.wait_for(lambda m: _of(v, "COMMAND_ACK")(m) and m.command == M.MAV_CMD_DO_REPOSITION)
    return ack.result


async def _fly_up(stub, gcs, v, alt: float = 3.0) -> None:
    await stub.wait_until(lambda: stub.vehicle(v.id).ready(), 10)
    assert await gcs.command(v, M.MAV_CMD_COMPONENT_ARM_DISARM, 1) == M.MAV_RESULT_ACCEPTED
    assert await gcs.command(v, M.MAV_CMD_NAV_TAKEOFF, NAN, 0, 0, NAN, NAN, NAN, NAN) == M.MAV_RESULT_ACCEPTED
    await stub.wait_until(lambda: stub.vehicle(v.id).in_air and stub.vehicle(v.id).mode is Mode.HOLD, 20)


async def test_reposition_frames_as_current_px4(world, fleet, key, gcs):
    async with running_stub(world, fleet, key=key, vehicles=1) as stub:
        v = fleet.vehicles[0]
        sim = stub.vehicle(v.id)
        lat, lon, amsl = world.origin.to_geodetic((v.start[0] + 3.0, v.start[1], 4.0))
        # Frame 5 (GLOBAL_INT) is taken on the ground, disarmed: Hold, nothing moves.
        assert await _reposition_int(gcs, v, M.MAV_FRAME_GLOBAL_INT, lat, lon, amsl) == M.MAV_RESULT_ACCEPTED
        assert sim.mode is Mode.HOLD and not sim.in_air and sim.pos[2] == 0.0
        await _fly_up(stub, gcs, v)
        for frame in (M.MAV_FRAME_GLOBAL, M.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT, M.MAV_FRAME_GLOBAL_RELATIVE_ALT):
            assert await _reposition_int(gcs, v, frame, lat, lon, amsl) == RESULT_UNSUPPORTED_MAV_FRAME, frame
        assert await _reposition_int(gcs, v, M.MAV_FRAME_GLOBAL_INT, lat, lon, amsl) == M.MAV_RESULT_ACCEPTED
        await stub.wait_until(lambda: abs(sim.pos[0] - v.start[0] - 3.0) < 0.05 and abs(sim.pos[2] - 4.0) < 0.05, 20)


async def test_reposition_frames_v115(world, fleet, key, gcs):
    async with running_stub(world, fleet, key=key, vehicles=1, px4_profile="v1.15") as stub:
        v = fleet.vehicles[0]
        lat, lon, amsl = world.origin.to_geodetic((v.start[0] + 2.0, v.start[1], 4.0))
        assert await _reposition_int(gcs, v, M.MAV_FRAME_GLOBAL_INT, lat, lon, amsl) == M.MAV_RESULT_DENIED  # landed
        assert await gcs.command(v, M.MAV_CMD_NAV_TAKEOFF, NAN, 0, 0, NAN, NAN, NAN, NAN) == M.MAV_RESULT_DENIED
        await _fly_up(stub, gcs, v)
        assert await _reposition_int(gcs, v, M.MAV_FRAME_GLOBAL, lat, lon, amsl) == M.MAV_RESULT_ACCEPTED
        assert await _reposition_int(gcs, v, M.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT, lat, lon, 4.0) == M.MAV_RESULT_ACCEPTED
        assert await _reposition_int(gcs, v, M.MAV_FRAME_LOCAL_NED, lat, lon, 4.0) == M.MAV_RESULT_UNSUPPORTED
        gcs.send(gcs.tx.command_long_encode(v.sysid, 1, M.MAV_CMD_REQUEST_MESSAGE, 0, 148, 0, 0, 0, 0, 0, 0), v)
        av = await gcs.wait_for(_of(v, "AUTOPILOT_VERSION"))
        assert av.capabilities == 0x219F


async def test_takeoff_disarmed_then_arm_flies_and_lands_to_hold(world, fleet, key, gcs):
    async with running_stub(world, fleet, key=key, vehicles=1) as stub:
        v = fleet.vehicles[0]
        sim = stub.vehicle(v.id)
        await stub.wait_until(lambda: sim.ready(), 10)
        assert await gcs.command(v, M.MAV_CMD_NAV_TAKEOFF, NAN, 0, 0, NAN, NAN, NAN, NAN) == M.MAV_RESULT_ACCEPTED
        await gcs.wait_for(lambda m: _of(v, "HEARTBEAT")(m) and decode_mode(m.custom_mode) == Mode.TAKEOFF.value, 5)
        assert not sim.armed and not sim.in_air
        assert await gcs.command(v, M.MAV_CMD_COMPONENT_ARM_DISARM, 1) == M.MAV_RESULT_ACCEPTED
        await stub.wait_until(lambda: sim.in_air and sim.mode is Mode.HOLD, 20)  # took off, as PX4 in Takeoff mode
        assert await gcs.command(v, M.MAV_CMD_NAV_LAND) == M.MAV_RESULT_ACCEPTED
        await stub.wait_until(lambda: not sim.armed, 30)
        await gcs.wait_for(lambda m: _of(v, "HEARTBEAT")(m) and not m.base_mode & M.MAV_MODE_FLAG_SAFETY_ARMED
                           and decode_mode(m.custom_mode) == Mode.HOLD.value, 5)  # Hold again after landing


async def test_boot_uninit_then_not_armable_then_ready(world, fleet, key, gcs):
    """UNINIT for 3 sim s, then STANDBY; arming TEMPORARILY_REJECTED with PX4's STATUSTEXT (51
    characters: two chunks) and the prearm bit clear until 10 sim s; then armable and ACCEPTED."""
    async with running_stub(world, fleet, key=key, vehicles=1, speedup=4.0) as stub:
        v = fleet.vehicles[0]
        first = await gcs.wait_for(_of(v, "HEARTBEAT"), 5)
        assert first.system_status == M.MAV_STATE_UNINIT
        assert await gcs.command(v, M.MAV_CMD_COMPONENT_ARM_DISARM, 1) == M.MAV_RESULT_TEMPORARILY_REJECTED
        assert stub.sim_time < 10.0
        chunks = []
        await gcs.wait_for(lambda m: _of(v, "STATUSTEXT")(m) and (chunks.append(m) or len(chunks) == 2), 5)
        assert {c.id for c in chunks} != {0} and len({c.id for c in chunks}) == 1 and [c.chunk_seq for c in chunks] == [0, 1]
        assert "".join(c.text for c in chunks) == "Arming denied: Resolve system health failures first"
        st = await gcs.wait_for(_of(v, "SYS_STATUS"), 5)
        assert stub.sim_time < 10.0 and not st.onboard_control_sensors_health & M.MAV_SYS_STATUS_PREARM_CHECK
        statuses = []
        await gcs.wait_for(lambda m: _of(v, "HEARTBEAT")(m) and (statuses.append(m.system_status) or False)
                           or (_of(v, "SYS_STATUS")(m) and m.onboard_control_sensors_health & M.MAV_SYS_STATUS_PREARM_CHECK), 10)
        assert stub.sim_time >= 10.0
        assert M.MAV_STATE_STANDBY in statuses
        assert statuses[statuses.index(M.MAV_STATE_STANDBY):] == [M.MAV_STATE_STANDBY] * (len(statuses) - statuses.index(M.MAV_STATE_STANDBY))
        assert await gcs.command(v, M.MAV_CMD_COMPONENT_ARM_DISARM, 1) == M.MAV_RESULT_ACCEPTED
        await gcs.wait_for(lambda m: _of(v, "HEARTBEAT")(m) and m.system_status == M.MAV_STATE_ACTIVE, 5)


async def test_sys_status_bits_rates_and_capabilities(world, fleet, key, gcs):
    async with running_stub(world, fleet, key=key, vehicles=1) as stub:
        v = fleet.vehicles[0]
        await stub.wait_until(lambda: stub.vehicle(v.id).ready(), 10)
        st = await gcs.wait_for(lambda m: _of(v, "SYS_STATUS")(m) and m.onboard_control_sensors_health & M.MAV_SYS_STATUS_PREARM_CHECK)
        assert (st.onboard_control_sensors_present, st.onboard_control_sensors_enabled,
                st.onboard_control_sensors_health) == (0x0300402F, 0x0301402F, 0x1320C83F)
        gcs.drain()
        t0 = stub.sim_time
        await stub.run_for(6.0)
        span = stub.sim_time - t0
        n = Counter(m.get_type() for m in gcs.drain() if m.get_srcSystem() == v.sysid)
        for kind in ("SYS_STATUS", "EXTENDED_SYS_STATE"):
            assert 3.5 <= n[kind] / span <= 6.5, (kind, n[kind], span)  # 5 Hz of sim time
        assert 0.6 <= n["HEARTBEAT"] / span <= 1.4
        gcs.send(gcs.tx.command_long_encode(v.sysid, 1, M.MAV_CMD_REQUEST_MESSAGE, 0, 148, 0, 0, 0, 0, 0, 0), v)
        av = await gcs.wait_for(_of(v, "AUTOPILOT_VERSION"))
        assert av.capabilities == 0xE8FF and not av.capabilities & M.MAV_PROTOCOL_CAPABILITY_SET_POSITION_TARGET_GLOBAL_INT


async def test_home_resets_at_every_arming(world, fleet, key, gcs):
    async with running_stub(world, fleet, key=key, vehicles=1) as stub:
        v = fleet.vehicles[0]
        sim = stub.vehicle(v.id)
        await stub.wait_until(lambda: sim.ready(), 10)
        elsewhere = world.origin.to_geodetic((v.start[0] + 10.0, v.start[1] + 5.0, 0.0))
        assert await gcs.command(v, M.MAV_CMD_DO_SET_HOME, 0, 0, 0, 0, *elsewhere) == M.MAV_RESULT_ACCEPTED
        await gcs.wait_for(lambda m: _of(v, "HOME_POSITION")(m) and abs(m.latitude - elsewhere[0] * 1e7) < 100, 5)  # float32 params
        here = world.origin.to_geodetic(tuple(sim.pos))
        assert await gcs.command(v, M.MAV_CMD_COMPONENT_ARM_DISARM, 1) == M.MAV_RESULT_ACCEPTED
        await gcs.wait_for(lambda m: _of(v, "HOME_POSITION")(m) and abs(m.latitude - here[0] * 1e7) < 2
                           and abs(m.longitude - here[1] * 1e7) < 2, 5)


async def test_short_statustext_is_one_frame_with_id_zero(world, fleet, key, gcs):
    async with running_stub(world, fleet, key=key, vehicles=1) as stub:
        v = fleet.vehicles[0]
        await stub.wait_until(lambda: stub.vehicle(v.id).ready(), 10)
        assert await gcs.command(v, M.MAV_CMD_COMPONENT_ARM_DISARM, 1) == M.MAV_RESULT_ACCEPTED
        t = await gcs.wait_for(_of(v, "STATUSTEXT"), 5)
        assert t.text == "Armed by external command" and t.id == 0 and t.chunk_seq == 0


@pytest.mark.parametrize("profile", ["current", "v1.15"])
async def test_integer_parameters_bytewise_as_px4(world, fleet, key, gcs, profile):
    async with running_stub(world, fleet, key=key, vehicles=1, px4_profile=profile):
        v = fleet.vehicles[0]
        gcs.send(gcs.tx.param_request_read_encode(v.sysid, 1, b"COM_OBL_RC_ACT", -1), v)
        pv = await gcs.wait_for(lambda m: m.get_type() == "PARAM_VALUE" and m.param_id == "COM_OBL_RC_ACT")
        if profile == "v1.15":
            assert pv.param_type == M.MAV_PARAM_TYPE_REAL32 and pv.param_value == 5.0
            return
        assert pv.param_type == M.MAV_PARAM_TYPE_INT32
        assert struct.unpack("<i", struct.pack("<f", pv.param_value))[0] == 5
        four = struct.unpack("<f", struct.pack("<i", 4))[0]
        gcs.send(gcs.tx.param_set_encode(v.sysid, 1, b"COM_OBL_RC_ACT", four, M.MAV_PARAM_TYPE_INT32), v)
        pv = await gcs.wait_for(lambda m: m.get_type() == "PARAM_VALUE" and m.param_id == "COM_OBL_RC_ACT")
        assert pv.param_type == M.MAV_PARAM_TYPE_INT32 and struct.unpack("<i", struct.pack("<f", pv.param_value))[0] == 4
        # The stub's own SIM_* parameters stay REAL32 (the acw.simparams contract).
        gcs.send(gcs.tx.param_request_read_encode(v.sysid, 1, b"SIM_BAT_MODE", -1), v)
        pv = await gcs.wait_for(lambda m: m.get_type() == "PARAM_VALUE" and m.param_id == "SIM_BAT_MODE")
        assert pv.param_type == M.MAV_PARAM_TYPE_REAL32 and pv.param_value == 1.0


@pytest.mark.parametrize("rates", ["light", "px4"])
async def test_api_link_rates(world, fleet, port_offset, rates):
    v = fleet.vehicles[0]
    api = await GcsSocket.open(v.api_port, None)  # where MAVSDK would listen (the stub sends there first)
    try:
        async with running_stub(world, fleet, key=None, vehicles=1, speedup=2.0, rates=rates) as stub:
            await api.wait_for(lambda m: m.get_type() == "HEARTBEAT", 5)
            api.drain()
            t0 = stub.sim_time
            await stub.run_for(4.0)
            span = stub.sim_time - t0
            n = Counter(m.get_type() for m in api.drain())
    finally:
        api.close()
    total = sum(n.values()) / span
    if rates == "light":
        assert 15 <= total <= 45 and len(n) <= 11, (total, n)
    else:  # PX4 onboard: ~440 frames/s over 25 messages (PX4 SITL shows ~600 over ~28)
        assert 300 <= total <= 650 and len(n) >= 24, (total, n)
        assert 70 <= n["ATTITUDE"] / span <= 130 and 35 <= n["GLOBAL_POSITION_INT"] / span <= 65, n
        assert 35 <= n["HIGHRES_IMU"] / span <= 65 and 20 <= n["ODOMETRY"] / span <= 40, n
        assert 20 <= n["LOCAL_POSITION_NED"] / span <= 40, n
