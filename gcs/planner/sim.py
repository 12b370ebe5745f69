"""Estimating queues: where each agent is, when, with how much battery (the timeline).

One `Cursor` per agent walks its queue entry by entry with the shared energy model
(acw.energy.estimate, the numbers the companion and the stub use too). Policies build
queues by trying entries on cursors; `evaluate` replays any finished set of queues, so
every policy's plan is judged by the same code (gcs.planner.objective).
"""

from __future__ import annotations

import functools
import math
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any, NamedTuple

from acw.energy import EnergyModel, Estimate, estimate
from acw.geometry import Vec3, squared_distance
from acw.tasks import Assignment, Task, TaskType
from acw.world import World
from gcs.planner.model import AgentState, PlannedStep, Snapshot

# One entry's timeline numbers, kept as a plain tuple while the searches try entries:
# (start, served, finish, battery after, energy drained, end position). `timeline` turns
# them into PlannedStep records for the plan returned only (a PlannedStep costs ~2 us, a tuple ~0.05 us,
# and a 5 x 10 replan tries ~130 entries to keep ~20).
Trace = tuple[float, float, float, float, float, Vec3]


class Cursor(NamedTuple):
    """An agent's state after the entries planned so far (immutable: trials are cheap;
    a named tuple because the searches build one per trial, ~4x faster than a dataclass)."""

    agent: str
    pos: Vec3
    time: float
    battery: float
    holding: str
    energy: float  # drained so far
    entries: tuple[Assignment, ...] = ()
    trace: tuple[Trace, ...] = ()  # one per entry, see Trace
    monitoring: bool = False  # a Monitor entry is queued: it never ends, nothing can follow


def timeline(cur: Cursor) -> list[PlannedStep]:
    """The PlannedStep records of `cur`'s entries, in queue order."""
    return [as_step(cur.agent, e, t) for e, t in zip(cur.entries, cur.trace)]


def as_step(agent: str, entry: Assignment, trace: Trace) -> PlannedStep:
    start, served, finish, level, drained, end = trace
    task = entry.task
    return PlannedStep(agent, task.id, task.type, start, served, finish, level, drained,  # positional: faster
                task.pad if task.type is TaskType.RECHARGE else "", "", end)


@dataclass(frozen=True)
class Context:
    """Per-replan constants shared by every trial."""

    world: World
    humans: dict[str, Vec3]
    models: dict[str, EnergyModel]  # per agent, scaled by its learned drain ratio
    home_pads: dict[str, str]  # the pad each agent's battery checks fly to (pads may be shared in time)
    recharge_target: float  # the full level a recharge charges to (see retarget for "needed")
    pad_at: dict[str, Vec3]  # home pad positions
    fragment: bool = True  # inspection routes may be cut around recharges (step_fragmented)
    recharge_mode: str = "full"  # "needed": retarget() lowers targets to what follows
    recharge_margin: float = 0.0
    standing: dict[str, str] = field(default_factory=dict)  # agent -> the pad it stands on at replan time
    # Pads a vehicle with nothing queued stands on (it likely stays): no part is planned to
    # end at them, unless they are the agent's own.
    idle_pads: frozenset[str] = frozenset()
    shared_pads: bool = False  # False: every recharge on the agent's own pad, pads never shared
    pad_wait: float = 0.0  # how far beside a pad a vehicle waits for it (m, PlannerConfig.pad_wait_distance)
    hop_height: float = 0.0  # the height a hop from beside a pad onto it climbs to (m above the pad)
    # Energy estimates memoised within one plan() call: (id(entry), agent, start, holding,
    # battery for recharges) -> (entry, estimate, the trip to the pad by pad check), and the
    # recharge entries add_recharge makes. Searches retry the same entry from the same
    # point many times (a long inspection costs one flight per waypoint); the memo holds the
    # entry, so its id cannot be reused by another object while the key exists.
    memo: dict[tuple[object, ...], Any] = field(default_factory=dict, compare=False, repr=False)


def make_context(snap: Snapshot) -> Context:
    base = snap.config.energy
    models = {a.id: (base if a.drain_ratio == 1.0 else base.scaled(max(0.05, a.drain_ratio))) for a in snap.agents}
    pads = home_pads(snap)
    at = {a: snap.world.charging_pads[p] for a, p in pads.items()}
    cfg = snap.config
    standing = {a.id: a.on_pad for a in snap.agents if a.on_pad in snap.world.charging_pads}
    idle = frozenset(a.on_pad for a in snap.agents if a.id in standing and not a.queue)
    return Context(snap.world, snap.human_positions(), models, pads, cfg.recharge_target, at, cfg.fragment,
                   cfg.recharge_mode, cfg.recharge_margin, standing, idle, cfg.shared_pads,
                   cfg.pad_wait_distance, cfg.flight.high if cfg.flight.enabled else cfg.thresholds.takeoff_altitude)


def home_pads(snap: Snapshot) -> dict[str, str]:
    """The pad each agent's battery checks count on: its own `home_pad` if nobody before it
    (connection order) claimed it, else the nearest pad nobody has; with more agents than pads
    the last ones share the nearest pad. Sharing is safe: a pad is booked in time, one vehicle
    at a time (gcs.planner.pads), and a recharge may be moved to another pad that is free
    sooner.
    """
    pads = snap.world.charging_pads
    out: dict[str, str] = {}
    for a in snap.agents:
        if a.home_pad in pads and a.home_pad not in out.values():
            out[a.id] = a.home_pad
    taken: set[str] = set(out.values())
    for a in snap.agents:
        if a.id in out or not pads or (len(taken) == len(pads) and not snap.config.shared_pads):
            continue  # pads not shared: the last agents get none, and no planned recharge
        free = [p for p in pads if p not in taken] or list(pads)
        name = min(free, key=lambda p: (squared_distance(a.position, pads[p]), p))
        taken.add(name)
        out[a.id] = name
    return out


def start_cursor(agent: AgentState) -> Cursor:
    return Cursor(agent.id, tuple(agent.position), 0.0, float(agent.battery), agent.holding, 0.0)  # type: ignore[arg-type]


@functools.lru_cache(maxsize=4096)
def recharge_task(index: int, pad: str, target: float) -> Task:
    """Recharge entries are numbered per queue (recharge_1, recharge_2, ...)."""
    return Task(f"recharge_{index}", TaskType.RECHARGE, pad=pad, target_level=target)


def payload(ctx: Context, holding: str) -> float:
    tool = ctx.world.tools.get(holding)
    return tool.mass if tool else 0.0


PadCheck = str | tuple[str, ...] | None  # see step()


def step(ctx: Context, cur: Cursor, entry: Assignment, *, pad_check: PadCheck = "home") -> Cursor | None:
    """Advance `cur` by one entry. None when the battery cannot do it safely.

    Safe (docs/design.md §4) = after the entry the agent still reaches a pad with the reserve left;
    a recharge only needs to reach its pad. `pad_check`: "home" (planning: the agent's own
    pad), "nearest" (judging any queue: the nearest pad), a tuple of pad names (the nearest
    of them: the companion's own pad and its next planned recharge's), None (no check).
    """
    task = entry.task
    charging = task.type is TaskType.RECHARGE
    key = (id(entry), cur.agent, cur.pos, cur.holding, cur.battery if charging else None)
    hit = ctx.memo.get(key)
    if hit is None:
        hit = ctx.memo[key] = _cost(ctx, cur, entry)
    est, auxes = hit[1], hit[2]
    model = ctx.models[cur.agent]
    aux = auxes.get(pad_check)
    if aux is None:
        aux = auxes[pad_check] = _aux(ctx, cur, est, task, model, pad_check)
    if charging:
        fly_e = aux
        drained = fly_e
        level = max(cur.battery - fly_e, cur.battery - est.energy)
        ok = cur.battery - fly_e >= 0.0
        served = cur.time + est.duration
    else:
        drained = est.energy
        level = cur.battery - est.energy
        ok = pad_check is None or level - aux >= model.reserve - 1e-12
        if task.type is TaskType.MONITOR:
            served = cur.time + est.duration - model.monitor_horizon
        else:
            served = cur.time + est.duration
    if pad_check is not None and not ok:
        return None
    finish = cur.time + est.duration
    return Cursor._make((  # _make: a third of the keyword-capable constructor's cost
        cur.agent, est.end, finish, level, est.holding, cur.energy + drained, cur.entries + (entry,),
        cur.trace + ((cur.time, served, finish, level, drained, est.end),),
        cur.monitoring or task.type is TaskType.MONITOR,
    ))


def _cost(ctx: Context, cur: Cursor, entry: Assignment) -> tuple[Assignment, Estimate, dict[PadCheck, float]]:
    """(entry, its estimate from `cur`, the _aux numbers by pad check so far), memoised by step():
    one memo entry serves every pad check, so a replay ("nearest") reuses the estimates the
    search ("home") made. The entry is kept so its id cannot be reused while the key exists."""
    est = estimate(ctx.models[cur.agent], entry, cur.pos, ctx.world, holding=cur.holding,
                   battery=cur.battery, humans=ctx.humans)
    return entry, est, {}


def _aux(ctx: Context, cur: Cursor, est: Estimate, task: Task, model: EnergyModel, pad_check: PadCheck) -> float:
    """What step() needs besides the estimate, memoised with it: a recharge's flight to its
    pad, or the trip from the entry's end to the pad the check uses (0 without a check)."""
    if task.type is TaskType.RECHARGE:
        return model.flight(cur.pos, ctx.world.charging_pads[task.pad], payload(ctx, cur.holding))[0]
    if pad_check is None:
        return 0.0
    if pad_check == "home" and cur.agent in ctx.pad_at:
        pad = ctx.pad_at[cur.agent]
    elif isinstance(pad_check, tuple):
        pad = min((ctx.world.charging_pads[p] for p in pad_check), key=lambda p: squared_distance(est.end, p))
    else:
        pad = min(ctx.world.charging_pads.values(), key=lambda p: squared_distance(est.end, p))
    return model.flight(est.end, pad, payload(ctx, est.holding))[0]


def can_recharge(ctx: Context, cur: Cursor) -> bool:
    """Whether a recharge may come next: the agent has a pad, is below the full level, and
    its queue does not already end with one."""
    return cur.agent in ctx.home_pads and cur.battery < ctx.recharge_target and not (
        cur.entries and cur.entries[-1].type is TaskType.RECHARGE)


def add_recharge(ctx: Context, cur: Cursor, pad: str = "") -> Cursor | None:
    """`cur` after a Recharge (full level) at `pad` (default: its own); None if it may not or
    cannot reach it."""
    if not can_recharge(ctx, cur):
        return None
    pad = pad or ctx.home_pads[cur.agent]
    n = sum(1 for e in cur.entries if e.type is TaskType.RECHARGE) + 1
    taken = {e.id for e in cur.entries}
    while f"recharge_{n}" in taken:
        n += 1
    rc = ctx.memo.get(("recharge", cur.agent, n, pad))  # one object per plan() call: memo hits
    if rc is None:
        rc = Assignment(recharge_task(n, pad, ctx.recharge_target), agents=(cur.agent,))
        ctx.memo[("recharge", cur.agent, n, pad)] = rc
    return step(ctx, cur, rc)


def nearest_pad(ctx: Context, pos: Vec3, agent: str = "") -> str:
    """The pad nearest `pos`, leaving out those an idle vehicle stands on (but `agent`'s own)."""
    own = ctx.home_pads.get(agent)
    if not ctx.shared_pads and own is not None:
        return own  # pads not shared: its own, wherever it is
    key = ("nearest_pad", pos, own)  # memoised: a long route asks for every waypoint, many times
    got = ctx.memo.get(key)
    if got is None:
        pads = ctx.world.charging_pads
        names = [p for p in pads if p not in ctx.idle_pads or p == own] or list(pads)
        got = ctx.memo[key] = min(names, key=lambda p: (squared_distance(pos, pads[p]), p))
    return got


Busy = Mapping[str, Sequence[tuple[float, float]]]  # pad -> (from, to) of other vehicles' recharges on it


def step_fragmented(ctx: Context, cur: Cursor, entry: Assignment,
                    piece: Callable[[tuple[Vec3, ...]], Assignment], busy: Busy | None = None) -> Cursor | None:
    """An inspection share one battery cannot fly: its route cut around recharges. Each part
    is the longest run of the route, in its order, that the battery allows with the flight to
    the pad nearest its end and the reserve kept; a Recharge on that pad follows it, and the
    next part starts from there. The last part must leave the flight to the agent's own pad
    (what the companion counts on when no recharge follows); when it cannot, a Recharge on
    the pad nearest its end closes the share. `piece(waypoints)` makes a part's entry. None
    when no waypoint fits even a charged battery (or the agent cannot recharge).

    `busy`: the other vehicles' recharges planned so far. A part's recharge goes to the
    nearest pad free when it arrives (another one within the reserve), else waits at the
    nearest until it is free, if the battery allows the hover (the final joint replay,
    gcs.planner.pads, books them all again, first come first served).

    Why the longest runs: the route's order is kept (it is already short), so every cut adds
    one trip to a pad and back; fewer, longer parts add the fewest trips and charge the same
    energy in all. Why the nearest pad: along a power line the inspectors move away from
    their own pads, and a pad along the way keeps the trips short (the pads are booked in
    time, gcs.planner.pads)."""
    wps = tuple(entry.waypoints or entry.task.waypoints)
    if cur.agent not in ctx.home_pads or not wps or not ctx.world.charging_pads:
        return None
    c, i = cur, 0
    while i < len(wps):
        j = _longest_run(ctx, c, wps, i)
        if j == i:  # not even the next waypoint: charge first (once)
            charged = _charge_between(ctx, c, busy)
            if charged is None:
                return None
            c = charged
            continue
        part = piece(wps[i:j])
        if j == len(wps):
            done = step(ctx, c, part)  # the last part: its own pad within reach
            if done is not None:
                return done
        got = step(ctx, c, part, pad_check=(nearest_pad(ctx, wps[j - 1], c.agent),))
        if got is None:
            return None
        c, i = got, j
        charged = _charge_between(ctx, c, busy)
        if charged is None:
            return None
        c = charged
    return c


def _charge_between(ctx: Context, cur: Cursor, busy: Busy | None) -> Cursor | None:
    """A recharge between two parts: see step_fragmented."""
    pads = ctx.world.charging_pads
    names = sorted((p for p in pads if p not in ctx.idle_pads or p == ctx.home_pads.get(cur.agent)),
                   key=lambda p: (squared_distance(cur.pos, pads[p]), p))
    near = nearest_pad(ctx, cur.pos, cur.agent)
    return charge_at(ctx, cur, busy, [near] + ([p for p in names if p != near] if ctx.shared_pads else []))


def charge_first(ctx: Context, cur: Cursor, busy: Busy | None) -> Cursor | None:
    """A recharge on the agent's own pad before an entry its battery cannot do, around the pad's
    bookings (it waits over the pad while another vehicle charges)."""
    return charge_at(ctx, cur, busy, [ctx.home_pads[cur.agent]]) if cur.agent in ctx.home_pads else None


def charge_at(ctx: Context, cur: Cursor, busy: Busy | None, names: Sequence[str]) -> Cursor | None:
    """`cur` after a recharge on one of `names`: the first while it is free when the vehicle
    arrives, else the one where the charge ends soonest, waiting over it until it is free, among
    those reached with the reserve left after the wait; None when none is (or it may not
    recharge)."""
    first = names[0]
    if not busy or not can_recharge(ctx, cur):
        return add_recharge(ctx, cur, first)
    model = ctx.models[cur.agent]
    pads = ctx.world.charging_pads
    held = payload(ctx, cur.holding)
    best: tuple[float, str, float, float] | None = None  # (charged at, pad, wait, what it drains)
    for name in names:
        drain, flight = model.flight(cur.pos, pads[name], held)
        level = cur.battery - drain
        arrival = free = cur.time + flight
        for a, b in sorted(busy.get(name, ())):  # the first gap the whole charge fits in
            if a < free + model.charge_time(level, ctx.recharge_target) and b > free:
                free = b
        wait = free - arrival
        if wait == 0.0 and name == first:
            return add_recharge(ctx, cur, first)  # reaching it is enough: the entry before kept the reserve
        if level < (0.0 if name == first else model.reserve - 1e-9):
            continue
        waits = pad_wait(ctx, cur.agent, name, level, wait, held)
        if waits is None:
            continue
        hover, wait = waits
        done = arrival + wait + model.charge_time(level - hover, ctx.recharge_target)
        if best is None or done < best[0] - 1e-9:
            best = (done, name, wait, hover)
    if best is None:
        return None
    _, name, wait, hover = best
    waited = cur._replace(time=cur.time + wait, battery=cur.battery - hover, energy=cur.energy + hover)
    got = add_recharge(ctx, waited, name)
    if got is None:
        return None
    start, served, finish, lvl, drained, end = got.trace[-1]
    return got._replace(trace=got.trace[:-1] + ((cur.time, served, finish, lvl, drained + hover, end),))


def pad_wait(ctx: Context, agent: str, pad: str, arrive: float, wait: float, held: float, *,
             grounded: bool = False) -> tuple[float, float] | None:
    """What waiting `wait` seconds for a taken `pad` costs a vehicle that reaches it with the
    battery `arrive`: (drain, seconds from its arrival until it can land on the pad), None
    when it cannot wait at all. On the ground (`grounded`) a wait drains nothing. In the air
    it holds beside the pad while the battery keeps the reserve (docs/companion.md, "Pads");
    when the hold would take it below, the companion's battery emergency with no pad free
    lands it beside the pad to wait on the ground: the hold drains down to the reserve at
    most, and the hop onto the pad once it is free costs a take-off and a landing (pad_hop)."""
    if wait <= 0.0 or grounded:
        return 0.0, max(0.0, wait)
    model = ctx.models[agent]
    hover = model.hover(wait, held)
    if arrive - hover >= model.reserve - 1e-9:
        return hover, wait
    hop_e, hop_t = pad_hop(ctx, agent, pad, held)
    drain = max(0.0, arrive - model.reserve) + hop_e
    if arrive - drain < 0.0:
        return None
    return drain, wait + hop_t


def pad_hop(ctx: Context, agent: str, pad: str, held: float) -> tuple[float, float]:
    """(energy, seconds) from the ground beside `pad` (`pad_wait` metres) onto it: up to the
    hop height, across and down, as the companion flies it (onboard.pads.approach_pad)."""
    key = ("hop", agent, pad, held)
    got = ctx.memo.get(key)
    if got is None:
        model, at = ctx.models[agent], ctx.world.charging_pads[pad]
        ground = (at[0] + ctx.pad_wait, at[1], at[2])
        up = (ground[0], ground[1], at[2] + ctx.hop_height)
        (e1, t1), (e2, t2) = model.flight(ground, up, held), model.flight(up, at, held)
        got = ctx.memo[key] = (e1 + e2, t1 + t2)
    return got


def _longest_run(ctx: Context, cur: Cursor, wps: tuple[Vec3, ...], i: int) -> int:
    """The largest j such that imaging wps[i:j] from `cur` leaves the reserve after the flight to
    the pad nearest wps[j - 1] (i when none): acw.energy.estimate's sums, term by term in its
    order (the same floats step() will check), stopping once the images alone exceed the
    battery. The legs between waypoints and the flights from each to its pad are computed
    once per route and plan() call (_route_costs): a long route is scanned once per part, for
    every trial."""
    model = ctx.models[cur.agent]
    legs, tails = _route_costs(ctx, cur.agent, cur.holding, wps)
    held = payload(ctx, cur.holding)
    rate = model.hover_per_s + model.per_kg_s * held
    spare = cur.battery - model.reserve + 1e-12
    length, dt = model._leg(cur.pos, wps[i])
    e = model.per_metre * length + dt * rate + model.work_time * rate
    best = i
    for k in range(i, len(wps)):
        if k > i:
            e += legs[k]
        if e > spare:
            break
        if e + tails[k] <= spare:
            best = k + 1
    return best


def _route_costs(ctx: Context, agent: str, holding: str, wps: tuple[Vec3, ...]) -> tuple[list[float], list[float]]:
    """For a route: legs[k], estimate()'s term for flying wps[k - 1] -> wps[k] and imaging it;
    tails[k], the flight from wps[k] to its pad (nearest_pad) and the wait allowance there."""
    key = ("route_costs", id(wps), agent, holding)
    got = ctx.memo.get(key)
    if got is None or got[0] is not wps:
        model = ctx.models[agent]
        held = payload(ctx, holding)
        rate = model.hover_per_s + model.per_kg_s * held
        work_e = model.work_time * rate
        pads = ctx.world.charging_pads
        legs = [0.0] * len(wps)
        tails = [0.0] * len(wps)
        # A tail depends on its waypoint alone, and the searches try many routes through the
        # same waypoints: memoised per point (profiled: most of a 10 x 500 replan's misses).
        point_tails = ctx.memo.setdefault(("tails", agent, holding), {})
        for k, w in enumerate(wps):
            if k:
                length, dt = model._leg(wps[k - 1], w)
                legs[k] = model.per_metre * length + dt * rate + work_e
            tail = point_tails.get(w)
            if tail is None:
                name = nearest_pad(ctx, w, agent)
                tail = point_tails[w] = model.flight(w, pads[name], held)[0] + wait_allowance(ctx, agent, name)
            tails[k] = tail
        got = ctx.memo[key] = (wps, legs, tails)  # the route kept: its id is not reused meanwhile
    return got[1], got[2]


def wait_allowance(ctx: Context, agent: str, pad: str) -> float:
    """What a part that ends at `pad` keeps to wait there: nothing on the agent's own pad when
    nobody else counts on it, else the hover while another vehicle charges fully (from the
    reserve to the full level). Why: parts of several inspectors may end at one pad at once
    (the pads are booked in time, gcs.planner.pads, first come first served), and the one
    that comes second must be able to wait over it with the reserve left."""
    key = ("wait_allowance", agent, pad)
    got = ctx.memo.get(key)
    if got is None:
        if not ctx.shared_pads and ctx.home_pads.get(agent) == pad and sum(1 for p in ctx.home_pads.values() if p == pad) == 1:
            got = 0.0
        else:
            model = ctx.models[agent]
            got = model.hover(model.charge_time(model.reserve, ctx.recharge_target))
        ctx.memo[key] = got
    return got


def companion_checks(ctx: Context, agent: str, entries: Sequence[Assignment]) -> list[PadCheck]:
    """The pads the companion's battery check counts on before each entry: its own pad and
    the pad of the next Recharge in its queue (the nearer of them), or only its own when no
    recharge follows; with pads shared in time, the nearest pad (onboard AgentContext.free_pads)."""
    if ctx.shared_pads:
        every = tuple(ctx.world.charging_pads)
        return [every] * len(entries)  # no pad is its own: the companion counts the nearest
    home = ctx.home_pads.get(agent)
    out: list[PadCheck] = []
    nxt: str | None = None
    for e in reversed(entries):
        out.append("home" if nxt is None or home is None else (home, nxt))
        if e.type is TaskType.RECHARGE:
            nxt = e.task.pad
    return out[::-1]


def retarget(ctx: Context, agent: AgentState, cur: Cursor) -> Cursor:
    """Recharge target "needed": each Recharge charges only to what the entries after it (up to
    the next recharge) need — their drain, the flight to the pad the companion's check counts
    after each (companion_checks), the reserve and the margin — when that is below the full
    level. A recharge followed by monitoring keeps the full level (monitoring never ends: more
    battery is a longer watch). Charging is the slowest part of a long inspection and the
    battery charges at a fixed rate: charging less ends the work sooner. `cur` unchanged when
    nothing is lowered or the queue does not pass the companion's checks."""
    if ctx.recharge_mode != "needed" or not any(e.type is TaskType.RECHARGE for e in cur.entries):
        return cur
    entries = list(cur.entries)
    checks = companion_checks(ctx, cur.agent, entries)
    model = ctx.models[cur.agent]
    pads = ctx.world.charging_pads
    changed = False
    walk = _walk(ctx, start_cursor(agent), entries, checks)
    if walk is None:
        return cur
    for i, e in enumerate(entries):
        if e.type is not TaskType.RECHARGE:
            continue
        end = next((k for k in range(i + 1, len(entries)) if entries[k].type is TaskType.RECHARGE), len(entries))
        seg = entries[i + 1:end]
        if not seg or any(x.type is TaskType.MONITOR for x in seg):
            continue
        # From the pad, as charged: where it is and what it holds, the drain counted from 0.
        c: Cursor | None = walk[i]._replace(time=0.0, battery=1.0, energy=0.0, entries=(), trace=())
        need = 0.0
        for x, check in zip(seg, checks[i + 1:end]):
            c = step(ctx, c, x, pad_check=None) if c is not None else None
            if c is None:
                break
            names = (ctx.home_pads[cur.agent],) if check == "home" else check
            assert isinstance(names, tuple)
            trip = min(model.flight(c.pos, pads[p], payload(ctx, c.holding))[0] for p in names)
            need = max(need, c.energy + trip)
        if c is None:
            continue
        target = min(ctx.recharge_target, math.ceil((need + model.reserve + ctx.recharge_margin) * 100) / 100)
        if target < e.task.target_level - 1e-9:
            entries[i] = Assignment(recharge_task(recharge_number(e.id), e.task.pad, target), agents=e.agents)
            changed = True
    if not changed:
        return cur
    out = _walk(ctx, start_cursor(agent), entries, checks)
    return cur if out is None else out[-1]


def _walk(ctx: Context, cur: Cursor, entries: Sequence[Assignment], checks: Sequence[PadCheck]) -> list[Cursor] | None:
    """The cursor after each entry, every entry checked as given (None: one fails)."""
    out = []
    for e, check in zip(entries, checks):
        got = step(ctx, cur, e, pad_check=check)
        if got is None:
            return None
        out.append(got)
        cur = got
    return out


def recharge_number(recharge_id: str) -> int:
    """n of "recharge_n" (1 for another id)."""
    tail = recharge_id.rpartition("_")[2]
    return int(tail) if tail.isdigit() else 1
