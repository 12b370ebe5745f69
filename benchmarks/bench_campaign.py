"""Campaign wall time and the highest reliable speedup: `python -m benchmarks.bench_campaign`.

1. Wall time of missions/phase2.yaml (the thesis's Phase II, five drones, every process
   real) at 1x, 5x and 10x: one run each, through the real `acw campaign` command.
2. The highest speedup at which every scenario passes three runs in a row. Bounded: the
   speedups are tried in increasing order (`--speedups`), each scenario three times, and the
   search stops at the first speedup where a run fails. Scenarios that already fail at the
   first speedup tried are reported as excluded (with their failure): they fail for a
   reason other than speed, and would make the answer meaningless.

Results, with the machine, date and command, go to docs/bench/campaign.md (`--out`).
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
import tempfile
import time
from datetime import UTC, datetime
from pathlib import Path

from acw import paths
from benchmarks.common import command, header, write_results

M = paths.MISSIONS_DIR
# Every shipped scenario but stress (20 vehicles: minutes per run, bounded separately).
DEFAULT_SET = [
    "phase1_nominal", "phase1_idle_recharge", "phase1_preemption", "phase1_reused_id", "phase1_battery",
    "phase1_gcs_killed", "phase1_mission_over", "phase2", "phase2_default", "faults_gcs_restart",
    "faults_agent_restart", "faults_link_cut", "faults_rogue_intake", "faults_all_low", "faults_packet_loss",
]


IGNORED: set[str] = set()  # invariants not counted against a run (--ignore-invariant)


def run(name: str, speedup: float, work: Path) -> dict:
    """One `acw campaign` run; its summary row plus the wall time measured here."""
    report = work / f"{name}-{speedup:g}-{time.monotonic_ns()}"
    cmd = [sys.executable, "-m", "acw_cli", "campaign", str(M / f"{name}.yaml"), "--speedup", f"{speedup:g}",
           "--report", str(report), "--quiet"]
    t0 = time.monotonic()
    p = subprocess.run(cmd, capture_output=True, text=True, timeout=4 * 3600)
    wall = time.monotonic() - t0
    row = {"scenario": name, "speedup": speedup, "wall_total_s": round(wall, 1), "exit": p.returncode}
    try:
        row.update(json.loads((report / "summary.json").read_text())[0])
    except (OSError, ValueError, IndexError):
        row["verdict"] = "error"
        row["error"] = (p.stderr or p.stdout)[-300:]
    try:
        rep = json.loads((report / name / "report.json").read_text())
        steps_ok = all(s["verdict"] == "pass" for s in rep["steps"]) and not rep.get("error")
        counted = [v for v in rep["violations"] if v["invariant"] not in IGNORED]
        if row.get("verdict") != "pass" and steps_ok and not counted:
            row["verdict"] = "pass"
            row["note"] = "only ignored invariants: " + ", ".join(sorted({v["invariant"] for v in rep["violations"]}))
    except (OSError, ValueError, KeyError):
        pass
    if row.get("verdict") != "pass":
        try:
            rep = json.loads((report / name / "report.json").read_text())
            bad = [f"step {s['index'] + 1} (line {s['line']}): {s['description']}" for s in rep["steps"] if s["verdict"] in ("fail", "error")]
            bad += [f"{v['invariant']}: {v['detail']}" for v in rep["violations"]]
            row["why"] = "; ".join(bad)[:300] or rep.get("error", "")
        except (OSError, ValueError, KeyError):
            row["why"] = row.get("error", "")
    print(f"  {name} at {speedup:g}x: {row.get('verdict')} in {wall:.0f} s wall"
          + (f" — {row.get('why')}" if row.get("verdict") != "pass" else ""), flush=True)
    return row


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--walls", default="1,5,10", help="speedups for the phase2 wall-time table (default: %(default)s)")
    ap.add_argument("--speedups", default="10,15,20,30", help="speedups tried for the reliability search (default: %(default)s)")
    ap.add_argument("--scenarios", default=",".join(DEFAULT_SET), help="scenarios of the reliability search")
    ap.add_argument("--runs", type=int, default=3, help="runs in a row that must pass (default: %(default)s)")
    ap.add_argument("--ignore-invariant", action="append", default=[], metavar="NAME",
                    help="an invariant whose violations do not fail a run (repeatable; default: every "
                         "invariant counts)")
    ap.add_argument("--skip-walls", action="store_true")
    ap.add_argument("--skip-search", action="store_true")
    ap.add_argument("--out", type=Path, default=paths.ROOT / "docs" / "bench" / "campaign.md")
    args = ap.parse_args()
    IGNORED.update(args.ignore_invariant)
    work = Path(tempfile.mkdtemp(prefix="acw-bench-campaign-"))
    started = datetime.now(UTC)
    walls: list[dict] = []
    if not args.skip_walls:
        print("phase2 wall time:", flush=True)
        walls = [run("phase2", float(k), work) for k in args.walls.split(",")]
    search: list[dict] = []
    excluded: dict[str, str] = {}
    best: float | None = None
    failed_at: tuple[float, dict] | None = None
    if not args.skip_search:
        names = [n.strip() for n in args.scenarios.split(",") if n.strip()]
        speeds = [float(k) for k in args.speedups.split(",")]
        for i, k in enumerate(speeds):
            print(f"reliability at {k:g}x:", flush=True)
            ok = True
            for name in names:
                if name in excluded:
                    continue
                for attempt in range(args.runs):
                    row = run(name, k, work)
                    row["attempt"] = attempt + 1
                    search.append(row)
                    if row.get("verdict") != "pass":
                        if i == 0 and attempt == 0:
                            excluded[name] = row.get("why", "")
                        else:
                            ok = False
                            failed_at = (k, row)
                        break
                if not ok:
                    break
            if not ok:
                break
            best = k
    write(args, started, walls, search, excluded, best, failed_at)
    print(f"results in {args.out}")
    return 0


def write(args, started, walls, search, excluded, best, failed_at) -> None:
    lines = header(
        "Campaign benchmark", command("benchmarks.bench_campaign"), started=started,
        notes=[
            "Every run is the real `acw campaign` command: the stub, one companion per drone (each with "
            "MAVSDK in-process) and the GCS as separate processes; wall times include their start-up.",
            "A run passes when every step passes and no invariant is violated"
            + (f", except {', '.join(sorted(IGNORED))} (--ignore-invariant)" if IGNORED else "") + ".",
        ],
    )
    if walls:
        lines += ["## missions/phase2.yaml wall time", "",
                  "| speedup | verdict | wall (s), whole command | wall (s), timeline | sim (s) | sim / wall |", "|---|---|---|---|---|---|"]
        for r in walls:
            sim, w = r.get("sim_s", 0) or 0, r.get("wall_s", 0) or 0
            lines.append(f"| {r['speedup']:g}× | {r.get('verdict', '?')} | {r['wall_total_s']:.0f} | {w:.0f} | {sim:.0f} "
                         f"| {sim / w if w else 0:.1f} |")
        lines.append("")
    if search:
        lines += ["## Highest speedup at which every scenario passes three runs in a row", ""]
        if best is not None:
            lines.append(f"**{best:g}×**" + (f" (the next speedup tried, {failed_at[0]:g}×, failed: "
                                             f"{failed_at[1]['scenario']} run {failed_at[1].get('attempt')}: "
                                             f"{failed_at[1].get('why', '')})" if failed_at else
                                             " (the highest speedup tried)"))
        else:
            lines.append("None of the speedups tried: " + (f"{failed_at[1]['scenario']} failed at {failed_at[0]:g}×: "
                                                            f"{failed_at[1].get('why', '')}" if failed_at else "no run"))
        if excluded:
            lines += ["", "Excluded (failed on their first run at the lowest speedup tried, for reasons other than speed):", ""]
            lines += [f"- `{n}`: {why}" for n, why in excluded.items()]
        lines += ["", "| speedup | scenario | run | verdict | wall (s) |", "|---|---|---|---|---|"]
        lines += [f"| {r['speedup']:g}× | {r['scenario']} | {r.get('attempt')} | {r.get('verdict')} | {r['wall_total_s']:.0f} |"
                  for r in search]
    write_results(args.out, lines)


if __name__ == "__main__":
    sys.exit(main())
