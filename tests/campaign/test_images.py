"""Inspection images in a campaign, on journals written by hand (no processes): the invariant
no_image_repeated (a retransmission is no re-take, a second picture is), the condition
`{task: ID, waypoints_done: N}`, and the report's images and pad occupancy plots.

The journals are written with the processes' own writer (acw.journal) and followed the way
the runner follows them (campaign.logs.JsonTail: the GCS's first, then the companions', then
the stub's, then the image check), so the records have the fields the GCS, the companions and
the stub really write.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import pytest

from acw.journal import JournalFile
from campaign.conditions import check
from campaign.logs import JsonTail
from campaign.model import Scenario
from campaign.observe import Interval, Observation, ObservedTask
from campaign.report import RunResult, StepResult, write_report
from campaign.scenario import ScenarioError, parse_scenario
from campaign.telemetry import Telemetry
from tests.campaign.statusdoc import status_document

WP1, WP2, WP3 = [0.0, 0.0, 3.0], [10.0, 10.0, 3.0], [0.0, 10.0, 4.0]
# The same point as the companion holds it: float32 from the wire, as Python floats.
WP2_WIRE = [10.0, 10.0, 3.0000001192092896]
SCENE = """\
vehicles: [uav_1, uav_2]
timeline:
  - add_task: {id: task_1, type: inspect, waypoints: [[0, 0, 3], [10, 10, 3], [0, 10, 4]]}
  - add_task: {id: task_2, type: deliver, tool: hammer, human: human_target_1}
"""


def scenario(extra: str = "") -> Scenario:
    return parse_scenario(SCENE + extra, "images.yaml")


class Journals:
    """The run's journals in a directory, written record by record at given sim and wall
    times, and followed like the runner follows them."""

    def __init__(self, root: Path, obs: Observation) -> None:
        self.root, self.obs = root, obs
        self.tails: dict[str, JsonTail] = {}

    def write(self, who: str, wall: float, **fields: Any) -> None:
        path = self.root / f"{who}.jsonl"
        self.tails.setdefault(who, JsonTail(path))
        f = JournalFile(path, wall_clock=lambda: wall)
        f.append(wall - 1000.0, fields)
        f.close()

    def gcs(self, wall: float, event: str, **fields: Any) -> None:
        self.write("gcs", wall, event=event, **fields)

    def picture(self, agent: str, wall: float, task: str, waypoint: list[float]) -> None:
        """What TakeImage journals, just before it sends ACW_IMAGE_TAKEN."""
        self.write(agent, wall, agent=agent, event="image", task=task, waypoint=waypoint, position=waypoint,
                   t=wall - 1000.0)

    def image(self, wall: float, agent: str, waypoint: list[float], new: bool, done: int, task: str = "task_1") -> None:
        """What GcsService.on_image journals."""
        self.gcs(wall, "image", agent=agent, task=task, waypoint=waypoint, position=waypoint, new=new, done=done,
                 remaining=3 - done, replan="")

    def follow(self, t: float) -> None:
        """One pass of the runner's _read_files over these journals."""
        obs = self.obs
        for who in ("gcs", *obs.scenario.agents, "stub"):
            tail = self.tails.get(who)
            for rec in tail.records() if tail else ():
                if who == "gcs":
                    obs.on_gcs_event(t, rec)
                elif who == "stub":
                    obs.on_stub_event(t, rec)
                else:
                    obs.on_agent_event(t, who, rec)
        obs.check_images(t)


def observe(tmp_path: Path, sc: Scenario | None = None) -> tuple[Observation, Journals]:
    sc = sc or scenario()
    obs = Observation(sc, Telemetry(sc.world.origin, {1: "uav_1", 2: "uav_2"}, lambda: 0.0))
    return obs, Journals(tmp_path, obs)


def repeats(obs: Observation) -> list[str]:
    return [v.detail for v in obs.violations if v.invariant == "no_image_repeated"]


# ---------------------------------------------------------------------------- the invariant


def test_one_picture_reported_again_is_no_retake(tmp_path: Path) -> None:
    """A retry across a GCS restart (or a re-send after the link gave up) reaches on_image
    again: journaled new: false, but it is the picture the waypoint was done by."""
    obs, j = observe(tmp_path)
    j.picture("uav_1", 100.0, "task_1", WP2_WIRE)
    j.image(100.4, "uav_1", WP2, True, 1)
    j.follow(1.0)
    j.gcs(110.0, "gcs_started")
    j.image(112.0, "uav_1", WP2, False, 1)  # the same picture, its retry after the restart
    j.image(140.0, "uav_1", WP2, False, 1)  # and once more, sent again when the GCS was heard
    j.follow(2.0)
    assert repeats(obs) == []
    s = obs.images.summary()["task_1"]
    assert (s["pictures"], s["reports"], s["reported_again"], s["retakes"]) == (1, 3, 2, 0)


def test_a_second_picture_of_a_done_waypoint_is_a_retake(tmp_path: Path) -> None:
    obs, j = observe(tmp_path)
    obs.speedup = 10.0
    j.picture("uav_1", 100.0, "task_1", WP2_WIRE)
    j.image(100.4, "uav_1", WP2, True, 1)
    j.picture("uav_2", 130.0, "task_1", WP2_WIRE)  # 29.6 s wall after the GCS had it
    j.image(130.2, "uav_2", WP2, False, 1)
    j.follow(5.0)
    assert len(repeats(obs)) == 1
    assert "uav_2 imaged waypoint (10, 10, 3) of task_1 again, 296.0 s after" in repeats(obs)[0]
    j.follow(6.0)  # found once
    assert len(repeats(obs)) == 1
    assert obs.images.summary()["task_1"]["retakes"] == 1


def test_the_same_drone_imaging_its_waypoint_twice_is_a_retake(tmp_path: Path) -> None:
    obs, j = observe(tmp_path)
    j.picture("uav_1", 100.0, "task_1", WP1)
    j.image(100.3, "uav_1", WP1, True, 1)
    j.picture("uav_1", 112.0, "task_1", WP1)
    j.image(112.3, "uav_1", WP1, False, 1)
    j.follow(3.0)
    assert len(repeats(obs)) == 1 and "uav_1 imaged waypoint (0, 0, 3)" in repeats(obs)[0]


def test_a_picture_read_before_the_record_that_it_was_done(tmp_path: Path) -> None:
    """The GCS journal is read first: a done record written just before a picture may reach
    the runner one pass after the picture. It still counts."""
    obs, j = observe(tmp_path)
    j.picture("uav_1", 100.0, "task_1", WP1)
    j.picture("uav_2", 100.9, "task_1", WP1)
    j.follow(1.0)  # the GCS's record is not written yet
    assert repeats(obs) == []
    j.image(100.5, "uav_1", WP1, True, 1)  # stamped before uav_2's picture
    j.follow(2.0)
    assert len(repeats(obs)) == 1 and repeats(obs)[0].startswith("uav_2")


def test_a_picture_taken_before_the_gcs_knew_is_no_retake(tmp_path: Path) -> None:
    """uav_1's image is in flight (lossy link) when uav_2 images the point: the GCS did not
    have it done yet, so the system could not have known better."""
    obs, j = observe(tmp_path)
    j.picture("uav_1", 100.0, "task_1", WP3)
    j.picture("uav_2", 105.0, "task_1", WP3)
    j.image(105.2, "uav_2", WP3, True, 1)
    j.image(109.0, "uav_1", WP3, False, 1)  # uav_1's retry got through at last
    j.follow(1.0)
    assert repeats(obs) == []


def test_a_picture_after_the_task_succeeded_is_a_retake(tmp_path: Path) -> None:
    """The GCS journals it image_ignored (the task already succeeded): still a re-take."""
    obs, j = observe(tmp_path)
    j.picture("uav_1", 100.0, "task_1", WP1)
    j.gcs(100.2, "task_succeeded", id="task_1", agent="uav_1")  # by its result: no image records
    j.picture("uav_2", 120.0, "task_1", WP1)
    j.gcs(120.1, "image_ignored", agent="uav_2", task="task_1", waypoint=WP1, reason="the task already succeeded")
    j.follow(1.0)
    assert len(repeats(obs)) == 1 and repeats(obs)[0].startswith("uav_2")


def test_a_waypoint_done_by_a_result_counts_from_its_first_picture(tmp_path: Path) -> None:
    """No `new: true` record of it (its inspector's result marked it): the first picture was
    what the GCS had, a later one is a re-take."""
    obs, j = observe(tmp_path)
    j.picture("uav_1", 100.0, "task_1", WP1)
    j.gcs(100.5, "task_progress", id="task_1", agent="uav_1", remaining=2)
    j.image(101.0, "uav_1", WP1, False, 1)  # its image came after the result
    j.follow(1.0)
    assert repeats(obs) == []
    j.picture("uav_2", 150.0, "task_1", WP1)
    j.image(150.2, "uav_2", WP1, False, 1)
    j.follow(2.0)
    assert len(repeats(obs)) == 1 and repeats(obs)[0].startswith("uav_2")


def test_a_reused_id_starts_again(tmp_path: Path) -> None:
    """An id added again after it finished is a new task: its waypoints are not done."""
    obs, j = observe(tmp_path)
    j.picture("uav_1", 100.0, "task_1", WP1)
    j.image(100.2, "uav_1", WP1, True, 1)
    j.gcs(101.0, "task_succeeded", id="task_1", agent="uav_1", by="images")
    j.gcs(200.0, "task_received", task={"id": "task_1", "type": "inspect", "waypoints": [WP1]}, result="accepted",
          replaced=None)
    j.picture("uav_2", 220.0, "task_1", WP1)
    j.image(220.1, "uav_2", WP1, True, 1)
    j.follow(1.0)
    assert repeats(obs) == []


def test_the_invariant_can_be_turned_off(tmp_path: Path) -> None:
    sc = scenario("invariants: {no_image_repeated: false}\n")
    assert not sc.invariants.no_image_repeated and scenario().invariants.no_image_repeated
    obs, j = observe(tmp_path, sc)
    j.picture("uav_1", 100.0, "task_1", WP1)
    j.image(100.2, "uav_1", WP1, True, 1)
    j.picture("uav_1", 130.0, "task_1", WP1)
    j.follow(1.0)
    assert repeats(obs) == [] and obs.images.summary()["task_1"]["retakes"] == 1
    with pytest.raises(ScenarioError, match="no_image_repeated: expected true or false") as e:
        scenario("invariants: {no_image_repeated: 1}\n")
    assert e.value.line == 5


def test_records_are_dated_by_their_wall_stamps(tmp_path: Path) -> None:
    """Read 0.5 s wall after it was written, at 10x: the record is 5 sim s older."""
    obs, j = observe(tmp_path)
    obs.speedup, obs.wall_clock = 10.0, lambda: 100.5
    j.image(100.0, "uav_1", WP1, True, 1)
    j.follow(50.0)
    assert obs.images.reports[0].t == pytest.approx(45.0)


# ---------------------------------------------------------------------------- the condition


def progress_status(done: int, total: int = 3, state: str = "running") -> dict[str, Any]:
    return status_document([{"id": "uav_1", "connected": True}], [
        {"id": "task_1", "type": "inspect", "state": state, "waypoints_total": total, "waypoints_done": done,
         "params": {"waypoints": [WP1, WP2, WP3]}},
        {"id": "task_2", "type": "deliver", "state": "pending", "params": {"tool": "hammer", "human": "human_target_1"}}])


def test_waypoints_done_condition(tmp_path: Path) -> None:
    sc = scenario("  - expect:\n"
                  "      - {task: task_1, waypoints_done: 2}\n"
                  "      - {task: task_1, waypoints_done: all}\n"
                  "      - {task: all, waypoints_done: all}\n")
    two, every, every_task = sc.steps[-1].expect
    obs, _ = observe(tmp_path, sc)
    obs.on_status(1.0, progress_status(1))
    assert [check(c, obs)[0] for c in (two, every, every_task)] == [False, False, False]
    assert check(two, obs)[1] == "task_1 1/3 waypoints done"
    obs.on_status(2.0, progress_status(2))
    assert [check(c, obs)[0] for c in (two, every, every_task)] == [True, False, False]
    obs.on_status(3.0, progress_status(3, state="succeeded"))
    assert [check(c, obs)[0] for c in (two, every, every_task)] == [True, True, True]
    obs.on_gcs_down()
    assert not check(two, obs)[0] and "GCS down" in check(two, obs)[1]


@pytest.mark.parametrize("cond, words", [
    ("{task: task_1, waypoints_done: 4}", "task_1 has 3 waypoints, got 4"),
    ("{task: task_1, waypoints_done: -1}", "expected a number of waypoints or all"),
    ("{task: task_1, waypoints_done: some}", "expected a number of waypoints or all"),
    ("{task: task_2, waypoints_done: 1}", "'task_2' is not an inspection (deliver)"),
    ("{task: all, waypoints_done: 2}", "with task: all only `all`"),
    ("{task: task_1, waypoints_done: 1, state: running}", "give one of state, assigned, waypoints_done"),
])
def test_waypoints_done_refused(cond: str, words: str) -> None:
    with pytest.raises(ScenarioError) as e:
        scenario(f"  - expect: {cond}\n")
    assert e.value.line == 5 and words in e.value.reason, e.value


# ---------------------------------------------------------------------------- the plots


def test_pad_stays_from_the_stub_journal(tmp_path: Path) -> None:
    """The bundled fleet starts on its pads; a landing on a pad starts a stay, the next
    take-off ends it; a landing off the pads is none."""
    obs, j = observe(tmp_path)
    assert [(s.vehicle, s.pad, s.end) for s in obs.pad_stays] == [
        ("uav_1", "charging_station_1", None), ("uav_2", "charging_station_2", None)]
    stub = {"proc": "sitl"}
    j.write("stub", 100.0, **stub, event="takeoff", vehicle="uav_1", pos=[-10, 10, 0.3], altitude=3.0)
    j.write("stub", 150.0, **stub, event="landed", vehicle="uav_1", pos=[0, 20, 0], pad="charging_station_2",
            crashed=False)
    j.write("stub", 160.0, **stub, event="landed", vehicle="uav_2", pos=[30, 30, 0], pad=None, crashed=False)
    j.follow(10.0)
    obs.close(20.0)
    got = [(s.vehicle, s.pad, s.end) for s in obs.pad_stays]
    assert got == [("uav_1", "charging_station_1", 10.0), ("uav_2", "charging_station_2", 10.0),
                   ("uav_1", "charging_station_2", 20.0)]


def test_report_draws_images_and_pads(tmp_path: Path) -> None:
    sc = scenario()
    obs, j = observe(tmp_path / "journals", sc)
    for n, (agent, wp, wall) in enumerate([("uav_1", WP1, 100.0), ("uav_2", WP2, 110.0), ("uav_1", WP3, 150.0)]):
        j.picture(agent, wall, "task_1", wp)
        j.image(wall + 0.2, agent, wp, True, n + 1)
    j.picture("uav_2", 160.0, "task_1", WP2)  # a re-take, marked on the plot
    j.image(160.2, "uav_2", WP2, False, 3)
    j.write("uav_1", 120.0, agent="uav_1", event="charging", pad="charging_station_1", battery=0.4)
    j.write("stub", 115.0, proc="sitl", event="takeoff", vehicle="uav_2", pos=[0, 20, 0.3], altitude=3.0)
    j.follow(30.0)
    obs.intervals.append(Interval("uav_1", "recharge_1", "recharge", 25.0, 32.0, "success"))
    # The GCS's last status, which the table shows beside the image reports' count.
    obs.tasks["task_1"] = ObservedTask("task_1", "inspect", "succeeded", waypoints_total=3, waypoints_done=3)
    obs.close(40.0)
    r = RunResult("images", "images.yaml", "", "default", 10, 0, 0, "now", verdict="fail",
                  steps=[StepResult(0, 3, "add", "action", 0.0, 1.0, "pass")])
    files = write_report(tmp_path, r, sc, obs)
    names = {f.name for f in files}
    assert {"images.png", "pads.png", "gantt.png", "battery.png", "trajectories.png"} <= names
    for name in ("images.png", "pads.png"):
        assert (tmp_path / name).read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    data = json.loads((tmp_path / "report.json").read_text())
    assert data["inspections"]["task_1"] == {"waypoints_total": 3, "waypoints_done": 3, "reports": 4,
                                             "reported_again": 1, "pictures": 4, "retakes": 1}
    assert [(s["vehicle"], s["pad"]) for s in data["pad_stays"]] == [("uav_1", "charging_station_1"),
                                                                    ("uav_2", "charging_station_2")]
    assert data["charging"] == [{"t": 30.0, "agent": "uav_1", "pad": "charging_station_1"}]
    md = (tmp_path / "report.md").read_text()
    assert "| task_1 | 3/3 | 3/3 | 4 | 4 | 1 | 1 |" in md and "![images.png](images.png)" in md
    assert "no waypoint imaged again once the GCS had it done: checked" in md


def test_a_failing_plot_costs_nothing_else(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    """A plot that raises is reported (stats.plot_error); the verdict, the report and the
    other plots are written all the same."""
    import campaign.report

    def broken(out: Path, sc: Scenario, obs: Any) -> None:
        raise ValueError("no axes")

    monkeypatch.setattr(campaign.report, "images_plot", broken)
    sc = scenario()
    obs, _ = observe(tmp_path, sc)
    obs.close(5.0)
    r = RunResult("images", "images.yaml", "", "default", 10, 0, 0, "now", verdict="pass")
    names = {f.name for f in write_report(tmp_path, r, sc, obs)}
    assert {"report.json", "report.md", "pads.png", "gantt.png"} <= names and "images.png" not in names
    data = json.loads((tmp_path / "report.json").read_text())
    assert data["verdict"] == "pass" and "broken: ValueError('no axes')" in data["stats"]["plot_error"]


def test_start_up_records_move_to_the_timeline(tmp_path: Path) -> None:
    """The timeline's 0 is set after start-up (Observation.shift): records read before move
    with it; a vehicle standing on its pad from the start stands there from 0."""
    obs, j = observe(tmp_path)
    j.image(100.0, "uav_1", WP1, True, 1)
    j.write("uav_1", 100.5, agent="uav_1", event="charging", pad="charging_station_1", battery=0.3)
    j.follow(80.0)
    obs.shift(50.0)
    assert obs.images.reports[0].t == 30.0 and obs.charging == [(30.0, "uav_1", "charging_station_1")]
    assert [s.start for s in obs.pad_stays] == [0.0, 0.0]
