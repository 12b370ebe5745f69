"""The chaos section of a scenario: checked like the rest of the file, drawn from the seed.

Faults are ordinary steps of the action registry; the same seed gives the same schedule;
every fault that breaks something is undone; faults on one thing never overlap.
"""

from __future__ import annotations

import textwrap
from collections import Counter
from pathlib import Path

import pytest

from campaign.chaos import FAULT_KINDS, describe
from campaign.model import Scenario
from campaign.scenario import ScenarioError, load_scenario, parse_scenario

HERE = Path(__file__).parent

CHAOS = """\
name: c
vehicles: [uav_1, uav_2, uav_3]
seed: 7
time_limit: 600
chaos:
  window: [20, 200]
  faults:
    kill_agent: {count: 2, agents: [uav_2, uav_3], down: [5, 10]}
    kill_gcs: {down: 8}
    cut_link: {every: 60, link: [gcs, autopilot], duration: [4, 6]}
    packet_loss: {count: 2, percent: [10, 30], duration: [3, 5], link: all}
    set_battery: {count: 3, vehicles: uav_1, level: [0.2, 0.3]}
    move_human: {humans: [human_target_1], distance: [2, 3], speed: 1}
    add_task: {count: 2, types: [deliver], prefix: x_}
timeline:
  - at: 0
    add_task: {id: task_1, type: monitor, human: human_target_1, distance: 1.8, number: 1}
  - wait_until: {chaos: done}
    timeout: 400
  - mission_over: true
"""


def parse(text: str, seed: int | None = None) -> Scenario:
    return parse_scenario(textwrap.dedent(text), "c.yaml", seed=seed)


def refuse(text: str) -> ScenarioError:
    with pytest.raises(ScenarioError) as e:
        parse(text)
    return e.value


def with_chaos(section: str, timeline: str = "  - wait_until: {chaos: done}\n    timeout: 300\n") -> str:
    return ("vehicles: [uav_1, uav_2]\ntime_limit: 600\nchaos:\n" + textwrap.indent(textwrap.dedent(section), "  ")
            + "timeline:\n" + timeline)


def schedule(sc: Scenario) -> list[tuple]:
    assert sc.chaos is not None
    return [(f.kind, f.target, f.at, f.duration, tuple((s.action, repr(s.args), s.at, s.after) for s in f.steps))
            for f in sc.chaos.faults]


# ------------------------------------------------------------------------- parsing


def test_every_kind_drawn_as_steps_of_the_registry() -> None:
    sc = parse(CHAOS)
    assert sc.chaos is not None and sc.chaos.window == (20.0, 200.0) and sc.chaos.seed == 7
    kinds = Counter(f.kind for f in sc.chaos.faults)
    # count as given, `every: 60` over a 180 s window: 3 slots, the defaults: one.
    assert kinds == {"kill_agent": 2, "kill_gcs": 1, "cut_link": 3, "packet_loss": 2, "set_battery": 3,
                     "move_human": 1, "add_task": 2}
    actions = {s.action for s in sc.chaos.steps}
    assert actions == {"kill_agent", "restart_agent", "kill_gcs", "restart_gcs", "cut_link", "restore_link",
                       "packet_loss", "set_battery", "move_human", "add_task"}
    for f in sc.chaos.faults:
        assert 20 <= f.at and f.line == 5 + 3 + list(FAULT_KINDS).index(f.kind)  # each kind's own line
        assert f.steps[0].at == f.at and all(s.at is None and s.after is not None for s in f.steps[1:])
    # Numbered after the timeline, for the report.
    assert [s.index for s in sc.chaos.steps] == list(range(len(sc.steps), len(sc.steps) + len(sc.chaos.steps)))
    # The drawn values went through the actions' own parsers (normalised arguments).
    kill = next(f for f in sc.chaos.faults if f.kind == "kill_agent")
    assert kill.steps[0].args == [kill.target] and kill.target in ("uav_2", "uav_3")
    assert 5 <= kill.steps[1].after <= 10 and kill.steps[1].args == [kill.target]
    gcs = next(f for f in sc.chaos.faults if f.kind == "kill_gcs")
    assert [s.action for s in gcs.steps] == ["kill_gcs", "restart_gcs"] and gcs.steps[1].after == 8
    for f in sc.chaos.faults:
        if f.kind == "set_battery":
            assert f.steps[0].args["vehicles"] == ["uav_1"] and 0.2 <= f.steps[0].args["level"] <= 0.3
        if f.kind == "packet_loss":  # link all: the relay and the autopilot link both go back to 0
            first, *ends = f.steps
            assert 10 <= first.args["percent"] <= 30 and first.args["link"] == "all"
            assert [(e.args["link"], e.args["percent"]) for e in ends] == [("gcs", 0), ("autopilot", 0)]
            assert 3 <= ends[0].after <= 5 and ends[1].after == 0
        if f.kind == "cut_link":
            assert f.steps[0].args == f.steps[1].args and f.steps[0].args["link"] in ("gcs", "autopilot")
    # New tasks are tasks of the scenario (task: all, no_task_lost) with the prefix.
    assert sc.tasks == ["task_1", "x_1", "x_2"]
    assert all(t["type"] == "deliver" for s in sc.chaos.steps if s.action == "add_task" for t in s.args)


def test_a_walk_is_a_line_of_small_moves() -> None:
    sc = parse(CHAOS)
    assert sc.chaos is not None
    walk = next(f for f in sc.chaos.faults if f.kind == "move_human")
    points = [s.args["to"] for s in walk.steps]
    home = sc.world.humans["human_target_1"]
    hops = [((a[0] - b[0]) ** 2 + (a[1] - b[1]) ** 2) ** 0.5 for a, b in zip([list(home)] + points, points)]
    assert max(hops) <= 1.0 + 0.01  # speed 1 m/s, one step a second (positions to the centimetre)
    assert all(s.after == 1.0 for s in walk.steps[1:])
    end = points[-1]
    assert 2 - 0.01 <= ((end[0] - home[0]) ** 2 + (end[1] - home[1]) ** 2) ** 0.5 <= 3 + 0.01
    assert all(p[2] == home[2] for p in points)


def test_defaults_every_kind_once() -> None:
    sc = parse(with_chaos("{}\n"))
    assert sc.chaos is not None
    assert sorted(f.kind for f in sc.chaos.faults) == sorted(FAULT_KINDS)
    # Default window: 20 s after the agents join to half the time limit.
    assert sc.chaos.window == (20.0, 300.0)
    assert all(20 <= f.at for f in sc.chaos.faults)


def test_count_shorthand_and_zero() -> None:
    sc = parse(with_chaos("faults: {kill_agent: 3, kill_gcs: 0, set_battery: true}\n"))
    assert sc.chaos is not None
    assert Counter(f.kind for f in sc.chaos.faults) == {"kill_agent": 3, "set_battery": 1}


def test_same_seed_same_schedule_other_seed_another() -> None:
    a, b = parse(CHAOS), parse(CHAOS)
    assert schedule(a) == schedule(b)
    assert a.chaos is not None and b.chaos is not None and describe(a.chaos) == describe(b.chaos)
    other = parse(CHAOS, seed=8)
    assert other.seed == 8 and schedule(other) != schedule(a)
    assert parse(CHAOS, seed=7).chaos == a.chaos  # --seed 7 is the file's own seed
    # The schedule is drawn from its own generator: adding generated tasks leaves it alone.
    more = CHAOS.replace("  - wait_until: {chaos: done}", "  - generate_tasks: {count: 3}\n  - wait_until: {chaos: done}")
    assert schedule(parse(more)) == schedule(a)


def test_load_scenario_with_a_seed(tmp_path: Path) -> None:
    f = tmp_path / "c.yaml"
    f.write_text(CHAOS)
    assert schedule(load_scenario(f)) == schedule(parse(CHAOS))
    assert schedule(load_scenario(f, seed=9)) == schedule(parse(CHAOS, seed=9))


@pytest.mark.parametrize("seed", range(12))
def test_every_fault_is_undone_and_one_thing_at_a_time(seed: int) -> None:
    sc = parse(with_chaos("window: [10, 100]\nfaults: {kill_agent: 4, kill_gcs: 2, cut_link: 4, packet_loss: 4, move_human: 4}\n"),
               seed=seed)
    assert sc.chaos is not None
    undo = {"kill_agent": "restart_agent", "kill_gcs": "restart_gcs", "cut_link": "restore_link"}
    lanes: dict[str, list] = {}
    for f in sc.chaos.faults:
        lanes.setdefault(f.lane, []).append(f)
        acts = [s.action for s in f.steps]
        if f.kind in undo:
            assert acts == [f.kind, undo[f.kind]] and f.steps[0].args == f.steps[1].args
            assert 0 < f.steps[1].after <= 20
        if f.kind == "packet_loss":
            assert acts == ["packet_loss", "packet_loss"] and f.steps[1].args["percent"] == 0
    for faults in lanes.values():
        for a, b in zip(faults, faults[1:]):
            assert b.at >= a.at + a.duration, (a, b)
    assert [f.at for f in sc.chaos.faults] == sorted(f.at for f in sc.chaos.faults)


# ------------------------------------------------------------------------- refusals


@pytest.mark.parametrize("section, line, words", [
    ("[1, 2]\n", 3, ["chaos: expected a mapping"]),
    ("windw: [1, 2]\n", 4, ["chaos: unknown key 'windw'"]),
    ("window: [100, 50]\n", 4, ["window: expected [start, end]", "start < end"]),
    ("window: [10, 900]\n", 4, ["time_limit (600)"]),
    ("faults: {kill_agnt: 1}\n", 4, ["unknown fault kind 'kill_agnt'", "did you mean 'kill_agent'"]),
    ("faults: {}\n", 4, ["name at least one fault kind"]),
    ("faults:\n  kill_agent: {count: 1, dwn: 3}\n", 5, ["chaos.faults.kill_agent: unknown key 'dwn'", "allowed: agents, count"]),
    ("faults:\n  kill_agent:\n    agents: [uav_1, uav_9]\n", 6, ["agents: unknown agent 'uav_9'"]),
    ("faults:\n  kill_agent: {down: [20, 5]}\n", 5, ["down: low 20 is above high 5"]),
    ("faults:\n  packet_loss: {percent: [10, 120]}\n", 5, ["percent: must be >= 0 and <= 100"]),
    ("faults:\n  cut_link: {duration: 0}\n", 5, ["duration: must be > 0"]),
    ("faults:\n  cut_link: {link: radio}\n", 5, ["link: expected a link (gcs, autopilot, all)"]),
    ("faults:\n  set_battery: {level: [0.2, 1.5]}\n", 5, ["level: must be >= 0 and <= 1"]),
    ("faults:\n  move_human: {humans: [bob]}\n", 5, ["humans: unknown human 'bob'"]),
    ("faults:\n  add_task: {types: [fly]}\n", 5, ["types: expected a task type"]),
    ("faults:\n  kill_gcs: {count: 2, every: 10}\n", 5, ["give count or every, not both"]),
    ("faults:\n  kill_gcs: {count: -1}\n", 5, ["count must be 0..1000"]),
    ("faults:\n  kill_gcs: {window: [0, 700]}\n", 5, ["window: expected [start, end]"]),
])
def test_bad_chaos_refused_with_its_line(section: str, line: int, words: list[str]) -> None:
    e = refuse(with_chaos(section))
    assert e.line == line, e
    for w in words:
        assert w in e.reason, e
    assert str(e).startswith(f"c.yaml:{line}: ")


def test_mission_over_must_wait_for_the_chaos() -> None:
    e = refuse(with_chaos("{}\n", "  - at: 0\n    log: go\n  - mission_over: true\n"))
    assert e.line == 8 and "must first wait for the chaos to end" in e.reason
    parse(with_chaos("{}\n", "  - wait_until: {any: [{chaos: done}, {task: all, state: final}]}\n"
                             "  - mission_over: true\n"))  # inside a combination counts


def test_chaos_condition_needs_a_chaos_section() -> None:
    e = refuse("vehicles: [uav_1]\ntimeline:\n  - wait_until: {chaos: done}\n")
    assert e.line == 3 and "no chaos: section" in e.reason
    e = refuse(with_chaos("{}\n", "  - wait_until: {chaos: started}\n"))
    assert e.line == 6 and "only state to wait for is done" in e.reason


def test_new_task_ids_must_not_clash_with_the_timeline() -> None:
    e = refuse(with_chaos("faults: {add_task: {prefix: task_}}\n",
                          "  - add_task: {id: task_1, type: inspect, waypoints: [[0, 0, 3]]}\n"
                          "  - wait_until: {chaos: done}\n"))
    assert e.line == 4 and "'task_1' is already used by the timeline" in e.reason


def test_default_window_too_short() -> None:
    e = refuse("vehicles: [uav_1]\ntime_limit: 30\nchaos: {}\ntimeline:\n  - wait_until: {chaos: done}\n")
    assert e.line == 3 and "default window [20, 15] is empty" in e.reason


def test_shipped_chaos_scenarios_use_every_kind() -> None:
    from acw import paths

    for f in (paths.MISSIONS_DIR / "chaos.yaml", HERE / "chaos_short.yaml"):
        sc = load_scenario(f)
        assert sc.chaos is not None and {x.kind for x in sc.chaos.faults} == set(FAULT_KINDS), f
        last = max(x.at + x.duration for x in sc.chaos.faults)
        assert last < sc.time_limit / 2, f  # time left to recover and finish


def test_new_inspections_keep_clear_of_the_workers() -> None:
    sc = parse(with_chaos("faults: {add_task: {count: 40, types: [inspect], human_clearance: 6}}\n"), seed=3)
    assert sc.chaos is not None
    points = [w for s in sc.chaos.steps for t in s.args for w in t["waypoints"]]
    assert len(points) >= 40
    for w in points:
        assert all(((w[0] - h[0]) ** 2 + (w[1] - h[1]) ** 2) ** 0.5 >= 6 for h in sc.world.humans.values()), w


def test_every_fault_kind_and_option_is_documented() -> None:
    from acw import paths
    from campaign.chaos import COMMON_KEYS

    text = (paths.ROOT / "docs" / "scenarios.md").read_text()
    section = text.split("## Chaos runs", 1)[1].split("\n## ", 1)[0]
    for key in COMMON_KEYS:
        assert f"`{key}" in section, key
    for kind in FAULT_KINDS.values():
        assert f"| `{kind.name}` |" in section, kind.name
        assert kind.doc and "\n" not in kind.doc
        for option in kind.options:
            assert f"`{option}`" in section, (kind.name, option)
