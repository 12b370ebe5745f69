"""Separation without a GCS (docs/companion.md, "Separation"): nothing can confirm a move and
nothing says the others have gone, so the last picture stands however old — a companion whose
GCS is lost while another vehicle is in its way keeps holding, and flies once the picture it
has shows the way clear. No sockets: the flight protocol against a recording autopilot."""

from __future__ import annotations

import asyncio
import io

import pytest

from acw.config import PlannerConfig
from acw.link.codec import TrafficEntry
from acw.separation import MoveState
from acw.simclock import SimClock
from acw.tasks import AcwType
from onboard.context import AgentContext
from onboard.flight import clear_to_fly
from onboard.log import AgentLog
from onboard.pads import claim_descent
from onboard.ports import NullUplink

pytestmark = pytest.mark.timeout(60)

HERE, THERE = (20.0, 0.0, 3.5), (20.0, 0.0, 1.0)  # a descent onto a point away from pads


class Hovering:
    """An autopilot that stays where it is told to hold."""

    def __init__(self) -> None:
        self.position, self.battery = HERE, 0.9
        self.in_air = self.armed = self.connected = True
        self.failsafe = ""
        self.gotos: list[tuple] = []

    async def goto(self, target) -> None:
        self.gotos.append(tuple(target))


@pytest.fixture
def ctx(world):
    clock = SimClock(200.0)
    c = AgentContext("uav_1", AcwType.INSPECTION, world, PlannerConfig(), clock, Hovering(),
                     AgentLog("uav_1", clock.now, stream=io.StringIO()), NullUplink(),
                     home_pad="charging_station_1", parking="station_1", sysid=1)
    c.setpoint = HERE
    return c


async def test_without_a_gcs_the_last_picture_stands_however_old(ctx) -> None:
    ctx.gcs_connected = False  # lost: no echo will ever come
    ctx.picture.add_part(1, 0, 1, 0, [TrafficEntry(7, (20.2, 0.0, 2.0), None, MoveState.HOLDING, 1)], 1, 0.0)
    flight = asyncio.ensure_future(clear_to_fly(ctx, "test", [THERE]))
    await asyncio.sleep(0.5)  # 100 sim seconds: far past max_hold and any picture's freshness
    assert not flight.done(), "flew into the vehicle of its last picture"
    assert ctx.move_state is MoveState.HOLDING and ctx.autopilot.gotos[-1] == HERE
    ctx.picture.add_part(2, 0, 1, 0, [], 1, ctx.clock.now())  # a picture with the way clear
    held = await asyncio.wait_for(flight, 10)
    assert held > ctx.planner.flight.max_hold


async def test_without_any_picture_a_companion_flies_on_the_layers(ctx) -> None:
    ctx.gcs_connected = False
    assert await asyncio.wait_for(clear_to_fly(ctx, "test", [THERE]), 10) == pytest.approx(0.0, abs=1.0)


async def test_without_a_gcs_a_pad_taken_in_the_last_picture_is_not_landed_on(ctx, world) -> None:
    """Over a pad, the GCS lost: the last whole picture shows a vehicle standing on the pad,
    so the descent is refused (the vehicle leaves the column to wait beside it), however old
    the picture; a last picture with the pad free lets it land."""
    ctx.gcs_connected = False
    pad = world.charging_pads["charging_station_3"]
    ctx.autopilot.position = ctx.setpoint = (pad[0], pad[1], 3.5)
    ctx.picture.add_part(1, 0, 1, 0, [TrafficEntry(7, (pad[0] + 0.3, pad[1], 0.0), None, MoveState.LANDED, 0)],
                         1, 0.0)
    await asyncio.sleep(0.1)  # 20 sim seconds: a picture far older than any fresh one
    assert not await asyncio.wait_for(claim_descent(ctx, "test", "charging_station_3", pad), 10)
    assert ctx.move_state is MoveState.HOLDING and ctx.autopilot.gotos[-1] == (pad[0], pad[1], 3.5)
    ctx.picture.add_part(2, 0, 1, 0, [], 1, ctx.clock.now())
    assert await asyncio.wait_for(claim_descent(ctx, "test", "charging_station_3", pad), 10)
