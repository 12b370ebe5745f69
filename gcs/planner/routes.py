"""Waypoint routes: ordering a route and splitting a waypoint list among inspectors.

Two splits, one per policy:
- `round_robin` (thesis §4.4): "assigns, in order, one WP from the list to each selected
  ACW until the list of WPs is exhausted"; each agent flies its share in list order.
- `balanced_split` (default policy, DESIGN §4): the longest route is short. The waypoints
  are chained into one short open tour, the tour is cut into contiguous pieces, and each
  piece goes to the agent (and in the direction) that finishes it earliest; the cuts are
  chosen so the latest finish is as early as possible.
"""

from __future__ import annotations

import itertools
import math
from typing import Sequence

from acw.energy import EnergyModel
from acw.geometry import Vec3


def dist(a: Vec3, b: Vec3) -> float:
    return math.dist(a, b)


def route_length(start: Vec3, points: Sequence[Vec3]) -> float:
    total, here = 0.0, start
    for p in points:
        total += math.dist(here, p)
        here = p
    return total


def round_robin(waypoints: Sequence[Vec3], k: int) -> list[tuple[Vec3, ...]]:
    """Thesis §4.4: waypoint i goes to agent i mod k, each share kept in list order."""
    k = max(1, k)
    return [tuple(waypoints[i::k]) for i in range(k)]


def order_route(start: Vec3, points: Sequence[Vec3], max_points_2opt: int = 60) -> tuple[Vec3, ...]:
    """A short open route from `start` through every point: nearest neighbour, then 2-opt.

    Deterministic: ties go to the earlier point in the list.
    """
    pts = list(points)
    if len(pts) <= 1:
        return tuple(pts)
    route: list[Vec3] = []
    here = start
    left = pts[:]
    while left:
        best = min(range(len(left)), key=lambda i: (math.dist(here, left[i]), i))
        here = left.pop(best)
        route.append(here)
    if len(route) <= max_points_2opt:
        route = _two_opt(start, route)
    return tuple(route)


def _two_opt(start: Vec3, route: list[Vec3], passes: int = 4) -> list[Vec3]:
    """Reverse segments while that shortens the open path start → route[0] → … → route[-1]."""
    path = [start] + route
    n = len(path)
    for _ in range(passes):
        improved = False
        for i in range(1, n - 1):
            a, b = path[i - 1], path[i]
            dab = math.dist(a, b)
            for j in range(i + 1, n):
                c = path[j]
                d = path[j + 1] if j + 1 < n else None
                before = dab + (math.dist(c, d) if d is not None else 0.0)
                after = math.dist(a, c) + (math.dist(b, d) if d is not None else 0.0)
                if after < before - 1e-9:
                    path[i : j + 1] = reversed(path[i : j + 1])
                    b = path[i]
                    dab = math.dist(a, b)
                    improved = True
        if not improved:
            break
    return path[1:]


def route_time(model: EnergyModel, start: Vec3, points: Sequence[Vec3]) -> float:
    """Flight plus one image per waypoint (DESIGN §5 InspectTree)."""
    t, here = 0.0, start
    for p in points:
        t += model.flight_time(here, p) + model.work_time
        here = p
    return t


def balanced_split(
    waypoints: Sequence[Vec3],
    starts: Sequence[tuple[Vec3, float]],
    model: EnergyModel,
    tour: Sequence[Vec3] | None = None,
) -> list[tuple[Vec3, ...]]:
    """One route per agent (same order as `starts` = (position, time free)), min-max finish.

    Every agent gets at least one waypoint when there are enough of them. `tour`: the
    waypoints already chained (`chain(waypoints)`), to reuse across agent sets.
    """
    k = len(starts)
    wps = list(waypoints)
    if k <= 1 or len(wps) <= 1:
        out = [order_route(starts[0][0], wps)] if starts else []
        return out + [()] * (k - len(out))
    k_eff = min(k, len(wps))
    tour = list(tour) if tour is not None else chain(wps)
    n = len(tour)
    # Prefix times along the tour: leg[i] = time from tour[i-1] to tour[i].
    prefix = [0.0] * n
    for i in range(1, n):
        prefix[i] = prefix[i - 1] + model.flight_time(tour[i - 1], tour[i]) + model.work_time

    reach = [[t0 + model.flight_time(pos, p) for p in tour] for pos, t0 in starts]
    work = model.work_time

    def piece(agent: int, i: int, j: int) -> tuple[float, bool]:
        """Finish time of `agent` flying tour[i..j]; True when flown backwards."""
        row = reach[agent]
        fwd, back = row[i], row[j]
        inner = prefix[j] - prefix[i] + work
        return ((back if back < fwd else fwd) + inner, back < fwd)

    best: tuple[float, float, list[tuple[int, int, int, bool]]] | None = None
    perms = list(itertools.permutations(range(k), k_eff))
    for cuts in _cut_candidates(n, k_eff):
        bounds = [0, *cuts, n]
        segs = [(bounds[s], bounds[s + 1] - 1) for s in range(k_eff)]
        table = [[piece(a, i, j) for (i, j) in segs] for a in range(k)]
        for agents in perms:
            worst = total = 0.0
            for s_, a in enumerate(agents):
                f = table[a][s_][0]
                total += f
                if f > worst:
                    worst = f
            if best is None or (worst, total) < best[:2]:
                best = (worst, total, [(a, *segs[s_], table[a][s_][1]) for s_, a in enumerate(agents)])
    assert best is not None
    out: list[tuple[Vec3, ...]] = [()] * k
    for a, i, j, rev in best[2]:
        seg = tour[i : j + 1]
        out[a] = tuple(seg[::-1] if rev else seg)  # the tour is already short: keep its order
    return out


def chain(waypoints: Sequence[Vec3]) -> list[Vec3]:
    """The waypoints as one short open tour from the first of the list (cut by balanced_split)."""
    wps = list(waypoints)
    if len(wps) <= 2:
        return wps
    return [wps[0], *order_route(wps[0], wps[1:])]


def _cut_candidates(n: int, k: int):
    """Cut positions splitting n tour points into k non-empty contiguous pieces."""
    if k == 1:
        yield ()
        return
    if k == 2:
        for c in range(1, n):
            yield (c,)
        return
    # k >= 3: every cut for short tours; near-equal thirds ± a window for long ones.
    if n <= 40 or k > 3:
        yield from itertools.combinations(range(1, n), k - 1)
        return
    w = 8
    a0, b0 = n // 3, 2 * n // 3
    for a in range(max(1, a0 - w), min(n - 1, a0 + w) + 1):
        for b in range(max(a + 1, b0 - w), min(n, b0 + w + 1)):
            if b < n:
                yield (a, b)
