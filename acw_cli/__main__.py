import sys

from acw_cli import main

sys.exit(main())
