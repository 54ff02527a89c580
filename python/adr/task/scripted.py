"""A scripted stand-in for a participant: reaches every target straight and holds still.

It follows the task's ``observe`` hook (see :class:`adr.input.InputSource` plus ``observe``):
between trials it rests at neutral, during a trial it moves the stick by a fixed fraction of
the error it sees on screen, so it converges under any monotone map. Use it to dry-run a
protocol (``adr task --input scripted --headless``) and in tests; it is not a model of a person
(see ``adr.sim`` for that).
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

__all__ = ["ScriptedSource"]


class ScriptedSource:
    """Moves towards each shown target and holds; rests at neutral when none is shown.

    Args:
        gain: fraction of the on-screen error corrected each tick (0 < gain <= 1).
        max_step: largest change of the stick per tick, per axis (a finite speed).
        reach: largest |deflection| per axis (x, y, twist) the stick can go to, to script
            limited reach (targets beyond it then time out without a map).
    """

    def __init__(
        self,
        *,
        gain: float = 0.15,
        max_step: float = 0.05,
        reach: Sequence[float] = (1.0, 1.0, 1.0),
    ) -> None:
        if not 0 < gain <= 1:
            raise ValueError(f"gain must be in (0, 1], got {gain}")
        self.gain = float(gain)
        self.max_step = float(max_step)
        self.reach = np.asarray(reach, dtype=np.float64)
        self._u = np.zeros(3)
        self._target: np.ndarray | None = None
        self._shown = np.zeros(3)
        self._t = 0.0
        self._closed = False

    def observe(self, t: float, target: np.ndarray | None, shown: np.ndarray) -> None:
        """What the task shows this tick."""
        self._t = float(t)
        self._target = None if target is None else np.asarray(target, dtype=np.float64)
        self._shown = np.asarray(shown, dtype=np.float64)

    def read(self) -> tuple[float, np.ndarray | None]:
        """The stick for this tick: neutral between trials, else one step towards the target."""
        if self._closed:
            return self._t, None
        if self._target is None:
            self._u = np.zeros(3)
        else:
            step = np.clip(self.gain * (self._target - self._shown), -self.max_step, self.max_step)
            self._u = np.clip(self._u + step, -self.reach, self.reach)
        return self._t, self._u.copy()

    def close(self) -> None:
        """Later reads return no sample."""
        self._closed = True
