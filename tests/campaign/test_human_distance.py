"""The min_human_distance invariant, on observations alone (no processes): who is checked,
who is exempt (the deliverer, vehicles on the ground), what is measured and reported."""

from __future__ import annotations

import json
import textwrap
from pathlib import Path

import pytest

from acw.config import load_world
from campaign.model import Scenario
from campaign.observe import Observation
from campaign.report import RunResult, write_report
from campaign.scenario import ScenarioError, parse_scenario
from campaign.telemetry import LANDED_IN_AIR, LANDED_ON_GROUND, Telemetry
from tests.campaign.statusdoc import status_document

WORLD = load_world()
H1 = WORLD.humans["human_target_1"]  # (0, 10, 1.85)
H2 = WORLD.humans["human_target_2"]  # (-5, 15, 1.8)

SCENE = """\
vehicles: [uav_1, uav_2]
timeline:
  - add_task:
      - {id: task_3, type: monitor, human: human_target_1, distance: 2.5, number: 1}
      - {id: task_4, type: deliver, tool: hammer, human: human_target_1}
"""


def scenario(invariants: str = "") -> Scenario:
    return parse_scenario(SCENE + textwrap.dedent(invariants), "h.yaml")


def observation(sc: Scenario) -> Observation:
    tel = Telemetry(WORLD.origin, {1: "uav_1", 2: "uav_2"}, lambda: 0.0)
    return Observation(sc, tel)


def place(obs: Observation, vid: str, pos: tuple[float, float, float], *, airborne: bool = True) -> None:
    st = obs.telemetry.states[vid]
    st.position = pos
    st.landed_state = LANDED_IN_AIR if airborne else LANDED_ON_GROUND


def above(p: tuple[float, float, float], dz: float, dx: float = 0.0) -> tuple[float, float, float]:
    return (p[0] + dx, p[1], p[2] + dz)


def human_violations(obs: Observation) -> list[str]:
    return [v.detail for v in obs.violations if v.invariant == "min_human_distance"]


def test_limit_from_the_scenario() -> None:
    inv = scenario().invariants
    # The scenario's monitoring distance, less half the planner's near_human_extra (1 m).
    assert inv.min_human_distance == 2.5 and inv.human_tolerance == 0.5 and inv.human_limit == 2.0
    no_monitor = parse_scenario("vehicles: [uav_1]\ntimeline:\n  - at: 0\n", "n.yaml").invariants
    assert no_monitor.min_human_distance == 1.5 and no_monitor.human_limit == 1.0
    given = scenario("invariants: {min_human_distance: 3, human_tolerance: 0.2, handover_grace: 4}\n").invariants
    assert given.human_limit == pytest.approx(2.8) and given.handover_grace == 4
    assert scenario("invariants: {min_human_distance: null}\n").invariants.human_limit is None


@pytest.mark.parametrize("text, line, words", [
    ("invariants: {min_human_distance: 1, human_tolerance: 1}\n", 6, ["human_tolerance", "must be smaller"]),
    ("invariants:\n  min_human_distance: 0\n", 7, ["min_human_distance: must be > 0"]),
    ("invariants:\n  human_tolerance: -1\n", 7, ["human_tolerance: must be >= 0"]),
    ("invariants:\n  min_human_dist: 1\n", 7, ["unknown key 'min_human_dist'", "min_human_distance"]),
])
def test_bad_values_refused(text: str, line: int, words: list[str]) -> None:
    with pytest.raises(ScenarioError) as e:
        scenario(text)
    assert e.value.line == line, e.value
    assert all(w in e.value.reason for w in words), e.value


def test_a_vehicle_over_a_worker_violates_once_per_approach() -> None:
    obs = observation(scenario())
    place(obs, "uav_1", above(H1, 1.5))  # 1.5 m over the worker, limit 2 m
    obs.check_vehicles(1.0)
    obs.check_vehicles(1.1)
    assert len(human_violations(obs)) == 1
    assert "uav_1 1.50 m from human_target_1" in human_violations(obs)[0] and "limit 2.00 m" in human_violations(obs)[0]
    place(obs, "uav_1", above(H1, 3.0))  # away, but not twice the limit: still the same approach
    obs.check_vehicles(2.0)
    place(obs, "uav_1", above(H1, 1.0))
    obs.check_vehicles(3.0)
    assert len(human_violations(obs)) == 1
    place(obs, "uav_1", above(H1, 10.0))  # gone
    obs.check_vehicles(4.0)
    place(obs, "uav_1", above(H1, 1.0))  # and back: a new approach
    obs.check_vehicles(5.0)
    assert len(human_violations(obs)) == 2
    assert obs.closest_human is not None and obs.closest_human["distance"] == pytest.approx(1.0)
    assert obs.closest_human["vehicle"] == "uav_1" and obs.closest_human["human"] == "human_target_1"


def test_far_enough_and_on_the_ground_are_fine() -> None:
    obs = observation(scenario())
    place(obs, "uav_1", above(H1, 0.0, dx=2.5))  # a monitoring slot: exactly the distance
    place(obs, "uav_2", above(H1, -1.85, dx=0.5), airborne=False)  # landed next to the worker
    obs.check_vehicles(1.0)
    assert human_violations(obs) == []
    assert obs.min_human_distance_seen == pytest.approx(2.5)  # the landed one is not measured


def test_the_deliverer_is_exempt_for_its_human_only_until_it_has_flown_off() -> None:
    sc = scenario()
    obs = observation(sc)
    obs.task_added({"id": "task_4", "type": "deliver", "tool": "hammer", "human": "human_target_1"})
    obs.on_agent_event(1.0, "uav_1", {"event": "task_started", "task": "task_4", "type": "deliver"})
    assert obs.delivering_to("uav_1") == "human_target_1"
    place(obs, "uav_1", above(H1, 0.0, dx=1.0))  # the hand-over point, 1 m from the worker
    obs.check_vehicles(2.0)
    assert human_violations(obs) == []
    assert obs.closest_human is not None and obs.closest_human["human"] == "human_target_2"  # not measured to its own
    # Passing close to another worker on the way is not part of the delivery.
    place(obs, "uav_1", above(H2, 1.0))
    obs.check_vehicles(3.0)
    assert len(human_violations(obs)) == 1 and "human_target_2" in human_violations(obs)[0]
    # Delivered: still exempt while it stays at the hand-over point, however long a fault
    # keeps it there (its autopilot link cut), and for handover_grace (10 s) in any case ...
    place(obs, "uav_1", above(H1, 0.0, dx=1.0))
    obs.check_vehicles(4.0)
    obs.on_agent_event(5.0, "uav_1", {"event": "task_result", "task": "task_4", "outcome": "success"})
    obs.check_vehicles(13.0)
    obs.check_vehicles(40.0)
    assert len(human_violations(obs)) == 1
    # ... then it flies off; coming back to the worker is a violation.
    place(obs, "uav_1", above(H1, 0.0, dx=6.0))
    obs.check_vehicles(41.0)
    place(obs, "uav_1", above(H1, 0.0, dx=1.0))
    obs.check_vehicles(42.0)
    assert len(human_violations(obs)) == 2 and "human_target_1" in human_violations(obs)[1]


def test_the_gcs_queue_tells_a_delivery_too() -> None:
    """Before the companion's journal says so (or with a companion keeping none), the first
    entry of the queue the GCS sent is the delivery under way."""
    obs = observation(scenario())
    obs.on_status(1.0, status_document([{"id": "uav_2", "connected": True, "queue": ["task_4"]}],
                               [{"id": "task_4", "type": "deliver", "state": "running", "agents": ["uav_2"],
                                 "params": {"tool": "hammer", "human": "human_target_1"}}]))
    assert obs.delivering_to("uav_2") == "human_target_1" and obs.delivering_to("uav_1") == ""
    place(obs, "uav_2", above(H1, 0.0, dx=1.0))
    obs.check_vehicles(2.0)
    assert human_violations(obs) == []


def test_humans_are_where_the_runner_moved_them() -> None:
    obs = observation(scenario())
    moved = (20.0, 20.0, 1.8)
    place(obs, "uav_1", above(moved, 1.0))
    obs.check_vehicles(1.0)
    assert human_violations(obs) == []  # nobody stood there
    obs.human_moved(2.0, "human_target_1", list(moved))
    obs.check_vehicles(3.0)
    assert len(human_violations(obs)) == 1
    # The GCS's document does not move a human the runner moved; it does move the others.
    obs.on_status(4.0, status_document([], [], humans={"human_target_1": [0, 0, 1.8], "human_target_2": [30, 30, 1.8]}))
    assert obs.humans["human_target_1"] == moved and obs.humans["human_target_2"] == (30, 30, 1.8)


def test_off_means_not_checked() -> None:
    obs = observation(scenario("invariants: {min_human_distance: null}\n"))
    place(obs, "uav_1", above(H1, 0.2))
    obs.check_vehicles(1.0)
    assert human_violations(obs) == [] and obs.closest_human is None


def test_report_lists_the_closest_approach(tmp_path: Path) -> None:
    sc = scenario()
    obs = observation(sc)
    place(obs, "uav_1", above(H1, 3.0))
    obs.check_vehicles(7.5)
    r = RunResult("h", "h.yaml", "", "default", 10, 0, 0, "now")
    write_report(tmp_path, r, sc, obs)
    data = json.loads((tmp_path / "report.json").read_text())
    assert data["min_human_distance_seen"] == pytest.approx(3.0)
    assert data["closest_human"]["vehicle"] == "uav_1" and data["closest_human"]["t"] == 7.5
    md = (tmp_path / "report.md").read_text()
    assert "minimum distance to a human: ≥ 2 m (2.5 m less 0.5 m)" in md
    assert "closest seen: 3.00 m, uav_1 to human_target_1 at 7.5 s" in md




def test_the_clearance_invariant_is_the_companions_clearance() -> None:
    """`clearance: true`: two airborne drones within 1 m across and 0.5 m up or down (the
    planner's flight clearance) break it; two cruise layers 0.6 m apart crossing do not —
    though min_separation: 1.0 would call both a violation."""
    obs = observation(scenario("invariants:\n  clearance: true\n  min_separation: null\n  min_human_distance: null\n"))
    place(obs, "uav_1", (30.0, -10.0, 4.1))
    place(obs, "uav_2", (30.0, -10.0, 4.7))  # the next layer up, right over it
    obs.check_vehicles(1.0)
    assert [v.invariant for v in obs.violations] == []
    place(obs, "uav_2", (30.6, -10.0, 4.4))  # 0.6 m across, 0.3 m up
    obs.check_vehicles(2.0)
    assert [v.invariant for v in obs.violations] == ["clearance"]
    assert "0.60 m apart across and 0.30 m up or down" in obs.violations[0].detail
    obs.check_vehicles(3.0)  # reported once per approach
    assert len(obs.violations) == 1
