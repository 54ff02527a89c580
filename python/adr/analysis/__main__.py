"""``python -m adr.analysis analyze DIR... --out REPORT``."""

from adr.analysis.cli import main

raise SystemExit(main())
