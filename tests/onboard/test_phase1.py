"""Phase I of the thesis (§5.1) with one ACW: the real stub, `acw agent` as a process, MAVSDK,
and a scripted GCS stand-in sending queues through the real link layer."""

from __future__ import annotations

import asyncio

import pytest

from acw.tasks import Assignment, Task, TaskType

pytestmark = pytest.mark.timeout(120)

WPS = ((0.0, 0.0, 2.0), (10.0, 10.0, 2.0), (0.0, 10.0, 2.0), (10.0, 0.0, 2.0))


def deliver(tid: str = "task_1") -> Assignment:
    return Assignment(Task(tid, TaskType.DELIVER, tool="hammer", human="human_target_1"), agents=("uav_1",))


def inspect(tid: str = "task_2", wps=WPS) -> Assignment:
    return Assignment(Task(tid, TaskType.INSPECT, waypoints=wps), agents=("uav_1",), waypoints=wps)


def monitor(tid: str = "task_3") -> Assignment:
    return Assignment(Task(tid, TaskType.MONITOR, human="human_target_1", distance=1.5, number=1),
                      agents=("uav_1",), formation="line", slot=0)


@pytest.mark.parametrize("rig", ["station_1"], indirect=True)
async def test_initialised_away_from_its_pad_goes_to_recharge(rig) -> None:
    """Code 5.1: initialised, no task yet and not full: take off, fly to the pad, land, charge."""
    await rig.start(battery=0.7)
    for line in ("[AgentNode] uav_1 initialized. State: 0", "[Recharge] Calling take_off",
                 "[Recharge] Moving to recharging station", "[Recharge] Calling land", "[Recharge] Charging..."):
        await rig.wait_line(line)
    await rig.stub.wait_until(lambda: on_pad(rig), timeout=20)
    await rig.gcs.send_queue(rig.vehicle.sysid, 1, [deliver()])
    mark = rig.mark()
    await rig.wait_line("[Recharge] halt requested", since=mark)
    await rig.wait_line("[GoNearStation] Moving near Tool...", since=mark)


async def test_three_tasks_in_order(rig) -> None:
    """Code 5.3: DeliverTool, Inspect, Monitor, executed in order; results reach the GCS."""
    await rig.start()
    sysid = rig.vehicle.sysid
    await rig.gcs.send_queue(sysid, 1, [deliver(), inspect(), monitor()])
    await rig.wait_line("[GoNearStation] Moving near Tool...")
    branch = await rig.wait_running("DeliverToolTree", "PickTool")
    assert branch[:4] == ["MainTree", "KeepRunning", "MissionFallback", "WorkSequence"]
    await rig.wait_line("[PickTool] PICK TOOL FINISHED")
    await rig.wait_line("[DeliverTool] DELIVER TOOL TASK FINISHED (true)")
    r1 = await rig.gcs.wait_for("ACW_TASK_RESULT", lambda f: f["task_id"] == "task_1")
    assert r1["outcome"] == 0
    assert rig.gcs.messages("ACW_PERMISSION_REQUEST")[0]["tool"] == "hammer"
    await rig.gcs.send_queue(sysid, 2, [inspect(), monitor()])
    await rig.wait_line("[TakeImage] INSPECT TASK FINISHED (true)", timeout=90)
    r2 = await rig.gcs.wait_for("ACW_TASK_RESULT", lambda f: f["task_id"] == "task_2")
    assert r2["outcome"] == 0
    assert [e["waypoint"] for e in rig.events("image")] == [list(w) for w in WPS]
    await rig.wait_line("[MonitorHumanTarget] Calling Lower-level controllers...")
    await rig.wait_running("MonitorTree", "MonitorHumanTarget")
    await rig.stub.run_for(15)
    assert rig.distance_to((1.5, 10.0)) < 1.0 and rig.sim.in_air  # its slot: 1.5 m east of the human
    # The human steps 0.8 m north: the monitoring controller follows, holding its slot.
    mark = rig.mark()
    await rig.gcs.move_human("human_target_1", (0.0, 10.8, 1.85))
    await rig.stub.wait_until(lambda: rig.distance_to((1.5, 10.8)) < 0.2, timeout=20)
    assert "MonitorHumanTarget" in rig.running_nodes()
    assert not any("halt requested" in line for line in rig.lines_since(mark))
    # The human walks 4 m away: out of reach, GoNearHuman takes over, then monitoring again.
    await rig.gcs.move_human("human_target_1", (0.0, 14.8, 1.85))
    await rig.wait_line("[GoNearHumanTarget] Moving near HT...", since=mark)
    await rig.stub.wait_until(lambda: rig.distance_to((1.5, 14.8)) < 0.3, timeout=20)
    await rig.wait_running("MonitorHumanTarget")


HALTED, SUCCESS, FAILURE = 2, 0, 1


async def start_monitoring(rig, version: int = 1) -> None:
    await rig.start()
    await rig.gcs.send_queue(rig.vehicle.sysid, version, [monitor()])
    await rig.wait_line("[MonitorHumanTarget] Calling Lower-level controllers...")


def on_pad(rig, pad: str = "charging_station_1") -> bool:
    p = rig.world.charging_pads[pad]
    return rig.distance_to(p) < 0.5 and not rig.sim.in_air and not rig.sim.armed


async def test_idle_goes_to_recharge(rig) -> None:
    """Fig. 5.6: after its only task the ACW is idle and not full, so it recharges on its pad."""
    await rig.start()
    wps = WPS[:2]
    await rig.gcs.send_queue(rig.vehicle.sysid, 1, [inspect("task_2", wps)])
    await rig.wait_line("[TakeImage] INSPECT TASK FINISHED (true)")
    assert (await rig.gcs.wait_for("ACW_TASK_RESULT", lambda f: f["task_id"] == "task_2"))["outcome"] == SUCCESS
    await rig.wait_line("[Recharge] Moving to recharging station")
    await rig.wait_line("[Recharge] Charging...")
    await rig.stub.wait_until(lambda: on_pad(rig), timeout=20)
    level = rig.sim.level
    await rig.stub.run_for(5)
    assert rig.sim.level > level  # the stub charges it
    beacon = rig.gcs.messages("ACW_AGENT_BEACON")[-1]
    assert beacon["queue_version"] == 1 and beacon["current_task"] == ""


async def test_delivery_preempts_monitoring_then_reused_id(rig) -> None:
    """Code 5.4 (a delivery displaces the monitoring) then Code 5.5 (task_4 re-sent as an
    inspection halts the pick-up, the inspection runs, monitoring resumes)."""
    await start_monitoring(rig)
    sysid = rig.vehicle.sysid
    mark = rig.mark()
    await rig.gcs.send_queue(sysid, 2, [deliver("task_4"), monitor()])
    await rig.wait_line("[MonitorHumanTarget] halt requested", since=mark)
    await rig.wait_line("[MonitorHumanTarget] MONITOR TASK FINISHED (false)", since=mark)
    r = await rig.gcs.wait_for("ACW_TASK_RESULT", lambda f: f["task_id"] == "task_3")
    assert r["outcome"] == HALTED and r["cause"] == "replan"
    await rig.wait_line("[GoNearStation] Moving near Tool...", since=mark)
    await rig.wait_line("[PickTool] Calling Lower-level controllers...", since=mark)
    station = rig.world.tool_position("hammer")
    assert rig.distance_to(station) < 2.0
    # Code 5.5: same id, another type.
    mark = rig.mark()
    wps = WPS[1:3]
    await rig.gcs.send_queue(sysid, 3, [inspect("task_4", wps), monitor()])
    await rig.wait_line("[PickTool] halt requested", since=mark)
    r = await rig.gcs.wait_for("ACW_TASK_RESULT", lambda f: f["task_id"] == "task_4")
    assert r["outcome"] == HALTED
    await rig.wait_line("[GoNearWP] Moving near WP...", since=mark)
    await rig.wait_line("[TakeImage] INSPECT TASK FINISHED (true)", since=mark)
    ok = await rig.gcs.wait_for("ACW_TASK_RESULT", lambda f: f["task_id"] == "task_4" and f["outcome"] == SUCCESS)
    assert ok["queue_version"] == 3
    assert not any(e["event"] == "tool_picked" for e in rig.events())  # the pick-up never finished
    await rig.wait_line("[MonitorHumanTarget] Calling Lower-level controllers...", since=mark)
    assert rig.sim.in_air


async def test_battery_dropped_then_restored(rig) -> None:
    """Code 5.6: the stub's faker drops the battery during monitoring → emergency recharge;
    Code 5.7: restored → flag back, the GCS re-sends the monitoring, the ACW resumes it."""
    await start_monitoring(rig)
    sysid = rig.vehicle.sysid
    mark = rig.mark()
    await rig.set_param("SIM_BAT_LEVEL", 0.2)
    await rig.wait_line("[isBatteryEnough] Advertising that battery_enough_ = false", since=mark, timeout=20)
    await rig.wait_line("[MonitorHumanTarget] halt requested", since=mark)
    low = await rig.gcs.wait_for("ACW_BATTERY_ENOUGH", lambda f: f["enough"] == 0)
    assert low["task_id"] == "task_3" and low["remaining"] < 0.25 and low["required"] > low["remaining"]
    r = await rig.gcs.wait_for("ACW_TASK_RESULT", lambda f: f["task_id"] == "task_3")
    assert r["outcome"] == HALTED and r["cause"] == "battery"
    await rig.wait_line("[Recharge] Calling land", since=mark)
    await rig.wait_line("[Recharge] Charging...", since=mark)
    branch = await rig.wait_running("RestFallback", "RechargeTree", "Recharge")
    assert "WorkSequence" not in branch  # the emergency branch, not a task
    await rig.stub.wait_until(lambda: on_pad(rig), timeout=20)
    await rig.gcs.send_queue(sysid, 2, [])  # the planner's replan: nothing for this agent
    # Code 5.7
    mark = rig.mark()
    await rig.set_param("SIM_BAT_LEVEL", 1.0)
    await rig.wait_line("[isBatteryEnough] Advertising that battery_enough_ = true", since=mark, timeout=20)
    await rig.gcs.wait_for("ACW_BATTERY_ENOUGH", lambda f: f["enough"] == 1)
    await rig.gcs.send_queue(sysid, 3, [monitor()])
    await rig.wait_line("[GoNearHumanTarget] Moving near HT...", since=mark)
    await rig.wait_line("[MonitorHumanTarget] Calling Lower-level controllers...", since=mark)
    assert rig.sim.in_air


async def test_gcs_killed_then_back(rig) -> None:
    """Code 5.8: the planner disappears → beacon time-out → queue emptied, recharge; the GCS
    comes back → the ACW rejoins and takes the new queue."""
    await start_monitoring(rig)
    mark = rig.mark()
    await rig.gcs.stop()
    await rig.wait_line("[checkBeaconTimeout] Beacon timeout. Disconnection detected. Emptying the task queue.",
                        since=mark, timeout=20)
    await rig.wait_line("[MonitorHumanTarget] halt requested", since=mark)
    await rig.wait_line("[Recharge] Charging...", since=mark)
    await rig.stub.wait_until(lambda: on_pad(rig), timeout=20)
    ev = rig.events("planner_lost")[-1]
    assert ev["silent"] >= rig.planner.timing.beacon_timeout
    # The GCS restarts on the same port: the agent's beacons reach it, it rejoins.
    mark = rig.mark()
    gcs = await rig.start_gcs()
    await gcs.wait_agent(rig.vehicle.sysid)
    await rig.wait_line("[beaconCallback] Planner heard again: rejoining the mission", since=mark)
    await gcs.send_queue(rig.vehicle.sysid, 1, [monitor()])
    await rig.wait_line("[MonitorHumanTarget] Calling Lower-level controllers...", since=mark)
    assert gcs.messages("ACW_AGENT_BEACON")[-1]["current_task"] == "task_3"


async def test_mission_over(rig) -> None:
    """Code 5.9: mission over during monitoring → halt, empty the queue, fly to the parking
    station, land, stop the tree, exit 0."""
    await start_monitoring(rig)
    mark = rig.mark()
    await rig.gcs.send_mission_over(rig.vehicle.sysid)
    await rig.wait_line("[MonitorHumanTarget] halt requested", since=mark)
    await rig.wait_line("[BackToStation] Emptying the Queue...", since=mark)
    assert (await rig.wait_running("MissionOverSequence", "BackToStation"))[0] == "MainTree"
    await rig.wait_line("[BackToStation] Moving to station", since=mark)
    await rig.wait_line("[BackToStation] Calling land", since=mark)
    assert await asyncio.wait_for(rig.proc.wait(), 30) == 0
    station = rig.world.parking_stations["station_1"]
    assert rig.distance_to(station) < 0.5 and not rig.sim.in_air
    r = await rig.gcs.wait_for("ACW_TASK_RESULT", lambda f: f["task_id"] == "task_3")
    assert r["outcome"] == HALTED and r["cause"] == "mission_over"
    assert rig.gcs.messages("ACW_AGENT_BEACON")[-1]["state"] == 4  # ACW_AGENT_STATE_MISSION_OVER
    assert rig.events("mission_over_done")[-1]["reached_station"] is True
    bt = rig.bt_log.read_text()
    assert "BackToStation (uid 4): RUNNING -> SUCCESS" in bt


async def test_delivery_without_permission_returns_the_tool(rig) -> None:
    """§4.3.4: no permission before the time-out → report failure, return the tool to its station."""
    await rig.start(permit=None)  # the operator never answers
    await rig.gcs.send_queue(rig.vehicle.sysid, 1, [deliver()])
    await rig.wait_line("[DeliverTool] Asking the operator's permission", timeout=60)
    r = await rig.gcs.wait_for("ACW_TASK_RESULT", lambda f: f["task_id"] == "task_1", timeout=30)
    assert r["outcome"] == FAILURE and r["cause"] == "permission timed out"
    await rig.wait_line("[DropTool] DROP TOOL FINISHED", timeout=30)
    assert rig.distance_to(rig.world.tool_position("hammer")) < 2.0
    assert rig.gcs.messages("ACW_AGENT_BEACON", lambda f: f["tool"] == "hammer")  # it held the tool
    start = len(rig.gcs.received)
    await rig.gcs.wait_for("ACW_AGENT_BEACON", lambda f: f["tool"] == "", start=start, timeout=10)


async def test_vehicle_failsafe_is_reported_not_fought(rig) -> None:
    """The battery drops below PX4's critical level in flight: the stub's failsafe lands the
    vehicle where it is; the companion reports it and sends no command until mission over."""
    await start_monitoring(rig)
    mark = rig.mark()
    await rig.set_param("SIM_BAT_LEVEL", 0.06)
    await rig.wait_line("[Failsafe] The vehicle's own failsafe took over", since=mark, timeout=20)
    low = await rig.gcs.wait_for("ACW_BATTERY_ENOUGH", lambda f: f["enough"] == 0)
    assert low["remaining"] < 0.07
    r = await rig.gcs.wait_for("ACW_TASK_RESULT", lambda f: f["task_id"] == "task_3")
    assert r["outcome"] == HALTED and r["cause"] == "failsafe"
    await rig.stub.wait_until(lambda: not rig.sim.in_air, timeout=30)
    landed_at = tuple(rig.sim.pos)
    await rig.stub.run_for(20)
    assert rig.distance_to(landed_at) < 0.1 and not rig.sim.in_air  # left alone, not flown to a pad
    assert not any(k in line for line in rig.lines_since(mark) for k in ("Calling take_off", "Moving to"))
    await rig.gcs.send_mission_over(rig.vehicle.sysid)
    assert await asyncio.wait_for(rig.proc.wait(), 30) == 0
    assert rig.events("mission_over_done")[-1]["reached_station"] is False


async def test_planner_recharge_task(rig) -> None:
    """docs/design.md §4: a Recharge task made by the planner: fly to its pad, land, charge to its target,
    report success, go on with the queue. Picking a tool tells the stub the payload."""
    await rig.start()
    await rig.set_param("SIM_BAT_LEVEL", 0.5)
    pad = "charging_station_2"
    task = Assignment(Task("r_1", TaskType.RECHARGE, pad=pad, target_level=0.6))
    await rig.gcs.send_queue(rig.vehicle.sysid, 1, [task, deliver("task_5")])
    await rig.wait_line("[Recharge] Moving to recharging station")
    await rig.wait_running("RechargeBranch", "Recharge")
    # (The battery set low first makes it charge on its own pad before the queue comes: wait
    # for the charge on the planner's pad, not for the first "Charging...".)
    await rig.wait_event("charging", lambda e: e["pad"] == pad, timeout=60)
    await rig.stub.wait_until(lambda: on_pad(rig, pad), timeout=10)
    await rig.wait_line("[Recharge] RECHARGE FINISHED", timeout=60)
    assert rig.sim.level >= 0.59  # BATTERY_STATUS carries whole percents
    r = await rig.gcs.wait_for("ACW_TASK_RESULT", lambda f: f["task_id"] == "r_1")
    assert r["outcome"] == SUCCESS
    await rig.wait_line("[PickTool] PICK TOOL FINISHED")
    await rig.stub.wait_until(lambda: rig.sim.params["SIM_PAYLOAD_KG"] == pytest.approx(1.5), timeout=10)
