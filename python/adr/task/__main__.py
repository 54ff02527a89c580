"""``python -m adr.task``: the ``adr task`` subcommand on its own."""

from .cli import main

raise SystemExit(main())
