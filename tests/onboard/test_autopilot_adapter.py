"""Every error path of the MAVSDK adapter (onboard.autopilot) on the real stub in this process,
through MAVSDK over real UDP: a parameter the autopilot does not have is a warning event, not a
traceback; refused, unanswered and stuck commands are FlightErrors naming the reason; frozen
telemetry fails the link and its return clears it; positions go out as PX4 accepts them."""

from __future__ import annotations

import asyncio
import json
import math
from collections.abc import AsyncIterator
from typing import Any

import pytest

from acw.simparams import CMD_FAULT_DENY, CMD_FAULT_SILENT, SIM_CMD_FAULT
from onboard.autopilot import MAV_FRAME_GLOBAL_INT, MavsdkAutopilot, ack_result, reposition_fields
from onboard.ports import FlightError
from sitl_stub import autopilot as stub_autopilot
from sitl_stub.server import Stub, StubConfig

pytestmark = pytest.mark.timeout(120)
SPEEDUP = 10.0
MISSING = {"BAT_CRIT_THR", "SIM_PAYLOAD_KG"}


class Rig:
    def __init__(self, stub: Stub, ap: MavsdkAutopilot, events: list[tuple[str, dict[str, Any]]]) -> None:
        self.stub, self.ap, self.events = stub, ap, events
        self.vehicle = stub.vehicle(stub.cfg.fleet.vehicles[0].id)

    def names(self) -> list[str]:
        return [n for n, _ in self.events]

    async def wait_event(self, name: str, timeout: float = 20.0) -> dict[str, Any]:
        async def poll() -> dict[str, Any]:
            while True:
                for n, f in self.events:
                    if n == name:
                        return f
                await asyncio.sleep(0.05)
        return await asyncio.wait_for(poll(), timeout)


async def start(world, fleet, **adapter: Any) -> tuple[Stub, MavsdkAutopilot, list[tuple[str, dict[str, Any]]]]:
    stub = await Stub(StubConfig(world, fleet, speedup=SPEEDUP, vehicles=1)).start()
    events: list[tuple[str, dict[str, Any]]] = []
    v = fleet.vehicles[0]
    ap = MavsdkAutopilot(f"udpin://0.0.0.0:{v.api_port}", world.origin,
                         on_event=lambda n, f: events.append((n, f)), **adapter)
    await ap.connect(30)
    await ap.wait_ready(30)
    return stub, ap, events


@pytest.fixture
async def rig(world, fleet) -> AsyncIterator[Rig]:
    stub, ap, events = await start(world, fleet)
    try:
        yield Rig(stub, ap, events)
    finally:
        ap.close()
        await stub.stop()


def test_reposition_is_command_int_in_global_int_frame() -> None:
    f = reposition_fields(3, 47.3977421, 8.5455939, 491.25)
    assert f["frame"] == MAV_FRAME_GLOBAL_INT == 5 and f["command"] == 192
    assert (f["x"], f["y"], f["z"]) == (473977421, 85455939, 491.25)
    assert f["param1"] == -1.0 and f["param2"] == 1.0 and f["param4"] is None  # null → NaN on the wire
    assert json.loads(json.dumps(f)) == f
    assert ack_result('{"result": 9}') == 9 and ack_result("") == -1 and ack_result("[]") == -1


async def test_missing_parameters_are_warnings(world, fleet, monkeypatch) -> None:
    """An autopilot without BAT_CRIT_THR and SIM_PAYLOAD_KG (a real PX4 has no SIM_PAYLOAD_KG):
    a warning event each, the default critical level, no exception."""
    read, write = stub_autopilot._HANDLERS["PARAM_REQUEST_READ"], stub_autopilot._HANDLERS["PARAM_SET"]

    def hide(handler):
        def without(ap, msg, link, addr, control) -> None:
            if stub_autopilot._text(msg.param_id) not in MISSING:
                handler(ap, msg, link, addr, control)
        return without

    monkeypatch.setitem(stub_autopilot._HANDLERS, "PARAM_REQUEST_READ", hide(read))
    monkeypatch.setitem(stub_autopilot._HANDLERS, "PARAM_SET", hide(write))
    stub, ap, events = await start(world, fleet)
    try:
        await ap.set_payload(1.5)
        await ap.set_payload(0.0)  # tried once, then left alone
        missing = [f for n, f in events if n == "param_unavailable"]
        assert [f["name"] for f in missing] == ["BAT_CRIT_THR", "SIM_PAYLOAD_KG"]
        assert all(f["error"] for f in missing)
        assert ap.critical_level == pytest.approx(0.07) and ap.connected and not ap.link_failed
    finally:
        ap.close()
        await stub.stop()


async def test_refused_goto_names_the_result(rig) -> None:
    ap = rig.ap
    await rig.stub.wait_until(rig.vehicle.ready, timeout=30)  # PX4's boot-time health checks
    await ap.takeoff(3.0)
    await rig.stub.wait_until(lambda: rig.vehicle.in_air and rig.vehicle.pos[2] > 2.5, timeout=30)
    await ap.goto((2.0, 1.0, 3.0))  # accepted in the air (frame 5)
    await rig.stub.wait_until(lambda: math.hypot(rig.vehicle.pos[0] - 2.0, rig.vehicle.pos[1] - 1.0) < 0.5, timeout=30)
    rig.vehicle.set_param(SIM_CMD_FAULT, CMD_FAULT_DENY)
    for call, what in ((ap.land, "land"), (ap.hold, "hold"), (lambda: ap.goto((0.0, 0.0, 3.0)), "goto")):
        with pytest.raises(FlightError, match=f"{what}: (COMMAND_)?DENIED"):
            await call()
    assert ap.connected and not ap.link_failed  # refusals are answers: the link is fine


async def test_unanswered_command_times_out(rig) -> None:
    await rig.stub.wait_until(rig.vehicle.ready, timeout=30)
    rig.vehicle.set_param(SIM_CMD_FAULT, CMD_FAULT_SILENT)
    with pytest.raises(FlightError, match="arm: TIMEOUT"):
        await rig.ap.takeoff(3.0)
    assert not rig.ap.link_failed  # MAVSDK gave up by itself: not a stuck worker


async def test_stuck_call_fails_the_link_then_recovers(rig) -> None:
    """A MAVSDK call that never comes back (its worker stuck): the time-out fails the link, the
    next command is refused at once instead of queueing behind it; the call's return clears it."""
    ap = rig.ap
    release = asyncio.Event()
    with pytest.raises(FlightError, match="hold: no answer within 0 s"):
        await ap._run("hold", release.wait, timeout=0.3)
    assert ap.link_failed.startswith("MAVSDK call 'hold' stuck") and not ap.connected
    with pytest.raises(FlightError, match="autopilot link failed"):
        await ap.land()
    release.set()
    await rig.wait_event("autopilot_link_recovered")
    assert ap.connected and not ap.link_failed
    assert "autopilot_link_failed" in rig.names()


async def test_frozen_telemetry_fails_the_link(world, fleet) -> None:
    """No position while the heartbeat goes on: the watchdog fails the link; positions back, cleared."""
    stub, ap, events = await start(world, fleet, telemetry_stale=1.0)
    try:
        rig = Rig(stub, ap, events)
        build = stub_autopilot.Autopilot._build

        def no_position(self, mid: int):  # the stub stops streaming GLOBAL_POSITION_INT
            return None if mid == 33 else build(self, mid)

        stub_autopilot.Autopilot._build = no_position  # type: ignore[method-assign]
        try:
            frozen = await rig.wait_event("telemetry_frozen")
            assert frozen["silent"] >= 1.0
            assert ap.link_failed.startswith("telemetry frozen") and not ap.connected
            with pytest.raises(FlightError, match="telemetry frozen"):
                await ap.goto((0.0, 0.0, 3.0))
        finally:
            stub_autopilot.Autopilot._build = build  # type: ignore[method-assign]
        await rig.wait_event("autopilot_link_recovered")
        assert ap.connected
    finally:
        ap.close()
        await stub.stop()


async def test_not_connected_and_failsafe_refuse(world) -> None:
    ap = MavsdkAutopilot("udpin://0.0.0.0:1", world.origin)
    with pytest.raises(FlightError, match="land: not connected"):
        await ap.land()
    ap._action = object()
    ap.failsafe = "RETURN_TO_LAUNCH mode"
    with pytest.raises(FlightError, match="failsafe"):
        await ap.disarm()
