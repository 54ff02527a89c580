"""`adr record`: a guided calibration that makes the recording a map is built from.

- :mod:`adr.record.calibration`: the logic, no pyglet: samples in; coverage per twist bin,
  unvisited directions and twist sides, and whether the reach has stopped growing, out.
- :mod:`adr.record.window`: the pyglet window that draws it.
- :mod:`adr.record.cli`: the ``adr record`` command line (window or ``--seconds`` headless).
"""

from .calibration import INSTRUCTIONS, Calibration, CalibrationStatus
from .cli import add_command, record_headless, summary_lines

__all__ = [
    "INSTRUCTIONS",
    "Calibration",
    "CalibrationStatus",
    "add_command",
    "record_headless",
    "summary_lines",
]
