"""Random planner snapshots for the planner benchmark and tests (seeded, reproducible).

Small instances use the bundled world; large fleets get a world with one charging pad per
vehicle (docs/design.md §4's "one pad per vehicle") laid out on a grid around the bundled pads.
"""

from __future__ import annotations

import random
from dataclasses import replace

from acw.config import PlannerConfig
from acw.tasks import AcwType, Task, TaskType
from acw.world import World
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
