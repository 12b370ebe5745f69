"""`acw sitl` (run the stub) and `acw sitl-ctl` (change its parameters while it runs)."""

from __future__ import annotations

import argparse
import asyncio
import logging
import signal
import sys
from pathlib import Path

from acw import paths
from acw.cliutil import add_speedup, add_world_options, die, host_port, load_configs
from acw.config import Fleet, with_port_offset
from acw.energy import EnergyModel
from acw.link.keys import KeyError_, load_key

EPILOG_SITL = """\
ports (instance i = 0, 1, ...; all shifted by the port offset):
  GCS link   binds 18570+i, sends to the fleet's GCS address (127.0.0.1:14550), signed
  API link   binds 14580+i, sends to the vehicle's api_port (14540+i; 24540+i above 9)
  sysid i+1, autopilot component 1. MAVSDK: udpin://0.0.0.0:14540+i.

run-time control: `acw sitl-ctl --vehicle uav_1 SIM_BAT_LEVEL 0.2` (see docs/stub.md)
"""


def add_key_options(p: argparse.ArgumentParser) -> None:
    g = p.add_mutually_exclusive_group()
    g.add_argument("--key", type=Path, metavar="FILE",
                   help=f"MAVLink 2 signing key of the GCS link (default: $ACW_KEY or {paths.default_key_path()})")
    g.add_argument("--insecure", action="store_true",
                   help="turn MAVLink signing off on the GCS link (e.g. for QGroundControl or a plain MAVProxy)")


def read_key(args: argparse.Namespace) -> bytes | None:
    if args.insecure:
        return None
    try:
        return load_key(args.key)
    except KeyError_ as e:
        die(str(e))


def _fleet(args: argparse.Namespace) -> tuple:
    world, fleet, planner = load_configs(args)
    assert fleet is not None
    if args.port_offset is not None:
        fleet = with_port_offset(fleet, args.port_offset)
    return world, fleet, planner


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(
        "sitl", help="simulate N PX4 vehicles (MAVLink SITL stub)",
        description="Simulate N PX4-style multirotors in one process: PX4's ports, ids, heartbeat, modes, "
                    "streams, commands and parameters, a battery with charging pads and failsafes, and "
                    "fault injection. MAVSDK, pymavlink, MAVProxy and QGroundControl can fly it.",
        epilog=EPILOG_SITL, formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    add_world_options(p, planner=True)
    add_speedup(p)
    p.add_argument("--vehicles", type=int, metavar="N",
                   help="simulate N vehicles: the fleet file's first N, extended with synthetic ones on the pads")
    p.add_argument("--out", type=host_port, action="append", default=[], metavar="HOST:PORT",
                   help="also send every vehicle's GCS link to HOST:PORT (QGroundControl, MAVProxy); repeatable")
    add_key_options(p)
    p.add_argument("--port-offset", type=int, metavar="N",
                   help="shift every port by N (default: the fleet file's port_offset, normally 0)")
    p.add_argument("--journal", type=Path, metavar="FILE", help="append events (JSON lines) to FILE")
    p.add_argument("--status-every", type=float, metavar="S",
                   help="print the vehicle table every S wall seconds (default: 5 on a terminal, else never)")
    p.add_argument("--bind", default="0.0.0.0", metavar="HOST", help="address to bind (default: %(default)s)")
    p.add_argument("--api-host", default="127.0.0.1", metavar="HOST",
                   help="host where the companions listen for the API link (default: %(default)s)")
    p.add_argument("-q", "--quiet", action="store_true", help="no event lines on stderr")
    p.add_argument("--px4-profile", choices=["current", "v1.15"], default="current",
                   help="which PX4 the vehicles answer as (command results, SYS_STATUS bits, capabilities, "
                        "parameter encoding; default: %(default)s = upstream PX4 main)")
    p.add_argument("--rates", choices=["light", "px4"], default="light",
                   help="stream rates: light (what acw needs) or px4 (the API link streams as PX4's onboard "
                        "instance, ~440 frames/s a vehicle; see docs/bench/stub.md for the CPU cost)")
    p.add_argument("--boot-uninit", type=float, default=3.0, metavar="S",
                   help="sim seconds of HEARTBEAT UNINIT after start (default: %(default)s, as PX4)")
    p.add_argument("--boot-ready", type=float, default=10.0, metavar="S",
                   help="sim seconds before arming is allowed, as PX4's boot-time health checks (default: %(default)s)")
    p.add_argument("--demo", action="store_true",
                   help="let every vehicle fly small rounds by itself (a first demo without GCS or companions)")
    p.set_defaults(func=run_sitl)

    c = sub.add_parser(
        "sitl-ctl", help="read or set a parameter of running stub vehicles (battery faker, faults)",
        description="Send PARAM_SET (or PARAM_REQUEST_READ without VALUE) to vehicles of a running "
                    "`acw sitl` over their signed GCS link and wait for the PARAM_VALUE echo. "
                    "Works while a vehicle's links are cut.",
        epilog="examples:\n  acw sitl-ctl --vehicle uav_1 SIM_BAT_LEVEL 0.2\n"
               "  acw sitl-ctl --vehicle uav_2 SIM_CUT_FOR 10      # cut its links for 10 sim s\n"
               "  acw sitl-ctl --all SIM_PKT_LOSS 30\n  acw sitl-ctl --list",
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    add_world_options(c)
    add_key_options(c)
    c.add_argument("--port-offset", type=int, metavar="N", help="the port offset the stub runs with")
    c.add_argument("--host", default="127.0.0.1", help="host of the stub (default: %(default)s)")
    who = c.add_mutually_exclusive_group()
    who.add_argument("--vehicle", action="append", default=[], metavar="ID", help="vehicle id; repeatable")
    who.add_argument("--all", action="store_true", help="every vehicle of the fleet file")
    c.add_argument("--list", action="store_true", help="list the stub's parameters and exit")
    c.add_argument("--timeout", type=float, default=3.0, metavar="S", help="wall seconds to wait (default: %(default)s)")
    c.add_argument("name", nargs="?", metavar="NAME", help="parameter, e.g. SIM_BAT_LEVEL")
    c.add_argument("value", nargs="?", type=float, metavar="VALUE", help="new value (omit to read)")
    c.set_defaults(func=run_ctl)


# ---------------------------------------------------------------------------- acw sitl


def run_sitl(args: argparse.Namespace) -> int:
    from sitl_stub.server import Stub, StubConfig  # import late: `acw --help` stays fast

    world, fleet, planner = _fleet(args)
    key = read_key(args)
    if args.vehicles is not None and not 1 <= args.vehicles <= 249:
        die("--vehicles must be between 1 and 249 (MAVLink system ids are one byte; acw's tools use 250..255)")
    status = args.status_every if args.status_every is not None else (5.0 if sys.stdout.isatty() else 0.0)
    if not args.quiet:
        logging.basicConfig(level=logging.INFO, stream=sys.stderr,
                            format="%(asctime)s.%(msecs)03d sitl %(message)s", datefmt="%H:%M:%S")
    cfg = StubConfig(world, fleet, planner.energy if planner else EnergyModel(),
                     speedup=args.speedup, key=key, vehicles=args.vehicles, outs=list(args.out),
                     journal=args.journal, status_every=status, bind_host=args.bind, api_host=args.api_host,
                     px4_profile=args.px4_profile, rates=args.rates, boot_uninit=args.boot_uninit,
                     boot_ready=args.boot_ready)

    async def main() -> int:
        try:
            stub = Stub(cfg)
            await stub.start()
        except OSError as e:
            die(f"cannot bind the stub's ports: {e} (another stub running? try --port-offset)")
        except ValueError as e:
            die(str(e))
        _banner(stub, fleet, key is not None)
        stop = asyncio.Event()
        loop = asyncio.get_running_loop()
        for sig in (signal.SIGINT, signal.SIGTERM):
            try:
                loop.add_signal_handler(sig, stop.set)
            except (NotImplementedError, RuntimeError):
                pass
        runner = asyncio.ensure_future(stub.serve_forever())
        waiter = asyncio.ensure_future(stop.wait())
        demo = None
        if args.demo:
            from sitl_stub.demo import fly_demo

            demo = asyncio.ensure_future(fly_demo(stub))
        await asyncio.wait({runner, waiter}, return_when=asyncio.FIRST_COMPLETED)
        waiter.cancel()
        if demo is not None:
            demo.cancel()
        await stub.stop()
        if runner.done() and not runner.cancelled() and runner.exception():
            raise runner.exception()  # type: ignore[misc]
        return 0

    return asyncio.run(main())


def _banner(stub, fleet: Fleet, signed: bool) -> None:
    vs = stub.specs
    first, last = vs[0], vs[-1]
    print(
        f"acw sitl: {len(vs)} vehicle(s), speedup {stub.cfg.speedup:g}, GCS link "
        f"{'signed' if signed else 'UNSIGNED (--insecure)'} → {fleet.gcs_host}:{fleet.gcs_port}; "
        f"binds GCS {first.stub_gcs_port}..{last.stub_gcs_port}, API {first.stub_api_port}..{last.stub_api_port}; "
        f"MAVSDK: udpin://0.0.0.0:{first.api_port}" + (f"..{last.api_port}" if len(vs) > 1 else ""),
        flush=True,
    )


# ---------------------------------------------------------------------------- acw sitl-ctl


def run_ctl(args: argparse.Namespace) -> int:
    from acw.simctl import ControlError, ParamClient
    from acw.simparams import ParamTable

    if args.list:
        p = ParamTable()
        for name in p.names():
            s = p.spec(name)
            print(f"{name:<17}{s.default:>10g}  [{s.lo:g}..{s.hi:g}]  {s.doc}")
        return 0
    if not args.name:
        die("give a parameter NAME (and a VALUE to set it), or --list")
    world, fleet, _ = _fleet(args)
    try:
        targets = list(fleet.vehicles) if args.all else [fleet.by_id(v) for v in args.vehicle]
    except KeyError as e:
        die(f"unknown vehicle {e.args[0]!r} (fleet {fleet.source}: {', '.join(fleet.ids())})")
    if not targets:
        die("say which vehicles: --vehicle ID (repeatable) or --all")
    key = read_key(args)

    async def main() -> int:
        async with ParamClient(key, args.host) as c:
            async def one(v):
                try:
                    if args.value is None:
                        return v, await c.get(v, args.name, timeout=args.timeout), None
                    return v, await c.set(v, args.name, args.value, timeout=args.timeout), None
                except ControlError as e:
                    return v, None, str(e)
            results = await asyncio.gather(*(one(v) for v in targets))
        code = 0
        for v, value, err in results:
            if err:
                print(f"acw: error: {err}", file=sys.stderr)
                code = 1
            else:
                print(f"{v.id} {args.name} = {value:g}")
        return code

    return asyncio.run(main())
