"""The Recharge node against a recording autopilot port (fast, no sockets): a failsafe that
PX4 starts during the landing (the stub's critical battery cannot be made to coincide with a
companion's own landing reliably) gets no disarm, land, hold or goto from the node — running,
halted, or started meanwhile — and IsNearChargingPad judges a pad landing at touch-down."""

from __future__ import annotations

import asyncio
import io

import pytest
from py_trees.common import Status

from acw.config import PlannerConfig
from acw.simclock import SimClock
from acw.tasks import AcwType
from onboard.bt.nodes import actions, conditions
from onboard.context import AgentContext
from onboard.emergency import check_failsafe
from onboard.log import AgentLog
from onboard.ports import NullUplink

PAD = (-10.0, 10.0, 0.0)  # charging_station_1


class RecordingAutopilot:
    """In the air over the pad; records every command; lands only when the test says so."""

    def __init__(self) -> None:
        self.position = (PAD[0], PAD[1], 3.0)
        self.battery = 0.5
        self.in_air = self.armed = self.connected = True
        self.failsafe = ""
        self.critical_level = 0.07
        self.sent: list[str] = []

    async def takeoff(self, altitude: float) -> None:
        self.sent.append("takeoff")

    async def goto(self, target) -> None:
        self.sent.append("goto")

    async def land(self) -> None:
        self.sent.append("land")

    async def hold(self) -> None:
        self.sent.append("hold")

    async def disarm(self) -> None:
        self.sent.append("disarm")

    def touch_down(self, dx: float = 0.0) -> None:
        self.position = (PAD[0] + dx, PAD[1], 0.0)
        self.in_air = False


@pytest.fixture
def ctx(world):
    clock = SimClock(100.0)
    return AgentContext("uav_1", AcwType.PHYSICAL, world, PlannerConfig(), clock, RecordingAutopilot(),
                        AgentLog("uav_1", clock.now, stream=io.StringIO()), NullUplink(),
                        home_pad="charging_station_1", parking="station_1")


async def _until(pred, what: str) -> None:
    for _ in range(500):
        if pred():
            return
        await asyncio.sleep(0.002)
    raise AssertionError(what)


async def test_failsafe_during_the_landing_gets_no_disarm(ctx) -> None:
    ap = ctx.autopilot
    node = actions.Recharge("Recharge", ctx)
    node.tick_once()
    await _until(lambda: ap.sent == ["land"], "Recharge did not land")
    ap.battery = 0.05  # PX4's critical-battery failsafe takes the landing over
    assert check_failsafe(ctx)  # what the agent's loop does each tick (the tree is not ticked now)
    ap.touch_down()  # landed, still armed: PX4 disarms by itself
    await _until(lambda: node._job is not None and node._job.done(), "Recharge kept waiting")
    node.tick_once()
    assert node.status == Status.FAILURE
    assert ap.sent == ["land"]  # no disarm while the failsafe owns the vehicle


async def test_halted_recharge_sends_nothing_during_a_failsafe(ctx) -> None:
    ap = ctx.autopilot
    node = actions.Recharge("Recharge", ctx)
    node.tick_once()
    await _until(lambda: ap.sent == ["land"], "Recharge did not land")
    ap.failsafe = "RETURN_TO_LAUNCH mode (battery 20%)"
    node.stop(Status.INVALID)  # halted (Code 5.9's root.stop, a reactive parent)
    assert ctx.pad_landing == ""
    ap.touch_down()
    await asyncio.sleep(0.05)
    # Started while the failsafe rules (a node the tree ticks as soon as it is over, too early):
    again = actions.Recharge("Recharge", ctx)
    ap.in_air = True
    again.tick_once()
    await _until(lambda: again._job is not None and again._job.done(), "Recharge kept waiting")
    again.tick_once()
    assert again.status == Status.FAILURE and ap.sent == ["land"]


async def test_touch_down_within_the_pad_area_is_on_the_pad(ctx) -> None:
    ap = ctx.autopilot
    near = conditions.IsNearChargingPad("IsNearChargingPad", ctx)
    ap.position = (PAD[0] + 0.8, PAD[1], 1.5)  # drifted in the descent, beyond near_pad
    assert not near.check()  # an approach in the air still needs near_pad
    ctx.pad_landing = "charging_station_1"
    assert near.check()  # Recharge's landing: judged at touch-down, not now
    ctx.pad_landing = ""
    ap.touch_down(0.8)
    assert near.check()  # landed within the charging area (pad_radius 1 m)
    ap.touch_down(1.4)
    assert not near.check()


async def test_landing_off_the_pad_is_retried_then_given_up(ctx) -> None:
    """Every touch-down lands 2 m off: three landings, then a failure with the reason."""
    ap = ctx.autopilot
    landings = 0

    async def land() -> None:
        nonlocal landings
        landings += 1
        ap.sent.append("land")
        ap.touch_down(2.0)

    async def takeoff(altitude: float) -> None:
        ap.sent.append("takeoff")
        ap.in_air = ap.armed = True
        ap.position = (ap.position[0], ap.position[1], altitude)

    async def goto(target) -> None:
        ap.sent.append("goto")
        ap.position = target

    async def disarm() -> None:
        ap.sent.append("disarm")
        ap.armed = False

    ap.land, ap.takeoff, ap.goto, ap.disarm = land, takeoff, goto, disarm
    ctx.clock = SimClock(1000.0)
    node = actions.Recharge("Recharge", ctx)
    node.tick_once()
    await _until(lambda: node._job is not None and node._job.done(), "Recharge did not end")
    node.tick_once()
    assert node.status == Status.FAILURE and landings == 3
    assert ctx.pad_given_up == "charging_station_1" and not ap.in_air
    assert ap.sent.count("takeoff") == 2


async def test_a_judged_touch_down_stands_while_the_grounded_estimate_drifts(ctx) -> None:
    """Seen on PX4 SIH: charging on the pad, the position estimate crept from 0.7 to 1.1 m off
    it; the reactive check must not fail then (that took the vehicle off again)."""
    ap = ctx.autopilot

    async def land() -> None:
        ap.sent.append("land")
        ap.touch_down(0.7)

    async def disarm() -> None:
        ap.sent.append("disarm")
        ap.armed = False

    async def takeoff(altitude: float) -> None:
        ap.sent.append("takeoff")
        ap.in_air = ap.armed = True
        ap.position = (ap.position[0], ap.position[1], altitude)

    ap.land, ap.disarm, ap.takeoff = land, disarm, takeoff
    ap.battery = 1.0  # full: Recharge ends right after the touch-down
    node = actions.Recharge("Recharge", ctx)
    node.tick_once()
    await _until(lambda: node._job is not None and node._job.done(), "Recharge did not end")
    node.tick_once()
    assert node.status == Status.SUCCESS and ctx.landed_on_pad == "charging_station_1"
    near = conditions.IsNearChargingPad("IsNearChargingPad", ctx)
    ap.position = (PAD[0] + 1.4, PAD[1], 0.0)  # the estimate drifts; the vehicle sits still
    assert near.check()
    from onboard.flight import ensure_airborne

    await ensure_airborne(ctx, "test")  # taking off ends the judgement
    assert ctx.landed_on_pad == "" and ap.sent[-1] == "takeoff"
    assert not near.check()  # in the air 1.4 m off: not near the pad
