"""``python -m adr.live``: the ``adr live`` subcommand on its own."""

import sys

from .cli import main

sys.exit(main())
