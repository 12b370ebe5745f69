"""The summary of a scenario played several times (`acw campaign FILE --repeat N`).

Pure: built from each run's RunResult (one row per run) and written as summary.json and
summary.md in the scenario's report directory, beside its run-<seed>/ sub-directories. It
says how often the scenario passed, how close vehicles came to each other and to humans,
how long the runs took, which faults were injected, and, for every failing run, its seed,
why it failed and the command that plays that run again.
"""

from __future__ import annotations

import json
import shlex
import statistics
from collections import Counter
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from campaign.report import RunResult


def reproduce_command(file: str, seed: int, extra: Sequence[str] = ()) -> str:
    """The command that plays the run of this seed again: --seed without --repeat."""
    return " ".join(["acw", "campaign", shlex.quote(file), "--seed", str(seed), *map(shlex.quote, extra)])


def run_row(result: RunResult, command: str, report: str) -> dict[str, Any]:
    """One run, as the summary lists it."""
    injected = Counter(f["kind"] for f in result.chaos if f.get("injected") is not None)
    return {
        "seed": result.seed, "verdict": result.verdict, "sim_s": result.sim_seconds, "wall_s": result.wall_seconds,
        "min_separation_seen": result.min_separation_seen, "min_human_distance_seen": result.min_human_distance_seen,
        "closest_human": result.closest_human, "faults": dict(sorted(injected.items())),
        "failures": result.failures(), "command": command, "report": report,
    }


def spread(values: Sequence[float | None]) -> dict[str, float | int | None]:
    """min / median / max of the measured values (None: not measured in that run)."""
    got = [v for v in values if v is not None]
    if not got:
        return {"min": None, "median": None, "max": None, "runs": 0}
    return {"min": min(got), "median": round(statistics.median(got), 3), "max": max(got), "runs": len(got)}


def summarize(scenario: str, file: str, rows: Sequence[dict[str, Any]]) -> dict[str, Any]:
    """Everything summary.json holds, from the runs' rows."""
    passed = sum(1 for r in rows if r["verdict"] == "pass")
    faults: Counter[str] = Counter()
    for r in rows:
        faults.update(r["faults"])
    closest = [r for r in rows if r["min_human_distance_seen"] is not None]
    worst_human = min(closest, key=lambda r: r["min_human_distance_seen"]) if closest else None
    return {
        "scenario": scenario, "file": file, "runs": len(rows), "passed": passed,
        "pass_rate": round(passed / len(rows), 3) if rows else 0.0,
        "seeds": [r["seed"] for r in rows],
        "closest_vehicles_m": spread([r["min_separation_seen"] for r in rows]),
        "closest_human_m": spread([r["min_human_distance_seen"] for r in rows]),
        "closest_human": None if worst_human is None else {"seed": worst_human["seed"], **(worst_human["closest_human"] or {})},
        "sim_s": spread([r["sim_s"] for r in rows]),
        "wall_s": spread([r["wall_s"] for r in rows]),
        "wall_total_s": round(sum(r["wall_s"] for r in rows), 1),
        "faults": dict(sorted(faults.items())), "faults_total": sum(faults.values()),
        "failing": [{"seed": r["seed"], "failures": r["failures"], "command": r["command"], "report": r["report"]}
                    for r in rows if r["verdict"] != "pass"],
        "per_run": list(rows),
    }


def _m(v: float | None, unit: str = " m") -> str:
    return "-" if v is None else f"{v:.2f}{unit}"


def _s(v: float | None) -> str:
    return "-" if v is None else f"{v:.0f} s"


def _triple(sp: dict[str, Any], fmt: Any) -> str:
    return f"{fmt(sp['min'])} / {fmt(sp['median'])} / {fmt(sp['max'])}"


def markdown(s: dict[str, Any]) -> str:
    faults = ", ".join(f"{k} {n}" for k, n in s["faults"].items()) or "none"
    ch = s["closest_human"]
    where = "" if not ch else f" (seed {ch['seed']}: {ch.get('vehicle')} to {ch.get('human')} at {ch.get('t', 0):.1f} s)"
    lines = [
        f"# {s['scenario']}: {s['passed']}/{s['runs']} runs passed ({s['pass_rate']:.0%})", "",
        f"- scenario file: `{s['file']}`; seeds {', '.join(map(str, s['seeds']))}",
        "", "| over the runs | min / median / max |", "|---|---|",
        f"| closest approach between vehicles | {_triple(s['closest_vehicles_m'], _m)} |",
        f"| closest approach to a human | {_triple(s['closest_human_m'], _m)}{where} |",
        f"| time to finish, sim | {_triple(s['sim_s'], _s)} |",
        f"| time to finish, wall | {_triple(s['wall_s'], _s)} (total {s['wall_total_s']:.0f} s) |",
        "", f"Faults injected ({s['faults_total']}): {faults}.", "",
        "| seed | verdict | sim (s) | wall (s) | closest vehicles | closest human | faults | report |",
        "|---|---|---|---|---|---|---|---|",
    ]
    for r in s["per_run"]:
        lines.append(f"| {r['seed']} | {r['verdict'].upper()} | {r['sim_s']:.0f} | {r['wall_s']:.0f} "
                     f"| {_m(r['min_separation_seen'])} | {_m(r['min_human_distance_seen'])} "
                     f"| {sum(r['faults'].values())} | [report]({r['report']}/report.md) |")
    if s["failing"]:
        lines += ["", "## Failing runs", ""]
        for f in s["failing"]:
            lines.append(f"- seed {f['seed']}: `{f['command']}`")
            lines += [f"  - {why}".replace("|", "\\|") for why in f["failures"][:5]]
            if len(f["failures"]) > 5:
                lines.append(f"  - … {len(f['failures']) - 5} more in {f['report']}/report.md")
    return "\n".join(lines) + "\n"


def printed(s: dict[str, Any]) -> list[str]:
    """The short summary printed at the end of the runs."""
    faults = ", ".join(f"{k} {n}" for k, n in s["faults"].items()) or "none"
    out = [
        f"== {s['scenario']}: {s['passed']}/{s['runs']} runs passed ({s['pass_rate']:.0%})",
        f"   closest vehicles {_triple(s['closest_vehicles_m'], _m)}, closest human "
        f"{_triple(s['closest_human_m'], _m)} (min / median / max)",
        f"   time to finish: sim {_triple(s['sim_s'], _s)}, wall {_triple(s['wall_s'], _s)}",
        f"   faults injected ({s['faults_total']}): {faults}",
    ]
    for f in s["failing"]:
        first = f["failures"][0] if f["failures"] else "failed"
        out.append(f"   FAIL seed {f['seed']}: {first}")
        out.append(f"        reproduce: {f['command']}")
    return out


def write(directory: Path, s: dict[str, Any]) -> None:
    directory.mkdir(parents=True, exist_ok=True)
    (directory / "summary.json").write_text(json.dumps(s, indent=2, default=str))
    (directory / "summary.md").write_text(markdown(s))
