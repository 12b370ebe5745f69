"""The dashboard's data layer on real structures: the GCS status document, journal records,
the client's replies, the form's parsing."""

from __future__ import annotations

import json

import pytest
from fake_source import phase2_status

from acw.status import StatusError
from acw.tasks import IntakeResult, TaskError
from console.client import Reply
from console.dashboard.derive import EventDeriver
from console.dashboard.form_data import check, parse_waypoints
from console.dashboard.journal_lines import journal_event
from console.dashboard.model import Answer, DashboardState, NodeState, Severity


def test_answer_from_the_clients_reply():
    assert Answer.parse(Reply(IntakeResult.REPLACED, "task_1 was an Inspect")) == Answer("replaced", "task_1 was an Inspect")
    assert not Answer.parse(Reply(IntakeResult.REJECTED, "unknown tool 'saw'")).ok
    assert Answer.parse(Reply(IntakeResult.UPDATED, "")).ok


def test_status_document_parsing():
    st = phase2_status()
    st["gcs"].update(plan_version=7, time=12.5)
    st["agents"][1].update(landed_state=2, permission_waiting="task_2", holding="hammer",
                           bt={"tree_hash": 1, "node_count": 3, "states": [1, 2, 3]})
    st["plan"]["timeline"] = [dict(st["plan"]["timeline"][0], agent=a, task_id="task_2", start=s, finish=f)
                              for a, s, f in (("uav_1", 5.0, 9.0), ("uav_2", 3.0, 11.0))]
    st["link"] = {"unsigned": 2, "bad_signature": 1, "replayed": 0, "frames_in": 100}
    snap = DashboardState.from_status(json.loads(json.dumps(st)))
    assert snap.dropped_frames == 3
    a = snap.agent("uav_2")
    assert a.flight == "in air" and a.waiting_permission and a.tool == "hammer"
    assert a.bt == {"0": NodeState.RUNNING, "1": NodeState.SUCCESS, "2": NodeState.FAILURE}
    assert snap.plan_version == 7 and snap.time == 12.5
    t = snap.task("task_2")
    assert (t.start, t.end) == (3.0, 11.0) and t.priority == 3
    assert [(b.agent, b.start, b.finish) for b in snap.timeline] == [("uav_1", 5.0, 9.0), ("uav_2", 3.0, 11.0)]


def test_a_document_that_is_not_one_names_the_field():
    st = phase2_status()
    del st["agents"][2]["id"]
    with pytest.raises(StatusError, match=r"agents\[2\]\.id: missing"):
        DashboardState.from_status(st)


def test_journal_lines():
    e = journal_event({"seq": 4, "t": 2.0, "event": "agent_connected", "id": "uav_3", "type": "safety"})
    assert e.text == "[beaconCallback] New Agent connected: uav_3" and e.agent == "uav_3" and e.seq == 4
    e = journal_event({"seq": 5, "event": "battery_enough", "id": "uav_1", "enough": False})
    assert e.severity is Severity.WARNING and "NOT enough" in e.text
    e = journal_event({"seq": 6, "event": "task_succeeded", "id": "task_1", "agent": "uav_1"})
    assert "SUCCEEDED. Reallocating just in case..." in e.text
    e = journal_event({"seq": 7, "event": "something_new", "x": 1})
    assert e.text == "[something_new] x=1"
    e = journal_event({"seq": 8, "event": "image", "agent": "uav_2", "task": "task_2", "waypoint": [10.0, 0.5, 2.0],
                       "new": True, "done": 3, "remaining": 7})
    assert e.text == "[imageCB] (uav_2) task_2: waypoint (10, 0.5, 2) imaged, 3/10" and e.agent == "uav_2"
    e = journal_event({"seq": 9, "event": "image_ignored", "agent": "uav_2", "task": "task_9", "reason": "unknown task"})
    assert e.severity is Severity.WARNING and e.text.endswith("ignored: unknown task")
    e = journal_event({"seq": 10, "event": "image_ignored", "agent": "uav_2", "task": "task_2",
                       "reason": "the task already succeeded"})
    assert e.severity is Severity.INFO


def test_derived_events_describe_changes():
    d = EventDeriver()
    st = phase2_status()
    assert d(DashboardState.from_status(st)) == []
    st["agents"][0]["connected"] = False
    st["tasks"][1]["state"] = "assigned"
    lines = [e.text for e in d(DashboardState.from_status(st))]
    assert any("Connection lost with uav_1" in x for x in lines)
    assert any("task_2: pending → assigned" in x for x in lines)


def test_form_parsing():
    assert parse_waypoints("(0, 0, 2) (10, 10, 2)") == [[0, 0, 2], [10, 10, 2]]
    with pytest.raises(TaskError):
        parse_waypoints("1,2")
    from acw.config import load_world

    world = load_world()
    data, task, why = check({"type": "monitor", "id": "m", "human": "human_target_1", "distance": "1.5",
                             "number": "0"}, world)
    assert task is None and "at least 1" in why and data is not None
    data, task, why = check({"type": "deliver", "id": "d", "tool": "hammer", "human": "human_target_2"}, world)
    assert task is not None and data == {"id": "d", "type": "deliver", "tool": "hammer", "human": "human_target_2"}
