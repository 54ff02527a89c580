"""``adr drive``: the real loop from an input source through the runtime to an output sink."""

from .loop import DriveStats, Driver, FixedRate, status_line

__all__ = ["DriveStats", "Driver", "FixedRate", "status_line"]
