"""The study's conditions: what turns the raw stick sample into the delivered command.

- ``"noADR"``: the raw stick, clipped to [-1, 1]^3; a missing or non-finite sample gives
  neutral. There is no guard: before the baseline there is no profile to guard with.
- ``"ADR"``: the person's map, ``adr.Remapper(remap, smoothing=False)``.
- ``"ADR_s"``: the map with tremor smoothing, ``adr.Remapper(remap, smoothing=True)``.

A controller is any object with ``step(u, t) -> (3,) array`` and ``state.fault``; ``reset()`` is
called before each trial when it exists, so that a trial does not depend on the one before
(and a resumed session replays exactly like an uninterrupted one).
"""

from __future__ import annotations

from types import SimpleNamespace
from typing import Any, Protocol
from collections.abc import Callable

import numpy as np

from .trial import finite_sample

__all__ = ["CONDITIONS", "Controller", "ControllerFactory", "Passthrough", "make_controller"]

#: Condition names, as they appear in the logs.
CONDITIONS: tuple[str, ...] = ("noADR", "ADR", "ADR_s")


class Controller(Protocol):
    """What the task needs from a condition."""

    state: Any

    def step(self, u: np.ndarray | None, t: float) -> np.ndarray:
        """The command for one tick, shape (3,), in [-1, 1]."""
        ...


#: Makes the controller of a condition from the map (None for noADR).
ControllerFactory = Callable[[str, Any | None], Controller]


class Passthrough:
    """The ¬ADR condition: the raw stick clipped to U; no sample or a bad one gives neutral."""

    def __init__(self) -> None:
        self.state = SimpleNamespace(fault=False)

    def step(self, u: np.ndarray | None, t: float) -> np.ndarray:
        """Clip ``u`` to [-1, 1]^3; None, a wrong shape or a non-finite value gives (0, 0, 0)."""
        a = finite_sample(u)
        return np.zeros(3) if a is None else np.clip(a, -1.0, 1.0)

    def reset(self) -> None:
        """Nothing to forget."""


def make_controller(condition: str, remap: Any = None) -> Controller:
    """The controller of a condition (the default :data:`ControllerFactory`).

    Raises:
        ValueError: unknown condition, or a remapped condition without a map.
    """
    if condition == "noADR":
        return Passthrough()
    if condition not in CONDITIONS:
        raise ValueError(f"unknown condition {condition!r}; expected one of {CONDITIONS}")
    if remap is None:
        raise ValueError(f"condition {condition} needs a map")
    from adr.runtime import Remapper

    return Remapper(remap, smoothing=condition == "ADR_s")
