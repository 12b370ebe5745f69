"""How often the whole system survives random faults: `python -m benchmarks.bench_chaos`.

Plays `acw campaign missions/chaos.yaml --repeat N` (five drones; companion and GCS kill -9
and restart, link cuts, loss bursts, battery drops, walking workers, new tasks at random
times, every invariant checked throughout) and writes the pass rate, the closest approaches
between vehicles and to workers, the time to finish and the faults injected to
docs/bench/chaos.md. `--from DIR` writes the page from a run already made (its
summary.json) instead of playing one. Long: about 40 s wall per run at 10x on two cores.
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
import tempfile
from pathlib import Path

from acw import paths
from benchmarks.common import command, header, load_average, write_results

ROOT = Path(__file__).resolve().parent.parent
OUT = ROOT / "docs" / "bench" / "chaos.md"
SCENARIO = paths.MISSIONS_DIR / "chaos.yaml"


def _spread(d: dict) -> str:
    return f"{d['min']:.2f} / {d['median']:.2f} / {d['max']:.2f}"


def page(summary: dict, cmd: str, load_before: float | None, notes: list[str]) -> list[str]:
    s = summary
    lines = header("Chaos runs: the whole system under random faults", cmd, load_before=load_before, notes=notes)
    lines += [
        "| over the runs | value |",
        "|---|---|",
        f"| runs passed | **{s['passed']} / {len(s['seeds'])}** (seeds {s['seeds'][0]}–{s['seeds'][-1]}) |",
        f"| closest approach between airborne vehicles, min / median / max (m) | {_spread(s['closest_vehicles_m'])} |",
        f"| closest approach to a worker, min / median / max (m) | {_spread(s['closest_human_m'])} |",
        f"| time to finish, sim (s) | {_spread(s['sim_s'])} |",
        f"| time to finish, wall (s) | {_spread(s['wall_s'])} |",
        f"| faults injected | {s['faults_total']}: " + ", ".join(f"{k} {v}" for k, v in sorted(s['faults'].items())) + " |",
        "",
    ]
    if s["failing"]:
        lines += ["Failing runs (each replays with its command):", ""]
        for f in s["failing"]:
            replay = f["command"].replace(f"{ROOT}/", "")
            lines += [f"- seed {f['seed']}: `{replay}` — " + "; ".join(f["failures"])]
        lines.append("")
    lines += ["| seed | verdict | sim s | wall s | closest vehicles (m) | closest worker (m) |", "|---|---|---|---|---|---|"]
    for r in s["per_run"]:
        lines.append(f"| {r['seed']} | {r['verdict']} | {r['sim_s']:.0f} | {r['wall_s']:.0f} | "
                     f"{r['min_separation_seen'] if r['min_separation_seen'] is not None else '—'} | "
                     f"{r['min_human_distance_seen'] if r['min_human_distance_seen'] is not None else '—'} |")
    return lines + [""]


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=30, metavar="N", help="runs (default: %(default)s)")
    ap.add_argument("--seed", type=int, default=1, metavar="S", help="first seed (default: %(default)s)")
    ap.add_argument("--from", dest="source", type=Path, default=None, metavar="DIR",
                    help="write the page from this report directory's chaos/summary.json instead of playing")
    ap.add_argument("--note", action="append", default=[], help="a line to add to the page (e.g. the load)")
    ap.add_argument("--no-write", action="store_true", help="print only")
    args = ap.parse_args()
    load = load_average()
    if args.source is not None:
        report = args.source
        cmd = f"acw campaign missions/chaos.yaml --repeat {args.repeat} --seed {args.seed}"
    else:
        report = Path(tempfile.mkdtemp(prefix="bench_chaos_"))
        run = [sys.executable, "-m", "acw_cli", "campaign", str(SCENARIO), "--repeat", str(args.repeat),
               "--seed", str(args.seed), "--report", str(report)]
        print(" ".join(run), flush=True)
        subprocess.run(run, check=False, timeout=600 + 180 * args.repeat)
        cmd = command("benchmarks.bench_chaos", [f"--repeat={args.repeat}", f"--seed={args.seed}"])
    summary = json.loads((report / "chaos" / "summary.json").read_text())
    lines = page(summary, cmd, None if args.source else load, args.note)
    print("\n".join(lines))
    if not args.no_write:
        write_results(OUT, lines)
    return 0


if __name__ == "__main__":
    sys.exit(main())
