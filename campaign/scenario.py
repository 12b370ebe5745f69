"""Scenario files (`missions/*.yaml`): parsed and fully checked before anything starts.

A scenario is a header (world, fleet, policy, speedup, limits, invariants) and a timeline of
steps. Each step has an optional trigger (`at`, `after` or `wait_until`), then either one
action, an `expect`, or nothing (a pure wait). The format is documented in
docs/scenarios.md. Everything an operator could get wrong (invalid YAML, unknown keys,
unknown agents, tasks, humans, tools, places or actions, bad numbers) is refused here with
the file, the line and the reason, so a campaign never dies half-way on a typo.
"""

from __future__ import annotations

import random
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Callable

from acw import paths
from campaign.yamlmarks import LDict, LList, MarkedError, load as load_marked
from acw.config import (
    ConfigError,
    Fleet,
    FlightLayers,
    PlannerConfig,
    World,
    _load_yaml,
    load_fleet,
    load_planner,
    load_world,
    parse_planner,
    synthetic_fleet,
)
from acw.config import POLICIES
from acw.tasks import TaskError, TaskState, task_from_dict

ALL = "all"
LINKS = ("gcs", "autopilot", "all")
BATTERY_MODES = ("static", "pad", "anywhere", "never")
TASK_STATES = tuple(s.value for s in TaskState) + ("final", "absent", "known")
BRANCHES = ("Idle", "Recharge", "BackToStation", "Monitor", "Inspect", "DeliverTool", "DropTool", "Emergency")
PLACE_KINDS = ("pad", "station", "any")


class ScenarioError(ValueError):
    """A scenario file was refused: file, line and reason."""

    def __init__(self, file: str | Path, line: int, reason: str) -> None:
        self.file, self.line, self.reason = str(file), line, reason
        super().__init__(f"{self.file}:{line}: {reason}" if line else f"{self.file}: {reason}")


# --------------------------------------------------------------------------- model


@dataclass(frozen=True)
class Condition:
    """Something the runner can check at any moment against what it observes.

    kind is one of CONDITION_KINDS; `subject` the agent / vehicle / task / process it is
    about (or "all"); `value` the expected value; `opts` any extra options.
    """

    kind: str
    subject: str = ""
    value: Any = None
    opts: dict[str, Any] = field(default_factory=dict)
    children: tuple["Condition", ...] = ()
    line: int = 0

    def describe(self) -> str:
        if self.kind in ("all_of", "any_of"):
            joiner = " and " if self.kind == "all_of" else " or "
            return "(" + joiner.join(c.describe() for c in self.children) + ")"
        if self.kind == "queue":
            return "queues " + ", ".join(f"{a}={q}" for a, q in self.value.items())
        extra = "".join(f" {k}={v}" for k, v in self.opts.items())
        return f"{self.subject} {self.kind} {self.value!r}{extra}".strip()


@dataclass(frozen=True)
class Step:
    index: int
    line: int
    name: str = ""
    at: float | None = None  # absolute sim seconds since the run started
    after: float | None = None  # sim seconds after the previous step ended
    wait_until: Condition | None = None
    timeout: float = 120.0  # for wait_until
    action: str | None = None
    args: Any = None
    expect: tuple[Condition, ...] = ()
    within: float = 30.0  # an expectation may take this long to become true
    note: str = ""

    def describe(self) -> str:
        if self.name:
            return self.name
        if self.action:
            return f"{self.action} {_short(self.args)}"
        if self.expect:
            return "expect " + "; ".join(c.describe() for c in self.expect)
        if self.wait_until:
            return "wait until " + self.wait_until.describe()
        return "wait"


def _short(v: Any) -> str:
    text = str(v) if not isinstance(v, dict) else ", ".join(f"{k}={x}" for k, x in v.items())
    return text if len(text) <= 70 else text[:67] + "..."


@dataclass(frozen=True)
class Invariants:
    """Checked throughout a run (issue 7)."""

    no_empty_battery: bool = True
    min_separation: float | None = 0.5  # metres between airborne vehicles, away from pads
    pad_radius: float = 2.0  # near a pad or station vehicles may be closer
    no_task_lost: bool = True
    clean_exit: bool = True


@dataclass
class Scenario:
    name: str
    path: Path
    description: str
    world: World
    fleet: Fleet  # without a port offset; the runner adds one
    world_path: Path
    planner_path: Path
    planner: PlannerConfig
    policy: str
    speedup: float
    seed: int
    time_limit: float
    agents_start_at: float
    auto_permit_after: float | None
    invariants: Invariants
    steps: list[Step]
    agents: list[str]  # the fleet's vehicle ids, in order
    tasks: list[str]  # every task id the timeline adds (for "no acknowledged task lost")
    stub_options: dict[str, Any] = field(default_factory=dict)
    key: str = ""  # "" = a fresh key for the run
    # The header's `flight:` (keys of FlightLayers) and the planner config file's data with
    # it merged over the file's flight: section, which the runner writes to the run's
    # planner.yaml for every process. None: no `flight:`, the processes read planner_path.
    flight_override: dict[str, Any] | None = None
    planner_data: dict[str, Any] | None = None


# --------------------------------------------------------------------------- parser

HEADER_KEYS = {
    "name", "description", "world", "fleet", "vehicles", "synthetic_fleet", "planner_config",
    "flight", "policy", "speedup", "seed", "time_limit", "agents_start_at", "auto_permit_after",
    "invariants", "stub", "timeline",
}
TRIGGER_KEYS = {"at", "after", "wait_until", "timeout"}
STEP_META_KEYS = {"name", "note"}
EXPECT_KEYS = {"expect", "within"}

ACTIONS = (
    "add_task", "change_task", "cancel_task", "generate_tasks", "move_human", "permit",
    "set_battery", "battery_mode", "cut_link", "restore_link", "packet_loss",
    "kill_agent", "stop_agent", "start_agent", "restart_agent",
    "kill_gcs", "stop_gcs", "restart_gcs", "mission_over", "rogue_intake", "log",
)
CONDITION_KINDS = (
    "queue", "task", "agent", "vehicle", "gcs_event", "gcs_log", "process", "all", "any",
)
AGENT_PROPS = ("executing", "branch", "connected", "battery_enough", "log", "queue", "idle")
VEHICLE_PROPS = ("landed_on", "landed", "in_air", "battery_below", "battery_above", "near", "alive")
PROCESS_PROPS = ("exited", "running")


class _P:
    """Parser state: the file, the world/fleet for name checks, the tasks added so far."""

    def __init__(self, file: Path) -> None:
        self.file = file
        self.world: World | None = None
        self.agents: list[str] = []
        self.tasks: dict[str, str] = {}  # id -> type, in order of first addition
        self.rogue: set[str] = set()  # ids only ever sent by rogue_intake (must stay unknown)
        self.humans: set[str] = set()
        self.planner: PlannerConfig | None = None

    def err(self, line: int, reason: str) -> ScenarioError:
        return ScenarioError(self.file, line, reason)

    # typed getters -----------------------------------------------------------------------
    def number(self, m: LDict, key: str, *, min: float | None = None, allow_zero: bool = True) -> float:
        v = m[key]
        if isinstance(v, bool) or not isinstance(v, (int, float)) or v != v or v in (float("inf"), float("-inf")):
            raise self.err(m.line_of(key), f"{key}: expected a number, got {v!r}")
        if min is not None and (v < min or (not allow_zero and v == min)):
            raise self.err(m.line_of(key), f"{key}: must be {'>' if not allow_zero else '>='} {min:g}, got {v}")
        return float(v)

    def text(self, m: LDict, key: str) -> str:
        v = m[key]
        if not isinstance(v, str) or not v:
            raise self.err(m.line_of(key), f"{key}: expected a non-empty string, got {v!r}")
        return v

    def mapping(self, v: Any, line: int, what: str) -> LDict:
        if not isinstance(v, LDict):
            raise self.err(line, f"{what}: expected a mapping, got {_kind(v)}")
        return v

    def only(self, m: LDict, allowed: set[str] | tuple[str, ...], what: str) -> None:
        for k in m:
            if k not in allowed:
                raise self.err(m.line_of(k), f"{what}: unknown key {k!r} (allowed: {', '.join(sorted(allowed))})")

    def agent(self, v: Any, line: int, *, allow_all: bool = True, what: str = "agent") -> str:
        if v == ALL and allow_all:
            return ALL
        if not isinstance(v, str) or v not in self.agents:
            raise self.err(line, f"unknown {what} {v!r} (fleet: {', '.join(self.agents)})")
        return v

    def agents_list(self, v: Any, line: int, what: str = "vehicle") -> list[str]:
        if isinstance(v, list):
            if not v:
                raise self.err(line, f"{what}: expected at least one id")
            return [self.agent(x, _line(v, i, line), allow_all=False, what=what) for i, x in enumerate(v)]
        a = self.agent(v, line, what=what)
        return list(self.agents) if a == ALL else [a]

    def known_task(self, v: Any, line: int, *, allow_all: bool = False, allow_rogue: bool = False,
                   allow_pattern: bool = False) -> str:
        if (allow_all and v == ALL) or (allow_rogue and v in self.rogue):
            return v
        if allow_pattern and isinstance(v, str) and any(c in v for c in "*?["):
            return v  # e.g. recharge_* for the planner's own Recharge tasks
        if not isinstance(v, str) or v not in self.tasks:
            known = ", ".join(self.tasks) or "none yet"
            raise self.err(line, f"unknown task {v!r}: no earlier step adds it (known: {known})")
        return v


def _kind(v: Any) -> str:
    return {LDict: "a mapping", LList: "a list", str: "a string", bool: "a boolean"}.get(type(v), type(v).__name__)


def _line(container: Any, key: Any, default: int) -> int:
    if isinstance(container, LDict):
        return container.line_of(key)
    if isinstance(container, LList) and isinstance(key, int):
        return container.line_of(key)
    return default


def _resolve(value: str, scenario_file: Path) -> Path:
    """A path in a scenario: absolute, else relative to the scenario's folder, else the repo."""
    p = Path(value)
    if p.is_absolute():
        return p
    beside = scenario_file.parent / p
    return beside if beside.exists() else paths.ROOT / p


def load_scenario(path: str | Path) -> Scenario:
    """Read and check a scenario file; raises ScenarioError(file, line, reason)."""
    file = Path(path)
    try:
        text = file.read_text()
    except OSError as e:
        raise ScenarioError(file, 0, f"cannot read file: {e.strerror or e}") from None
    return parse_scenario(text, file)


def parse_scenario(text: str, file: str | Path = "<memory>") -> Scenario:
    file = Path(file)
    p = _P(file)
    try:
        data = load_marked(text)
    except MarkedError as e:
        raise p.err(e.line, e.reason) from None
    if data is None:
        raise p.err(1, "empty scenario file")
    h = p.mapping(data, 1, "scenario")
    p.only(h, HEADER_KEYS, "scenario header")
    try:
        return _parse(p, h, file)
    except MarkedError as e:
        raise p.err(e.line, e.reason) from None


def _config(p: _P, h: LDict, key: str, default: Path, loader: Callable[[Path], Any]) -> tuple[Path, Any]:
    path = _resolve(p.text(h, key), p.file) if key in h else default
    try:
        return path, loader(path)
    except ConfigError as e:
        raise p.err(h.line_of(key) if key in h else 1, f"{key}: {e}") from None


def _parse(p: _P, h: LDict, file: Path) -> Scenario:
    world_path, world = _config(p, h, "world", paths.DEFAULT_WORLD, load_world)
    p.world = world
    p.humans = set(world.humans)
    planner_path, planner = _config(p, h, "planner_config", paths.DEFAULT_PLANNER, load_planner)
    flight_override = planner_data = None
    if "flight" in h:
        planner, flight_override, planner_data = _flight(p, h, planner_path)
    p.planner = planner
    if "synthetic_fleet" in h:
        if "fleet" in h or "vehicles" in h:
            raise p.err(h.line_of("synthetic_fleet"), "synthetic_fleet replaces fleet and vehicles; give only one")
        n = h["synthetic_fleet"]
        if isinstance(n, bool) or not isinstance(n, int) or not 1 <= n <= 100:
            raise p.err(h.line_of("synthetic_fleet"), f"synthetic_fleet: expected a number of vehicles 1..100, got {n!r}")
        fleet = synthetic_fleet(world, n)
    else:
        _, fleet = _config(p, h, "fleet", paths.DEFAULT_FLEET, lambda f: load_fleet(f, world))
    if "vehicles" in h:
        ids = h["vehicles"]
        line = h.line_of("vehicles")
        if not isinstance(ids, list) or not ids:
            raise p.err(line, "vehicles: expected a non-empty list of vehicle ids from the fleet")
        known = fleet.ids()
        for i, vid in enumerate(ids):
            if vid not in known:
                raise p.err(_line(ids, i, line), f"unknown vehicle {vid!r} (fleet: {', '.join(known)})")
        # The run's fleet file lists only these (in fleet order), so they are renumbered
        # from PX4 instance 0 there; the runner reads that file back.
        from dataclasses import replace as _replace

        fleet = _replace(fleet, vehicles=tuple(v for v in fleet.vehicles if v.id in ids))
    p.agents = fleet.ids()

    policy = p.text(h, "policy") if "policy" in h else planner.policy
    if policy not in POLICIES:
        raise p.err(h.line_of("policy"), f"unknown policy {policy!r} (choose from {', '.join(POLICIES)})")
    speedup = p.number(h, "speedup", min=0, allow_zero=False) if "speedup" in h else 10.0
    seed = 0
    if "seed" in h:
        if isinstance(h["seed"], bool) or not isinstance(h["seed"], int):
            raise p.err(h.line_of("seed"), f"seed: expected an integer, got {h['seed']!r}")
        seed = h["seed"]
    time_limit = p.number(h, "time_limit", min=0, allow_zero=False) if "time_limit" in h else 900.0
    agents_start_at = p.number(h, "agents_start_at", min=0) if "agents_start_at" in h else 0.0
    auto_permit = None
    if h.get("auto_permit_after") is not None:
        auto_permit = p.number(h, "auto_permit_after", min=0)
    invariants = _invariants(p, h)
    stub = {}
    if "stub" in h:
        s = p.mapping(h["stub"], h.line_of("stub"), "stub")
        p.only(s, {"battery_mode", "packet_loss"}, "stub")
        if "battery_mode" in s and s["battery_mode"] not in BATTERY_MODES:
            raise p.err(s.line_of("battery_mode"), f"stub.battery_mode: unknown mode {s['battery_mode']!r} (choose from {', '.join(BATTERY_MODES)})")
        if "packet_loss" in s:
            v = p.number(s, "packet_loss", min=0)
            if v > 100:
                raise p.err(s.line_of("packet_loss"), "stub.packet_loss: a percentage 0..100")
        stub = dict(s)
    if "timeline" not in h:
        raise p.err(h.line, "missing key 'timeline' (the list of steps)")
    tl = h["timeline"]
    if not isinstance(tl, LList) or not tl:
        raise p.err(h.line_of("timeline"), "timeline: expected a non-empty list of steps")
    steps: list[Step] = []
    rng = random.Random(seed)
    for i, raw in enumerate(tl):
        steps.extend(_step(p, raw, tl.line_of(i), len(steps), rng))
    name = p.text(h, "name") if "name" in h else file.stem
    desc = h.get("description") or ""
    if not isinstance(desc, str):
        raise p.err(h.line_of("description"), "description: expected text")
    return Scenario(
        name=name, path=file, description=desc.strip(), world=world, fleet=fleet, world_path=world_path,
        planner_path=planner_path, planner=planner, policy=policy, speedup=speedup, seed=seed,
        time_limit=time_limit, agents_start_at=agents_start_at, auto_permit_after=auto_permit,
        invariants=invariants, steps=steps, agents=p.agents, tasks=list(p.tasks), stub_options=stub,
        flight_override=flight_override, planner_data=planner_data,
    )


FLIGHT_KEYS = tuple(FlightLayers.__dataclass_fields__)


def planner_with_flight(planner_path: Path, flight: dict[str, Any]) -> dict[str, Any]:
    """The planner config file's data with `flight` merged over its flight: section (every
    other section exactly as in the file)."""
    raw = _load_yaml(planner_path)
    data = dict(raw) if isinstance(raw, dict) else {}
    section = data.get("flight")
    data["flight"] = {**(section if isinstance(section, dict) else {}), **flight}
    return data


def _flight(p: _P, h: LDict, planner_path: Path) -> tuple[PlannerConfig, dict[str, Any], dict[str, Any]]:
    """`flight:` in the header: overrides of the planner config's flight: section, checked by
    the planner config's own parser (acw.config.parse_planner) on the merged data."""
    line = h.line_of("flight")
    m = p.mapping(h["flight"], line, "flight")
    override = dict(m)  # plain values (safe_dump refuses LDict)
    try:
        data = planner_with_flight(planner_path, override)
        planner = parse_planner(data, planner_path)
    except ConfigError as e:
        key = e.key.split(".")
        sub = key[1] if key[0] == "flight" and len(key) > 1 else key[0]
        if sub in m:
            raise p.err(m.line_of(sub), f"flight.{sub}: {e.problem}") from None
        if sub in FLIGHT_KEYS:  # e.g. the file's spacing too small for the count given here
            raise p.err(line, f"flight.{sub} (from {planner_path}): {e.problem}") from None
        raise p.err(line, f"flight: {e}") from None
    return planner, override, data


def _invariants(p: _P, h: LDict) -> Invariants:
    if "invariants" not in h:
        return Invariants()
    m = p.mapping(h["invariants"], h.line_of("invariants"), "invariants")
    p.only(m, set(Invariants.__dataclass_fields__), "invariants")
    kw: dict[str, Any] = {}
    for k in ("no_empty_battery", "no_task_lost", "clean_exit"):
        if k in m:
            if not isinstance(m[k], bool):
                raise p.err(m.line_of(k), f"invariants.{k}: expected true or false, got {m[k]!r}")
            kw[k] = m[k]
    if "min_separation" in m:
        kw["min_separation"] = None if m["min_separation"] is None else p.number(m, "min_separation", min=0)
    if "pad_radius" in m:
        kw["pad_radius"] = p.number(m, "pad_radius", min=0)
    return Invariants(**kw)


# --------------------------------------------------------------------------- steps


def _step(p: _P, raw: Any, line: int, index: int, rng: random.Random) -> list[Step]:
    m = p.mapping(raw, line, "step")
    actions = [k for k in m if k in ACTIONS]
    allowed = TRIGGER_KEYS | STEP_META_KEYS | EXPECT_KEYS | set(ACTIONS)
    for k in m:
        if k not in allowed:
            hint = _close(k, ACTIONS + tuple(TRIGGER_KEYS | EXPECT_KEYS | STEP_META_KEYS))
            raise p.err(m.line_of(k), f"unknown action or step key {k!r}" + (f" (did you mean {hint!r}?)" if hint else "")
                        + f"; actions: {', '.join(ACTIONS)}")
    if len(actions) > 1:
        raise p.err(m.line_of(actions[1]), f"one action per step, found {actions[0]!r} and {actions[1]!r}")
    if actions and "expect" in m:
        raise p.err(m.line_of("expect"), "a step has either an action or an expect; split it in two steps")
    triggers = [k for k in ("at", "after", "wait_until") if k in m]
    if len(triggers) > 1:
        raise p.err(m.line_of(triggers[1]), f"one trigger per step, found {triggers[0]!r} and {triggers[1]!r}")
    if not actions and "expect" not in m and not triggers:
        raise p.err(m.line, "empty step: give an action, an expect or a trigger")
    kw: dict[str, Any] = {"index": index, "line": m.line}
    if "name" in m:
        kw["name"] = p.text(m, "name")
    if "note" in m:
        kw["note"] = str(m["note"]).strip()
    if "at" in m:
        kw["at"] = p.number(m, "at", min=0)
    if "after" in m:
        kw["after"] = p.number(m, "after", min=0)
    if "wait_until" in m:
        kw["wait_until"] = _condition(p, m["wait_until"], m.line_of("wait_until"))
    if "timeout" in m:
        if "wait_until" not in m:
            raise p.err(m.line_of("timeout"), "timeout applies to wait_until only (expect uses within)")
        kw["timeout"] = p.number(m, "timeout", min=0, allow_zero=False)
    if "within" in m:
        if "expect" not in m:
            raise p.err(m.line_of("within"), "within applies to expect only (wait_until uses timeout)")
        kw["within"] = p.number(m, "within", min=0)
    if "expect" in m:
        e = m["expect"]
        el = m.line_of("expect")
        conds = [_condition(p, c, _line(e, i, el)) for i, c in enumerate(e)] if isinstance(e, list) else [_condition(p, e, el)]
        if not conds:
            raise p.err(el, "expect: expected a condition or a list of conditions")
        kw["expect"] = tuple(conds)
    if not actions:
        return [Step(**kw)]
    action = actions[0]
    aline = m.line_of(action)
    if action == "generate_tasks":
        return _generate(p, m[action], aline, kw, rng)
    kw["action"] = action
    kw["args"] = _action(p, action, m[action], aline)
    return [Step(**kw)]


def _close(word: str, choices: tuple[str, ...]) -> str:
    import difflib

    best = difflib.get_close_matches(str(word), choices, n=1, cutoff=0.75)
    return best[0] if best else ""


def _task(p: _P, v: Any, line: int, *, change: bool = False) -> dict[str, Any]:
    m = p.mapping(v, line, "task")
    try:
        task = task_from_dict(dict(m), p.world, max_monitor_number=p.planner.max_monitor_number)
    except TaskError as e:
        raise p.err(_task_error_line(m, str(e)), f"invalid task: {e}") from None
    if change and task.id not in p.tasks:
        raise p.err(m.line_of("id"), f"change_task: unknown task {task.id!r}: no earlier step adds it (use add_task)")
    p.tasks.setdefault(task.id, task.type.value)
    p.tasks[task.id] = task.type.value
    return task.to_dict()


def _task_error_line(m: LDict, message: str) -> int:
    for k in m:
        if repr(k) in message or f"'{m[k]}'" in message or f" {k} " in message or message.startswith(str(k)):
            return m.line_of(k)
    return m.line


def _action(p: _P, action: str, v: Any, line: int) -> Any:
    if action in ("add_task", "change_task"):
        if isinstance(v, list):
            if not v:
                raise p.err(line, f"{action}: expected a task or a non-empty list of tasks")
            return [_task(p, t, _line(v, i, line), change=action == "change_task") for i, t in enumerate(v)]
        return [_task(p, v, line, change=action == "change_task")]
    if action == "cancel_task":
        return p.known_task(v, line)
    if action == "move_human":
        m = p.mapping(v, line, action)
        p.only(m, {"human", "to"}, action)
        h = m.get("human")
        if h not in p.humans:
            raise p.err(m.line_of("human"), f"move_human: unknown human {h!r} (known: {', '.join(sorted(p.humans))})")
        to = m.get("to")
        if not (isinstance(to, list) and len(to) == 3 and all(isinstance(c, (int, float)) and not isinstance(c, bool) for c in to)):
            raise p.err(m.line_of("to"), f"move_human: to: expected [x, y, z], got {to!r}")
        if not p.world.in_bounds(tuple(float(c) for c in to)):
            raise p.err(m.line_of("to"), f"move_human: {to} is outside the world's bounds")
        return {"human": h, "to": [float(c) for c in to]}
    if action == "permit":
        return p.agent(v, line, allow_all=False)
    if action == "set_battery":
        m = p.mapping(v, line, action)
        p.only(m, {"vehicle", "level"}, action)
        level = p.number(m, "level", min=0) if "level" in m else None
        if level is None or level > 1:
            raise p.err(m.line_of("level"), "set_battery: level: a fraction 0..1 is required")
        return {"vehicles": p.agents_list(m.get("vehicle", ALL), m.line_of("vehicle")), "level": level}
    if action == "battery_mode":
        m = p.mapping(v, line, action)
        p.only(m, {"vehicle", "mode", "drain_scale", "charge_per_s"}, action)
        if m.get("mode") not in BATTERY_MODES:
            raise p.err(m.line_of("mode"), f"battery_mode: unknown mode {m.get('mode')!r} (choose from {', '.join(BATTERY_MODES)})")
        out: dict[str, Any] = {"vehicles": p.agents_list(m.get("vehicle", ALL), m.line_of("vehicle")), "mode": m["mode"]}
        for k in ("drain_scale", "charge_per_s"):
            if k in m:
                out[k] = p.number(m, k, min=0)
        return out
    if action in ("cut_link", "restore_link"):
        if isinstance(v, str):
            return {"vehicles": p.agents_list(v, line), "link": "gcs"}
        m = p.mapping(v, line, action)
        p.only(m, {"vehicle", "link"}, action)
        link = m.get("link", "gcs")
        if link not in LINKS:
            raise p.err(m.line_of("link"), f"{action}: unknown link {link!r} (choose from {', '.join(LINKS)})")
        return {"vehicles": p.agents_list(m.get("vehicle", ALL), m.line_of("vehicle")), "link": link}
    if action == "packet_loss":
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
    if action in ("kill_agent", "stop_agent", "start_agent", "restart_agent"):
        return p.agents_list(v, line, "agent")
    if action in ("kill_gcs", "stop_gcs", "restart_gcs", "mission_over"):
        if v not in (True, None):
            raise p.err(line, f"{action}: takes no arguments (write `{action}: true`)")
        return True
    if action == "rogue_intake":
        m = p.mapping(v, line, action)
        p.only(m, {"task", "signing"}, action)
        signing = m.get("signing", "none")
        if signing not in ("none", "wrong_key"):
            raise p.err(m.line_of("signing"), f"rogue_intake: signing must be none or wrong_key, got {signing!r}")
        tm = p.mapping(m.get("task"), m.line_of("task"), "rogue_intake.task")
        try:
            task = task_from_dict(dict(tm), p.world)
        except TaskError as e:
            raise p.err(tm.line, f"invalid task: {e}") from None
        # Not added to p.tasks: the GCS must never know it.
        if task.id in p.tasks:
            raise p.err(tm.line_of("id"), f"rogue_intake: {task.id!r} is a real task of this scenario; use another id")
        p.rogue.add(task.id)
        return {"task": task.to_dict(), "signing": signing}
    if action == "log":
        return str(v)
    raise p.err(line, f"unknown action {action!r}")  # pragma: no cover - ACTIONS is exhaustive


def _generate(p: _P, v: Any, line: int, kw: dict[str, Any], rng: random.Random) -> list[Step]:
    """`generate_tasks`: N tasks `every` sim seconds, deterministic from the scenario's seed."""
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
    w = p.world
    tools = sorted(w.tools)
    humans = sorted(w.humans)
    lo, hi = w.bounds_min, w.bounds_max
    steps = []
    for n in range(count):
        tid = f"{prefix}{n + 1}"
        if tid in p.tasks:
            raise p.err(m.line_of("prefix"), f"generate_tasks: id {tid!r} is already used; choose another prefix")
        ttype = types[n % len(types)]
        if ttype == "inspect":
            k = rng.randint(1, 6)
            wps = [[round(rng.uniform(max(lo[0], -25), min(hi[0], 25)), 1),
                    round(rng.uniform(max(lo[1], -10), min(hi[1], 35)), 1), 3.0] for _ in range(k)]
            d = {"id": tid, "type": "inspect", "waypoints": wps}
        elif ttype == "deliver":
            d = {"id": tid, "type": "deliver", "tool": rng.choice(tools), "human": rng.choice(humans)}
        else:
            d = {"id": tid, "type": "monitor", "human": rng.choice(humans), "distance": 2.0, "number": rng.randint(1, 3)}
        task = task_from_dict(d, w, max_monitor_number=p.planner.max_monitor_number)
        p.tasks[tid] = ttype
        step_kw = dict(kw)
        step_kw["index"] = kw["index"] + n
        if n > 0:
            step_kw.pop("at", None)
            step_kw.pop("wait_until", None)
            step_kw["after"] = every
        step_kw["name"] = f"{kw.get('name') or 'generate'} {tid}"
        steps.append(Step(action="add_task", args=[task.to_dict()], **step_kw))
    return steps


# --------------------------------------------------------------------------- conditions


def _condition(p: _P, v: Any, line: int) -> Condition:
    m = p.mapping(v, line, "condition")
    kinds = [k for k in m if k in CONDITION_KINDS]
    if not kinds:
        raise p.err(m.line, f"condition: expected one of {', '.join(CONDITION_KINDS)}; got keys {', '.join(map(str, m)) or 'none'}")
    if "agent" in m:
        kind = "agent"  # `queue` is then a property of the agent
    elif len(kinds) > 1:
        raise p.err(m.line_of(kinds[1]), f"condition: one subject per condition, found {kinds[0]!r} and {kinds[1]!r}")
    else:
        kind = kinds[0]
    cl = m.line_of(kind)
    if kind in ("all", "any"):
        p.only(m, {kind}, "condition")
        items = m[kind]
        if not isinstance(items, list) or not items:
            raise p.err(cl, f"{kind}: expected a non-empty list of conditions")
        children = tuple(_condition(p, c, _line(items, i, cl)) for i, c in enumerate(items))
        return Condition("all_of" if kind == "all" else "any_of", children=children, line=cl)
    if kind == "queue":
        p.only(m, {"queue"}, "queue condition")
        q = p.mapping(m["queue"], cl, "queue")
        out = {}
        for a, tasks in q.items():
            p.agent(a, q.line_of(a), allow_all=False)
            if not isinstance(tasks, list):
                raise p.err(q.line_of(a), f"queue of {a}: expected a list of task ids, got {_kind(tasks)}")
            out[a] = [p.known_task(t, _line(tasks, i, q.line_of(a)), allow_pattern=True) for i, t in enumerate(tasks)]
        return Condition("queue", value=out, line=cl)
    if kind == "task":
        p.only(m, {"task", "state", "assigned"}, "task condition")
        tid = p.known_task(m["task"], cl, allow_all=True, allow_rogue=True)
        if "assigned" in m:
            if "state" in m:
                raise p.err(m.line_of("assigned"), "task condition: give state or assigned, not both")
            n = m["assigned"]
            if isinstance(n, bool) or not isinstance(n, int) or n < 0:
                raise p.err(m.line_of("assigned"), f"assigned: expected a number of agents, got {n!r}")
            return Condition("task_assigned", tid, n, line=cl)
        state = m.get("state", "succeeded")
        if state not in TASK_STATES:
            raise p.err(m.line_of("state"), f"unknown task state {state!r} (choose from {', '.join(TASK_STATES)})")
        if tid in p.rogue and state != "absent":
            raise p.err(m.line_of("state"), f"{tid!r} is sent only by rogue_intake: the only state to expect is absent")
        return Condition("task_state", tid, state, line=cl)
    if kind == "agent":
        a = p.agent(m["agent"], cl, what="agent")
        props = [k for k in m if k != "agent"]
        p.only(m, {"agent", *AGENT_PROPS}, "agent condition")
        if len(props) != 1:
            raise p.err(cl, f"agent condition: give exactly one of {', '.join(AGENT_PROPS)}")
        prop = props[0]
        val = m[prop]
        pl = m.line_of(prop)
        if prop == "executing":
            val = p.known_task(val, pl)
        elif prop == "branch":
            if val not in BRANCHES:
                raise p.err(pl, f"unknown tree branch {val!r} (choose from {', '.join(BRANCHES)})")
        elif prop in ("connected", "battery_enough", "idle"):
            if not isinstance(val, bool):
                raise p.err(pl, f"{prop}: expected true or false, got {val!r}")
        elif prop == "log":
            if not isinstance(val, str) or not val:
                raise p.err(pl, "log: expected the text of a console line (a substring)")
        elif prop == "queue":
            if not isinstance(val, list):
                raise p.err(pl, "queue: expected a list of task ids")
            val = [p.known_task(t, _line(val, i, pl), allow_pattern=True) for i, t in enumerate(val)]
            prop = "agent_queue"
        return Condition(prop, a, val, line=cl)
    if kind == "vehicle":
        a = p.agent(m["vehicle"], cl, what="vehicle")
        p.only(m, {"vehicle", "tolerance", *VEHICLE_PROPS}, "vehicle condition")
        props = [k for k in m if k in VEHICLE_PROPS]
        if len(props) != 1:
            raise p.err(cl, f"vehicle condition: give exactly one of {', '.join(VEHICLE_PROPS)}")
        prop = props[0]
        val = m[prop]
        pl = m.line_of(prop)
        opts: dict[str, Any] = {}
        if "tolerance" in m:
            opts["tolerance"] = p.number(m, "tolerance", min=0, allow_zero=False)
        if prop == "landed_on":
            if val not in PLACE_KINDS and val not in p.world.charging_pads and val not in p.world.parking_stations:
                raise p.err(pl, f"landed_on: unknown place {val!r} (pad, station, any, or a pad or station name)")
        elif prop in ("battery_below", "battery_above"):
            val = p.number(m, prop, min=0)
            if val > 1:
                raise p.err(pl, f"{prop}: a fraction 0..1, got {val:g}")
        elif prop == "near":
            if isinstance(val, str):
                try:
                    p.world.place(val)
                except KeyError:
                    raise p.err(pl, f"near: unknown place {val!r}") from None
            elif not (isinstance(val, list) and len(val) == 3 and all(isinstance(c, (int, float)) for c in val)):
                raise p.err(pl, f"near: expected a place name or [x, y, z], got {val!r}")
        elif not isinstance(val, bool):
            raise p.err(pl, f"{prop}: expected true or false, got {val!r}")
        return Condition(prop, a, val, opts, line=cl)
    if kind == "gcs_event":
        p.only(m, {"gcs_event", "match"}, "gcs_event condition")
        ev = m["gcs_event"]
        if not isinstance(ev, str) or not ev:
            raise p.err(cl, "gcs_event: expected an event name")
        match = m.get("match", {})
        if not isinstance(match, dict):
            raise p.err(m.line_of("match"), "match: expected a mapping of field: value")
        return Condition("gcs_event", "gcs", ev, {"match": dict(match)}, line=cl)
    if kind == "gcs_log":
        p.only(m, {"gcs_log"}, "gcs_log condition")
        if not isinstance(m["gcs_log"], str) or not m["gcs_log"]:
            raise p.err(cl, "gcs_log: expected the text of a console line (a substring)")
        return Condition("gcs_log", "gcs", m["gcs_log"], line=cl)
    # process
    p.only(m, {"process", *PROCESS_PROPS}, "process condition")
    proc = m["process"]
    if proc not in ("gcs", "stub", ALL) and proc not in p.agents:
        raise p.err(cl, f"unknown process {proc!r} (gcs, stub, all, or an agent id)")
    props = [k for k in m if k in PROCESS_PROPS]
    if len(props) != 1:
        raise p.err(cl, "process condition: give exactly one of exited, running")
    prop = props[0]
    val = m[prop]
    if prop == "exited" and (isinstance(val, bool) or not isinstance(val, int)):
        raise p.err(m.line_of(prop), f"exited: expected an exit code, got {val!r}")
    if prop == "running" and not isinstance(val, bool):
        raise p.err(m.line_of(prop), f"running: expected true or false, got {val!r}")
    return Condition("process_" + prop, proc, val, line=cl)
