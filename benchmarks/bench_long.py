"""Long-inspection benchmark: makespan against a lower bound, and a large fleet's replan time.

    python -m benchmarks.bench_long [--quick] [--seed S] [--instances N] [--out docs/bench/planner.md] [--no-write]

Quality: on seeded instances longer than one battery (benchmarks/planner_instances.py,
`long_inspection`: 3-10 agents, 50-500 waypoints, 1-5 pads), the makespan of the default
policy's plan (when the last waypoint is imaged, read from the plan's timeline) against a
lower bound of it (`makespan_bound`, the argument in BOUND_DOC), with the shipped planner
config, with route fragmentation off and with recharges to the full level. Every plan is
also checked against its own timeline (`timeline_problems`). Goal: within 1.25x on average.
Time: p99 of a replan with 10 agents and 500 waypoints left, the agents part-way through the
previous plan and holding its queues (target < 200 ms), timed as the GCS calls the planner.
Progress goes to stderr; the results replace this benchmark's section of docs/bench/planner.md.
"""

from __future__ import annotations

import argparse
import math
import random
import statistics
import subprocess
import sys
import time
from collections import Counter
from collections.abc import Callable, Sequence
from dataclasses import dataclass, replace
from pathlib import Path

from acw import paths
from acw.config import PlannerConfig, load_planner
from acw.energy import EnergyModel, estimate
from acw.geometry import Vec3
from acw.tasks import Assignment, TaskType
from benchmarks.common import command, load_average, machine, percentile, utc_date
from benchmarks.planner_instances import LongInstance, long_inspection
from gcs.planner import Plan, PlannedStep, Snapshot, evaluate
from gcs.planning import plan_snapshot

SECTION = "## Long inspections: makespan against a lower bound, and the replan time of 10 agents × 500 waypoints"
GOAL_RATIO = 1.25
REPLAN_AGENTS, REPLAN_LEFT, REPLAN_TARGET_MS = 10, 500, 200.0
EPS = 1e-6

# -- the lower bound ----------------------------------------------------------------------

BOUND_DOC = """\
The bound (`benchmarks/bench_long.py`, `makespan_bound`) holds for every plan the energy model
allows under the planner's rules, whatever its routes, cuts and recharges. Notation: N waypoints,
w = `work_time` (one image), n agents of which at most n_w = min(n, Σ_t k_t) inspect (k_t =
min(n, N_t, `max_inspectors`): the most inspectors task t of N_t waypoints can have), m pads,
battery b_i at the start, reserve r, full level L = `recharge.level`, charge rate ρ = `charge_per_s`;
flight times and energies are the shared model's (`acw.energy.EnergyModel.flight`, layered legs
included; both are symmetric: the two climbs of a layered leg swap).

1. *Legs into waypoints.* Every waypoint is entered by one leg, from another waypoint, a pad or
   an agent's start. With pads and starts merged into one root, each waypoint's entering leg
   leads back, leg by leg, to the root, so those legs form a spanning tree of waypoints + root:
   their total time is at least the minimum spanning tree F_t of that graph (edge: the flight
   time; root to waypoint: the least from any pad or start), their total energy at least the
   tree F_e on flight energies. Images: N·w seconds, N·w·`hover_per_s` of battery. So the work
   drains E ≥ N·w·hover + F_e. A tree with k ≥ d root edges is also at least F_t(d): the least,
   over k ≥ d, of the waypoints' own spanning tree less its k − 1 heaviest edges (what is left
   is a forest of k trees) plus the k cheapest root edges.
2. *Sorties.* Cut each agent's route at its visits to pads: a sortie starts at most at
   U = max(L, max b_i) (a recharge charges to L at most) and, by the battery rule, ends its
   last image with the reserve and a flight to a pad left, at least r + e_p (e_p, d_p: the least
   energy and time of a flight from any waypoint to any pad). So there are S ≥ ⌈E / (U − r − e_p)⌉
   sorties, each entering its first waypoint from the root.
3. *Inspectors.* Say u ≤ n_w agents inspect. Then there are at least max(u, S) root edges, and
   R_u = max(0, S − u) sorties are followed by a flight back to a pad before the agent's last
   image: R_u·e_p more drain, R_u·d_p more flight time. Each inspector ends its last image at
   r + e_p or more, so it charged at least its drain minus (b_i − r − e_p) before: in all
   Q_u ≥ E + R_u·e_p − (the u largest (b_i − r − e_p)⁺), which takes Q_u/ρ seconds on pads.
4. *Time.* Images, flights and charging are separate stretches of each inspector's time up to
   its last image, each ≤ the makespan M, and a pad charges one vehicle at a time, so
   M ≥ (N·w + max(F_t, F_t(max(u, S))) + R_u·d_p + Q_u/ρ) / u and M ≥ Q_u / (ρ · min(m, u)); the
   bound takes the least over u of the larger of the two. (Adding Q/(ρ·min(m, n)) to the work per
   agent would not be a bound: the others fly while one charges.) Also, for each task t,
   M ≥ (N_t·w + F_t(t)) / k_t with F_t(t) the tree over t's waypoints whose root also holds the
   other tasks' waypoints; and M ≥ w + the horizontal distance from the nearest start to any
   waypoint / `cruise_speed` (every leg takes at least its horizontal length / cruise).

The bound is the largest of these. What it leaves out, so what the ratio measures: routes
longer than a spanning tree, trips to pads longer than the shortest one, waits for a pad,
uneven shares, the priority order of the tasks (a plan that finishes its first tasks early and
its last one late has a low objective and a long makespan), and on small instances whole
waypoints (5 of them cannot be shared evenly by 2 agents). tests/planner/test_bench_long.py
checks it against every plan of 12 random small fleets (2-3 agents, 4-6 waypoints; over 200
such fleets it reached 0.976 of the best plan at most) and against the planner's makespans.
The benchmark checks the rules it assumes on every plan (at most k_t inspectors per task, no
recharge above L, each inspection part ending with the reserve and a flight to the nearest pad
left, legs and charging as the model says, one vehicle charging per pad at a time) and reports
any plan that breaks them, or whose makespan the bound exceeds.
"""


@dataclass(frozen=True)
class Bound:
    """A lower bound of an inspection-only snapshot's makespan and its terms (BOUND_DOC)."""

    value: float
    terms: dict[str, float]  # fleet, pads, task, reach (seconds), fleet and pads for `used`
    inspectors: int  # n_w: agents that may inspect
    used: int  # the number of inspectors u for which fleet and pads bound least
    caps: dict[str, int]  # k_t per task
    returns: int  # R: flights back to a pad between sorties, at least (for `used`)
    charge: float  # Q: battery to charge before the last images, at least (for `used`)


def _tree(root: list[float] | None, cost: Callable[[int, int], float], nodes: Sequence[int]) -> list[float]:
    """The edge weights of a minimum spanning tree of `nodes` + a root (root[k]: the root's
    edge to nodes[k]; None: no root, the tree of `nodes` alone); cost(i, j): the edge between
    waypoints i and j. Prim, O(len(nodes)^2)."""
    if not nodes:
        return []
    key = list(root) if root is not None else [0.0] + [math.inf] * (len(nodes) - 1)
    done = [False] * len(nodes)
    edges = []
    for _ in range(len(nodes)):
        k = min((x for x in range(len(nodes)) if not done[x]), key=key.__getitem__)
        done[k] = True
        edges.append(key[k])
        u = nodes[k]
        for x, v in enumerate(nodes):
            if not done[x]:
                c = cost(u, v)
                if c < key[x]:
                    key[x] = c
    return edges if root is not None else edges[1:]


def _rooted_at_least(tree_w: list[float], root: list[float]) -> list[float]:
    """least[d]: a lower bound of every spanning tree of the waypoints + root in which the root
    has d or more edges (d = 1..N; least[0] unused). With k root edges the rest is a forest of k
    trees, at least the waypoints' own tree less its k - 1 heaviest edges, and the k root edges
    are at least the k cheapest ones."""
    n = len(root)
    heavy, cheap = sorted(tree_w, reverse=True), sorted(root)
    g = [math.inf] * (n + 2)
    cut = near = 0.0
    whole = sum(tree_w)
    for k in range(1, n + 1):
        near += cheap[k - 1]
        if k >= 2:
            cut += heavy[k - 2]
        g[k] = whole - cut + near
    for k in range(n - 1, 0, -1):  # at least d root edges: the least over k >= d
        g[k] = min(g[k], g[k + 1])
    return g[: n + 1]


def inspector_cap(waypoints: int, agents: int, config: PlannerConfig) -> int:
    """The most inspectors a task of `waypoints` can have: one waypoint each at least, never more
    than `max_inspectors` (Code 4.7's 1/2/3 by size, raised for inspections longer than three
    batteries, are both within it)."""
    return max(1, min(agents, waypoints, config.max_inspectors))


def makespan_bound(snap: Snapshot) -> Bound:
    """BOUND_DOC's lower bound of the time the last waypoint of `snap` is imaged (from the
    replan). `snap`: inspection tasks only. Uses a copy of the energy model (its leg memo is
    its own: computing every pair would otherwise evict the planner's legs)."""
    cfg = snap.config
    if any(t.type is not TaskType.INSPECT for t in snap.tasks):
        raise ValueError("makespan_bound: inspection tasks only")
    base = replace(cfg.energy)
    ratio = min((max(0.05, a.drain_ratio) for a in snap.agents), default=1.0)
    model = base.scaled(ratio) if ratio < 1.0 else base  # the least drain any agent has
    pads = list(snap.world.charging_pads.values())
    roots: list[Vec3] = pads + [a.position for a in snap.agents]
    owner: list[int] = []
    wps: list[Vec3] = []
    for j, task in enumerate(snap.tasks):
        wps += task.waypoints
        owner += [j] * len(task.waypoints)
    n_wp, n = len(wps), len(snap.agents)
    if not n_wp:
        return Bound(0.0, {}, 0, 0, {}, 0, 0.0)
    if not n:
        return Bound(math.inf, {}, 0, 0, {}, 0, 0.0)
    # Every leg between waypoints once (the model is symmetric), time and energy.
    et = [[0.0] * n_wp for _ in range(n_wp)]
    ee = [[0.0] * n_wp for _ in range(n_wp)]
    for i in range(n_wp):
        for j in range(i + 1, n_wp):
            e, t = model.flight(wps[i], wps[j])
            et[i][j] = et[j][i] = t
            ee[i][j] = ee[j][i] = e
    legs = [[model.flight(p, w) for p in roots] for w in wps]
    root_t = [min(t for _, t in row) for row in legs]
    root_e = [min(e for e, _ in row) for row in legs]
    everyone = list(range(n_wp))
    tree_t = sum(_tree(root_t, lambda i, j: et[i][j], everyone))
    tree_e = sum(_tree(root_e, lambda i, j: ee[i][j], everyone))
    rooted = _rooted_at_least(_tree(None, lambda i, j: et[i][j], everyone), root_t)
    work = model.work_time
    images_t, images_e = n_wp * work, n_wp * model.hover(work)
    # Per task: its own tree, the other tasks' waypoints joining the root.
    caps: dict[str, int] = {}
    task_term = 0.0
    for j, task in enumerate(snap.tasks):
        mine = [i for i in everyone if owner[i] == j]
        others = [i for i in everyone if owner[i] != j]
        root = [min([root_t[i], *(et[o][i] for o in others)]) for i in mine]
        k = inspector_cap(len(mine), n, cfg)
        caps[task.id] = k
        task_term = max(task_term, (len(mine) * work + sum(_tree(root, lambda a, b: et[a][b], mine))) / k)
    n_w = min(n, sum(caps.values()), n_wp)
    if pads:
        back = [model.flight(w, p) for w in wps for p in pads]
        e_pad, d_pad = min(e for e, _ in back), min(t for _, t in back)
    else:
        e_pad = d_pad = math.inf
    drain = images_e + tree_e
    top = max([cfg.recharge_target, *(a.battery for a in snap.agents)])
    per_sortie = top - model.reserve - e_pad
    sorties = math.ceil(drain / per_sortie - 1e-9) if per_sortie > 0 else math.inf
    if sorties > n_wp:  # a sortie images one waypoint at least: no plan completes
        return Bound(math.inf, {"fleet": math.inf}, n_w, n_w, caps, 0, math.inf)
    carried = sorted((max(0.0, a.battery - model.reserve - e_pad) for a in snap.agents), reverse=True)
    rate = model.charge_per_s
    # The plan has some number u of inspectors; whichever it is, both terms hold for it.
    best: tuple[float, int, float, float, int, float] | None = None
    for u in range(1, n_w + 1):
        returns = max(0, int(sorties) - u)
        charge = max(0.0, drain + returns * e_pad - sum(carried[:u]))
        flown = max(tree_t, rooted[max(u, int(sorties))])  # u sorties at least start at the root
        fleet = (images_t + flown + returns * d_pad + charge / rate) / u
        pad_term = charge / (rate * min(len(pads), u)) if charge > 0 else 0.0
        if best is None or max(fleet, pad_term) < max(best[0], best[2]):
            best = (fleet, u, pad_term, charge, returns, flown)
    assert best is not None
    fleet, u, pad_term, charge, returns, _ = best
    starts = [a.position for a in snap.agents]
    reach = work + max(min(math.hypot(w[0] - s[0], w[1] - s[1]) for s in starts) for w in wps) / model.cruise_speed
    terms = {"fleet": fleet, "pads": pad_term, "task": task_term, "reach": reach}
    return Bound(max(terms.values()), terms, n_w, u, caps, returns, charge)


# -- measuring a plan -----------------------------------------------------------------------


@dataclass(frozen=True)
class Measured:
    makespan: float | None  # None: some waypoint is not imaged (a task pending or dropped)
    unserved: int  # tasks pending, dropped by the timeline, or not wholly covered
    partial: int  # of those: tasks planned in part, the rest left for a later plan (a warning says so)
    recharges: int
    problems: tuple[str, ...]  # what looks wrong in the plan against its own timeline
    left: tuple[str, ...]  # "task: what it waits for" for each task planned in part (the plan's warnings)
    ms: float  # plan() wall time
    idle: float | None = None  # share of the inspectors' time before the makespan after their own last image


def _pairs(p: Plan, aid: str) -> list[tuple[Assignment, PlannedStep]]:
    """An agent's queue entries with their timeline steps (the timeline: queue order)."""
    q, steps = p.queues[aid], p.steps_of(aid)
    if len(q) != len(steps):
        raise ValueError(f"{aid}: {len(q)} queue entries but {len(steps)} timeline steps")
    return list(zip(q, steps))


def timeline_problems(snap: Snapshot, p: Plan) -> list[str]:
    """What breaks the energy model, the battery rule or the pad rule in `p`'s own timeline
    (the rules makespan_bound assumes), or what an independent replay (evaluate) disagrees with."""
    cfg, out = snap.config, []
    pads = snap.world.charging_pads
    charging: dict[str, list[tuple[float, float, str]]] = {}
    for a in snap.agents:
        model = cfg.energy if a.drain_ratio == 1.0 else cfg.energy.scaled(max(0.05, a.drain_ratio))
        pos, level, free = a.position, a.battery, 0.0
        for entry, s in _pairs(p, a.id):
            where = f"{a.id} {s.task_id} at t={s.start:.1f}"
            if s.dropped:
                out.append(f"{where}: dropped ({s.dropped})")
                break
            if s.start < free - EPS:
                out.append(f"{where}: starts before the previous entry ends ({free:.1f})")
            if s.type is TaskType.RECHARGE:
                arrive = level - s.energy
                gain = max(0.0, s.battery_after - arrive)
                if arrive < -EPS:
                    out.append(f"{where}: reaches the pad with {arrive:.3f}")
                if s.battery_after > max(cfg.recharge_target, level) + EPS:
                    out.append(f"{where}: charged to {s.battery_after:.3f}, above the full level")
                fly_e, fly_t = model.flight(pos, pads[s.pad])
                if s.energy < fly_e - EPS or s.finish - s.start < fly_t + gain / model.charge_per_s - EPS:
                    out.append(f"{where}: flies to {s.pad} and charges {gain:.3f} in {s.finish - s.start:.1f} s "
                               f"draining {s.energy:.4f}, where the model says {fly_t:.1f} s + charge, {fly_e:.4f}")
                if s.end != pads[s.pad]:
                    out.append(f"{where}: ends at {s.end}, not on its pad {s.pad}")
                if s.finish - s.landed < gain / model.charge_per_s - EPS:
                    out.append(f"{where}: charges {gain:.3f} in {s.finish - s.landed:.1f} s, faster than the pad")
                if gain > 0:
                    charging.setdefault(s.pad, []).append((s.landed, s.finish, a.id))
            elif s.type is TaskType.INSPECT:
                est = estimate(model, entry, pos, snap.world, holding="", battery=level)
                if abs(est.energy - s.energy) > EPS or s.finish - s.start < est.duration - EPS:
                    out.append(f"{where}: {s.energy:.4f} in {s.finish - s.start:.1f} s where the model says "
                               f"{est.energy:.4f} in {est.duration:.1f} s")
                if abs(level - s.energy - s.battery_after) > EPS:
                    out.append(f"{where}: battery {level:.4f} - {s.energy:.4f} != {s.battery_after:.4f}")
                if s.end != (entry.waypoints or entry.task.waypoints)[-1]:
                    out.append(f"{where}: ends at {s.end}, not at its last waypoint")
                trip = min(model.flight(s.end, pad)[0] for pad in pads.values()) if pads else math.inf
                if s.battery_after - trip < model.reserve - EPS:
                    out.append(f"{where}: ends at {s.battery_after:.3f}, below the reserve after the flight to a pad")
            pos, level, free = s.end, s.battery_after, s.finish
    for pad, spans in charging.items():
        spans.sort()
        for (_, b0, x), (a1, _, y) in zip(spans, spans[1:]):
            if x != y and a1 < b0 - EPS:
                out.append(f"pad {pad}: {x} charges until t={b0:.1f}, {y} from t={a1:.1f}")
    pending = {t for t, _ in p.pending}
    bound_caps = {t.id: inspector_cap(len(t.waypoints), len(snap.agents), cfg) for t in snap.tasks}
    for t in snap.tasks:
        entries = [(aid, e) for aid, q in p.queues.items() for e in q if e.id == t.id]
        if t.id in pending or not entries:
            continue
        got, want = Counter(w for _, e in entries for w in e.waypoints), Counter(t.waypoints)
        if got - want:
            out.append(f"{t.id}: {sum((got - want).values())} waypoints planned twice or not the task's")
        if want - got and not any(tid == t.id for tid, _ in p.warnings):
            out.append(f"{t.id}: {sum((want - got).values())} waypoints in no entry, and no warning says why")
        if len({aid for aid, _ in entries}) > bound_caps[t.id]:
            out.append(f"{t.id}: {len({aid for aid, _ in entries})} inspectors, more than {bound_caps[t.id]}")
    again = evaluate(snap, p.queues)
    if any(s.dropped for s in again.timeline):
        out.append("evaluate() of its queues drops an entry")
    elif abs((_last_image(again) or 0.0) - (_last_image(p) or 0.0)) > EPS:
        out.append(f"evaluate() of its queues ends the inspections at {_last_image(again):.1f}, not {_last_image(p):.1f}")
    return out


def _last_image(p: Plan) -> float | None:
    served = [s.served for s in p.timeline if s.type is TaskType.INSPECT and not s.dropped]
    return max(served) if served else None


def measure(snap: Snapshot, policy: str = "default") -> tuple[Plan, Measured]:
    """Plan `snap` (timed, through gcs.planning.plan_snapshot) and read its makespan."""
    t0 = time.perf_counter()
    p = plan_snapshot(snap, policy)
    ms = (time.perf_counter() - t0) * 1e3
    dropped = {s.task_id for s in p.timeline if s.dropped and s.type is TaskType.INSPECT}
    unserved = {t for t, _ in p.pending} | dropped
    queued = {e.id for q in p.queues.values() for e in q}
    unserved |= {t.id for t in snap.tasks if t.id not in queued}
    partial = {t.id for t in snap.tasks if t.id in queued and t.id not in unserved
               and Counter(t.waypoints) - Counter(w for q in p.queues.values() for e in q if e.id == t.id
                                                  for w in e.waypoints)}
    unserved |= partial
    problems = timeline_problems(snap, p)
    makespan = None if unserved else _last_image(p)
    recharges = sum(1 for s in p.timeline if s.type is TaskType.RECHARGE)
    left = tuple(f"{tid} ({sum(len(e.waypoints) for q in p.queues.values() for e in q if e.id == tid)} of "
                 f"{len(next(t for t in snap.tasks if t.id == tid).waypoints)} waypoints planned): {note}"
                 for tid, note in p.warnings if tid in partial)
    last = [max((s.served for s in p.steps_of(a.id) if s.type is TaskType.INSPECT and not s.dropped), default=None)
            for a in snap.agents]
    busy = [x for x in last if x is not None]
    idle = 1 - sum(busy) / (len(busy) * makespan) if makespan and busy else None
    return p, Measured(makespan, len(unserved), len(partial), recharges, tuple(problems), left, ms, idle)


# -- replans part-way ------------------------------------------------------------------------


def _walk(model: EnergyModel, entry: Assignment, start: Vec3, t0: float) -> list[tuple[float, Vec3, float]]:
    """(time imaged, waypoint, drain so far) for each waypoint of an inspection entry flown
    from `start` at t0 (acw.energy.estimate's legs)."""
    out, here, clock, drained = [], start, t0, 0.0
    for w in entry.waypoints or entry.task.waypoints:
        e, dt = model.flight(here, w)
        clock += dt + model.work_time
        drained += e + model.hover(model.work_time)
        out.append((clock, w, drained))
        here = w
    return out


def image_times(snap: Snapshot, p: Plan) -> list[float]:
    """When each planned image is taken, sorted."""
    times = []
    for a in snap.agents:
        pos = a.position
        for entry, s in _pairs(p, a.id):
            if s.type is TaskType.INSPECT and not s.dropped:
                times += [t for t, _, _ in _walk(snap.config.energy, entry, pos, s.start)]
            pos = s.end
    return sorted(times)


def progressed(snap: Snapshot, p: Plan, at: float) -> Snapshot:
    """`snap` at time `at` of plan `p`, as the GCS would pass it to a replan: the waypoints
    imaged by then removed from their tasks (tasks done removed), each agent where the plan
    has it (at its last image, or on the pad it charges on) with the battery the plan gives it,
    holding its queue minus the entries finished."""
    model, rate = snap.config.energy, snap.config.energy.charge_per_s
    imaged: set[Vec3] = set()
    agents = []
    for a in snap.agents:
        pos, level = a.position, a.battery
        queue: list[Assignment] = []
        home, on_pad = a.home_pad, a.on_pad
        for entry, s in _pairs(p, a.id):
            if s.dropped or s.start >= at:
                queue.append(entry)
            elif s.finish <= at:
                if s.type is TaskType.INSPECT:
                    imaged.update(entry.waypoints)
                pos, level = s.end, s.battery_after
                on_pad = s.pad if s.type is TaskType.RECHARGE else ""
            elif s.type is TaskType.INSPECT:  # under way: at its last image (or where it started)
                queue.append(entry)
                drained = 0.0
                for t, w, d in _walk(model, entry, pos, s.start):
                    if t > at:
                        break
                    imaged.add(w)
                    pos, drained = w, d
                level -= drained
                on_pad = ""
            else:  # a recharge under way: on its pad (or over it), charging since it landed
                queue.append(entry)
                arrive = level - s.energy
                pos = snap.world.charging_pads[s.pad]
                level = min(s.battery_after, arrive + rate * max(0.0, at - s.landed))
                home, on_pad = s.pad, s.pad if at >= s.landed else ""
        agents.append(replace(a, position=pos, battery=round(level, 6), queue=tuple(queue), running=None,
                              home_pad=home, on_pad=on_pad))
    tasks = []
    for task in snap.tasks:
        left = tuple(w for w in task.waypoints if w not in imaged)
        if left:
            tasks.append(replace(task, waypoints=left))
    return replace(snap, agents=tuple(agents), tasks=tuple(tasks))


def replan_snapshot(seed: int, config: PlannerConfig, done: int) -> tuple[Snapshot, str]:
    """A snapshot of 10 agents with 500 waypoints left: an instance of 500 + `done` waypoints
    planned, then taken to the moment between its done-th and next image. If the plan images
    fewer than that (an inspection left pending), the 500-waypoint instance itself with the
    agents holding its plan. Returns the snapshot and how it was made."""
    inst = long_inspection(seed, config, agents=REPLAN_AGENTS, waypoints=REPLAN_LEFT + done)
    p = plan_snapshot(inst.snapshot, "default")
    times = image_times(inst.snapshot, p)
    if len(times) > done:
        at = (times[done - 1] + times[done]) / 2
        snap = progressed(inst.snapshot, p, at)
        left = sum(len(t.waypoints) for t in snap.tasks)
        if left == REPLAN_LEFT:
            return snap, f"seed {seed}: {inst.layout}, {len(inst.snapshot.world.charging_pads)} pads, t = {at:.0f} s"
    inst = long_inspection(seed, config, agents=REPLAN_AGENTS, waypoints=REPLAN_LEFT)
    p = plan_snapshot(inst.snapshot, "default")
    held = replace(inst.snapshot, agents=tuple(replace(a, queue=p.queues[a.id]) for a in inst.snapshot.agents))
    return held, f"seed {seed}: {inst.layout}, holding a plan that images {len(times)} of {REPLAN_LEFT + done}"


Timing = tuple[list[float], list[float], list[float], list[float], list[str]]


def time_replans(seed: int, config: PlannerConfig, count: int, repeats: int, log: Callable[[str], None]) -> Timing:
    """`count` part-way snapshots, each replanned once cold (its waypoint lists new to the
    planner's tour memo, as after every image in a run) then `repeats` times more. Wall ms of
    the cold and the repeated replans, thread CPU ms of all, the least CPU ms of each snapshot's
    replans (what the planner costs, the least disturbed by other jobs), how each was made."""
    rng = random.Random(seed)
    cold: list[float] = []
    warm: list[float] = []
    cpu: list[float] = []
    least: list[float] = []
    made: list[str] = []
    for k in range(count):
        snap, how = replan_snapshot(seed + k, config, rng.randint(20, 300))
        made.append(how)
        for r in range(1 + repeats):
            t0, c0 = time.perf_counter(), time.thread_time()
            plan_snapshot(snap, "default")
            (cold if r == 0 else warm).append((time.perf_counter() - t0) * 1e3)
            cpu.append((time.thread_time() - c0) * 1e3)
        least.append(min(cpu[-1 - repeats:]))
        log(f"replan {k + 1}/{count} ({how}): cold {cold[-1]:.1f} ms, repeated median "
            f"{statistics.median(warm[-repeats:]) if repeats else math.nan:.1f} ms")
    return cold, warm, cpu, least, made


# -- the benchmark -------------------------------------------------------------------------------


def variants(config: PlannerConfig) -> dict[str, PlannerConfig]:
    """The configs compared: shipped, fragmentation off, recharges to the full level."""
    return {"default": config, "fragment off": replace(config, fragment=False),
            "recharge full": replace(config, recharge_mode="full")}


@dataclass(frozen=True)
class Row:
    inst: LongInstance
    bound: Bound
    results: dict[str, Measured]


def _ratio(r: Row, name: str) -> float | None:
    m = r.results.get(name)
    return None if m is None or m.makespan is None else m.makespan / r.bound.value


@dataclass(frozen=True)
class Summary:
    """One planner config over every instance."""

    complete: int  # plans that image every waypoint
    of: int
    mean: float  # makespan / bound over the complete ones
    max: float
    max_seed: int | None
    unserved: int  # tasks, over every plan
    partial: int  # ... of them planned in part only
    recharges: float  # per plan
    ms_median: float
    ms_max: float
    problems: int
    idle: float  # mean idle share (Measured.idle) over the complete plans


def summary(rows: list[Row], name: str) -> Summary:
    mine = [r for r in rows if name in r.results]
    got = [(x, r) for r in mine if (x := _ratio(r, name)) is not None]
    ms = [r.results[name].ms for r in mine]
    worst = max(got, key=lambda g: g[0]) if got else None
    return Summary(
        len(got), len(mine), statistics.mean(x for x, _ in got) if got else math.nan,
        worst[0] if worst else math.nan, worst[1].inst.seed if worst else None,
        sum(r.results[name].unserved for r in mine), sum(r.results[name].partial for r in mine),
        statistics.mean(r.results[name].recharges for r in mine) if mine else math.nan,
        statistics.median(ms) if ms else math.nan, max(ms) if ms else math.nan,
        sum(len(r.results[name].problems) for r in mine),
        statistics.mean(x for r in mine if (x := r.results[name].idle) is not None) if got else math.nan)


def _f(x: float | None, spec: str = ".3f") -> str:
    return "–" if x is None or (isinstance(x, float) and math.isnan(x)) else format(x, spec)


def markdown(rows: list[Row], names: dict[str, PlannerConfig], timing: Timing, header: list[str],
             replans: tuple[int, int]) -> list[str]:
    lines = [SECTION, "", *header, ""]
    lines += [
        f"{len(rows)} instances from `benchmarks/planner_instances.py` (`long_inspection`, seeded): 3-10 agents",
        "(Inspection/Safety ACWs, batteries 0.5-1, on their pads or up to 4 m from one in the air), 50-500",
        "waypoints around a field of towers (2-4 faces × 2-4 levels 3 m apart) or on a lawnmower grid (4-6 m",
        "apart, one altitude), cut into ceil(agents/3) or one more inspections, 1-5 pads among the waypoints;",
        "the shipped planner config (`config/planner.yaml`) with `shared_pads: true`. *Makespan*: when the last waypoint is imaged,",
        "from the plan's timeline (only where every waypoint is; *complete* counts those plans). *Idle*: the",
        "share of the inspectors' time until the makespan that comes after their own last image (mean over",
        "the complete plans): uneven shares, which the bound does not count.",
        "",
        "| planner config | complete | tasks unserved (in part) | mean makespan / bound | max (seed) | idle | recharges / plan | plan() median, max ms | timeline problems |",
        "|---|---|---|---|---|---|---|---|---|",
    ]
    for name in names:
        s = summary(rows, name)
        lines.append(f"| {name} | {s.complete}/{s.of} | {s.unserved} ({s.partial}) | {_f(s.mean)} (goal ≤ {GOAL_RATIO:g}) | "
                     f"{_f(s.max)} ({s.max_seed}) | {_f(s.idle * 100, '.0f')} % | {_f(s.recharges, '.1f')} | {_f(s.ms_median, '.0f')}, "
                     f"{_f(s.ms_max, '.0f')} | {s.problems} |")
    cols = list(names)
    lines += ["", "Per instance (makespan / bound; – : not every waypoint imaged, unserved tasks in brackets, p: of",
              "them planned in part, the rest left for a later plan):", "",
              "| seed | layout | agents | waypoints | inspections | pads | bound s | binding term | "
              + " | ".join(cols) + " |", "|---|---|---|---|---|---|---|---|" + "---|" * len(cols)]
    for r in rows:
        snap = r.inst.snapshot
        term = max(r.bound.terms, key=r.bound.terms.__getitem__)
        cells = []
        for n in cols:
            m = r.results[n]
            cells.append(_f(_ratio(r, n)) if m.makespan is not None
                         else f"– ({m.unserved}{f', {m.partial} p' if m.partial else ''})")
        lines.append(f"| {r.inst.seed} | {r.inst.layout} | {len(snap.agents)} | {r.inst.waypoints} | {len(snap.tasks)} | "
                     f"{len(snap.world.charging_pads)} | {r.bound.value:.0f} | {term} | " + " | ".join(cells) + " |")
    problems = [(r.inst.seed, n, pr) for r in rows for n in cols for pr in r.results[n].problems]
    above = [(r.inst.seed, n) for r in rows for n in cols
             if (m := r.results[n]).makespan is not None and r.bound.value > m.makespan + EPS]
    lines += ["", "Checks: " + ("no plan breaks its own timeline" if not problems else
                                f"{len(problems)} problems in plans' own timelines (first 20):")]
    lines += [f"- seed {seed}, {n}: {pr}" for seed, n, pr in problems[:20]]
    left = [(r.inst, n, x) for r in rows for n in cols for x in r.results[n].left]
    if left:
        lines.append(f"- {len(left)} inspections planned in part, the rest left for a later plan (the plan's warning):")
        lines += [f"  - seed {i.seed} ({len(i.snapshot.agents)} agents, {len(i.snapshot.world.charging_pads)} pads), "
                  f"{n}: {x}" for i, n, x in left]
    lines += ["- the bound is below every makespan" if not above else
              "- **the bound exceeds the makespan** (the plan breaks a rule the bound assumes, or the bound is wrong): "
              + ", ".join(f"seed {seed} ({n})" for seed, n in above)]
    cold, warm, cpu, least, made = timing
    count, repeats = replans
    lines += [
        "", f"### Replan time, {REPLAN_AGENTS} agents × {REPLAN_LEFT} waypoints left (ms)", "",
        f"{count} snapshots (`replan_snapshot`): a {REPLAN_AGENTS}-agent instance of 500 + 20-300 waypoints planned,",
        "then taken to the moment its first 20-300 images are done: those waypoints removed from their",
        "tasks, each agent at its last image (or on the pad it charges on) with the plan's battery, holding",
        "its queue minus the finished entries. Each replanned once *cold* (its waypoint lists are new to the",
        f"planner's tour memo, as after every image in a run) and {repeats} times more; wall time around",
        "`gcs.planning.plan_snapshot` (the GCS's call: the garbage collector paused), and the thread's CPU time;",
        "*least CPU*: the least of each snapshot's replans, what the planner costs (other jobs on the machine",
        "inflate the wall-clock and even the CPU times: see the load average).",
        "",
        "| replans | samples | median | p99 | max | target |", "|---|---|---|---|---|---|",
        f"| cold | {len(cold)} | {_f(statistics.median(cold) if cold else None, '.1f')} | {_f(percentile(cold, 99), '.1f')} | "
        f"{_f(max(cold) if cold else None, '.1f')} | p99 < {REPLAN_TARGET_MS:g} |",
        f"| repeated | {len(warm)} | {_f(statistics.median(warm) if warm else None, '.1f')} | {_f(percentile(warm, 99), '.1f')} | "
        f"{_f(max(warm) if warm else None, '.1f')} | p99 < {REPLAN_TARGET_MS:g} |",
        f"| CPU, all | {len(cpu)} | {_f(statistics.median(cpu) if cpu else None, '.1f')} | {_f(percentile(cpu, 99), '.1f')} | "
        f"{_f(max(cpu) if cpu else None, '.1f')} | – |",
        f"| least CPU of each snapshot | {len(least)} | {_f(statistics.median(least) if least else None, '.1f')} | "
        f"{_f(percentile(least, 99), '.1f')} | {_f(max(least) if least else None, '.1f')} | – |",
        "", "Snapshots: " + "; ".join(made) + ".",
        "", "### The lower bound", "", BOUND_DOC.rstrip(), "",
    ]
    return lines


def write_section(path: Path, lines: list[str]) -> None:
    """Replace this benchmark's section of `path` (from SECTION to the next `## ` heading), or
    put it after the quality section of bench_planner's results (else at the end)."""
    old = path.read_text().splitlines() if path.exists() else []
    if SECTION in old:
        i = old.index(SECTION)
        j = next((k for k in range(i + 1, len(old)) if old[k].startswith("## ")), len(old))
        new = old[:i] + lines + old[j:]
    else:
        q = next((k for k, x in enumerate(old) if x.startswith("## Quality")), None)
        j = next((k for k in range(q + 1, len(old)) if old[k].startswith("## ")), len(old)) if q is not None else len(old)
        new = old[:j] + ([""] if j and old[j - 1].strip() else []) + lines + old[j:]
    path.write_text("\n".join(new).rstrip("\n") + "\n")
    print(f"wrote {path} (section {SECTION!r})")


def planner_revision() -> str:
    """The commit the planner was measured at, and whether its files differ from it (the
    planner changes fast: results name the code they measured)."""
    files = ["gcs/planner", "acw/energy.py", "acw/config.py", "config/planner.yaml"]
    try:
        head = subprocess.run(["git", "rev-parse", "--short", "HEAD"], cwd=paths.ROOT, capture_output=True,
                              text=True, check=True).stdout.strip()
        dirty = subprocess.run(["git", "status", "--porcelain", "--", *files], cwd=paths.ROOT, capture_output=True,
                               text=True, check=True).stdout.strip()
    except (OSError, subprocess.CalledProcessError):
        return "unknown (no git)"
    return f"{head}" + (" with uncommitted changes to the planner" if dirty else "")


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=(__doc__ or "").splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="6 instances and 4 replan snapshots (a smoke run)")
    ap.add_argument("--seed", type=int, default=1, help="instance i has seed SEED + i (default 1)")
    ap.add_argument("--instances", type=int, default=None, help="how many instances (default 30, --quick 6)")
    ap.add_argument("--replans", type=int, default=None, help="replan snapshots timed (default 40, --quick 4)")
    ap.add_argument("--out", type=Path, default=paths.ROOT / "docs" / "bench" / "planner.md")
    ap.add_argument("--no-write", action="store_true", help="print only")
    args = ap.parse_args(argv)
    n_inst = args.instances if args.instances is not None else (6 if args.quick else 30)
    n_replans = args.replans if args.replans is not None else (4 if args.quick else 40)
    repeats = 2 if args.quick else 5

    def log(msg: str) -> None:
        print(msg, file=sys.stderr, flush=True)

    # Pads shared in time (the capability measured here; the shipped default keeps them apart
    # until the companion checks a pad is free before it lands).
    config = replace(load_planner(), shared_pads=True)
    load_before, started = load_average(), utc_date()
    cmd = command("benchmarks.bench_long", argv)
    log(f"{cmd}: {n_inst} instances, {n_replans} replan snapshots; {machine()}")
    names = variants(config)
    revision = planner_revision()
    rows: list[Row] = []
    for i in range(n_inst):
        inst = long_inspection(args.seed + i, config)
        bound = makespan_bound(inst.snapshot)
        results = {name: measure(replace(inst.snapshot, config=cfg))[1] for name, cfg in names.items()}
        rows.append(Row(inst, bound, results))
        cells = ", ".join(f"{n} {_f(_ratio(rows[-1], n))}" + (f" [{m.unserved} unserved]" if m.unserved else "")
                          + (f" [{len(m.problems)} problems]" if m.problems else "") for n, m in results.items())
        log(f"{i + 1}/{n_inst} {inst.describe()}: bound {bound.value:.0f} s; makespan/bound {cells}")
    timing = time_replans(args.seed + 10_000, config, n_replans, repeats, log)
    for name in names:
        s = summary(rows, name)
        print(f"{name}: {s.complete}/{s.of} complete, {s.unserved} tasks unserved ({s.partial} planned in part), makespan/bound mean "
              f"{_f(s.mean)} max {_f(s.max)} (seed {s.max_seed}), idle {_f(s.idle * 100, '.0f')} %, "
              f"{s.problems} timeline problems")
    cold, warm, cpu, least, _ = timing
    print(f"replan {REPLAN_AGENTS}x{REPLAN_LEFT}: cold median {_f(statistics.median(cold) if cold else None, '.1f')} ms "
          f"p99 {_f(percentile(cold, 99), '.1f')} ms; repeated p99 {_f(percentile(warm, 99), '.1f')} ms; "
          f"CPU p99 {_f(percentile(cpu, 99), '.1f')} ms; least CPU per snapshot median "
          f"{_f(statistics.median(least) if least else None, '.1f')} max {_f(max(least) if least else None, '.1f')} ms "
          f"(target p99 < {REPLAN_TARGET_MS:g} ms)")
    print(f"machine: {machine(load_before)}; date {started}; command `{cmd}`; planner {revision}")
    if args.no_write:
        return 0
    header = [f"- date: {started}", f"- machine: {machine(load_before)}", f"- command: `{cmd}`",
              f"- planner: commit {revision}"]
    write_section(args.out, markdown(rows, names, timing, header, (n_replans, repeats)))
    return 0


if __name__ == "__main__":
    sys.exit(main())
