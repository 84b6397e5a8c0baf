"""``python -m serialdyn``: the command line, as ``serialdyn``."""

import sys

from .cli import main

sys.exit(main())
