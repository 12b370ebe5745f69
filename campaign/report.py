"""The report of one scenario run: report.json, report.md and the PNG plots.

Written from what the runner recorded (telemetry samples, Gantt intervals, events, step
verdicts), never from the processes' own claims, so a report can be trusted even when a
process misbehaved. Plots use matplotlib's Agg backend: no display needed.
"""

from __future__ import annotations

import json
import math
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

from campaign.progress_plots import images_plot, pads_plot
from campaign.scenario import Scenario

TYPE_COLOURS = {"deliver": "#d62728", "inspect": "#1f77b4", "monitor": "#2ca02c", "recharge": "#9467bd"}


@dataclass
class CheckResult:
    """One expectation or wait condition: what was wanted, what was seen, when."""

    condition: str
    verdict: str  # pass | fail
    detail: str
    t: float
    line: int = 0


@dataclass
class StepResult:
    index: int
    line: int
    description: str
    kind: str  # action | expect | wait
    start: float | None = None
    end: float | None = None
    verdict: str = "skipped"  # pass | fail | error | skipped
    detail: str = ""
    checks: list[CheckResult] = field(default_factory=list)
    note: str = ""


@dataclass
class RunResult:
    scenario: str
    file: str
    description: str
    policy: str
    speedup: float
    seed: int
    port_offset: int
    started: str  # ISO date
    wall_seconds: float = 0.0
    sim_seconds: float = 0.0
    verdict: str = "fail"
    steps: list[StepResult] = field(default_factory=list)
    violations: list[dict[str, Any]] = field(default_factory=list)
    processes: list[dict[str, Any]] = field(default_factory=list)
    error: str = ""
    stats: dict[str, Any] = field(default_factory=dict)
    # Closest approaches the invariants measured (None: not measured): between two airborne
    # vehicles, and of a vehicle to a human (with who, where and when).
    min_separation_seen: float | None = None
    min_human_distance_seen: float | None = None
    closest_human: dict[str, Any] | None = None
    # The chaos section's faults as played: scheduled, injected and undone (sim s), verdict.
    chaos: list[dict[str, Any]] = field(default_factory=list)

    def failures(self) -> list[str]:
        """Why the run failed, one line each: failed steps, invariant violations, the error."""
        out = [f"step {s.index + 1} (line {s.line}) {s.verdict}: {s.description}: {s.detail}"
               for s in self.steps if s.verdict in ("fail", "error")]
        out += [f"invariant {v['invariant']} at {v['t']:.1f} s: {v['detail']}" for v in self.violations]
        if self.error:
            out.append(f"aborted: {self.error}")
        if not out and self.verdict != "pass":
            skipped = [s for s in self.steps if s.verdict == "skipped"]
            if skipped:
                out.append(f"{len(skipped)} step(s) not played, first: step {skipped[0].index + 1} "
                           f"(line {skipped[0].line}) {skipped[0].description}")
        return out

    @property
    def passed_steps(self) -> int:
        return sum(1 for s in self.steps if s.verdict == "pass")

    @property
    def failed_steps(self) -> int:
        return sum(1 for s in self.steps if s.verdict in ("fail", "error"))


def write_report(out: Path, result: RunResult, scenario: Scenario, obs: Any) -> list[Path]:
    """Write every artefact into `out`; returns the files written."""
    out.mkdir(parents=True, exist_ok=True)
    files = [out / "report.json", out / "report.md"]
    record_closest(result, obs)
    data = asdict(result)
    data["passed_steps"], data["failed_steps"] = result.passed_steps, result.failed_steps
    data["gantt"] = [asdict(iv) for iv in obs.intervals]
    data["events"] = [{"t": round(t, 2), "who": w, "what": e} for t, w, e in obs.events]
    images = getattr(obs, "images", None)
    data["inspections"] = images.summary() if images is not None else {}
    data["pad_stays"] = [asdict(s) for s in getattr(obs, "pad_stays", [])]
    data["charging"] = [{"t": round(t, 2), "agent": a, "pad": p} for t, a, p in getattr(obs, "charging", [])]
    (out / "report.json").write_text(json.dumps(data, indent=2, default=str))
    plots: list[Path] = []
    errors = []
    # Each plot on its own: a plot must never hide the verdict, nor cost the other plots.
    for draw in (_plots, _one(images_plot), _one(pads_plot)):
        try:
            plots += draw(out, scenario, obs)
        except Exception as e:
            errors.append(f"{getattr(draw, '__name__', 'plot')}: {e!r}")
    if errors:
        result.stats["plot_error"] = "; ".join(errors)
        data["stats"] = result.stats
        (out / "report.json").write_text(json.dumps(data, indent=2, default=str))
    files += plots
    (out / "report.md").write_text(_markdown(result, scenario, obs, [p.name for p in plots]))
    return files


def _one(draw: Any) -> Any:
    """A plot function that draws one file or none, as one that returns a list."""

    def plot(out: Path, sc: Scenario, obs: Any) -> list[Path]:
        path = draw(out, sc, obs)
        return [path] if path is not None else []

    plot.__name__ = draw.__name__
    return plot


def record_closest(result: RunResult, obs: Any) -> None:
    """The closest approaches the observation measured, into the result (None: not measured)."""
    sep = obs.min_separation_seen
    result.min_separation_seen = None if math.isinf(sep) else round(sep, 3)
    hum = getattr(obs, "min_human_distance_seen", math.inf)
    result.min_human_distance_seen = None if math.isinf(hum) else round(hum, 3)
    result.closest_human = getattr(obs, "closest_human", None)


# ---------------------------------------------------------------------- markdown


def _fmt_t(t: float | None) -> str:
    return "-" if t is None else f"{t:.1f}"


def _markdown(r: RunResult, sc: Scenario, obs: Any, plots: list[str]) -> str:
    mark = {"pass": "PASS", "fail": "FAIL", "error": "ERROR", "skipped": "skipped"}
    lines = [
        f"# Campaign report: {r.scenario} — {r.verdict.upper()}",
        "",
        f"{r.description}" if r.description else "",
        "",
        f"- scenario file: `{r.file}`",
        f"- policy `{r.policy}`, speedup {r.speedup:g}×, seed {r.seed}, port offset {r.port_offset}",
        f"- started {r.started}; {r.wall_seconds:.1f} s wall, {r.sim_seconds:.1f} s sim",
        f"- steps: {r.passed_steps} passed, {r.failed_steps} failed, {len(r.steps)} in all",
        f"- invariants: {'all held' if not r.violations else f'{len(r.violations)} violation(s)'}",
    ]
    if r.error:
        lines += ["", f"**Error:** {r.error}"]
    lines += ["", "## Timeline", "", "| # | line | sim t (s) | step | verdict | detail |", "|---|---|---|---|---|---|"]
    for s in r.steps:
        if s.kind == "chaos" and s.verdict == "pass":
            continue  # listed fault by fault below
        detail = s.detail.replace("|", "\\|").replace("\n", " ")
        lines.append(f"| {s.index + 1} | {s.line} | {_fmt_t(s.start)}–{_fmt_t(s.end)} | {s.description.replace('|', '/')} "
                     f"| {mark.get(s.verdict, s.verdict)} | {detail} |")
    lines += ["", "## Invariants", ""]
    inv = sc.invariants
    lines.append(f"- no vehicle dies of an empty battery: {'checked' if inv.no_empty_battery else 'off'}")
    sep = "off" if inv.min_separation is None else f"≥ {inv.min_separation:g} m outside {inv.pad_radius:g} m of pads/stations"
    seen = "" if math.isinf(obs.min_separation_seen) else f" (closest seen: {obs.min_separation_seen:.2f} m)"
    lines.append(f"- minimum separation: {sep}{seen}")
    limit = inv.human_limit
    if limit is None:
        lines.append("- minimum distance to a human: off")
    else:
        ch = getattr(obs, "closest_human", None)
        seen = "" if not ch else (f" (closest seen: {ch['distance']:.2f} m, {ch['vehicle']} to {ch['human']} "
                                  f"at {ch['t']:.1f} s)")
        lines.append(f"- minimum distance to a human: ≥ {limit:g} m ({inv.min_human_distance:g} m less "
                     f"{inv.human_tolerance:g} m), except the vehicle delivering to that human (and "
                     f"{inv.handover_grace:g} s after) and vehicles on the ground{seen}")
    lines.append(f"- no acknowledged task lost: {'checked' if inv.no_task_lost else 'off'}")
    lines.append(f"- no waypoint imaged again once the GCS had it done: {'checked' if inv.no_image_repeated else 'off'}")
    lines.append(f"- processes that should exit do so with code 0: {'checked' if inv.clean_exit else 'off'}")
    if r.violations:
        lines += ["", "| sim t (s) | invariant | detail |", "|---|---|---|"]
        lines += [f"| {v['t']:.1f} | {v['invariant']} | {v['detail']} |" for v in r.violations]
    if r.chaos:
        lines += ["", f"## Chaos (seed {r.seed})", "",
                  "| # | fault | scheduled (s) | injected (s) | ended (s) | what | verdict |", "|---|---|---|---|---|---|---|"]
        for f in r.chaos:
            lines.append(f"| {f['number']} | {f['kind']} | {f['at']:.1f} | {_fmt_t(f['injected'])} | {_fmt_t(f['ended'])} "
                         f"| {f['what']} | {mark.get(f['verdict'], f['verdict'])} |")
    images = getattr(obs, "images", None)
    inspections = images.summary() if images is not None else {}
    if inspections:
        # Done as the GCS's last status counts it (what the expectations judge), and the most
        # the image reports' journal lines showed: a GCS killed between storing an image and
        # journaling it, or a task that succeeded before its last report, leaves them apart.
        tasks = getattr(obs, "tasks", {})
        lines += ["", "## Inspections", "",
                  "| task | waypoints done (GCS status) | done in image reports | pictures taken | reports "
                  "| reported again | re-takes |", "|---|---|---|---|---|---|---|"]
        for task, s in inspections.items():
            total = "?" if s["waypoints_total"] is None else s["waypoints_total"]
            tv = tasks.get(task)
            status = f"{tv.waypoints_done}/{tv.waypoints_total}" if tv is not None and tv.waypoints_total else "–"
            lines.append(f"| {task} | {status} | {s['waypoints_done']}/{total} | {s['pictures']} | {s['reports']} "
                         f"| {s['reported_again']} | {s['retakes']} |")
    lines += ["", "## Processes", "", "| process | starts | exit codes | log |", "|---|---|---|---|"]
    for p in r.processes:
        lines.append(f"| {p['name']} | {p['starts']} | {', '.join(p['exits'])} | `{p['log']}` |")
    if plots:
        lines += ["", "## Plots", ""]
        lines += [f"![{p}]({p})" for p in plots]
    return "\n".join(lines) + "\n"


# ---------------------------------------------------------------------- plots


# Routine events left off the battery plot when there are many (they would hide the rest).
ROUTINE = ("task_succeeded", "permission_granted", "agent_connected", "gcs_started", "exit 0", "permit")


def _battery_events(events: list[tuple[float, str, str]]) -> list[tuple[float, str, str]]:
    """The events worth a line on the battery plot: faults, battery, kills; all if few."""
    if len(events) <= 40:
        return list(events)
    keep = [e for e in events if e[2] not in ROUTINE and not e[2].startswith("task ")]
    return keep[:120]


def _plots(out: Path, sc: Scenario, obs: Any) -> list[Path]:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    files = []
    vids = list(sc.agents)
    cmap = plt.get_cmap("tab10" if len(vids) <= 10 else "tab20")
    colour = {v: cmap(i % cmap.N) for i, v in enumerate(vids)}

    # Top-down trajectories with the scene.
    fig, ax = plt.subplots(figsize=(8, 8))
    w = sc.world
    for name, p in w.charging_pads.items():
        ax.plot(p[0], p[1], "s", ms=11, mfc="none", mec="green")
        ax.annotate(name.replace("charging_station", "pad"), (p[0], p[1]), textcoords="offset points", xytext=(6, -10), fontsize=7, color="green")
    for name, p in w.parking_stations.items():
        ax.plot(p[0], p[1], "^", ms=9, mfc="none", mec="navy")
        ax.annotate(name, (p[0], p[1]), textcoords="offset points", xytext=(6, 4), fontsize=7, color="navy")
    for name, p in w.tool_stations.items():
        ax.plot(p[0], p[1], "D", ms=8, color="orange")
        ax.annotate(name, (p[0], p[1]), textcoords="offset points", xytext=(6, 4), fontsize=7, color="darkorange")
    for name, p in w.humans.items():
        ax.plot(p[0], p[1], "*", ms=14, color="red")
        ax.annotate(name, (p[0], p[1]), textcoords="offset points", xytext=(6, 4), fontsize=7, color="red")
    for tower in w.towers.values():
        ax.plot(tower.position[0], tower.position[1], "X", ms=12, color="black")
    wps = []
    for step in sc.steps:
        if step.action in ("add_task", "change_task"):
            for task in step.args:
                wps += task.get("waypoints", [])
        if step.action == "move_human":
            to = step.args["to"]
            ax.plot(to[0], to[1], "*", ms=10, color="salmon")
    if wps and len(wps) <= 2000:
        ax.plot([p[0] for p in wps], [p[1] for p in wps], "+", color="grey", ms=7, label="waypoints")
    by_v: dict[str, list] = {v: [] for v in vids}
    for s in obs.telemetry.samples:
        by_v.setdefault(s.vid, []).append(s)
    for v, ss in by_v.items():
        if not ss:
            continue
        ax.plot([s.x for s in ss], [s.y for s in ss], "-", lw=1.2, color=colour.get(v), label=v, alpha=0.85)
        ax.plot(ss[-1].x, ss[-1].y, "o", ms=5, color=colour.get(v))
    ax.set_xlabel("east (m)")
    ax.set_ylabel("north (m)")
    ax.set_title(f"{sc.name}: trajectories (top-down)")
    ax.set_aspect("equal", adjustable="datalim")
    ax.grid(True, alpha=0.3)
    if len(vids) <= 12 and any(by_v.values()):
        ax.legend(loc="best", fontsize=7)
    fig.tight_layout()
    files.append(out / "trajectories.png")
    fig.savefig(files[-1], dpi=100)
    plt.close(fig)

    # Battery over time with events marked.
    fig, ax = plt.subplots(figsize=(10, 4.5))
    plotted = 0
    for v, ss in by_v.items():
        pts = [(s.t, s.battery * 100) for s in ss if s.battery is not None]
        if pts:
            plotted += 1
            ax.plot([p[0] for p in pts], [p[1] for p in pts], "-", lw=1.2, color=colour.get(v), label=v)
    reserve = sc.planner.energy.reserve * 100 if hasattr(sc.planner.energy, "reserve") else None
    if reserve:
        ax.axhline(reserve, ls=":", color="grey", lw=1)
        ax.annotate("planning reserve", (0, reserve), fontsize=7, color="grey", va="bottom")
    marked = _battery_events(obs.events)
    for t, who, what in marked:
        ax.axvline(t, color=colour.get(who, "black"), ls="--", lw=0.7, alpha=0.6)
        if len(marked) <= 40:
            ax.annotate(f"{who}: {what}", (t, 101), rotation=90, fontsize=6, va="bottom", ha="center", annotation_clip=False)
    ax.set_ylim(0, 100)
    ax.set_xlabel("sim time (s)")
    ax.set_ylabel("battery (%)")
    ax.set_title(f"{sc.name}: battery of every vehicle", pad=70)
    if plotted and len(vids) <= 12:
        ax.legend(loc="lower left", fontsize=7)
    ax.grid(True, alpha=0.3)
    fig.tight_layout()
    files.append(out / "battery.png")
    fig.savefig(files[-1], dpi=100)
    plt.close(fig)

    # Gantt chart of the tasks each agent executed.
    fig, ax = plt.subplots(figsize=(10, max(2.5, 0.45 * len(vids) + 1.2)))
    end_t = max([iv.end or 0 for iv in obs.intervals] + [1.0])
    for row, v in enumerate(vids):
        for iv in obs.intervals:
            if iv.agent != v:
                continue
            stop = iv.end if iv.end is not None else end_t
            ax.barh(row, stop - iv.start, left=iv.start, height=0.6, color=TYPE_COLOURS.get(iv.type, "grey"),
                    edgecolor="black", lw=0.5)
            if stop - iv.start > end_t * 0.03:
                ax.text(iv.start + (stop - iv.start) / 2, row, iv.task, ha="center", va="center", fontsize=7, color="white")
    ax.set_yticks(range(len(vids)))
    ax.set_yticklabels(vids, fontsize=8)
    ax.invert_yaxis()
    ax.set_xlabel("sim time (s)")
    ax.set_title(f"{sc.name}: tasks executed by each agent")
    from matplotlib.patches import Patch

    ax.legend(handles=[Patch(color=c, label=k) for k, c in TYPE_COLOURS.items() if k != "recharge"],
              loc="upper right", fontsize=7)
    ax.grid(True, axis="x", alpha=0.3)
    fig.tight_layout()
    files.append(out / "gantt.png")
    fig.savefig(files[-1], dpi=100)
    plt.close(fig)
    return files
