"""Random planner snapshots for the planner benchmarks and tests (seeded, reproducible).

Small instances use the bundled world; large fleets get a world with one charging pad per
vehicle (docs/design.md §4's "one pad per vehicle") laid out on a grid around the bundled pads.
Long inspections (`long_inspection`, benchmarks/bench_long.py) get a world of their own,
built in memory around the work.
"""

from __future__ import annotations

import math
import random
from dataclasses import dataclass, replace

from acw.config import PlannerConfig
from acw.geometry import GeoOrigin, Vec3
from acw.tasks import AcwType, Task, TaskType
from acw.world import Tower, World
from gcs.planner import AgentState, Snapshot

TYPES = [AcwType.PHYSICAL, AcwType.INSPECTION, AcwType.SAFETY]


def world_with_pads(world: World, n: int) -> World:
    """`world` with at least n charging pads (extra ones on a 5 m grid at y = -40..)."""
    pads = dict(world.charging_pads)
    i = 0
    while len(pads) < n:
        x, y = -50.0 + 5.0 * (i % 21), -50.0 + 5.0 * (i // 21)
        pads[f"pad_{i + 1}"] = (x, y, 0.0)
        i += 1
    return replace(world, charging_pads=pads)


def random_snapshot(rng: random.Random, world: World, n_agents: int, n_tasks: int,
                    config: PlannerConfig | None = None, *, max_wps: int = 5, spread: float = 20.0) -> Snapshot:
    config = config or PlannerConfig()
    if n_agents > len(world.charging_pads):
        world = world_with_pads(world, n_agents)
    pads = list(world.charging_pads)
    humans, tools = sorted(world.humans), sorted(world.tools)
    agents = []
    for i in range(n_agents):
        pad = pads[i]
        if rng.random() < 0.5:
            pos = world.charging_pads[pad]
        else:
            pos = (rng.uniform(-spread, spread), rng.uniform(-spread, spread), rng.uniform(0.0, 10.0))
        agents.append(AgentState(
            f"uav_{i + 1}", rng.choice(TYPES), pos, battery=round(rng.uniform(0.25, 1.0), 3),
            battery_enough=rng.random() > 0.1, home_pad=pad,
        ))
    tasks = []
    for j in range(n_tasks):
        kind = rng.choices([TaskType.DELIVER, TaskType.INSPECT, TaskType.MONITOR], [0.3, 0.4, 0.3])[0]
        tid = f"task_{j + 1}"
        if kind is TaskType.DELIVER:
            tasks.append(Task(tid, kind, tool=rng.choice(tools), human=rng.choice(humans)))
        elif kind is TaskType.INSPECT:
            wps = tuple((round(rng.uniform(-spread, spread), 1), round(rng.uniform(-spread, spread), 1),
                         round(rng.uniform(1.0, 10.0), 1)) for _ in range(rng.randint(1, max_wps)))
            tasks.append(Task(tid, kind, waypoints=wps))
        else:
            tasks.append(Task(tid, kind, human=rng.choice(humans), distance=round(rng.uniform(1.0, 4.0), 1),
                              number=rng.randint(1, 3)))
    return Snapshot(tuple(agents), tuple(tasks), world, config)


# -- long inspections (benchmarks/bench_long.py) ------------------------------------------
#
# Inspections longer than one battery: 3-10 Inspection/Safety ACWs, 50-500 waypoints around
# a field of towers or on a lawnmower grid, 1-5 charging pads among the waypoints, every
# agent on or near a pad. The world is built in memory, its bounds around the work.

LONG_TYPES = (AcwType.INSPECTION, AcwType.SAFETY)
LONG_LAYOUTS = ("towers", "grid")
LONG_ORIGIN = GeoOrigin(38.138728, -3.173825, 0.0)  # the bundled world's (config/world.yaml)


@dataclass(frozen=True)
class LongInstance:
    """One seeded long-inspection instance: its snapshot and how it was drawn."""

    seed: int
    layout: str  # "towers" | "grid"
    snapshot: Snapshot

    @property
    def waypoints(self) -> int:
        return sum(len(t.waypoints) for t in self.snapshot.tasks)

    def describe(self) -> str:
        s = self.snapshot
        return (f"seed {self.seed}: {self.layout}, {len(s.agents)} agents, {self.waypoints} waypoints in "
                f"{len(s.tasks)} inspections, {len(s.world.charging_pads)} pads")


def tower_field(rng: random.Random, n: int) -> tuple[list[Vec3], dict[str, Tower]]:
    """n waypoints around towers in rows (a serpentine line of towers, 15-20 m apart), each
    tower seen from 2-4 faces 3 m out, at levels 3 m apart from 4 m up. Levels are closer
    than faces, so a route by straight-line distance climbs a face before moving round."""
    faces = rng.choice((2, 3, 4))
    levels = rng.choice((2, 3, 4))
    per = faces * levels
    count = -(-n // per)
    spacing = rng.uniform(15.0, 20.0)
    per_row = max(1, math.ceil(math.sqrt(count)))
    turn = rng.uniform(0.0, math.pi / 4)  # the faces' orientation
    points: list[Vec3] = []
    towers: dict[str, Tower] = {}
    rows = -(-count // per_row)
    for k in range(count):
        row, col = divmod(k, per_row)
        col = col if row % 2 == 0 else per_row - 1 - col  # serpentine: the line goes on
        x = (col - (per_row - 1) / 2) * spacing + rng.uniform(-2.0, 2.0)
        y = (row - (rows - 1) / 2) * spacing + rng.uniform(-2.0, 2.0)
        towers[f"tower_{k + 1}"] = Tower(f"tower_{k + 1}", (round(x, 2), round(y, 2), 0.0), 4.0 + 3.0 * levels)
        for f in range(faces):
            a = turn + 2 * math.pi * f / faces
            fx, fy = x + 3.0 * math.cos(a), y + 3.0 * math.sin(a)
            column = [(round(fx, 2), round(fy, 2), 4.0 + 3.0 * lv) for lv in range(levels)]
            points += column if f % 2 == 0 else column[::-1]
    return points[:n], towers


def lawnmower_grid(rng: random.Random, n: int) -> list[Vec3]:
    """n waypoints in rows 4-6 m apart at one altitude (4-8 m), flown boustrophedon."""
    step = rng.uniform(4.0, 6.0)
    z = round(rng.uniform(4.0, 8.0), 1)
    cols = max(1, round(math.sqrt(n) * rng.uniform(0.8, 1.25)))
    rows = -(-n // cols)
    points = []
    for i in range(n):
        r, c = divmod(i, cols)
        c = c if r % 2 == 0 else cols - 1 - c
        points.append((round((c - (cols - 1) / 2) * step, 2), round((r - (rows - 1) / 2) * step, 2), z))
    return points


def pads_among(points: list[Vec3], m: int) -> dict[str, Vec3]:
    """m pads on the ground, one in the middle of each of m vertical strips of the work area."""
    xs, ys = [p[0] for p in points], [p[1] for p in points]
    x0, x1, yc = min(xs), max(xs), (min(ys) + max(ys)) / 2
    width = (x1 - x0) / m
    return {f"pad_{j + 1}": (round(x0 + width * (j + 0.5), 2), round(yc, 2), 0.0) for j in range(m)}


def long_inspection(seed: int, config: PlannerConfig | None = None, *, agents: int | None = None,
                    waypoints: int | None = None, pads: int | None = None, layout: str | None = None,
                    inspections: int | None = None) -> LongInstance:
    """A seeded long-inspection instance; each size not given is drawn (3-10 agents, 50-500
    waypoints, 1-5 pads, towers or grid). The waypoints are cut into contiguous inspections,
    enough of them that every agent can inspect even at 3 inspectors each (Code 4.7's count):
    ceil(agents / 3) or one more, of about equal size (within a quarter), each of at least 7 waypoints. Agent i starts on pad i (its
    home pad) or, beyond the pads, up to 4 m from pad i mod pads in the air (home pad: the
    planner's pick); batteries 0.5-1."""
    rng = random.Random(seed)
    n = agents if agents is not None else rng.randint(3, 10)
    count = waypoints if waypoints is not None else rng.randint(50, 500)
    m = pads if pads is not None else rng.randint(1, 5)
    layout = layout if layout is not None else rng.choice(LONG_LAYOUTS)
    if layout == "towers":
        points, towers = tower_field(rng, count)
    elif layout == "grid":
        points, towers = lawnmower_grid(rng, count), {}
    else:
        raise ValueError(f"unknown layout {layout!r} (choose from {', '.join(LONG_LAYOUTS)})")
    pad_at = pads_among(points, m)
    every = [*points, *pad_at.values()]
    lo: Vec3 = (math.floor(min(p[0] for p in every)) - 20.0, math.floor(min(p[1] for p in every)) - 20.0, 0.0)
    hi: Vec3 = (math.ceil(max(p[0] for p in every)) + 20.0, math.ceil(max(p[1] for p in every)) + 20.0,
                max(40.0, math.ceil(max(p[2] for p in every)) + 10.0))
    world = World(LONG_ORIGIN, lo, hi, pad_at, {}, {}, {}, {}, towers)
    k = inspections if inspections is not None else -(-n // 3) + rng.randint(0, 1)
    k = max(1, min(k, count // 7 or 1))
    cuts = _spread([round(count * (j + rng.uniform(-0.25, 0.25)) / k) for j in range(1, k)], count, 7)
    tasks = tuple(Task(f"inspect_{j + 1}", TaskType.INSPECT, waypoints=tuple(points[a:b]))
                  for j, (a, b) in enumerate(zip([0, *cuts], [*cuts, count])))
    names = list(pad_at)
    states = []
    for i in range(n):
        pad = names[i % m]
        px, py, _ = pad_at[pad]
        if i < m:
            pos, home = (px, py, 0.0), pad
        else:
            a, r = rng.uniform(0.0, 2 * math.pi), rng.uniform(1.5, 4.0)
            pos, home = (round(px + r * math.cos(a), 2), round(py + r * math.sin(a), 2), round(rng.uniform(0.0, 3.0), 2)), ""
        states.append(AgentState(f"uav_{i + 1}", rng.choice(LONG_TYPES), pos, battery=round(rng.uniform(0.5, 1.0), 3),
                                 home_pad=home, on_pad=home))  # on its pad, or in the air near one
    return LongInstance(seed, layout, Snapshot(tuple(states), tasks, world, config or PlannerConfig()))


def _spread(cuts: list[int], count: int, least: int) -> list[int]:
    """The cuts moved apart so every piece has at least `least` waypoints (count >= least * pieces)."""
    out: list[int] = []
    for j, c in enumerate(cuts):
        lo = (out[-1] if out else 0) + least
        hi = count - least * (len(cuts) - j)
        out.append(min(max(c, lo), hi))
    return out
