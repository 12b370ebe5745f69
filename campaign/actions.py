"""The timeline's actions: what each scenario action does to the run.

Operator actions go through the GCS client, simulator faults through SIM_* parameters,
network faults through the relay, process faults through the supervisor (see control.py,
netem.py, processes.py). Each returns what happened for the report, or "!" + the reason
when it could not be done (the step is then an error).
"""

from __future__ import annotations

import os
from typing import TYPE_CHECKING, Any

from campaign.control import BATTERY_MODE

if TYPE_CHECKING:
    from campaign.runner import Runner


async def perform(r: "Runner", action: str, args: Any) -> str:
    """Do it; returns what happened, or '!' + the reason when it could not be done."""
    t = r.now()
    obs = r.obs
    if action in ("add_task", "change_task"):
        answers = []
        for task in args:
            reply = await r.gcs.call("add_task", task)
            answers.append(f"{task['id']} {reply.result.name.lower()}")
            if not reply.ok:
                return f"!GCS rejected {task['id']}: {reply.reason}"
            obs.acked[task["id"]] = r.now()  # when the acknowledgement arrived, not when asked
            obs.note(t, "operator", f"task {task['id']}")
        return ", ".join(answers)
    if action == "cancel_task":
        reply = await r.gcs.call("cancel_task", args)
        if not reply.ok:
            return f"!GCS refused to cancel {args}: {reply.reason}"
        obs.cancelled.add(args)
        return f"{args} {reply.result.name.lower()}"
    if action == "move_human":
        reply = await r.gcs.call("move_human", args["human"], args["to"])
        return ("!" if not reply.ok else "") + f"{args['human']} → {args['to']}: {reply.reason}"
    if action == "permit":
        reply = await r.gcs.call("permit", args, "")
        obs.note(t, args, "permit")
        return ("!" if not reply.ok else "") + f"permission for {args}: {reply.reason}"
    if action == "mission_over":
        for name in ["gcs"] + list(r.sc.agents):
            r.sup.procs[name].must_exit_zero = True
        reply = await r.gcs.call("mission_over", "campaign")
        r.mission_over_sent = True
        obs.note(t, "operator", "mission over")
        return ("!" if not reply.ok else "") + f"mission over: {reply.reason}"
    if action == "set_battery":
        bad = await r.stub.set_many(args["vehicles"], "SIM_BAT_LEVEL", args["level"])
        for v in args["vehicles"]:
            obs.note(t, v, f"battery {args['level']:.0%}")
        return f"!no confirmation from {bad}" if bad else f"battery of {', '.join(args['vehicles'])} set to {args['level']:.0%}"
    if action == "battery_mode":
        bad = await r.stub.set_many(args["vehicles"], "SIM_BAT_MODE", BATTERY_MODE[args["mode"]])
        if "drain_scale" in args:
            bad += await r.stub.set_many(args["vehicles"], "SIM_BAT_SCALE", args["drain_scale"])
        if "charge_per_s" in args:
            bad += await r.stub.set_many(args["vehicles"], "SIM_BAT_CHARGE", args["charge_per_s"])
        return f"!no confirmation from {bad}" if bad else f"battery mode {args['mode']} on {', '.join(args['vehicles'])}"
    if action in ("cut_link", "restore_link"):
        cut = action == "cut_link"
        vids, link = args["vehicles"], args["link"]
        if link in ("gcs", "all"):
            r.relay.set_cut(vids, cut)
        bad: list[str] = []
        if link in ("autopilot", "all"):
            bad = await r.stub.set_many(vids, "SIM_LINK_CUT", 1.0 if cut else 0.0)
        for v in vids:
            obs.note(t, v, "link cut" if cut else "link restored")
        return f"!no confirmation from {bad}" if bad else f"{link} link of {', '.join(vids)} {'cut' if cut else 'restored'}"
    if action == "packet_loss":
        vids, link, pct = args["vehicles"], args["link"], args["percent"]
        if link in ("gcs", "all"):
            r.relay.set_loss(vids, pct)
        bad = []
        if link in ("autopilot", "all"):
            bad = await r.stub.set_many(vids, "SIM_PKT_LOSS", pct)
        obs.note(t, "network", f"loss {pct:g}%")
        return f"!no confirmation from {bad}" if bad else f"{pct:g} % loss on the {link} link of {', '.join(vids)}"
    if action in ("kill_agent", "stop_agent", "start_agent", "restart_agent"):
        done = []
        for a in args:
            if action == "kill_agent":
                await r.sup.kill9(a)
                r._read_files()
                obs.agent_gone(r.now(), a)
            elif action == "stop_agent":
                rc = await r.sup.stop(a)
                obs.agent_gone(r.now(), a)
                done.append(f"{a} exit {rc}")
            elif action == "start_agent":
                if not r.sup.procs[a].running:
                    await r.sup.start(a)
            else:
                await r.sup.restart(a)
                obs.agent_gone(r.now(), a)
            obs.note(t, a, action.replace("_agent", ""))
        return f"{action.replace('_agent', '')} {', '.join(args)}" + (f" ({'; '.join(done)})" if done else "")
    if action == "kill_gcs":
        await r.sup.kill9("gcs")
        obs.on_gcs_down()
        obs.note(t, "gcs", "kill -9")
        return "GCS killed (-9)"
    if action == "stop_gcs":
        rc = await r.sup.stop("gcs")
        obs.on_gcs_down()
        obs.note(t, "gcs", "stop")
        return f"GCS stopped (exit {rc})"
    if action == "restart_gcs":
        await r.sup.restart("gcs")
        await r.gcs.reset()
        await r.poller.reset()
        obs.note(t, "gcs", "restart")
        try:
            await r.wait_gcs_up()
        except r.Aborted as e:
            return "!" + str(e)
        return "GCS restarted on the same database"
    if action == "rogue_intake":
        return await _rogue(r, args)
    if action == "log":
        r.say(f"[{r.sc.name} {t:7.1f} s] {args}")
        return str(args)
    return f"!unknown action {action}"

async def _rogue(r: "Runner", args: dict[str, Any]) -> str:
    """An intake the GCS must drop: unsigned, or signed with another key."""
    from console.client import GcsClient, NoAnswer

    key = None if args["signing"] == "none" else os.urandom(32)
    client = GcsClient("127.0.0.1", r.fleet.gcs_port, key=key, timeout=min(3.0, 30.0 / r.speedup + 1))
    await client.open()
    try:
        reply = await client.add_task(args["task"])
    except NoAnswer:
        return f"rogue intake of {args['task']['id']} ({args['signing']} signing) got no answer, as it should"
    finally:
        await client.close()
    return f"!the GCS answered a rogue intake: {reply.result.name} {reply.reason}"
