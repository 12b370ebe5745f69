"""The report's plots of long work: inspection progress over time and pad occupancy.

Drawn from what the runner recorded (campaign/observe.py, campaign/images.py): the GCS's
`image` records, the companions' pictures, recharges and charging, the stub's landings on
pads. Each function draws one PNG, or nothing (None) when the run has nothing to show;
report.py calls each on its own, so one failing plot never costs the others or the verdict.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

from campaign.model import Scenario

MAX_TASKS = 6  # inspections drawn in images.png (those with most waypoints)


def _pyplot() -> Any:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def _colours(plt: Any, sc: Scenario) -> dict[str, Any]:
    """The same colour per vehicle as the other plots (report.py)."""
    vids = list(sc.agents)
    cmap = plt.get_cmap("tab10" if len(vids) <= 10 else "tab20")
    return {v: cmap(i % cmap.N) for i, v in enumerate(vids)}


def images_plot(out: Path, sc: Scenario, obs: Any) -> Path | None:
    """images.png: per inspection, the waypoints the GCS counts done over sim time (each
    report a marker in its inspector's colour; a report of a picture already reported: a
    grey x; a re-take: a red X), with the recharges of its inspectors underneath (their
    Recharge tasks as bars, the moment they set down to charge as triangles)."""
    progress = obs.images.progress()
    pictures = obs.images.pictures
    tasks = sorted(progress, key=lambda t: -max(r.total for r in progress[t]))[:MAX_TASKS]
    if not tasks:
        return None
    plt = _pyplot()
    colour = _colours(plt, sc)
    fig, axes = plt.subplots(len(tasks), 1, figsize=(10, 3.6 * len(tasks)), squeeze=False)
    for ax, task in zip(axes[:, 0], tasks):
        reps = progress[task]
        total = max(r.total for r in reps)
        inspectors = sorted({r.agent for r in reps} | {p.agent for p in pictures if p.task == task}
                            | {iv.agent for iv in obs.intervals if iv.task == task}, key=_order(sc))
        started = min([iv.start for iv in obs.intervals if iv.task == task] + [reps[0].t])
        ts, done = [started], [0]
        for r in reps:
            ts.append(r.t)
            done.append(max(done[-1], r.done))
        ts.append(max(ts[-1], _run_end(obs)))  # the count stands until the end of the run
        done.append(done[-1])
        ax.step(ts, done, where="post", color="black", lw=1.3, label="waypoints done (GCS)")
        ax.axhline(total, ls=":", color="grey", lw=1)
        ax.annotate(f"{total} waypoints", (started, total), fontsize=7, color="grey", va="bottom")
        for r in reps:
            if r.new:
                ax.plot(r.t, r.done, "o", ms=3.5, color=colour.get(r.agent, "black"))
            else:
                ax.plot(r.t, r.done, "x", ms=6, color="grey")
        for p in pictures:
            if p.task == task and p.retake:
                ax.plot(p.t, _done_at(ts, done, p.t), "X", ms=10, color="red")
        # One row per inspector under the curve: its recharges.
        band = max(1.0, total * 0.06)
        for i, agent in enumerate(inspectors):
            y = -band * (i + 1)
            c = colour.get(agent, "black")
            for iv in obs.intervals:
                if iv.agent == agent and iv.type == "recharge":
                    end = iv.end if iv.end is not None else ts[-1]
                    ax.barh(y, end - iv.start, left=iv.start, height=band * 0.6, color=c, alpha=0.45)
            for t, who, _pad in obs.charging:
                if who == agent:
                    ax.plot(t, y, "v", ms=6, color=c)
            ax.annotate(agent, (started, y), fontsize=7, color=c, va="center", ha="right",
                        xytext=(-4, 0), textcoords="offset points")
        ax.set_ylim(-band * (len(inspectors) + 1), total * 1.08 + 1)
        ax.set_ylabel("waypoints done")
        ax.set_title(f"{sc.name}: {task} — images over time; below: its inspectors' recharges "
                     "(bars: Recharge tasks, ▼: charging)", fontsize=9)
        ax.grid(True, alpha=0.3)
    axes[-1, 0].set_xlabel("sim time (s)")
    fig.tight_layout()
    path = out / "images.png"
    fig.savefig(path, dpi=100)
    plt.close(fig)
    return path


def _run_end(obs: Any) -> float:
    """The last moment the run recorded anything this plot shows."""
    times = [iv.end for iv in obs.intervals if iv.end is not None] + [t for t, _, _ in obs.charging]
    times += [s.end for s in obs.pad_stays if s.end is not None] + [r.t for r in obs.images.reports]
    return max(times, default=0.0)


def _done_at(ts: list[float], done: list[int], t: float) -> int:
    """The step curve's value at t."""
    value = 0
    for x, y in zip(ts, done):
        if x > t:
            break
        value = y
    return value


def _order(sc: Scenario) -> Any:
    rank = {a: i for i, a in enumerate(sc.agents)}
    return lambda a: (rank.get(a, len(rank)), a)


def pads_plot(out: Path, sc: Scenario, obs: Any) -> Path | None:
    """pads.png: a Gantt chart of the charging pads, one row each, a bar in the vehicle's
    colour for every stay (the stub's landing on the pad to the vehicle's next take-off)."""
    stays = obs.pad_stays
    if not stays:
        return None
    plt = _pyplot()
    colour = _colours(plt, sc)
    pads = list(sc.world.charging_pads)
    pads += sorted({s.pad for s in stays} - set(pads))
    end_t = max([s.end for s in stays if s.end is not None] + [s.start for s in stays] + [1.0])
    fig, ax = plt.subplots(figsize=(10, max(2.2, 0.5 * len(pads) + 1.4)))
    for s in stays:
        stop = s.end if s.end is not None else end_t
        row = pads.index(s.pad)
        ax.barh(row, stop - s.start, left=s.start, height=0.6, color=colour.get(s.vehicle, "grey"),
                edgecolor="black", lw=0.5)
        if stop - s.start > end_t * 0.045:  # a label that fits its bar
            ax.text(s.start + (stop - s.start) / 2, row, s.vehicle, ha="center", va="center", fontsize=7, color="white")
    ax.set_yticks(range(len(pads)))
    ax.set_yticklabels(pads, fontsize=8)
    ax.invert_yaxis()
    ax.set_xlabel("sim time (s)")
    vehicles = sorted({s.vehicle for s in stays}, key=_order(sc))
    ax.set_title(f"{sc.name}: who stands on which pad ({len(vehicles)} vehicles, {len(pads)} pads)")
    from matplotlib.patches import Patch

    ax.legend(handles=[Patch(color=colour.get(v, "grey"), label=v) for v in vehicles], loc="upper right", fontsize=7)
    ax.grid(True, axis="x", alpha=0.3)
    fig.tight_layout()
    path = out / "pads.png"
    fig.savefig(path, dpi=100)
    plt.close(fig)
    return path
