"""`adr compare`: follow one person's reach across visits.

- :mod:`adr.compare.visits`: reads each input (map, profile, recording, ticks.csv, study folder)
  as a dated visit.
- :mod:`adr.compare.stats`: the measures per visit and the block bootstrap.
- :mod:`adr.compare.compare`: changes against the reference visit, with intervals and findings.
- :mod:`adr.compare.report`: compare.json and compare.html.
"""

from .compare import compare, flags
from .visits import Visit, read_visit

__all__ = ["Visit", "compare", "flags", "read_visit"]
