"""Scenario files are refused before anything starts, with the line and the reason."""

from __future__ import annotations

import textwrap
from pathlib import Path

import pytest

from acw import paths
from campaign.scenario import ScenarioError, load_scenario, parse_scenario

GOOD = """\
name: t
vehicles: [uav_1, uav_2]
timeline:
  - at: 0
    add_task: {id: task_1, type: inspect, waypoints: [[0, 0, 2]]}
  - expect: {queue: {uav_1: [task_1]}}
    within: 5
"""


def refuse(text: str) -> ScenarioError:
    with pytest.raises(ScenarioError) as e:
        parse_scenario(textwrap.dedent(text), "bad.yaml")
    return e.value


def test_good_minimal() -> None:
    sc = parse_scenario(GOOD, "t.yaml")
    assert sc.agents == ["uav_1", "uav_2"]
    assert sc.tasks == ["task_1"]
    assert [s.line for s in sc.steps] == [4, 6]
    assert sc.steps[0].action == "add_task" and sc.steps[1].within == 5


@pytest.mark.parametrize("f", sorted(paths.MISSIONS_DIR.glob("*.yaml")), ids=lambda p: p.name)
def test_every_shipped_mission_loads(f: Path) -> None:
    sc = load_scenario(f)
    assert sc.steps and sc.name == f.stem


def test_shipped_missions_cover_the_issue() -> None:
    names = {p.stem for p in paths.MISSIONS_DIR.glob("*.yaml")}
    assert {"phase2", "phase2_default", "stress"} <= names
    assert len([n for n in names if n.startswith("phase1_")]) >= 6
    assert {"faults_packet_loss", "faults_gcs_restart", "faults_agent_restart", "faults_all_low",
            "faults_link_cut", "faults_rogue_intake"} <= names


def test_invalid_yaml_line() -> None:
    e = refuse("""\
        name: t
        timeline:
          - at: 0
            add_task: {id: task_1, type: inspect
    """)
    assert e.line == 5 and "invalid YAML" in e.reason
    assert str(e).startswith("bad.yaml:5: ")


def test_unknown_action_with_suggestion() -> None:
    e = refuse("""\
        timeline:
          - at: 0
            add_taks: {id: task_1, type: inspect, waypoints: [[0, 0, 2]]}
    """)
    assert e.line == 3
    assert "unknown action or step key 'add_taks'" in e.reason and "did you mean 'add_task'" in e.reason


def test_unknown_agent() -> None:
    e = refuse("""\
        timeline:
          - at: 0
            kill_agent: uav_9
    """)
    assert e.line == 3 and "unknown agent 'uav_9'" in e.reason


def test_unknown_agent_in_condition() -> None:
    e = refuse("""\
        timeline:
          - wait_until: {agent: uav_7, connected: true}
    """)
    assert e.line == 2 and "unknown agent 'uav_7'" in e.reason


def test_unknown_task_in_cancel() -> None:
    e = refuse("""\
        timeline:
          - at: 0
            add_task: {id: task_1, type: inspect, waypoints: [[0, 0, 2]]}
          - cancel_task: task_2
    """)
    assert e.line == 4 and "unknown task 'task_2'" in e.reason and "task_1" in e.reason


def test_unknown_task_in_queue_expectation() -> None:
    e = refuse("""\
        timeline:
          - at: 0
            add_task: {id: task_1, type: inspect, waypoints: [[0, 0, 2]]}
          - expect:
              queue:
                uav_1: [task_1,
                        task_9]
    """)
    assert e.line == 7 and "unknown task 'task_9'" in e.reason


def test_task_used_before_added() -> None:
    e = refuse("""\
        timeline:
          - wait_until: {task: task_1, state: succeeded}
          - add_task: {id: task_1, type: inspect, waypoints: [[0, 0, 2]]}
    """)
    assert e.line == 2 and "no earlier step adds it" in e.reason


def test_invalid_task_reason() -> None:
    e = refuse("""\
        timeline:
          - add_task:
              id: task_1
              type: deliver
              tool: chainsaw
              human: human_target_1
    """)
    assert "unknown tool 'chainsaw'" in e.reason and e.line == 5


def test_waypoint_out_of_bounds() -> None:
    e = refuse("""\
        timeline:
          - add_task: {id: task_1, type: inspect, waypoints: [[500, 0, 2]]}
    """)
    assert e.line == 2 and "outside the world's bounds" in e.reason


def test_unknown_header_key() -> None:
    e = refuse("""\
        name: t
        sped_up: 3
        timeline:
          - at: 0
            mission_over: true
    """)
    assert e.line == 2 and "unknown key 'sped_up'" in e.reason


def test_unknown_vehicle_in_subset() -> None:
    e = refuse("""\
        vehicles: [uav_1,
                   uav_42]
        timeline:
          - mission_over: true
    """)
    assert e.line == 2 and "unknown vehicle 'uav_42'" in e.reason


def test_duplicate_key() -> None:
    e = refuse("""\
        timeline:
          - at: 0
            at: 5
            mission_over: true
    """)
    assert e.line == 3 and "duplicate key 'at'" in e.reason


def test_two_actions_in_one_step() -> None:
    e = refuse("""\
        timeline:
          - kill_gcs: true
            restart_gcs: true
    """)
    assert e.line == 3 and "one action per step" in e.reason


def test_bad_number() -> None:
    e = refuse("""\
        timeline:
          - at: soon
            mission_over: true
    """)
    assert e.line == 2 and "at: expected a number" in e.reason


def test_bad_branch_and_state() -> None:
    e = refuse("""\
        timeline:
          - expect: {agent: uav_1, branch: Dancing}
    """)
    assert e.line == 2 and "unknown tree branch 'Dancing'" in e.reason
    e = refuse("""\
        timeline:
          - add_task: {id: task_1, type: inspect, waypoints: [[0, 0, 2]]}
          - expect:
              task: task_1
              state: finished
    """)
    assert e.line == 5 and "unknown task state 'finished'" in e.reason


def test_unknown_place_and_human() -> None:
    e = refuse("""\
        timeline:
          - expect: {vehicle: uav_1, landed_on: helipad_9}
    """)
    assert e.line == 2 and "unknown place 'helipad_9'" in e.reason
    e = refuse("""\
        timeline:
          - move_human: {human: human_target_8, to: [0, 0, 1.8]}
    """)
    assert e.line == 2 and "unknown human 'human_target_8'" in e.reason


def test_change_needs_existing_task() -> None:
    e = refuse("""\
        timeline:
          - change_task: {id: task_3, type: monitor, human: human_target_1, distance: 1.5, number: 5}
    """)
    assert e.line == 2 and "change_task: unknown task 'task_3'" in e.reason


def test_rogue_ids_only_absent() -> None:
    e = refuse("""\
        timeline:
          - rogue_intake: {task: {id: r1, type: inspect, waypoints: [[0, 0, 2]]}}
          - expect: {task: r1, state: succeeded}
    """)
    assert e.line == 3 and "only state to expect is absent" in e.reason


def test_empty_and_missing_timeline() -> None:
    assert "empty scenario" in refuse("").reason
    assert "missing key 'timeline'" in refuse("name: x\n").reason


def test_missing_file(tmp_path: Path) -> None:
    with pytest.raises(ScenarioError) as e:
        load_scenario(tmp_path / "nope.yaml")
    assert "cannot read file" in str(e.value)


def test_generate_tasks_is_deterministic() -> None:
    text = """\
        seed: 3
        timeline:
          - at: 1
            generate_tasks: {count: 5, every: 2, prefix: g_}
          - wait_until: {task: g_5, state: succeeded}
    """
    a = parse_scenario(textwrap.dedent(text), "g.yaml")
    b = parse_scenario(textwrap.dedent(text), "g.yaml")
    assert [s.args for s in a.steps[:5]] == [s.args for s in b.steps[:5]]
    assert a.tasks == [f"g_{i}" for i in range(1, 6)]
    assert a.steps[0].at == 1 and a.steps[1].after == 2


def test_cli_refuses_before_starting(tmp_path: Path) -> None:
    """`acw campaign` with a bad file exits 2 and names file and line, starting nothing."""
    import subprocess
    import sys

    bad = tmp_path / "bad.yaml"
    bad.write_text("timeline:\n  - at: 0\n    kill_agent: uav_99\n")
    good = paths.MISSIONS_DIR / "phase1_nominal.yaml"
    p = subprocess.run([sys.executable, "-m", "acw_cli", "campaign", str(good), str(bad), "--report", str(tmp_path / "r")],
                       capture_output=True, text=True, timeout=60)
    assert p.returncode == 2
    assert f"{bad}:3: unknown agent 'uav_99'" in p.stderr
    assert not (tmp_path / "r").exists()
