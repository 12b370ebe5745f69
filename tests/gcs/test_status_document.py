"""The status document (acw/status.py): the service's real document parses back equal, the
JSON shape stays the documented one, and a bad document is refused naming the field."""

from __future__ import annotations

import json
from dataclasses import replace

import pytest

from acw.status import STATUS_VERSION, BtStatus, StatusDocument, StatusError
from acw.tasks import AcwType, TaskState
from gcs.service import GcsService
from gcs.store import Store

DELIVER = {"id": "task_1", "type": "deliver", "tool": "hammer", "human": "human_target_2"}
INSPECT = {"id": "task_2", "type": "inspect", "waypoints": [[0, 0, 2], [10, 10, 2], [0, 10, 4], [10, 0, 2]]}
MONITOR = {"id": "task_3", "type": "monitor", "human": "human_target_1", "distance": 1.5, "number": 5}

AGENT_KEYS = ["id", "type", "connected", "sysid", "battery", "battery_enough", "queue", "queue_version",
              "held_version", "position", "landed_state", "armed", "mode", "telemetry_age", "holding",
              "last_beacon_age", "drain_ratio", "permission_waiting", "bt", "autopilot_link"]
TASK_KEYS = ["id", "type", "state", "agents", "arrival", "reason", "params", "waypoints_total", "waypoints_done",
             "done"]


class Clock:
    def __init__(self) -> None:
        self.t = 10.0

    def __call__(self) -> float:
        return self.t


@pytest.fixture
def busy(world, planner_config, fleet, tmp_path) -> GcsService:
    """A service with the real planner, part of the fleet connected, telemetry, a BT
    status, a waiting permission and a pending task."""
    clock = Clock()
    s = GcsService(world, planner_config, Store(tmp_path / "gcs.db"), fleet=fleet, now=clock, quiet=True)
    types = [AcwType.SAFETY, AcwType.INSPECTION, AcwType.SAFETY]  # no physical: the delivery stays pending
    for i, t in enumerate(types, 1):
        s.on_beacon(f"uav_{i}", t, i, 191)
        s.on_telemetry(i, position=(float(i), 2.5, 0.0), battery=0.9 - 0.1 * i, landed=1, armed=False, mode="Hold")
    for t in (DELIVER, INSPECT, MONITOR):
        s.intake(t)
    s.on_telemetry(4, position=(10.0, 10.5, 2.0), landed=2)  # uav_4, not connected, hovers at a waypoint
    clock.t = 12.25
    s.flush()
    s.on_bt_status("uav_2", BtStatus(7, 3, (1, 2, 3), 11.5))
    s.on_permission_request("uav_1", "task_1")
    s.registry.autopilot_link(s.registry.agents["uav_3"], "telemetry_frozen")  # as its beacon said
    clock.t = 13.0
    return s


def test_the_services_document_parses_back_equal(busy):
    raw = busy.status()
    doc = StatusDocument.from_dict(json.loads(json.dumps(raw)))
    assert doc == busy.status_document()
    assert doc.to_dict() == raw
    assert doc.version == STATUS_VERSION and raw["version"] == STATUS_VERSION
    assert doc.plan.timeline and doc.plan.time == 12.25 and doc.gcs.time == 13.0
    assert doc.agent("uav_2").bt == BtStatus(7, 3, (1, 2, 3), 11.5)
    assert doc.agent("uav_3").autopilot_link == "telemetry_frozen" and not doc.agent("uav_3").autopilot_link_ok
    assert doc.agent("uav_1").autopilot_link == "ok" and doc.agent("uav_1").autopilot_link_ok
    assert [p.to_dict() for p in doc.pending] == raw["pending"]
    assert doc.task("task_1").state is TaskState.PENDING and doc.pending[0].id == "task_1"
    assert doc.plan.pending["task_1"] == doc.pending[0].reason
    (o,) = doc.obstacles
    assert (o.sysid, o.cause, o.blocks, dict(o.withheld)) == (4, "no_companion", (), {"task_2": ((10.0, 10.0, 2.0),)})


def test_the_documented_shape(busy):
    raw = busy.status()
    assert list(raw) == ["version", "gcs", "agents", "tasks", "pending", "humans", "permissions", "plan",
                         "obstacles"]
    assert raw["obstacles"] == [{"sysid": 4, "position": [10.0, 10.5, 2.0], "cause": "no_companion", "blocks": [],
                                 "withheld": {"task_2": [[10.0, 10.0, 2.0]]}}]
    assert list(raw["gcs"]) == ["policy", "plan_version", "mission_over", "time", "replans", "queues_sent"]
    assert all(list(a) == AGENT_KEYS for a in raw["agents"])
    assert all(list(t) == TASK_KEYS for t in raw["tasks"])
    assert len(raw["agents"]) == 5  # the whole fleet file, offline ones too
    off = raw["agents"][4]
    assert (off["connected"], off["battery"], off["bt"], off["queue"], off["mode"]) == (False, None, {}, [], None)
    assert raw["agents"][1]["bt"] == {"tree_hash": 7, "node_count": 3, "states": [1, 2, 3], "time": 11.5}
    assert raw["agents"][0]["position"] == [1.0, 2.5, 0.0]
    assert [a["autopilot_link"] for a in raw["agents"]] == ["ok", "ok", "telemetry_frozen", "ok", "ok"]
    assert raw["permissions"] == [{"agent": "uav_1", "task": "task_1"}]
    assert list(raw["plan"]) == ["time", "objective", "timeline", "pending"]
    assert {"agent", "task_id", "start", "served", "finish"} <= set(raw["plan"]["timeline"][0])
    assert raw["humans"]["human_target_1"] == [0.0, 10.0, 1.85] or len(raw["humans"]["human_target_1"]) == 3


def test_before_any_plan(world, planner_config, tmp_path):
    s = GcsService(world, planner_config, Store(tmp_path / "gcs.db"), quiet=True, now=lambda: 0.0)
    raw = s.status()
    assert raw["plan"] == {"time": None, "objective": None, "timeline": [], "pending": {}}
    assert raw["obstacles"] == []
    assert StatusDocument.from_dict(raw).to_dict() == raw


def test_link_counters_and_a_document_without_version(busy):
    doc = replace(busy.status_document(), link={"frames_in": 12, "unsigned": 1})
    raw = doc.to_dict()
    assert raw["link"] == {"frames_in": 12, "unsigned": 1}
    assert StatusDocument.from_dict(json.loads(json.dumps(raw))) == doc
    del raw["version"]
    assert StatusDocument.from_dict(raw) == doc


def test_a_document_without_autopilot_link_reads_ok(busy):
    """An older GCS's document (no `autopilot_link`) still parses: every link reads "ok"."""
    raw = json.loads(json.dumps(busy.status()))
    for a in raw["agents"]:
        del a["autopilot_link"]
    doc = StatusDocument.from_dict(raw)
    assert all(a.autopilot_link == "ok" for a in doc.agents)
    assert doc.agent("uav_2") == replace(busy.status_document().agent("uav_2"), autopilot_link="ok")


def test_inspection_progress_round_trips_and_an_older_document_reads(busy):
    """Done waypoints are in the document (counts and the list, in the task's order); an older
    GCS's document (only `done_waypoints`) still parses, its total read from the parameters."""
    busy.on_image("uav_2", "task_2", (0.0, 10.0, 4.0))
    busy.on_image("uav_2", "task_2", (0.0, 0.0, 2.0))
    raw = json.loads(json.dumps(busy.status()))
    task = next(t for t in raw["tasks"] if t["id"] == "task_2")
    assert (task["waypoints_total"], task["waypoints_done"], task["done"]) == (4, 2, [[0.0, 0.0, 2.0], [0.0, 10.0, 4.0]])
    assert all((t["waypoints_total"], t["waypoints_done"], t["done"]) == (0, 0, []) for t in raw["tasks"]
               if t["type"] != "inspect")
    doc = StatusDocument.from_dict(raw)
    assert doc == busy.status_document() and doc.to_dict() == raw
    for t in raw["tasks"]:
        t["done_waypoints"] = t.pop("waypoints_done")
        del t["waypoints_total"], t["done"]
    old = StatusDocument.from_dict(raw).task("task_2")
    assert (old.waypoints_total, old.waypoints_done, old.done) == (4, 2, ())


def test_a_document_without_obstacles_reads_none(busy):
    """An older GCS's document (no `obstacles`) still parses."""
    raw = json.loads(json.dumps(busy.status()))
    del raw["obstacles"]
    assert StatusDocument.from_dict(raw) == replace(busy.status_document(), obstacles=())


@pytest.mark.parametrize("edit, field", [
    (lambda d: d["agents"][1].pop("battery"), "agents[1].battery: missing"),
    (lambda d: d["agents"][0].update(queue_version="3"), "agents[0].queue_version: expected an integer"),
    (lambda d: d["agents"][0].update(type="helicopter"), "agents[0].type: unknown value"),
    (lambda d: d["tasks"][2].update(state="lost"), "tasks[2].state: unknown value"),
    (lambda d: d["gcs"].pop("policy"), "gcs.policy: missing"),
    (lambda d: d["plan"]["timeline"][0].update(start=None), "plan.timeline[0].start: expected a number"),
    (lambda d: d["humans"].update(human_target_1=[1, 2]), "humans.human_target_1: expected [x, y, z]"),
    (lambda d: d.pop("plan"), "plan: missing"),
    (lambda d: d.update(version=2), "version: this reader knows status version 1"),
    (lambda d: d["agents"][2].update(autopilot_link="meh"), "agents[2].autopilot_link: unknown value"),
    (lambda d: d["agents"][2].update(autopilot_link=True), "agents[2].autopilot_link: expected a string"),
    (lambda d: d["obstacles"][0].update(sysid="4"), "obstacles[0].sysid: expected an integer"),
    (lambda d: d["tasks"][1].update(waypoints_done="2"), "tasks[1].waypoints_done: expected an integer"),
    (lambda d: d["tasks"][1].update(done=[[1, 2]]), "tasks[1].done[0]: expected [x, y, z]"),
    (lambda d: d["obstacles"][0]["withheld"]["task_2"].append([1, 2]), "obstacles[0].withheld.task_2[1]: expected"),
    (lambda d: d.update(obstacles={}), "obstacles: expected a list"),
])
def test_bad_documents_name_the_field(busy, edit, field):
    raw = json.loads(json.dumps(busy.status()))
    edit(raw)
    with pytest.raises(StatusError, match=field.replace("[", r"\[").replace("]", r"\]")):
        StatusDocument.from_dict(raw)
