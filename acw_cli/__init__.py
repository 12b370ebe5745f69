"""The `acw` command line: one entry point, one module per group of subcommands.

Each module listed in COMMAND_MODULES has `register(subparsers)`, which adds its
subcommands and sets `func` (a callable taking the parsed args and returning an exit
code) on each. Adding a command is adding a module here; nothing else changes.
"""

from __future__ import annotations

import argparse
import importlib
import sys

from acw import __version__

COMMAND_MODULES = [
    "sitl_stub.cli",  # acw sitl
    "gcs.plan_cli",  # acw plan
    "acw.link.keygen",  # acw keygen
    "onboard.cli",  # acw agent
    "gcs.cli",  # acw gcs
    "console.cli",  # acw task / human / permit / mission-over / status
    "campaign.cli",  # acw campaign / demo
    "console.dashboard.cli",  # acw dashboard
]


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="acw",
        description=(
            "Aerial co-workers: a ground control station that plans the work of a drone team "
            "assisting power-line workers, the onboard companion that flies each drone with a "
            "behaviour tree, and a PX4-style MAVLink simulator to run it all on one machine."
        ),
        formatter_class=argparse.RawDescriptionHelpFormatter,
        epilog="Run `acw COMMAND --help` for the options of each command.",
    )
    parser.add_argument("--version", action="version", version=f"acw {__version__}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    for name in COMMAND_MODULES:
        try:
            module = importlib.import_module(name)
        except ModuleNotFoundError as e:
            # A group not built yet: skip it, but never hide a missing dependency.
            if e.name and (name == e.name or name.startswith(e.name + ".")):
                continue
            raise
        module.register(sub)
    return parser


def main(argv: list[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    if not getattr(args, "func", None):
        parser.print_help()
        return 2
    try:
        return int(args.func(args) or 0)
    except KeyboardInterrupt:
        return 130


if __name__ == "__main__":
    sys.exit(main())
