"""Landing on a charging pad with an autopilot that drifts while it descends (a real PX4 does,
more than the 0.5 m `near_pad`): the real stub with SIM_LAND_DRIFT, `acw agent` flying it
through MAVSDK. The landing is judged where the vehicle touches down, not during the descent:
within the pad's charging area it lands once and charges; off it, a bounded number of
landings, then a BT failure with the reason, and the vehicle stays landed."""

from __future__ import annotations

import pytest
import yaml

pytestmark = pytest.mark.timeout(150)

PAD = "charging_station_1"
PAD_RADIUS = 1.5  # the pad's charging area: the companion's pad_radius and the stub's SIM_BAT_PAD_R


def _pad_radius(rig, radius: float = PAD_RADIUS) -> None:
    data = yaml.safe_load(rig.planner_file.read_text())
    data["thresholds"]["pad_radius"] = radius
    rig.planner_file.write_text(yaml.safe_dump(data))


def _count(rig, text: str) -> int:
    return sum(text in line for line in rig.lines())


@pytest.mark.parametrize("rig", ["station_1"], indirect=True)
async def test_drift_during_descent_lands_once_and_charges(rig) -> None:
    _pad_radius(rig)
    await rig.start(battery=0.7, params={"SIM_LAND_DRIFT": 1.0, "SIM_BAT_PAD_R": PAD_RADIUS})
    await rig.wait_line("[Recharge] Calling land")
    await rig.wait_line("[Recharge] Charging...", timeout=60)
    pad = rig.world.charging_pads[PAD]
    await rig.stub.wait_until(lambda: not rig.sim.in_air and not rig.sim.armed, timeout=20)
    off = rig.distance_to(pad)
    assert 0.6 < off <= PAD_RADIUS, off  # it did drift beyond near_pad, and landed within the pad's area
    level = rig.sim.level
    await rig.stub.run_for(10)
    assert rig.sim.level > level and not rig.sim.in_air  # charging, still on the ground
    # One landing: no halt mid-descent, no climb back, no second approach.
    assert _count(rig, "[Recharge] Calling land") == 1
    assert _count(rig, "[Recharge] Calling take_off") == 1
    assert _count(rig, "[Recharge] Moving to recharging station") == 1
    assert not any("halt requested" in line for line in rig.lines())
    assert not rig.events("pad_missed") and not rig.events("flight_failure")
    bt = rig.bt_log.read_text()
    assert bt.count("RechargeSequence") and "RechargeSequence" not in [
        line.split("] ")[1].split(" (")[0] for line in bt.splitlines() if "RUNNING -> FAILURE" in line]


@pytest.mark.parametrize("rig", ["station_1"], indirect=True)
async def test_landing_off_the_pad_is_retried_a_bounded_number_of_times(rig) -> None:
    _pad_radius(rig, 1.0)
    await rig.start(battery=0.7, params={"SIM_LAND_DRIFT": 2.5})
    failure = await rig.wait_event("flight_failure", lambda e: "landed off" in e["error"], timeout=120)
    assert PAD in failure["error"] and "3 times" in failure["error"]
    missed = rig.events("pad_missed")
    assert [m["landing"] for m in missed] == [1, 2, 3] and all(m["off"] > 1.0 for m in missed)
    await rig.wait_line(f"Not trying {PAD} again", timeout=20)
    await rig.stub.wait_until(lambda: not rig.sim.in_air and not rig.sim.armed, timeout=20)
    landed_at = tuple(rig.sim.pos)
    await rig.stub.run_for(20)
    assert not rig.sim.in_air and rig.distance_to(landed_at) < 0.05  # left landed: no climb back
    assert _count(rig, "[Recharge] Calling land") == 3


async def test_lifted_while_charging_it_lands_again_instead_of_hovering(rig) -> None:
    """A take-off commanded just before a node was halted still lifts the vehicle off the pad
    while Recharge charges (a new queue halted GoNearWP's take-off, seen in long_inspection:
    540 s hovering "charging"). Recharge must notice and land again, never wait for a charge
    in the air."""
    await rig.start(battery=0.2)
    await rig.wait_event("charging", timeout=60)
    mark = rig.mark()
    now = rig.stub.now()
    assert rig.sim.arm(now) == 0 and rig.sim.takeoff(3.0) == 0  # the stray take-off, as the autopilot gets it
    await rig.stub.wait_until(lambda: rig.sim.in_air, timeout=20)
    ev = await rig.wait_event("charging_airborne", timeout=30, since=mark)
    assert ev["pad"] == PAD
    await rig.stub.wait_until(lambda: not rig.sim.in_air and not rig.sim.armed, timeout=30)
    assert rig.distance_to(rig.world.charging_pads[PAD]) <= 1.0
    level = rig.sim.level
    await rig.stub.run_for(10)
    assert not rig.sim.in_air and rig.sim.level > level  # down and charging again
    assert len(rig.events("charging_airborne")) == 1 and not rig.events("flight_failure")
