"""One trial of the center-out task as a pure state machine (no window, no files, no clock).

A :class:`Trial` is fed one tick at a time with the time, the raw stick sample and the command
delivered to the display. Its states:

- ``"waiting_neutral"``: the target is not shown yet; the trial's clock starts at the first
  tick where the raw stick is back at neutral, so every reach starts from the centre.
- ``"reaching"``: the target is shown and the dot is not within tolerance of it.
- ``"holding"``: the dot is within tolerance (position and size); leaving it goes back to
  reaching and resets the hold.
- ``"done"``: the dot stayed within tolerance for the whole hold time.
- ``"timeout"``: the time limit since the trial's start ran out first.

``done`` and ``timeout`` are final. Times are seconds from the trial's start.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

__all__ = ["FINAL_STATES", "STATES", "Trial", "TrialConfig"]

#: Every state a trial can be in, in the order a trial passes through them.
STATES: tuple[str, ...] = ("waiting_neutral", "reaching", "holding", "done", "timeout")
#: States that end a trial.
FINAL_STATES: frozenset[str] = frozenset({"done", "timeout"})

# Ticks arrive at k / 60 s, so a 2 s hold ends on a tick whose float difference may fall a hair
# short of 2.0.
_EPS = 1e-9


@dataclass(frozen=True)
class TrialConfig:
    """Completion rules of a trial, in control units and seconds.

    Attributes:
        position_tol: largest x–y distance between the dot and the target that counts as on it.
        size_tol: largest size (z) difference that counts as on it.
        hold: how long the dot must stay on the target without a break.
        timeout: time limit from the trial's start.
        neutral_tol: largest raw x–y deflection that counts as neutral for the start.
        twist_neutral_tol: largest raw |twist| that counts as neutral for the start.
    """

    position_tol: float = 0.08
    size_tol: float = 0.1
    hold: float = 2.0
    timeout: float = 20.0
    neutral_tol: float = 0.05
    twist_neutral_tol: float = 0.05

    def __post_init__(self) -> None:
        for name in (
            "position_tol",
            "size_tol",
            "hold",
            "timeout",
            "neutral_tol",
            "twist_neutral_tol",
        ):
            v = getattr(self, name)
            if (
                isinstance(v, bool)
                or not isinstance(v, (int, float))
                or not math.isfinite(v)
                or v <= 0
            ):
                raise ValueError(f"{name} must be a positive number, got {v!r}")
        if self.hold >= self.timeout:
            raise ValueError(
                f"hold ({self.hold} s) must be shorter than timeout ({self.timeout} s), "
                "or no trial could ever be completed"
            )


def finite_sample(u: object) -> np.ndarray | None:
    """A sample as a finite (3,) float array, or None (missing, or not a valid sample)."""
    if u is None:
        return None
    a = np.asarray(u, dtype=np.float64)
    if a.shape != (3,) or not np.all(np.isfinite(a)):
        return None
    return a


class Trial:
    """The state of one trial.

    Args:
        target: (x, y, z) of the target in control units.
        config: the completion rules.

    Attributes (read them, do not set them):
        state: the current state (see the module docstring).
        start: clock time of the trial's start (None while waiting for neutral).
        first_reach: seconds from the start to the first tick on the target, or None.
        completed_at: seconds from the start to the end of the hold, or None.
        ended_at: seconds from the start to the final tick, or None.
        path_length, raw_path_length: length of the delivered command's and of the raw
            stick's (x, y, z) path since the start; steps next to a missing raw sample are
            left out of the raw path.
        reach_path_length, raw_reach_path_length: the same over the reach phase only, from
            the start to the first tick on the target (the whole trial when it never got
            there); the rest of each path is the hold phase.
    """

    def __init__(self, target: np.ndarray, config: TrialConfig = TrialConfig()) -> None:
        t = finite_sample(target)
        if t is None:
            raise ValueError(f"target must be 3 finite values, got {target!r}")
        self.target = t
        self.config = config
        self.state = "waiting_neutral"
        self.start: float | None = None
        self.first_reach: float | None = None
        self.completed_at: float | None = None
        self.ended_at: float | None = None
        self.path_length = 0.0
        self.raw_path_length = 0.0
        self.reach_path_length = 0.0
        self.raw_reach_path_length = 0.0
        self._hold_start: float | None = None
        self._last_t: float | None = None
        self._last_cmd: np.ndarray | None = None
        self._last_raw: np.ndarray | None = None

    @property
    def finished(self) -> bool:
        """True once the trial is done or timed out."""
        return self.state in FINAL_STATES

    @property
    def target_shown(self) -> bool:
        """Whether the participant sees the target now (after the neutral start)."""
        return self.state != "waiting_neutral"

    def elapsed(self, t: float) -> float | None:
        """Seconds from the trial's start to clock time ``t``; None before the start."""
        return None if self.start is None else t - self.start

    def hold_progress(self, t: float) -> float:
        """Fraction of the hold done at clock time ``t``, in [0, 1]."""
        if self.state == "done":
            return 1.0
        if self.state != "holding" or self._hold_start is None:
            return 0.0
        return min(max((t - self._hold_start) / self.config.hold, 0.0), 1.0)

    def is_neutral(self, raw: np.ndarray | None) -> bool:
        """Whether a raw sample counts as the stick at rest."""
        r = finite_sample(raw)
        c = self.config
        return (
            r is not None
            and math.hypot(r[0], r[1]) <= c.neutral_tol
            and abs(r[2]) <= c.twist_neutral_tol
        )

    def on_target(self, command: np.ndarray) -> bool:
        """Whether a delivered command puts the dot within tolerance of the target."""
        d = np.asarray(command, dtype=np.float64) - self.target
        c = self.config
        return math.hypot(d[0], d[1]) <= c.position_tol and abs(d[2]) <= c.size_tol

    def update(self, t: float, raw: np.ndarray | None, command: np.ndarray) -> str:
        """Advance by one tick and return the new state.

        Args:
            t: clock time of the tick, in seconds; must not go back.
            raw: the stick sample (3,), or None when the device gave none.
            command: the command delivered to the display (3,), finite.

        A finished trial ignores further ticks.
        """
        if self.finished:
            return self.state
        if self._last_t is not None and t < self._last_t:
            raise ValueError(f"time went back: tick at {t} s after one at {self._last_t} s")
        self._last_t = t
        cmd = np.asarray(command, dtype=np.float64)
        raw_ok = finite_sample(raw)

        if self.state == "waiting_neutral":
            if not self.is_neutral(raw_ok):
                return self.state
            self.start = t
            self.state = "reaching"
        else:
            assert self._last_cmd is not None
            step = float(np.linalg.norm(cmd - self._last_cmd))
            raw_step = 0.0
            if raw_ok is not None and self._last_raw is not None:
                raw_step = float(np.linalg.norm(raw_ok - self._last_raw))
            self.path_length += step
            self.raw_path_length += raw_step
            if self.first_reach is None:  # this tick's step still belongs to the reach
                self.reach_path_length += step
                self.raw_reach_path_length += raw_step
        self._last_cmd = cmd.copy()
        self._last_raw = raw_ok

        assert self.start is not None
        elapsed = t - self.start
        if self.on_target(cmd):
            if self.first_reach is None:
                self.first_reach = elapsed
            if self.state != "holding":
                self.state = "holding"
                self._hold_start = t
            if t - self._hold_start >= self.config.hold - _EPS:  # type: ignore[operator]
                self.state = "done"
                self.completed_at = elapsed
        else:
            self.state = "reaching"
            self._hold_start = None
        if self.state != "done" and elapsed >= self.config.timeout - _EPS:
            self.state = "timeout"
        if self.finished:
            self.ended_at = elapsed
        return self.state
