"""`acw keygen`: write a new 32-byte MAVLink 2 signing key (mode 0600)."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from acw import paths
from acw.link.keys import KeyError_, generate_key


def register(subparsers) -> None:
    p = subparsers.add_parser(
        "keygen", help="create the MAVLink signing key every acw process reads",
        description="Write 32 random bytes to the signing key file (mode 0600). Copy the same file to "
                    "every machine of the team (GCS, companions, tools): frames signed with another "
                    "key are dropped.")
    p.add_argument("--key", type=Path, default=None, metavar="FILE",
                   help=f"where to write it (default: $ACW_KEY or {paths.default_key_path()})")
    p.add_argument("--force", action="store_true", help="replace an existing key")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    try:
        path = generate_key(args.key, overwrite=args.force)
    except KeyError_ as e:
        print(f"acw: error: {e}", file=sys.stderr)
        return 1
    except OSError as e:
        print(f"acw: error: cannot write {args.key or paths.default_key_path()}: {e.strerror or e}", file=sys.stderr)
        return 1
    print(f"wrote a new signing key to {path}")
    return 0
