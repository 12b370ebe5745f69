"""Every frame in and out lands in a .tlog that pymavlink's tools read."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

from pymavlink import mavutil

from acw.dialect import mavlink
from acw.link import COMPANION_COMPID, GCS_COMPID, GCS_SYSID, Endpoint, ListTransfers, codec
from acw.link.tlog import read_tlog, use_acw_dialect_in_mavutil
from acw.tasks import Assignment, Task, TaskType

from .conftest import GCS, LOCAL, introduce


async def record(tmp_path: Path, key, clock) -> tuple[Path, Endpoint]:
    path = tmp_path / "gcs.tlog"
    gcs = await Endpoint.server(LOCAL, sysid=GCS_SYSID, compid=GCS_COMPID, signing_key=key, clock=clock, tlog=str(path))
    agent = await Endpoint.client(gcs.local_address, bind=LOCAL, sysid=1, compid=COMPANION_COMPID, signing_key=key,
                                  clock=clock)
    try:
        await introduce(gcs, agent)
        agent.send(mavlink.MAVLink_heartbeat_message(18, 8, 0, 0, 4, 3))
        ListTransfers(agent)
        wps = ((1.0, 2.0, 3.0), (4.0, 5.0, 6.0))
        await ListTransfers(gcs).send_queue((1, COMPANION_COMPID), 3, [Assignment(Task("t1", TaskType.INSPECT, waypoints=wps), waypoints=wps)])
        await agent.send_acked(codec.make("ACW_TASK_RESULT", task_id="t1", cause="done"), GCS)
    finally:
        await agent.close()
        await gcs.close()
    return path, gcs


async def test_tlog_holds_every_frame_in_and_out(tmp_path, key, clock):
    path, gcs = await record(tmp_path, key, clock)
    frames = list(read_tlog(path))
    assert len(frames) == gcs.stats.frames_out + gcs.stats.frames_in
    types = [m.get_type() for _, m in frames]
    assert {"HEARTBEAT", "ACW_AGENT_BEACON", "ACW_LIST_COUNT", "ACW_LIST_ENTRY", "ACW_LIST_WAYPOINTS", "ACW_LIST_ACK",
            "ACW_TASK_RESULT", "ACW_ACK"} <= set(types)
    times = [t for t, _ in frames]
    assert times == sorted(times) and abs(times[0] - __import__("time").time()) < 60


async def test_mavutil_and_mavlogdump_read_it(tmp_path, key, clock, monkeypatch):
    path, gcs = await record(tmp_path, key, clock)
    total = gcs.stats.frames_out + gcs.stats.frames_in
    # Plain mavlogdump (common dialect): every frame is listed, ours as UNKNOWN_46xxx.
    out = subprocess.run([sys.executable, "-m", "pymavlink.tools.mavlogdump", "--dialect", "common", str(path)],
                         capture_output=True, text=True, timeout=60)
    assert out.returncode == 0, out.stderr
    lines = [ln for ln in out.stdout.splitlines() if ln.strip()]
    assert len(lines) == total and any("HEARTBEAT" in ln for ln in lines)
    # mavlogdump through acw.link.dump decodes our messages.
    out = subprocess.run([sys.executable, "-m", "acw.link.dump", str(path), "--types", "ACW_TASK_RESULT"],
                         capture_output=True, text=True, timeout=60)
    assert out.returncode == 0, out.stderr
    assert "ACW_TASK_RESULT" in out.stdout and "task_id : t1" in out.stdout
    # And mavutil.mavlink_connection on the file, in-process, with the acw dialect.
    monkeypatch.setattr(mavutil, "mavlink", mavutil.mavlink)
    monkeypatch.setattr(mavutil, "set_dialect", mavutil.set_dialect)
    monkeypatch.setattr(mavutil, "current_dialect", mavutil.current_dialect)
    monkeypatch.setenv("MAVLINK20", "1")
    use_acw_dialect_in_mavutil()
    log = mavutil.mavlink_connection(str(path))
    seen = []
    while (m := log.recv_msg()) is not None:
        seen.append(m.get_type())
    assert len(seen) == total and "ACW_LIST_WAYPOINTS" in seen
