"""Estimating queues: where each agent is, when, with how much battery (the timeline).

One `Cursor` per agent walks its queue entry by entry with the shared energy model
(acw.energy.estimate, the numbers the companion and the stub use too). Policies build
queues by trying entries on cursors; `evaluate` replays any finished set of queues, so
every policy's plan is judged by the same code (gcs.planner.objective).
"""

from __future__ import annotations

import functools
from collections.abc import Mapping, Sequence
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
    home_pads: dict[str, str]  # agents without one (more agents than pads) get no recharge
    recharge_target: float
    pad_at: dict[str, Vec3]  # home pad positions
    # Energy estimates memoised within one plan() call: (id(entry), agent, start, holding,
    # battery for recharges) -> (entry, estimate, the trip to the pad by pad check), and the
    # recharge entries step_with_recharge adds. Searches retry the same entry from the same
    # point many times (a long inspection costs one flight per waypoint); the memo holds the
    # entry, so its id cannot be reused by another object while the key exists.
    memo: dict[tuple[object, ...], Any] = field(default_factory=dict, compare=False, repr=False)


def make_context(snap: Snapshot) -> Context:
    base = snap.config.energy
    models = {a.id: (base if a.drain_ratio == 1.0 else base.scaled(max(0.05, a.drain_ratio))) for a in snap.agents}
    pads = home_pads(snap)
    at = {a: snap.world.charging_pads[p] for a, p in pads.items()}
    return Context(snap.world, snap.human_positions(), models, pads, snap.config.recharge_target, at)


def home_pads(snap: Snapshot) -> dict[str, str]:
    """One pad per vehicle: an agent's own `home_pad` if nobody before it (connection
    order) claimed it, else the nearest pad nobody has. With more agents than pads the
    last ones get none: the planner never plans them a recharge (they would share a pad).
    """
    pads = snap.world.charging_pads
    out: dict[str, str] = {}
    for a in snap.agents:
        if a.home_pad in pads and a.home_pad not in out.values():
            out[a.id] = a.home_pad
    taken: set[str] = set(out.values())
    for a in snap.agents:
        if a.id in out or len(taken) == len(pads):
            continue
        name = min((p for p in pads if p not in taken), key=lambda p: (squared_distance(a.position, pads[p]), p))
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


def step(ctx: Context, cur: Cursor, entry: Assignment, *, pad_check: str | None = "home") -> Cursor | None:
    """Advance `cur` by one entry. None when the battery cannot do it safely.

    Safe (docs/design.md §4) = after the entry the agent still reaches a pad with the reserve left;
    a recharge only needs to reach its pad. `pad_check`: "home" (planning: the agent's own
    pad), "nearest" (judging any queue: the nearest pad, like the companion), None (no check).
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


def _cost(ctx: Context, cur: Cursor, entry: Assignment) -> tuple[Assignment, Estimate, dict[str | None, float]]:
    """(entry, its estimate from `cur`, the _aux numbers by pad check so far), memoised by step():
    one memo entry serves every pad check, so a replay ("nearest") reuses the estimates the
    search ("home") made. The entry is kept so its id cannot be reused while the key exists."""
    est = estimate(ctx.models[cur.agent], entry, cur.pos, ctx.world, holding=cur.holding,
                   battery=cur.battery, humans=ctx.humans)
    return entry, est, {}


def _aux(ctx: Context, cur: Cursor, est: Estimate, task: Task, model: EnergyModel, pad_check: str | None) -> float:
    """What step() needs besides the estimate, memoised with it: a recharge's flight to its
    pad, or the trip from the entry's end to the pad the check uses (0 without a check)."""
    if task.type is TaskType.RECHARGE:
        return model.flight(cur.pos, ctx.world.charging_pads[task.pad], payload(ctx, cur.holding))[0]
    if pad_check is None:
        return 0.0
    if pad_check == "home" and cur.agent in ctx.pad_at:
        pad = ctx.pad_at[cur.agent]
    else:
        pad = min(ctx.world.charging_pads.values(), key=lambda p: squared_distance(est.end, p))
    return model.flight(est.end, pad, payload(ctx, est.holding))[0]


def step_with_recharge(ctx: Context, cur: Cursor, entry: Assignment) -> Cursor | None:
    """Append `entry`, first planning a Recharge at the agent's pad if the battery needs one
    (the thesis's future work, §3.2). None when even a recharged battery is not enough."""
    got = step(ctx, cur, entry)
    if got is not None:
        return got
    if cur.agent not in ctx.home_pads or cur.battery >= ctx.recharge_target or (
        cur.entries and cur.entries[-1].type is TaskType.RECHARGE
    ):
        return None
    taken = {e.id for e in cur.entries}
    n = sum(1 for e in cur.entries if e.type is TaskType.RECHARGE) + 1
    while f"recharge_{n}" in taken:
        n += 1
    rc = ctx.memo.get(("recharge", cur.agent, n))  # one object per plan() call: memo hits
    if rc is None:
        rc = Assignment(recharge_task(n, ctx.home_pads[cur.agent], ctx.recharge_target), agents=(cur.agent,))
        ctx.memo[("recharge", cur.agent, n)] = rc
    got = step(ctx, cur, rc)
    return None if got is None else step(ctx, got, entry)


def replay(ctx: Context, snap: Snapshot, queues: Mapping[str, Sequence[Assignment]]) -> list[PlannedStep]:
    """The timeline of finished queues. An entry the battery cannot do safely (nearest pad,
    reserve) starts the companion's emergency protocol: it and everything after it is
    dropped (thesis §4.3.1), so plans that ignore the battery pay for it in the objective.
    Entries after a monitoring task never start (monitoring ends only when the operator
    says so, §5.1) and are dropped too."""
    steps: list[PlannedStep] = []
    for a in snap.agents:
        cur = start_cursor(a)
        dropped = ""
        for entry in queues.get(a.id, ()):
            if not dropped and cur.monitoring:
                dropped = "queued after a monitoring task, which never ends"
            if dropped:
                steps.append(PlannedStep(a.id, entry.id, entry.type, cur.time, cur.time, cur.time, cur.battery, 0.0, dropped=dropped, end=cur.pos))
                continue
            got = step(ctx, cur, entry, pad_check="nearest")
            if got is None:
                dropped = "battery not enough for this entry and the trip to a pad (emergency recharge)"
                steps.append(PlannedStep(a.id, entry.id, entry.type, cur.time, cur.time, cur.time, cur.battery, 0.0, dropped=dropped, end=cur.pos))
                continue
            cur = got
            steps.append(as_step(a.id, entry, cur.trace[-1]))
    return steps
