"""Names for directions of the stick, in words a clinician reads: the eight compass sectors."""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

__all__ = ["DIRECTIONS", "TOWARD", "compass_sectors", "direction_name"]

#: The eight 45° sectors, counter-clockwise from +x, each centred on its direction
#: (x right, y forward: "forward" is up on screen).
DIRECTIONS: tuple[str, ...] = (
    "right",
    "upper right",
    "forward",
    "upper left",
    "left",
    "lower left",
    "back",
    "lower right",
)

#: The same, as the end of "reach ...": "reach forward", "reach toward the lower left".
TOWARD: tuple[str, ...] = tuple(
    d if d in ("forward", "back") else f"toward the {d}" for d in DIRECTIONS
)


def compass_sectors(n: int) -> NDArray[np.int64]:
    """For the ``n`` angles k · 360° / n, the index into :data:`DIRECTIONS` of the compass
    sector each falls in."""
    deg = np.arange(n) * (360.0 / n)
    return (np.floor((deg + 22.5) / 45.0).astype(np.int64)) % 8


def direction_name(k: int) -> str:
    """The name of compass sector ``k`` (0 = right, counter-clockwise)."""
    return DIRECTIONS[k % 8]
