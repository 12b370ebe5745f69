"""`acw agent`: one onboard companion (Agent Behaviour Manager) per drone (docs/companion.md)."""

from __future__ import annotations

import argparse
import asyncio
from pathlib import Path

from acw.cliutil import add_speedup, add_world_options, die, host_port, load_configs, positive_float
from acw.config import with_port_offset
from acw.link.keys import add_signing_options, resolve_signing
from acw.tasks import AcwType


def register(subparsers: argparse._SubParsersAction) -> None:
    p = subparsers.add_parser(
        "agent",
        help="run the onboard companion of one drone (behaviour tree + MAVSDK)",
        description=(
            "Run the onboard companion of one drone: it connects to the drone's autopilot through MAVSDK, "
            "beacons to the GCS, executes the task queue it receives with a behaviour tree "
            "(BehaviorTree.CPP XML, default onboard/trees/acw.xml), applies the emergency protocol on low "
            "battery or a lost GCS, and exits 0 after mission over (parked and landed)."
        ),
    )
    p.add_argument("--id", required=True, metavar="ID", help="vehicle id in the fleet file, e.g. uav_1")
    p.add_argument("--type", type=AcwType.parse, default=None, metavar="TYPE",
                   help="ACW type: physical, inspection or safety (default: the fleet file's)")
    add_world_options(p, fleet=True, planner=True)
    p.add_argument("--autopilot", default=None, metavar="URL",
                   help="MAVSDK connection URL of the autopilot (default: udpin://0.0.0.0:API_PORT of the "
                        "vehicle, 14540+instance as PX4)")
    p.add_argument("--port-offset", type=int, default=None, metavar="N",
                   help="shift every port of the fleet by N, as `acw sitl` and `acw gcs` (default: the fleet "
                        "file's port_offset)")
    p.add_argument("--gcs", type=host_port, default=None, metavar="HOST:PORT",
                   help="GCS address (default: the fleet file's, 127.0.0.1:14550)")
    add_speedup(p)
    add_signing_options(p)
    p.add_argument("--journal", type=Path, default=None, metavar="FILE", help="JSON-lines event journal")
    p.add_argument("--bt-log", type=Path, default=None, metavar="FILE", help="behaviour-tree transition log")
    p.add_argument("--tlog", type=Path, default=None, metavar="FILE", help="MAVLink .tlog of the GCS link")
    p.add_argument("--tree", type=Path, default=None, metavar="FILE",
                   help="behaviour tree XML (BehaviorTree.CPP v4; default: onboard/trees/acw.xml)")
    p.add_argument("--tick-rate", type=positive_float, default=10.0, metavar="HZ",
                   help="behaviour-tree ticks per sim second (default: %(default)s; at most 50 per wall second)")
    p.add_argument("--connect-timeout", type=positive_float, default=None, metavar="S",
                   help="give up (exit 1) if no autopilot answers within S wall seconds (default: wait)")
    p.set_defaults(func=main)


def main(args: argparse.Namespace) -> int:
    from onboard.agent import AgentOptions, run_agent
    from onboard.bt.loader import TreeLoadError

    world, fleet, planner = load_configs(args)
    assert fleet is not None and planner is not None
    if args.port_offset is not None:
        if not 0 <= args.port_offset <= 14000:
            die(f"--port-offset must be between 0 and 14000, got {args.port_offset}")
        fleet = with_port_offset(fleet, args.port_offset)
    if args.id not in fleet.ids():
        die(f"{fleet.source}: no vehicle {args.id!r} (vehicles: {', '.join(fleet.ids())})")
    key = resolve_signing(args)
    opts = AgentOptions(
        agent_id=args.id, world=world, fleet=fleet, planner=planner, acw_type=args.type,
        autopilot_url=args.autopilot, gcs=args.gcs, speedup=args.speedup, key=key, journal=args.journal,
        bt_log=args.bt_log, tlog=args.tlog, tree=args.tree, tick_rate=args.tick_rate,
        connect_timeout=args.connect_timeout,
    )
    try:
        code = asyncio.run(run_agent(opts))
    except TreeLoadError as e:
        die(str(e))
    except KeyboardInterrupt:
        code = 130
    exit_watchdog(code)
    return code


# Wall seconds the interpreter gets to exit once the agent is done.
EXIT_GRACE = 5.0


def exit_watchdog(code: int) -> None:
    """The process ends even if a MAVSDK command thread is stuck in a call to a vehicle that no
    longer answers (Python joins executor threads at exit): after EXIT_GRACE wall seconds it
    leaves with the agent's own exit status. Journals and logs are closed by then."""
    import os
    import sys
    import threading

    def force() -> None:
        print(f"acw agent: a MAVSDK thread did not finish within {EXIT_GRACE:.0f} s; exiting {code}",
              file=sys.stderr, flush=True)
        os._exit(code)

    timer = threading.Timer(EXIT_GRACE, force)
    timer.daemon = True
    timer.start()
