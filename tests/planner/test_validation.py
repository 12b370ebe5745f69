"""Every refusal of acw.tasks.validate_task, with its reason (acw.tasks.task_from_dict/validate_task),
and the update semantics of Code 4.2 (acw.tasks.merge_task)."""

from __future__ import annotations

import math

import pytest

from acw.tasks import IntakeResult, Task, TaskError, TaskType, merge_task, task_from_dict, validate_task

WP = [[0, 0, 2]]
MON = {"id": "t", "type": "monitor", "human": "human_target_1", "distance": 1.5, "number": 2}


def refuse(world, data, **kw) -> str:
    with pytest.raises(TaskError) as e:
        task_from_dict(data, world, **kw)
    return str(e.value)


@pytest.mark.parametrize("data, reason", [
    ({"id": "t", "type": "fly"}, "unknown task type 'fly' (choose from inspect, monitor, deliver)"),
    ({"id": "t"}, "missing parameter 'type'"),
    ({"type": "inspect", "waypoints": WP}, "missing parameter 'id'"),
    ({"id": "t", "type": "inspect"}, "inspect task is missing parameter 'waypoints'"),
    ({"id": "t", "type": "deliver", "tool": "hammer"}, "deliver task is missing parameter 'human'"),
    ({"id": "t", "type": "monitor", "human": "human_target_1", "distance": 2}, "monitor task is missing parameter 'number'"),
    ({"id": "t", "type": "inspect", "waypoints": WP, "tool": "hammer"},
     "inspect task does not take parameter 'tool' (it takes: waypoints)"),
    ({**MON, "waypoints": WP}, "monitor task does not take parameter 'waypoints'"),
    ({"id": "t", "type": "deliver", "tool": "saw", "human": "human_target_1"}, "unknown tool 'saw'"),
    ({"id": "t", "type": "deliver", "tool": "hammer", "human": "bob"}, "unknown human 'bob'"),
    ({**MON, "human": "bob"}, "unknown human 'bob'"),
    ({**MON, "number": 0}, "monitoring number must be at least 1, got 0"),
    ({**MON, "number": -3}, "monitoring number must be at least 1, got -3"),
    ({**MON, "number": 9}, "monitoring number 9 is above the maximum of 8"),
    ({**MON, "number": 2.5}, "number must be an integer, got 2.5"),
    ({**MON, "distance": 0}, "monitoring distance must be > 0, got 0"),
    ({**MON, "distance": -1.5}, "monitoring distance must be > 0, got -1.5"),
    ({**MON, "distance": math.nan}, "distance must be finite, got nan"),
    ({**MON, "distance": math.inf}, "distance must be finite, got inf"),
    ({**MON, "distance": True}, "distance must be a number, got True"),
    ({**MON, "distance": "far"}, "distance must be a number, got 'far'"),
    ({"id": "t", "type": "inspect", "waypoints": [[0, math.nan, 2]]}, "waypoint 1 coordinate must be finite, got nan"),
    ({"id": "t", "type": "inspect", "waypoints": [[0, 0, 2], [math.inf, 0, 2]]}, "waypoint 2 coordinate must be finite, got inf"),
    ({"id": "t", "type": "inspect", "waypoints": [[0, -math.inf, 2]]}, "waypoint 1 coordinate must be finite, got -inf"),
    ({"id": "t", "type": "inspect", "waypoints": []}, "inspect task needs at least one waypoint"),
    ({"id": "t", "type": "inspect", "waypoints": [[0, 0, 100]]}, "waypoint 1 (0, 0, 100) is outside the world's bounds"),
    ({"id": "t", "type": "inspect", "waypoints": [[0, 0, 2], [-61, 0, 2]]}, "waypoint 2 (-61, 0, 2) is outside the world's bounds"),
    ({"id": "t", "type": "inspect", "waypoints": [[0, 0]]}, "waypoint 1 must be [x, y, z], got [0, 0]"),
    ({"id": "t", "type": "inspect", "waypoints": "abc"}, "waypoints must be a list of [x, y, z], got str"),
    ({"id": "", "type": "inspect", "waypoints": WP}, "task id must be a non-empty string"),
    ({"id": "   ", "type": "inspect", "waypoints": WP}, "task id must be a non-empty string"),
    ({"id": 7, "type": "inspect", "waypoints": WP}, "task id must be a non-empty string"),
    ({"id": "x" * 25, "type": "inspect", "waypoints": WP}, "is longer than 24 bytes"),
    ({"id": "é" * 13, "type": "inspect", "waypoints": WP}, "is longer than 24 bytes"),  # 26 bytes in UTF-8
    ({"id": "a\x01", "type": "inspect", "waypoints": WP}, "contains control characters"),
    ({"id": "t", "type": "recharge", "pad": "charging_station_1", "target_level": 0.9},
     "recharge tasks are created by the planner only"),
    (["not", "a", "mapping"], "a task must be a mapping, got list"),
])
def test_each_refusal_says_why(world, data, reason):
    assert reason in refuse(world, data)


def test_max_monitor_number_is_configurable(world):
    assert "above the maximum of 3" in refuse(world, {**MON, "number": 4}, max_monitor_number=3)


def test_more_monitors_than_connected_agents_is_valid(world):
    # Thesis §5.1: a single ACW serves a task asking for four.
    assert task_from_dict({**MON, "number": 8}, world).number == 8


def test_accepted_spellings(world):
    assert task_from_dict({"id": "t", "type": "DeliverTool", "tool": "hammer", "human": "human_target_1"}, world).type \
        is TaskType.DELIVER
    assert task_from_dict({"id": "x" * 24, "type": "inspect", "waypoints": [[60, -60, 40]]}, world).waypoints == ((60, -60, 40),)


def test_planner_made_tasks_are_validated_too(world):
    with pytest.raises(TaskError, match="unknown charging pad 'nowhere'"):
        validate_task(Task("r", TaskType.RECHARGE, pad="nowhere", target_level=0.9), world)
    with pytest.raises(TaskError, match=r"recharge target level must be in \(0, 1\], got 1.5"):
        validate_task(Task("r", TaskType.RECHARGE, pad="charging_station_1", target_level=1.5), world)
    with pytest.raises(TaskError, match="NaN or infinite"):
        validate_task(Task("i", TaskType.INSPECT, waypoints=((0.0, math.nan, 1.0),)), world)


def test_code_4_2_update_semantics(world):
    old = task_from_dict(MON, world)
    same = task_from_dict({**MON, "number": 5}, world)
    other = task_from_dict({"id": "t", "type": "inspect", "waypoints": WP}, world)
    assert merge_task(None, old) is IntakeResult.ACCEPTED
    assert merge_task(old, same) is IntakeResult.UPDATED  # Code 5.18
    assert merge_task(old, other) is IntakeResult.REPLACED  # Code 5.5


def test_a_refused_task_in_a_snapshot_names_file_key_and_reason(tmp_path, world):
    from acw.config import ConfigError
    from gcs.plan_cli import load_snapshot

    f = tmp_path / "snap.yaml"
    f.write_text("agents: []\ntasks:\n  - {id: a, type: inspect, waypoints: [[0, 0, 2]]}\n"
                 "  - {id: b, type: monitor, human: human_target_1, distance: 0, number: 2}\n")
    with pytest.raises(ConfigError) as e:
        load_snapshot(f)
    assert str(e.value) == f"{f}: tasks[1]: monitoring distance must be > 0, got 0"
