"""The mouse as a drive source: a small pyglet window whose events the loop pumps itself.

x–y and twist are :class:`~adr.input.MouseKeyboardSource`'s (the window centre is neutral;
wheel or Q/E twist); the mouse buttons are the source's buttons (left 0, right 1, middle 2), so
a deadman can be the left button; C asks for the next context; Escape or closing the window
ends the drive.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from typing import Any

import numpy as np

from adr.input import MouseKeyboardSource

__all__ = ["MouseWindow"]

KEY_C = 0x063
KEY_ESCAPE = 0xFF1B
MOUSE_BUTTONS = (1, 4, 2)  # pyglet.window.mouse LEFT, RIGHT, MIDDLE


class MouseWindow:
    """An input source reading the mouse in its own window.

    Args:
        size: the window's width and height in pixels.
        on_switch: called when C is pressed.
        clock: gives ``t`` for each sample.

    Raises:
        RuntimeError: no window can be opened (no display).
    """

    def __init__(
        self,
        size: tuple[int, int] = (480, 480),
        *,
        on_switch: Callable[[], None] | None = None,
        clock: Callable[[], float] = time.monotonic,
    ) -> None:
        try:
            import pyglet

            self.window: Any = pyglet.window.Window(
                *size, caption="adr drive: the centre is neutral, Esc ends"
            )
        except Exception as e:  # pyglet raises its own display errors here
            raise RuntimeError(
                f"cannot open the mouse window ({type(e).__name__}: {e}); is there a display?"
            ) from e
        self.mouse = MouseKeyboardSource(self.window, clock=clock)
        self.window.push_handlers(self)
        self._on_switch = on_switch
        self._pressed = 0
        self.finished = False
        self._events = 0

    # pyglet handlers: count events so wait() knows something happened --------------------

    def on_mouse_motion(self, *args: Any) -> None:
        self._events += 1

    def on_mouse_drag(self, *args: Any) -> None:
        self._events += 1

    def on_mouse_scroll(self, *args: Any) -> None:
        self._events += 1

    def on_mouse_press(self, x: float, y: float, button: int, modifiers: int) -> None:
        self._pressed |= button
        self._events += 1

    def on_mouse_release(self, x: float, y: float, button: int, modifiers: int) -> None:
        self._pressed &= ~button
        self._events += 1

    def on_key_press(self, symbol: int, modifiers: int) -> bool | None:
        self._events += 1
        if symbol == KEY_C and self._on_switch is not None:
            self._on_switch()
        if symbol == KEY_ESCAPE:
            self.finished = True
            return True  # handled: the loop closes the window, so the sink ends first
        return None

    def on_key_release(self, *args: Any) -> None:
        self._events += 1

    def on_close(self) -> bool:
        self.finished = True
        return True

    # InputSource ----------------------------------------------------------------------------

    @property
    def buttons(self) -> tuple[bool, ...]:
        return tuple(bool(self._pressed & b) for b in MOUSE_BUTTONS)

    def wait(self, timeout: float) -> bool:
        """Pump the window's events until one arrives or ``timeout`` seconds pass."""
        end = time.monotonic() + timeout
        seen = self._events
        while True:
            self.window.dispatch_events()
            if self._events != seen or self.finished:
                return True
            left = end - time.monotonic()
            if left <= 0:
                return False
            time.sleep(min(left, 1e-3))

    def read(self) -> tuple[float, np.ndarray | None]:
        self.window.dispatch_events()
        return self.mouse.read()

    def close(self) -> None:
        self.mouse.close()
        if self.window.context:
            self.window.close()
