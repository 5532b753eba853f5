"""``python -m warpdem ...``: the same command line as ``warpdem`` (useful where the console script
is not on PATH, e.g. a source checkout on PYTHONPATH)."""

import sys

from .cli import main

sys.exit(main())
