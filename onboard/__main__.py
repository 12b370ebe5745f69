"""`python -m onboard ...` is `acw agent ...`."""

import sys

from acw.cli import main

sys.exit(main(["agent", *sys.argv[1:]]))
