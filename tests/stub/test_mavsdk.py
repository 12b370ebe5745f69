"""MAVSDK 4.x flies the stub through the API links of two vehicles at once (docs/design.md §2):
health, takeoff altitude, arm, takeoff, reposition (COMMAND_INT frame 5;
as current PX4 takes it), hold, RTL, land, disarm, offboard,
with telemetry that agrees with what was commanded."""

from __future__ import annotations

import asyncio
import math

import pytest
from mavsdk.asyncio.plugins.action import ActionError
from mavsdk.asyncio.plugins.offboard import PositionNedYaw
from mavsdk.asyncio.plugins.telemetry import FlightMode, LandedState
from pymavlink.dialects.v20 import common as M
from stubkit import GcsSocket, mavsdk_drone, running_stub

pytestmark = pytest.mark.timeout(120)


def enu_of(world, pos) -> tuple[float, float, float]:
    return world.origin.to_enu(pos.latitude_deg, pos.longitude_deg, pos.absolute_altitude_m)


async def gcs_reposition(vehicle, key: bytes, lat: float, lon: float, alt: float) -> int:
    """DO_REPOSITION as COMMAND_INT frame 5 (MAV_FRAME_GLOBAL_INT, AMSL) from a signed GCS socket."""
    g = await GcsSocket.open(0, key)
    try:
        g.send(g.tx.command_int_encode(vehicle.sysid, 1, M.MAV_FRAME_GLOBAL_INT, M.MAV_CMD_DO_REPOSITION, 0, 0,
                                       -1, 1, 0, float("nan"), round(lat * 1e7), round(lon * 1e7), alt), vehicle)
        ack = await g.wait_for(lambda m: m.get_type() == "COMMAND_ACK" and m.command == M.MAV_CMD_DO_REPOSITION, 5)
        return ack.result
    finally:
        g.close()


async def sortie(stub, world, vehicle, target_enu, key: bytes) -> None:
    sim = stub.vehicle(vehicle.id)
    async with mavsdk_drone(vehicle) as d:
        t = d.telemetry
        assert await d.first(t.subscribe_health_all_ok)
        # MAVSDK's is_armable is SYS_STATUS's prearm bit: clear during PX4's boot-time checks.
        health = await d.first(t.subscribe_health, lambda h: h.is_armable, 20)
        assert health.is_home_position_ok and health.is_global_position_ok
        assert await d.action.get_takeoff_altitude() == pytest.approx(2.5)
        await d.action.set_takeoff_altitude(4.0)
        assert await d.action.get_takeoff_altitude() == pytest.approx(4.0)
        # The battery faker through MAVSDK's param API: no recharging, so the level after the
        # flight can be compared (on its pad it would charge 20 %/s of wall time at 20x).
        await d.param.set_param_float("SIM_BAT_MODE", 3.0)
        assert await d.param.get_param_float("SIM_BAT_MODE") == 3.0
        home = await d.first(t.subscribe_home)
        assert math.dist(enu_of(world, home), vehicle.start) < 0.05

        await d.action.arm()
        assert await d.first(t.subscribe_armed)
        await d.action.takeoff()
        assert await d.first(t.subscribe_in_air)
        await d.first(t.subscribe_flight_mode, lambda m: m == FlightMode.HOLD)
        pos = await d.first(t.subscribe_position, lambda p: p.relative_altitude_m > 3.9)
        assert pos.relative_altitude_m == pytest.approx(4.0, abs=0.1)

        lat, lon, alt = world.origin.to_geodetic(target_enu)
        # Not goto_location: it sends frame 0, which current PX4 (and the stub) refuse, and
        # MAVSDK 4.1 deadlocks on the answer to its own re-send (the refusal is asserted on the
        # wire in test_px4_current.py). What works on PX4: MAV_FRAME_GLOBAL_INT, here from a
        # pymavlink GCS (the companion sends it through MavlinkDirect).
        assert await gcs_reposition(vehicle, key, lat, lon, alt) == M.MAV_RESULT_ACCEPTED
        await stub.wait_until(lambda: math.dist(sim.pos, target_enu) < 0.02, 30)
        pos = await d.first(t.subscribe_position)
        assert math.dist(enu_of(world, pos), target_enu) < 0.1
        assert await t.flight_mode() == FlightMode.HOLD

        await d.action.hold()
        await d.action.return_to_launch()
        await d.first(t.subscribe_flight_mode, lambda m: m == FlightMode.RETURN_TO_LAUNCH)
        await d.first(t.subscribe_landed_state, lambda s: s == LandedState.ON_GROUND, 60)
        assert math.dist(sim.pos, vehicle.start) < 0.05, (sim.pos, sim.landed_state, sim.mode, sim.home)
        await d.action.disarm()  # PX4 auto-disarms too; either way it must end disarmed
        assert not await d.first(t.subscribe_armed, lambda a: not a)
        bat = await d.first(t.subscribe_battery, lambda b: abs(b.remaining_percent - sim.level * 100) <= 0.5)
        assert 80 < bat.remaining_percent < 99.5

        # A second, short flight ended by LAND.
        await d.action.arm()
        await d.action.takeoff()
        await d.first(t.subscribe_position, lambda p: p.relative_altitude_m > 3.9)
        await d.action.land()
        await d.first(t.subscribe_flight_mode, lambda m: m == FlightMode.LAND)
        assert not await d.first(t.subscribe_in_air, lambda a: not a, 30)
        await d.action.disarm()
        assert not sim.armed


async def test_two_vehicles_fly_with_mavsdk(world, fleet, key):
    async with running_stub(world, fleet, key=key, vehicles=2) as stub:
        v1, v2 = fleet.vehicles[0], fleet.vehicles[1]
        await asyncio.gather(
            sortie(stub, world, v1, (-4.0, 14.0, 5.0), key),
            sortie(stub, world, v2, (3.0, 24.0, 6.0), key),
        )
        kinds = [e["event"] for e in stub.journal.events if e.get("vehicle") == v1.id]
        assert kinds.count("takeoff") == 2 and kinds.count("landed") == 2


async def test_offboard_position_setpoints(world, fleet, key):
    async with running_stub(world, fleet, key=key, vehicles=1) as stub:
        v = fleet.vehicles[0]
        sim = stub.vehicle(v.id)
        async with mavsdk_drone(v) as d:
            t = d.telemetry
            await d.first(t.subscribe_health, lambda h: h.is_armable and h.is_global_position_ok, 20)
            await d.action.arm()
            await d.action.takeoff()
            await d.first(t.subscribe_flight_mode, lambda m: m == FlightMode.HOLD and sim.z > 2.4)
            # Local NED is from the world origin: north = ENU y, east = ENU x, down = -z.
            await d.offboard.set_position_ned(PositionNedYaw(14.0, -6.0, -3.0, 0.0))
            await d.offboard.start()
            await d.first(t.subscribe_flight_mode, lambda m: m == FlightMode.OFFBOARD)
            await stub.wait_until(lambda: math.dist(sim.pos, (-6.0, 14.0, 3.0)) < 0.02, 30)
            ned = await d.first(t.subscribe_position_velocity_ned)
            assert (ned.position.north_m, ned.position.east_m, ned.position.down_m) == pytest.approx((14, -6, -3), abs=0.1)
            await d.offboard.stop()  # MAVSDK switches to Hold
            await d.first(t.subscribe_flight_mode, lambda m: m == FlightMode.HOLD)
            await d.action.land()
            await d.first(t.subscribe_in_air, lambda a: not a, 30)


async def test_mavsdk_sees_not_armable_until_px4_boot_checks_pass(world, fleet, key):
    """Until ready (boot_ready sim s) MAVSDK's is_armable is false and arm() is refused with
    PX4's reason; then it arms."""
    async with running_stub(world, fleet, key=key, vehicles=1, boot_ready=120.0) as stub:  # 6 s wall at 20x
        v = fleet.vehicles[0]
        async with mavsdk_drone(v) as d:
            t = d.telemetry
            health = await d.first(t.subscribe_health, lambda h: h.is_global_position_ok)
            if stub.sim_time < 100.0:  # MAVSDK connected early enough to see the not-ready phase
                assert not health.is_armable
                with pytest.raises(ActionError):
                    await d.action.arm()
            await d.first(t.subscribe_health, lambda h: h.is_armable, 30)
            assert stub.sim_time >= 120.0
            await d.action.arm()
            assert await d.first(t.subscribe_armed)
