"""``python -m adr.sim simulate|demo ...``."""

from adr.sim.cli import main

raise SystemExit(main())
