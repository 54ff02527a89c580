"""The task's window: draws a :class:`~adr.task.protocol.TaskView` with pyglet shapes.

This is the only module of the task that imports pyglet, and it does so only when a window is
opened, so headless runs need no display. The window reads the runner's state and never
changes it except through ``tick``, ``resume`` and ``stop``, the same calls a headless run
makes.

Layout: the control square [-1, 1]^2 fills the middle of the window (position control: the dot
sits where the command puts it, neutral in the centre); a dot's radius grows linearly with z
(twist) from :attr:`Layout.min_radius` at -1 to :attr:`Layout.max_radius` at +1.
"""

from __future__ import annotations

import time
from dataclasses import dataclass
from typing import Any
from collections.abc import Callable

import numpy as np

from .protocol import TICK_RATE, PhaseRunner, TaskView

__all__ = ["COLORS", "Layout", "TaskWindow"]

#: RGB colours of the things drawn (tests read them back from the screen).
COLORS: dict[str, tuple[int, int, int]] = {
    "background": (24, 24, 28),
    "frame": (90, 90, 100),
    "target": (235, 130, 40),
    "target_on": (70, 200, 90),
    "hold": (250, 250, 250),
    "dot": (70, 170, 255),
    "text": (230, 230, 230),
}


@dataclass(frozen=True)
class Layout:
    """Where control units land on the screen, for a window of ``width`` x ``height`` pixels.

    Attributes:
        margin: pixels kept free above and below the square for text.
        min_radius, max_radius: dot radius at z = -1 and z = +1, as fractions of the square's
            half side.
    """

    width: int
    height: int
    margin: float = 60.0
    min_radius: float = 0.04
    max_radius: float = 0.26

    @property
    def half(self) -> float:
        """Half the side of the control square, in pixels."""
        return max(min(self.width, self.height - 2.0 * self.margin), 20.0) / 2.0

    @property
    def centre(self) -> tuple[float, float]:
        """The pixel of neutral (window coordinates, y up)."""
        return self.width / 2.0, self.height / 2.0

    def position(self, x: float, y: float) -> tuple[float, float]:
        """The pixel of command (x, y)."""
        cx, cy = self.centre
        return cx + float(x) * self.half, cy + float(y) * self.half

    def radius(self, z: float) -> float:
        """The radius in pixels of a dot of size z."""
        s = (float(np.clip(z, -1.0, 1.0)) + 1.0) / 2.0
        return self.half * (self.min_radius + s * (self.max_radius - self.min_radius))

    @property
    def square(self) -> tuple[float, float, float, float]:
        """The control square (x, y, width, height) in window pixels: the stick's [-1, 1]^2."""
        cx, cy = self.centre
        return cx - self.half, cy - self.half, 2.0 * self.half, 2.0 * self.half

    def message_box(self, running: bool) -> tuple[float, float, float, str]:
        """Where a message goes, inside the square: (x of its centre, y, width, anchor_y).

        A break screen's message is centred in the square; during a trial (the wait for
        neutral) it sits at the bottom of the square, away from the dot at the centre.
        """
        cx, cy = self.centre
        pad = max(0.08 * self.half, 6.0)
        width = max(2.0 * (self.half - pad), 40.0)
        if running:
            return cx, cy - self.half + pad, width, "bottom"
        return cx, cy, width, "center"


class TaskWindow:
    """A pyglet window that runs and draws the task.

    Args:
        fullscreen: cover a whole screen; ``screen`` picks which (index into the display's
            screens).
        width, height: size of a non-fullscreen window.
        visible: show the window (tests may draw into a hidden one).
        caption: the title bar text.

    Any key (except Escape), a mouse click or a joystick button leaves a break screen;
    Escape or closing the window stops the session (the running trial is repeated on resume).
    """

    def __init__(
        self,
        *,
        fullscreen: bool = False,
        width: int = 1024,
        height: int = 768,
        screen: int | None = None,
        visible: bool = True,
        caption: str = "adr: center-out task",
    ) -> None:
        """Opens the window.

        Raises:
            ValueError: there is no screen ``screen``.
            RuntimeError: no window could be opened (no display, no OpenGL).
        """
        import pyglet

        self._pyglet = pyglet
        kwargs: dict[str, Any] = {"caption": caption, "vsync": False, "visible": visible}
        try:
            if screen is not None:
                screens = pyglet.display.get_display().get_screens()
                if not 0 <= screen < len(screens):
                    raise ValueError(f"no screen {screen}; this display has {len(screens)}")
                kwargs["screen"] = screens[screen]
            if fullscreen:
                kwargs["fullscreen"] = True
            else:
                kwargs.update(width=width, height=height)
            self.window = pyglet.window.Window(**kwargs)
        except ValueError:
            raise
        except Exception as e:  # pyglet's own display and GL errors
            raise RuntimeError(f"cannot open a window ({type(e).__name__}: {e})") from e
        self._pressed = False
        self._escaped = False
        self._buttons: tuple[bool, ...] = ()
        self.last_view: TaskView | None = None  # what the last frame showed
        self.window.push_handlers(
            on_key_press=self._on_key_press, on_mouse_press=self._on_mouse_press
        )
        self._build()

    # -- input for break screens ------------------------------------------------------------

    def _on_key_press(self, symbol: int, modifiers: int) -> None:
        if symbol != self._pyglet.window.key.ESCAPE:
            self._pressed = True
        else:
            self._escaped = True  # so the stop says Escape, not that the window was closed
        # returning None lets pyglet's own handler run: Escape closes the window

    def _on_mouse_press(self, x: int, y: int, button: int, modifiers: int) -> None:
        self._pressed = True

    def _button_pressed(self, source: Any) -> bool:
        """A joystick button went down since the last look (a held button does not count)."""
        js = getattr(source, "joystick", None)
        buttons = tuple(bool(b) for b in getattr(js, "buttons", ()) or ())
        pressed = any(
            b and not (i < len(self._buttons) and self._buttons[i]) for i, b in enumerate(buttons)
        )
        self._buttons = buttons
        return pressed

    # -- drawing ----------------------------------------------------------------------------

    def _build(self) -> None:
        shapes = self._pyglet.shapes
        text = self._pyglet.text
        graphics = self._pyglet.graphics
        self.batch = graphics.Batch()
        g = [graphics.Group(order=i) for i in range(5)]
        b = self.batch
        self._frame = shapes.Box(
            0, 0, 1, 1, thickness=2, color=COLORS["frame"], batch=b, group=g[0]
        )
        self._cross = [
            shapes.Line(0, 0, 1, 1, thickness=2, color=COLORS["frame"], batch=b, group=g[0])
            for _ in range(2)
        ]
        self._target = shapes.Circle(
            0, 0, 1, segments=96, color=COLORS["target"], batch=b, group=g[1]
        )
        self._hold = shapes.Arc(
            0, 0, 1, segments=96, thickness=5, color=COLORS["hold"], batch=b, group=g[2]
        )
        self._dot_ring = shapes.Arc(
            0, 0, 1, segments=96, thickness=3, color=COLORS["dot"], batch=b, group=g[3]
        )
        self._dot_centre = shapes.Circle(
            0, 0, 4, segments=24, color=COLORS["dot"], batch=b, group=g[3]
        )
        font = {"font_size": 18, "color": (*COLORS["text"], 255), "batch": b, "group": g[4]}
        self._label = text.Label("", anchor_x="left", anchor_y="top", **font)
        self._counter = text.Label("", anchor_x="right", anchor_y="top", **font)
        self._message = text.Label(
            "",
            anchor_x="center",
            anchor_y="center",
            multiline=True,
            width=600,
            align="center",
            **font,
        )

    def layout(self) -> Layout:
        """The layout for the window's current size."""
        w, h = self.window.get_size()
        return Layout(w, h)

    def square(self) -> tuple[float, float, float, float]:
        """The control square as drawn now, (x, y, width, height) in window pixels: give it
        to a mouse source as its ``area``, so the square's edges are the stick's range."""
        return self.layout().square

    def draw(self, view: TaskView) -> None:
        """Clear the window and draw ``view`` (call ``window.flip()`` to show it)."""
        self.last_view = view
        lay = self.layout()
        w, h = lay.width, lay.height
        cx, cy = lay.centre
        half = lay.half
        self._frame.position = (cx - half, cy - half)
        self._frame.width = self._frame.height = 2 * half
        arm = 0.05 * half
        for line, (dx, dy) in zip(self._cross, ((arm, 0.0), (0.0, arm))):
            line.x, line.y, line.x2, line.y2 = cx - dx, cy - dy, cx + dx, cy + dy

        running = view.status == "running"
        show_target = running and view.target is not None
        self._target.visible = show_target
        self._hold.visible = show_target and view.hold_progress > 0.0
        if show_target:
            assert view.target is not None
            tx, ty = lay.position(view.target[0], view.target[1])
            r = lay.radius(view.target[2])
            self._target.position = (tx, ty)
            self._target.radius = r
            self._target.color = COLORS["target_on"] if view.on_target else COLORS["target"]
            self._hold.position = (tx, ty)
            self._hold.radius = r + 10.0
            self._hold.start_angle = 90.0  # from 12 o'clock
            self._hold.angle = -360.0 * view.hold_progress  # clockwise
        self._dot_ring.visible = self._dot_centre.visible = running
        for c in self._cross:
            c.visible = running
        if running:
            dx, dy = lay.position(view.shown[0], view.shown[1])
            self._dot_ring.position = self._dot_centre.position = (dx, dy)
            self._dot_ring.radius = lay.radius(view.shown[2])

        self._label.text = view.label
        self._label.position = (16.0, h - 12.0, 0.0)
        self._counter.text = (
            f"Target {min(view.trial + 1, view.n_trials)} of {view.n_trials}"
            if view.n_trials
            else ""
        )
        self._counter.position = (w - 16.0, h - 12.0, 0.0)
        mx, my, mw, anchor = lay.message_box(running)
        self._message.begin_update()
        self._message.text = view.message or ""
        self._message.width = int(mw)
        self._message.anchor_y = anchor
        self._message.position = (mx, my, 0.0)
        self._message.end_update()

        self.window.switch_to()
        r, g, b = (c / 255.0 for c in COLORS["background"])
        self._pyglet.gl.glClearColor(r, g, b, 1.0)
        self.window.clear()
        self.batch.draw()

    def pixels(self) -> np.ndarray:
        """The drawn frame read back, shape (height, width, 4) RGBA; row 0 is the bottom."""
        buf = self._pyglet.image.get_buffer_manager().get_color_buffer().get_image_data()
        data = buf.get_data("RGBA", buf.width * 4)
        return np.frombuffer(data, dtype=np.uint8).reshape(buf.height, buf.width, 4)

    # -- running ----------------------------------------------------------------------------

    def run(
        self,
        runner: PhaseRunner,
        *,
        max_frames: int | None = None,
        clock: Callable[[], float] = time.perf_counter,
        min_break: float = 0.5,
    ) -> None:
        """Run ``runner`` in real time at 60 ticks per second, drawing every tick.

        Returns when the phase is finished or stopped: by Escape or closing the window, or
        after ``max_frames`` frames (then the runner is stopped with that reason). A break
        screen ignores presses during its first ``min_break`` seconds, so a press meant for
        the stick cannot skip it.
        """
        period = 1.0 / TICK_RATE
        t0 = clock()
        deadline = t0
        frames = 0
        break_since: float | None = None
        while runner.status in ("break", "running"):
            self.window.dispatch_events()
            if self.window.has_exit:
                runner.stop("Escape was pressed" if self._escaped else "the window was closed")
                break
            now = clock() - t0
            if runner.status == "break":
                if break_since is None:
                    break_since = now
                    self._pressed = False
                if runner.source is not None and getattr(runner.source, "joystick", None):
                    runner.source.read()  # keeps the device's events flowing (Linux)
                pressed = self._button_pressed(runner.source) | self._pressed
                self._pressed = False
                if pressed and now - break_since >= min_break:
                    runner.resume()
                    break_since = None
            else:
                runner.tick(now)
            self.draw(runner.view(now))
            self.window.flip()
            frames += 1
            if max_frames is not None and frames >= max_frames:
                runner.stop(f"stopped after {max_frames} frames")
                break
            deadline += period
            delay = deadline - clock()
            if delay > 0:
                time.sleep(delay)
            elif delay < -period:
                deadline = clock()  # fell behind (the map build, a stall): do not race to catch up

    def wait_for_press(self, message: str, *, max_frames: int | None = None) -> None:
        """Show ``message`` until a key, click or the window closes."""
        view = TaskView(
            phase="",
            condition="",
            label="",
            status="finished",
            state=None,
            trial=0,
            n_trials=0,
            target=None,
            shown=np.zeros(3),
            on_target=False,
            hold_progress=0.0,
            message=message,
            position_tol=0.0,
            size_tol=0.0,
        )
        self._pressed = False
        frames = 0
        while not self._pressed and not self.window.has_exit:
            self.window.dispatch_events()
            self.draw(view)
            self.window.flip()
            frames += 1
            if max_frames is not None and frames >= max_frames:
                break
            time.sleep(1.0 / TICK_RATE)

    def close(self) -> None:
        """Close the window."""
        self.window.close()
