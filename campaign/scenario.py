"""Scenario files (`missions/*.yaml`): parsed and fully checked before anything starts.

A scenario is a header (world, fleet, policy, speedup, limits, invariants) and a timeline of
steps. Each step has an optional trigger (`at`, `after` or `wait_until`), then either one
action, an `expect`, or nothing (a pure wait). The format is documented in
docs/scenarios.md. Everything an operator could get wrong (invalid YAML, unknown keys,
unknown agents, tasks, humans, tools, places or actions, bad numbers) is refused here with
the file, the line and the reason, so a campaign never dies half-way on a typo.
"""

from __future__ import annotations

import difflib
import random
from collections.abc import Callable
from dataclasses import replace
from pathlib import Path
from typing import Any

from acw import paths
from acw.config import (
    POLICIES,
    ConfigError,
    FlightLayers,
    PlannerConfig,
    _load_yaml,
    load_fleet,
    load_planner,
    load_world,
    parse_planner,
    synthetic_fleet,
)
from campaign.actions import ACTIONS, BATTERY_MODES, Expansion, parse_action
from campaign.chaos import number_steps, parse_chaos
from campaign.conditions import parse_condition
from campaign.model import (
    ALL,
    DEFAULT_HUMAN_DISTANCE,
    Condition,
    Invariants,
    Scenario,
    ScenarioError,
    ScenarioStep,
)
from campaign.parsing import Parser, line_in
from campaign.yamlmarks import LDict, LList, MarkedError
from campaign.yamlmarks import load as load_marked

__all__ = [
    "ALL", "Condition", "Invariants", "Scenario", "ScenarioError", "ScenarioStep",
    "load_scenario", "parse_scenario", "planner_with_flight",
]

HEADER_KEYS = {
    "name", "description", "world", "fleet", "vehicles", "synthetic_fleet", "planner_config",
    "flight", "shared_pads", "policy", "speedup", "seed", "time_limit", "agents_start_at", "auto_permit_after",
    "invariants", "stub", "timeline", "chaos",
}
TRIGGER_KEYS = {"at", "after", "wait_until", "timeout"}
STEP_META_KEYS = {"name", "note"}
EXPECT_KEYS = {"expect", "within"}


def _resolve(value: str, scenario_file: Path) -> Path:
    """A path in a scenario: absolute, else relative to the scenario's folder, else the repo."""
    p = Path(value)
    if p.is_absolute():
        return p
    beside = scenario_file.parent / p
    return beside if beside.exists() else paths.ROOT / p


def load_scenario(path: str | Path, seed: int | None = None) -> Scenario:
    """Read and check a scenario file; raises ScenarioError(file, line, reason).

    `seed` replaces the header's `seed:` (acw campaign --seed / --repeat): what is drawn
    from it (generate_tasks, the chaos section, the relay's loss) is drawn for that seed."""
    file = Path(path)
    try:
        text = file.read_text()
    except OSError as e:
        raise ScenarioError(file, 0, f"cannot read file: {e.strerror or e}") from None
    return parse_scenario(text, file, seed=seed)


def parse_scenario(text: str, file: str | Path = "<memory>", seed: int | None = None) -> Scenario:
    file = Path(file)
    p = Parser(file)
    try:
        data = load_marked(text)
    except MarkedError as e:
        raise p.err(e.line, e.reason) from None
    if data is None:
        raise p.err(1, "empty scenario file")
    h = p.mapping(data, 1, "scenario")
    p.only(h, HEADER_KEYS, "scenario header")
    try:
        return _parse(p, h, file, seed)
    except MarkedError as e:
        raise p.err(e.line, e.reason) from None


def _config(p: Parser, h: LDict, key: str, default: Path, loader: Callable[[Path], Any]) -> tuple[Path, Any]:
    path = _resolve(p.text(h, key), p.file) if key in h else default
    try:
        return path, loader(path)
    except ConfigError as e:
        raise p.err(h.line_of(key) if key in h else 1, f"{key}: {e}") from None


def _parse(p: Parser, h: LDict, file: Path, seed_override: int | None) -> Scenario:
    world_path, world = _config(p, h, "world", paths.DEFAULT_WORLD, load_world)
    p.world = world
    p.humans = set(world.humans)
    planner_path, planner = _config(p, h, "planner_config", paths.DEFAULT_PLANNER, load_planner)
    flight_override = planner_data = None
    if "flight" in h:
        planner, flight_override, planner_data = _flight(p, h, planner_path)
    if "shared_pads" in h:
        planner, planner_data = _shared_pads(p, h, planner_path, planner_data)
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
                raise p.err(line_in(ids, i, line), f"unknown vehicle {vid!r} (fleet: {', '.join(known)})")
        # The run's fleet file lists only these (in fleet order), so they are renumbered
        # from PX4 instance 0 there; the runner reads that file back.
        fleet = replace(fleet, vehicles=tuple(v for v in fleet.vehicles if v.id in ids))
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
    if seed_override is not None:
        seed = seed_override
    time_limit = p.number(h, "time_limit", min=0, allow_zero=False) if "time_limit" in h else 900.0
    agents_start_at = p.number(h, "agents_start_at", min=0) if "agents_start_at" in h else 0.0
    auto_permit = None
    if h.get("auto_permit_after") is not None:
        auto_permit = p.number(h, "auto_permit_after", min=0)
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
    steps: list[ScenarioStep] = []
    p.rng = random.Random(seed)
    p.chaos = "chaos" in h
    for i, raw in enumerate(tl):
        steps.extend(_step(p, raw, tl.line_of(i), len(steps)))
    chaos = None
    if "chaos" in h:
        chaos = parse_chaos(p, h["chaos"], h.line_of("chaos"), seed=seed, time_limit=time_limit,
                            agents_start_at=agents_start_at, base_loss=float(stub.get("packet_loss", 0)))
        chaos = number_steps(chaos, len(steps))
        _chaos_before_mission_over(p, steps)
    invariants = _invariants(p, h, steps + (chaos.steps if chaos else []))
    name = p.text(h, "name") if "name" in h else file.stem
    desc = h.get("description") or ""
    if not isinstance(desc, str):
        raise p.err(h.line_of("description"), "description: expected text")
    return Scenario(
        name=name, path=file, description=desc.strip(), world=world, fleet=fleet, world_path=world_path,
        planner_path=planner_path, planner=planner, policy=policy, speedup=speedup, seed=seed,
        time_limit=time_limit, agents_start_at=agents_start_at, auto_permit_after=auto_permit,
        invariants=invariants, steps=steps, agents=p.agents, tasks=list(p.tasks), stub_options=stub,
        flight_override=flight_override, planner_data=planner_data, chaos=chaos,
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


def _flight(p: Parser, h: LDict, planner_path: Path) -> tuple[PlannerConfig, dict[str, Any], dict[str, Any]]:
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


def _shared_pads(p: Parser, h: LDict, planner_path: Path,
                 data: dict[str, Any] | None) -> tuple[PlannerConfig, dict[str, Any]]:
    """`shared_pads:` in the header: the planner config's shared_pads for this scenario (more
    vehicles than pads, docs/planner.md "Pads"), merged over the file's data (or over the
    `flight:` merge)."""
    line = h.line_of("shared_pads")
    if not isinstance(h["shared_pads"], bool):
        raise p.err(line, f"shared_pads: expected true or false, got {h['shared_pads']!r}")
    raw = data if data is not None else _load_yaml(planner_path)
    merged = {**(raw if isinstance(raw, dict) else {}), "shared_pads": h["shared_pads"]}
    try:
        return parse_planner(merged, planner_path), merged
    except ConfigError as e:
        raise p.err(line, f"shared_pads (with {planner_path}): {e}") from None


def _invariants(p: Parser, h: LDict, steps: list[ScenarioStep]) -> Invariants:
    kw: dict[str, Any] = {}
    m = p.mapping(h["invariants"], h.line_of("invariants"), "invariants") if "invariants" in h else LDict()
    p.only(m, set(Invariants.__dataclass_fields__), "invariants")
    for k in ("no_empty_battery", "no_task_lost", "clean_exit", "clearance", "no_image_repeated"):
        if k in m:
            if not isinstance(m[k], bool):
                raise p.err(m.line_of(k), f"invariants.{k}: expected true or false, got {m[k]!r}")
            kw[k] = m[k]
    if "min_separation" in m:
        kw["min_separation"] = None if m["min_separation"] is None else p.number(m, "min_separation", min=0)
    if "pad_radius" in m:
        kw["pad_radius"] = p.number(m, "pad_radius", min=0)
    # The distance to keep from a human: the scenario's own monitoring distance (the closest
    # any monitoring task asks drones to stay), less the tolerance the companion flies to a
    # human's slot with (half of near_human_extra, onboard GoNearHuman).
    if "min_human_distance" in m:
        v = m["min_human_distance"]
        kw["min_human_distance"] = None if v is None else p.number(m, "min_human_distance", min=0, allow_zero=False)
    else:
        kw["min_human_distance"] = monitoring_distance(steps)
    if "handover_grace" in m:
        kw["handover_grace"] = p.number(m, "handover_grace", min=0)
    if "human_tolerance" in m:
        kw["human_tolerance"] = p.number(m, "human_tolerance", min=0)
    else:
        kw["human_tolerance"] = p.the_planner.thresholds.near_human_extra / 2
    dist, tol = kw["min_human_distance"], kw["human_tolerance"]
    if dist is not None and tol >= dist:
        given = [k for k in ("human_tolerance", "min_human_distance") if k in m]
        line = m.line_of(given[0]) if given else (h.line_of("invariants") if "invariants" in h else 1)
        where = "" if "min_human_distance" in m else ", the smallest monitoring distance of the tasks"
        raise p.err(line, f"invariants: human_tolerance ({tol:g} m) must be smaller than min_human_distance "
                          f"({dist:g} m{where}); set them under invariants:")
    return Invariants(**kw)


def monitoring_distance(steps: list[ScenarioStep]) -> float:
    """The smallest `distance` of the monitoring tasks the steps add or change, else the
    thesis's 1.5 m."""
    found = [float(t["distance"]) for s in steps if s.action in ("add_task", "change_task")
             for t in s.args if t.get("type") == "monitor"]
    return min(found) if found else DEFAULT_HUMAN_DISTANCE


def _chaos_before_mission_over(p: Parser, steps: list[ScenarioStep]) -> None:
    """A chaos fault after mission over would kill processes that must exit by themselves:
    the timeline must wait for the chaos to end ({chaos: done}) before it sends mission over."""
    waited = False
    for s in steps:
        conds = list(s.expect) + ([s.wait_until] if s.wait_until else [])
        if any(_names_chaos(c) for c in conds):
            waited = True
        if s.action == "mission_over" and not waited:
            raise p.err(s.line, "mission_over: a scenario with a chaos: section must first wait for the chaos to "
                                "end (add a step `- wait_until: {chaos: done}` with a timeout before this one)")


def _names_chaos(c: Condition) -> bool:
    return c.kind == "chaos_done" or any(_names_chaos(x) for x in c.children)


# --------------------------------------------------------------------------- steps


def _step(p: Parser, raw: Any, line: int, index: int) -> list[ScenarioStep]:
    m = p.mapping(raw, line, "step")
    actions = [k for k in m if k in ACTIONS]
    allowed = TRIGGER_KEYS | STEP_META_KEYS | EXPECT_KEYS | set(ACTIONS)
    for k in m:
        if k not in allowed:
            hint = _close(k, tuple(ACTIONS) + tuple(TRIGGER_KEYS | EXPECT_KEYS | STEP_META_KEYS))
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
        kw["wait_until"] = parse_condition(p, m["wait_until"], m.line_of("wait_until"))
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
        conds = [parse_condition(p, c, line_in(e, i, el)) for i, c in enumerate(e)] if isinstance(e, list) else [parse_condition(p, e, el)]
        if not conds:
            raise p.err(el, "expect: expected a condition or a list of conditions")
        kw["expect"] = tuple(conds)
    if not actions:
        return [ScenarioStep(**kw)]
    action = actions[0]
    args = parse_action(p, action, m[action], m.line_of(action))
    if isinstance(args, Expansion):
        return _expand(args, kw)
    kw["action"] = action
    kw["args"] = args
    return [ScenarioStep(**kw)]


def _expand(e: Expansion, kw: dict[str, Any]) -> list[ScenarioStep]:
    """The steps an action expands into: the first with the step's trigger, the others
    `every` seconds after the previous one, each labelled with its own suffix."""
    steps = []
    for n, (args, suffix) in enumerate(zip(e.args, e.names)):
        step_kw = dict(kw)
        step_kw["index"] = kw["index"] + n
        if n > 0:
            step_kw.pop("at", None)
            step_kw.pop("wait_until", None)
            step_kw["after"] = e.every
        step_kw["name"] = f"{kw.get('name') or 'generate'} {suffix}"
        steps.append(ScenarioStep(action=e.action, args=args, **step_kw))
    return steps


def _close(word: str, choices: tuple[str, ...]) -> str:
    best = difflib.get_close_matches(str(word), choices, n=1, cutoff=0.75)
    return best[0] if best else ""
