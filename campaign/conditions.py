"""The condition vocabulary of scenarios (`expect:`, `wait_until:`), one registry entry per kind.

Each kind of condition is defined once, in `KINDS` at the end of this module: how its value
is checked when the scenario file is loaded, how it is evaluated against what the runner
observes, and one line saying what it means (docs/scenarios.md, "Conditions"). A
condition's mapping is first dispatched on its subject key (`SUBJECTS`: agent, vehicle,
task, ...), which checks what it is about and picks the one kind its other keys name.
"""

from __future__ import annotations

import fnmatch
from collections.abc import Callable, Mapping
from dataclasses import dataclass, replace
from typing import Any, Protocol

from acw.geometry import Vec3, horizontal_distance
from acw.tasks import TaskState
from campaign.model import ALL, Condition, Scenario
from campaign.observe import Observation
from campaign.parsing import Parser, kind_of, line_in
from campaign.yamlmarks import LDict

TASK_STATES = tuple(s.value for s in TaskState) + ("final", "absent", "known")
BRANCHES = ("Idle", "Recharge", "BackToStation", "Monitor", "Inspect", "DeliverTool", "DropTool", "Emergency")
PLACE_KINDS = ("pad", "station", "any")


class _Process(Protocol):
    @property
    def running(self) -> bool: ...

    @property
    def returncode(self) -> int | None: ...


class Processes(Protocol):
    """What the process conditions read of the supervisor (campaign/processes.py)."""

    @property
    def procs(self) -> Mapping[str, _Process]: ...


Verdict = tuple[bool, str]  # whether it holds now, and what was seen (for the report)
# (parser, the condition's mapping, the kind's key in it, the subject already checked)
ValueParser = Callable[[Parser, LDict, str, str], Any]
Evaluator = Callable[[Condition, Observation, "Processes | None"], Verdict]


@dataclass(frozen=True)
class ConditionKind:
    """One kind of condition (Condition.kind)."""

    name: str  # Condition.kind, as shown in the report
    subject: str  # the key of the condition's mapping saying what it is about
    key: str  # the key naming this kind in that mapping (its value is the expected value)
    parse: ValueParser | None  # checks the expected value when the file is loaded
    evaluate: Evaluator
    doc: str  # what it means, one line

    @property
    def per_vehicle(self) -> bool:
        """`agent: all` / `vehicle: all`: checked for every vehicle of the fleet."""
        return self.subject in ("agent", "vehicle")


SubjectParser = Callable[[Parser, LDict, int], Condition]


# ------------------------------------------------------------------------- value checks


def _task_id(p: Parser, m: LDict, key: str, subject: str) -> str:
    return p.known_task(m[key], m.line_of(key))


def _task_queue(p: Parser, m: LDict, key: str, subject: str) -> list[str]:
    val, pl = m[key], m.line_of(key)
    if not isinstance(val, list):
        raise p.err(pl, "queue: expected a list of task ids")
    return [p.known_task(t, line_in(val, i, pl), allow_pattern=True) for i, t in enumerate(val)]


def _branch(p: Parser, m: LDict, key: str, subject: str) -> str:
    val = m[key]
    if val not in BRANCHES:
        raise p.err(m.line_of(key), f"unknown tree branch {val!r} (choose from {', '.join(BRANCHES)})")
    return str(val)


def _flag(p: Parser, m: LDict, key: str, subject: str) -> bool:
    val = m[key]
    if not isinstance(val, bool):
        raise p.err(m.line_of(key), f"{key}: expected true or false, got {val!r}")
    return val


def _console_text(p: Parser, m: LDict, key: str, subject: str) -> str:
    val = m[key]
    if not isinstance(val, str) or not val:
        raise p.err(m.line_of(key), f"{key}: expected the text of a console line (a substring)")
    return val


def _place(p: Parser, m: LDict, key: str, subject: str) -> str:
    val, w = m[key], p.the_world
    if val not in PLACE_KINDS and val not in w.charging_pads and val not in w.parking_stations:
        raise p.err(m.line_of(key), f"landed_on: unknown place {val!r} (pad, station, any, or a pad or station name)")
    return str(val)


def _fraction(p: Parser, m: LDict, key: str, subject: str) -> float:
    val = p.number(m, key, min=0)
    if val > 1:
        raise p.err(m.line_of(key), f"{key}: a fraction 0..1, got {val:g}")
    return val


def _point(p: Parser, m: LDict, key: str, subject: str) -> Any:
    val, pl = m[key], m.line_of(key)
    if isinstance(val, str):
        try:
            p.the_world.place(val)
        except KeyError:
            raise p.err(pl, f"near: unknown place {val!r}") from None
    elif not (isinstance(val, list) and len(val) == 3 and all(isinstance(c, (int, float)) for c in val)):
        raise p.err(pl, f"near: expected a place name or [x, y, z], got {val!r}")
    return val


def _exit_code(p: Parser, m: LDict, key: str, subject: str) -> int:
    val = m[key]
    if isinstance(val, bool) or not isinstance(val, int):
        raise p.err(m.line_of(key), f"exited: expected an exit code, got {val!r}")
    return val


def _queues(p: Parser, m: LDict, key: str, subject: str) -> dict[str, list[str]]:
    cl = m.line_of(key)
    q = p.mapping(m[key], cl, "queue")
    out = {}
    for a, tasks in q.items():
        p.agent(a, q.line_of(a), allow_all=False)
        if not isinstance(tasks, list):
            raise p.err(q.line_of(a), f"queue of {a}: expected a list of task ids, got {kind_of(tasks)}")
        out[a] = [p.known_task(t, line_in(tasks, i, q.line_of(a)), allow_pattern=True) for i, t in enumerate(tasks)]
    return out


def _task_state(p: Parser, m: LDict, key: str, tid: str) -> str:
    state = m.get(key, "succeeded")
    if state not in TASK_STATES:
        raise p.err(m.line_of(key), f"unknown task state {state!r} (choose from {', '.join(TASK_STATES)})")
    if tid in p.rogue and state != "absent":
        raise p.err(m.line_of(key), f"{tid!r} is sent only by rogue_intake: the only state to expect is absent")
    return str(state)


def _holders(p: Parser, m: LDict, key: str, subject: str) -> int:
    n = m[key]
    if isinstance(n, bool) or not isinstance(n, int) or n < 0:
        raise p.err(m.line_of(key), f"assigned: expected a number of agents, got {n!r}")
    return n


def _waypoint_count(p: Parser, m: LDict, key: str, tid: str) -> int | str:
    """A number of waypoints of the inspection, at most as many as it has, or `all`."""
    n, line = m[key], m.line_of(key)
    if n == ALL:
        return ALL
    if tid == ALL:
        raise p.err(line, "waypoints_done: with task: all only `all` (every waypoint of every inspection)")
    if isinstance(n, bool) or not isinstance(n, int) or n < 0:
        raise p.err(line, f"waypoints_done: expected a number of waypoints or all, got {n!r}")
    if p.tasks.get(tid) != "inspect":
        raise p.err(line, f"waypoints_done: {tid!r} is not an inspection ({p.tasks.get(tid)})")
    total = p.waypoints.get(tid, n)
    if n > total:
        raise p.err(line, f"waypoints_done: {tid} has {total} waypoints, got {n}")
    return n


def _event_name(p: Parser, m: LDict, key: str, subject: str) -> str:
    ev = m[key]
    if not isinstance(ev, str) or not ev:
        raise p.err(m.line_of(key), "gcs_event: expected an event name")
    return ev


# ------------------------------------------------------------------------- evaluation


def place_points(scenario: Scenario, kind: str) -> list[Vec3]:
    w = scenario.world
    if kind == "pad":
        return list(w.charging_pads.values())
    if kind == "station":
        return list(w.parking_stations.values())
    if kind == "any":
        return list(w.charging_pads.values()) + list(w.parking_stations.values())
    return [w.place(kind)]


def queue_matches(seen: list[str], want: list[str]) -> bool:
    """Queues are equal; an expected entry with * ? [ is a pattern (e.g. recharge_*)."""
    return len(seen) == len(want) and all(fnmatch.fnmatchcase(s, w) for s, w in zip(seen, want))


def _all_of(c: Condition, obs: Observation, procs: Processes | None) -> Verdict:
    results = [check(x, obs, procs) for x in c.children]
    return all(r[0] for r in results), "; ".join(r[1] for r in results if not r[0]) or "all hold"


def _any_of(c: Condition, obs: Observation, procs: Processes | None) -> Verdict:
    results = [check(x, obs, procs) for x in c.children]
    return any(r[0] for r in results), "; ".join(r[1] for r in results)


def _queues_are(c: Condition, obs: Observation, procs: Processes | None) -> Verdict:
    seen = {a: obs.agents[a].queue for a in c.value}
    ok = obs.gcs_up and all(queue_matches(seen[a], q) for a, q in c.value.items())
    return ok, "queues " + ", ".join(f"{a}={q}" for a, q in seen.items()) + ("" if obs.gcs_up else " (GCS down)")


def _task_is(c: Condition, obs: Observation, procs: Processes | None) -> Verdict:
    s = c.subject
    ids = list(obs.scenario.tasks) if s == ALL else [s]
    bad = []
    for tid in ids:
        tv = obs.tasks.get(tid)
        state = tv.state if tv else "absent"
        want = c.value
        if want == "final":
            good = state in ("succeeded", "failed", "cancelled")
        elif want == "known":
            good = state not in ("absent", "")
        else:
            good = state == want
        if not good:
            bad.append(f"{tid} is {state}")
    return not bad and (obs.gcs_up or c.value == "absent"), "; ".join(bad) or f"{s} {c.value}"


def inspections(scenario: Scenario) -> list[str]:
    """The ids the timeline (or the chaos section) adds as inspections, by the type their last
    add or change gave them."""
    types: dict[str, str] = {}
    for step in scenario.steps + (scenario.chaos.steps if scenario.chaos else []):
        if step.action in ("add_task", "change_task"):
            types.update({str(t["id"]): str(t["type"]) for t in step.args})
    return [tid for tid, ttype in types.items() if ttype == "inspect"]


def _waypoints_done(c: Condition, obs: Observation, procs: Processes | None) -> Verdict:
    s = c.subject
    ids = inspections(obs.scenario) if s == ALL else [s]
    bad, seen = [], []
    for tid in ids:
        tv = obs.tasks.get(tid)
        if tv is None or tv.state in ("", "absent"):
            bad.append(f"{tid} not listed")
            continue
        want = tv.waypoints_total if c.value == ALL else c.value
        seen.append(f"{tid} {tv.waypoints_done}/{tv.waypoints_total} waypoints done")
        # all: a listed inspection with no waypoints counted yet is not complete.
        if tv.waypoints_done < want or (c.value == ALL and tv.waypoints_total == 0):
            bad.append(seen[-1])
    return obs.gcs_up and not bad, "; ".join(bad) or "; ".join(seen) + ("" if obs.gcs_up else " (GCS down)")


def _task_held(c: Condition, obs: Observation, procs: Processes | None) -> Verdict:
    holders = [a for a, v in obs.agents.items() if c.subject in v.queue]
    return len(holders) == c.value, f"{c.subject} held by {holders}"


def _executing(c: Condition, obs: Observation, procs: Processes | None) -> Verdict:
    s, v = c.subject, obs.agents[c.subject]
    cur = obs.executing(s)
    return cur == c.value, f"{s} executing {cur or 'nothing'} (queue {v.queue}, branch {v.branch or '?'})"


def _in_branch(c: Condition, obs: Observation, procs: Processes | None) -> Verdict:
    s, v = c.subject, obs.agents[c.subject]
    return v.branch == c.value, f"{s} in branch {v.branch or '?'} (last node {v.node or '?'})"


def _connected(c: Condition, obs: Observation, procs: Processes | None) -> Verdict:
    s, v = c.subject, obs.agents[c.subject]
    return obs.gcs_up and v.connected == c.value, f"{s} connected={v.connected}" + ("" if obs.gcs_up else " (GCS down)")


def _battery_enough(c: Condition, obs: Observation, procs: Processes | None) -> Verdict:
    s, v = c.subject, obs.agents[c.subject]
    return obs.gcs_up and v.battery_enough == c.value, f"{s} battery_enough={v.battery_enough}"


def _agent_logged(c: Condition, obs: Observation, procs: Processes | None) -> Verdict:
    s, v = c.subject, obs.agents[c.subject]
    hit = any(c.value in line for _, line in v.lines)
    return hit, f"{s} {'logged' if hit else 'has not logged'} {c.value!r}"


def _agent_queue(c: Condition, obs: Observation, procs: Processes | None) -> Verdict:
    s, v = c.subject, obs.agents[c.subject]
    return obs.gcs_up and queue_matches(v.queue, c.value), f"{s} queue {v.queue}"


def _idle(c: Condition, obs: Observation, procs: Processes | None) -> Verdict:
    s, v = c.subject, obs.agents[c.subject]
    return (not v.queue) == c.value, f"{s} queue {v.queue}"


def _vehicle(check_state: Callable[[Condition, Observation, Any, Vec3, str], Verdict]) -> Evaluator:
    """A telemetry condition: false until the vehicle has reported a position."""

    def evaluate(c: Condition, obs: Observation, procs: Processes | None) -> Verdict:
        st = obs.telemetry.states.get(c.subject)
        if st is None or st.position is None:
            return False, f"{c.subject}: no telemetry yet"
        pos = st.position
        return check_state(c, obs, st, pos, f"({pos[0]:.1f}, {pos[1]:.1f}, {pos[2]:.1f})")

    return evaluate


@_vehicle
def _landed_on(c: Condition, obs: Observation, st: Any, pos: Vec3, where: str) -> Verdict:
    tol = c.opts.get("tolerance", 1.0)
    near = any(horizontal_distance(pos, p) <= tol for p in place_points(obs.scenario, c.value))
    return st.on_ground and near, f"{c.subject} at {where}, {'on ground' if st.on_ground else 'in air'}"


@_vehicle
def _landed(c: Condition, obs: Observation, st: Any, pos: Vec3, where: str) -> Verdict:
    return st.on_ground == c.value, f"{c.subject} {'on ground' if st.on_ground else 'in air'} at {where}"


@_vehicle
def _in_air(c: Condition, obs: Observation, st: Any, pos: Vec3, where: str) -> Verdict:
    return (not st.on_ground) == c.value, f"{c.subject} {'on ground' if st.on_ground else 'in air'} at {where}"


@_vehicle
def _battery_below(c: Condition, obs: Observation, st: Any, pos: Vec3, where: str) -> Verdict:
    return st.battery is not None and st.battery < c.value, f"{c.subject} battery {st.battery}"


@_vehicle
def _battery_above(c: Condition, obs: Observation, st: Any, pos: Vec3, where: str) -> Verdict:
    return st.battery is not None and st.battery > c.value, f"{c.subject} battery {st.battery}"


@_vehicle
def _near(c: Condition, obs: Observation, st: Any, pos: Vec3, where: str) -> Verdict:
    target = obs.scenario.world.place(c.value) if isinstance(c.value, str) else tuple(c.value)
    tol = c.opts.get("tolerance", 2.0)
    d = horizontal_distance(pos, target)
    return d <= tol, f"{c.subject} at {where}, {d:.1f} m from {c.value}"


@_vehicle
def _alive(c: Condition, obs: Observation, st: Any, pos: Vec3, where: str) -> Verdict:
    return (not st.dead) == c.value, f"{c.subject} {'dead' if st.dead else 'alive'}"


def _gcs_logged_event(c: Condition, obs: Observation, procs: Processes | None) -> Verdict:
    match = c.opts.get("match") or {}
    for rec in obs.gcs_events:
        if rec.get("event") == c.value and all(str(rec.get(f)) == str(v) for f, v in match.items()):
            return True, f"GCS logged {c.value} at {rec.get('sim', '?')} s"
    return False, f"GCS has not logged {c.value} {match or ''}".strip()


def _gcs_logged_line(c: Condition, obs: Observation, procs: Processes | None) -> Verdict:
    hit = any(c.value in line for _, line in obs.gcs_lines)
    return hit, f"GCS {'logged' if hit else 'has not logged'} {c.value!r}"


def _process(problem: Callable[[Condition, _Process], str]) -> Evaluator:
    """A process condition: on the named process, or the GCS and every companion (`all`)."""

    def evaluate(c: Condition, obs: Observation, procs: Processes | None) -> Verdict:
        names = (["gcs"] + list(obs.scenario.agents)) if c.subject == ALL else [c.subject]
        bad = []
        for n in names:
            m = procs.procs.get(n) if procs else None
            if m is None:
                bad.append(f"{n} never started")
                continue
            seen = problem(c, m)
            if seen:
                bad.append(f"{n} {seen}")
        return not bad, "; ".join(bad) or f"{c.subject} {c.kind.split('_')[1]} {c.value}"

    return evaluate


@_process
def _process_exited(c: Condition, m: _Process) -> str:
    if m.running or m.returncode != c.value:
        return "still running" if m.running else f"exited with {m.returncode}"
    return ""


@_process
def _process_running(c: Condition, m: _Process) -> str:
    return "" if m.running == c.value else ("running" if m.running else "not running")


def _chaos_done(c: Condition, obs: Observation, procs: Processes | None) -> Verdict:
    return obs.chaos_done, obs.chaos_progress


# ------------------------------------------------------------------------- the registry

KINDS: dict[str, ConditionKind] = {k.name: k for k in (
    ConditionKind("all_of", "all", "all", None, _all_of, "every one of the listed conditions holds"),
    ConditionKind("any_of", "any", "any", None, _any_of, "at least one of the listed conditions holds"),
    ConditionKind("queue", "queue", "queue", _queues, _queues_are,
                  "the GCS's planned queue of each listed agent is exactly that list (* ? [ are patterns)"),
    ConditionKind("task_state", "task", "state", _task_state, _task_is,
                  "the GCS lists the task (or every task added: all) in that state, or final, known, absent"),
    ConditionKind("task_assigned", "task", "assigned", _holders, _task_held, "that many agents hold the task in their queues"),
    ConditionKind("waypoints_done", "task", "waypoints_done", _waypoint_count, _waypoints_done,
                  "the GCS counts at least N waypoints of the inspection done (all: every one; task: all, every inspection)"),
    ConditionKind("executing", "agent", "executing", _task_id, _executing, "the companion's tree is executing that task"),
    ConditionKind("branch", "agent", "branch", _branch, _in_branch, "the companion's tree is in that branch (from its console)"),
    ConditionKind("connected", "agent", "connected", _flag, _connected, "the GCS sees the agent connected (or not)"),
    ConditionKind("battery_enough", "agent", "battery_enough", _flag, _battery_enough,
                  "the GCS's battery-enough flag of the agent"),
    ConditionKind("log", "agent", "log", _console_text, _agent_logged, "the companion printed a console line containing the text"),
    ConditionKind("agent_queue", "agent", "queue", _task_queue, _agent_queue, "the GCS's planned queue of the agent is exactly that list"),
    ConditionKind("idle", "agent", "idle", _flag, _idle, "the GCS's planned queue of the agent is empty (or not)"),
    ConditionKind("landed_on", "vehicle", "landed_on", _place, _landed_on,
                  "on the ground within tolerance of a pad, a station, either, or the named one"),
    ConditionKind("landed", "vehicle", "landed", _flag, _landed, "the vehicle is on the ground (or not)"),
    ConditionKind("in_air", "vehicle", "in_air", _flag, _in_air, "the vehicle is in the air (or not)"),
    ConditionKind("battery_below", "vehicle", "battery_below", _fraction, _battery_below, "battery fraction below X"),
    ConditionKind("battery_above", "vehicle", "battery_above", _fraction, _battery_above, "battery fraction above X"),
    ConditionKind("near", "vehicle", "near", _point, _near, "horizontal distance to a named place or a point within tolerance"),
    ConditionKind("alive", "vehicle", "alive", _flag, _alive, "the vehicle's battery is not dead (or is)"),
    ConditionKind("gcs_event", "gcs_event", "gcs_event", _event_name, _gcs_logged_event,
                  "the GCS's journal has that event, with the fields of match"),
    ConditionKind("gcs_log", "gcs_log", "gcs_log", _console_text, _gcs_logged_line,
                  "the GCS printed a console line containing the text"),
    ConditionKind("process_exited", "process", "exited", _exit_code, _process_exited, "the process exited with that code"),
    ConditionKind("process_running", "process", "running", _flag, _process_running, "the process is running (or not)"),
    ConditionKind("chaos_done", "chaos", "chaos", None, _chaos_done,
                  "every fault of the chaos: section has been injected and undone"),
)}


def kinds_of(subject: str) -> dict[str, ConditionKind]:
    """The kinds a subject's mapping can name, by their key, in registry order."""
    return {k.key: k for k in KINDS.values() if k.subject == subject}


def _one_of(p: Parser, m: LDict, cl: int, subject: str) -> ConditionKind:
    """The one kind a subject's mapping names (agent: executing, vehicle: near, ...)."""
    kinds = kinds_of(subject)
    named = [k for k in m if k in kinds]
    if len(named) != 1:
        raise p.err(cl, f"{subject} condition: give exactly one of {', '.join(kinds)}")
    return kinds[named[0]]


# ------------------------------------------------------------------------- subjects


def _combination(subject: str) -> SubjectParser:
    def parse(p: Parser, m: LDict, cl: int) -> Condition:
        p.only(m, {subject}, "condition")
        items = m[subject]
        if not isinstance(items, list) or not items:
            raise p.err(cl, f"{subject}: expected a non-empty list of conditions")
        children = tuple(parse_condition(p, c, line_in(items, i, cl)) for i, c in enumerate(items))
        return Condition(kinds_of(subject)[subject].name, children=children, line=cl)

    return parse


def _queue_subject(p: Parser, m: LDict, cl: int) -> Condition:
    p.only(m, {"queue"}, "queue condition")
    return Condition("queue", value=_queues(p, m, "queue", ""), line=cl)


def _task_subject(p: Parser, m: LDict, cl: int) -> Condition:
    kinds = kinds_of("task")
    p.only(m, {"task", *kinds}, "task condition")
    tid = p.known_task(m["task"], cl, allow_all=True, allow_rogue=True)
    named = [k for k in m if k in kinds]
    if len(named) > 1:
        raise p.err(m.line_of(named[1]), f"task condition: give one of {', '.join(kinds)}, not {named[0]} and {named[1]}")
    kind = kinds[named[0] if named else "state"]  # no key: state, succeeded by default
    assert kind.parse is not None
    return Condition(kind.name, tid, kind.parse(p, m, kind.key, tid), line=cl)


def _agent_subject(p: Parser, m: LDict, cl: int) -> Condition:
    a = p.agent(m["agent"], cl, what="agent")
    p.only(m, {"agent", *kinds_of("agent")}, "agent condition")
    kind = _one_of(p, m, cl, "agent")
    assert kind.parse is not None
    return Condition(kind.name, a, kind.parse(p, m, kind.key, a), line=cl)


def _vehicle_subject(p: Parser, m: LDict, cl: int) -> Condition:
    a = p.agent(m["vehicle"], cl, what="vehicle")
    p.only(m, {"vehicle", "tolerance", *kinds_of("vehicle")}, "vehicle condition")
    kind = _one_of(p, m, cl, "vehicle")
    opts: dict[str, Any] = {}
    if "tolerance" in m:
        opts["tolerance"] = p.number(m, "tolerance", min=0, allow_zero=False)
    assert kind.parse is not None
    return Condition(kind.name, a, kind.parse(p, m, kind.key, a), opts, line=cl)


def _gcs_event_subject(p: Parser, m: LDict, cl: int) -> Condition:
    p.only(m, {"gcs_event", "match"}, "gcs_event condition")
    ev = _event_name(p, m, "gcs_event", "gcs")
    match = m.get("match", {})
    if not isinstance(match, dict):
        raise p.err(m.line_of("match"), "match: expected a mapping of field: value")
    return Condition("gcs_event", "gcs", ev, {"match": dict(match)}, line=cl)


def _gcs_log_subject(p: Parser, m: LDict, cl: int) -> Condition:
    p.only(m, {"gcs_log"}, "gcs_log condition")
    if not isinstance(m["gcs_log"], str) or not m["gcs_log"]:
        raise p.err(cl, "gcs_log: expected the text of a console line (a substring)")
    return Condition("gcs_log", "gcs", m["gcs_log"], line=cl)


def _process_subject(p: Parser, m: LDict, cl: int) -> Condition:
    p.only(m, {"process", *kinds_of("process")}, "process condition")
    proc = m["process"]
    if proc not in ("gcs", "stub", ALL) and proc not in p.agents:
        raise p.err(cl, f"unknown process {proc!r} (gcs, stub, all, or an agent id)")
    kind = _one_of(p, m, cl, "process")
    assert kind.parse is not None
    return Condition(kind.name, proc, kind.parse(p, m, kind.key, proc), line=cl)


def _chaos_subject(p: Parser, m: LDict, cl: int) -> Condition:
    p.only(m, {"chaos"}, "chaos condition")
    if not p.chaos:
        raise p.err(cl, "chaos condition: this scenario has no chaos: section")
    if m["chaos"] != "done":
        raise p.err(cl, f"chaos: the only state to wait for is done, got {m['chaos']!r}")
    return Condition("chaos_done", "chaos", "done", line=cl)


# The keys that say what a condition is about, in the order error messages list them.
SUBJECTS: dict[str, SubjectParser] = {
    "queue": _queue_subject,
    "task": _task_subject,
    "agent": _agent_subject,
    "vehicle": _vehicle_subject,
    "gcs_event": _gcs_event_subject,
    "gcs_log": _gcs_log_subject,
    "process": _process_subject,
    "chaos": _chaos_subject,
    "all": _combination("all"),
    "any": _combination("any"),
}


def parse_condition(p: Parser, v: Any, line: int) -> Condition:
    """A condition's mapping from the file, checked; raises ScenarioError."""
    m = p.mapping(v, line, "condition")
    subjects = [k for k in m if k in SUBJECTS]
    if not subjects:
        raise p.err(m.line, f"condition: expected one of {', '.join(SUBJECTS)}; got keys {', '.join(map(str, m)) or 'none'}")
    if "agent" in m:
        subject = "agent"  # `queue` is then a property of the agent
    elif len(subjects) > 1:
        raise p.err(m.line_of(subjects[1]), f"condition: one subject per condition, found {subjects[0]!r} and {subjects[1]!r}")
    else:
        subject = subjects[0]
    return SUBJECTS[subject](p, m, m.line_of(subject))


def check(cond: Condition, obs: Observation, procs: Processes | None = None) -> Verdict:
    """Whether the condition holds now, and what was seen (for the report)."""
    kind = KINDS.get(cond.kind)
    if kind is None:  # pragma: no cover - the loader refuses these
        return False, f"unknown condition {cond.kind}"
    if kind.per_vehicle and cond.subject == ALL:
        results = [check(replace(cond, subject=s), obs, procs) for s in obs.scenario.agents]
        bad = [r[1] for r in results if not r[0]]
        return not bad, "; ".join(bad) or f"all {cond.kind} {cond.value!r}"
    return kind.evaluate(cond, obs, procs)
