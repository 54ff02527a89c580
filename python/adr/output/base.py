"""The output sink protocol and what every adr sink shares: exact neutral on every stop path.

A sink receives every command the runtime delivers. The shared rules, in :class:`Sink`:

- a command is passed on only while it can be trusted: on a guard fault, a non-finite command
  or a released deadman button the sink sends exact neutral (0, 0, 0) instead;
- :meth:`Sink.close` (and ``with sink:``) sends exact neutral before releasing the device;
- every open sink is closed, so sends neutral, at process exit (``atexit``) and on SIGTERM and
  SIGHUP (the handler closes the sinks, then exits with status 128 + the signal number, or
  hands over to a handler that was installed before). Ctrl-C raises ``KeyboardInterrupt``,
  which closes the sinks on the way out through ``with``/``finally`` or at the latest at exit.

Python runs a signal handler in the main thread when that thread next runs Python code. A
signal that lands just as the main thread enters a blocking call (a sleep, a read) waits until
that call returns, so a program that drives a sink should block in short steps: the drive loop
blocks for at most one tick.
"""

from __future__ import annotations

import atexit
import math
import signal
import threading
import weakref
from collections.abc import Sequence
from typing import TYPE_CHECKING, Any, Protocol, runtime_checkable

import numpy as np
from numpy.typing import ArrayLike

if TYPE_CHECKING:  # pragma: no cover - typing only
    from adr.runtime import RemapperState

__all__ = ["NEUTRAL", "OutputSink", "Sink", "close_all"]

#: The neutral command: stick centred, no twist.
NEUTRAL = (0.0, 0.0, 0.0)


@runtime_checkable
class OutputSink(Protocol):
    """What a control loop needs from an output device."""

    def send(
        self,
        command: ArrayLike,
        t: float,
        state: RemapperState | None = None,
        *,
        buttons: Sequence[bool] = (),
    ) -> None:
        """Deliver one tick's command (x, y, z) at time ``t`` (s); ``state`` is that tick's
        runtime state, ``buttons`` the source's buttons (pressed = True)."""
        ...

    def close(self) -> None:
        """Send exact neutral and release the device; later sends are refused."""
        ...


class Sink:
    """Base of adr's sinks: gating to neutral, deadman, neutral on close and at exit.

    Subclasses implement :meth:`_emit` (deliver one command and the buttons) and may override
    :meth:`_release` (free the device after the final neutral).

    Args:
        deadman: index of the source button that must be held for commands to pass; while it
            is released (or the source gives no buttons) the sink sends neutral. None: no
            deadman.
    """

    def __init__(self, *, deadman: int | None = None) -> None:
        if deadman is not None and (isinstance(deadman, bool) or not int(deadman) >= 0):
            raise ValueError(f"deadman must be a button index (0 or more), got {deadman!r}")
        self.deadman = None if deadman is None else int(deadman)
        self.sent = 0  # commands delivered, neutral ones included
        self.closed = False
        self._last_t = 0.0
        # Re-entrant: a signal handler runs close() in the main thread, maybe in the middle of send.
        self._lock = threading.RLock()
        _register(self)

    def gate(
        self, command: ArrayLike, state: RemapperState | None, buttons: Sequence[bool]
    ) -> tuple[float, float, float]:
        """The command to deliver: ``command`` padded to (x, y, z) and clipped to [-1, 1], or
        exact neutral on a guard fault, a non-finite value or a released deadman."""
        if state is not None and state.fault:
            return NEUTRAL
        if self.deadman is not None and not (
            self.deadman < len(buttons) and bool(buttons[self.deadman])
        ):
            return NEUTRAL
        c = np.asarray(command, dtype=np.float64).ravel()
        if c.shape[0] not in (2, 3):
            raise ValueError(f"a command has 2 or 3 values (x, y[, z]), got shape {c.shape}")
        if not np.all(np.isfinite(c)):
            return NEUTRAL
        x, y = float(c[0]), float(c[1])
        z = float(c[2]) if c.shape[0] == 3 else 0.0
        return (min(max(x, -1.0), 1.0), min(max(y, -1.0), 1.0), min(max(z, -1.0), 1.0))

    def send(
        self,
        command: ArrayLike,
        t: float,
        state: RemapperState | None = None,
        *,
        buttons: Sequence[bool] = (),
    ) -> None:
        """Deliver one tick: the gated command and the source's ``buttons`` (pressed = True).

        Raises:
            RuntimeError: the sink is closed.
        """
        with self._lock:
            if self.closed:
                raise RuntimeError(f"{type(self).__name__} is closed; open a new one")
            tt = float(t)
            if math.isfinite(tt):
                self._last_t = tt
            self._emit(self.gate(command, state, buttons), self._last_t, tuple(buttons))
            self.sent += 1

    def neutral(self, t: float | None = None) -> None:
        """Send exact neutral now (buttons released), at ``t`` or the last tick's time."""
        with self._lock:
            if not self.closed:
                self._neutral(t)

    def _neutral(self, t: float | None) -> None:
        if t is not None and math.isfinite(t):
            self._last_t = float(t)
        self._emit(NEUTRAL, self._last_t, ())
        self.sent += 1

    def close(self) -> None:
        """Send exact neutral (buttons released) and release the device. Safe to repeat."""
        with self._lock:
            if self.closed:
                return
            try:
                self._final_neutral()
            finally:
                self.closed = True
                _open_sinks.discard(self)
                self._release()

    def _final_neutral(self) -> None:
        """The neutral close sends (once; a lossy transport may repeat it)."""
        self._neutral(None)

    def _emit(self, command: tuple[float, float, float], t: float, buttons: tuple[bool, ...]):
        raise NotImplementedError

    def _release(self) -> None:
        pass

    def __enter__(self) -> Sink:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    def __del__(self) -> None:
        try:
            self.close()
        except Exception:  # pragma: no cover - interpreter shutdown
            pass


# --------------------------------------------------------------------------------------------
# Neutral at exit: atexit and SIGTERM/SIGHUP

_open_sinks: weakref.WeakSet[Sink] = weakref.WeakSet()
_at_exit = False
_on_signals = False
_previous: dict[int, Any] = {}
EXIT_SIGNALS = (signal.SIGTERM, signal.SIGHUP) if hasattr(signal, "SIGHUP") else (signal.SIGTERM,)


def close_all() -> None:
    """Close every open sink (each sends neutral). Runs at exit and on SIGTERM/SIGHUP."""
    for sink in list(_open_sinks):
        try:
            sink.close()
        except Exception:  # one broken device must not keep the others from neutral
            pass


def _on_signal(signum: int, frame: Any) -> None:
    close_all()
    previous = _previous.get(signum)
    if callable(previous):
        previous(signum, frame)
        return
    raise SystemExit(128 + signum)


def _register(sink: Sink) -> None:
    global _at_exit, _on_signals
    _open_sinks.add(sink)
    if not _at_exit:
        _at_exit = True
        atexit.register(close_all)
    # Signal handlers can only be set from the main thread; until a sink is made there, the
    # others still get neutral at exit through atexit and close().
    if not _on_signals and threading.current_thread() is threading.main_thread():
        _on_signals = True
        for s in EXIT_SIGNALS:
            current = signal.getsignal(s)
            if current is signal.SIG_IGN:
                continue  # the process was told to ignore it (e.g. nohup): leave that alone
            _previous[s] = current
            signal.signal(s, _on_signal)
