"""Targets of the 3D center-out task: the grid, target ids, seeded orders, counterbalancing.

The targets are the 5 x 5 x 5 grid of (x, y, size) levels :data:`LEVELS` in control units. A
target's id is ``25 * iz + 5 * iy + ix`` and its position ``(LEVELS[ix], LEVELS[iy],
LEVELS[iz])``; z is the dot's size, set by twist.
"""

from __future__ import annotations

import hashlib
import json
import os
from pathlib import Path
from collections.abc import Sequence

import numpy as np

__all__ = [
    "CONDITION_ORDERS",
    "LEVELS",
    "N_TARGETS",
    "check_order",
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


def check_order(order: Sequence[str]) -> tuple[str, str]:
    """An explicit order of the remapped phases, checked.

    Raises:
        ValueError: ``order`` is not ("ADR", "ADR_s") or ("ADR_s", "ADR").
    """
    given = tuple(order)
    if given not in CONDITION_ORDERS:
        raise ValueError(f"order must be ADR,ADR_s or ADR_s,ADR, got {','.join(map(str, given))}")
    return given  # type: ignore[return-value]


def _recorded_order(folder: Path) -> tuple[str, ...] | None:
    try:
        record = json.loads((folder / "session.json").read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return None  # not a session (or a damaged one): it does not count
    order = record.get("order") if isinstance(record, dict) else None
    return tuple(order) if isinstance(order, list) and tuple(order) in CONDITION_ORDERS else None


def condition_order(
    folder: str | os.PathLike[str], order: Sequence[str] | None = None
) -> tuple[tuple[str, str], str]:
    """The order of the ADR and ADR_s phases for a new session in ``folder``, and the rule.

    The participants of a study share a parent folder (``studies/P01``, ``studies/P02``, …).
    Without an explicit ``order``, a new session takes the order that fewer of the sessions
    already in the parent folder started with (ADR first on a tie), so sessions created one
    after another alternate and the two orders never differ by more than one.

    Args:
        folder: the new session's folder (need not exist yet).
        order: an explicit order, ("ADR", "ADR_s") or ("ADR_s", "ADR"); None balances.

    Returns:
        ``(order, rule)``; ``rule`` says in words how the order was chosen.

    Raises:
        ValueError: ``order`` is not one of the two orders.
    """
    if order is not None:
        return check_order(order), "given (--order)"
    here = Path(folder).resolve()
    parent = here.parent
    counts = dict.fromkeys(CONDITION_ORDERS, 0)
    try:
        siblings = [d for d in parent.iterdir() if d.is_dir() and d.resolve() != here]
    except OSError:
        siblings = []
    for d in siblings:
        got = _recorded_order(d)
        if got is not None:
            counts[got] += 1  # type: ignore[index]
    first, second = CONDITION_ORDERS
    chosen = second if counts[second] < counts[first] else first
    return chosen, (
        f"counterbalanced across the sessions in {parent.name or parent}: "
        f"{counts[first]} started with ADR and {counts[second]} with ADR_s before this one, "
        "which takes the order fewer had (ADR first on a tie)"
    )
