"""`acw dashboard`: the operator's terminal UI attached to a running GCS (or starting one)."""

from __future__ import annotations

import argparse
import asyncio
import os
import sys
import tempfile
from pathlib import Path

from acw.cliutil import add_world_options, die, host_port, load_configs, positive_float


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(
        "dashboard", help="the operator dashboard (Textual)",
        description="Supervise the fleet and talk to the planner: fleet, tasks, map, each agent's behaviour "
                    "tree and the event log, live; add, change and cancel tasks, grant tool deliveries, move "
                    "humans, declare mission over, and (in simulation) set batteries and cut links. "
                    "Press ? in the app for every key, ctrl+p for the command palette.",
    )
    p.add_argument("--gcs", type=host_port, default=None, metavar="HOST:PORT",
                   help="the GCS port (default: $ACW_GCS, else the fleet file's GCS address)")
    add_world_options(p, fleet=True)
    k = p.add_mutually_exclusive_group()
    k.add_argument("--key", type=Path, default=None, metavar="FILE", help="MAVLink signing key (default: acw keygen's path)")
    k.add_argument("--insecure", action="store_true", help="unsigned frames (only with a GCS run with --insecure)")
    p.add_argument("--start-gcs", action="store_true",
                   help="start `acw gcs` on that port first (and stop it on exit)")
    p.add_argument("--db", type=Path, default=None, metavar="PATH", help="with --start-gcs: the GCS database")
    p.add_argument("--poll", type=positive_float, default=0.5, metavar="S", help="refresh period (default: %(default)s s)")
    p.add_argument("--timeout", type=positive_float, default=2.0, metavar="S",
                   help="wall seconds before the GCS counts as lost (default: %(default)s)")
    p.add_argument("--no-sim", action="store_true", help="hide the simulation controls (real vehicles)")
    p.set_defaults(func=main)


def gcs_address(args: argparse.Namespace, fleet) -> tuple[str, int]:
    if args.gcs:
        return args.gcs
    env = os.environ.get("ACW_GCS")
    if env:
        return host_port(env)
    return (fleet.gcs_host if fleet else "127.0.0.1"), (fleet.gcs_port if fleet else 14550)


async def start_gcs(args: argparse.Namespace, port: int) -> asyncio.subprocess.Process:
    """`acw gcs` as a child, its console lines in a log file next to its database."""
    db = args.db or Path(tempfile.gettempdir()) / f"acw-dashboard-gcs-{port}.db"
    cmd = [sys.executable, "-m", "acw.cli", "gcs", "--world", str(args.world), "--fleet", str(args.fleet),
           "--port", str(port), "--db", str(db)]
    if args.insecure:
        cmd.append("--insecure")
    elif args.key:
        cmd += ["--key", str(args.key)]
    log = open(db.with_suffix(".log"), "ab")
    return await asyncio.create_subprocess_exec(*cmd, stdout=log, stderr=log, stdin=asyncio.subprocess.DEVNULL)


def main(args: argparse.Namespace) -> int:
    world, fleet, _ = load_configs(args)
    from gcs.dashboard.app import DashboardApp
    from gcs.dashboard.gcs_source import GcsSource
    from gcs.dashboard.sim import StubSimControls

    host, port = gcs_address(args, fleet)
    source = GcsSource(host, port, key=args.key, insecure=args.insecure, timeout=args.timeout)
    key = None
    if not args.insecure:
        from acw.link.keys import KeyError_, load_key

        try:
            key = load_key(args.key)
        except KeyError_ as e:
            die(str(e))
    sim = None if args.no_sim or fleet is None else StubSimControls(fleet, key=key)
    child: list[asyncio.subprocess.Process] = []

    async def stop_child() -> None:
        for proc in child:
            if proc.returncode is None:
                proc.terminate()
                try:
                    await asyncio.wait_for(proc.wait(), 5)
                except asyncio.TimeoutError:
                    proc.kill()

    app = DashboardApp(source, world, sim=sim, poll_interval=args.poll, timeout=args.timeout, on_exit=stop_child)
    if args.start_gcs:
        async def run() -> None:
            child.append(await start_gcs(args, port))
            await app.run_async()
        asyncio.run(run())
    else:
        app.run()
    return 0
