"""The blackboard, the conditions and the emergency protocol, without sockets (fast)."""

from __future__ import annotations

import io
import math
from dataclasses import replace

import pytest

from acw.config import PlannerConfig
from acw.energy import trip_to_pad
from acw.link.codec import TrafficEntry
from acw.separation import MoveState
from acw.simclock import SimClock
from acw.tasks import AcwType, Assignment, Task, TaskOutcome, TaskType
from onboard.bt.nodes import conditions
from onboard.context import AgentContext
from onboard.emergency import check_battery, check_failsafe, check_planner_beacon, planner_heard, required_energy
from onboard.log import AgentLog
from onboard.pads import REACH_MARGIN, emergency_pad, emergency_spot, nearest_free_pad


class FakeAutopilot:
    def __init__(self, position=(-10.0, 10.0, 0.0), battery=1.0) -> None:
        self.position, self.battery = position, battery
        self.in_air = self.armed = False
        self.connected, self.failsafe, self.critical_level = True, "", 0.07


class RecordingUplink:
    def __init__(self) -> None:
        self.sent: list[tuple] = []

    def task_result(self, *a) -> None:
        self.sent.append(("task_result", *a))

    def battery_enough(self, *a) -> None:
        self.sent.append(("battery_enough", *a))

    def permission_request(self, *a) -> None:
        self.sent.append(("permission_request", *a))


@pytest.fixture
def ctx(world):
    clock = SimClock(1000.0)
    c = AgentContext("uav_1", AcwType.PHYSICAL, world, PlannerConfig(), clock, FakeAutopilot(),
                     AgentLog("uav_1", clock.now, stream=io.StringIO()), RecordingUplink(),
                     home_pad="charging_station_1", parking="station_1")
    return c


def deliver(tid="t_d", tool="hammer"):
    return Assignment(Task(tid, TaskType.DELIVER, tool=tool, human="human_target_1"))


def monitor(tid="t_m"):
    return Assignment(Task(tid, TaskType.MONITOR, human="human_target_1", distance=1.5, number=2),
                      agents=("uav_1", "uav_2"), formation="pair", slot=1)


def test_task_conditions_follow_the_head_of_the_queue(ctx) -> None:
    assert conditions.Idle("Idle", ctx).check()
    ctx.set_queue(1, [deliver(), monitor()])
    assert not conditions.Idle("Idle", ctx).check()
    assert conditions.IsTaskDeliverTool("x", ctx).check() and not conditions.IsTaskMonitor("x", ctx).check()


def test_tool_to_drop_and_station(ctx, world) -> None:
    ctx.held_tool = "wrench"
    assert ctx.needs_tool_drop()  # idle with a tool: back to its station
    ctx.set_queue(1, [deliver(tool="wrench")])
    assert not ctx.needs_tool_drop() and conditions.HasTool("x", ctx).check()
    ctx.set_queue(2, [deliver(tool="hammer")])
    assert ctx.needs_tool_drop()
    s = world.tool_position("wrench")
    assert ctx.tool_station_point() == (s[0], s[1], s[2] + 1.0)


def test_monitor_slot_and_near_human(ctx) -> None:
    ctx.set_queue(1, [monitor()])
    # pair formation, slot 1: opposite side (west) of the human, 1.5 m away, 2 m up
    assert ctx.human_target() == pytest.approx((-1.5, 10.0, 3.85))
    ctx.autopilot.in_air = True
    ctx.autopilot.position = (-2.4, 10.0, 3.8)
    assert conditions.IsNearHuman("x", ctx).check()  # within 1.5 + 1 m
    ctx.autopilot.position = (-2.6, 10.0, 3.8)
    assert not conditions.IsNearHuman("x", ctx).check()
    ctx.humans["human_target_1"] = (-1.0, 10.0, 1.85)  # the human moved: the slot follows
    assert ctx.human_target() == pytest.approx((-2.5, 10.0, 3.85))


def test_inspection_waypoints_in_order_and_progress(ctx) -> None:
    wps = ((0.0, 0.0, 2.0), (10.0, 10.0, 2.0))
    a = Assignment(Task("t_i", TaskType.INSPECT, waypoints=wps + ((5.0, 5.0, 2.0),)), waypoints=wps)
    ctx.set_queue(1, [a])
    assert ctx.next_waypoint() == wps[0]
    ctx.visited[("t_i", "inspect")] = [wps[0]]
    assert ctx.next_waypoint() == wps[1]  # only this agent's subset, in its order


def test_preempted_task_is_reported_halted_once(ctx) -> None:
    ctx.set_queue(1, [monitor()])
    ctx.mark_started()
    ctx.set_queue(2, [monitor()])  # same task still first: nothing to report
    assert ctx.uplink.sent == []
    ctx.set_queue(3, [deliver(), monitor()])
    assert ctx.uplink.sent == [("task_result", "t_m", 2, TaskOutcome.HALTED, "replan")]
    ctx.set_queue(4, [Assignment(Task("t_d", TaskType.INSPECT, waypoints=((0.0, 0.0, 2.0),)))])
    assert len(ctx.uplink.sent) == 1  # the delivery never started


def test_battery_emergency_and_recovery(ctx) -> None:
    ctx.set_queue(1, [monitor()])
    ctx.mark_started()
    check_battery(ctx)
    assert ctx.battery_enough and ctx.queue
    ctx.autopilot.battery = 0.2  # the monitoring horizon and the trip back leave less than the reserve
    check_battery(ctx)
    assert not ctx.battery_enough and ctx.queue == []
    kinds = [s[0] for s in ctx.uplink.sent]
    assert kinds == ["battery_enough", "task_result"]
    assert ctx.uplink.sent[0][1] is False and ctx.uplink.sent[1][4] == "battery"
    ctx.autopilot.battery = 0.9
    check_battery(ctx)
    assert not ctx.battery_enough  # below the planner's recharge target
    ctx.autopilot.battery = PlannerConfig().recharge_target
    ctx.autopilot.in_air = True
    check_battery(ctx)
    assert not ctx.battery_enough  # at the target but still flying: restored only once landed
    ctx.autopilot.in_air = False
    check_battery(ctx)
    assert ctx.battery_enough and ctx.uplink.sent[-1][:2] == ("battery_enough", True)


def test_planner_timeout_empties_the_queue(ctx) -> None:
    ctx.set_queue(1, [monitor()])
    check_planner_beacon(ctx)  # never heard: nothing happens
    assert ctx.queue
    planner_heard(ctx)
    ctx.last_planner_beacon -= ctx.planner.timing.beacon_timeout + 1
    check_planner_beacon(ctx)
    assert not ctx.gcs_connected and ctx.queue == [] and ctx.state_name() == "emergency"
    planner_heard(ctx)
    assert ctx.gcs_connected and "[beaconCallback] Planner heard again: rejoining the mission" in ctx.log.lines


def test_failsafe_critical_battery(ctx) -> None:
    assert not check_failsafe(ctx)
    ctx.autopilot.battery = 0.05
    assert check_failsafe(ctx) and not ctx.battery_enough
    ctx.autopilot.battery = 0.5
    assert not check_failsafe(ctx)
    ctx.autopilot.failsafe = "RETURN_TO_LAUNCH mode"
    assert check_failsafe(ctx)


def test_agent_command_builds_acw_agent_argv() -> None:
    import sys

    from onboard.agent import agent_command

    argv = agent_command("uav_2", speedup=20, port_offset=300, insecure=True, journal=None)
    assert argv == [sys.executable, "-m", "onboard", "--id", "uav_2", "--speedup", "20", "--port-offset", "300",
                    "--insecure"]


def recharge(pad: str, tid: str = "recharge_1") -> Assignment:
    return Assignment(Task(tid, TaskType.RECHARGE, pad=pad, target_level=0.4), agents=("uav_1",))


def test_the_energy_check_counts_on_the_pad_of_the_next_recharge(ctx, world) -> None:
    """Pads are shared: the check may count on the pad the planner gave this vehicle next (a
    slot of its own) and its own pad, the nearer; on no other."""
    wp = (10.0, 12.0, 3.0)  # next to charging_station_3, far from its own charging_station_1
    inspect = Assignment(Task("t_i", TaskType.INSPECT, waypoints=(wp,)), agents=("uav_1",), waypoints=(wp,))
    assert ctx.free_pads() == ["charging_station_1"]
    ctx.set_queue(1, [inspect, recharge("charging_station_3"), recharge("charging_station_5", "recharge_2")])
    assert ctx.free_pads() == ["charging_station_3", "charging_station_1"]
    ctx.autopilot.position = (10.0, 13.0, 3.0)
    near = required_energy(ctx)
    ctx.set_queue(2, [inspect])
    far = required_energy(ctx)
    assert far > near + 0.005  # the flight home costs more than the flight to the pad next door
    ctx.autopilot.battery = near + 0.002
    ctx.set_queue(3, [inspect, recharge("charging_station_3")])
    check_battery(ctx)
    assert ctx.battery_enough and ctx.queue
    ctx.set_queue(4, [inspect])  # no recharge planned: only its own pad counts, far away
    check_battery(ctx)
    assert not ctx.battery_enough


def test_with_pads_shared_in_time_the_energy_check_counts_the_nearest_pad(ctx, world) -> None:
    """No pad is a vehicle's own when pads are shared: past its last planned recharge the
    check counts the nearest pad, as the planner does (gcs.planner.sim.companion_checks), so
    a last part the planner sized to the pad by its end is not refused for the flight home."""
    ctx.planner = replace(ctx.planner, shared_pads=True)
    wp = (10.0, 12.0, 3.0)
    inspect = Assignment(Task("t_i", TaskType.INSPECT, waypoints=(wp,)), agents=("uav_1",), waypoints=(wp,))
    ctx.set_queue(1, [inspect])
    assert sorted(ctx.free_pads()) == sorted(world.charging_pads)
    ctx.set_queue(2, [inspect, recharge("charging_station_5")])
    assert ctx.free_pads()[0] == "charging_station_5" and sorted(ctx.free_pads()) == sorted(world.charging_pads)
    ctx.autopilot.position = (10.0, 13.0, 3.0)
    ctx.set_queue(3, [inspect])
    near = required_energy(ctx)
    ctx.autopilot.battery = near + 0.002
    check_battery(ctx)
    assert ctx.battery_enough and ctx.queue  # charging_station_3, next door, counts


def test_an_emergency_pad_choice_lasts_until_the_planner_namesemergency_pad(ctx) -> None:
    ctx.pad_choice, ctx.pad_refused = "charging_station_5", "charging_station_3"
    assert ctx.charging_pad()[0] == "charging_station_5" and ctx.free_pads() == ["charging_station_5"]
    ctx.set_queue(1, [recharge("charging_station_3")])  # the pad it found taken, again: the choice stands
    assert ctx.charging_pad()[0] == "charging_station_5"
    ctx.set_queue(2, [recharge("charging_station_2")])  # another pad: the planner's
    assert ctx.charging_pad()[0] == "charging_station_2" and (ctx.pad_choice, ctx.pad_refused) == ("", "")
    ctx.parked_for_pad = "charging_station_2"
    ctx.set_queue(3, [])
    assert ctx.parked_for_pad == "" and ctx.charging_pad()[0] == "charging_station_1"


def test_an_idle_vehicle_charges_on_the_pad_it_stands_on(ctx) -> None:
    """A planner Recharge with nothing after it leaves the vehicle on that pad (the planner
    books it there): idle, it tops up where it stands instead of flying to its own pad."""
    ctx.set_queue(1, [recharge("charging_station_3")])
    assert ctx.charging_pad()[0] == "charging_station_3"
    ctx.landed_on_pad = "charging_station_3"  # Recharge judged the touch-down there
    ctx.autopilot.position = (10.0 + 1.6, 10.0, 0.0)  # the grounded estimate drifts beyond the pad's area
    ctx.finish_task(ctx.head(), TaskOutcome.SUCCESS)
    assert ctx.charging_pad()[0] == "charging_station_3" and ctx.free_pads() == ["charging_station_3"]
    assert conditions.IsNearChargingPad("IsNearChargingPad", ctx).check()  # on it: Recharge, no flight
    ctx.autopilot.in_air = True  # taken off: its own pad again
    assert ctx.charging_pad()[0] == "charging_station_1"
    # A judgement left over from before a take-off it did not see through, landed elsewhere
    # since (its parking station): not the pad it stands on, so no Recharge there.
    ctx.autopilot.in_air, ctx.autopilot.position = False, (-5.0, 5.0, 0.0)
    assert ctx.charging_pad()[0] == "charging_station_1"
    assert not conditions.IsNearChargingPad("IsNearChargingPad", ctx).check()


def test_an_emergency_takes_only_a_free_pad_the_battery_still_reaches(ctx) -> None:
    """The nearest pad nobody has in the picture, if the flight down onto it leaves the
    battery above the autopilot's critical level; else none (the parking station instead)."""
    ctx.gcs_connected = False  # decide by the last whole picture
    ctx.picture.add_part(1, 0, 1, 0, [TrafficEntry(7, (10.0, 10.0, 0.0), None, MoveState.LANDED, 0)], 1, 0.0)
    ctx.autopilot.position, ctx.autopilot.in_air = (7.5, 10.0, 3.5), True  # beside charging_station_3
    ctx.autopilot.battery = 0.15
    assert nearest_free_pad(ctx) == "charging_station_5"  # 10 m on; charging_station_3 is taken
    ctx.autopilot.battery = 0.09  # 2 % above PX4's 7 %: not even that flight
    assert nearest_free_pad(ctx) is None


def test_an_emergency_reaching_no_free_pad_parks_or_waits_for_one_it_reaches(ctx, world) -> None:
    """No free pad within reach: land to wait if the battery reaches the spot (None: park) —
    its parking station, or beside the pad it wanted when that is nearer (emergency_spot);
    else the nearest pad it does reach, taken as it is, to wait beside (hold); else the
    nearest free pad all the same — the best chance it has."""
    taken = [TrafficEntry(90 + k, world.charging_pads[p], None, MoveState.LANDED, 0)
             for k, p in enumerate(world.charging_pads) if p != "charging_station_5"]
    ctx.gcs_connected = False
    ctx.picture.add_part(1, 0, 1, 0, taken, 1, 0.0)
    ap = ctx.autopilot
    ap.position, ap.in_air = (-4.0, 6.0, 3.5), True  # by its parking station, far from charging_station_5
    model, floor = ctx.planner.energy, ap.critical_level + REACH_MARGIN
    to_station = trip_to_pad(model, ap.position, world.parking_stations["station_1"])
    to_near = trip_to_pad(model, ap.position, world.charging_pads["charging_station_1"])  # taken
    to_free = trip_to_pad(model, ap.position, world.charging_pads["charging_station_5"])
    assert to_station < to_near < to_free
    ap.battery = floor + (to_station + to_near) / 2  # the station within reach, no pad
    assert emergency_pad(ctx) == (None, False)
    ap.position = (-14.0, 12.0, 3.5)  # beside charging_station_1, far from its station
    to_station = trip_to_pad(model, ap.position, world.parking_stations["station_1"])
    to_near = trip_to_pad(model, ap.position, world.charging_pads["charging_station_1"])
    assert to_near < to_station
    ap.battery = floor + (to_near + to_station) / 2  # the taken pad next to it within reach, not the station
    # Beside the pad it wanted is nearer than its station: it lands there to wait, not hovering.
    spot = emergency_spot(ctx, "charging_station_1")
    assert spot[0] == "beside charging_station_1" and spot[1][2] == 0.0
    assert 2.0 < math.dist(spot[1], world.charging_pads["charging_station_1"]) < 4.5
    assert emergency_pad(ctx) == (None, False)
    ap.battery = floor + to_near / 2  # not even that
    assert emergency_pad(ctx) == ("charging_station_5", False)
    # One detour only: the pad it chose itself is taken on arrival — its station, not the next pad.
    ap.position, ap.battery = (-4.0, 6.0, 3.5), 0.5
    assert emergency_pad(ctx) == ("charging_station_5", False)
    ctx.pad_choice = "charging_station_1"  # chosen earlier, taken now
    assert emergency_pad(ctx) == (None, False)


def test_an_idle_vehicle_rests_at_its_station_only_if_it_reaches_it_with_the_reserve(ctx, world) -> None:
    """Shared pads, idle: its parking station when the flight there leaves the reserve; else
    the nearer of the station and the ground beside the pad nearest to it (rest_spot)."""
    from onboard.pads import rest_spot

    ap = ctx.autopilot
    ap.position, ap.in_air = (60.0, 20.0, 5.0), True  # far east of station_1 (-5, 5)
    model = ctx.planner.energy
    station = world.parking_stations["station_1"]
    to_station = trip_to_pad(model, ap.position, station)
    ap.battery = model.reserve + to_station + 0.01
    assert rest_spot(ctx) == ("station_1", station)
    ap.battery = model.reserve + to_station - 0.01  # it would reach it only below the reserve
    name, spot = rest_spot(ctx)
    assert name == "beside charging_station_5" and spot[2] == 0.0  # (10, 20): the pad nearest to it
    assert math.dist(spot, world.charging_pads["charging_station_5"]) < 4.5


def test_an_emergency_lands_beside_the_pad_it_is_at_not_the_far_one_it_waited_for(ctx, world) -> None:
    """It waited for charging_station_1, turned to charging_station_5 and found that one taken
    too: the spot to land at is beside charging_station_5, where it is, not back beside the
    pad it waited for."""
    ap = ctx.autopilot
    pad5 = world.charging_pads["charging_station_5"]
    ap.position, ap.in_air = (pad5[0] + 2.5, pad5[1], 3.5), True
    name, spot = emergency_spot(ctx, "charging_station_1")
    assert name == "beside charging_station_5" and math.dist(spot, pad5) < 4.5


def test_the_spot_beside_a_pad_is_one_no_vehicle_stands_on(ctx, world) -> None:
    """Every vehicle coming from one side has the same waiting point: the ground spot below it
    taken (a vehicle landed there), the next free one round the pad, out of the clearance of
    the one standing there and as far from the pad (beside_spot)."""
    from onboard.pads import beside_spot, wait_distance

    pad = world.charging_pads["charging_station_5"]
    ap = ctx.autopilot
    ap.position, ap.in_air = (pad[0] - 10.0, pad[1], 3.5), True  # coming from the west
    first = beside_spot(ctx, pad)
    assert first[0] == pytest.approx(pad[0] - wait_distance(ctx)) and first[1] == pytest.approx(pad[1])
    ctx.gcs_connected = False
    ctx.picture.add_part(1, 0, 1, 0, [TrafficEntry(90, (first[0], first[1], 0.02), None, MoveState.LANDED, 0)], 1, 0.0)
    other = beside_spot(ctx, pad)
    assert math.dist(other, first) >= ctx.planner.flight.clearance.horizontal
    assert math.dist(other, pad) == pytest.approx(wait_distance(ctx)) and other[2] == pad[2]
