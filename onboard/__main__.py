"""`python -m onboard ...` is `acw agent ...`."""

import sys

from acw_cli import main

sys.exit(main(["agent", *sys.argv[1:]]))
