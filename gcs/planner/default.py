"""Policy `default`: the thesis's hard rules, optimising the documented objective.

Same rules as Code 4.7 (capabilities, Deliver > Inspect > Monitor and first come first
served within a type, inside every queue), plus what the thesis left as future work:
- battery feasibility with the reserve, by the shared energy model: an entry is queued
  only if the agent can then still reach its own pad ("one pad per vehicle") with the
  reserve left; otherwise a Recharge entry (pad, config.recharge_target) goes before it;
- inspection waypoints split so the longest route is short, each route ordered
  (gcs.planner.routes.balanced_split); 1..(1/2/3 by waypoint count) inspectors, busy or not;
- monitoring slots assigned to minimise travel (gcs.planner.slots.best_slots), at most one
  monitoring task per agent (monitoring never ends, nothing after it would start);
- no churn: the previous choice (agents, waypoint subsets, slots) is kept unless another
  is better by more than a margin, so a replan after a task succeeds changes nothing.

Search: tasks in priority order, each given the choice with the least increase of the
objective (greedy insertion at the end of queues, which is exact for the time terms
because queues are in priority order); then, on small instances, coordinate descent over
every task's choice with a budget of rebuilds that shrinks with the instance's size
(deterministic counts, no clocks). Splits, slots and energy estimates are memoised within
one call: the searches retry the same entries from the same cursors many times. A trial whose
lower bound (gcs.planner.bounds) cannot change the choice is skipped; the previous choice is
tried first, so in a replan most trials are (see Builder.pick).
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Iterable
from dataclasses import dataclass
from enum import Enum
from typing import Final

from acw.geometry import Vec3, distance
from acw.tasks import Assignment, Task, TaskType, can_execute
from gcs.planner.bounds import Bounds, bound_key
from gcs.planner.model import AgentState, Snapshot
from gcs.planner.objective import ENERGY_WEIGHT, INTERRUPT_S, PENDING_S, WEIGHTS, objective
from gcs.planner.pads import replay
from gcs.planner.routes import Tour, balanced_split, chain
from gcs.planner.sim import (
    Context,
    Cursor,
    charge_first,
    recharge_task,
    retarget,
    start_cursor,
    step,
    step_fragmented,
)
from gcs.planner.slots import best_slots, slot_points
from gcs.planner.thesis import inspector_count

Choice = tuple[str, ...]  # the agents serving a task, in connection order
Trial = tuple[dict[str, Cursor], float]  # apply(): the new cursors and the objective's increase
Picked = tuple[Choice, Trial]  # pick(): the chosen option and its trial

KEEP_MARGIN_ABS = 1.0  # keep the previous choice if at most this much worse (objective units)
KEEP_MARGIN_REL = 0.02  # ... plus this fraction of the best (per task, and for the whole plan)
SMALL = 20  # coordinate descent only on instances with at most this many agent-task pairs
SEARCH_REBUILDS = 200  # ... and at most this many rebuilds (a count, not a clock: deterministic)
# ... and at most SEARCH_WORK / (agent-task pairs + waypoints) rebuilds: a rebuild and its
# replay cost about that much, so a long inspection gets fewer (a 40-waypoint one took 0.3-0.5 s
# with 200 rebuilds) while the small instances the quality benchmark measures keep 80 or more
# (their optimality figures are the same with 1500 as with 200 rebuilds).
SEARCH_WORK = 2000
POOL = 4  # greedy: exact trials of the best few agents by a cheap estimate
PROBES = 8  # ... of an inspection: the flight to the nearest of its first, last and 6 more waypoints
PAIR_BOUND_TOUR = 12  # tours up to this long: pairs bounded cut by cut (O(n) per agent), longer ones O(1)
CUT_NOTE = "part left for a later plan: no pad free before the battery would fall below the reserve"
KEEP_SLACK = 1e-6  # pick(): how clearly the kept choice must win when trials were skipped against it


class _Unsure(Enum):
    """The type of UNSURE (a one-member enum: a sentinel the type checker can tell apart)."""

    UNSURE = "unsure"


UNSURE: Final = _Unsure.UNSURE  # pick()'s scan by the kept choice could not decide: scan again without it


def keeps(kept: float, best: float, slack: float = 0.0) -> bool:
    """Whether the previous choice (objective increase `kept`) is kept against the best option
    (`best`): at most KEEP_MARGIN_ABS + KEEP_MARGIN_REL * |best| worse, less `slack`. Increasing
    in `best`, so a trial whose lower bound already keeps it cannot displace it (a bound of
    -inf, none, keeps nothing)."""
    if best == -math.inf:
        return False
    margin = KEEP_MARGIN_ABS + KEEP_MARGIN_REL * abs(best)
    return kept <= best + margin - slack


@dataclass
class Outcome:
    """One built plan: final cursors (queues and timeline), pending, notes, and the choice
    (agents) made for every served task."""

    cursors: dict[str, Cursor]
    pending: list[tuple[str, str]]
    notes: list[tuple[str, str]]
    choices: dict[str, Choice]


class Builder:
    """Builds default-policy queues; also drives benchmarks/exhaustive.py, so both search
    exactly the same space with the same split, slot and recharge rules."""

    def __init__(self, snap: Snapshot, ctx: Context) -> None:
        self.snap, self.ctx = snap, ctx
        self.agents: list[AgentState] = list(snap.agents)
        self.index = {a.id: i for i, a in enumerate(self.agents)}
        arrival = {t.id: i for i, t in enumerate(snap.tasks)}
        self.tasks: list[Task] = sorted(
            (t for t in snap.tasks if t.type is not TaskType.RECHARGE), key=lambda t: (-t.priority, arrival[t.id])
        )
        live = {t.id: t for t in snap.tasks}
        # What each agent had before: task id -> (agents, this agent's entry).
        self.prev: dict[str, dict[str, Assignment]] = {}
        for a in self.agents:
            for e in a.queue:
                if e.id in live and e.type is live[e.id].type:
                    had = self.prev.setdefault(e.id, {})
                    if a.id in had and e.type is TaskType.INSPECT:  # parts of one share, cut by recharges
                        e = Assignment(e.task, had[a.id].agents, had[a.id].waypoints + e.waypoints)
                    had[a.id] = e
        # Task id -> the agents that served it, in connection order (asked for every trial).
        self.prev_choices_: dict[str, Choice] = {
            tid: tuple(sorted(had, key=self.index.__getitem__)) for tid, had in self.prev.items()}
        # Task id -> whether the previous inspectors' shares are exactly its waypoints (see _entries).
        self.prev_covers: dict[str, bool] = {}
        self.stranded: set[str] = set()  # agents that cannot even reach a pad
        # Task type -> the agents whose type can execute it (checked for every trial).
        self.capable: dict[TaskType, frozenset[str]] = {
            tt: frozenset(a.id for a in self.agents if can_execute(a.type, tt)) for tt in TaskType}
        self.tours: dict[str, tuple[Tour, list[int] | None]] = {}  # inspect task id -> tour()
        self.battery_count: dict[str, int] = {}  # inspect task id -> batteries()
        # (task id, choice, each agent's start) -> entries: rebuilds (coordinate descent, the
        # no-churn plan) retry the same choice from the same cursors; a split costs O(n).
        self.shares: dict[tuple[object, ...], list[Assignment]] = {}
        # (task id, choice, waypoints, formation, slot) -> the entry: an Assignment costs ~2.5 us
        # to build and the searches make the same ones from many cursors (see entry()).
        self.made: dict[tuple[str, Choice, tuple[Vec3, ...], str, int], Assignment] = {}
        self.bounds = Bounds(ctx, snap.config.energy.work_time)  # pick()'s lower bounds
        self.rebuild_bounds: dict[tuple[object, ...], float] | None = None  # see improve()
        self.running: dict[str, Assignment] = {}
        for a in self.agents:
            run = a.running_entry()
            if run is not None and (run.type is TaskType.RECHARGE or (run.id in live and live[run.id].type is run.type)):
                self.running[a.id] = run

    # -- start ----------------------------------------------------------------------

    def start(self) -> dict[str, Cursor]:
        """Cursors at replan time. An agent whose companion says the battery is not enough
        starts with a recharge (its own pad, or the one it is already flying to)."""
        out = {}
        for a in self.agents:
            cur = start_cursor(a)
            run = self.running.get(a.id)
            if not a.battery_enough and a.id not in self.ctx.home_pads:
                self.stranded.add(a.id)  # no pad of its own to plan a recharge on
            elif not a.battery_enough:
                if run is not None and run.type is TaskType.RECHARGE:
                    task = run.task  # keep the recharge it is executing
                else:
                    task = recharge_task(1, self.ctx.home_pads[a.id], self.ctx.recharge_target)
                got = step(self.ctx, cur, Assignment(task, agents=(a.id,)))
                if got is None:  # cannot even reach its pad: plan nothing for it
                    self.stranded.add(a.id)
                else:
                    cur = got
            out[a.id] = cur
        return out

    # -- options ----------------------------------------------------------------------

    def able(self, task: Task, cursors: dict[str, Cursor]) -> list[str]:
        capable = self.capable[task.type]
        return [a.id for a in self.agents if a.id in capable and not cursors[a.id].monitoring and a.id not in self.stranded]

    def max_inspectors(self, task: Task, n_able: int) -> int:
        """Code 4.7's count (1, 2, 3 by waypoints); with fragmentation, an inspection of more
        batteries than that gets up to one inspector more than the batteries its tour takes
        (config caps it): a spare inspector shortens every part's trips."""
        cap = self.snap.config.max_inspectors
        by_count = inspector_count(len(task.waypoints), n_able, cap)
        if self.ctx.fragment and by_count >= 3:
            by_count = max(by_count, min(cap, n_able, self.batteries(task) + 1))
        return max(1, min(by_count, len(task.waypoints), n_able))

    def batteries(self, task: Task) -> int:
        """How many charges (full level less the reserve) flying the inspection's tour takes,
        without the flights to and from it: a low estimate, memoised per task."""
        got = self.battery_count.get(task.id)
        if got is None:
            model = self.snap.config.energy
            pts = self.tour(task)[0].points
            e = len(pts) * model.hover(model.work_time) + sum(model.flight(a, b)[0] for a, b in zip(pts, pts[1:]))
            usable = max(1e-6, self.ctx.recharge_target - model.reserve)
            got = self.battery_count[task.id] = max(1, math.ceil(e / usable))
        return got

    def all_options(self, task: Task, cursors: dict[str, Cursor]) -> list[Choice]:
        """Every choice (used by coordinate descent and the exhaustive solver)."""
        able = self.able(task, cursors)
        if not able:
            return []
        if task.type is TaskType.DELIVER:
            return [(a,) for a in able]
        if task.type is TaskType.INSPECT:
            kmax = self.max_inspectors(task, len(able))
            return [c for k in range(1, kmax + 1) for c in itertools.combinations(able, k)]
        k = min(task.number, len(able))
        return list(itertools.combinations(able, k))

    def greedy_options(self, task: Task, cursors: dict[str, Cursor]) -> tuple[list[Choice], list[Choice]]:
        """A few promising choices ranked by a cheap estimate (the previous one included),
        and spare ones to try only when none of those is feasible (battery)."""
        able = self.able(task, cursors)
        if not able:
            return [], []
        model = self.snap.config.energy
        if task.type is TaskType.DELIVER:
            tool = self.ctx.world.tool_position(task.tool)
            human = self.ctx.humans[task.human]

            def est(a: str) -> float:
                c = cursors[a]
                via = [human] if c.holding == task.tool else [tool, human]
                return c.time + model.flight_time(c.pos, via[0])

            ranked = sorted(able, key=lambda a: (est(a), self.index[a]))
            opts: list[Choice] = [(a,) for a in ranked[:POOL]]
            spare: list[Choice] = [(a,) for a in ranked[POOL:]]
        elif task.type is TaskType.INSPECT:
            tour, probes = self.tour(task)

            def est(a: str) -> float:  # the flight to the nearest probe (the splits reuse the flights)
                c = cursors[a]
                flights = tour.flights(c.pos)
                return c.time + (min(flights) if probes is None else min([flights[i] for i in probes]))

            # An inspection longer than a battery: the agents that can recharge (a pad of their own) first.
            padless = self.ctx.fragment and self.batteries(task) > 1
            ranked = sorted(able, key=lambda a: (padless and a not in self.ctx.home_pads, est(a), self.index[a]))
            kmax = self.max_inspectors(task, len(able))
            opts = [(a,) for a in ranked[: POOL - 1]]  # teams below add more
            for k in range(2, min(kmax, 3) + 1):  # teams from the best few: 3 pairs, 1 trio
                pool = ranked[: min(len(ranked), 3)]
                opts += list(itertools.combinations(pool, k))
            opts += [tuple(ranked[:k]) for k in range(4, kmax + 1)]  # a long inspection: the k best
            spare = [(a,) for a in ranked[POOL - 1 :]]
        else:
            human = self.ctx.humans[task.human]
            ranked = sorted(able, key=lambda a: (cursors[a].time + model.flight_time(cursors[a].pos, human), self.index[a]))
            k = min(task.number, len(ranked))
            opts = [tuple(ranked[:k])]
            if k < len(ranked):  # swap the last chosen for each of the next few
                opts += [tuple(ranked[: k - 1]) + (b,) for b in ranked[k : k + 2]]
            spare = [(a,) for a in ranked[k + 2 :]]  # one of them replaces one that cannot
        prev = self.prev_choice(task)
        if prev is not None and all(a in able for a in prev) and prev not in opts:
            opts.append(prev)
        # Once each (the previous choice is often one of the teams, in another order): trying a
        # choice twice changes nothing.
        return list(dict.fromkeys(map(self.in_order, opts))), list(map(self.in_order, spare))

    def in_order(self, choice: Choice) -> Choice:
        """`choice` in connection order (a single agent, the most common, as it is)."""
        if len(choice) == 1:
            return choice
        return tuple(sorted(choice, key=self.index.__getitem__))

    def prev_choice(self, task: Task) -> Choice | None:
        return self.prev_choices_.get(task.id)

    # -- applying a choice ---------------------------------------------------------------

    def entries(self, task: Task, choice: Choice, cursors: dict[str, Cursor]) -> list[Assignment]:
        """The queue entries of `choice`: waypoint subsets or slots, reusing the previous ones
        when the same agents serve the same task (no churn)."""
        key = (task.id, choice, *[(cursors[a].pos, cursors[a].time) for a in choice])
        got = self.shares.get(key)
        if got is None:
            got = self.shares[key] = self._entries(task, choice, cursors)
        return got

    def _entries(self, task: Task, choice: Choice, cursors: dict[str, Cursor]) -> list[Assignment]:
        prev = self.prev.get(task.id, {})
        same = choice == self.prev_choice(task)  # the same agents (choices are in connection order)
        if task.type is TaskType.DELIVER:
            return [self.entry(task, choice)]
        model = self.snap.config.energy
        if task.type is TaskType.INSPECT:
            if same and self.covers(task):
                shares = [prev[a].waypoints for a in choice]
            else:
                tour = self.tour(task)[0]
                if len(choice) == 1:  # the chained tour, entered from its nearer end
                    pos = cursors[choice[0]].pos
                    near = distance(pos, tour.points[0]) <= distance(pos, tour.points[-1])
                    shares = [tour.forward if near else tour.backward]
                else:
                    starts = [(cursors[a].pos, cursors[a].time) for a in choice]
                    shares = balanced_split(task.waypoints, starts, model, tour)
            return [self.entry(task, choice, waypoints=s) for s in shares]
        human = self.ctx.humans[task.human]
        formation, slots = slot_points(human, len(choice), task.distance)
        if same and sorted(prev[a].slot for a in choice) == list(range(len(choice))) and all(
            prev[a].formation == formation for a in choice
        ):
            picks = [prev[a].slot for a in choice]
        else:
            picks = best_slots([cursors[a].pos for a in choice], slots, model)
        return [self.entry(task, choice, formation=formation, slot=s) for s in picks]

    def covers(self, task: Task) -> bool:
        """Whether the previous inspectors' shares are exactly the task's waypoints (once per task:
        the waypoints may have been updated since)."""
        got = self.prev_covers.get(task.id)
        if got is None:
            prev = self.prev[task.id]
            got = self.prev_covers[task.id] = sorted(w for e in prev.values() for w in e.waypoints) == sorted(task.waypoints)
        return got

    def tour(self, task: Task) -> tuple[Tour, list[int] | None]:
        """The inspection's tour (its waypoints chained, once per plan() call) and the indices
        in it of the waypoints greedy_options ranks agents by: the first, the last and up to
        six others in list order (None: all of them, up to 8 waypoints)."""
        got = self.tours.get(task.id)
        if got is None:
            tour = Tour(chain(task.waypoints), self.snap.config.energy)
            wps = task.waypoints
            probes: list[int] | None = None
            if len(wps) > PROBES:
                where: dict[tuple[float, ...], int] = {p: i for i, p in reversed(list(enumerate(tour.points)))}
                probes = [where[tuple(w)] for w in (wps[0], wps[-1], *wps[1:-1][: PROBES - 2])]
            got = self.tours[task.id] = (tour, probes)
        return got

    def entry(self, task: Task, choice: Choice, waypoints: tuple[Vec3, ...] = (), formation: str = "", slot: int = 0) -> Assignment:
        """One Assignment object per distinct entry within a plan() call (entries are
        immutable, and the same object also lets the energy memo, keyed by its id, hit)."""
        key = (task.id, choice, waypoints, formation, slot)
        try:
            got = self.made.get(key)
        except TypeError:  # waypoints given as lists (a hand-made previous queue): no memo
            return Assignment(task, agents=choice, waypoints=waypoints, formation=formation, slot=slot)
        if got is None:  # (fields in order, positional: a fifth cheaper than by keyword)
            got = self.made[key] = Assignment(task, choice, waypoints, formation, slot)
        return got

    def apply(self, task: Task, choice: Choice, cursors: dict[str, Cursor]) -> tuple[dict[str, Cursor], float] | None:
        """New cursors and the objective's increase, or None if a chosen agent cannot."""
        capable = self.capable[task.type]
        for a in choice:
            if a not in capable or a in self.stranded or cursors[a].monitoring:
                return None  # monitoring never ends: nothing can follow it
        new: dict[str, Cursor] = {}
        served: list[float] = []
        energy = 0.0
        bonus = 0.0
        busy: dict[str, list[tuple[float, float]]] | None = None
        for aid, entry in zip(choice, self.entries(task, choice, cursors)):
            cur = cursors[aid]
            got = step(self.ctx, cur, entry)
            if got is None:  # a recharge first, or the route cut around recharges
                if busy is None:  # the pads the others' recharges hold, this team's included as planned
                    busy = self.pads_busy(cursors, choice)
                got = self.charged_step(task, choice, cur, entry, busy)
                if got is None:
                    # No pad free in time by the plan so far (the others' later needs are not
                    # known yet either): plan it as if the pads were free; the final joint replay
                    # books them, first come first served, and cuts what it cannot serve.
                    got = self.charged_step(task, choice, cur, entry, None)
                if got is not None:
                    _add_busy(busy, got, len(cur.entries))
            if got is None:
                return None
            new[aid] = got
            served.append(got.trace[-1][1])
            energy += got.energy - cur.energy
            run = self.running.get(aid)
            if run is not None and not cur.entries and run.id == task.id and run.type is task.type and got.entries[0].id == task.id:
                bonus -= WEIGHTS[run.type] * INTERRUPT_S
        w = WEIGHTS[task.type]
        if task.type is TaskType.MONITOR:
            n = max(1, task.number)
            term = w * (sum(served) + (n - len(served)) * PENDING_S) / n
        else:
            term = w * max(served)
        out = dict(cursors)
        out.update(new)
        return out, term + ENERGY_WEIGHT * 100.0 * energy + bonus

    def charged_step(self, task: Task, choice: Choice, cur: Cursor, entry: Assignment,
                     busy: dict[str, list[tuple[float, float]]] | None) -> Cursor | None:
        """`entry` after a recharge on the agent's pad, or (an inspection) cut around recharges;
        `busy`: the pads' bookings to charge around (None: the pads taken as free)."""
        charged = charge_first(self.ctx, cur, busy)
        got = step(self.ctx, charged, entry) if charged is not None else None
        if got is None and task.type is TaskType.INSPECT and self.ctx.fragment:
            got = self.fragmented(task, choice, cur, entry, busy)
        return got

    def pads_busy(self, cursors: dict[str, Cursor], choice: Choice) -> dict[str, list[tuple[float, float]]]:
        """Pad -> (from, to) of the recharges planned so far for the agents not in `choice`."""
        busy: dict[str, list[tuple[float, float]]] = {}
        for aid, c in cursors.items():
            if aid not in choice:
                _add_busy(busy, c, 0)
        return busy

    def fragmented(self, task: Task, choice: Choice, cur: Cursor, entry: Assignment,
                   busy: dict[str, list[tuple[float, float]]] | None = None) -> Cursor | None:
        """`entry`'s share cut around recharges (sim.step_fragmented), flown in the direction
        that is done sooner: the one that ends near the agent's own pad needs no last recharge
        far from it (and leaves no vehicle standing on a pad others need)."""
        def part(wps: tuple[Vec3, ...]) -> Assignment:
            return self.entry(task, choice, waypoints=wps)

        best = None
        for wps in (entry.waypoints, entry.waypoints[::-1]):
            got = step_fragmented(self.ctx, cur, part(wps), part, busy)
            if got is not None and (best is None or got.time < best.time):
                best = got
        return best

    # -- search ------------------------------------------------------------------------

    def build(self, forced: dict[str, Choice] | None = None) -> Outcome:
        """Greedy over tasks in priority order; `forced` choices are used when feasible."""
        forced = forced or {}
        cursors = self.start()
        pending: list[tuple[str, str]] = []
        notes: list[tuple[str, str]] = []
        choices: dict[str, Choice] = {}
        for task in self.tasks:
            best: Picked | None = None
            if task.id in forced:
                got = self.apply(task, forced[task.id], cursors)
                if got is not None:
                    best = (forced[task.id], got)
            if best is None:
                main, spare = self.greedy_options(task, cursors)
                best = self.pick(task, cursors, main)
                if best is None and spare:
                    best = self.pick_spare(task, cursors, main, spare)
            if best is None:
                pending.append((task.id, self.why_pending(task, cursors)))
                continue
            choice, (cursors, _) = best
            choices[task.id] = choice
            if task.type is TaskType.MONITOR and len(choice) < task.number:
                notes.append((task.id, f"{len(choice)} of {task.number} requested agents available"))
        final, cut = self.finish(cursors)
        queued = {e.id for c in final.values() for e in c.entries}
        for tid in cut:
            if tid in queued:  # some parts (waypoints, slots) kept
                notes.append((tid, CUT_NOTE))
            else:
                pending.append((tid, CUT_NOTE))
                choices.pop(tid, None)
        return Outcome(final, pending, notes, choices)

    def pick(self, task: Task, cursors: dict[str, Cursor], options: Iterable[Choice]) -> Picked | None:
        """The best option by the objective's increase, or the previous choice if it is at most
        a margin worse (no churn); None if no option is feasible.

        Why the previous choice is tried first: in a replan it is usually kept, and a trial whose
        lower bound is already too high to displace it (see keeps()) needs no apply(). That
        shortcut is exact: when a trial was skipped so and the kept choice does not win clearly,
        the plain scan decides (see _scan)."""
        options = list(options)
        prev = self.prev_choice(task)
        known: dict[Choice, Trial | None] = {}
        if prev is not None and prev in options:
            known[prev] = self.apply(task, prev, cursors)
            if known[prev] is not None:
                got = self._scan(task, cursors, options, prev, known, by_kept=True)
                if not isinstance(got, _Unsure):  # i.e. got is not UNSURE
                    return got
        got = self._scan(task, cursors, options, prev, known, by_kept=False)
        assert not isinstance(got, _Unsure)  # only a scan by the kept choice can be unsure
        return got

    def _scan(self, task: Task, cursors: dict[str, Cursor], options: list[Choice], prev: Choice | None,
              known: dict[Choice, Trial | None], by_kept: bool) -> Picked | _Unsure | None:
        """pick()'s scan of `options` in order (`known`: trials already made). A trial whose lower
        bound cannot beat the best so far changes nothing and is skipped. `by_kept`: also skip the
        trials that cannot displace the kept (previous) choice; if one was skipped and the kept
        choice wins by less than KEEP_SLACK, return UNSURE (the caller scans again without)."""
        best: Picked | None = None
        kept: Picked | None = None
        cut = False
        kept_val: float | None = None  # by_kept: the kept choice's increase
        if by_kept:
            kept_trial = known[prev] if prev is not None else None
            assert kept_trial is not None, "by_kept: pick() found the previous choice feasible"
            kept_val = kept_trial[1]
        for choice in options:
            if choice in known:
                got = known[choice]
            else:
                if best is not None or by_kept:
                    bound = self.lower_bound(task, choice, cursors)
                    if best is not None and bound >= best[1][1]:
                        continue  # it cannot replace the best so far: trying it would change nothing
                    if kept_val is not None and keeps(kept_val, bound):
                        cut = True
                        continue
                got = self.apply(task, choice, cursors)
            if got is None:
                continue
            if best is None or got[1] < best[1][1] - 1e-9:
                best = (choice, got)
            if choice == prev:
                kept = (choice, got)
        if best is not None and kept is not None:
            if cut:  # the skipped trials could only lower best[1][1] to where kept still wins
                return kept if keeps(kept[1][1], best[1][1], KEEP_SLACK) else UNSURE
            if keeps(kept[1][1], best[1][1]):
                return kept
        return best

    def lower_bound(self, task: Task, choice: Choice, cursors: dict[str, Cursor]) -> float:
        """No more than what apply() would return for `choice` (gcs.planner.bounds), lowered by
        far more than rounding could add; -inf for the previous choice (its agents reuse its
        entries, not the tour or the best slots), inf when it cannot be feasible."""
        if choice == self.prev_choice(task):
            return -math.inf
        memo = self.rebuild_bounds
        if memo is None:
            return self._lower_bound(task, choice, cursors)
        key = (task.id, choice, *[bound_key(cursors[a]) for a in choice])
        got = memo.get(key)
        if got is None:
            got = memo[key] = self._lower_bound(task, choice, cursors)
        return got

    def _lower_bound(self, task: Task, choice: Choice, cursors: dict[str, Cursor]) -> float:
        curs = [cursors[a] for a in choice]
        if task.type is TaskType.INSPECT and self.ctx.fragment:
            # Cut around recharges, any share is feasible and takes no less than flown in one
            # go (every detour to a pad is a longer way, every charge adds time): the bound
            # with a battery that never runs out.
            curs = [c._replace(battery=math.inf) for c in curs]
        if task.type is TaskType.INSPECT:
            tour = self.tour(task)[0]
            if len(choice) == 1:
                pos, pts = curs[0].pos, tour.points
                first = 0 if distance(pos, pts[0]) <= distance(pos, pts[-1]) else len(pts) - 1  # as _entries enters it
                bound = self.bounds.whole_tour(tour, curs[0], first)
            elif len(choice) == 2 and len(tour.points) <= PAIR_BOUND_TOUR:
                bound = self.bounds.pair(task, tour, *curs)
            else:
                bound = self.bounds.team(tour, curs)
        elif task.type is TaskType.DELIVER and len(choice) == 1:
            bound = self.bounds.deliver(self.delivery_stops(task, curs[0].holding), curs[0])
        elif task.type is TaskType.MONITOR:
            bound = self.bounds.monitor(task, curs)
        else:
            return -math.inf
        if bound == math.inf:
            return bound
        for aid in choice:  # a kept running task takes at most INTERRUPT_S off, per agent
            run = self.running.get(aid)
            if run is not None and run.id == task.id:
                bound -= WEIGHTS[run.type] * INTERRUPT_S
        return bound - 1e-9 * abs(bound) - 1e-6

    def delivery_stops(self, task: Task, holding: str) -> list[Vec3]:
        """Where acw.energy.estimate's delivery stops, holding `holding`: the foreign tool's
        station, the tool's station (unless held), the human."""
        stops: list[Vec3] = []
        if holding and holding != task.tool:
            stops.append(self.ctx.world.tool_position(holding))
        if holding != task.tool:
            stops.append(self.ctx.world.tool_position(task.tool))
        return stops + [self.ctx.humans[task.human]]

    def pick_spare(
        self, task: Task, cursors: dict[str, Cursor], main: list[Choice], spare: list[Choice]
    ) -> Picked | None:
        """The best options had no battery: try the others, one agent at a time."""
        if task.type is TaskType.MONITOR:
            # Replace chosen agents that cannot by spare ones, in rank order.
            chosen = list(main[0])
            ok = [a for a in chosen if self.apply(task, (a,), cursors) is not None]
            extra = [s[0] for s in spare if self.apply(task, s, cursors) is not None]
            k = len(chosen)
            pool = (ok + extra)[:k]
            if not pool:
                return None
            return self.pick(task, cursors, [tuple(sorted(pool, key=self.index.__getitem__))])
        for s in spare:
            got = self.pick(task, cursors, [s])
            if got is not None:
                return got
        return None

    def kept(self) -> Outcome | None:
        """The plan that keeps every previous choice still possible (new tasks greedily)."""
        prev = self.prev_choices()
        return self.build(prev) if prev else None

    def prev_choices(self) -> dict[str, Choice]:
        return {t.id: c for t in self.tasks if (c := self.prev_choice(t)) is not None}

    def why_pending(self, task: Task, cursors: dict[str, Cursor]) -> str:
        if not self.agents:
            return "no agent connected"
        capable = [a for a in self.agents if can_execute(a.type, task.type)]
        if not capable:
            return "no Physical-ACW connected (only they deliver tools)"
        if task.type is TaskType.MONITOR and all(cursors[a.id].monitoring for a in capable):
            return "every agent already monitors another task"
        return "no capable agent has battery enough, even after a recharge"

    def finish(self, cursors: dict[str, Cursor]) -> tuple[dict[str, Cursor], list[str]]:
        """The queues as sent: a leading recharge that no task follows dropped (an idle
        companion charges anyway; with shared pads, the recharge it is executing kept),
        recharge targets lowered to what follows (retarget), the
        recharges given the pads where they are charged soonest (gcs.planner.pads). A queue the
        joint replay cannot fly whole (a pad not free before the battery falls to the reserve)
        is cut before the entry it cannot: never sent an entry it would fly unsafely, its task
        waits for a later plan. Also the ids of the tasks so cut, in arrival order."""
        out = {}
        for aid, cur in cursors.items():
            agent = self.agents[self.index[aid]]
            if cur.entries and all(e.type is TaskType.RECHARGE for e in cur.entries):
                cur = start_cursor(agent)
            run = self.running.get(aid)
            if not cur.entries and self.ctx.shared_pads and run is not None and run.type is TaskType.RECHARGE:
                # With shared pads an idle companion rests at its parking station uncharged
                # (docs/companion.md, "Pads"), which may be far along a line: a recharge under
                # way is finished, not broken off (seen: a drone at 37 % sent from its pad to a
                # station 300 m away, landed short by the battery failsafe).
                cur = step(self.ctx, cur, run) or cur
            out[aid] = cur
        if not any(e.type is TaskType.RECHARGE for c in out.values() for e in c.entries):
            return out, []
        # Targets first (the shortest bookings), then the pads: a recharge moved to another pad
        # charges to the full level there (gcs.planner.pads). Lowered targets end the work no
        # later when no vehicle waits for a pad; when some do, a shorter charge can bring a
        # vehicle to a pad just after another has taken it: the full levels are booked too and
        # the better plan kept (the objective of the replay, a cut task as unserved).
        lowered = {aid: retarget(self.ctx, self.agents[self.index[aid]], c) for aid, c in out.items()}
        got, cut, value, waited = self._booked(lowered)
        if waited and any(lowered[a] is not out[a] for a in out):
            full = self._booked(out)
            if full[2] < value - 1e-9:
                got, cut = full[0], full[1]
        return got, cut

    def _booked(self, out: dict[str, Cursor]) -> tuple[dict[str, Cursor], list[str], float, bool]:
        """finish() for one set of queues: the pads chosen by the joint replay, each queue cut
        before the first entry the replay cannot fly; also the replay's objective (a cut task
        counted unserved) and whether any vehicle waits for a pad or is cut."""
        booked = replay(self.ctx, self.snap, {aid: c.entries for aid, c in out.items()}, choose=True)
        out = {aid: c._replace(entries=booked.queues[aid]) for aid, c in out.items()}
        queues = {aid: c.entries for aid, c in out.items()}
        flown = replay(self.ctx, self.snap, queues)
        first_drop: dict[str, int] = {}
        seen: dict[str, int] = {}  # a replay has one step per queue entry, in queue order
        for s in flown.steps:
            n = seen[s.agent] = seen.get(s.agent, -1) + 1
            if s.dropped and s.agent not in first_drop:
                first_drop[s.agent] = n
        cut: set[str] = set()
        for aid, n in first_drop.items():
            q = out[aid].entries
            cut.update(e.id for e in q[n:] if e.type is not TaskType.RECHARGE)
            kept = q[:n]
            while kept and kept[-1].type is TaskType.RECHARGE and len(kept) > 1:
                kept = kept[:-1]  # a recharge that nothing follows any more: idle, it charges anyway
            out[aid] = out[aid]._replace(entries=kept)
        value = objective(self.snap, queues, flown.steps)[0] + sum(
            WEIGHTS[t.type] * PENDING_S for t in self.tasks if t.id in cut)
        return out, [t.id for t in self.tasks if t.id in cut], value, bool(flown.waited or cut)

    def total(self, outcome: Outcome) -> float:
        """The plan's objective, a task cut by finish() counted as unserved (the replay sees
        only the parts kept)."""
        queues = {aid: c.entries for aid, c in outcome.cursors.items()}
        live = {t.id: t for t in self.tasks}
        cut = sum(WEIGHTS[live[t].type] * PENDING_S for t, note in outcome.notes if note == CUT_NOTE and t in live)
        return objective(self.snap, queues, replay(self.ctx, self.snap, queues).steps)[0] + cut

    def improve(self, outcome: Outcome, budget: int) -> Outcome:
        """Coordinate descent: try every choice of every task, keep strict improvements.
        Each distinct set of forced choices is built once (a rebuild is deterministic)."""
        pairs = len(self.tasks) * len(self.agents)
        # A long inspection's rebuilds cut its route around every recharge: it weighs its
        # waypoints once per battery it needs.
        size = pairs + sum(len(t.waypoints) * (self.batteries(t) if t.type is TaskType.INSPECT and self.ctx.fragment
                                              and len(t.waypoints) > 6 else 1) for t in self.tasks)
        rebuilds = min(budget, SEARCH_WORK // max(1, size)) if pairs <= SMALL else 0
        if rebuilds <= 0:
            return outcome
        best, best_val = outcome, self.total(outcome)
        # Rebuilds retry the same trials from cursors equal to earlier ones (other objects), and
        # a bound costs more than a memoised apply: memoise the bounds by cursor content.
        self.rebuild_bounds = {}
        tried: set[tuple[tuple[str, Choice], ...]] = set()
        improved = True
        while improved and rebuilds > 0:
            improved = False
            for task in self.tasks:
                cursors = self.start()
                for choice in self.all_options(task, cursors):
                    if rebuilds <= 0:
                        break
                    if best.choices.get(task.id) == choice:
                        continue
                    # Change this task's choice; keep the others, or (rollout) keep only
                    # the earlier ones and let the greedy redo the later ones.
                    earlier = {t.id: best.choices[t.id] for t in self.tasks[: self.tasks.index(task)] if t.id in best.choices}
                    for forced in ({**best.choices, task.id: choice}, {**earlier, task.id: choice}):
                        key = tuple(sorted(forced.items()))
                        if key in tried:  # the same forced choices build the same plan
                            continue
                        tried.add(key)
                        rebuilds -= 1
                        cand = self.build(forced)
                        val = self.total(cand)
                        if val < best_val - 1e-6:
                            best, best_val, improved = cand, val, True
                            break
        return best


def _add_busy(busy: dict[str, list[tuple[float, float]]], cur: Cursor, since: int) -> None:
    """Add the recharges of `cur`'s entries from index `since` on to `busy`."""
    for e, tr in zip(cur.entries[since:], cur.trace[since:]):
        if e.type is TaskType.RECHARGE:
            busy.setdefault(e.task.pad, []).append((tr[0], tr[2]))


def plan_default(
    snap: Snapshot, ctx: Context
) -> tuple[dict[str, Cursor], list[tuple[str, str]], list[tuple[str, str]]]:
    b = Builder(snap, ctx)
    if not snap.agents:
        return {}, [(t.id, "no agent connected") for t in snap.tasks], []
    out = b.build()
    out = b.improve(out, SEARCH_REBUILDS)
    prev = b.prev_choices()
    kept = None if all(out.choices.get(t) == c for t, c in prev.items()) else b.kept()
    if kept is not None and kept.choices != out.choices:
        # No churn: keep the previous choices unless the new plan is clearly better.
        fresh, old = b.total(out), b.total(kept)
        if old <= fresh + KEEP_MARGIN_ABS + KEEP_MARGIN_REL * abs(fresh):
            out = kept
    return out.cursors, out.pending, out.notes
