"""The companion when the autopilot misbehaves: every flight command refused, commands never
answered, PX4's critical-battery failsafe. The real stub (SIM_CMD_FAULT, set over MAVLink
through acw.simctl), `acw agent` as a real process, the scripted GCS stand-in. Judged on
outcomes: a BT failure naming the reason, no hang, and how (and that) the process ends."""

from __future__ import annotations

import asyncio
import signal

import pytest
from test_phase1 import inspect, start_monitoring  # tests/onboard is on sys.path

from acw.simparams import CMD_FAULT_DENY, CMD_FAULT_SILENT, FLIGHT_COMMANDS, SIM_CMD_FAULT
from onboard.agent import EXIT_CANNOT_LAND
from sitl_stub import autopilot as stub_autopilot

pytestmark = pytest.mark.timeout(150)

# Wall seconds: generous bounds for a loaded 2-core machine; a hang never ends.
EXIT_BOUND = 60.0
SIGTERM_BOUND = 15.0


async def airborne_with_task(rig) -> None:
    """Started, flying its inspection (so there is something to fail)."""
    await rig.start()
    await rig.gcs.send_queue(rig.vehicle.sysid, 1, [inspect()])
    await rig.stub.wait_until(lambda: rig.sim.in_air and rig.sim.pos[2] > 1.0, timeout=40)


async def flight_failure(rig, text: str, since: int) -> dict:
    return await rig.wait_event("flight_failure", lambda r: text in r["error"], since=since, timeout=40)


async def test_refused_commands_fail_the_tree_and_exit_nonzero(rig) -> None:
    """Every flight command DENIED: the move fails with the reason, mission over cannot land
    the vehicle, and the process exits EXIT_CANNOT_LAND with the reason logged."""
    await airborne_with_task(rig)
    mark = rig.mark()
    await rig.set_param(SIM_CMD_FAULT, CMD_FAULT_DENY)
    failure = await flight_failure(rig, "DENIED", mark)
    assert failure["error"].split(":")[0] in ("goto", "land", "take-off", "arm", "hold")
    await rig.gcs.send_mission_over(rig.vehicle.sysid)
    assert await asyncio.wait_for(rig.proc.wait(), EXIT_BOUND) == EXIT_CANNOT_LAND
    done = rig.events("mission_over_done")[-1]
    assert done["reached_station"] is False and done["reason"].startswith("cannot land") and "DENIED" in done["reason"]
    assert any("cannot land" in line for line in rig.lines())
    assert rig.sim.in_air  # left where it was, as reported
    assert rig.events("stop")[-1]["exit_code"] == EXIT_CANNOT_LAND


async def test_silent_autopilot_times_out_and_sigterm_ends_the_process(rig) -> None:
    """Flight commands never answered: MAVSDK's retransmissions give up, the move fails with
    the reason (no hang), and SIGTERM still ends the process within a few seconds."""
    await airborne_with_task(rig)
    mark = rig.mark()
    await rig.set_param(SIM_CMD_FAULT, CMD_FAULT_SILENT)
    failure = await flight_failure(rig, "", mark)
    assert "TIMEOUT" in failure["error"] or "no answer" in failure["error"]
    rig.proc.send_signal(signal.SIGTERM)
    assert await asyncio.wait_for(rig.proc.wait(), SIGTERM_BOUND) == 143
    hold = rig.events("hold_on_exit")
    assert hold and hold[-1]["ok"] is False  # it asked, the vehicle did not answer, it left anyway


async def test_silent_autopilot_at_mission_over_exits_nonzero(rig) -> None:
    """Mission over with a vehicle that answers nothing: landing where it is cannot be
    commanded; the process exits non-zero with the reason instead of hanging."""
    await airborne_with_task(rig)
    await rig.set_param(SIM_CMD_FAULT, CMD_FAULT_SILENT)
    await rig.gcs.send_mission_over(rig.vehicle.sysid)
    assert await asyncio.wait_for(rig.proc.wait(), EXIT_BOUND) == EXIT_CANNOT_LAND
    done = rig.events("mission_over_done")[-1]
    assert done["reason"].startswith("cannot land")


async def test_sigterm_in_flight_holds_then_exits(rig) -> None:
    """A healthy vehicle: SIGTERM asks it to hold where it is, then the process exits 143."""
    await airborne_with_task(rig)
    rig.proc.send_signal(signal.SIGTERM)
    assert await asyncio.wait_for(rig.proc.wait(), SIGTERM_BOUND) == 143
    assert rig.events("hold_on_exit")[-1]["ok"] is True
    assert rig.sim.in_air and rig.sim.mode.name == "HOLD"


async def test_failsafe_reported_once_and_no_command_during_it(rig, monkeypatch) -> None:
    """PX4's critical-battery failsafe: one report for the episode however the battery keeps
    falling, and not one flight command from the companion until it is over."""
    commands: list[tuple[float, int]] = []
    handler = stub_autopilot._HANDLERS["COMMAND_LONG"]

    def spy(ap, msg, link, addr, control) -> None:
        if msg.get_srcComponent() != 1 and msg.command in FLIGHT_COMMANDS:  # not the stub's own
            commands.append((ap.now(), msg.command))
        handler(ap, msg, link, addr, control)

    monkeypatch.setitem(stub_autopilot._HANDLERS, "COMMAND_LONG", spy)
    monkeypatch.setitem(stub_autopilot._HANDLERS, "COMMAND_INT", spy)
    await start_monitoring(rig)
    mark = rig.mark()
    await rig.set_param("SIM_BAT_LEVEL", 0.065)
    await rig.wait_line("[Failsafe] The vehicle's own failsafe took over", since=mark, timeout=20)
    started = len(commands)
    for level in (0.05, 0.04, 0.03, 0.02):  # the battery keeps falling during the episode
        await rig.set_param("SIM_BAT_LEVEL", level)
        await rig.stub.run_for(2)
    await rig.stub.wait_until(lambda: not rig.sim.in_air and not rig.sim.armed, timeout=40)
    await rig.stub.run_for(5)
    took_over = [line for line in rig.lines_since(mark) if "failsafe took over" in line]
    assert len(took_over) == 1, took_over
    assert commands[started:] == []  # nothing sent during the episode (landing, disarm: PX4's own)
