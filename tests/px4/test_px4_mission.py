"""Phase I with a real PX4 SITL (SIH quadrotor) instead of the stub: `acw gcs` and
`acw agent --id uav_1` as processes, tasks given through `acw task add`, the delivery granted
with `acw permit`, the end with `acw mission-over`; outcomes read from `acw status --json`,
the companion's journal and its behaviour-tree log.

Optional: runs only when ACW_PX4_BIN names a PX4 SITL binary (docs/companion.md, "Flying a
real PX4 SITL"). PX4 flies in real time, so each test takes minutes.
"""

from __future__ import annotations

import math
import re

import pytest

from acw.status import StatusDocument
from tests.px4.conftest import Mission
from tests.px4.px4kit import ENV_BIN, px4_binary

pytestmark = [
    pytest.mark.px4,
    pytest.mark.skipif(px4_binary() is None,
                       reason=f"{ENV_BIN} does not name an executable PX4 SITL binary (the bin/px4 of a SITL build)"),
    pytest.mark.timeout(600),
]

ON_GROUND = 1  # MAV_LANDED_STATE_ON_GROUND


def near(doc: StatusDocument, p: tuple[float, float, float], within: float) -> bool:
    pos = doc.agents[0].position
    return pos is not None and math.hypot(pos[0] - p[0], pos[1] - p[1]) <= within


async def finish_mission(m: Mission) -> None:
    """`acw mission-over`: the companion flies to station_1, lands and exits 0; PX4 (as the GCS
    sees it) has the vehicle landed and disarmed at the station."""
    assert m.agent and m.world and m.gcs
    mark = m.agent.mark()
    await m.ok("mission-over")
    await m.agent.wait_line("[BackToStation] Emptying the Queue...", since=mark, timeout=30)
    await m.agent.wait_line("[BackToStation] Calling land", since=mark, timeout=120)
    assert await m.agent.wait_exit(120) == 0, m.agent.tail()
    done = m.agent.events("mission_over_done")[-1]
    assert done["reached_station"] is True, done
    assert m.agent.events("at_station")[-1]["station"] == "station_1"
    assert "BackToStation (uid" in m.agent.bt_log.read_text()
    station = m.world.parking_stations["station_1"]
    doc = await m.wait_status(lambda d: d.agents[0].landed_state == ON_GROUND and not d.agents[0].armed,
                              "uav_1 landed and disarmed", timeout=30)
    assert near(doc, station, 1.5), doc.agents[0].position
    assert doc.gcs.mission_over
    m.gcs.stop()
    assert m.gcs.proc and m.gcs.proc.returncode == 0, m.gcs.output()[-2000:]


async def test_inspection_then_delivery_with_permit(mission: Mission) -> None:
    """An inspection of two waypoints, the idle recharge on the pad, a delivery the operator
    grants with `acw permit`, then mission over."""
    m = await mission.start()
    assert m.agent and m.world
    # The inspection: both waypoints imaged, the task succeeded in the GCS's status document.
    await m.ok("task", "add", "inspect", "--id", "task_1", "--wp", "4,4,3", "--wp=-3,6,3")
    await m.agent.wait_line("[GoNearWP] Moving near WP...", timeout=60)
    await m.agent.wait_line("[TakeImage] INSPECT TASK FINISHED (true)", timeout=180)
    assert [e["waypoint"] for e in m.agent.events("image")] == [[4.0, 4.0, 3.0], [-3.0, 6.0, 3.0]]
    await m.wait_status(lambda d: m.task_state(d, "task_1") == "succeeded", "task_1 succeeded", timeout=30)
    # Idle and no longer full (SIH drains fast): back to a pad, landed; PX4's SIH battery is full
    # again once disarmed, which ends the charging.
    mark = m.agent.mark()
    await m.agent.wait_line("[Recharge] Charging...", since=mark, timeout=120)
    pad = m.agent.events("charging")[-1]["pad"]
    await m.wait_status(lambda d: d.agents[0].landed_state == ON_GROUND and (d.agents[0].battery or 0) > 0.95,
                        "uav_1 landed on its pad and full", timeout=60)
    assert near(await m.status(), m.world.charging_pads[pad], 1.5), pad
    # The delivery: the companion fetches the hammer, asks, the operator grants.
    mark = m.agent.mark()
    await m.ok("task", "add", "deliver", "--id", "task_2", "--tool", "hammer", "--human", "human_target_1")
    await m.agent.wait_line("[PickTool] PICK TOOL FINISHED", since=mark, timeout=180)
    await m.agent.wait_line("[DeliverTool] Asking the operator's permission", since=mark, timeout=120)
    doc = await m.wait_status(lambda d: any(p.agent == "uav_1" and p.task == "task_2" for p in d.permissions),
                              "uav_1 waiting for permission", timeout=30)
    assert doc.agents[0].holding == "hammer"
    await m.ok("permit", "uav_1")
    await m.agent.wait_line("[DeliverTool] DELIVER TOOL TASK FINISHED (true)", since=mark, timeout=60)
    delivered = m.agent.events("tool_delivered")[-1]
    assert delivered["task"] == "task_2" and delivered["human"] == "human_target_1"
    await m.wait_status(lambda d: m.task_state(d, "task_2") == "succeeded", "task_2 succeeded", timeout=30)
    await finish_mission(m)


async def test_monitoring_interrupted_by_battery_then_resumed(mission: Mission) -> None:
    """Monitoring with an energy model as hungry as SIH's battery (≈0.8 %/s): the companion
    finds the battery not enough, halts the monitoring, lands on a pad (SIH is full again on
    disarm), the GCS gives the monitoring back and the companion resumes it; then mission over."""
    m = await mission.start(energy={"hover_per_s": 0.008, "monitor_horizon": 35.0})
    assert m.agent and m.world
    await m.ok("task", "add", "monitor", "--id", "task_3", "--human", "human_target_1", "--distance", "1.5",
               "--number", "1")
    await m.agent.wait_line("[MonitorHumanTarget] Calling Lower-level controllers...", timeout=120)
    await m.wait_status(lambda d: m.task_state(d, "task_3") == "running", "task_3 running", timeout=30)
    # SIH drains: the battery check gives up the monitoring and recharges.
    mark = m.agent.mark()
    await m.agent.wait_line("[isBatteryEnough] Advertising that battery_enough_ = false", since=mark, timeout=180)
    await m.agent.wait_line("[MonitorHumanTarget] halt requested", since=mark, timeout=30)
    await m.agent.wait_line("[Recharge] Calling land", since=mark, timeout=120)
    await m.agent.wait_line("[Recharge] Charging...", since=mark, timeout=120)
    assert m.agent.events("charging")[-1]["pad"] in m.world.charging_pads
    assert re.search(r"RechargeTree \(uid \d+\): \w+ -> RUNNING", m.agent.bt_log.read_text())  # the emergency branch
    low = next(e for e in m.agent.events()[mark:] if e["event"] == "battery_enough")
    assert low["enough"] is False and low["task"] == "task_3" and low["required"] > low["battery"], low
    assert m.gcs is not None
    await m.gcs.wait_event("task_halted", lambda e: e["id"] == "task_3" and e["cause"] == "battery", timeout=30)
    # Disarmed on the pad: SIH's battery is full again, the flag comes back, the GCS resends.
    await m.agent.wait_line("[isBatteryEnough] Advertising that battery_enough_ = true", since=mark, timeout=60)
    mark = m.agent.mark()
    await m.agent.wait_line("[MonitorHumanTarget] Calling Lower-level controllers...", since=mark, timeout=180)
    doc = await m.wait_status(lambda d: m.task_state(d, "task_3") == "running", "task_3 running again", timeout=30)
    assert doc.agents[0].battery_enough is True
    human = m.world.humans["human_target_1"]
    assert near(doc, (human[0] + 1.5, human[1], 0.0), 3.0), doc.agents[0].position  # its slot, east of the human
    # One round trip, no ping-pong: the restored flag is not withdrawn at once (which would
    # make the GCS resend and the companion refuse the monitoring again and again).
    assert len(m.agent.events("queue")) <= 8, [e["version"] for e in m.agent.events("queue")]
    await finish_mission(m)
