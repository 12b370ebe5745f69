"""`acw gcs`: run the High-Level Planner service on the GCS port (docs/gcs.md)."""

from __future__ import annotations

import argparse
import asyncio
import signal
import sys
from pathlib import Path

from acw.cliutil import add_speedup, add_world_options, die, load_configs, positive_float
from acw.config import POLICIES, with_port_offset


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(
        "gcs", help="run the GCS planner service",
        description="The centralised High-Level Planner (thesis §4.2): registers companions from their beacons, "
                    "takes tasks from `acw task`, replans on every event of thesis §3.4 and sends each agent its "
                    "queue. Tasks and events are kept in SQLite (--db) so a restart resumes the mission.",
    )
    add_world_options(p, fleet=True, planner=True)
    p.add_argument("--port", type=int, default=None, help="UDP port to listen on (default: the fleet's GCS port, 14550)")
    p.add_argument("--bind", default="0.0.0.0", help="address to listen on (default: %(default)s)")
    p.add_argument("--port-offset", type=int, default=None, metavar="N",
                   help="shift every port of the fleet by N (parallel runs on one machine)")
    p.add_argument("--db", type=Path, default=Path("acw-gcs.db"), metavar="PATH",
                   help="SQLite database of tasks, plan and events (default: %(default)s)")
    p.add_argument("--policy", choices=POLICIES, default=None, help="planner policy (default: the planner config's)")
    add_speedup(p)
    k = p.add_mutually_exclusive_group()
    k.add_argument("--key", type=Path, default=None, metavar="FILE", help="MAVLink signing key (default: acw keygen's path)")
    k.add_argument("--insecure", action="store_true", help="turn MAVLink signing off (interop with tools that cannot sign)")
    p.add_argument("--journal", type=Path, default=None, metavar="FILE", help="JSON-lines event journal")
    p.add_argument("--tlog", type=Path, default=None, metavar="FILE", help="MAVLink .tlog of every frame in and out")
    p.add_argument("--auto-permit", type=positive_float, default=None, metavar="SECONDS",
                   help="grant tool-delivery permission automatically after this many sim seconds (campaigns)")
    p.add_argument("--quiet", action="store_true", help="no console lines (the journal still gets everything)")
    p.set_defaults(func=main)


def main(args: argparse.Namespace) -> int:
    world, fleet, planner = load_configs(args)
    assert fleet is not None and planner is not None
    if args.port_offset is not None:
        fleet = with_port_offset(fleet, args.port_offset)
    key = None
    if not args.insecure:
        from acw.link.keys import KeyError_, load_key

        try:
            key = load_key(args.key)
        except KeyError_ as e:
            die(str(e))
    port = args.port if args.port is not None else fleet.gcs_port
    from gcs.server import GcsServer

    server = GcsServer(
        world, fleet, planner, db=args.db, port=port, bind=args.bind, policy=args.policy, speedup=args.speedup,
        key=key, journal=args.journal, tlog=args.tlog, auto_permit=args.auto_permit, quiet=args.quiet,
    )

    async def run() -> int:
        loop = asyncio.get_running_loop()
        for sig in (signal.SIGINT, signal.SIGTERM):
            try:
                loop.add_signal_handler(sig, server.stop)
            except (NotImplementedError, RuntimeError):
                pass
        return await server.run()

    try:
        return asyncio.run(run())
    except OSError as e:
        print(f"acw gcs: cannot listen on {args.bind}:{port}: {e.strerror or e}", file=sys.stderr)
        return 1
