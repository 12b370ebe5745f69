"""Options and helpers shared by the acw subcommands, so each is spelled once."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path
from typing import NoReturn

from acw import paths
from acw.config import ConfigError, Fleet, PlannerConfig, load_fleet, load_planner, load_world
from acw.world import World


def add_world_options(p: argparse.ArgumentParser, *, fleet: bool = True, planner: bool = False) -> None:
    p.add_argument("--world", type=Path, default=paths.DEFAULT_WORLD, metavar="FILE",
                   help="world file: origin, pads, stations, tools, humans (default: %(default)s)")
    if fleet:
        p.add_argument("--fleet", type=Path, default=paths.DEFAULT_FLEET, metavar="FILE",
                       help="fleet file: vehicles, types, start places, ports (default: %(default)s)")
    if planner:
        p.add_argument("--planner-config", type=Path, default=paths.DEFAULT_PLANNER, metavar="FILE",
                       help="planner, energy model and timings (default: %(default)s)")


def add_speedup(p: argparse.ArgumentParser) -> None:
    p.add_argument("--speedup", type=positive_float, default=1.0, metavar="K",
                   help="run sim time K times faster than the wall clock; every process of a run "
                        "must get the same K (default: %(default)s)")


def positive_float(text: str) -> float:
    try:
        v = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a number, got {text!r}") from None
    if not v > 0 or v != v or v == float("inf"):
        raise argparse.ArgumentTypeError(f"must be a finite number > 0, got {text!r}")
    return v


def host_port(text: str) -> tuple[str, int]:
    host, sep, port = text.rpartition(":")
    if not sep or not host:
        raise argparse.ArgumentTypeError(f"expected HOST:PORT, got {text!r}")
    try:
        n = int(port)
    except ValueError:
        raise argparse.ArgumentTypeError(f"port must be a number in {text!r}") from None
    if not 0 < n < 65536:
        raise argparse.ArgumentTypeError(f"port out of range in {text!r}")
    return host, n


def die(message: str, code: int = 2) -> NoReturn:
    print(f"acw: error: {message}", file=sys.stderr)
    raise SystemExit(code)


def load_configs(args: argparse.Namespace) -> tuple[World, Fleet | None, PlannerConfig | None]:
    """Load the files named by add_world_options, exiting with the file/key/reason on error."""
    try:
        world = load_world(args.world)
        fleet = load_fleet(args.fleet, world) if getattr(args, "fleet", None) else None
        planner = load_planner(args.planner_config) if getattr(args, "planner_config", None) else None
    except ConfigError as e:
        die(str(e))
    return world, fleet, planner
