"""Policy `thesis`: the greedy of Code 4.7, as written, with the original code's bugs fixed.

Tasks are taken one at a time, Deliver, then Inspect, then Monitor, first come first
served within a type (§4.2); each goes to the agent(s) it costs least, among those whose
battery-enough flag is set:

    cost = w_type · TYPE[agent][task] + w_distance · travel + w_interruption · INTERRUPT[running][task]

with the tables of docs/design.md §4. Fixes of the original code: every selected inspector gets
its own waypoint subset (round-robin in list order, §4.4) instead of the stored list being
overwritten; travel starts where the agent's previous queued task ends.
"""

from __future__ import annotations

from acw.config import CostWeights
from acw.geometry import Vec3, path_length
from acw.tasks import AcwType, Assignment, Task, TaskType, can_execute
from gcs.planner.model import AgentState, Snapshot
from gcs.planner.routes import round_robin
from gcs.planner.sim import Context, Cursor, start_cursor, step
from gcs.planner.slots import greedy_slots, slot_points

M, I, D = TaskType.MONITOR, TaskType.INSPECT, TaskType.DELIVER  # noqa: E741 (the thesis tables' letters)

# Type mismatch (docs/design.md §4, from the original code): row agent type, column task type.
TYPE_COST = {
    AcwType.PHYSICAL: {M: 1.0, I: 1.0, D: 0.0},
    AcwType.INSPECTION: {M: 0.5, I: 0.0, D: 1.0},
    AcwType.SAFETY: {M: 0.0, I: 1.0, D: 1.0},
}
# Interruption, old (running) → new (would become the first task): penalises dropping a
# higher-priority task for a lower one. -1 when the new first task is the running one.
INTERRUPT_COST = {
    M: {M: 1.0, I: 0.0, D: 0.0},
    I: {M: 2.0, I: 1.0, D: 0.0},
    D: {M: 3.0, I: 2.0, D: 1.0},
}


def inspector_count(n_waypoints: int, idle: int, cap: int = 3) -> int:
    """Code 4.7 step 1.3.3: 1 agent up to 3 WPs, 2 up to 6, 3 above; no more than the idle
    agents; 1 when none is idle (a busy agent queues it). The caller handles "no battery"."""
    wanted = 1 if n_waypoints <= 3 else 2 if n_waypoints <= 6 else 3
    wanted = min(wanted, cap)
    return max(1, min(wanted, idle))


def travel(cur: Cursor, task: Task, humans: dict[str, Vec3], ctx: Context) -> float:
    """Distance from where the agent will be (end of its previous queued task) through the
    task: tool station (unless held) then the human; the whole waypoint list; the human."""
    if task.type is D:
        pts = [] if cur.holding == task.tool else [ctx.world.tool_position(task.tool)]
        return path_length(pts + [humans[task.human]], cur.pos)
    if task.type is I:
        return path_length(list(task.waypoints), cur.pos)
    return path_length([humans[task.human]], cur.pos)


def cost(agent: AgentState, cur: Cursor, task: Task, w: CostWeights, ctx: Context) -> float:
    c = w.type * TYPE_COST[agent.type][task.type] + w.distance * travel(cur, task, ctx.humans, ctx)
    run = agent.running_entry()
    if run is not None and not cur.entries and run.type in INTERRUPT_COST:
        # The new task would become the first one: it interrupts (or keeps) the running one.
        same = run.id == task.id and run.type is task.type
        c += w.interruption * (-1.0 if same else INTERRUPT_COST[run.type][task.type])
    return c


def plan_thesis(snap: Snapshot, ctx: Context) -> tuple[dict[str, Cursor], list[tuple[str, str]], list[tuple[str, str]]]:
    agents = list(snap.agents)
    cursors = {a.id: start_cursor(a) for a in agents}
    pending: list[tuple[str, str]] = []
    notes: list[tuple[str, str]] = []
    if not agents:  # Code 4.7 step 2
        return cursors, [(t.id, "no agent connected") for t in snap.tasks], notes
    w = snap.config.weights
    order = {t.id: i for i, t in enumerate(snap.tasks)}
    tasks = sorted((t for t in snap.tasks if t.type is not TaskType.RECHARGE), key=lambda t: (-t.priority, order[t.id]))

    def push(aid: str, entry: Assignment) -> None:
        got = step(ctx, cursors[aid], entry, pad_check=None)  # the thesis checks only the flag
        assert got is not None
        cursors[aid] = got

    for task in tasks:
        able = [a for a in agents if a.battery_enough and can_execute(a.type, task.type)]
        if not able:
            why = "no Physical-ACW" if task.type is D else "no agent"
            if any(can_execute(a.type, task.type) for a in agents):
                why += " with enough battery"
            else:
                why += " connected"
            pending.append((task.id, why))
            continue
        ranked = sorted(able, key=lambda a: (cost(a, cursors[a.id], task, w, ctx), agents.index(a)))
        if task.type is D:  # Code 4.7 step 1.2
            a = ranked[0]
            push(a.id, Assignment(task, agents=(a.id,)))
        elif task.type is I:  # step 1.3
            idle = sum(1 for a in able if not cursors[a.id].entries)
            k = inspector_count(len(task.waypoints), idle, snap.config.max_inspectors)
            chosen = ranked[:k]
            ids = tuple(a.id for a in chosen)
            for a, share in zip(chosen, round_robin(task.waypoints, k)):
                push(a.id, Assignment(task, agents=ids, waypoints=share))
        else:  # step 1.4: the N cheapest; fewer when fewer can (thesis §5.1)
            chosen = ranked[: task.number]
            if len(chosen) < task.number:
                notes.append((task.id, f"{len(chosen)} of {task.number} requested agents available"))
            ids = tuple(a.id for a in chosen)
            human = ctx.humans[task.human]
            formation, slots = slot_points(human, len(chosen), task.distance)
            model = snap.config.energy
            picks = greedy_slots([cursors[a.id].pos for a in chosen], slots, model)
            for a, slot in zip(chosen, picks):
                push(a.id, Assignment(task, agents=ids, formation=formation, slot=slot))
    return cursors, pending, notes
