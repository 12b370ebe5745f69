"""Waypoint routes: ordering a route and splitting a waypoint list among inspectors.

Two splits, one per policy:
- `round_robin` (thesis §4.4): "assigns, in order, one WP from the list to each selected
  ACW until the list of WPs is exhausted"; each agent flies its share in list order.
- `balanced_split` (default policy, docs/design.md §4): the longest route is short. The waypoints
  are chained into one short open tour, the tour is cut into contiguous pieces, and each
  piece goes to the agent (and in the direction) that finishes it earliest; the cuts are
  chosen so the latest finish is as early as possible.
"""

from __future__ import annotations

import functools
import itertools
import math
from collections.abc import Callable, Iterator, Sequence

import numpy as np

from acw.energy import EnergyModel
from acw.geometry import Vec3  # distances: acw.geometry.distance / path_length; the hot loops

# below call math.dist inline (the same arithmetic, one call less per pair)

# Tours of at least this many points get their flight-time rows vectorised (numpy): a row
# per new cursor was a tenth of a 10 x 500 replan, leg by leg.
VECTOR_ROWS = 32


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
    """Flight plus one image per waypoint (docs/design.md §5 InspectTree)."""
    t, here = 0.0, start
    for p in points:
        t += model.flight_time(here, p) + model.work_time
        here = p
    return t


class Tour:
    """An inspection's waypoints chained once (`chain`), with the flight times every split of
    it needs, computed once per plan() call: the searches split the same tour among many
    agent sets, and rank agents by their flight to it, from the same few positions."""

    def __init__(self, points: Sequence[Vec3], model: EnergyModel) -> None:
        self.points = list(points)
        self.forward, self.backward = tuple(self.points), tuple(reversed(self.points))
        self.model = model
        self._prefix: list[float] | None = None
        self._flights: dict[Vec3, list[float]] = {}
        self._flying: list[float] | None = None
        self._nearest: dict[Vec3, float] = {}
        self._legs: list[float] | None = None  # leg flight times, shortest first
        self._array: np.ndarray | None = None  # the points as an array, for rows (VECTOR_ROWS)

    def prefix(self) -> list[float]:
        """prefix[j] - prefix[i]: flying points[i..j] and imaging all but the first."""
        if self._prefix is None:
            pts, work = self.points, self.model.work_time
            self._prefix = prefix = [0.0] * len(pts)
            for i in range(1, len(pts)):
                prefix[i] = prefix[i - 1] + self.model.flight_time(pts[i - 1], pts[i]) + work
        return self._prefix

    def flights(self, pos: Vec3) -> list[float]:
        """Flight time from `pos` to every point, in tour order."""
        try:
            row = self._flights.get(pos)
        except TypeError:  # an unhashable position (a list): not memoised
            return [self.model.flight_time(pos, p) for p in self.points]
        if row is None:
            if len(self.points) >= VECTOR_ROWS:
                if self._array is None:
                    self._array = np.asarray(self.points, dtype=float)
                row = self.model.flight_time_row(pos, self._array)
            else:
                row = self.model.flight_times(pos, self.points)
            self._flights[pos] = row
        return row

    def nearest(self, pos: Vec3) -> float:
        """The least flight time from `pos` to a point of the tour."""
        got = self._nearest.get(pos)
        if got is None:
            got = self._nearest[pos] = min(self.flights(pos))
        return got

    def inner_flight(self, pieces: int) -> float:
        """The flight seconds of every leg but the pieces - 1 longest: at least what any cut of
        the tour into that many pieces flies inside them."""
        if self._legs is None:
            flying = self.flying()
            self._legs = sorted(b - a for a, b in zip(flying, flying[1:]))
        legs = self._legs
        return sum(legs[: max(0, len(legs) - (pieces - 1))])

    def flying(self) -> list[float]:
        """flying[j] - flying[i]: the flight seconds of points[i..j] (prefix() without the images;
        the searches' lower bounds count those apart)."""
        if self._flying is None:
            pts, flight_time = self.points, self.model.flight_time
            self._flying = flying = [0.0] * len(pts)
            for i in range(1, len(pts)):
                flying[i] = flying[i - 1] + flight_time(pts[i - 1], pts[i])
        return self._flying


def balanced_split(
    waypoints: Sequence[Vec3],
    starts: Sequence[tuple[Vec3, float]],
    model: EnergyModel,
    tour: Sequence[Vec3] | Tour | None = None,
) -> list[tuple[Vec3, ...]]:
    """One route per agent (same order as `starts` = (position, time free)), min-max finish.

    Every agent gets at least one waypoint when there are enough of them. `tour`: the
    waypoints already chained (`chain(waypoints)`), or a `Tour` of them with `model`, to
    reuse across agent sets.

    Short tours (few cut positions) are searched exhaustively for the least (latest, total)
    finish. Long ones would cost O(n^(k-1)) cuts per agent order, which made a 40-waypoint
    replan take a second: there a piece's finish only grows when the piece grows (flight
    times obey the triangle inequality), so for each first cut the best second cut sits where
    the middle piece's finish crosses the last one's, found by one pointer sweep (O(n) per
    agent order), then a bounded local search moves the cuts while that improves.
    """
    k = len(starts)
    wps = list(waypoints)
    if k <= 1 or len(wps) <= 1:
        out: list[tuple[Vec3, ...]] = [order_route(starts[0][0], wps)] if starts else []
        return out + [()] * (k - len(out))
    k_eff = min(k, len(wps))
    if not (isinstance(tour, Tour) and tour.model is model):
        # A Tour built for another model: reuse its chained points, not the Tour itself.
        pts = tour.points if isinstance(tour, Tour) else tour
        tour = Tour(chain(wps) if pts is None else pts, model)
    points = tour.points
    n = len(points)
    work = model.work_time
    # Prefix times along the tour: prefix[j] - prefix[i] = flying tour[i..j] and imaging all
    # but the first. fwd[a][i] + prefix[j] / back[a][j] - prefix[i]: agent a flying tour[i..j]
    # from tour[i] / from tour[j], less the first image.
    prefix = tour.prefix()
    reach = [[t0 + t for t in tour.flights(pos)] for pos, t0 in starts]
    fwd = [[r - p for r, p in zip(row, prefix)] for row in reach]
    back = [[r + p for r, p in zip(row, prefix)] for row in reach]

    def finish(agent: int, i: int, j: int) -> float:
        f, b = fwd[agent][i] + prefix[j], back[agent][j] - prefix[i]
        return (b if b < f else f) + work

    def score(agents: tuple[int, ...], bounds: tuple[int, ...]) -> tuple[float, float]:
        worst = total = 0.0
        for s_, a in enumerate(agents):
            f = finish(a, bounds[s_], bounds[s_ + 1] - 1)
            total += f
            if f > worst:
                worst = f
        return worst, total

    head = tail = None
    if k_eff == 2 or (k_eff == 3 and n <= EXHAUSTIVE_TOUR):
        # head[a][c] / tail[a][c]: agent a's finish for tour[:c] / tour[c:], computed once
        # for every agent order (each agent takes the first or last piece in several).
        ends = [_ends(fwd[a], back[a], prefix, work) for a in range(k)]
        head, tail = [h for h, _ in ends], [t for _, t in ends]
    best: tuple[float, float, tuple[int, ...], tuple[int, ...]] | None = None
    for agents in itertools.permutations(range(k), k_eff):
        got: tuple[float, float, tuple[int, ...]] | None
        if k_eff == 2:
            assert head is not None and tail is not None  # computed above for k_eff == 2
            got = _best2(head[agents[0]], tail[agents[1]], n)
        elif k_eff == 3 and n > EXHAUSTIVE_TOUR:
            got = _polish(_sweep3(agents, n, finish), agents, n, score)
        elif k_eff == 3:
            assert head is not None and tail is not None  # computed above for a short tour
            mid = agents[1]
            got = _every3(head[agents[0]], (fwd[mid], back[mid], prefix, work), tail[agents[2]], n,
                          best[:2] if best else None)
        elif n <= EXHAUSTIVE_TOUR:  # k > 3 on a short tour: every cut
            got = min(score(agents, b) + (b,) for b in ((0, *c, n) for c in _cut_candidates(n, k_eff)))
        else:  # k > 3 on a long tour (a long inspection): see _even_team
            got = None
        if got is not None and (best is None or got[:2] < best[:2]):
            best = (got[0], got[1], agents, got[2])
        if k_eff > 3 and n > EXHAUSTIVE_TOUR:
            team, bounds = _even_team(prefix, reach, k_eff)
            best = (*score(team, bounds), team, bounds)
            break
    assert best is not None
    _, _, agents, bounds = best
    out = [()] * k
    for s_, a in enumerate(agents):
        i, j = bounds[s_], bounds[s_ + 1] - 1
        seg = points[i : j + 1]
        rev = back[a][j] - prefix[i] < fwd[a][i] + prefix[j]
        out[a] = tuple(seg[::-1] if rev else seg)  # the tour is already short: keep its order
    return out


def _even_team(prefix: list[float], reach: list[list[float]], k: int) -> tuple[tuple[int, ...], tuple[int, ...]]:
    """Four or more inspectors on a long tour (a long inspection, cut around recharges
    anyway): pieces of equal work along the tour, given in tour order to the agents in the
    order of where they meet the tour first (the nearest point, by flight). Permutations of
    four or more agents cost k! orders of O(n) cuts each; on such tours the work of a piece
    is what decides its finish (its recharges grow with it), and equal pieces balance it."""
    n, total = len(prefix), prefix[-1]
    cuts = [0]
    for s_ in range(1, k):
        goal = total * s_ / k
        c = max(cuts[-1] + 1, min(n - (k - s_), _first_at_least(prefix, goal)))
        cuts.append(c)
    cuts.append(n)
    nearest = [min(range(n), key=lambda i: (row[i], i)) for row in reach]
    team = tuple(sorted(range(len(reach)), key=lambda a: (nearest[a], a))[:k])
    return team, tuple(cuts)


def _first_at_least(prefix: list[float], goal: float) -> int:
    lo, hi = 0, len(prefix) - 1
    while lo < hi:
        mid = (lo + hi) // 2
        if prefix[mid] < goal:
            lo = mid + 1
        else:
            hi = mid
    return lo


EXHAUSTIVE_TOUR = 12  # tours up to this long: every cut (C(11, 2) = 55 per agent order)
POLISH_MOVES = 64  # at most this many improving cut moves per agent order (a count, not a clock)


def _ends(fwd: list[float], back: list[float], prefix: list[float], work: float) -> tuple[list[float], list[float]]:
    """One agent's finish for every first piece tour[:c] and last piece tour[c:] (c = 1..n-1;
    index 0 unused): balanced_split's finish(agent, 0, c - 1) and finish(agent, c, n - 1),
    written out because the pair and trio searches need all of them."""
    n = len(prefix)
    head, tail = [0.0] * n, [0.0] * n
    f0, p0, b_last, p_last = fwd[0], prefix[0], back[n - 1], prefix[n - 1]
    for c in range(1, n):
        f, b = f0 + prefix[c - 1], back[c - 1] - p0
        head[c] = (b if b < f else f) + work
        f, b = fwd[c] + p_last, b_last - prefix[c]
        tail[c] = (b if b < f else f) + work
    return head, tail


def _best2(head: list[float], tail: list[float], n: int) -> tuple[float, float, tuple[int, ...]]:
    """Two pieces 0..c-1, c..n-1 (finishes head[c], tail[c]): every cut, O(n); the least
    (latest, total) finish, the first cut on ties."""
    best_w = best_t = math.inf
    cut = 0
    for c in range(1, n):
        f0, f1 = head[c], tail[c]
        w, t = (f0 if f0 > f1 else f1), f0 + f1
        if w < best_w or (w == best_w and t < best_t):
            best_w, best_t, cut = w, t, c
    assert cut
    return best_w, best_t, (0, cut, n)


def _every3(first: list[float], middle: tuple[list[float], list[float], list[float], float], last: list[float],
            n: int, bound: tuple[float, float] | None) -> tuple[float, float, tuple[int, ...]] | None:
    """Three pieces 0..a-1, a..b-1, b..n-1 of a short tour, every cut: the least (latest,
    total) finish below `bound` (the best of the agent orders tried before; None if none
    is), the first cut on ties. A cut whose first or last piece alone finishes after the
    best latest so far cannot beat it, so its middle piece is not computed (this runs for every
    3-inspector option the searches try). `middle`: the middle agent's (fwd, back, prefix,
    work) of balanced_split, whose finish(mid, a, b - 1) is written out below."""
    fwd, back, prefix, work = middle
    latest = bound[0] if bound is not None else math.inf
    best = bound
    cuts = None
    for a in range(1, n - 1):
        f0 = first[a]
        if f0 > latest:
            continue
        fa, pa = fwd[a], prefix[a]
        for b in range(a + 1, n):
            f2 = last[b]
            if f2 > latest:
                continue
            f, bk = fa + prefix[b - 1], back[b - 1] - pa
            f1 = (bk if bk < f else f) + work
            cand = (max(0.0, f0, f1, f2), f0 + f1 + f2)
            if best is None or cand < best:
                best, cuts, latest = cand, (0, a, b, n), cand[0]
    if cuts is None:
        return None
    assert best is not None
    return best[0], best[1], cuts


def _sweep3(
    agents: tuple[int, ...], n: int, finish: Callable[[int, int, int], float]
) -> tuple[float, float, tuple[int, ...]]:
    """Three pieces 0..a-1, a..b-1, b..n-1: for every a, the b where the middle piece's finish
    crosses the last one's (and the b just before). The crossing b never moves back as a
    grows (the middle piece shrinks), so one pointer serves every a: O(n)."""
    p0, p1, p2 = agents
    last = [finish(p2, b, n - 1) if b > 1 else 0.0 for b in range(n)]
    best = None
    b = 2
    for a in range(1, n - 1):
        f0 = finish(p0, 0, a - 1)
        b = max(b, a + 1)
        while b < n - 1 and finish(p1, a, b - 1) < last[b]:
            b += 1
        for bb in (b, b - 1) if b - 1 > a else (b,):
            f1, f2 = finish(p1, a, bb - 1), last[bb]
            worst = f0 if f0 > f1 else f1
            if f2 > worst:
                worst = f2
            cand = (worst, f0 + f1 + f2, (0, a, bb, n))
            if best is None or cand[:2] < best[:2]:
                best = cand
    assert best is not None
    return best


def _polish(
    best: tuple[float, float, tuple[int, ...]],
    agents: tuple[int, ...],
    n: int,
    score: Callable[[tuple[int, ...], tuple[int, ...]], tuple[float, float]],
) -> tuple[float, float, tuple[int, ...]]:
    """Move single cuts by one while (latest, total) improves, at most POLISH_MOVES times."""
    w, t, bounds = best
    for _ in range(POLISH_MOVES):
        improved = False
        for c in range(1, len(bounds) - 1):
            for d in (-1, 1):
                nb = list(bounds)
                nb[c] += d
                if not nb[c - 1] < nb[c] < nb[c + 1]:
                    continue
                cand = score(agents, tuple(nb))
                if cand < (w, t):
                    w, t, bounds, improved = cand[0], cand[1], tuple(nb), True
        if not improved:
            break
    return w, t, bounds


def chain(waypoints: Sequence[Vec3]) -> list[Vec3]:
    """The waypoints as one short open tour from the first of the list (cut by balanced_split)."""
    return list(_chain(tuple(tuple(w) for w in waypoints)))


@functools.lru_cache(maxsize=256)
def _chain(wps: tuple[Vec3, ...]) -> tuple[Vec3, ...]:
    """Memoised (a pure function of the list): every replan of a long inspection reuses its
    tour instead of redoing nearest neighbour and 2-opt (O(n^2) each)."""
    if len(wps) <= 2:
        return wps
    return (wps[0], *order_route(wps[0], wps[1:]))


def _cut_candidates(n: int, k: int) -> Iterator[tuple[int, ...]]:
    """Every way to cut n tour points into k non-empty contiguous pieces."""
    if k == 1:
        yield ()
        return
    yield from itertools.combinations(range(1, n), k - 1)
