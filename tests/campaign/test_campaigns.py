"""The shipped campaigns, run through the real `acw campaign` command (real processes, UDP).

The thesis's Phase I and Phase II and three fault campaigns are in the default suite; the
longer ones are marked slow (`pytest -m slow`). The speedup is `$ACW_CAMPAIGN_SPEEDUP`
(default 8, reliable on two shared cores), except for `stress` and `long_inspection`, which run
at their own 4x and 5x.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

from acw import paths

SPEEDUP = os.environ.get("ACW_CAMPAIGN_SPEEDUP", "8")
# Run at their file's own speedup, whatever $ACW_CAMPAIGN_SPEEDUP says: 20 drones (stress)
# are sized for 4x on two cores, twice that starves the companions; long_inspection's
# replans (107 waypoints cut around recharges) starve the beacons above 5x.
OWN_SPEEDUP = {"stress", "long_inspection"}
M = paths.MISSIONS_DIR

DEFAULT = [
    "phase1_nominal", "phase1_idle_recharge", "phase1_preemption", "phase1_reused_id",
    "phase1_battery", "phase1_gcs_killed", "phase1_mission_over", "phase2",
    "faults_gcs_restart", "faults_link_cut", "faults_rogue_intake",
    "separation_stacked",
]
SLOW = ["phase2_default", "faults_packet_loss", "faults_agent_restart", "faults_all_low", "stress", "chaos",
        "separation_hovering", "long_inspection"]
_RUNS: dict[str, tuple[subprocess.CompletedProcess, dict, Path]] = {}
WALL_LIMIT = {"stress": 3000, "faults_packet_loss": 900, "faults_all_low": 900, "phase2_default": 600, "chaos": 900,
              "long_inspection": 1200}


def run_campaign(name: str, tmp_path: Path, *, allow: frozenset[str] = frozenset()) -> dict:
    """Run once per session (the separation test reuses the run); fail with the report's reasons.

    `allow`: invariants whose violations are tolerated here (checked by their own test).
    """
    if name not in _RUNS:
        _RUNS[name] = _run(name, tmp_path)
    p, data, report = _RUNS[name]
    steps_ok = data.get("steps") and all(s["verdict"] == "pass" for s in data["steps"])
    violations = data.get("violations", [])
    others = [v for v in violations if v["invariant"] not in allow]
    tolerated = bool(allow) or len(others) < len(violations)
    if not (steps_ok and not others and not data.get("error")) or (p.returncode != 0 and not tolerated):
        bad = [f"step {s['index'] + 1} (line {s['line']}) {s['verdict']}: {s['description']}: {s['detail']}"
               for s in data.get("steps", []) if s["verdict"] in ("fail", "error")]
        bad += [f"invariant {v['invariant']} at {v['t']} s: {v['detail']}" for v in data.get("violations", [])]
        pytest.fail(f"acw campaign {name} exited {p.returncode}: {data.get('error', '')}\n" + "\n".join(bad)
                    + f"\n--- output tail ---\n{p.stdout[-3000:]}\n{p.stderr[-2000:]}", pytrace=False)
    for f in ("report.md", "trajectories.png", "battery.png", "gantt.png", "logs/gcs.log", "journals/gcs.jsonl", "gcs.tlog"):
        assert (report / name / f).exists(), f
    return data


def _run(name: str, tmp_path: Path):
    report = tmp_path / "report"
    cmd = [sys.executable, "-m", "acw_cli", "campaign", str(M / f"{name}.yaml"), "--report", str(report)]
    if name not in OWN_SPEEDUP:
        cmd += ["--speedup", SPEEDUP]
    p = subprocess.run(cmd, capture_output=True, text=True, timeout=WALL_LIMIT.get(name, 420))
    rj = report / name / "report.json"
    data = json.loads(rj.read_text()) if rj.exists() else {}
    return p, data, report


@pytest.mark.timeout(600)
@pytest.mark.parametrize("name", DEFAULT)
def test_campaign(name: str, tmp_path: Path) -> None:
    data = run_campaign(name, tmp_path)
    if name == "phase2":
        # The five agents were planned as the corrected Code 5.12 says, and uav_4 rejoined.
        starts = {p["name"]: p["starts"] for p in data["processes"]}
        assert starts["uav_4"] == 2 and starts["gcs"] == 1


@pytest.mark.slow
@pytest.mark.timeout(3600)
@pytest.mark.parametrize("name", SLOW)
def test_slow_campaign(name: str, tmp_path: Path) -> None:
    data = run_campaign(name, tmp_path)
    if name == "long_inspection":
        # Longer than the inspectors' batteries: done through recharges on three shared pads.
        line = data["inspections"]["line_1"]
        assert line["waypoints_done"] == line["waypoints_total"] == 107 and line["retakes"] == 0, line
        assert len({s["vehicle"] for s in data["pad_stays"]}) > 1, data["pad_stays"]
        for f in ("images.png", "pads.png"):
            assert (tmp_path / "report" / name / f).exists(), f


@pytest.mark.timeout(600)
def test_phase2_separation(tmp_path: Path) -> None:
    """The companions' altitude-layered transit (docs/companion.md) keeps every pair of
    airborne drones at least 0.5 m apart away from pads and stations."""
    data = run_campaign("phase2", tmp_path)
    close = [v["detail"] for v in data["violations"] if v["invariant"] == "min_separation"]
    assert not close, "; ".join(close)


def test_every_mission_is_in_a_test() -> None:
    assert sorted(DEFAULT + SLOW) == sorted(p.stem for p in M.glob("*.yaml"))


def _leftovers(marker: str) -> list[str]:
    out = subprocess.run(["pgrep", "-af", marker], capture_output=True, text=True).stdout
    return [line for line in out.splitlines() if "pgrep" not in line]


@pytest.mark.timeout(120)
@pytest.mark.parametrize("how", ["SIGINT", "SIGKILL"])
def test_interrupted_campaign_leaves_nothing_running(how: str, tmp_path: Path) -> None:
    """Ctrl-C stops every process and still writes the report; even kill -9 of the runner
    leaves no child behind (they die with their parent)."""
    import signal
    import time

    report = tmp_path / "r"
    p = subprocess.Popen([sys.executable, "-m", "acw_cli", "campaign", str(M / "phase1_nominal.yaml"),
                          "--report", str(report), "--speedup", SPEEDUP],
                         stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    log = report / "phase1_nominal" / "logs" / "uav_1.log"
    deadline = time.monotonic() + 60
    while not (log.exists() and "initialized" in log.read_text()) and time.monotonic() < deadline:
        time.sleep(0.2)
    assert _leftovers(str(report)), "the run did not start its processes"
    p.send_signal(getattr(signal, how))
    p.wait(timeout=60)
    deadline = time.monotonic() + 10
    while _leftovers(str(report)) and time.monotonic() < deadline:
        time.sleep(0.2)
    assert not _leftovers(str(report))
    if how == "SIGINT":
        assert p.returncode == 130
        assert "interrupted" in (report / "phase1_nominal" / "report.md").read_text()


@pytest.mark.timeout(300)
def test_demo_headless(tmp_path: Path) -> None:
    """`acw demo --headless` (the README's demo) plays Phase II to mission over by itself and
    prints the thesis-style log."""
    p = subprocess.run([sys.executable, "-m", "acw_cli", "demo", "--headless", "--speedup", "10",
                        "--report", str(tmp_path / "demo")], capture_output=True, text=True, timeout=280)
    assert p.returncode == 0, p.stdout[-3000:] + p.stderr[-2000:]
    out = p.stdout
    for line in ("[beaconCallback] New Agent connected: uav_5", "[performTaskAllocation] Tasks Allocated:",
                 "Agent type: PhysicalACW", "[/uav_1/agent]: [BackToStation]", "acw demo: "):
        assert line in out, line
    assert (tmp_path / "demo" / "report.md").exists()
    data = json.loads((tmp_path / "demo" / "report.json").read_text())
    assert all(s["verdict"] == "pass" for s in data["steps"]), [s for s in data["steps"] if s["verdict"] != "pass"]


def test_no_scene_puts_a_drone_onto_a_worker() -> None:
    """The worlds and the shipped inspections keep their points off the workers
    (min_human_distance is checked in every campaign): the thesis's waypoint over
    human_target_1 flies 2.15 m above the head, parking station_5 is 3 m from human_target_3;
    each scenario is checked against its own world (config/world_line.yaml for the power line)."""
    import math

    from campaign.scenario import load_scenario

    for f in sorted(M.glob("*.yaml")):
        sc = load_scenario(f)
        w = sc.world
        for h, hp in w.humans.items():
            for name, spot in {**w.parking_stations, **w.charging_pads}.items():
                assert math.dist(spot, hp) >= 1.5, (f.name, h, name)
        for step in sc.steps:
            for t in (step.args if isinstance(step.args, list) else [step.args]):
                if isinstance(t, dict) and t.get("type") == "inspect":
                    for wp in t["waypoints"]:
                        assert all(math.dist(wp, hp) >= 1.5 for hp in w.humans.values()), (f.name, wp)
