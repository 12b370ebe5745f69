"""Crash safety: kill -9 the GCS with pending and running tasks, restart it on the
same database: every acknowledged task is back, agents rejoin, the mission completes."""

from __future__ import annotations

import asyncio

from acw.link.keys import load_key
from gcs.store import Store
from tests.gcs.scripted import GcsProcess, ScriptedCompanion, cli

SPEEDUP = 10.0


async def test_kill9_and_restart_on_the_same_db(tmp_path, fleet, key_file, gcs_planner):
    port = fleet.gcs_port
    db = tmp_path / "gcs.db"
    gcs = GcsProcess(tmp_path, port, key_file=key_file, speedup=SPEEDUP, db=db, planner_config=gcs_planner).start()
    key = load_key(key_file)
    comps: list[ScriptedCompanion] = []
    try:
        await gcs.wait_event("listening")

        async def add(*args: str) -> None:
            rc, out, err = await cli("task", "add", *args, port=port, key_file=key_file)
            assert rc == 0, out + err

        await add("deliver", "--id", "task_1", "--tool", "hammer", "--human", "human_target_2")
        await add("inspect", "--id", "task_2", "--wp", "0,0,2", "--wp", "10,10,2")
        # Two agents: task_1 and task_2 run, the monitoring waits behind them.
        comps = [await ScriptedCompanion(fleet.by_id(a), port, key, SPEEDUP).start() for a in ("uav_1", "uav_2")]
        await comps[0].wait_queue(["task_1"])
        await comps[1].wait_queue(["task_2"])
        await add("monitor", "--id", "task_3", "--human", "human_target_1", "--distance", "1.5", "--number", "2")
        await comps[1].wait_for(lambda c: "task_3" in c.ids)
        # Acknowledged, then killed at once: the task must survive.
        await add("inspect", "--id", "task_4", "--wp", "5,5,3")
        gcs.kill9()
        assert [t.id for t in Store(db).tasks()] == ["task_1", "task_2", "task_3", "task_4"]

        before = {c.v.id: c.version for c in comps}
        gcs2 = GcsProcess(tmp_path, port, key_file=key_file, speedup=SPEEDUP, db=db, planner_config=gcs_planner).start()
        try:
            started = await gcs2.wait_event("gcs_started")
            assert started["recovered"] == ["task_1", "task_2", "task_3", "task_4"]
            # The agents beacon again: new connections, replanned, queues sent with newer versions.
            await asyncio.gather(*(c.wait_for(lambda c, v=before[c.v.id]: c.version > v and c.queue)
                                   for c in comps))
            await comps[0].wait_for(lambda c: c.ids[:1] == ["task_1"])
            await comps[1].wait_for(lambda c: c.ids[:1] == ["task_2"])
            # The mission completes.
            await comps[0].result("task_1")
            await comps[1].result("task_2")
            await asyncio.gather(*(c.wait_for(lambda c: "task_4" not in c.ids or c.ids[0] == "task_4") for c in comps))
            holder = next(c for c in comps if c.ids[:1] == ["task_4"])
            await holder.result("task_4")
            await asyncio.gather(*(c.wait_queue(["task_3"]) for c in comps))
            rc, out, err = await cli("mission-over", port=port, key_file=key_file)
            assert rc == 0, err
            await gcs2.wait_event("gcs_exit", timeout=20)
            assert gcs2.proc.wait(10) == 0
            states = {t.id: t.state.value for t in Store(db).tasks(live_only=False)}
            assert states == {"task_1": "succeeded", "task_2": "succeeded", "task_3": "cancelled",
                              "task_4": "succeeded"}
        finally:
            gcs2.stop()
    finally:
        for c in comps:
            await c.stop()
        gcs.stop()
