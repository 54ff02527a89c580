"""Targets of the 3D center-out task: the grid, target ids, seeded orders, counterbalancing.

The targets are the 5 x 5 x 5 grid of (x, y, size) levels :data:`LEVELS` in control units. A
target's id is ``25 * iz + 5 * iy + ix`` and its position ``(LEVELS[ix], LEVELS[iy],
LEVELS[iz])``; z is the dot's size, set by twist.
"""

from __future__ import annotations

import hashlib
import re
from collections.abc import Sequence

import numpy as np

__all__ = [
    "CONDITION_ORDERS",
    "LEVELS",
    "N_TARGETS",
    "condition_order",
    "derive_seed",
    "grid",
    "presentation_order",
    "target",
    "training_draw",
]

#: Levels of each axis, in control units.
LEVELS: tuple[float, ...] = (-0.8, -0.4, 0.0, 0.4, 0.8)
#: Number of targets in the grid.
N_TARGETS = len(LEVELS) ** 3
#: The two counterbalanced orders of the remapped conditions.
CONDITION_ORDERS: tuple[tuple[str, str], ...] = (("ADR", "ADR_s"), ("ADR_s", "ADR"))


def _check_id(target_id: int) -> int:
    if isinstance(target_id, bool) or not isinstance(target_id, (int, np.integer)):
        raise TypeError(f"target id must be an integer, got {target_id!r}")
    if not 0 <= target_id < N_TARGETS:
        raise ValueError(f"target id must be in 0..{N_TARGETS - 1}, got {target_id}")
    return int(target_id)


def target(target_id: int) -> np.ndarray:
    """The (x, y, z) of a target id, shape (3,)."""
    i = _check_id(target_id)
    n = len(LEVELS)
    return np.array([LEVELS[i % n], LEVELS[(i // n) % n], LEVELS[i // (n * n)]])


def grid() -> np.ndarray:
    """All targets, shape (125, 3); row i is :func:`target` (i)."""
    return np.array([target(i) for i in range(N_TARGETS)])


def derive_seed(*parts: object) -> int:
    """A 63-bit seed from strings or numbers, the same on every machine and Python version.

    Python's ``hash`` is salted per process, so it cannot be used for anything recorded.
    """
    text = "\x1f".join(str(p) for p in parts)
    return int.from_bytes(hashlib.sha256(text.encode()).digest()[:8], "big") >> 1


def presentation_order(seed: int, n: int | None = None) -> list[int]:
    """All 125 target ids in a random order fixed by ``seed``; the first ``n`` if given."""
    order = np.random.default_rng(seed).permutation(N_TARGETS)
    return [int(i) for i in order[: N_TARGETS if n is None else n]]


def training_draw(seed: int, n: int = 25) -> list[int]:
    """``n`` distinct target ids drawn at random (fixed by ``seed``), in presentation order."""
    if not 0 < n <= N_TARGETS:
        raise ValueError(f"training targets must be in 1..{N_TARGETS}, got {n}")
    picked = np.random.default_rng(seed).choice(N_TARGETS, size=n, replace=False)
    return [int(i) for i in picked]


def condition_order(
    participant: str, order: Sequence[str] | None = None
) -> tuple[tuple[str, str], str]:
    """The order of the ADR and ADR_s phases for a participant, and where it came from.

    Args:
        participant: the participant ID.
        order: an explicit order, ("ADR", "ADR_s") or ("ADR_s", "ADR"); None derives it.

    Returns:
        ``(order, source)`` with source ``"option"`` (given), ``"number"`` (from the number
        the ID ends with: odd numbers get ADR first, even numbers ADR_s first, so participants
        numbered in sequence alternate exactly) or ``"hash"`` (an ID without a trailing number:
        the parity of a stable hash of the ID).

    Raises:
        ValueError: ``order`` is not one of the two orders.
    """
    if order is not None:
        given = tuple(order)
        if given not in CONDITION_ORDERS:
            raise ValueError(
                f"order must be ADR,ADR_s or ADR_s,ADR, got {','.join(map(str, given))}"
            )
        return given, "option"  # type: ignore[return-value]
    m = re.search(r"(\d+)$", participant)
    if m:
        return CONDITION_ORDERS[(int(m.group(1)) + 1) % 2], "number"
    return CONDITION_ORDERS[derive_seed("order", participant) % 2], "hash"
