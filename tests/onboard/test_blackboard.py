"""The blackboard, the conditions and the emergency protocol, without sockets (fast)."""

from __future__ import annotations

import io

import pytest

from acw.config import PlannerConfig
from acw.simclock import SimClock
from acw.tasks import AcwType, Assignment, Task, TaskOutcome, TaskType
from onboard.bt.nodes import conditions
from onboard.context import AgentContext
from onboard.emergency import check_battery, check_failsafe, check_planner_beacon, planner_heard
from onboard.log import AgentLog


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
