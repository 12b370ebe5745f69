"""`acw plan` run as a subprocess, as an operator would."""

from __future__ import annotations

import json
import subprocess
import sys

from .conftest import scene_path


def acw(*args: str) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "acw_cli", "plan", *args], capture_output=True, text=True, timeout=60)


def test_readable_output_in_the_thesis_style():
    r = acw(str(scene_path("phase2_code5_12")), "--policy", "thesis")
    assert r.returncode == 0, r.stderr
    out = r.stdout
    for line in ["Agent id: uav_1", "Agent type: PhysicalACW", "Task list: (1 tasks)", "task_1: DeliverTool",
                 "Agent id: uav_2", "Agent type: InspectionACW", "Task list: (2 tasks)", "task_2: Inspect",
                 "task_3: Monitor", "Agent type: SafetyACW"]:
        assert line in out, line
    assert "policy thesis" in out


def test_json_output():
    r = acw(str(scene_path("phase2_code5_16")), "--policy", "thesis", "--json")
    assert r.returncode == 0, r.stderr
    d = json.loads(r.stdout)
    assert d["policy"] == "thesis"
    assert {k: [e["id"] for e in q] for k, q in d["queues"].items()} == {
        "uav_1": ["task_4"], "uav_2": ["task_5", "task_3"], "uav_3": ["task_5", "task_3"],
        "uav_4": ["task_3"], "uav_5": ["task_3"]}
    assert d["pending"] == [] and isinstance(d["objective"], float)
    assert d["queues"]["uav_2"][0]["assigned_waypoints"] == [[0, 0, 2], [0, 10, 2]]
    assert {"agent", "id", "start", "finish", "battery_after"} <= set(d["timeline"][0])


def test_default_policy_is_the_configs(tmp_path):
    r = acw(str(scene_path("phase2_code5_19")), "--json")
    d = json.loads(r.stdout)
    assert d["policy"] == "default"
    assert [e["type"] for e in d["queues"]["uav_2"]] == ["recharge", "monitor"]


def test_pending_tasks_are_printed_with_the_reason(tmp_path):
    f = tmp_path / "s.yaml"
    f.write_text("tasks:\n  - {id: t1, type: deliver, tool: hammer, human: human_target_1}\n")
    r = acw(str(f))
    assert r.returncode == 0
    assert "Pending: t1: no agent connected" in r.stdout


def test_bad_snapshot_names_file_key_and_reason(tmp_path):
    f = tmp_path / "s.yaml"
    f.write_text("agents:\n  - {id: uav_1, type: physical, position: [0, 0], battery: 1}\n")
    r = acw(str(f))
    assert r.returncode == 2
    assert f"{f}: agents[0].position: expected [x, y, z] of finite numbers, got [0, 0]" in r.stderr
    f.write_text("agents:\n  - {id: uav_1, type: physical, position: [0, 0, 0], battery: 1.5}\n")
    assert "agents[0].battery: must be <= 1" in acw(str(f)).stderr
    f.write_text("agents:\n  - {id: uav_1, type: physical, position: [0, 0, 0], queue: [task_9]}\n")
    assert "agents[0].queue[0]: 'task_9' is not one of the snapshot's tasks" in acw(str(f)).stderr
    f.write_text("agent: []\n")
    assert "agent: unknown key" in acw(str(f)).stderr
    f.write_text("world: nowhere.yaml\n")
    assert "world: no such file" in acw(str(f)).stderr
    f.write_text("agents: [\n")
    assert "invalid YAML" in acw(str(f)).stderr
    assert "cannot read file" in acw(str(tmp_path / "missing.yaml")).stderr


def test_world_path_is_relative_to_the_snapshot(tmp_path):
    import shutil

    from acw import paths

    shutil.copy(paths.DEFAULT_WORLD, tmp_path / "w.yaml")
    f = tmp_path / "s.yaml"
    f.write_text("world: w.yaml\nagents:\n  - {id: u, type: safety, position: charging_station_2}\n"
                 "tasks:\n  - {id: m, type: monitor, human: human_target_3, distance: 2, number: 1}\n")
    r = acw(str(f), "--json")
    assert r.returncode == 0, r.stderr
    assert [e["id"] for e in json.loads(r.stdout)["queues"]["u"]] == ["m"]
