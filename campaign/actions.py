"""The action vocabulary of scenarios, one registry entry per action.

Each action is defined once, in `ACTIONS` at the end of this module: how its argument is
checked when the scenario file is loaded, what it does to a running campaign, and one line
saying what it is (docs/scenarios.md, "Actions"). Operator actions go through the GCS
client, simulator faults through SIM_* parameters, network faults through the relay,
process faults through the supervisor — all reached through the runner's RunContext
(context.py). Performing returns what happened for the report, or "!" + the reason when it
could not be done (the step is then an error).
"""

from __future__ import annotations

import os
import random
from collections.abc import Awaitable, Callable
from dataclasses import dataclass
from typing import Any

from acw.tasks import TaskError, task_from_dict
from acw.world import World
from campaign.context import Aborted, RunContext
from campaign.control import BATTERY_MODE
from campaign.model import ALL
from campaign.parsing import Parser, line_in
from campaign.yamlmarks import LDict

LINKS = ("gcs", "autopilot", "all")
BATTERY_MODES = ("static", "pad", "anywhere", "never")

ArgParser = Callable[[Parser, str, Any, int], Any]  # (parser, action, the YAML value, line) -> args
Performer = Callable[[RunContext, str, Any], Awaitable[str]]  # (run, action, args) -> what happened


@dataclass(frozen=True)
class ActionKind:
    """One action a step can name."""

    name: str
    parse: ArgParser  # checks the argument when the file is loaded
    perform: Performer | None  # None: expanded into other steps when the file is loaded
    doc: str  # what it does, one line
    # Talks to the GCS as the operator: the runner holds it while a chaos fault has the GCS
    # down, so a timeline action never meets a GCS the chaos section killed.
    uses_gcs: bool = False


@dataclass(frozen=True)
class Expansion:
    """An action replaced, when the file is loaded, by steps of another action `every`
    sim seconds apart (generate_tasks: one add_task step per generated task)."""

    action: str
    args: list[Any]  # one step's args each
    names: list[str]  # one step's label suffix each
    every: float


# ------------------------------------------------------------------------- argument checks


def _task(p: Parser, v: Any, line: int, *, change: bool = False) -> dict[str, Any]:
    m = p.mapping(v, line, "task")
    try:
        task = task_from_dict(dict(m), p.the_world, max_monitor_number=p.the_planner.max_monitor_number)
    except TaskError as e:
        raise p.err(_task_error_line(m, str(e)), f"invalid task: {e}") from None
    if change and task.id not in p.tasks:
        raise p.err(m.line_of("id"), f"change_task: unknown task {task.id!r}: no earlier step adds it (use add_task)")
    p.tasks.setdefault(task.id, task.type.value)
    p.tasks[task.id] = task.type.value
    p.waypoints[task.id] = len(task.waypoints)
    return task.to_dict()


def _task_error_line(m: LDict, message: str) -> int:
    for k in m:
        if repr(k) in message or f"'{m[k]}'" in message or f" {k} " in message or message.startswith(str(k)):
            return m.line_of(k)
    return m.line


def _tasks(p: Parser, action: str, v: Any, line: int) -> list[dict[str, Any]]:
    change = action == "change_task"
    if isinstance(v, list):
        if not v:
            raise p.err(line, f"{action}: expected a task or a non-empty list of tasks")
        return [_task(p, t, line_in(v, i, line), change=change) for i, t in enumerate(v)]
    return [_task(p, v, line, change=change)]


def _known_task(p: Parser, action: str, v: Any, line: int) -> str:
    return p.known_task(v, line)


def _generate(p: Parser, action: str, v: Any, line: int) -> Expansion:
    """N tasks `every` sim seconds, deterministic from the scenario's seed."""
    m = p.mapping(v, line, "generate_tasks")
    p.only(m, {"count", "every", "types", "prefix"}, "generate_tasks")
    count = m.get("count")
    if isinstance(count, bool) or not isinstance(count, int) or not 1 <= count <= 1000:
        raise p.err(m.line_of("count"), f"generate_tasks: count must be 1..1000, got {count!r}")
    every = p.number(m, "every", min=0) if "every" in m else 5.0
    types = m.get("types", ["inspect", "deliver"])
    if not isinstance(types, list) or not types or any(t not in ("inspect", "deliver", "monitor") for t in types):
        raise p.err(m.line_of("types"), f"generate_tasks: types must be a list of inspect, deliver, monitor, got {types!r}")
    prefix = str(m.get("prefix", "gen_"))
    args: list[Any] = []
    names: list[str] = []
    for n in range(count):
        tid = f"{prefix}{n + 1}"
        if tid in p.tasks:
            raise p.err(m.line_of("prefix"), f"generate_tasks: id {tid!r} is already used; choose another prefix")
        ttype = types[n % len(types)]
        task = task_from_dict(draw_task(p.rng, p.the_world, ttype, tid), p.the_world,
                              max_monitor_number=p.the_planner.max_monitor_number)
        p.tasks[tid] = ttype
        p.waypoints[tid] = len(task.waypoints)
        args.append([task.to_dict()])
        names.append(tid)
    return Expansion("add_task", args, names, every)


def draw_waypoint(rng: random.Random, w: World) -> list[float]:
    """A random inspection waypoint at 3 m over the work area (x -25..25, y -10..35 m)."""
    lo, hi = w.bounds_min, w.bounds_max
    return [round(rng.uniform(max(lo[0], -25), min(hi[0], 25)), 1), round(rng.uniform(max(lo[1], -10), min(hi[1], 35)), 1), 3.0]


def draw_task(rng: random.Random, w: World, ttype: str, tid: str) -> dict[str, Any]:
    """One random task of type `ttype` in the world: an inspection of 1-6 waypoints at 3 m
    over the work area, a delivery of a random tool to a random human, or a monitoring of a
    random human by 1-3 agents at 2 m (generate_tasks, and the chaos section's new tasks)."""
    if ttype == "inspect":
        k = rng.randint(1, 6)
        return {"id": tid, "type": "inspect", "waypoints": [draw_waypoint(rng, w) for _ in range(k)]}
    if ttype == "deliver":
        return {"id": tid, "type": "deliver", "tool": rng.choice(sorted(w.tools)), "human": rng.choice(sorted(w.humans))}
    return {"id": tid, "type": "monitor", "human": rng.choice(sorted(w.humans)), "distance": 2.0, "number": rng.randint(1, 3)}


def _human_move(p: Parser, action: str, v: Any, line: int) -> dict[str, Any]:
    m = p.mapping(v, line, action)
    p.only(m, {"human", "to"}, action)
    h = m.get("human")
    if h not in p.humans:
        raise p.err(m.line_of("human"), f"move_human: unknown human {h!r} (known: {', '.join(sorted(p.humans))})")
    to = m.get("to")
    if not (isinstance(to, list) and len(to) == 3 and all(isinstance(c, (int, float)) and not isinstance(c, bool) for c in to)):
        raise p.err(m.line_of("to"), f"move_human: to: expected [x, y, z], got {to!r}")
    point = (float(to[0]), float(to[1]), float(to[2]))
    if not p.the_world.in_bounds(point):
        raise p.err(m.line_of("to"), f"move_human: {to} is outside the world's bounds")
    return {"human": h, "to": list(point)}


def _one_agent(p: Parser, action: str, v: Any, line: int) -> str:
    return p.agent(v, line, allow_all=False)


def _battery_level(p: Parser, action: str, v: Any, line: int) -> dict[str, Any]:
    m = p.mapping(v, line, action)
    p.only(m, {"vehicle", "level"}, action)
    level = p.number(m, "level", min=0) if "level" in m else None
    if level is None or level > 1:
        raise p.err(m.line_of("level"), "set_battery: level: a fraction 0..1 is required")
    return {"vehicles": p.agents_list(m.get("vehicle", ALL), m.line_of("vehicle")), "level": level}


def _battery_mode(p: Parser, action: str, v: Any, line: int) -> dict[str, Any]:
    m = p.mapping(v, line, action)
    p.only(m, {"vehicle", "mode", "drain_scale", "charge_per_s"}, action)
    if m.get("mode") not in BATTERY_MODES:
        raise p.err(m.line_of("mode"), f"battery_mode: unknown mode {m.get('mode')!r} (choose from {', '.join(BATTERY_MODES)})")
    out: dict[str, Any] = {"vehicles": p.agents_list(m.get("vehicle", ALL), m.line_of("vehicle")), "mode": m["mode"]}
    for k in ("drain_scale", "charge_per_s"):
        if k in m:
            out[k] = p.number(m, k, min=0)
    return out


def _link(p: Parser, action: str, v: Any, line: int) -> dict[str, Any]:
    if isinstance(v, str):
        return {"vehicles": p.agents_list(v, line), "link": "gcs"}
    m = p.mapping(v, line, action)
    p.only(m, {"vehicle", "link"}, action)
    link = m.get("link", "gcs")
    if link not in LINKS:
        raise p.err(m.line_of("link"), f"{action}: unknown link {link!r} (choose from {', '.join(LINKS)})")
    return {"vehicles": p.agents_list(m.get("vehicle", ALL), m.line_of("vehicle")), "link": link}


def _loss(p: Parser, action: str, v: Any, line: int) -> dict[str, Any]:
    m = p.mapping(v, line, action)
    p.only(m, {"percent", "vehicle", "link"}, action)
    if "percent" not in m:
        raise p.err(m.line, "packet_loss: percent is required")
    pct = p.number(m, "percent", min=0)
    if pct > 100:
        raise p.err(m.line_of("percent"), f"packet_loss: percent must be 0..100, got {pct:g}")
    link = m.get("link", "gcs")
    if link not in LINKS:
        raise p.err(m.line_of("link"), f"packet_loss: unknown link {link!r} (choose from {', '.join(LINKS)})")
    return {"percent": pct, "vehicles": p.agents_list(m.get("vehicle", ALL), m.line_of("vehicle")), "link": link}


def _agents(p: Parser, action: str, v: Any, line: int) -> list[str]:
    return p.agents_list(v, line, "agent")


def _no_argument(p: Parser, action: str, v: Any, line: int) -> bool:
    if v not in (True, None):
        raise p.err(line, f"{action}: takes no arguments (write `{action}: true`)")
    return True


def _rogue_task(p: Parser, action: str, v: Any, line: int) -> dict[str, Any]:
    m = p.mapping(v, line, action)
    p.only(m, {"task", "signing"}, action)
    signing = m.get("signing", "none")
    if signing not in ("none", "wrong_key"):
        raise p.err(m.line_of("signing"), f"rogue_intake: signing must be none or wrong_key, got {signing!r}")
    tm = p.mapping(m.get("task"), m.line_of("task"), "rogue_intake.task")
    try:
        task = task_from_dict(dict(tm), p.the_world)
    except TaskError as e:
        raise p.err(tm.line, f"invalid task: {e}") from None
    # Not added to p.tasks: the GCS must never know it.
    if task.id in p.tasks:
        raise p.err(tm.line_of("id"), f"rogue_intake: {task.id!r} is a real task of this scenario; use another id")
    p.rogue.add(task.id)
    return {"task": task.to_dict(), "signing": signing}


def _text(p: Parser, action: str, v: Any, line: int) -> str:
    return str(v)


# ------------------------------------------------------------------------- performing


async def _add_tasks(r: RunContext, action: str, args: list[dict[str, Any]]) -> str:
    t = r.now()
    answers = []
    for task in args:
        reply = await r.gcs.call("add_task", task)
        answers.append(f"{task['id']} {reply.result.name.lower()}")
        if not reply.ok:
            return f"!GCS rejected {task['id']}: {reply.reason}"
        r.obs.acked[task["id"]] = r.now()  # when the acknowledgement arrived, not when asked
        r.obs.task_added(task)
        r.obs.note(t, "operator", f"task {task['id']}")
    return ", ".join(answers)


async def _cancel_task(r: RunContext, action: str, args: str) -> str:
    reply = await r.gcs.call("cancel_task", args)
    if not reply.ok:
        return f"!GCS refused to cancel {args}: {reply.reason}"
    r.obs.cancelled.add(args)
    return f"{args} {reply.result.name.lower()}"


async def _move_human(r: RunContext, action: str, args: dict[str, Any]) -> str:
    reply = await r.gcs.call("move_human", args["human"], args["to"])
    if reply.ok:  # where the human is from now on (min_human_distance)
        r.obs.human_moved(r.now(), args["human"], args["to"])
    return ("!" if not reply.ok else "") + f"{args['human']} → {args['to']}: {reply.reason}"


async def _permit(r: RunContext, action: str, args: str) -> str:
    t = r.now()
    reply = await r.gcs.call("permit", args, "")
    r.obs.note(t, args, "permit")
    return ("!" if not reply.ok else "") + f"permission for {args}: {reply.reason}"


async def _mission_over(r: RunContext, action: str, args: bool) -> str:
    t = r.now()
    for name in ["gcs"] + list(r.scenario.agents):
        r.processes.procs[name].must_exit_zero = True
    reply = await r.gcs.call("mission_over", "campaign")
    r.mission_over_sent = True
    r.obs.note(t, "operator", "mission over")
    return ("!" if not reply.ok else "") + f"mission over: {reply.reason}"


async def _set_battery(r: RunContext, action: str, args: dict[str, Any]) -> str:
    t = r.now()
    bad = await r.stub.set_many(args["vehicles"], "SIM_BAT_LEVEL", args["level"])
    for v in args["vehicles"]:
        r.obs.note(t, v, f"battery {args['level']:.0%}")
    return f"!no confirmation from {bad}" if bad else f"battery of {', '.join(args['vehicles'])} set to {args['level']:.0%}"


async def _set_battery_mode(r: RunContext, action: str, args: dict[str, Any]) -> str:
    bad = await r.stub.set_many(args["vehicles"], "SIM_BAT_MODE", BATTERY_MODE[args["mode"]])
    if "drain_scale" in args:
        bad += await r.stub.set_many(args["vehicles"], "SIM_BAT_SCALE", args["drain_scale"])
    if "charge_per_s" in args:
        bad += await r.stub.set_many(args["vehicles"], "SIM_BAT_CHARGE", args["charge_per_s"])
    return f"!no confirmation from {bad}" if bad else f"battery mode {args['mode']} on {', '.join(args['vehicles'])}"


async def _cut_or_restore(r: RunContext, action: str, args: dict[str, Any]) -> str:
    t = r.now()
    cut = action == "cut_link"
    vids, link = args["vehicles"], args["link"]
    if link in ("gcs", "all"):
        r.relay.set_cut(vids, cut)
    bad: list[str] = []
    if link in ("autopilot", "all"):
        bad = await r.stub.set_many(vids, "SIM_LINK_CUT", 1.0 if cut else 0.0)
    for v in vids:
        r.obs.note(t, v, "link cut" if cut else "link restored")
    return f"!no confirmation from {bad}" if bad else f"{link} link of {', '.join(vids)} {'cut' if cut else 'restored'}"


async def _packet_loss(r: RunContext, action: str, args: dict[str, Any]) -> str:
    t = r.now()
    vids, link, pct = args["vehicles"], args["link"], args["percent"]
    if link in ("gcs", "all"):
        r.relay.set_loss(vids, pct)
    bad: list[str] = []
    if link in ("autopilot", "all"):
        bad = await r.stub.set_many(vids, "SIM_PKT_LOSS", pct)
    r.obs.note(t, "network", f"loss {pct:g}%")
    return f"!no confirmation from {bad}" if bad else f"{pct:g} % loss on the {link} link of {', '.join(vids)}"


async def _agent_process(r: RunContext, action: str, args: list[str]) -> str:
    t = r.now()
    sup, obs = r.processes, r.obs
    done = []
    for a in args:
        if action == "kill_agent":
            await sup.kill9(a)
            r.refresh()  # what it wrote before dying
            obs.agent_gone(r.now(), a)
        elif action == "stop_agent":
            rc = await sup.stop(a)
            obs.agent_gone(r.now(), a)
            done.append(f"{a} exit {rc}")
        elif action == "start_agent":
            if not sup.procs[a].running:
                await sup.start(a)
        else:
            await sup.restart(a)
            obs.agent_gone(r.now(), a)
        obs.note(t, a, action.replace("_agent", ""))
    return f"{action.replace('_agent', '')} {', '.join(args)}" + (f" ({'; '.join(done)})" if done else "")


async def _kill_gcs(r: RunContext, action: str, args: bool) -> str:
    t = r.now()
    await r.processes.kill9("gcs")
    r.obs.on_gcs_down()
    r.obs.note(t, "gcs", "kill -9")
    return "GCS killed (-9)"


async def _stop_gcs(r: RunContext, action: str, args: bool) -> str:
    t = r.now()
    rc = await r.processes.stop("gcs")
    r.obs.on_gcs_down()
    r.obs.note(t, "gcs", "stop")
    return f"GCS stopped (exit {rc})"


async def _restart_gcs(r: RunContext, action: str, args: bool) -> str:
    t = r.now()
    await r.processes.restart("gcs")
    r.obs.note(t, "gcs", "restart")
    try:
        await r.reconnect_gcs()
    except Aborted as e:
        return "!" + str(e)
    return "GCS restarted on the same database"


async def _rogue(r: RunContext, action: str, args: dict[str, Any]) -> str:
    """An intake the GCS must drop: unsigned, or signed with another key."""
    from console.client import GcsClient, NoAnswer

    key = None if args["signing"] == "none" else os.urandom(32)
    client = GcsClient("127.0.0.1", r.gcs_port, key=key, timeout=min(3.0, 30.0 / r.speedup + 1))
    await client.open()
    try:
        reply = await client.add_task(args["task"])
    except NoAnswer:
        return f"rogue intake of {args['task']['id']} ({args['signing']} signing) got no answer, as it should"
    finally:
        await client.close()
    return f"!the GCS answered a rogue intake: {reply.result.name} {reply.reason}"


async def _log(r: RunContext, action: str, args: str) -> str:
    r.say(f"[{r.scenario.name} {r.now():7.1f} s] {args}")
    return str(args)


# ------------------------------------------------------------------------- the registry

ACTIONS: dict[str, ActionKind] = {a.name: a for a in (
    ActionKind("add_task", _tasks, _add_tasks, "a task or a list, through the GCS's signed intake", uses_gcs=True),
    ActionKind("change_task", _tasks, _add_tasks, "the same for ids an earlier step added: the GCS updates them", uses_gcs=True),
    ActionKind("cancel_task", _known_task, _cancel_task, "cancel a task an earlier step added", uses_gcs=True),
    ActionKind("generate_tasks", _generate, None, "count add_task steps every S seconds, drawn from the seed"),
    ActionKind("move_human", _human_move, _move_human, "move a human target to [x, y, z]", uses_gcs=True),
    ActionKind("permit", _one_agent, _permit, "the operator's permission for an agent's tool hand-over", uses_gcs=True),
    ActionKind("set_battery", _battery_level, _set_battery, "set the battery level of vehicles (SIM_BAT_LEVEL)"),
    ActionKind("battery_mode", _battery_mode, _set_battery_mode, "set the battery faker's mode of vehicles (SIM_BAT_MODE)"),
    ActionKind("cut_link", _link, _cut_or_restore, "cut the gcs (relay) or autopilot (SIM_LINK_CUT) link of vehicles"),
    ActionKind("restore_link", _link, _cut_or_restore, "restore what cut_link cut"),
    ActionKind("packet_loss", _loss, _packet_loss, "a loss percentage on the gcs (relay) or autopilot (SIM_PKT_LOSS) link"),
    ActionKind("kill_agent", _agents, _agent_process, "kill -9 of companions' process groups"),
    ActionKind("stop_agent", _agents, _agent_process, "stop companions (SIGINT, then SIGTERM, -9)"),
    ActionKind("start_agent", _agents, _agent_process, "start stopped companions again"),
    ActionKind("restart_agent", _agents, _agent_process, "kill -9 companions if running, then start them again"),
    ActionKind("kill_gcs", _no_argument, _kill_gcs, "kill -9 of the GCS"),
    ActionKind("stop_gcs", _no_argument, _stop_gcs, "stop the GCS (SIGINT, then SIGTERM, -9)"),
    ActionKind("restart_gcs", _no_argument, _restart_gcs, "restart the GCS on its database and wait until it answers"),
    ActionKind("mission_over", _no_argument, _mission_over, "mission over: the GCS and every companion must then exit 0", uses_gcs=True),
    ActionKind("rogue_intake", _rogue_task, _rogue, "an unsigned or wrongly signed intake the GCS must ignore", uses_gcs=True),
    ActionKind("log", _text, _log, "print a text in the progress"),
)}


def parse_action(p: Parser, action: str, v: Any, line: int) -> Any:
    """A step's action argument, checked; raises ScenarioError."""
    return ACTIONS[action].parse(p, action, v, line)


async def perform(r: RunContext, action: str, args: Any) -> str:
    """Do it; returns what happened, or '!' + the reason when it could not be done."""
    kind = ACTIONS.get(action)
    if kind is None or kind.perform is None:
        return f"!unknown action {action}"
    return await kind.perform(r, action, args)
