"""`acw dashboard`: the operator's terminal UI attached to a running GCS (or starting one).

Other commands (`acw demo`) open it with `run_dashboard(...)` (blocking) or
`await run_dashboard_async(...)` inside their own event loop.
"""

from __future__ import annotations

import argparse
import asyncio
import os
import signal
from pathlib import Path

from acw.cliutil import add_world_options, die, host_port, load_configs, positive_float
from acw.config import Fleet, with_port_offset
from acw.world import World
from console.dashboard.gcs_child import GcsChild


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
    p.add_argument("--port-offset", type=int, default=None, metavar="N",
                   help="shift every port of the fleet by N (a run started with the same offset)")
    k = p.add_mutually_exclusive_group()
    k.add_argument("--key", type=Path, default=None, metavar="FILE", help="MAVLink signing key (default: acw keygen's path)")
    k.add_argument("--insecure", action="store_true", help="unsigned frames (only with a GCS run with --insecure)")
    p.add_argument("--start-gcs", action="store_true",
                   help="start `acw gcs` on that port first, restart it on the same database if it crashes, "
                        "stop it on exit")
    p.add_argument("--db", type=Path, default=None, metavar="PATH", help="with --start-gcs: the GCS database")
    p.add_argument("--poll", type=positive_float, default=0.5, metavar="S", help="refresh period (default: %(default)s s)")
    p.add_argument("--timeout", type=positive_float, default=2.0, metavar="S",
                   help="wall seconds before the GCS counts as lost (default: %(default)s)")
    p.add_argument("--no-sim", action="store_true", help="hide the simulation controls (real vehicles)")
    p.add_argument("--sim-host", default="127.0.0.1", metavar="HOST",
                   help="host of the SITL stub for the simulation controls (default: %(default)s)")
    p.set_defaults(func=main)


def gcs_address(gcs: tuple[str, int] | None, fleet: Fleet | None) -> tuple[str, int]:
    if gcs:
        return gcs
    env = os.environ.get("ACW_GCS")
    if env:
        return host_port(env)
    return (fleet.gcs_host if fleet else "127.0.0.1"), (fleet.gcs_port if fleet else 14550)


async def run_dashboard_async(world: World, fleet: Fleet | None, *, gcs: tuple[str, int] | None = None,
                              key_path: Path | None = None, insecure: bool = False, sim: bool = True,
                              sim_host: str = "127.0.0.1",
                              poll: float = 0.5, timeout: float = 2.0,
                              gcs_child: GcsChild | None = None) -> int:
    """Run the dashboard in the current event loop until the operator quits.

    `gcs_child`, if given, is a GCS the dashboard owns (started): it is stopped on exit.
    """
    from console.dashboard.app import DashboardApp
    from console.dashboard.gcs_source import GcsSource
    from console.dashboard.sim import StubSimControls

    host, port = gcs_address(gcs, fleet)
    key = None
    if not insecure:
        from acw.link.keys import KeyError_, load_key

        try:
            key = load_key(key_path)
        except KeyError_ as e:
            die(str(e))
    source = GcsSource(host, port, key=key_path, insecure=insecure, timeout=timeout)
    controls = StubSimControls(fleet, key=key, host=sim_host) if sim and fleet is not None else None

    async def stop_child() -> None:
        if gcs_child is not None:
            await gcs_child.stop()

    app = DashboardApp(source, world, sim=controls, poll_interval=poll, timeout=timeout, on_exit=stop_child)
    loop = asyncio.get_running_loop()
    try:  # `acw demo` ends the dashboard with SIGTERM: leave the terminal as it was
        loop.add_signal_handler(signal.SIGTERM, app.exit)
    except (NotImplementedError, RuntimeError):
        pass
    try:
        await app.run_async()
    finally:
        try:
            loop.remove_signal_handler(signal.SIGTERM)
        except (NotImplementedError, RuntimeError):
            pass
    return 0


def run_dashboard(world: World, fleet: Fleet | None, **kwargs) -> int:
    """Blocking form of `run_dashboard_async` (for callers without an event loop)."""
    return asyncio.run(run_dashboard_async(world, fleet, **kwargs))


def main(args: argparse.Namespace) -> int:
    world, fleet, _ = load_configs(args)
    if fleet is not None and args.port_offset is not None:
        fleet = with_port_offset(fleet, args.port_offset)
    host, port = gcs_address(args.gcs, fleet)

    async def run() -> int:
        child = None
        if args.start_gcs:
            child = GcsChild(args.world, args.fleet, port, db=args.db, key_path=args.key, insecure=args.insecure,
                             port_offset=args.port_offset)
            await child.start()
        return await run_dashboard_async(world, fleet, gcs=(host, port), key_path=args.key, insecure=args.insecure,
                                         sim=not args.no_sim, sim_host=args.sim_host, poll=args.poll,
                                         timeout=args.timeout, gcs_child=child)

    return asyncio.run(run())
