"""Lower bounds of a trial's objective increase, so the default policy's pick() can skip the
trials that cannot change its choice (gcs.planner.default.Builder.pick).

Why: a 5 x 10 replan tries ~45 choices and most lose by far, while each costs a waypoint split
and a few energy estimates (~30-50 us for a pair of inspectors); a bound costs a few
microseconds, from flight times the searches have computed anyway (routes.Tour).

Each bound is at most what Builder.apply returns for the choice. It relaxes the entry: any
tour point may come first, any formation slot; the earlier of flying straight or after a
recharge; the triangle inequality is never assumed (the layered flight scheme breaks it). The
battery only ever removes a way: straight (or after the recharge) is left out when even the
least drain that way (`flight_rate`) and the flight to the pad after it exceed what the reserve
leaves, as sim.step would refuse it. The caller lowers the result by far more than rounding
could add.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Sequence
from typing import NamedTuple

from acw.energy import EnergyModel
from acw.geometry import Vec3
from acw.tasks import Task, TaskType
from gcs.planner.objective import ENERGY_WEIGHT, PENDING_S, WEIGHTS
from gcs.planner.routes import Tour
from gcs.planner.sim import Context, Cursor, payload
from gcs.planner.slots import slot_points

SPARE_SLACK = 1e-7  # battery: a way is left out only when its least drain exceeds the spare by this


class Start(NamedTuple):
    """Where and when one agent can begin its next entry, and with how much battery to spare."""

    time: float  # the cursor's time
    home: Vec3 | None  # its home pad: where the check after an entry flies (None: the nearest)
    pad: bool  # whether a recharge at the home pad may come first (sim.charge_first)
    pad_delay: float  # flight to the pad and the charge there (acw.energy's recharge estimate)
    pad_drain: float  # ... and that flight's drain
    spare: float  # what one entry and the flight to the pad after it may drain (+ SPARE_SLACK)
    pad_spare: float  # ... after the recharge
    rate: float  # drain per second in the air (hovering, imaging) with the payload counted
    fly_rate: float  # ... per second of flight (flight_rate)


def flight_rate(model: EnergyModel, held: float) -> float:
    """A lower bound of the drain per second of any flight: a leg of t seconds is at least
    min(cruise, climb speed) x t metres long (straight or through a transit layer), so it drains
    at least per_metre x that, plus the hover rate, for t seconds."""
    return model.per_metre * min(model.cruise_speed, model.climb_speed) + model.hover(1.0, held)


def start_of(ctx: Context, cur: Cursor, held: float) -> Start:
    """`cur` as a Start, drains counted with `held` kg. A recharge comes first only if the agent
    has a pad, is below the recharge target, can reach the pad and its queue does not end with
    one (sim.step and sim.can_recharge's rules); after it the battery is at the target at least."""
    model = ctx.models[cur.agent]
    home = ctx.pad_at.get(cur.agent)
    pad, delay, drain, pad_spare = False, math.inf, math.inf, -math.inf
    if home is not None and cur.battery < ctx.recharge_target and not (
        cur.entries and cur.entries[-1].type is TaskType.RECHARGE
    ):
        drain, to_pad = model.flight(cur.pos, home, payload(ctx, cur.holding))
        if cur.battery - drain >= 0.0:
            pad = True
            delay = to_pad + model.charge_time(cur.battery - drain, ctx.recharge_target)
            pad_spare = max(cur.battery - drain, ctx.recharge_target) - model.reserve + SPARE_SLACK
    return Start(cur.time, home, pad, delay, drain, cur.battery - model.reserve + SPARE_SLACK, pad_spare,
                 model.hover(1.0, held), flight_rate(model, held))


Piece = tuple[float, float, float, float, float, float]  # see entry_bounds


def entry_bounds(s: Start, pieces: Iterable[Piece]) -> list[tuple[float, float]]:
    """(end, drain) lower bounds of entries, each given as (first, round, via, via_round, fly,
    still): its first flight takes at least `first` seconds from where the agent is (`round` with
    the flight from where it ends to the home pad, for the battery check), or `via` (`via_round`)
    from the pad after a recharge; then it flies `fly` seconds and hovers `still` (images,
    hand-overs, the monitoring horizon). inf, inf when the battery affords neither way.
    Many at once: an agent's pieces of a tour are ~15, and a call per piece cost more than them."""
    t0, rate, fly_rate, spare = s.time, s.rate, s.fly_rate, s.spare
    pad, pad_at, pad_drain, pad_spare = s.pad, s.time + s.pad_delay, s.pad_drain, s.pad_spare
    inf = math.inf
    out = []
    for first, round_, via, via_round, fly, still in pieces:
        end = drain = inf
        hover = rate * still
        if fly_rate * (round_ + fly) + hover <= spare:
            end, drain = t0 + first + fly + still, fly_rate * (first + fly) + hover
        if pad and fly_rate * (via_round + fly) + hover <= pad_spare:
            later = pad_at + via + fly + still
            more = pad_drain + fly_rate * (via + fly) + hover
            end, drain = (end if end < later else later), (drain if drain < more else more)
        out.append((end, drain))
    return out


def entry_bound(s: Start, first: float, round_: float, via: float, via_round: float, fly: float,
                still: float) -> tuple[float, float]:
    """entry_bounds of one entry."""
    return entry_bounds(s, ((first, round_, via, via_round, fly, still),))[0]


def bound_key(cur: Cursor) -> tuple[Vec3, float, float, str, bool]:
    """What a cursor's bounds depend on (Start's inputs)."""
    return (cur.pos, cur.time, cur.battery, cur.holding, bool(cur.entries) and cur.entries[-1].type is TaskType.RECHARGE)


class Bounds:
    """The bounds of one plan() call's trials. Per-agent numbers are memoised by cursor: the
    searches try every option of a task from the same cursor objects (kept in the memo, so an
    id is not reused while its entry exists)."""

    def __init__(self, ctx: Context, work_time: float) -> None:
        self.ctx, self.work = ctx, work_time
        self._starts: dict[tuple[int, bool], tuple[Cursor, Start]] = {}
        self._ends: dict[tuple[str, int], tuple[Cursor, tuple[list[tuple[float, float]], list[tuple[float, float]]]]] = {}

    def start(self, cur: Cursor, empty: bool = False) -> Start:
        """`cur` as a Start; `empty`: drains counted with nothing held (a delivery's)."""
        key = (id(cur), empty)
        got = self._starts.get(key)
        if got is None or got[0] is not cur:
            got = self._starts[key] = (cur, start_of(self.ctx, cur, 0.0 if empty else payload(self.ctx, cur.holding)))
        return got[1]

    def _home(self, tour: Tour, s: Start) -> list[float]:
        """Flight times between the home pad and every tour point (0 without a pad: the check
        after an entry then flies to the nearest pad, which may be right there)."""
        return tour.flights(s.home) if s.home is not None else [0.0] * len(tour.points)

    # -- inspections ---------------------------------------------------------------------

    def whole_tour(self, tour: Tour, cur: Cursor, first: int) -> float:
        """One inspector flying the whole tour from its point `first` (as _entries enters it)."""
        s = self.start(cur)
        home = self._home(tour, s)
        last = len(tour.points) - 1 - first
        there = tour.flights(cur.pos)[first]
        end, drain = entry_bound(s, there, there + home[last], home[first], home[first] + home[last],
                                 tour.flying()[-1], len(tour.points) * self.work)
        return WEIGHTS[TaskType.INSPECT] * end + ENERGY_WEIGHT * 100.0 * drain

    def pair(self, task: Task, tour: Tour, a: Cursor, b: Cursor) -> float:
        """Two inspectors: the tour cut once, either agent taking the first piece (balanced_split),
        each piece entered from either end; the least objective increase over every cut."""
        best = math.inf
        inspect, energy = WEIGHTS[TaskType.INSPECT], ENERGY_WEIGHT * 100.0
        for x, y in ((a, b), (b, a)):
            for (h, h_drain), (t, t_drain) in zip(self.ends(task, tour, x)[0], self.ends(task, tour, y)[1]):
                value = inspect * (h if h > t else t) + energy * (h_drain + t_drain)
                if value < best:
                    best = value
        return best

    def ends(self, task: Task, tour: Tour, cur: Cursor) -> tuple[list[tuple[float, float]], list[tuple[float, float]]]:
        """entry_bounds for the first pieces tour[:c] and the last tour[c:], c = 1..n-1 (in that
        order), each entered from either end; memoised: an agent is in two of the three pairs a
        pick() tries."""
        key = (task.id, id(cur))
        got = self._ends.get(key)
        if got is not None and got[0] is cur:
            return got[1]
        s = self.start(cur)
        there, home, flying, work = tour.flights(cur.pos), self._home(tour, s), tour.flying(), self.work
        n = len(there)
        t0, h0, tn, hn, fn = there[0], home[0], there[-1], home[-1], flying[-1]
        # tour[0..j] entered from 0 it ends at j, or the other way round; tour[c..n-1] likewise.
        heads = [(t0 if t0 < t else t, t0 + h if t0 + h < t + h0 else t + h0, h0 if h0 < h else h, h0 + h, f, (j + 1) * work)
                 for j, (t, h, f) in enumerate(zip(there[:-1], home[:-1], flying[:-1]))]
        tails = [(t if t < tn else tn, t + hn if t + hn < tn + h else tn + h, h if h < hn else hn, h + hn, fn - f, (n - c) * work)
                 for c, (t, h, f) in enumerate(zip(there[1:], home[1:], flying[1:]), 1)]
        out = (entry_bounds(s, heads), entry_bounds(s, tails))
        self._ends[key] = (cur, out)
        return out

    def team(self, tour: Tour, cursors: Sequence[Cursor]) -> float:
        """k inspectors splitting the tour into k contiguous pieces: each flies to a tour point
        and images at least one; together they fly every leg of the tour but the k - 1 cut ones
        (at most the k - 1 longest) and take every image. The last image is no earlier than the
        latest first image, nor than the mean of all last images."""
        k, work, n = len(cursors), self.work, len(tour.points)
        first_sum = drain = 0.0
        latest = -math.inf
        fly_rate = rate = math.inf
        for cur in cursors:
            s = self.start(cur)
            there, home = tour.nearest(cur.pos), tour.nearest(s.home) if s.home is not None else 0.0
            end, d = entry_bound(s, there, there + home, home, 2 * home, 0.0, work)
            first_sum += end - work
            latest = max(latest, end)
            drain += d
            fly_rate, rate = min(fly_rate, s.fly_rate), min(rate, s.rate)
        inner = tour.inner_flight(k)
        last = max(latest, (first_sum + inner + n * work) / k)
        drain += fly_rate * inner + rate * max(0, n - k) * work
        return WEIGHTS[TaskType.INSPECT] * last + ENERGY_WEIGHT * 100.0 * drain

    # -- deliveries and monitoring ---------------------------------------------------------

    def deliver(self, stops: Sequence[Vec3], cur: Cursor) -> float:
        """The companion's delivery route (`stops`, fixed by what the agent holds): only the first
        flight depends on where it starts; every stop takes work_time; drains counted empty-handed."""
        s = self.start(cur, empty=True)
        model = self.ctx.models[cur.agent]
        fly = sum(model.flight_time(p, q) for p, q in zip(stops, stops[1:]))
        back = model.flight_time(stops[-1], s.home) if s.home is not None else 0.0
        there = model.flight_time(cur.pos, stops[0])
        via = model.flight_time(s.home, stops[0]) if s.home is not None else math.inf
        end, drain = entry_bound(s, there, there + back, via, via + back, fly, len(stops) * self.work)
        return WEIGHTS[TaskType.DELIVER] * end + ENERGY_WEIGHT * 100.0 * drain

    def monitor(self, task: Task, cursors: Sequence[Cursor]) -> float:
        """Each chosen agent reaches one of the formation's slots (any: not the best_slots
        assignment) and budgets the monitoring horizon; empty slots count PENDING_S."""
        slots = slot_points(self.ctx.humans[task.human], len(cursors), task.distance)[1]
        n = max(1, task.number)
        served = drain = 0.0
        for cur in cursors:
            s = self.start(cur)
            model = self.ctx.models[cur.agent]
            there = [model.flight_time(cur.pos, p) for p in slots]
            home = [model.flight_time(s.home, p) for p in slots] if s.home is not None else [0.0] * len(slots)
            round_ = min([t + h for t, h in zip(there, home)])
            end, d = entry_bound(s, min(there), round_, min(home), 2 * min(home), 0.0, model.monitor_horizon)
            served += end - model.monitor_horizon
            drain += d
        return WEIGHTS[TaskType.MONITOR] * (served + (n - len(cursors)) * PENDING_S) / n + ENERGY_WEIGHT * 100.0 * drain
