"""``python -m contactgym``: the same command line as the ``contactgym`` script."""

import sys

from contactgym.cli import main

sys.exit(main())
