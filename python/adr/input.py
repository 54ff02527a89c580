"""Input devices: where the raw control signal u = (x, y, z) comes from.

Every source follows :class:`InputSource`: ``read()`` returns ``(t, u)`` with ``t`` in seconds
and ``u`` a float array of shape (3,) in [-1, 1] (x right, y forward, z twist), or ``(t, None)``
when there is no sample (device gone, recording finished); ``close()`` releases the device.

- :class:`JoystickSource`: a real joystick through pyglet.
- :class:`MouseKeyboardSource`: the mouse in a pyglet window plus the wheel or keys for twist,
  so everything can be tried without a joystick.
- :class:`ReplaySource`: plays back a recording (see :mod:`adr.recording`).

pyglet is imported only when a joystick is looked for: importing :mod:`pyglet.window` needs a
display, and the other two sources do not need pyglet at all.
"""

from __future__ import annotations

import os
import select as select_module
import sys
import time
from typing import Any, Protocol, runtime_checkable
from collections.abc import Callable, Sequence

import numpy as np

from .recording import read_recording

__all__ = [
    "InputSource",
    "JoystickSource",
    "MouseKeyboardSource",
    "NoJoystickError",
    "ReplaySource",
]

Clock = Callable[[], float]

#: Axis names that pyglet's Joystick exposes as normalised attributes.
JOYSTICK_AXES = ("x", "y", "z", "rx", "ry", "rz")


@runtime_checkable
class InputSource(Protocol):
    """What the runtime needs from an input device."""

    def read(self) -> tuple[float, np.ndarray | None]:
        """Return ``(t, u)``: t in seconds, u of shape (3,) in [-1, 1], or None if no sample."""
        ...

    def close(self) -> None:
        """Release the device; reading afterwards returns no samples."""
        ...


class _ContextSource:
    """``with source:`` closes the source on the way out."""

    def close(self) -> None:  # pragma: no cover - overridden
        pass

    def __enter__(self):
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()


# --------------------------------------------------------------------------------------------
# Joystick


class NoJoystickError(RuntimeError):
    """No joystick matching the request could be found or opened."""


def _pyglet_input() -> Any:
    """Import :mod:`pyglet.input`, turning failures into :class:`NoJoystickError`.

    On Linux, ``pyglet.input`` imports ``pyglet.window``, which creates a hidden "shadow" GL
    window at import and so fails outright without an X display. Joysticks are read through
    /dev/input and need no display, so when there is none (and no window module was loaded
    yet, hence no window can exist) the shadow window is switched off first.
    """
    try:
        import pyglet
    except ImportError as e:
        raise NoJoystickError(f"cannot look for joysticks: pyglet is not installed ({e})") from e
    if (
        sys.platform.startswith("linux")
        and not os.environ.get("DISPLAY")
        and not pyglet.options["headless"]
        and "pyglet.window" not in sys.modules
    ):
        pyglet.options["shadow_window"] = False
    try:
        import pyglet.input
    except Exception as e:  # pyglet raises display and library errors of its own types here
        raise NoJoystickError(
            f"cannot look for joysticks: pyglet's input module failed to load "
            f"({type(e).__name__}: {e})"
        ) from e
    return pyglet.input


def _device_name(joystick: Any) -> str:
    return str(getattr(getattr(joystick, "device", None), "name", None) or "<unnamed>")


def _describe(device: int | str) -> str:
    return f"index {device}" if isinstance(device, int) else f"a name containing {device!r}"


def _choose_joystick(joysticks: Sequence[Any], device: int | str) -> Any:
    """Pick a joystick by index or case-insensitive name substring (the first match)."""
    names = [_device_name(js) for js in joysticks]
    found = ", ".join(f"[{i}] {n!r}" for i, n in enumerate(names))
    if not joysticks:
        raise NoJoystickError(
            f"no joystick found (looked for {_describe(device)}): pyglet reports no joysticks; "
            "check that one is plugged in and, on Linux, that this user may read "
            "/dev/input/event* (pyglet silently skips devices it cannot open)"
        )
    if isinstance(device, int):
        if not 0 <= device < len(joysticks):
            raise NoJoystickError(
                f"no joystick with index {device}; found {len(joysticks)}: {found}"
            )
        return joysticks[device]
    key = device.casefold()
    for js, n in zip(joysticks, names):
        if key in n.casefold():
            return js
    raise NoJoystickError(f"no joystick whose name contains {device!r}; found: {found}")


class JoystickSource(_ContextSource):
    """A joystick read through pyglet's :class:`pyglet.input.Joystick`.

    Args:
        device: index into ``pyglet.input.get_joysticks()`` or a case-insensitive substring of
            the device name (the first match is used).
        axes: the joystick axes that give (x, y, twist), from ``x y z rx ry rz``. If the twist
            axis is ``"rz"`` and the device has none, ``"z"`` is used; if the device lacks
            the twist axis (and the fallback), or it is None, twist reads 0 (a 2-axis stick)
            and ``self.axes[2]`` is None.
        invert: per output axis, whether to flip the sign. pyglet's y is positive when the
            stick is pulled back, so the default flips y to make pushing forward positive.
        calibrate_seconds: if > 0, run :meth:`calibrate` for this long right after opening;
            the stick must be at rest.
        clock: gives ``t`` for each sample (seconds).
        joysticks: the candidate joysticks, or a function returning them; default
            ``pyglet.input.get_joysticks``. Lets tests and callers that already enumerated
            devices pass pyglet Joystick objects in.
        window: passed to ``Joystick.open`` (needed on some platforms for focus handling).
        exclusive: open the device exclusively.
        pump: on Linux, process the device's pending evdev events in every ``read()``, so the
            values are current even without a running pyglet event loop. Set False when
            pyglet's event loop runs in another thread. On Windows and macOS pyglet updates
            joysticks only from its event loop (``pyglet.app.run`` or dispatching events).
        sleep: used between calibration readings.

    Raises:
        NoJoystickError: no input devices (e.g. no /dev/input), no joystick at all, none that
            matches ``device``, or it cannot be opened. The message says what was looked for
            and which devices were found.
        ValueError: an unknown axis name, or the device lacks the x or y axis asked for.

    ``read()`` gives ``clip(sign * value - offset, -1, 1)`` where ``value`` is pyglet's
    normalised axis value and ``offset`` is the resting centre found by :meth:`calibrate`
    (0 until then), or ``(t, None)`` once the device is closed or disconnected.
    """

    def __init__(
        self,
        device: int | str = 0,
        *,
        axes: Sequence[str | None] = ("x", "y", "rz"),
        invert: Sequence[bool] = (False, True, False),
        calibrate_seconds: float = 0.0,
        clock: Clock = time.monotonic,
        joysticks: Sequence[Any] | Callable[[], Sequence[Any]] | None = None,
        window: Any = None,
        exclusive: bool = False,
        pump: bool = True,
        sleep: Callable[[float], None] = time.sleep,
    ) -> None:
        if isinstance(device, bool) or not isinstance(device, (int, str)):
            raise TypeError(f"device must be an index or a name substring, got {device!r}")
        if isinstance(device, str) and not device.strip():
            raise ValueError("device name substring must not be empty")
        axes = tuple(axes)
        if len(axes) != 3:
            raise ValueError(f"axes must name 3 axes (x, y, twist), got {axes!r}")
        x_axis, y_axis = axes[0], axes[1]
        if x_axis is None or x_axis not in JOYSTICK_AXES:
            raise ValueError(f"unknown axis {x_axis!r}; expected one of {JOYSTICK_AXES}")
        if y_axis is None or y_axis not in JOYSTICK_AXES:
            raise ValueError(f"unknown axis {y_axis!r}; expected one of {JOYSTICK_AXES}")
        if axes[2] is not None and axes[2] not in JOYSTICK_AXES:
            raise ValueError(f"unknown twist axis {axes[2]!r}; expected one of {JOYSTICK_AXES}")
        invert = tuple(bool(v) for v in invert)
        if len(invert) != 3:
            raise ValueError(f"invert must have 3 entries, got {invert!r}")
        self._sign = np.array([-1.0 if v else 1.0 for v in invert])
        self._clock = clock
        self._sleep = sleep
        self._pump_events = pump
        self._offset = np.zeros(3)
        self._closed = False

        if joysticks is None:
            pi = _pyglet_input()
            joysticks = pi.get_joysticks
        try:
            found = list(joysticks() if callable(joysticks) else joysticks)
        except FileNotFoundError as e:
            raise NoJoystickError(
                f"no joystick found (looked for {_describe(device)}): no input devices are "
                f"available ({e.filename or e}: {e.strerror or 'not found'}); on Linux pyglet "
                "reads joysticks from /dev/input"
            ) from e
        except OSError as e:
            raise NoJoystickError(
                f"no joystick found (looked for {_describe(device)}): listing input devices "
                f"failed: {e}"
            ) from e
        js = _choose_joystick(found, device)

        have = [a for a in JOYSTICK_AXES if getattr(js, a + "_control", None) is not None]
        for label, a in zip(("x", "y"), axes[:2]):
            if a not in have:
                raise ValueError(
                    f"joystick {_device_name(js)!r} has no {a!r} axis for {label}; it has {have}"
                )
        twist = axes[2]
        if twist is not None and twist not in have:
            twist = "z" if twist == "rz" and "z" in have else None
        self.axes: tuple[str, str, str | None] = (x_axis, y_axis, twist)
        self.name: str = _device_name(js)
        self.joystick = js

        try:
            js.open(window, exclusive)
        except Exception as e:  # DeviceOpenException and OS errors, e.g. permission denied
            raise NoJoystickError(f"cannot open joystick {self.name!r}: {e}") from e
        self._sync_controls()
        if calibrate_seconds > 0:
            try:
                self.calibrate(seconds=calibrate_seconds)
            except BaseException:
                self.close()
                raise

    def _sync_controls(self) -> None:
        """Make the Joystick's attributes show the stick's current position.

        pyglet's Linux backend stores each axis's initial value before the Joystick attaches
        its handlers, so the attributes read 0 until the axis first moves; a stick resting
        off-centre would then look centred, which would spoil calibration. Re-dispatching the
        stored value runs pyglet's own normalisation.
        """
        for a in self.axes:
            control = getattr(self.joystick, f"{a}_control", None) if a else None
            if control is not None and control.value is not None:
                control.dispatch_event("on_change", control.value)

    def _pump(self) -> None:
        device = self.joystick.device
        poll = getattr(device, "poll", None)
        select = getattr(device, "select", None)
        if not (self._pump_events and callable(poll) and callable(select)):
            return
        for _ in range(64):  # bounded, so a flood of events cannot stall the control loop
            if not device.is_open or not poll():
                break
            select()

    def _available(self) -> bool:
        device = self.joystick.device
        return (
            not self._closed
            and getattr(device, "is_open", True)
            and getattr(device, "connected", True)
        )

    def _raw(self) -> np.ndarray | None:
        """Signed normalised axis values before the centre offset, or None if unavailable."""
        if not self._available():
            return None
        self._pump()
        if not self._available():  # the read may have found the device unplugged
            return None
        js = self.joystick
        v = np.array([float(getattr(js, a)) if a else 0.0 for a in self.axes])
        return self._sign * v

    @property
    def buttons(self) -> tuple[bool, ...]:
        """The buttons as of the last ``read()``, pressed = True, in pyglet's (event code) order."""
        if not self._available():
            return ()
        return tuple(bool(b) for b in getattr(self.joystick, "buttons", ()))

    def wait(self, timeout: float) -> bool:
        """Block until the device has events pending or ``timeout`` seconds pass.

        Returns True when events are pending. Where the device offers no file descriptor to wait
        on (not Linux, or ``pump=False``) it sleeps at most a millisecond and returns True, so a
        caller that waits for events polls at up to 1 kHz instead.
        """
        device = self.joystick.device
        fileno = getattr(device, "fileno", None)
        fd = fileno() if callable(fileno) and self._available() and self._pump_events else None
        if fd is None:
            time.sleep(min(max(timeout, 0.0), 1e-3))
            return True
        ready, _, _ = select_module.select([fd], [], [], max(timeout, 0.0))
        return bool(ready)

    def read(self) -> tuple[float, np.ndarray | None]:
        """Return ``(t, u)`` with u in [-1, 1], or ``(t, None)`` if the device is gone."""
        t = float(self._clock())
        raw = self._raw()
        if raw is None:
            return t, None
        return t, np.clip(raw - self._offset, -1.0, 1.0)

    @property
    def offset(self) -> np.ndarray:
        """The resting centre subtracted from every reading (signed, output axes)."""
        return self._offset.copy()

    @offset.setter
    def offset(self, value: Sequence[float]) -> None:
        v = np.asarray(value, dtype=np.float64)
        if v.shape != (3,) or not np.all(np.isfinite(v)) or np.any(np.abs(v) > 1.0):
            raise ValueError(f"offset must be 3 finite values in [-1, 1], got {value!r}")
        self._offset = v.copy()

    def calibrate(
        self,
        samples: int | None = None,
        seconds: float | None = None,
        *,
        interval: float = 0.01,
        max_offset: float = 0.25,
    ) -> np.ndarray:
        """Measure the centre with the stick at rest and subtract it from now on.

        Reads ``samples`` values, or reads for ``seconds`` (default 0.5 s when neither is
        given), ``interval`` seconds apart, and takes the per-axis median (a twitch during
        calibration does not move it). Full deflection then reads ``1 - offset`` on that side
        before clipping; the reach model measures what is reachable anyway.

        Returns:
            the new offset, shape (3,).

        Raises:
            ValueError: both or invalid amounts given, or the measured centre is further than
                ``max_offset`` from 0 on some axis (the stick was probably being held); the
                previous offset is kept.
            NoJoystickError: the device went away during calibration.
        """
        if samples is not None and seconds is not None:
            raise ValueError("give samples or seconds, not both")
        if samples is None and seconds is None:
            seconds = 0.5
        if samples is not None and samples < 1:
            raise ValueError(f"samples must be at least 1, got {samples}")
        if seconds is not None and not seconds > 0:
            raise ValueError(f"seconds must be positive, got {seconds}")

        readings = []

        def take() -> None:
            raw = self._raw()
            if raw is None:
                raise NoJoystickError(f"joystick {self.name!r} went away during calibration")
            readings.append(raw)

        take()
        if samples is not None:
            for _ in range(samples - 1):
                self._sleep(interval)
                take()
        else:
            start, duration = self._clock(), float(seconds or 0.0)
            while self._clock() - start < duration:
                self._sleep(interval)
                take()
        centre = np.median(np.array(readings), axis=0)
        if np.any(np.abs(centre) > max_offset):
            raise ValueError(
                f"calibration of {self.name!r} measured a centre of {np.round(centre, 3)}, "
                f"beyond {max_offset} on some axis; leave the stick at rest and try again"
            )
        self._offset = centre
        return centre.copy()

    def close(self) -> None:
        """Close the device; later reads return ``(t, None)``."""
        if not self._closed:
            self._closed = True
            if getattr(self.joystick.device, "is_open", False):
                self.joystick.close()


# --------------------------------------------------------------------------------------------
# Mouse and keyboard

# pyglet.window.key codes, spelled out because importing pyglet.window needs a display.
KEY_Q = 0x071
KEY_E = 0x065
KEY_R = 0x072
KEY_BRACKETLEFT = 0x05B
KEY_BRACKETRIGHT = 0x05D


class MouseKeyboardSource(_ContextSource):
    """The mouse in a pyglet window as x–y, the wheel or keys as twist.

    The window centre is neutral and the edges are ±1 (each axis scaled by its own half
    size; positions beyond are clipped), or, with ``area``, the centre and edges of that
    rectangle (e.g. the control square a window draws). pyglet's window y grows upwards, so moving the mouse
    up is "forward". Twist is the sum of a wheel setting (each notch adds ``scroll_step``; it
    stays where it was left, like a throttle) and, while a key is held, ``key_twist`` for a
    ``positive_keys`` key or ``-key_twist`` for a ``negative_keys`` key (springs back on
    release, like a twist grip); a ``reset_keys`` key puts the wheel setting back to 0.

    Args:
        window: a pyglet window to attach the handlers to (``push_handlers``); its size is
            read at start and on resize. None: call the ``on_*`` handlers yourself and give
            ``size``.
        size: (width, height) of the area, when there is no window (or to override it).
        area: gives the rectangle ``(x, y, width, height)`` in window pixels that maps to
            [-1, 1]^2, asked at each pointer event (so it follows resizes); None: the window,
            or ``size``.
        clock: gives ``t`` for each sample.
        edge_margin: pixels next to each edge that already read ±1, so the extremes are
            reachable with integer mouse coordinates (the last pixel is width - 1).
        recentre_on_leave: go to neutral when the pointer leaves the window (like letting go
            of a stick) rather than holding the position where it left.

    The handlers return None so the window's own handlers (e.g. Escape to close) still run.
    """

    def __init__(
        self,
        window: Any = None,
        *,
        size: tuple[float, float] | None = None,
        clock: Clock = time.monotonic,
        scroll_step: float = 0.1,
        key_twist: float = 1.0,
        negative_keys: Sequence[int] = (KEY_Q, KEY_BRACKETLEFT),
        positive_keys: Sequence[int] = (KEY_E, KEY_BRACKETRIGHT),
        reset_keys: Sequence[int] = (KEY_R,),
        edge_margin: float = 1.0,
        recentre_on_leave: bool = False,
        area: Callable[[], tuple[float, float, float, float]] | None = None,
    ) -> None:
        if size is None:
            if window is None:
                raise ValueError("give a window or a size")
            size = window.get_size()
        self._clock = clock
        self._window = window
        self.scroll_step = float(scroll_step)
        self.key_twist = float(key_twist)
        self.negative_keys = frozenset(negative_keys)
        self.positive_keys = frozenset(positive_keys)
        self.reset_keys = frozenset(reset_keys)
        self.edge_margin = float(edge_margin)
        self.recentre_on_leave = bool(recentre_on_leave)
        self._area = area
        self._set_size(*size)
        self._xy = np.zeros(2)
        self._wheel = 0.0
        self._held: set[int] = set()
        self._closed = False
        if window is not None:
            window.push_handlers(self)

    def _set_size(self, width: float, height: float) -> None:
        if not (width > 0 and height > 0):
            raise ValueError(f"size must be positive, got {(width, height)}")
        self._size = (float(width), float(height))

    @property
    def size(self) -> tuple[float, float]:
        """(width, height) the mouse position is scaled by."""
        return self._size

    def _move(self, x: float, y: float) -> None:
        if self._area is not None:
            ax, ay, w, h = self._area()
            x, y = x - ax, y - ay
        else:
            w, h = self._size
        # Half extents shrunk by the margin; never below one pixel so tiny windows still work.
        hx = max(w / 2.0 - self.edge_margin, 1.0)
        hy = max(h / 2.0 - self.edge_margin, 1.0)
        self._xy = np.clip([(x - w / 2.0) / hx, (y - h / 2.0) / hy], -1.0, 1.0)

    # pyglet window event handlers ---------------------------------------------------------

    def on_mouse_motion(self, x: float, y: float, dx: float, dy: float) -> None:
        self._move(x, y)

    def on_mouse_drag(
        self, x: float, y: float, dx: float, dy: float, buttons: int, modifiers: int
    ) -> None:
        self._move(x, y)

    def on_mouse_leave(self, x: float, y: float) -> None:
        if self.recentre_on_leave:
            self._xy = np.zeros(2)
        else:
            self._move(x, y)

    def on_mouse_scroll(self, x: float, y: float, scroll_x: float, scroll_y: float) -> None:
        self._wheel = float(np.clip(self._wheel + scroll_y * self.scroll_step, -1.0, 1.0))

    def on_key_press(self, symbol: int, modifiers: int) -> None:
        if symbol in self.reset_keys:
            self._wheel = 0.0
        if symbol in self.negative_keys or symbol in self.positive_keys:
            self._held.add(symbol)

    def on_key_release(self, symbol: int, modifiers: int) -> None:
        self._held.discard(symbol)

    def on_deactivate(self) -> None:
        # Key releases are not delivered to an unfocused window; forget held keys so twist
        # cannot stay stuck at full.
        self._held.clear()

    def on_resize(self, width: float, height: float) -> None:
        self._set_size(width, height)

    # InputSource -------------------------------------------------------------------------

    @property
    def twist(self) -> float:
        """Current twist: wheel setting plus held keys, clipped to [-1, 1]."""
        keys = 0.0
        if self._held & self.positive_keys:
            keys += self.key_twist
        if self._held & self.negative_keys:
            keys -= self.key_twist
        return float(np.clip(self._wheel + keys, -1.0, 1.0))

    def read(self) -> tuple[float, np.ndarray | None]:
        """Return ``(t, u)``; neutral until the mouse first moves, None once closed."""
        t = float(self._clock())
        if self._closed:
            return t, None
        return t, np.array([self._xy[0], self._xy[1], self.twist])

    def close(self) -> None:
        """Detach from the window; later reads return ``(t, None)``."""
        if not self._closed:
            self._closed = True
            if self._window is not None:
                self._window.remove_handlers(self)


# --------------------------------------------------------------------------------------------
# Replay


class ReplaySource(_ContextSource):
    """Plays a recording back as if it were a device.

    Args:
        recording: a CSV path (read with :func:`adr.recording.read_recording`) or ``(xyz, t)``
            arrays. A 2-axis recording is played with twist 0.
        realtime: True: follow ``clock``; playback starts at the first ``read()``, and each
            read returns the latest sample whose time has come (as polling a stick would), with
            ``t`` on the recording's own timeline. The last sample is held for one median
            sample interval. False: each read returns the next sample and its recorded ``t``,
            as fast as the caller reads.
        clock: the time source for real-time playback.

    Samples are returned as recorded (not clipped), so dropouts kept in a recording reach the
    runtime's guard as they did live. After the end, ``read()`` returns ``(t, None)`` (in fast
    mode t is the last recorded time) and :attr:`finished` is True.
    """

    def __init__(
        self,
        recording: str | os.PathLike[str] | tuple[np.ndarray, np.ndarray],
        *,
        realtime: bool = True,
        clock: Clock = time.monotonic,
    ) -> None:
        if isinstance(recording, tuple):
            xyz, t = recording
            where = "recording"
        else:
            xyz, t = read_recording(recording)
            where = os.fspath(recording)
        xyz = np.asarray(xyz, dtype=np.float64)
        t = np.asarray(t, dtype=np.float64)
        if xyz.ndim != 2 or xyz.shape[1] not in (2, 3) or t.shape != (xyz.shape[0],):
            raise ValueError(
                f"{where}: expected xyz of shape (n, 3) or (n, 2) and t of shape (n,), "
                f"got {xyz.shape} and {t.shape}"
            )
        if len(t) == 0:
            raise ValueError(f"{where}: nothing to replay, the recording has no samples")
        if realtime:
            # Real-time playback searches the timeline, which must be ordered.
            bad = ~np.isfinite(t)
            if bad.any():
                raise ValueError(f"{where}: t is not finite at row {int(np.argmax(bad))}")
            back = np.diff(t) < 0
            if back.any():
                i = int(np.argmax(back)) + 1
                raise ValueError(f"{where}: t goes backwards at row {i} ({t[i - 1]} -> {t[i]})")
        if xyz.shape[1] == 2:
            xyz = np.column_stack([xyz, np.zeros(len(xyz))])
        self._xyz = xyz
        self._t = t
        self.realtime = bool(realtime)
        self._clock = clock
        self._next = 0  # fast mode: index of the next sample
        self._start: float | None = None  # real-time mode: clock at the first read
        dt = np.diff(t)
        self._hold = float(np.median(dt)) if len(dt) else 0.0
        self._closed = False

    def __len__(self) -> int:
        return len(self._t)

    @property
    def duration(self) -> float:
        """Playback time from the first sample until the end of the last one, in seconds."""
        return float(self._t[-1] - self._t[0]) + self._hold

    def _elapsed(self) -> float:
        return float(self._clock()) - self._start if self._start is not None else 0.0

    @property
    def finished(self) -> bool:
        """True once no later ``read()`` will return a sample."""
        if self._closed:
            return True
        if not self.realtime:
            return self._next >= len(self._t)
        return self._start is not None and self._elapsed() > self.duration

    def read(self) -> tuple[float, np.ndarray | None]:
        """Return the next (fast) or the current (real-time) sample, or ``(t, None)``."""
        if not self.realtime:
            if self._closed or self._next >= len(self._t):
                return float(self._t[min(self._next, len(self._t)) - 1]), None
            i = self._next
            self._next += 1
            return float(self._t[i]), self._xyz[i].copy()

        if self._start is None:
            self._start = float(self._clock())
        elapsed = self._elapsed()
        now = float(self._t[0]) + elapsed
        if self._closed or elapsed > self.duration:
            return now, None
        i = int(np.searchsorted(self._t, now, side="right")) - 1
        return now, self._xyz[max(i, 0)].copy()

    def wait(self, timeout: float) -> bool:
        """Sleep until the next recorded sample is due or ``timeout`` seconds pass.

        Returns True when a new sample is due (at once in fast mode and before the first read,
        since the first read starts the playback).
        """
        if not self.realtime or self._start is None or self._closed:
            return True
        elapsed = self._elapsed()
        nxt = int(np.searchsorted(self._t, float(self._t[0]) + elapsed, side="right"))
        due = self.duration if nxt >= len(self._t) else float(self._t[nxt] - self._t[0])
        if due - elapsed > timeout:
            time.sleep(max(timeout, 0.0))
            return False
        time.sleep(max(due - elapsed, 0.0))
        return True

    def close(self) -> None:
        """Stop playback; later reads return no samples."""
        self._closed = True
