"""`acw permit` through the real CLI against a real GCS process: a grant for a hand-over the
agent never asked for is refused with the reason (exit 1), journaled, and changes nothing;
a grant after the request reaches the companion; `--auto-permit` still grants by itself."""

from __future__ import annotations

import json

import pytest

from acw.link.keys import load_key
from tests.gcs.scripted import GcsProcess, ScriptedCompanion, cli

SPEEDUP = 10.0


async def _start(tmp_path, fleet, key_file, gcs_planner, extra: list[str] | None = None):
    gcs = GcsProcess(tmp_path, fleet.gcs_port, key_file=key_file, speedup=SPEEDUP, planner_config=gcs_planner,
                     extra=extra).start()
    await gcs.wait_event("listening")
    rc, _, err = await cli("task", "add", "deliver", "--id", "task_1", "--tool", "hammer", "--human",
                           "human_target_2", port=fleet.gcs_port, key_file=key_file)
    assert rc == 0, err
    comp = await ScriptedCompanion(fleet.by_id("uav_1"), fleet.gcs_port, load_key(key_file), SPEEDUP).start()
    await comp.wait_queue(["task_1"])
    return gcs, comp


@pytest.fixture
async def running(tmp_path, fleet, key_file, gcs_planner):
    gcs, comp = await _start(tmp_path, fleet, key_file, gcs_planner)
    try:
        yield gcs, comp
    finally:
        await comp.stop()
        gcs.stop()


async def test_permit_nobody_asked_for_is_refused(running, fleet, key_file):
    gcs, comp = running
    mark = gcs.mark()
    # uav_1 has the delivery at the head of its queue but has not asked yet.
    rc, out, err = await cli("permit", "uav_1", port=fleet.gcs_port, key_file=key_file)
    assert rc == 1 and "uav_1 has not asked for permission" in err, (rc, out, err)
    refused = await gcs.wait_event("permission_refused", after=mark)
    assert refused["agent"] == "uav_1" and "has not asked" in refused["reason"]
    # Nothing changed: nothing was sent, nothing is waiting, a later request still waits for the operator.
    rc, out, err = await cli("status", "--json", port=fleet.gcs_port, key_file=key_file)
    assert rc == 0 and json.loads(out)["permissions"] == [], out
    assert not [e for e in gcs.events()[mark:] if e["event"] == "permission_granted"]
    await comp.ask_permission("task_1")
    await gcs.wait_event("permission_requested", after=mark)
    assert comp.permissions == []  # not granted on the strength of the refused permit
    # The wrong task is refused too, then the right grant goes through.
    rc, out, err = await cli("permit", "uav_1", "--task", "task_9", port=fleet.gcs_port, key_file=key_file)
    assert rc == 1 and "task_1, not task_9" in err, (rc, out, err)
    rc, out, err = await cli("permit", "uav_1", port=fleet.gcs_port, key_file=key_file)
    assert rc == 0, (out, err)
    await comp.wait_for(lambda c: c.permissions == ["task_1"])
    # Granted once: a second permit has nothing to grant.
    rc, out, err = await cli("permit", "uav_1", port=fleet.gcs_port, key_file=key_file)
    assert rc == 1 and "has not asked" in err


async def test_auto_permit_still_grants(tmp_path, fleet, key_file, gcs_planner):
    gcs, comp = await _start(tmp_path, fleet, key_file, gcs_planner, extra=["--auto-permit", "2"])
    try:
        await comp.ask_permission("task_1")
        granted = await gcs.wait_event("permission_granted")
        assert granted["auto"] is True and granted["id"] == "task_1"
        await comp.wait_for(lambda c: c.permissions == ["task_1"])
    finally:
        await comp.stop()
        gcs.stop()
