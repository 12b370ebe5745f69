"""Planner benchmark: replan time and plan quality.

    python -m benchmarks.bench_planner [--quick] [--out docs/bench/planner.md]

Time: median and p99 of `plan()` for 5 agents × 10 tasks, 20 × 50 and 50 × 200 (targets
2, 20, 200 ms) and for 5 agents with a 40- or 100-waypoint inspection (target 20 ms), both the first plan of a scene and the replan of the same scene once the
agents hold that plan (the common case in a run: the no-churn check included).
Quality: on 200 random 3 × 5 instances, the default policy's objective against the
exhaustive optimum (target: within 5 % on 95 % of them) and against the thesis policy.
Seeded and deterministic except for the timings; takes well under a minute.
"""

from __future__ import annotations

import argparse
import random
import statistics
import sys
import time
from dataclasses import replace
from pathlib import Path

from acw import paths
from acw.config import load_planner, load_world
from acw.formations import formation_for
from acw.tasks import AcwType, Assignment, Task, TaskType
from benchmarks.common import command, header, keep_other_sections, load_average, percentile, write_results
from benchmarks.exhaustive import solve
from benchmarks.planner_instances import random_snapshot
from gcs.planner import AgentState, Snapshot, plan
from gcs.planning import plan_snapshot

SIZES = [(5, 10, 2.0), (20, 50, 20.0), (50, 200, 200.0)]  # agents, tasks, target ms
LARGE_WPS = (40, 100)  # "large inspection" rows: 5 agents, one inspection this long
LARGE_TARGET_MS = 20.0


def lawnmower(n: int) -> tuple[tuple[float, float, float], ...]:
    """n waypoints in rows of 10, 4 m apart, flown boustrophedon (missions/faults_packet_loss.yaml)."""
    out = []
    for i in range(n):
        r, c = divmod(i, 10)
        out.append((-20.0 + 4.0 * (c if r % 2 == 0 else 9 - c), -40.0 + 4.0 * r, 3.0))
    return tuple(out)


def large_inspection_snapshot(world, config, n_wps: int, arriving: bool = False) -> Snapshot:
    """5 agents on their pads with a delivery, a small inspection, a 2-agent monitoring, an
    n-waypoint inspection and a second delivery. `arriving`: the campaign's slow moment
    instead, two agents monitoring task_3 when the long inspection task_4 arrives."""
    pads = list(world.charging_pads)
    types = [AcwType.PHYSICAL, AcwType.INSPECTION, AcwType.INSPECTION, AcwType.SAFETY, AcwType.PHYSICAL]
    bats = [1.0, 0.9, 0.8, 0.95, 0.7]
    agents = [AgentState(f"uav_{i + 1}", types[i], world.charging_pads[pads[i]], battery=bats[i], home_pad=pads[i])
              for i in range(5)]
    monitor = Task("task_3", TaskType.MONITOR, human="human_target_1", distance=2.0, number=2)
    long = Task("task_4", TaskType.INSPECT, waypoints=lawnmower(n_wps))
    if arriving:
        h = world.humans["human_target_1"]
        for i, slot, dy in ((0, 0, -2.0), (4, 1, 2.0)):
            entry = Assignment(monitor, agents=("uav_1", "uav_5"), formation=formation_for(2), slot=slot)
            agents[i] = replace(agents[i], position=(h[0], h[1] + dy, h[2]), queue=(entry,))
        return Snapshot(tuple(agents), (monitor, long), world, config)
    tasks = (Task("task_1", TaskType.DELIVER, tool="hammer", human="human_target_2"),
             Task("task_2", TaskType.INSPECT, waypoints=((0, 0, 2), (10, 10, 2), (0, 10, 2), (10, 0, 2))),
             monitor, long, Task("task_5", TaskType.DELIVER, tool="wrench", human="human_target_3"))
    return Snapshot(tuple(agents), tasks, world, config)


def frugal(config):
    """The planner config with a battery 3-5x more frugal: with the shipped numbers and the
    layered flight scheme (every 4 m leg climbs to a transit layer), 100 waypoints in 3
    shares do not fit one charge each and the inspection is pending, which times a search
    that gives up instead of the split being measured."""
    return replace(config, energy=replace(config.energy, hover_per_s=0.0003, per_metre=0.0001))


def time_first_and_replan(snap, policy: str, repeats: int, first: list, again: list, cpu: list):
    """Time `repeats` first plans of `snap`, then `repeats` replans with every agent holding
    that plan (wall ms into first/again, CPU ms into cpu); returns the plan. Timed through
    gcs.planning.plan_snapshot, the service's call: the planner with the cyclic garbage
    collector paused."""
    for _ in range(repeats):
        t0, c0 = time.perf_counter(), time.thread_time()
        p = plan_snapshot(snap, policy)
        first.append((time.perf_counter() - t0) * 1e3)
        cpu.append((time.thread_time() - c0) * 1e3)
    held = replace(snap, agents=tuple(replace(a, queue=p.queues[a.id]) for a in snap.agents))
    for _ in range(repeats):
        t0, c0 = time.perf_counter(), time.thread_time()
        plan_snapshot(held, policy)
        again.append((time.perf_counter() - t0) * 1e3)
        cpu.append((time.thread_time() - c0) * 1e3)
    return p


def time_large(world, config, n_wps: int, repeats: int, policy: str = "default"):
    """Both scenes of large_inspection_snapshot (frugal battery): first plans, replans
    holding them, CPU."""
    config = frugal(config)
    first, again, cpu = [], [], []
    for arriving in (False, True):
        snap = large_inspection_snapshot(world, config, n_wps, arriving)
        time_first_and_replan(snap, policy, repeats, first, again, cpu)
    return first, again, cpu


def time_plans(world, config, n_agents: int, n_tasks: int, instances: int, repeats: int, policy: str):
    rng = random.Random(1000 * n_agents + n_tasks)
    first, again, cpu = [], [], []
    pending = 0
    for _ in range(instances):
        snap = random_snapshot(rng, world, n_agents, n_tasks, config, max_wps=8, spread=50.0)
        p = time_first_and_replan(snap, policy, repeats, first, again, cpu)
        # Unserved: pending, or queued but dropped by the replay (battery, after a monitor).
        dropped = {st.task_id for st in p.timeline if st.dropped} - {st.task_id for st in p.timeline if not st.dropped}
        pending += len(p.pending) + len(dropped)
    return first, again, cpu, pending / instances


def quality(world, config, n: int):
    rng = random.Random(20261212)
    opt_ratio, thesis_ratio, thesis_opt, clean = [], [], [], []
    leaves = 0
    for _ in range(n):
        snap = random_snapshot(rng, world, 3, 5, config)
        best, _, k = solve(snap)
        leaves += k
        d = plan(snap, "default")
        t = plan(snap, "thesis")
        opt_ratio.append(d.objective / best)
        thesis_ratio.append(t.objective / d.objective)
        thesis_opt.append(t.objective / best)
        if t.breakdown["pending"] == 0 and d.breakdown["pending"] == 0:
            clean.append(t.objective / d.objective)  # both serve everything: time and energy only
    return opt_ratio, thesis_ratio, thesis_opt, clean, leaves


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="fewer instances (a smoke run)")
    ap.add_argument("--out", type=Path, default=paths.ROOT / "docs" / "bench" / "planner.md")
    ap.add_argument("--no-write", action="store_true", help="print only")
    args = ap.parse_args(argv)
    world, config = load_world(), load_planner()
    load_before = load_average()
    counts = {5: (100, 5), 20: (30, 3), 50: (10, 3)} if not args.quick else {5: (20, 2), 20: (5, 2), 50: (2, 2)}
    n_quality = 200 if not args.quick else 30

    plan(random_snapshot(random.Random(0), world, 5, 10, config), "default")  # warm up imports
    rows = []
    for n_agents, n_tasks, target in SIZES:
        inst, rep = counts[n_agents]
        for policy in ("default", "thesis"):
            first, again, cpu, pend = time_plans(world, config, n_agents, n_tasks, inst, rep, policy)
            rows.append((n_agents, n_tasks, policy, target, first, again, cpu, pend))
            print(f"{n_agents}x{n_tasks} {policy}: first plan median {statistics.median(first):.2f} ms "
                  f"p99 {percentile(first, 99):.2f} ms; replan median {statistics.median(again):.2f} ms "
                  f"p99 {percentile(again, 99):.2f} ms; CPU median {statistics.median(cpu):.2f} ms "
                  f"p99 {percentile(cpu, 99):.2f} ms (target {target:g} ms)", flush=True)
    large = []
    for n_wps in LARGE_WPS:
        for policy in ("default", "thesis"):
            first, again, cpu = time_large(world, config, n_wps, 20 if not args.quick else 3, policy)
            large.append((n_wps, policy, first, again, cpu))
            print(f"5 agents, {n_wps}-waypoint inspection {policy}: first plan median {statistics.median(first):.2f} ms "
                  f"p99 {percentile(first, 99):.2f} ms; replan median {statistics.median(again):.2f} ms "
                  f"p99 {percentile(again, 99):.2f} ms; CPU p99 {percentile(cpu, 99):.2f} ms", flush=True)
    t0 = time.perf_counter()
    opt_ratio, thesis_ratio, thesis_opt, clean, leaves = quality(world, config, n_quality)
    q_time = time.perf_counter() - t0
    within = sum(r <= 1.05 + 1e-9 for r in opt_ratio) / len(opt_ratio)
    exact = sum(r <= 1 + 1e-9 for r in opt_ratio) / len(opt_ratio)
    print(f"quality on {n_quality} 3x5 instances: default within 5 % of optimum on {within:.1%} "
          f"(exactly optimal {exact:.1%}), mean default/optimum {statistics.mean(opt_ratio):.4f}, "
          f"worst {max(opt_ratio):.3f}; mean thesis/default {statistics.mean(thesis_ratio):.3f}; "
          f"mean thesis/optimum {statistics.mean(thesis_opt):.3f}; where both serve everything "
          f"({len(clean)}) thesis/default {statistics.mean(clean) if clean else float('nan'):.3f} "
          f"({q_time:.1f} s, {leaves} leaves)")
    if args.no_write:
        return 0
    lines = [
        *header("Planner benchmark", command("benchmarks.bench_planner", argv), load_before=load_before,
                machine_note=" (shared with other jobs while measured)", notes=[
                    "Instances: `benchmarks/planner_instances.py` (seeded): random agent types, half on their pads and\n"
                    "  half in the air, batteries 0.25–1 (10 % with battery_enough false), tasks 30 % Deliver, 40 % Inspect\n"
                    "  (1–8 waypoints), 30 % Monitor (1–3 agents); one charging pad per agent.",
                    "*first plan*: agents hold no queue; *replan*: the same scene with the agents holding that plan\n"
                    "  (the usual case in a run; includes the no-churn comparison with the previous choices)."]),
        "## Replan time (ms)",
        "",
        "Wall-clock time of `plan()` called as the GCS service calls it (`gcs.planning.plan_snapshot`: the",
        "cyclic garbage collector paused around it), and the CPU time of the planning thread over both (the machine's",
        "other jobs inflate wall-clock times; the CPU time is what the planner itself costs).",
        "*Unserved*: tasks left pending, or queued but dropped by the replay (the battery cannot do",
        "them, or they sit behind a monitoring task that never ends).",
        "",
        "| agents × tasks | policy | first plan median | first plan p99 | replan median | replan p99 | CPU median | CPU p99 | target | unserved tasks / plan |",
        "|---|---|---|---|---|---|---|---|---|---|",
    ]
    for n_agents, n_tasks, policy, target, first, again, cpu, pend in rows:
        lines.append(f"| {n_agents} × {n_tasks} | {policy} | {statistics.median(first):.2f} | {percentile(first, 99):.2f} | "
                     f"{statistics.median(again):.2f} | {percentile(again, 99):.2f} | {statistics.median(cpu):.2f} | "
                     f"{percentile(cpu, 99):.2f} | < {target:g} | {pend:.1f} |")
    for n_wps, policy, first, again, cpu in large:
        lines.append(f"| 5 × 5 and 5 × 2, {n_wps}-waypoint inspection | {policy} | {statistics.median(first):.2f} | "
                     f"{percentile(first, 99):.2f} | {statistics.median(again):.2f} | {percentile(again, 99):.2f} | "
                     f"{statistics.median(cpu):.2f} | {percentile(cpu, 99):.2f} | < {LARGE_TARGET_MS:g} | – |")
    lines += [
        "",
        "*Large inspection* (`large_inspection_snapshot`): 5 agents on their pads, a delivery, a 4-waypoint",
        "inspection, a 2-agent monitoring, the long inspection (a 4 m lawnmower) and a second delivery; and the",
        "campaign's slow moment (missions/faults_packet_loss.yaml), two agents monitoring when the long",
        "inspection arrives (2 tasks: the coordinate descent runs). Both scenes pooled, 20 plans each, with a",
        "more frugal battery (`frugal`): with the shipped energy numbers and the layered flight scheme the",
        "100-waypoint inspection does not fit 3 inspectors' charges and is left pending.",
    ]
    lines += [
        "",
        f"## Quality on {n_quality} random 3 agents × 5 tasks instances",
        "",
        "Objective of docs/planner.md (lower is better); the optimum is `benchmarks/exhaustive.py` over the",
        "default policy's whole choice space (which agents deliver, inspect, monitor).",
        "",
        "| measure | value |",
        "|---|---|",
        f"| default within 5 % of the optimum | {within:.1%} of instances (target ≥ 95 %) |",
        f"| default exactly optimal | {exact:.1%} |",
        f"| mean default / optimum | {statistics.mean(opt_ratio):.4f} |",
        f"| worst default / optimum | {max(opt_ratio):.4f} |",
        f"| mean thesis / default | {statistics.mean(thesis_ratio):.3f} |",
        f"| median thesis / default | {statistics.median(thesis_ratio):.3f} |",
        f"| mean thesis / optimum | {statistics.mean(thesis_opt):.3f} |",
        f"| mean thesis / default where both serve every task ({len(clean)} instances) | "
        f"{statistics.mean(clean) if clean else float('nan'):.3f} |",
        f"| exhaustive search | {leaves} leaves in {q_time:.1f} s (with the two policies) |",
        "",
    ]
    write_results(args.out, keep_other_sections(args.out, lines))
    return 0


if __name__ == "__main__":
    sys.exit(main())
