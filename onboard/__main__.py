"""`python -m onboard ...` is `acw agent ...`, without the dispatcher above every package."""

import argparse
import sys

from onboard.cli import register

parser = argparse.ArgumentParser(prog="python -m onboard")
register(parser.add_subparsers(dest="command"))
args = parser.parse_args(["agent", *sys.argv[1:]])
sys.exit(int(args.func(args) or 0))
