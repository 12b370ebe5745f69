"""Inspection progress with `acw gcs` as a real process: images reach the database through a
link losing 30 % of the datagrams each way, done waypoints survive a kill -9 of the GCS, the
queues planned after it leave them out, and an inspection imaged whole ends SUCCEEDED though
its inspector dies before its result."""

from __future__ import annotations

import asyncio
import sqlite3
from pathlib import Path

from acw.link.keys import load_key
from acw.link.lossy import LossyRelay
from acw.tasks import TaskState
from gcs.store import Store
from tests.gcs.scripted import GcsProcess, ScriptedCompanion, cli

SPEEDUP = 10.0
WPS = [(0.0, 0.0, 2.0), (10.0, 10.0, 2.0), (0.0, 10.0, 4.0), (10.0, 0.0, 2.0), (4.5, 4.5, 3.0), (-3.3, 7.7, 2.5)]


def wp_args(wps: list[tuple[float, float, float]]) -> list[str]:
    return ["--wp=" + ",".join(f"{c:g}" for c in w) for w in wps]  # "=": a negative x is no option


def done_in_db(db: Path, task_id: str) -> set[tuple[float, ...]]:
    """The done waypoints as another reader of the database sees them (committed ones only)."""
    import json

    con = sqlite3.connect(f"file:{db}?mode=ro", uri=True)
    try:
        row = con.execute("SELECT done FROM tasks WHERE id = ?", (task_id,)).fetchone()
    finally:
        con.close()
    return {tuple(w) for w in json.loads(row[0])} if row else set()


async def wait_until(cond, timeout: float, what: str) -> None:
    loop = asyncio.get_running_loop()
    deadline = loop.time() + timeout
    while not cond():
        if loop.time() > deadline:
            raise AssertionError(f"{what}: not within {timeout} s")
        await asyncio.sleep(0.05)


def share(c: ScriptedCompanion, task_id: str) -> list[tuple[float, ...]]:
    e = next((e for e in c.queue if e.id == task_id), None)
    return [] if e is None else list(e.waypoints or e.task.waypoints)


async def test_images_through_30_percent_loss_are_stored_once_each(tmp_path, fleet, key_file, gcs_planner):
    port = fleet.gcs_port
    gcs = GcsProcess(tmp_path, port, key_file=key_file, speedup=SPEEDUP, planner_config=gcs_planner).start()
    relay = None
    comp = None
    try:
        await gcs.wait_event("listening")
        rc, out, err = await cli("task", "add", "inspect", "--id", "task_2", *wp_args(WPS), port=port,
                                 key_file=key_file)
        assert rc == 0, out + err
        relay = LossyRelay(("127.0.0.1", port), loss_up=0.3, loss_down=0.3, seed=11)
        _, relay_port = await relay.start()
        comp = await ScriptedCompanion(fleet.by_id("uav_2"), relay_port, load_key(key_file), SPEEDUP).start()
        await comp.wait_for(lambda c: len(share(c, "task_2")) == len(WPS), timeout=30)
        # Every image at once, each retried by the link layer until acknowledged.
        await asyncio.wait_for(asyncio.gather(*(comp.image("task_2", w) for w in share(comp, "task_2"))), 60)
        ev = await gcs.wait_event("task_succeeded", lambda e: e["id"] == "task_2")
        assert ev["by"] == "images" and ev["agent"] == "uav_2"
        images = [e for e in gcs.events() if e["event"] == "image"]
        assert sorted(tuple(e["waypoint"]) for e in images) == sorted(WPS)  # each once: retries deduplicated
        assert all(e["new"] and e["replan"] == "" for e in images)  # its own waypoints: no replan per image
        assert not [e for e in gcs.events() if e["event"] == "image_ignored"]
        assert done_in_db(gcs.db, "task_2") == set(WPS)
        assert relay.dropped > 0 and comp.ep.stats.retries > 0
    finally:
        if comp:
            await comp.stop()
        if relay:
            relay.close()
        gcs.stop()


async def test_done_waypoints_survive_kill9_and_later_queues_leave_them_out(tmp_path, fleet, key_file, gcs_planner):
    port = fleet.gcs_port
    db = tmp_path / "gcs.db"
    key = load_key(key_file)
    gcs = GcsProcess(tmp_path, port, key_file=key_file, speedup=SPEEDUP, db=db, planner_config=gcs_planner).start()
    gcs2 = None
    comp = None
    try:
        await gcs.wait_event("listening")
        wps = WPS[:4]
        rc, out, err = await cli("task", "add", "inspect", "--id", "task_2", *wp_args(wps), port=port,
                                 key_file=key_file)
        assert rc == 0, out + err
        comp = await ScriptedCompanion(fleet.by_id("uav_2"), port, key, SPEEDUP).start()
        await comp.wait_for(lambda c: len(share(c, "task_2")) == 4)
        first, second, *rest = share(comp, "task_2")
        await comp.image("task_2", first)
        await comp.image("task_2", second)
        # Acknowledged is not yet stored (the link layer acknowledges before the handler runs):
        # kill once another reader sees both committed.
        await wait_until(lambda: done_in_db(db, "task_2") == {first, second}, 10, "images committed")
        gcs.kill9()

        before = comp.version
        gcs2 = GcsProcess(tmp_path, port, key_file=key_file, speedup=SPEEDUP, db=db, planner_config=gcs_planner)
        gcs2.start()
        await gcs2.wait_event("gcs_started")
        # The companion beacons again: a new connection, a new queue without the done waypoints.
        await comp.wait_for(lambda c: c.version > before and share(c, "task_2"), timeout=20)
        assert sorted(share(comp, "task_2")) == sorted(rest)
        # Its last images, then it dies before its result: the task ends all the same.
        for w in rest:
            await comp.image("task_2", w)
        await comp.stop()
        comp = None
        await gcs2.wait_event("task_succeeded", lambda e: e["id"] == "task_2" and e["by"] == "images")
        status = Store(db).get("task_2")
        assert status.state is TaskState.SUCCEEDED and set(status.done) == set(wps)
    finally:
        if comp:
            await comp.stop()
        if gcs2:
            gcs2.stop()
        gcs.stop()
