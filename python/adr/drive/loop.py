"""The drive loop: source → runtime → sink, tick by tick, at the source's pace or a fixed rate.

- **Event pace** (default): a tick as soon as the source has a new sample (a joystick's evdev
  events, a recording's next sample time), on average at most ``max_rate`` ticks a second, and
  at least one every ``keepalive`` seconds so the guard's timers and the receivers' watchdogs
  see time pass while the stick rests.
- **Fixed rate** (``rate``): ticks on the deadlines start + k / rate, so the rate does not drift
  however long each tick takes; a tick that is late by more than a period is skipped (counted
  in :attr:`DriveStats.late`), never bunched up.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from adr.input import InputSource
from adr.output.base import OutputSink
from adr.runtime import Remapper, RemapperState

__all__ = ["DriveStats", "Driver", "FixedRate", "status_line"]

Clock = Callable[[], float]
MAX_RATE = 1000.0


class FixedRate:
    """Drift-free ticks at ``rate`` Hz: :meth:`wait` sleeps until the next deadline.

    Deadlines are start + k / rate from the first :meth:`wait`; when a tick ran past the next
    deadline by more than a period, the missed deadlines are skipped and counted.
    """

    def __init__(self, rate: float, *, clock: Clock = time.monotonic, sleep=time.sleep) -> None:
        if not (math.isfinite(rate) and 0 < rate <= MAX_RATE):
            raise ValueError(f"rate must be above 0 and at most {MAX_RATE:g} Hz, got {rate}")
        self.period = 1.0 / rate
        self._clock, self._sleep = clock, sleep
        self._start: float | None = None
        self._k = 0
        self.late = 0

    def wait(self) -> None:
        now = self._clock()
        if self._start is None:
            self._start = now
            return
        self._k += 1
        deadline = self._start + self._k * self.period
        if now > deadline + self.period:
            behind = math.floor((now - self._start) / self.period)
            self.late += behind - self._k
            self._k = behind
            return
        if deadline > now:
            self._sleep(deadline - now)


class EventPace:
    """A tick when the source has something new, at least one every ``keepalive`` seconds, and
    on average at most ``max_rate`` a second.

    The cap is a token bucket of ``burst`` ticks refilled at ``max_rate``: a tick that came late
    (the machine was busy) may be followed at once by the next, so one delay does not carry over
    to every later event, as a fixed minimum interval between ticks would make it. Sources
    without ``wait`` are polled: a tick as often as the cap allows.
    """

    def __init__(
        self,
        source: InputSource,
        *,
        max_rate: float = MAX_RATE,
        keepalive: float = 0.05,
        burst: float = 2.0,
        clock: Clock = time.monotonic,
        sleep=time.sleep,
    ) -> None:
        if not (math.isfinite(max_rate) and 0 < max_rate <= MAX_RATE):
            raise ValueError(
                f"max rate must be above 0 and at most {MAX_RATE:g} Hz, got {max_rate}"
            )
        if not (math.isfinite(keepalive) and keepalive > 0):
            raise ValueError(f"keepalive must be a positive number of seconds, got {keepalive}")
        self.max_rate = float(max_rate)
        self.keepalive = max(float(keepalive), 1.0 / self.max_rate)
        self.burst = max(float(burst), 1.0)
        self._wait = getattr(source, "wait", None)
        self._clock, self._sleep = clock, sleep
        self._last: float | None = None
        self._credit = 1.0
        self._refilled = clock()
        self.late = 0

    def _refill(self) -> float:
        now = self._clock()
        self._credit = min(self.burst, self._credit + (now - self._refilled) * self.max_rate)
        self._refilled = now
        return now

    def wait(self) -> None:
        now = self._clock()
        if self._last is not None and callable(self._wait):
            remaining = self._last + self.keepalive - now
            if remaining > 0:
                self._wait(remaining)
        self._refill()
        if self._credit < 1.0:
            self._sleep((1.0 - self._credit) / self.max_rate)
            self._refill()
        self._credit = max(self._credit - 1.0, 0.0)
        self._last = self._clock()


@dataclass
class DriveStats:
    """What a run did: ticks, skipped fixed-rate deadlines, context switches, seconds."""

    ticks: int = 0
    late: int = 0
    switches: int = 0
    seconds: float = 0.0


def status_line(
    rate: float, state: RemapperState, sink_errors: int = 0, hint: str | None = None
) -> str:
    """One line: tick rate, fault, interlock, α, context and the command, and the rebuild hint
    (:attr:`adr.runtime.Saturation.hint`) when there is one."""
    if state.fault:
        guard = f"FAULT {state.fault_reason}"
    elif state.interlocked:
        guard = "INTERLOCK (centre the stick)"
    else:
        guard = "ok"
    out = np.asarray(state.output, dtype=np.float64)
    cmd = " ".join(f"{v:+.2f}" if math.isfinite(v) else "  -  " for v in out)
    ctx = state.context + ("" if state.crossfade >= 1.0 else f" ({state.crossfade:.0%})")
    errors = f"  send errors {sink_errors}" if sink_errors else ""
    rebuild = f"  | {hint}" if hint else ""
    return (
        f"{rate:6.1f} Hz  guard {guard}  alpha {state.alpha:.2f}  context {ctx}  out {cmd}"
        f"{errors}{rebuild}"
    )


class Driver:
    """Runs a :class:`~adr.runtime.Remapper` between an input source and an output sink.

    Args:
        remapper: the runtime (its contexts are switched through with ``context_button``).
        source: where samples come from; it may offer ``wait(timeout)`` (events pending) and
            ``buttons`` (pressed = True), which are passed to the sink.
        sink: where commands go; it is closed, so sends exact neutral, when :meth:`run` ends.
        rate: fixed tick rate in Hz (None: the source's event pace, up to ``max_rate``).
        max_rate: the cap of the event pace, Hz (at most 1000).
        keepalive: the longest gap between ticks at the event pace, seconds.
        context_button: a press of this source button switches to the next context.
        switch_seconds: the crossfade of a context switch.
        status: called with one status line (see :func:`status_line`) every ``status_every``
            seconds.
        clock: the loop's clock (for the pace, the status and ``seconds``); the tick's time is
            the source's.
    """

    def __init__(
        self,
        remapper: Remapper,
        source: InputSource,
        sink: OutputSink,
        *,
        rate: float | None = None,
        max_rate: float = MAX_RATE,
        keepalive: float = 0.05,
        context_button: int | None = None,
        switch_seconds: float = 0.5,
        status: Callable[[str], Any] | None = None,
        status_every: float = 0.2,
        clock: Clock = time.monotonic,
    ) -> None:
        self.remapper = remapper
        self.source = source
        self.sink = sink
        self.pace: FixedRate | EventPace = (
            FixedRate(rate, clock=clock)
            if rate is not None
            else EventPace(source, max_rate=max_rate, keepalive=keepalive, clock=clock)
        )
        self.context_button = context_button
        self.switch_seconds = float(switch_seconds)
        self.status = status
        self.status_every = float(status_every)
        self._clock = clock
        self._names = list(remapper.contexts)
        self._columns = next(iter(remapper.contexts.values())).columns
        self._pressed = False
        self._switch_requested = False
        self.stats = DriveStats()

    def request_switch(self) -> None:
        """Switch to the next context at the next tick (a key handler calls this)."""
        self._switch_requested = True

    def _next_context(self) -> None:
        i = self._names.index(self.remapper.state.context)
        self.remapper.switch(self._names[(i + 1) % len(self._names)], self.switch_seconds)
        self.stats.switches += 1

    def tick(self) -> np.ndarray:
        """One sample from the source through the runtime to the sink; the command."""
        t, u = self.source.read()
        buttons: Sequence[bool] = tuple(getattr(self.source, "buttons", ()))
        if self.context_button is not None:
            pressed = self.context_button < len(buttons) and bool(buttons[self.context_button])
            if pressed and not self._pressed:
                self._switch_requested = True
            self._pressed = pressed
        if self._switch_requested and len(self._names) > 1:
            self._next_context()
        self._switch_requested = False
        if u is not None and self._columns == 2:
            u = np.asarray(u)[:2]
        out = self.remapper.step(u, t)
        self.sink.send(out, t, self.remapper.state, buttons=buttons)
        self.stats.ticks += 1
        return out

    def run(self, seconds: float | None = None) -> DriveStats:
        """Ticks until ``seconds`` pass, the source ends (a finished replay) or Ctrl-C; then
        closes the sink (exact neutral). KeyboardInterrupt is passed on after that."""
        start = self._clock()
        window_start, window_ticks = start, 0
        try:
            while True:
                self.pace.wait()
                self.tick()
                window_ticks += 1
                now = self._clock()
                if seconds is not None and now - start >= seconds:
                    break
                if getattr(self.source, "finished", False):
                    break
                if self.status is not None and now - window_start >= self.status_every:
                    rate = window_ticks / (now - window_start)
                    errors = getattr(self.sink, "errors", 0)
                    hint = self.remapper.saturation.hint
                    self.status(status_line(rate, self.remapper.state, errors, hint))
                    window_start, window_ticks = now, 0
        finally:
            self.stats.late = self.pace.late
            self.stats.seconds = self._clock() - start
            self.sink.close()
        return self.stats
