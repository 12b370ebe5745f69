"""`acw task add/cancel/list`, `acw human move`, `acw permit`, `acw mission-over`, `acw status`.

The thesis's gesture-recognition layer stood in by a command line: each command is one
signed MAVLink exchange with the GCS (console/client.py). Exit 0 when the GCS accepted, 1 with
the GCS's reason on stderr when it refused, 3 when no GCS answered in time, 2 for usage.
"""

from __future__ import annotations

import argparse
import asyncio
import json
import math
import os
import sys
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import yaml

from acw.cliutil import host_port, positive_float
from acw.geometry import Vec3
from acw.status import StatusDocument
from acw.tasks import TaskState

EXIT_REJECTED = 1
EXIT_USAGE = 2
EXIT_NO_GCS = 3


def _waypoint(text: str) -> Vec3:
    parts = text.split(",")
    if len(parts) != 3:
        raise argparse.ArgumentTypeError(f"expected X,Y,Z, got {text!r}")
    try:
        return tuple(float(p) for p in parts)  # type: ignore[return-value]
    except ValueError:
        raise argparse.ArgumentTypeError(f"coordinates must be numbers, got {text!r}") from None


def _common(p: argparse.ArgumentParser) -> None:
    g = p.add_argument_group("connection")
    g.add_argument("--gcs", type=host_port, default=None, metavar="HOST:PORT",
                   help="the GCS port (default: $ACW_GCS or 127.0.0.1:14550)")
    g.add_argument("--timeout", type=positive_float, default=5.0, metavar="S",
                   help="wall seconds to wait for the GCS's answer (default: %(default)s)")
    k = g.add_mutually_exclusive_group()
    k.add_argument("--key", type=Path, default=None, metavar="FILE", help="MAVLink signing key (default: acw keygen's path)")
    k.add_argument("--insecure", action="store_true", help="send unsigned frames (only to a GCS run with --insecure)")


def register(sub: argparse._SubParsersAction) -> None:
    task = sub.add_parser("task", help="add, cancel or list tasks of the running GCS")
    tsub = task.add_subparsers(dest="task_command", metavar="ACTION", required=True)

    add = tsub.add_parser("add", help="send a task (a task with an existing id updates or replaces it)")
    asub = add.add_subparsers(dest="task_type", metavar="TYPE", required=True)
    d = asub.add_parser("deliver", help="deliver a tool to a human")
    d.add_argument("--id", required=True)
    d.add_argument("--tool", required=True)
    d.add_argument("--human", required=True)
    i = asub.add_parser("inspect", help="inspect waypoints")
    i.add_argument("--id", required=True)
    i.add_argument("--wp", type=_waypoint, action="append", default=[], metavar="X,Y,Z",
                   help="a waypoint (repeat, in order)")
    i.add_argument("--wp-file", type=Path, metavar="FILE.yaml",
                   help="waypoints from a YAML list of [x, y, z] (or a mapping with key waypoints)")
    m = asub.add_parser("monitor", help="watch over a human with N agents in formation")
    m.add_argument("--id", required=True)
    m.add_argument("--human", required=True)
    m.add_argument("--distance", type=float, required=True)
    m.add_argument("--number", type=int, required=True)
    for p in (d, i, m):
        _common(p)
        p.set_defaults(func=_task_add)

    c = tsub.add_parser("cancel", help="cancel an unfinished task")
    c.add_argument("id")
    _common(c)
    c.set_defaults(func=_task_cancel)

    ls = tsub.add_parser("list", help="list the GCS's tasks")
    ls.add_argument("--json", action="store_true")
    ls.add_argument("--all", action="store_true", help="include finished tasks")
    _common(ls)
    ls.set_defaults(func=_task_list)

    human = sub.add_parser("human", help="human targets")
    hsub = human.add_subparsers(dest="human_command", metavar="ACTION", required=True)
    mv = hsub.add_parser("move", help="move a human target (local ENU metres)")
    mv.add_argument("id")
    for axis in ("x", "y", "z"):
        mv.add_argument(axis, type=float)
    _common(mv)
    mv.set_defaults(func=_human_move)

    pm = sub.add_parser("permit", help="grant an agent permission to hand over its tool")
    pm.add_argument("agent")
    pm.add_argument("--task", default="", help="the delivery task (default: the one the agent is waiting for)")
    _common(pm)
    pm.set_defaults(func=_permit)

    mo = sub.add_parser("mission-over", help="end the mission: every agent goes back to its station")
    mo.add_argument("--reason", default="operator")
    _common(mo)
    mo.set_defaults(func=_mission_over)

    st = sub.add_parser("status", help="fleet, link, battery, queues and pending tasks of the GCS")
    st.add_argument("--json", action="store_true", help="the status document as JSON (docs/gcs.md)")
    _common(st)
    st.set_defaults(func=_status)


# ---------------------------------------------------------------- task forms


def task_dict(args: argparse.Namespace) -> dict[str, Any]:
    """The operator's task as the dict acw.tasks.task_from_dict reads."""
    t = args.task_type
    if t == "deliver":
        return {"id": args.id, "type": "deliver", "tool": args.tool, "human": args.human}
    if t == "monitor":
        return {"id": args.id, "type": "monitor", "human": args.human, "distance": args.distance, "number": args.number}
    wps = list(args.wp)
    if args.wp_file:
        wps += _read_wp_file(args.wp_file)
    return {"id": args.id, "type": "inspect", "waypoints": [list(w) for w in wps]}


def _read_wp_file(path: Path) -> list[Vec3]:
    try:
        data = yaml.safe_load(path.read_text())
    except OSError as e:
        raise SystemExit(_usage(f"cannot read {path}: {e.strerror or e}")) from None
    except yaml.YAMLError as e:
        raise SystemExit(_usage(f"{path}: invalid YAML: {e}")) from None
    if isinstance(data, dict):
        data = data.get("waypoints")
    if not isinstance(data, list):
        raise SystemExit(_usage(f"{path}: expected a list of [x, y, z]"))
    out = []
    for k, w in enumerate(data):
        if not isinstance(w, (list, tuple)) or len(w) != 3 or not all(isinstance(c, (int, float)) for c in w):
            raise SystemExit(_usage(f"{path}: waypoint {k + 1} must be [x, y, z] numbers, got {w!r}"))
        out.append(tuple(float(c) for c in w))
    return out  # type: ignore[return-value]


def _usage(msg: str) -> int:
    print(f"acw: error: {msg}", file=sys.stderr)
    return EXIT_USAGE


# ---------------------------------------------------------------- running a command


def _run(args: argparse.Namespace, fn: Any) -> int:
    from console.client import GcsClient, GcsError, NoAnswer

    async def go() -> int:
        try:
            async with GcsClient.from_args(args) as client:
                return await fn(client)
        except NoAnswer as e:
            print(f"acw: no answer from the GCS: {e}", file=sys.stderr)
            return EXIT_NO_GCS
        except GcsError as e:
            print(f"acw: {e}", file=sys.stderr)
            return EXIT_USAGE

    try:
        return asyncio.run(go())
    except BrokenPipeError:  # `acw status --json | head`
        sys.stdout = open(os.devnull, "w")
        return 0


def _answer(reply: Any) -> int:
    if reply.ok:
        print(f"{reply.result.name.lower()}: {reply.task_id + ': ' if reply.task_id else ''}{reply.reason}")
        return 0
    print(f"acw: rejected: {reply.reason}", file=sys.stderr)
    return EXIT_REJECTED


def _task_add(args: argparse.Namespace) -> int:
    data = task_dict(args)
    if data["type"] == "inspect" and not data["waypoints"]:
        pass  # the GCS says why (one reason, one place: acw.tasks.validate_task)

    async def fn(c: Any) -> int:
        return _answer(await c.add_task(data))

    return _run(args, fn)


def _task_cancel(args: argparse.Namespace) -> int:
    async def fn(c: Any) -> int:
        return _answer(await c.cancel_task(args.id))

    return _run(args, fn)


def _human_move(args: argparse.Namespace) -> int:
    if not all(math.isfinite(v) for v in (args.x, args.y, args.z)):
        return _usage("coordinates must be finite numbers")

    async def fn(c: Any) -> int:
        return _answer(await c.move_human(args.id, (args.x, args.y, args.z)))

    return _run(args, fn)


def _permit(args: argparse.Namespace) -> int:
    async def fn(c: Any) -> int:
        return _answer(await c.permit(args.agent, args.task))

    return _run(args, fn)


def _mission_over(args: argparse.Namespace) -> int:
    async def fn(c: Any) -> int:
        return _answer(await c.mission_over(args.reason))

    return _run(args, fn)


def _task_list(args: argparse.Namespace) -> int:
    async def fn(c: Any) -> int:
        st = await c.status()
        tasks = [t for t in st["tasks"] if args.all or t["state"] not in ("succeeded", "failed", "cancelled")]
        if args.json:
            print(json.dumps(tasks, indent=2))
            return 0
        if not tasks:
            print("no tasks")
        for t in tasks:
            who = ", ".join(t["agents"]) or "-"
            extra = f"  ({t['reason']})" if t.get("reason") and t["state"] == "pending" else ""
            if t.get("waypoints_total"):  # an inspection's progress
                extra = f"  {t.get('waypoints_done', 0)}/{t['waypoints_total']} waypoints done{extra}"
            print(f"{t['id']:<16} {t['type']:<8} {t['state']:<10} {who}{extra}")
        return 0

    return _run(args, fn)


def _status(args: argparse.Namespace) -> int:
    async def fn(c: Any) -> int:
        st = await c.status()
        if args.json:
            print(json.dumps(st, indent=2))
        else:
            print(format_status(st))
        return 0

    return _run(args, fn)


def format_status(st: Mapping[str, Any]) -> str:
    """The human-readable `acw status` of a status document (acw/status.py)."""
    doc = StatusDocument.from_dict(st)
    g = doc.gcs
    lines = [f"GCS: policy {g.policy}, plan v{g.plan_version}{', MISSION OVER' if g.mission_over else ''}",
             "", "Agents:"]
    for a in doc.agents:
        bat = f"{a.battery * 100:5.1f}%" if a.battery is not None else "    ?"
        link = "connected" if a.connected else "offline"
        enough = "" if a.battery_enough in (True, None) else " (battery not enough)"
        q = " ".join(a.queue) or "-"
        lines.append(f"  {a.id:<10} {a.type.value:<11} {link:<10} {bat}{enough}  queue: {q}")
        if a.connected and not a.autopilot_link_ok:  # the companion cannot fly its vehicle
            lines.append(f"  {'':<10} WARNING: autopilot link {a.autopilot_link.replace('_', ' ')}")
    lines += ["", "Tasks:"]
    live = [t for t in doc.tasks if not t.state.final]
    for t in live:
        who = ", ".join(t.agents) or "-"
        extra = f"  ({t.reason})" if t.reason and t.state is TaskState.PENDING else ""
        if t.waypoints_total:  # an inspection's progress
            extra = f"  {t.waypoints_done}/{t.waypoints_total} waypoints done{extra}"
        lines.append(f"  {t.id:<16} {t.type.value:<8} {t.state.value:<10} {who}{extra}")
    if not live:
        lines.append("  none")
    if doc.permissions:
        lines += ["", "Waiting for permission:"] + [f"  {p.agent}: {p.task}" for p in doc.permissions]
    return "\n".join(lines)
