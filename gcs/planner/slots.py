"""Which monitoring slot each chosen agent takes (thesis §3.1.2: the planner picks the
formation; docs/design.md §4: one slot per agent).

- `greedy_slots` (thesis policy): agents in their selection order each take the nearest
  free slot. Code 4.7 says nothing about slots; this is the plain reading.
- `best_slots` (default policy): the assignment with the least total flight time, exact
  (dynamic programming over subsets) up to 12 agents, greedy above.
"""

from __future__ import annotations

from collections.abc import Sequence

from acw.energy import EnergyModel
from acw.formations import formation_for, slot_position
from acw.geometry import Vec3


def slot_points(human: Vec3, count: int, distance: float) -> tuple[str, list[Vec3]]:
    name = formation_for(count)
    return name, [slot_position(human, name, count, i, distance) for i in range(count)]


def greedy_slots(starts: Sequence[Vec3], slots: Sequence[Vec3], model: EnergyModel) -> list[int]:
    free = list(range(len(slots)))
    out = []
    for s in starts:
        j = min(free, key=lambda i: (model.flight_time(s, slots[i]), i))
        free.remove(j)
        out.append(j)
    return out


def best_slots(starts: Sequence[Vec3], slots: Sequence[Vec3], model: EnergyModel) -> list[int]:
    n = len(starts)
    if n > 12:
        return greedy_slots(starts, slots, model)
    cost = [[model.flight_time(s, p) for p in slots] for s in starts]
    # dp[mask] = least total time giving agents 0..popcount(mask)-1 the slots in mask.
    inf = float("inf")
    size = 1 << len(slots)
    dp = [inf] * size
    choice = [-1] * size
    dp[0] = 0.0
    for mask in range(size):
        if dp[mask] == inf:
            continue
        a = bin(mask).count("1")
        if a >= n:
            continue
        for j in range(len(slots)):
            if not mask & (1 << j):
                m2 = mask | (1 << j)
                v = dp[mask] + cost[a][j]
                if v < dp[m2] - 1e-12:
                    dp[m2], choice[m2] = v, j
    best = min((m for m in range(size) if bin(m).count("1") == n), key=lambda m: (dp[m], m))
    out = [0] * n
    mask = best
    for a in range(n - 1, -1, -1):
        j = choice[mask]
        out[a] = j
        mask &= ~(1 << j)
    return out
