"""Thesis Phase II end to end (§5.2): `acw gcs --policy thesis` as a process, five scripted
companions on the real link layer (signed), every step driven through the real CLI.

Allocations checked: Code 5.12 (as corrected: one waypoint subset per inspector), 5.14, 5.15, 5.16, 5.18, 5.19,
5.20, 5.21, 5.22, then mission over (5.23) and exit 0. Along the way: replans that
change nothing send nothing (5.15, Code 4.5's planned halts)."""

from __future__ import annotations

import asyncio

from acw.link.keys import load_key
from acw.tasks import TaskOutcome
from tests.gcs.scripted import GcsProcess, ScriptedCompanion, cli

SPEEDUP = 10.0
WPS = ["--wp", "0,0,2", "--wp", "10,10,2", "--wp", "0,10,4", "--wp", "10,0,2"]


async def test_phase2_through_the_cli(tmp_path, fleet, key_file, gcs_planner):
    port = fleet.gcs_port
    gcs = GcsProcess(tmp_path, port, key_file=key_file, speedup=SPEEDUP, planner_config=gcs_planner).start()
    comps: dict[str, ScriptedCompanion] = {}
    try:
        await gcs.wait_event("listening")

        async def run(*args: str, expect: int = 0) -> str:
            rc, out, err = await cli(*args, port=port, key_file=key_file)
            assert rc == expect, f"acw {' '.join(args)} -> {rc}\n{out}\n{err}"
            return out + err

        async def queues(expected: dict[str, list[str]]) -> None:
            await asyncio.gather(*(comps[a].wait_queue(q) for a, q in expected.items()))

        # Code 5.10: tasks before any agent is connected.
        await run("task", "add", "deliver", "--id", "task_1", "--tool", "hammer", "--human", "human_target_2")
        await run("task", "add", "inspect", "--id", "task_2", *WPS)
        await run("task", "add", "monitor", "--id", "task_3", "--human", "human_target_1",
                  "--distance", "1.5", "--number", "4")
        await gcs.wait_event("plan", lambda e: e.get("no_agents"))

        # Code 5.12 (corrected): the five agents connect.
        key = load_key(key_file)
        for v in fleet.vehicles:
            comps[v.id] = await ScriptedCompanion(v, port, key, SPEEDUP).start()
        await queues({"uav_1": ["task_1"], "uav_2": ["task_2", "task_3"], "uav_3": ["task_2", "task_3"],
                      "uav_4": ["task_3"], "uav_5": ["task_3"]})
        st = __import__("json").loads(await run("status", "--json"))
        assert {a["id"]: a["queue"] for a in st["agents"]}["uav_2"] == ["task_2", "task_3"]
        assert all(a["connected"] for a in st["agents"])
        assert {t["id"]: (t["state"], t["agents"]) for t in st["tasks"]}["task_2"] == ("running", ["uav_2", "uav_3"])
        text = await run("status")
        assert "uav_3" in text and "queue: task_2 task_3" in text
        listing = await run("task", "list")
        assert "task_3" in listing and "uav_2, uav_3, uav_4, uav_5" in listing
        assert "0/4 waypoints done" in text and "0/4 waypoints done" in listing

        # Code 5.14: the inspection ends (each inspector reports its own half), images first.
        mine = next(e for e in comps["uav_3"].queue if e.id == "task_2").waypoints
        await comps["uav_3"].image("task_2", mine[0])
        await gcs.wait_event("image", lambda e: e["replan"] == "")  # its own waypoint: no replan
        assert "1/4 waypoints done" in await run("status")
        await comps["uav_3"].result("task_2")
        await comps["uav_3"].wait_queue(["task_3"])
        await comps["uav_2"].result("task_2")
        await queues({"uav_1": ["task_1"], "uav_2": ["task_3"], "uav_3": ["task_3"], "uav_4": ["task_3"],
                      "uav_5": ["task_3"]})

        # Tool hand-over permission, then Code 5.15: the delivery ends; the plan does not change,
        # so nothing is sent (the companion popped the task itself).
        await comps["uav_1"].ask_permission("task_1")
        await gcs.wait_event("permission_requested")
        await run("permit", "uav_1")
        await comps["uav_1"].wait_for(lambda c: c.permissions == ["task_1"])
        received = {a: len(c.received) for a, c in comps.items()}
        mark = gcs.mark()
        await comps["uav_1"].result("task_1")
        plan = await gcs.wait_event("plan", after=mark)
        assert plan["changed"] == [] and plan["queues"]["uav_1"] == []
        await asyncio.sleep(0.2)
        assert {a: len(c.received) for a, c in comps.items()} == received
        assert not [e for e in gcs.events()[mark:] if e["event"] == "queue_sent"]

        # Code 5.16: two new tasks.
        await run("task", "add", "deliver", "--id", "task_4", "--tool", "hammer", "--human", "human_target_2")
        await run("task", "add", "inspect", "--id", "task_5", *WPS)
        await queues({"uav_1": ["task_4"], "uav_2": ["task_5", "task_3"], "uav_3": ["task_5", "task_3"],
                      "uav_4": ["task_3"], "uav_5": ["task_3"]})
        # Code 4.5: the preempted monitoring's halt is planned: no replan.
        mark = gcs.mark()
        await comps["uav_2"].result("task_3", TaskOutcome.HALTED, "replan")
        await gcs.wait_event("task_halted", after=mark)
        await asyncio.sleep(0.1)
        assert not [e for e in gcs.events()[mark:] if e["event"] == "plan"]
        await comps["uav_1"].result("task_4")
        await comps["uav_3"].result("task_5")
        await comps["uav_3"].wait_queue(["task_3"])
        await comps["uav_2"].result("task_5")
        await queues({"uav_1": [], "uav_2": ["task_3"], "uav_3": ["task_3"], "uav_4": ["task_3"],
                      "uav_5": ["task_3"]})

        # Code 5.18: the monitoring number becomes 5 (same id, same type: updated).
        out = await run("task", "add", "monitor", "--id", "task_3", "--human", "human_target_1",
                        "--distance", "1.5", "--number", "5")
        assert out.startswith("updated")
        five = {a: ["task_3"] for a in comps}
        await queues(five)

        # Code 5.19: two batteries fail (companions halt for battery first: no replan for that).
        await asyncio.gather(comps["uav_2"].battery(False), comps["uav_3"].battery(False))
        await gcs.wait_event("plan", lambda e: e["queues"].get("uav_2") == [] and e["queues"].get("uav_3") == [])
        await queues({"uav_1": ["task_3"], "uav_2": [], "uav_3": [], "uav_4": ["task_3"], "uav_5": ["task_3"]})

        # Code 5.20: both are full again.
        await asyncio.gather(comps["uav_2"].battery(True), comps["uav_3"].battery(True))
        await queues(five)

        # Code 5.21: uav_4's companion dies; after the beacon time-out the others re-form.
        await comps["uav_4"].stop()
        lost = await gcs.wait_event("agent_lost", lambda e: e["id"] == "uav_4")
        plan = await gcs.wait_event("plan", lambda e: "uav_4" not in e["queues"] and e["seq"] > lost["seq"])
        assert plan["queues"] == {"uav_1": ["task_3"], "uav_2": ["task_3"], "uav_3": ["task_3"], "uav_5": ["task_3"]}
        survivors = [comps[a] for a in ("uav_1", "uav_2", "uav_3", "uav_5")]
        await asyncio.gather(*(c.wait_for(lambda c: len(c.queue[0].agents) == 4) for c in survivors))

        # Code 5.22: it comes back, as a new connection.
        comps["uav_4"] = await ScriptedCompanion(fleet.by_id("uav_4"), port, key, SPEEDUP).start()
        await queues(five)
        await asyncio.gather(*(c.wait_for(lambda c: len(c.queue[0].agents) == 5) for c in comps.values()))

        # Code 5.23: mission over; every agent goes home and stops; the GCS ends with 0.
        await run("mission-over")
        await asyncio.gather(*(c.wait_for(lambda c: c.mission_over) for c in comps.values()))
        await gcs.wait_event("gcs_exit", timeout=20)
        assert gcs.proc.wait(10) == 0
        out = gcs.output()
        # The .tlog of the GCS's traffic (docs/design.md §7) reads back with the acw dialect.
        from acw.link.tlog import read_tlog

        types = {m.get_type() for _, m in read_tlog(tmp_path / "gcs.tlog")}
        assert {"ACW_AGENT_BEACON", "ACW_PLANNER_BEACON", "ACW_LIST_COUNT", "ACW_LIST_ENTRY", "ACW_TASK_RESULT",
                "ACW_INTAKE_RESULT", "ACW_MISSION_OVER"} <= types
        for line in ("[beaconCallback] New Agent connected: uav_1", "[performTaskAllocation] Tasks Allocated:",
                     "[taskResultCB] (uav_1) task_1(DeliverTool) SUCCEEDED. Reallocating just in case...",
                     "[checkBeaconsTimeout] Beacon Timeout. uav_4", "[incomingTask] Received a New Task:",
                     "FAILED but seems to be planned", "[batteryEnoughCB] (uav_2) Noticed that battery_enough_ = false",
                     "[Planner] Mission Over. Waiting for the agents to finish", "[main] Ending..."):
            assert line in out, line
    finally:
        for c in comps.values():
            await c.stop()
        gcs.stop()
