"""Shared pads (docs/companion.md, "Pads"): a real companion flying the stub never lands on a
pad another vehicle stands on. The GCS stand-in relays that vehicle as the real GCS does
(ACW_TRAFFIC, state LANDED, echoing every request): the companion holds beside the pad at its
layer and reports the hold every max_hold (ACW_BLOCKED, PAD_OCCUPIED), lands once the pad is
free; a battery emergency while holding goes to the nearest free pad, or, with none free,
lands at the parking station and reports that (NO_FREE_PAD); an idle companion whose pad is
taken lands at its station rather than hovering. The stub's own pad report (its journal)
confirms where the vehicle stood."""

from __future__ import annotations

import math

import pytest
import yaml

from acw.config import load_planner
from acw.dialect import mavlink
from acw.separation import MoveState
from acw.tasks import Assignment, Task, TaskType

pytestmark = pytest.mark.timeout(180)

MAX_HOLD = 6.0
LAYER = 3.5  # instance 0's transit layer


def landed_on(world, pad: str, sysid: int) -> tuple:
    """A vehicle standing on `pad`, as the GCS relays it: LANDED, no set-point."""
    x, y, _ = world.charging_pads[pad]
    return (sysid, (x, y, 0.02), None, MoveState.LANDED, 0)


def recharge(pad: str, level: float = 0.75) -> Assignment:
    return Assignment(Task("recharge_1", TaskType.RECHARGE, pad=pad, target_level=level), agents=("uav_1",))


def short_hold(rig) -> None:
    data = yaml.safe_load(rig.planner_file.read_text())
    data["flight"]["max_hold"] = MAX_HOLD
    rig.planner_file.write_text(yaml.safe_dump(data))


def horizontal(a, b) -> float:
    return math.hypot(a[0] - b[0], a[1] - b[1])


def stub_pad_events(rig, pad: str) -> list[dict]:
    return [e for e in rig.stub.journal.events if e["event"] == "pad_arrived" and e["pad"] == pad]


async def test_a_taken_pad_is_held_beside_reported_and_landed_on_once_free(rig, world) -> None:
    short_hold(rig)
    await rig.start(battery=0.7)
    pad = world.charging_pads["charging_station_3"]
    rig.gcs.traffic = [landed_on(world, "charging_station_3", 99)]
    await rig.gcs.send_queue(rig.vehicle.sysid, 1, [recharge("charging_station_3")])
    hold = await rig.wait_event("separation_hold", timeout=60)
    assert hold["blocker"] == "vehicle 99"
    await rig.gcs.wait_for("ACW_INTENT", lambda f: f["state"] == mavlink.ACW_MOVE_STATE_HOLDING)
    # Beside the pad (not over it: the vehicle on it can always climb out), at its layer.
    await rig.stub.run_for(4)
    assert rig.sim.in_air and 2.0 < horizontal(rig.sim.pos, pad) < 4.0, rig.sim.pos
    assert abs(rig.sim.pos[2] - LAYER) < 0.3, rig.sim.pos
    # Reported after max_hold, again every max_hold, never landed meanwhile.
    first = await rig.gcs.wait_for("ACW_BLOCKED", timeout=60)
    assert (first["reason"], first["pad"], first["blocker"], first["task_id"]) == (
        mavlink.ACW_BLOCKED_REASON_PAD_OCCUPIED, "charging_station_3", 99, "recharge_1")
    assert (first["x"], first["y"], first["z"]) == pytest.approx(pad) and first["held"] >= MAX_HOLD
    await rig.gcs.wait_for("ACW_BLOCKED", lambda f: f["held"] >= 2 * MAX_HOLD, timeout=60)
    await rig.wait_line("asked the GCS for another pad or a later slot")
    assert rig.sim.in_air and not stub_pad_events(rig, "charging_station_3")
    assert not [e for e in rig.events("charging") if e["pad"] == "charging_station_3"]
    # The other vehicle leaves: the companion lands on the pad and charges.
    rig.gcs.traffic = []
    await rig.wait_event("charging", lambda e: e["pad"] == "charging_station_3", timeout=60)
    result = await rig.gcs.wait_for("ACW_TASK_RESULT", lambda f: f["task_id"] == "recharge_1", timeout=60)
    assert result["outcome"] == 0
    # The stub saw it stand there, alone (the other vehicle is only relayed).
    (arrived,) = stub_pad_events(rig, "charging_station_3")
    assert arrived["occupants"] == [rig.vehicle.id] and arrived["sysid"] == rig.vehicle.sysid
    # Every landing was asked for and echoed first: a request for the column over the pad.
    asks = [f for name, f in rig.gcs.received if name == "ACW_INTENT" and f["state"] == mavlink.ACW_MOVE_STATE_REQUESTING
            and horizontal((f["x"], f["y"]), pad) < 0.5 and f["z"] < 0.5]
    assert asks, "the descent onto the pad was never asked for"


async def test_the_battery_failing_while_holding_goes_to_the_nearest_free_pad(rig, world) -> None:
    await rig.start(battery=0.6)
    rig.gcs.traffic = [landed_on(world, "charging_station_3", 99)]
    await rig.gcs.send_queue(rig.vehicle.sysid, 1, [recharge("charging_station_3")])
    await rig.wait_event("separation_hold", timeout=60)
    mark = rig.mark()  # (it charged on its own pad at the start, before the queue)
    # Just above the reserve: holding counts as no task, so the trip down and the reserve
    # are what the battery must keep — it no longer does.
    await rig.set_param("SIM_BAT_LEVEL", 0.165)
    enough = await rig.gcs.wait_for("ACW_BATTERY_ENOUGH", lambda f: f["enough"] == 0, timeout=30)
    assert enough["task_id"] == "recharge_1"
    chosen = await rig.wait_event("pad_chosen", timeout=30)
    # From beside charging_station_3 (7.5, 10): charging_station_5 (10, 20) is the nearest free.
    assert (chosen["pad"], chosen["instead_of"], chosen["blocker"]) == (
        "charging_station_5", "charging_station_3", "vehicle 99")
    charging = await rig.wait_event("charging", timeout=60, since=mark)
    assert charging["pad"] == "charging_station_5"
    assert stub_pad_events(rig, "charging_station_5") and not stub_pad_events(rig, "charging_station_3")
    # Charging there while the battery is not enough: it stays on the pad.
    await rig.stub.run_for(5)
    assert not rig.sim.in_air and rig.sim.standing_pad == "charging_station_5" and rig.sim.charging


async def test_no_free_pad_in_an_emergency_lands_at_the_nearer_spot_and_reports_it(rig, world) -> None:
    """Every pad taken, the battery not enough: it lands where it waits for a pad, not
    charging, and reports it (NO_FREE_PAD) at once and every max_hold — beside the pad it
    wanted (its station is farther), or at its station when that is nearer."""
    short_hold(rig)
    await rig.start(battery=0.6)
    # Every pad taken, the one it starts on too (by the time it has left it).
    everyone = [landed_on(world, p, 90 + k) for k, p in enumerate(world.charging_pads)]
    rig.gcs.traffic = everyone
    await rig.gcs.send_queue(rig.vehicle.sysid, 1, [recharge("charging_station_3")])
    hold = await rig.wait_event("separation_hold", timeout=60)
    assert hold["blocker"] == "vehicle 92"
    mark = rig.mark()
    await rig.set_param("SIM_BAT_LEVEL", 0.165)
    parked = await rig.wait_event("parked", timeout=60)
    assert parked["emergency"] is True and parked["station"] == "beside charging_station_3"
    report = await rig.gcs.wait_for("ACW_BLOCKED", lambda f: f["reason"] == mavlink.ACW_BLOCKED_REASON_NO_FREE_PAD,
                                    timeout=60)
    pad = world.charging_pads["charging_station_3"]
    assert report["pad"] == "charging_station_3" and report["task_id"] == ""
    # Landed beside the pad, out of its charging area and of the clearance of the vehicle on
    # it: safe, not charging, reported again every max_hold.
    await rig.stub.wait_until(lambda: not rig.sim.in_air and not rig.sim.armed, timeout=30)
    assert 2.0 < horizontal(rig.sim.pos, pad) < 4.5, rig.sim.pos
    level = rig.sim.level
    again = await rig.gcs.wait_for("ACW_BLOCKED", lambda f: f["reason"] == mavlink.ACW_BLOCKED_REASON_NO_FREE_PAD
                                   and f["held"] >= MAX_HOLD, timeout=60)
    assert horizontal((again["x"], again["y"]), rig.sim.pos) < 1.0
    assert not rig.sim.in_air and rig.sim.level <= level
    assert not [e for e in rig.events()[mark:] if e["event"] == "charging"]
    # A new queue while it stands there (the same pad, still taken): it parks where it stands,
    # no take-off to move a few metres (a climb into the column others hold in beside a pad).
    takeoffs = sum(1 for e in rig.stub.journal.events if e["event"] == "takeoff")
    again_mark, frames = rig.mark(), len(rig.gcs.received)
    await rig.gcs.send_queue(rig.vehicle.sysid, 2, [recharge("charging_station_3")])
    await rig.wait_event("parked", timeout=60, since=again_mark)
    await rig.gcs.wait_for("ACW_BLOCKED", lambda f: f["reason"] == mavlink.ACW_BLOCKED_REASON_NO_FREE_PAD,
                           timeout=60, start=frames)
    assert sum(1 for e in rig.stub.journal.events if e["event"] == "takeoff") == takeoffs
    assert not rig.sim.in_air
    # A pad comes free: it flies there and charges.
    rig.gcs.traffic = [e for e in everyone if e[0] != 91]  # charging_station_2
    await rig.wait_line("charging_station_2 is free: flying there", timeout=30)
    charging = await rig.wait_event("charging", timeout=60, since=mark)
    assert charging["pad"] == "charging_station_2" and stub_pad_events(rig, "charging_station_2")
    await rig.stub.run_for(5)
    assert not rig.sim.in_air and rig.sim.standing_pad == "charging_station_2" and rig.sim.charging


@pytest.mark.parametrize("rig", ["station_1"], indirect=True)
async def test_an_idle_companion_whose_pad_is_taken_lands_at_its_station(rig, world) -> None:
    """Done with its work and not full, it wants its own pad (charging_station_1): taken, it
    lands at its parking station instead of hovering, and charges once the pad is free."""
    await rig.start()  # full: it rests where it is until it has flown
    rig.gcs.traffic = [landed_on(world, "charging_station_1", 99)]
    wp = (-2.0, 0.0, 2.0)
    task = Assignment(Task("task_1", TaskType.INSPECT, waypoints=(wp,)), agents=("uav_1",), waypoints=(wp,))
    await rig.gcs.send_queue(rig.vehicle.sysid, 1, [task])
    await rig.wait_line("[TakeImage] INSPECT TASK FINISHED (true)", timeout=60)
    parked = await rig.wait_event("parked", timeout=60)
    assert (parked["pad"], parked["station"], parked["emergency"]) == ("charging_station_1", "station_1", False)
    await rig.stub.wait_until(lambda: not rig.sim.in_air and not rig.sim.armed, timeout=30)
    station = world.parking_stations["station_1"]
    assert horizontal(rig.sim.pos, station) < 1.0
    await rig.stub.run_for(10)
    assert not rig.sim.in_air and not rig.events("charging")  # it started full: it never charged yet
    assert not rig.gcs.messages("ACW_BLOCKED")  # nothing for the GCS to resolve: it is not short of battery
    rig.gcs.traffic = []
    await rig.wait_line("charging_station_1 is free: flying there", timeout=30)
    charging = await rig.wait_event("charging", timeout=60)
    assert charging["pad"] == "charging_station_1" and stub_pad_events(rig, "charging_station_1")


# ---------------------------------------------------------------- pads shared in time


def took_off(lines: list[str]) -> bool:
    return any("Calling take_off" in line for line in lines)


def shared(rig) -> None:
    """The planner config's shared_pads: true (more vehicles than pads, docs/planner.md)."""
    data = yaml.safe_load(rig.planner_file.read_text())
    data["shared_pads"] = True
    data["flight"]["max_hold"] = MAX_HOLD
    rig.planner_file.write_text(yaml.safe_dump(data))


@pytest.mark.parametrize("rig", ["station_1"], indirect=True)
async def test_idle_with_shared_pads_rests_at_its_station_and_takes_no_pad(rig, world) -> None:
    """Not full, on the ground at its station, idle: with pads shared it rests there (the
    planner books pads, idle time takes none). After a task it flies back to its station and
    lands there, not on its pad."""
    shared(rig)
    await rig.start(battery=0.7)
    await rig.stub.run_for(20)
    assert not rig.sim.in_air and not rig.events("charging") and not took_off(rig.lines())
    wp = (-2.0, 0.0, 2.0)
    task = Assignment(Task("task_1", TaskType.INSPECT, waypoints=(wp,)), agents=("uav_1",), waypoints=(wp,))
    await rig.gcs.send_queue(rig.vehicle.sysid, 1, [task])
    await rig.wait_line("[TakeImage] INSPECT TASK FINISHED (true)", timeout=60)
    rest = await rig.wait_event("rest_at_station", timeout=30)
    assert rest["station"] == "station_1"
    await rig.stub.wait_until(lambda: not rig.sim.in_air and not rig.sim.armed, timeout=30)
    assert horizontal(rig.sim.pos, world.parking_stations["station_1"]) < 1.0
    await rig.stub.run_for(10)
    assert not rig.sim.in_air and not rig.events("charging") and not stub_pad_events(rig, "charging_station_1")


@pytest.mark.parametrize("rig", ["station_1"], indirect=True)
async def test_idle_far_from_its_station_tops_up_on_the_nearest_pad_then_flies_home(rig, world) -> None:
    """Idle after a task by charging_station_5, with too little battery to fly back to its
    station keeping the reserve (enough for the nearest pad): it does not rest out there
    (`far_from_home`) — it tops up on the pad nearest to it, to full, then flies home."""
    shared(rig)
    wp = (10.0, 22.0, 3.0)  # 2 m from charging_station_5 (10, 20), 22 m from station_1 (-5, 5)
    model = load_planner(rig.planner_file).energy
    home = model.flight(wp, world.parking_stations["station_1"])[0]
    near = model.flight(wp, world.charging_pads["charging_station_5"])[0]
    assert near + 0.02 < home
    await rig.start(battery=0.8)
    task = Assignment(Task("task_1", TaskType.INSPECT, waypoints=(wp,)), agents=("uav_1",), waypoints=(wp,))
    await rig.gcs.send_queue(rig.vehicle.sysid, 1, [task])
    # While it images: short of the flight home with the reserve, enough for the image and
    # the nearest pad; nothing drained from then on, so the level it decides on is this one.
    await rig.wait_line("[TakeImage] Calling Lower-level controllers", timeout=60)
    await rig.set_param("SIM_BAT_SCALE", 0.0)
    await rig.set_param("SIM_BAT_LEVEL", model.reserve + (home + near) / 2 + 0.005)
    await rig.wait_line("[TakeImage] INSPECT TASK FINISHED (true)", timeout=60)
    charging = await rig.wait_event("charging", timeout=60)
    assert charging["pad"] == "charging_station_5"
    assert not rig.events("rest_at_station")
    rest = await rig.wait_event("rest_at_station", timeout=240)
    assert rest["pad"] == "charging_station_5" and rest["station"] == "station_1" and rig.sim.level >= 0.985
    await rig.stub.wait_until(lambda: rig.sim.in_air, timeout=30)
    await rig.stub.wait_until(lambda: not rig.sim.in_air and not rig.sim.armed, timeout=60)
    assert horizontal(rig.sim.pos, world.parking_stations["station_1"]) < 1.0


async def test_idle_on_a_shared_pad_charges_full_then_leaves_it_for_its_station(rig, world) -> None:
    """Idle on a pad (it starts on its own): it charges to full there, then takes off and
    rests at its parking station, leaving the pad to the vehicles the planner books on it."""
    shared(rig)
    await rig.start(battery=0.4)
    charging = await rig.wait_event("charging", timeout=60)
    assert charging["pad"] == "charging_station_1"
    rest = await rig.wait_event("rest_at_station", timeout=120)
    assert rest["pad"] == "charging_station_1" and rig.sim.level >= 0.985
    await rig.stub.wait_until(lambda: rig.sim.in_air, timeout=30)
    await rig.stub.wait_until(lambda: not rig.sim.in_air and not rig.sim.armed, timeout=30)
    assert horizontal(rig.sim.pos, world.parking_stations["station_1"]) < 1.0
    assert [e["pad"] for e in rig.stub.journal.events if e["event"] == "pad_left"] == ["charging_station_1"]
    mark = rig.mark()
    await rig.stub.run_for(10)
    assert not rig.sim.in_air and not took_off(rig.lines_since(mark)) and len(rig.events("charging")) == 1


@pytest.mark.parametrize("rig", ["station_1"], indirect=True)
async def test_a_booked_pad_still_taken_is_waited_for_on_the_ground(rig, world) -> None:
    """A planner Recharge on a pad another vehicle stands on, this vehicle still landed: it
    waits on the ground (nothing drained, as the planner's replay counts it), reports the wait
    every max_hold (ACW_BLOCKED, PAD_OCCUPIED), and flies there once the pad is free."""
    shared(rig)
    await rig.start(battery=0.5)
    rig.gcs.traffic = [landed_on(world, "charging_station_1", 99)]
    rig.gcs.send_traffic_now(rig.vehicle.sysid)
    await rig.gcs.send_queue(rig.vehicle.sysid, 1, [recharge("charging_station_1")])
    wait = await rig.wait_event("pad_wait_ground", timeout=30)
    assert (wait["pad"], wait["blocker"]) == ("charging_station_1", "vehicle 99")
    level = rig.sim.level
    first = await rig.gcs.wait_for("ACW_BLOCKED", timeout=60)
    assert (first["reason"], first["pad"], first["blocker"], first["task_id"]) == (
        mavlink.ACW_BLOCKED_REASON_PAD_OCCUPIED, "charging_station_1", 99, "recharge_1")
    assert first["held"] >= MAX_HOLD
    assert not rig.sim.in_air and not rig.sim.armed and rig.sim.level >= level - 1e-6  # nothing drained
    rig.gcs.traffic = []
    charging = await rig.wait_event("charging", timeout=60)
    assert charging["pad"] == "charging_station_1" and stub_pad_events(rig, "charging_station_1")
