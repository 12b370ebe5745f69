"""The `chaos:` section of a scenario: random faults at random sim times, drawn from the seed.

A chaos section says which faults, how many or how often, in which window of sim time and
with what parameter ranges (docs/scenarios.md, "Chaos runs"). When the file is loaded the
section is drawn into a fixed schedule for the run's seed — the same seed always gives the
same schedule — and every fault becomes ordinary steps of the action registry
(campaign/actions.py): a kill_agent and the restart_agent that undoes it, a cut_link and its
restore_link, a packet_loss burst and the packet_loss 0 that ends it, a set_battery drop, a
walk of move_human steps, an add_task. Each step's argument is checked by the action's own
parser, so a chaos step is exactly what a hand-written step with the same value would be.

Every fault that breaks something undoes it after a bounded random delay, so the system is
left able to finish. Faults on one thing (one companion, the GCS, one vehicle's link, one
human, ...) share a lane and never overlap: the runner plays each lane in order, the other
lanes and the timeline at the same time (runner.py).
"""

from __future__ import annotations

import difflib
import math
import random
from collections.abc import Callable
from dataclasses import dataclass, field, replace
from typing import Any

from campaign.actions import LINKS, draw_task, draw_waypoint, parse_action
from campaign.model import ALL, Chaos, ChaosFault, ScenarioStep
from campaign.parsing import Parser, line_in
from campaign.yamlmarks import LDict, LList

# The common keys of every fault kind: how many (count) or how often (every), and when.
COMMON_KEYS = ("count", "every", "window")
MAX_FAULTS = 1000
MAX_DELAY = 3600.0  # sim seconds: the longest a fault may last before it is undone
SAME_LANE_GAP = 1.0  # sim seconds between two faults on the same thing
WALK_HOP = 1.0  # sim seconds between two move_human steps of a walk


@dataclass
class Spec:
    """One fault kind's options as the file gives them (defaults filled in), with lines."""

    kind: str
    line: int
    count: int | None = None
    every: float | None = None
    window: tuple[float, float] = (0.0, 0.0)
    options: dict[str, Any] = field(default_factory=dict)


@dataclass
class Draft:
    """A drawn fault before its steps are checked: (action, YAML-like value, after) each."""

    kind: str
    lane: str
    target: str
    at: float
    what: str
    steps: list[tuple[str, Any, float]]
    line: int

    @property
    def duration(self) -> float:
        return sum(after for _, _, after in self.steps)


@dataclass
class Draw:
    """What a fault kind draws from: the seeded generator and the scenario's names."""

    rng: random.Random
    p: Parser
    base_loss: float  # the header's stub.packet_loss (what an autopilot-link burst returns to)
    humans_at: dict[str, tuple[float, float, float]]  # where each human is after the walks drawn so far
    task_count: int = 0


# ------------------------------------------------------------------------- fault kinds


def _pick(d: Draw, choices: list[str]) -> str:
    return d.rng.choice(choices)


def _uniform(d: Draw, r: tuple[float, float]) -> float:
    return r[0] if r[0] == r[1] else d.rng.uniform(*r)


def _kill_agent(d: Draw, s: Spec, t: float) -> Draft:
    a = _pick(d, s.options["agents"])
    down = round(_uniform(d, s.options["down"]), 1)
    return Draft("kill_agent", f"agent {a}", a, t, f"kill -9 {a}'s companion, restarted {down:g} s later",
                 [("kill_agent", a, 0.0), ("restart_agent", a, down)], s.line)


def _kill_gcs(d: Draw, s: Spec, t: float) -> Draft:
    down = round(_uniform(d, s.options["down"]), 1)
    return Draft("kill_gcs", "gcs", "gcs", t, f"kill -9 the GCS, restarted {down:g} s later",
                 [("kill_gcs", True, 0.0), ("restart_gcs", True, down)], s.line)


def _cut_link(d: Draw, s: Spec, t: float) -> Draft:
    v = _pick(d, s.options["vehicles"])
    link = _pick(d, s.options["link"])
    dur = round(_uniform(d, s.options["duration"]), 1)
    arg = {"vehicle": v, "link": link}
    return Draft("cut_link", f"link {v}", v, t, f"cut {v}'s {link} link for {dur:g} s",
                 [("cut_link", arg, 0.0), ("restore_link", arg, dur)], s.line)


def _packet_loss(d: Draw, s: Spec, t: float) -> Draft:
    v = _pick(d, s.options["vehicles"])
    link = _pick(d, s.options["link"])
    pct = round(_uniform(d, s.options["percent"]), 1)
    dur = round(_uniform(d, s.options["duration"]), 1)
    steps: list[tuple[str, Any, float]] = [("packet_loss", {"percent": pct, "vehicle": v, "link": link}, 0.0)]
    # The burst ends: back to no loss on the relay, to the header's loss on the autopilot link.
    if link in ("gcs", "all"):
        steps.append(("packet_loss", {"percent": 0, "vehicle": v, "link": "gcs"}, dur))
    if link in ("autopilot", "all"):
        steps.append(("packet_loss", {"percent": d.base_loss, "vehicle": v, "link": "autopilot"},
                      dur if len(steps) == 1 else 0.0))
    return Draft("packet_loss", f"loss {v}", v, t, f"{pct:g} % loss on {v}'s {link} link for {dur:g} s",
                 steps, s.line)


def _set_battery(d: Draw, s: Spec, t: float) -> Draft:
    v = _pick(d, s.options["vehicles"])
    level = round(_uniform(d, s.options["level"]), 2)
    # Undone by the companion itself: it recharges on a pad (the stub's default battery mode).
    return Draft("set_battery", f"battery {v}", v, t, f"{v}'s battery drops to {level:.0%}",
                 [("set_battery", {"vehicle": v, "level": level}, 0.0)], s.line)


def _move_human(d: Draw, s: Spec, t: float) -> Draft:
    """A walk: from where the human is to a random point `distance` metres from their place
    in the world file, one move_human step every WALK_HOP seconds at `speed`."""
    h = _pick(d, s.options["humans"])
    w = d.p.the_world
    home, start = w.humans[h], d.humans_at[h]
    radius = _uniform(d, s.options["distance"])
    bearing = d.rng.uniform(0.0, 2 * math.pi)
    goal = home
    # Shorten the step out of home until the goal is inside the world's bounds.
    for shrink in (1.0, 0.75, 0.5, 0.25, 0.0):
        r = radius * shrink
        cand = (home[0] + r * math.cos(bearing), home[1] + r * math.sin(bearing), home[2])
        if w.in_bounds(cand):
            goal = cand
            break
    speed = s.options["speed"]
    length = math.dist(start[:2], goal[:2])
    hops = max(1, math.ceil(length / (speed * WALK_HOP)))
    steps: list[tuple[str, Any, float]] = []
    for k in range(1, hops + 1):
        f = k / hops
        to = [round(start[i] + (goal[i] - start[i]) * f, 2) for i in range(3)]
        steps.append(("move_human", {"human": h, "to": to}, 0.0 if k == 1 else WALK_HOP))
    d.humans_at[h] = (steps[-1][1]["to"][0], steps[-1][1]["to"][1], steps[-1][1]["to"][2])
    return Draft("move_human", f"human {h}", h, t,
                 f"{h} walks {length:.1f} m to ({goal[0]:.1f}, {goal[1]:.1f}) at {speed:g} m/s", steps, s.line)


def _add_task(d: Draw, s: Spec, t: float) -> Draft:
    d.task_count += 1
    tid = f"{s.options['prefix']}{d.task_count}"
    if tid in d.p.tasks:
        raise d.p.err(s.line, f"chaos.faults.add_task: id {tid!r} is already used by the timeline; choose another prefix")
    ttype = _pick(d, s.options["types"])
    w = d.p.the_world
    task = draw_task(d.rng, w, ttype, tid)
    # An operator does not send a drone to image a point on a worker: a waypoint within
    # human_clearance of a human's place is drawn again (a violation of min_human_distance
    # is then the system's, not the drawn task's).
    clear = s.options["human_clearance"]
    for wp in task.get("waypoints", []):
        for _ in range(1000):
            if all(math.dist(wp[:2], h[:2]) >= clear for h in w.humans.values()):
                break
            wp[:] = draw_waypoint(d.rng, w)
    return Draft("add_task", "tasks", tid, t, f"new {ttype} task {tid}", [("add_task", task, 0.0)], s.line)


# ------------------------------------------------------------------------- option checks


def _range(lo_min: float, hi_max: float, *, positive: bool = False) -> Callable[[Parser, LDict, str], tuple[float, float]]:
    """A number or [low, high] within [lo_min, hi_max]."""

    def parse(p: Parser, m: LDict, key: str) -> tuple[float, float]:
        v, line = m[key], m.line_of(key)
        items = v if isinstance(v, list) else [v, v]
        if len(items) != 2 or any(isinstance(x, bool) or not isinstance(x, (int, float)) or x != x for x in items):
            raise p.err(line, f"{key}: expected a number or [low, high], got {v!r}")
        lo, hi = float(items[0]), float(items[1])
        if lo > hi:
            raise p.err(line, f"{key}: low {lo:g} is above high {hi:g}")
        if lo < lo_min or hi > hi_max or (positive and lo <= 0):
            bound = f"> {lo_min:g}" if positive else f">= {lo_min:g}"
            raise p.err(line, f"{key}: must be {bound} and <= {hi_max:g}, got {v!r}")
        return lo, hi

    return parse


def _ids(what: str, known: Callable[[Parser], list[str]]) -> Callable[[Parser, LDict, str], list[str]]:
    """`all` or a non-empty list of names of that kind."""

    def parse(p: Parser, m: LDict, key: str) -> list[str]:
        v, line, names = m[key], m.line_of(key), known(p)
        if v == ALL:
            return list(names)
        items = v if isinstance(v, list) else [v]
        if not items:
            raise p.err(line, f"{key}: expected all or a non-empty list of {what}s")
        for i, x in enumerate(items):
            if x not in names:
                raise p.err(line_in(v, i, line), f"{key}: unknown {what} {x!r} (known: {', '.join(names)})")
        return [str(x) for x in dict.fromkeys(items)]

    return parse


def _choice(allowed: tuple[str, ...], what: str) -> Callable[[Parser, LDict, str], list[str]]:
    """One of `allowed` or a non-empty list of them (each fault picks one at random)."""

    def parse(p: Parser, m: LDict, key: str) -> list[str]:
        v, line = m[key], m.line_of(key)
        items = v if isinstance(v, list) else [v]
        if not items or any(x not in allowed for x in items):
            raise p.err(line, f"{key}: expected {what} ({', '.join(allowed)}) or a list of them, got {v!r}")
        return [str(x) for x in dict.fromkeys(items)]

    return parse


def _prefix(p: Parser, m: LDict, key: str) -> str:
    v = m[key]
    if not isinstance(v, str) or not v:
        raise p.err(m.line_of(key), f"{key}: expected a non-empty task id prefix, got {v!r}")
    return v


def _positive(p: Parser, m: LDict, key: str) -> float:
    return p.number(m, key, min=0, allow_zero=False)


def _metres(p: Parser, m: LDict, key: str) -> float:
    return p.number(m, key, min=0)


OptionParser = Callable[[Parser, LDict, str], Any]
Drawer = Callable[[Draw, Spec, float], Draft]


@dataclass(frozen=True)
class FaultKind:
    """One kind of chaos fault: its options (parser and default, in the file's words) and
    how one fault is drawn."""

    name: str
    options: dict[str, tuple[OptionParser, Any]]
    draw: Drawer
    doc: str


_AGENTS = _ids("agent", lambda p: list(p.agents))
_VEHICLES = _ids("vehicle", lambda p: list(p.agents))
_HUMANS = _ids("human", lambda p: sorted(p.humans))

# In the order faults are drawn: the same file and seed give the same schedule.
FAULT_KINDS: dict[str, FaultKind] = {k.name: k for k in (
    FaultKind("kill_agent", {"agents": (_AGENTS, ALL), "down": (_range(0, MAX_DELAY), [5, 20])}, _kill_agent,
              "kill -9 of a random companion, restarted `down` seconds later"),
    FaultKind("kill_gcs", {"down": (_range(0, MAX_DELAY), [5, 15])}, _kill_gcs,
              "kill -9 of the GCS, restarted on its database `down` seconds later"),
    FaultKind("cut_link", {"vehicles": (_VEHICLES, ALL), "link": (_choice(LINKS, "a link"), "gcs"),
                           "duration": (_range(0, MAX_DELAY, positive=True), [5, 20])}, _cut_link,
              "a random vehicle's link cut, restored `duration` seconds later"),
    FaultKind("packet_loss", {"vehicles": (_VEHICLES, ALL), "link": (_choice(LINKS, "a link"), "gcs"),
                              "percent": (_range(0, 100), [20, 60]),
                              "duration": (_range(0, MAX_DELAY, positive=True), [5, 20])}, _packet_loss,
              "a loss burst of `percent` on a random vehicle's link, ended `duration` seconds later"),
    FaultKind("set_battery", {"vehicles": (_VEHICLES, ALL), "level": (_range(0, 1), [0.2, 0.4])}, _set_battery,
              "a random vehicle's battery drops to `level` (the companion recharges)"),
    FaultKind("move_human", {"humans": (_HUMANS, ALL), "distance": (_range(0, 100), [1, 4]),
                             "speed": (_positive, 0.5)}, _move_human,
              "a random human walks at `speed` to a point `distance` metres from their place"),
    FaultKind("add_task", {"types": (_choice(("inspect", "deliver", "monitor"), "a task type"), ["inspect", "deliver"]),
                           "prefix": (_prefix, "chaos_"), "human_clearance": (_metres, 5.0)}, _add_task,
              "a new random task of one of `types` (ids prefix1, prefix2, ...)"),
)}


# ------------------------------------------------------------------------- the section


def default_window(agents_start_at: float, time_limit: float) -> tuple[float, float]:
    """From 20 s after the agents join to half the time limit: time to recover and finish."""
    return agents_start_at + 20.0, time_limit / 2


def parse_chaos(p: Parser, v: Any, line: int, *, seed: int, time_limit: float, agents_start_at: float,
                base_loss: float = 0.0) -> Chaos:
    """The `chaos:` section, checked and drawn for `seed`; raises ScenarioError(file, line)."""
    if v is None or v is True:
        v = _marked({}, line)
    m = p.mapping(v, line, "chaos")
    p.only(m, {"window", "faults"}, "chaos")
    if "window" in m:
        window = _window(p, m, "window", time_limit)
    else:
        window = default_window(agents_start_at, time_limit)
        if window[0] >= window[1]:
            raise p.err(line, f"chaos: the default window [{window[0]:g}, {window[1]:g}] is empty "
                              "(time_limit too short); give window: [start, end]")
    specs = _specs(p, m, line, window, time_limit)
    d = Draw(random.Random(f"acw-chaos:{seed}"), p, base_loss, dict(p.the_world.humans))
    drafts: list[Draft] = []
    for kind in FAULT_KINDS.values():
        s = specs.get(kind.name)
        if s is None:
            continue
        for t in _times(d.rng, s):
            drafts.append(kind.draw(d, s, round(t, 1)))
    faults = _schedule(p, drafts)
    return Chaos(seed=seed, window=window, faults=tuple(faults), line=line)


def _window(p: Parser, m: LDict, key: str, time_limit: float) -> tuple[float, float]:
    """[start, end] in sim seconds of the timeline, 0 <= start < end <= time_limit."""
    v = m[key]
    ok = isinstance(v, list) and len(v) == 2 and all(
        not isinstance(x, bool) and isinstance(x, (int, float)) and x == x for x in v)
    if not ok or not 0 <= v[0] < v[1] <= time_limit:
        raise p.err(m.line_of(key), f"{key}: expected [start, end] in sim seconds with 0 <= start < end <= "
                                    f"time_limit ({time_limit:g}), got {v!r}")
    return float(v[0]), float(v[1])


def _specs(p: Parser, m: LDict, line: int, window: tuple[float, float], time_limit: float) -> dict[str, Spec]:
    """Every fault kind the section names (all of them, with their defaults, if it names none)."""
    if "faults" not in m:
        return {k: _spec(p, k, _marked({}, line), line, window, time_limit) for k in FAULT_KINDS}
    fm = p.mapping(m["faults"], m.line_of("faults"), "chaos.faults")
    if not fm:
        raise p.err(fm.line, f"chaos.faults: name at least one fault kind ({', '.join(FAULT_KINDS)})")
    specs = {}
    for k in fm:
        kl = fm.line_of(k)
        if k not in FAULT_KINDS:
            hint = _close(str(k))
            raise p.err(kl, f"chaos.faults: unknown fault kind {k!r}" + (f" (did you mean {hint!r}?)" if hint else "")
                            + f"; kinds: {', '.join(FAULT_KINDS)}")
        val = fm[k]
        if val is None or val is True:
            val = _marked({}, kl)
        elif isinstance(val, int) and not isinstance(val, bool):
            val = _marked({"count": val}, kl)
        specs[k] = _spec(p, k, p.mapping(val, kl, f"chaos.faults.{k}"), kl, window, time_limit)
    return specs


def _spec(p: Parser, kind: str, m: LDict, line: int, window: tuple[float, float], time_limit: float) -> Spec:
    fk = FAULT_KINDS[kind]
    what = f"chaos.faults.{kind}"
    p.only(m, set(COMMON_KEYS) | set(fk.options), what)
    s = Spec(kind, line, window=_window(p, m, "window", time_limit) if "window" in m else window)
    if "count" in m and "every" in m:
        raise p.err(m.line_of("every"), f"{what}: give count or every, not both")
    if "count" in m:
        c = m["count"]
        if isinstance(c, bool) or not isinstance(c, int) or not 0 <= c <= MAX_FAULTS:
            raise p.err(m.line_of("count"), f"{what}: count must be 0..{MAX_FAULTS}, got {c!r}")
        s.count = c
    elif "every" in m:
        s.every = p.number(m, "every", min=0, allow_zero=False)
        if (s.window[1] - s.window[0]) / s.every > MAX_FAULTS:
            raise p.err(m.line_of("every"), f"{what}: every {s.every:g} s gives more than {MAX_FAULTS} faults")
    else:
        s.count = 1
    for key, (parse, default) in fk.options.items():
        src = m if key in m else _marked({key: default}, line)
        s.options[key] = parse(p, src, key)
    return s


def _times(rng: random.Random, s: Spec) -> list[float]:
    """When the faults of one kind happen: `count` uniform draws in the window, or one at a
    random moment of every `every`-second slot of it."""
    a, b = s.window
    if s.every is not None:
        slots = int((b - a) // s.every)
        return [a + k * s.every + rng.uniform(0.0, s.every) for k in range(slots)]
    return sorted(rng.uniform(a, b) for _ in range(s.count or 0))


def _schedule(p: Parser, drafts: list[Draft]) -> list[ChaosFault]:
    """Order the drafts by time, move a fault that would overlap an earlier one of its lane to
    just after it, and turn every step into a checked ScenarioStep."""
    drafts.sort(key=lambda f: f.at)
    free: dict[str, float] = {}
    for f in drafts:
        if f.at < free.get(f.lane, -math.inf):
            f.at = round(free[f.lane], 1)
        free[f.lane] = f.at + f.duration + SAME_LANE_GAP
    drafts.sort(key=lambda f: f.at)
    faults = []
    for n, f in enumerate(drafts, start=1):
        steps = []
        for k, (action, value, after) in enumerate(f.steps):
            args = parse_action(p, action, _marked(value, f.line), f.line)
            steps.append(ScenarioStep(index=-1, line=f.line, name=f"{action} {f.target} (chaos fault {n})",
                                      at=f.at if k == 0 else None, after=None if k == 0 else after,
                                      action=action, args=args))
        faults.append(ChaosFault(n, f.kind, f.lane, f.target, f.at, round(f.duration, 1), f.what, tuple(steps), f.line))
    return faults


def number_steps(chaos: Chaos, first: int) -> Chaos:
    """The chaos steps numbered from `first` on (after the timeline's steps, for the report)."""
    n = first
    faults = []
    for f in chaos.faults:
        steps = []
        for s in f.steps:
            steps.append(replace(s, index=n))
            n += 1
        faults.append(replace(f, steps=tuple(steps)))
    return replace(chaos, faults=tuple(faults))


def _marked(v: Any, line: int) -> Any:
    """A plain value as the YAML loader gives it (LDict / LList, every node on `line`), so the
    actions' own parsers check a drawn value and name the chaos section's line."""
    if isinstance(v, dict):
        d = LDict()
        d.line = line
        for k, x in v.items():
            d[k] = _marked(x, line)
            d.key_lines[k] = line
        return d
    if isinstance(v, list):
        out = LList()
        out.line = line
        for x in v:
            out.append(_marked(x, line))
            out.item_lines.append(line)
        return out
    return v


def _close(word: str) -> str:
    best = difflib.get_close_matches(word, tuple(FAULT_KINDS), n=1, cutoff=0.7)
    return best[0] if best else ""


def describe(chaos: Chaos) -> list[str]:
    """The schedule, one line per fault (acw campaign --check, the report)."""
    return [f"{f.number:>3}. {f.at:7.1f} s  {f.kind:<11} {f.what}" for f in chaos.faults]
