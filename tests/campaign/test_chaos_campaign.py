"""Chaos runs for real: `acw campaign FILE --repeat N` against real processes.

The default suite plays tests/campaign/chaos_short.yaml (three drones, one fault of every
kind) three times and checks what the runner promises whatever the system under test does:
every fault injected and undone, one report per seed, the summary over the runs, the command
that replays each failing run, and an exit status that is 0 only if every run passed. The
slow test plays missions/chaos.yaml thirty times and requires every run to pass.
"""

from __future__ import annotations

import json
import subprocess
import sys
from collections import Counter
from pathlib import Path

import pytest

from acw import paths
from campaign.chaos import FAULT_KINDS
from campaign.scenario import load_scenario

SHORT = Path(__file__).parent / "chaos_short.yaml"


def play(file: Path, report: Path, *extra: str, timeout: float) -> subprocess.CompletedProcess:
    cmd = [sys.executable, "-m", "acw_cli", "campaign", str(file), "--report", str(report), *extra]
    return subprocess.run(cmd, capture_output=True, text=True, timeout=timeout, cwd=paths.ROOT)


def explain(s: dict) -> str:
    return "\n".join(f"seed {f['seed']}: {'; '.join(f['failures'][:3])}\n  reproduce: {f['command']}" for f in s["failing"])


@pytest.mark.timeout(780)
def test_three_seeded_runs_and_their_summary(tmp_path: Path) -> None:
    report = tmp_path / "r"
    p = play(SHORT, report, "--repeat", "3", "--speedup", "15", timeout=450)
    out = p.stdout + p.stderr
    folder = report / "chaos_short"
    assert (folder / "summary.json").is_file() and (folder / "summary.md").is_file(), out[-3000:]
    s = json.loads((folder / "summary.json").read_text())
    assert s["runs"] == 3 and s["seeds"] == [1, 2, 3], s  # the file's seed: 1, then 2 and 3
    # Exit 0 exactly when every run passed.
    assert p.returncode == (0 if s["passed"] == 3 else 1), out[-3000:]
    verdicts = {}
    for seed in (1, 2, 3):
        run = json.loads((folder / f"run-{seed}" / "report.json").read_text())
        verdicts[seed] = run["verdict"]
        assert run["seed"] == seed
        # The schedule played is the one the file gives for that seed ...
        drawn = load_scenario(SHORT, seed=seed).chaos
        assert drawn is not None
        assert [(f["kind"], f["at"], f["what"]) for f in run["chaos"]] == [(f.kind, f.at, f.what) for f in drawn.faults]
        # ... and every fault was injected and undone by the runner.
        assert Counter(f["kind"] for f in run["chaos"]) == {k: 1 for k in FAULT_KINDS}
        bad = [f for f in run["chaos"] if f["verdict"] != "pass" or f["injected"] is None or f["ended"] is None]
        assert not bad, bad
        assert all(f["ended"] >= f["injected"] for f in run["chaos"])
        assert (folder / f"run-{seed}" / "report.md").read_text().count("| kill_gcs |") == 1
        # One line per run as it ends.
        assert f"== chaos_short seed {seed}: {run['verdict'].upper()}" in p.stdout
    assert s["passed"] == sum(v == "pass" for v in verdicts.values())
    assert s["faults"] == {k: 3 for k in FAULT_KINDS} and s["faults_total"] == 21
    assert s["closest_human_m"]["runs"] == 3 and s["sim_s"]["runs"] == 3
    assert [f["seed"] for f in s["failing"]] == [k for k, v in verdicts.items() if v != "pass"]
    for f in s["failing"]:
        assert f["command"] == f"acw campaign {SHORT} --seed {f['seed']} --speedup 15" and f["failures"]
        assert f"reproduce: {f['command']}" in p.stdout
    assert f"== chaos_short: {s['passed']}/3 runs passed" in p.stdout
    rows = json.loads((report / "summary.json").read_text())
    assert [(r["seed"], r["report"]) for r in rows] == [(k, f"chaos_short/run-{k}") for k in (1, 2, 3)]
    print(f"chaos_short: {s['passed']}/3 passed\n{explain(s)}")

    # --seed without --repeat plays that one run again, with its step-by-step progress.
    again = tmp_path / "again"
    p = play(SHORT, again, "--seed", "2", "--speedup", "15", timeout=300)
    replay = json.loads((again / "chaos_short" / "run-2" / "report.json").read_text())
    first = json.loads((folder / "run-2" / "report.json").read_text())
    assert [(f["kind"], f["at"], f["what"]) for f in replay["chaos"]] == [(f["kind"], f["at"], f["what"]) for f in first["chaos"]]
    assert p.returncode == (0 if replay["verdict"] == "pass" else 1)
    assert "(chaos fault 1)" in p.stdout and json.loads((again / "chaos_short" / "summary.json").read_text())["runs"] == 1


def test_check_prints_the_schedule_of_a_seed() -> None:
    p = subprocess.run([sys.executable, "-m", "acw_cli", "campaign", "--check", str(SHORT), "--seed", "5"],
                       capture_output=True, text=True, timeout=60, cwd=paths.ROOT)
    assert p.returncode == 0, p.stderr
    drawn = load_scenario(SHORT, seed=5).chaos
    assert drawn is not None and f"{len(drawn.faults)} chaos faults for seed 5" in p.stdout
    for f in drawn.faults:
        assert f"{f.at:7.1f} s  {f.kind:<11} {f.what}" in p.stdout


@pytest.mark.slow
@pytest.mark.timeout(6 * 3600)
def test_chaos_thirty_seeds_all_pass(tmp_path: Path) -> None:
    report = tmp_path / "r"
    p = play(paths.MISSIONS_DIR / "chaos.yaml", report, "--repeat", "30", timeout=6 * 3600 - 60)
    s = json.loads((report / "chaos" / "summary.json").read_text())
    assert s["runs"] == 30 and p.returncode == (0 if s["passed"] == 30 else 1)
    assert s["passed"] == 30, f"{s['passed']}/30 passed\n{explain(s)}"
