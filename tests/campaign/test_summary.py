"""The summary of repeated runs (campaign/summary.py), computed from run results alone."""

from __future__ import annotations

import json
from pathlib import Path

from campaign import summary
from campaign.report import RunResult, StepResult


def result(seed: int, verdict: str = "pass", *, sep: float | None = 0.8, human: float | None = 2.0,
           sim: float = 600.0, wall: float = 60.0, faults: tuple[str, ...] = ("kill_agent", "kill_gcs"),
           played: int | None = None) -> RunResult:
    r = RunResult("chaos", "missions/chaos.yaml", "", "default", 10, seed, 0, "now", verdict=verdict,
                  sim_seconds=sim, wall_seconds=wall, min_separation_seen=sep, min_human_distance_seen=human)
    if human is not None:
        r.closest_human = {"distance": human, "vehicle": "uav_2", "human": "human_target_1", "t": 42.0}
    played = len(faults) if played is None else played
    r.chaos = [{"number": i + 1, "kind": k, "injected": 10.0 * i if i < played else None} for i, k in enumerate(faults)]
    return r


def rows(results: list[RunResult]) -> list[dict]:
    return [summary.run_row(r, summary.reproduce_command("missions/chaos.yaml", r.seed, ["--speedup", "10"]),
                            f"run-{r.seed}") for r in results]


def test_reproduce_command_replays_one_seed() -> None:
    assert summary.reproduce_command("missions/chaos.yaml", 7) == "acw campaign missions/chaos.yaml --seed 7"
    assert summary.reproduce_command("my dir/c.yaml", -2, ["--speedup", "8"]) == \
        "acw campaign 'my dir/c.yaml' --seed -2 --speedup 8"


def test_pass_rate_spreads_and_faults() -> None:
    bad = result(3, "fail", sep=0.3, human=0.9, sim=900, wall=95, played=1)
    bad.steps = [StepResult(4, 40, "wait until all process_exited 0", "wait", verdict="fail", detail="uav_2 still running")]
    bad.violations = [{"t": 120.0, "invariant": "min_separation", "detail": "uav_1 and uav_2 0.30 m apart"}]
    s = summary.summarize("chaos", "missions/chaos.yaml",
                          rows([result(1, sep=0.9, human=2.5, sim=500, wall=50), result(2, sep=None, human=None), bad]))
    assert s["runs"] == 3 and s["passed"] == 2 and s["pass_rate"] == 0.667 and s["seeds"] == [1, 2, 3]
    # Runs that measured nothing (no two vehicles airborne at once) are left out of the spread.
    assert s["closest_vehicles_m"] == {"min": 0.3, "median": 0.6, "max": 0.9, "runs": 2}
    assert s["closest_human_m"] == {"min": 0.9, "median": 1.7, "max": 2.5, "runs": 2}
    assert s["closest_human"]["seed"] == 3 and s["closest_human"]["vehicle"] == "uav_2"
    assert s["sim_s"] == {"min": 500, "median": 600, "max": 900, "runs": 3}
    assert s["wall_s"]["max"] == 95 and s["wall_total_s"] == 205
    # Only the faults that were injected count (the failing run stopped after its first).
    assert s["faults"] == {"kill_agent": 3, "kill_gcs": 2} and s["faults_total"] == 5
    assert [f["seed"] for f in s["failing"]] == [3]
    f = s["failing"][0]
    assert f["command"] == "acw campaign missions/chaos.yaml --seed 3 --speedup 10"
    assert f["failures"] == ["step 5 (line 40) fail: wait until all process_exited 0: uav_2 still running",
                             "invariant min_separation at 120.0 s: uav_1 and uav_2 0.30 m apart"]


def test_files_and_printed_lines(tmp_path: Path) -> None:
    bad = result(8, "fail")
    bad.error = "time limit of 900 s sim reached"
    s = summary.summarize("chaos", "missions/chaos.yaml", rows([result(7), bad]))
    summary.write(tmp_path, s)
    assert json.loads((tmp_path / "summary.json").read_text())["failing"][0]["seed"] == 8
    md = (tmp_path / "summary.md").read_text()
    assert md.startswith("# chaos: 1/2 runs passed (50%)")
    assert "| closest approach between vehicles | 0.80 m / 0.80 m / 0.80 m |" in md
    assert "| 8 | FAIL | 600 | 60 | 0.80 m | 2.00 m | 2 | [report](run-8/report.md) |" in md
    assert "- seed 8: `acw campaign missions/chaos.yaml --seed 8 --speedup 10`" in md
    assert "  - aborted: time limit of 900 s sim reached" in md
    out = summary.printed(s)
    assert out[0] == "== chaos: 1/2 runs passed (50%)"
    assert "   FAIL seed 8: aborted: time limit of 900 s sim reached" in out
    assert "        reproduce: acw campaign missions/chaos.yaml --seed 8 --speedup 10" in out


def test_all_passed_nothing_measured() -> None:
    s = summary.summarize("t", "t.yaml", rows([result(0, sep=None, human=None, faults=())]))
    assert s["pass_rate"] == 1.0 and s["failing"] == [] and s["faults_total"] == 0
    assert s["closest_vehicles_m"]["min"] is None and s["closest_human"] is None
    assert "- / - / -" in summary.markdown(s)
