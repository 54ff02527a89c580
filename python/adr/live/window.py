"""The live window: draws :class:`~adr.live.view.ViewModel` frames with pyglet shapes.

This is the only module of :mod:`adr.live` that uses pyglet, and it imports pyglet only when a
window is opened: importing :mod:`pyglet.window` needs a display.
"""

from __future__ import annotations

import os
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any

from adr.input import InputSource
from adr.output.base import OutputSink
from adr.remap import RemapSet
from adr.runtime import Remapper

from .view import (
    AXES,
    BACKGROUND,
    BIN_BAND,
    DIM,
    FAULT,
    HULL_FILL,
    HULL_LINE,
    LEVEL_COLOURS,
    LINK,
    MAPPED,
    RAW,
    SQUARE,
    TEXT,
    TRACK,
    WARN,
    Layout,
    LiveSession,
    StatusLine,
    ViewModel,
)

if TYPE_CHECKING:  # pragma: no cover - typing only
    from adr.input import MouseKeyboardSource

__all__ = ["DEFAULT_SIZE", "LiveWindow", "run_live"]


#: The window's size when the screen has room for it.
DEFAULT_SIZE = (1100, 700)


def _window_size(pyglet: Any, width: int | None, height: int | None) -> tuple[int, int]:
    """The requested size, or the default one shrunk to leave room for the desktop's panels."""
    w, h = DEFAULT_SIZE
    try:
        screen = pyglet.display.get_display().get_default_screen()
        w, h = min(w, screen.width - 40), min(h, screen.height - 80)
    except Exception:  # no screen information: keep the default
        pass
    return (int(width) if width else max(w, 400), int(height) if height else max(h, 300))


class LiveWindow:
    """A pyglet window that draws :class:`ViewModel` frames from a :class:`LiveSession`.

    Args:
        session: gives a view model per frame; its layout is kept in step with the window size.
        width, height: the window's size in pixels; None: :data:`DEFAULT_SIZE`, shrunk to fit
            the screen.
        title: the window title.
        mouse: a :class:`~adr.input.MouseKeyboardSource` made with ``window=None``; the window
            feeds it mouse positions relative to the control square (so the pointer and the
            raw dot coincide) and the key and wheel events.
        rate: frames (and ticks) per second.

    Raises:
        RuntimeError: no window could be opened (no display, no OpenGL).
    """

    def __init__(
        self,
        session: LiveSession,
        *,
        width: int | None = None,
        height: int | None = None,
        title: str = "adr live",
        mouse: MouseKeyboardSource | None = None,
        rate: float = 60.0,
    ) -> None:
        try:
            import pyglet
            import pyglet.shapes  # imports pyglet.window, which needs a display
        except Exception as e:  # pyglet raises its own display and GL errors here
            raise RuntimeError(f"cannot open a window ({type(e).__name__}: {e})") from e
        self._pyglet = pyglet
        try:
            size = _window_size(pyglet, width, height)
            self.window = pyglet.window.Window(*size, caption=title, resizable=True)
        except Exception as e:
            raise RuntimeError(f"cannot open a window ({type(e).__name__}: {e})") from e
        self.session = session
        self.session.layout = Layout.fit(*self.window.get_size())
        self.rate = float(rate)
        self.frames = 0
        self._mouse = mouse
        if mouse is not None:
            mouse.on_resize(self.session.layout.side, self.session.layout.side)
        self._limit: int | None = None
        self._screenshot: Path | None = None
        self._closing = False
        self._batch = pyglet.graphics.Batch()
        # Later groups draw on top: fills, lines, the raw dot, the output dot, text.
        self._groups = [pyglet.graphics.Group(order=i) for i in range(5)]
        self._static: list[Any] = []
        self._static_layout: Layout | None = None
        self._hull: list[Any] = []
        self._hull_key: tuple[Any, ...] | None = None
        self._labels: list[Any] = []
        self._make_dynamic()
        self.window.push_handlers(self)

    # Shapes --------------------------------------------------------------------------------

    def _make_dynamic(self) -> None:
        shapes = self._pyglet.shapes
        b, g = self._batch, self._groups
        self._band = shapes.Rectangle(0, 0, 1, 1, color=BIN_BAND, batch=b, group=g[0])
        self._raw_fill = shapes.Rectangle(0, 0, 1, 0, color=RAW, batch=b, group=g[1])
        self._mapped_fill = shapes.Rectangle(0, 0, 1, 0, color=MAPPED, batch=b, group=g[1])
        self._link = shapes.Line(0, 0, 0, 0, thickness=1.5, color=LINK, batch=b, group=g[1])
        self._border = shapes.Box(0, 0, 1, 1, thickness=2.0, color=SQUARE, batch=b, group=g[1])
        self._raw_dot = shapes.Circle(0, 0, 8, color=RAW, batch=b, group=g[2])
        self._mapped_dot = shapes.Circle(0, 0, 9, color=MAPPED, batch=b, group=g[3])

    def _build_static(self, vm: ViewModel) -> None:
        """The parts that only move when the window is resized."""
        shapes, text = self._pyglet.shapes, self._pyglet.text
        b, g = self._batch, self._groups
        for s in self._static:
            s.delete()
        lay = vm.layout
        x, y, side, _ = vm.square
        cx, cy = lay.centre
        st: list[Any] = [
            shapes.Line(x, cy, x + side, cy, thickness=1.0, color=AXES, batch=b, group=g[0]),
            shapes.Line(cx, y, cx, y + side, thickness=1.0, color=AXES, batch=b, group=g[0]),
        ]
        if vm.gate == "circle":
            st.append(
                shapes.Arc(
                    cx, cy, side / 2, segments=128, thickness=1.5, color=AXES, batch=b, group=g[1]
                )
            )
        for bar in (vm.raw_twist, vm.mapped_twist):
            tx, ty, tw, th = bar.track
            st.append(shapes.Box(tx, ty, tw, th, thickness=1.0, color=TRACK, batch=b, group=g[1]))
            zero = lay.twist_y(0.0)
            st.append(
                shapes.Line(
                    tx - 4, zero, tx + tw + 4, zero, thickness=1.0, color=DIM, batch=b, group=g[1]
                )
            )
        for ty in vm.bin_ticks:
            st.append(
                shapes.Line(
                    lay.raw_bar_x - 4,
                    ty,
                    lay.raw_bar_x + lay.bar_width + 4,
                    ty,
                    thickness=1.0,
                    color=HULL_LINE,
                    batch=b,
                    group=g[1],
                )
            )
        small = lay.font_size - 1
        for label, bx in (("raw z", lay.raw_bar_x), ("out z", lay.mapped_bar_x)):
            st.append(
                text.Label(
                    label,
                    x=bx + lay.bar_width / 2,
                    y=y - 18,
                    anchor_x="center",
                    font_size=small,
                    color=(*DIM, 255),
                    batch=b,
                    group=g[4],
                )
            )
        for label, lx, ly, ax, ay in (
            ("forward +y", cx, y + side + 6, "center", "bottom"),
            ("right +x", x + side - 4, cy + 6, "right", "bottom"),
        ):
            st.append(
                text.Label(
                    label,
                    x=lx,
                    y=ly,
                    anchor_x=ax,
                    anchor_y=ay,
                    font_size=small,
                    color=(*DIM, 255),
                    batch=b,
                    group=g[4],
                )
            )
        legend = (("raw stick", RAW), ("output", MAPPED), ("reach of this twist bin", HULL_LINE))
        ly = lay.square_y + 12
        for i, (label, colour) in enumerate(reversed(legend)):
            yy = ly + i * lay.line_height
            st.append(shapes.Circle(lay.text_x + 6, yy + 5, 6, color=colour, batch=b, group=g[2]))
            st.append(
                text.Label(
                    label,
                    x=lay.text_x + 20,
                    y=yy,
                    font_size=small,
                    color=(*TEXT, 255),
                    batch=b,
                    group=g[4],
                )
            )
        for lab in self._labels:
            lab.delete()
        self._labels = [
            text.Label(
                "",
                x=lay.text_x,
                y=lay.text_top - i * lay.line_height,
                anchor_y="top",
                font_name=["DejaVu Sans Mono", "Menlo", "Consolas", "monospace"],
                font_size=lay.font_size,
                color=(*TEXT, 255),
                batch=b,
                group=g[4],
            )
            for i in range(12)
        ]
        self._static = st
        self._static_layout = lay

    def _build_hull(self, vm: ViewModel) -> None:
        shapes = self._pyglet.shapes
        for s in self._hull:
            s.delete()
        pts = [(float(px), float(py)) for px, py in vm.hull]  # pyglet wants plain floats
        self._hull = []
        if len(pts) >= 3:
            self._hull.append(
                shapes.Polygon(*pts, color=HULL_FILL, batch=self._batch, group=self._groups[0])
            )
        if len(pts) >= 2:
            self._hull.append(
                shapes.MultiLine(
                    *pts,
                    closed=True,
                    thickness=2.0,
                    color=(*HULL_LINE, 255),
                    batch=self._batch,
                    group=self._groups[1],
                )
            )
        if vm.convex_hull is not None and len(vm.convex_hull) >= 2:
            self._hull.append(
                shapes.MultiLine(
                    *[(float(px), float(py)) for px, py in vm.convex_hull],
                    closed=True,
                    thickness=1.0,
                    color=(*DIM, 255),
                    batch=self._batch,
                    group=self._groups[1],
                )
            )
        self._hull_key = (vm.layout, vm.bin)

    def show(self, vm: ViewModel) -> None:
        """Moves the shapes and sets the labels to show ``vm`` (drawn on the next draw)."""
        if vm.layout != self._static_layout:
            self._build_static(vm)
        if (vm.layout, vm.bin) != self._hull_key:
            self._build_hull(vm)
        x, y, side, _ = vm.square
        border = FAULT if vm.fault else WARN if vm.interlocked else SQUARE
        self._border.position = (x, y)
        self._border.width, self._border.height = side, side
        self._border.color = border
        if vm.bin_band is not None:
            bx, by, bw, bh = vm.bin_band
            self._band.position = (bx, by)
            self._band.width, self._band.height = bw, bh
        self._band.visible = vm.bin_band is not None
        for fill, bar in ((self._raw_fill, vm.raw_twist), (self._mapped_fill, vm.mapped_twist)):
            fx, fy, fw, fh = bar.fill
            fill.position = (fx, fy)
            fill.width, fill.height = fw, fh
            fill.visible = bar.value is not None and fh > 0
        for dot, at in ((self._raw_dot, vm.raw_dot), (self._mapped_dot, vm.mapped_dot)):
            dot.visible = at is not None
            if at is not None:
                dot.position = at
        # The grey link shows how far, and which way, the map moved the stick's position.
        self._link.visible = vm.raw_dot is not None and vm.mapped_dot is not None
        if vm.raw_dot is not None and vm.mapped_dot is not None:
            self._link.position = vm.raw_dot
            self._link.x2, self._link.y2 = vm.mapped_dot
        for i, lab in enumerate(self._labels):
            line = vm.status[i] if i < len(vm.status) else StatusLine("")
            if lab.text != line.text:
                lab.text = line.text
            lab.color = (*LEVEL_COLOURS.get(line.level, TEXT), 255)

    # Window events -------------------------------------------------------------------------

    def on_draw(self) -> None:
        gl = self._pyglet.gl
        gl.glClearColor(*(c / 255 for c in BACKGROUND), 1.0)
        self.window.clear()
        self._batch.draw()
        if self._screenshot is not None and (self._closing or self.frames == self._limit):
            self.save_screenshot(self._screenshot)

    def on_resize(self, width: int, height: int) -> None:
        # Not handled: pyglet's default handler still sets the viewport and projection.
        self.session.layout = Layout.fit(width, height)
        if self._mouse is not None:
            self._mouse.on_resize(self.session.layout.side, self.session.layout.side)

    def on_close(self) -> bool | None:
        if self._screenshot is not None and not self._closing:
            # Draw one more frame first, so the screenshot shows the moment of closing.
            self._closing = True
            return True
        return None

    def _to_square(self, x: float, y: float) -> tuple[float, float]:
        lay = self.session.layout
        return x - lay.square_x, y - lay.square_y

    def on_mouse_motion(self, x: float, y: float, dx: float, dy: float) -> None:
        if self._mouse is not None:
            self._mouse.on_mouse_motion(*self._to_square(x, y), dx, dy)

    def on_mouse_drag(
        self, x: float, y: float, dx: float, dy: float, buttons: int, modifiers: int
    ) -> None:
        if self._mouse is not None:
            self._mouse.on_mouse_drag(*self._to_square(x, y), dx, dy, buttons, modifiers)

    def on_mouse_scroll(self, x: float, y: float, sx: float, sy: float) -> None:
        if self._mouse is not None:
            self._mouse.on_mouse_scroll(x, y, sx, sy)

    def on_key_press(self, symbol: int, modifiers: int) -> None:
        # Returns None, so pyglet's default handler still closes the window on Escape.
        if self._mouse is not None:
            self._mouse.on_key_press(symbol, modifiers)

    def on_key_release(self, symbol: int, modifiers: int) -> None:
        if self._mouse is not None:
            self._mouse.on_key_release(symbol, modifiers)

    def on_deactivate(self) -> None:
        if self._mouse is not None:
            self._mouse.on_deactivate()

    # Running -------------------------------------------------------------------------------

    def save_screenshot(self, path: str | os.PathLike[str]) -> None:
        """Saves what was last drawn (the back buffer, before it is shown) as a PNG."""
        image = self._pyglet.image.get_buffer_manager().get_color_buffer().get_image_data()
        image.save(os.fspath(path))

    def frame(self, dt: float = 0.0) -> None:
        """One tick and one drawn frame; closes the window after the last frame or a close."""
        if not self.window.context:  # closed meanwhile
            return
        self.show(self.session.tick())
        self.frames += 1
        self.window.draw(dt)
        if self._closing or (self._limit is not None and self.frames >= self._limit):
            self.close()

    def close(self) -> None:
        """Stops the frames and closes the window."""
        self._pyglet.clock.unschedule(self.frame)
        if self.window.context:
            self.window.close()

    def run(
        self, frames: int | None = None, screenshot: str | os.PathLike[str] | None = None
    ) -> int:
        """Runs until the window is closed (Escape), or for ``frames`` frames.

        Args:
            frames: stop after this many frames (None: until closed).
            screenshot: save the last frame drawn as a PNG here.

        Returns:
            the number of frames drawn.
        """
        if frames is not None and frames < 1:
            raise ValueError(f"frames must be at least 1, got {frames}")
        self._limit = frames
        self._screenshot = Path(screenshot) if screenshot is not None else None
        pyglet = self._pyglet
        # Draw once before the first sample: the first frame compiles shaders and renders
        # glyphs, which can take longer than the guard's max_hold, and a gap that long after
        # the first sample would (rightly) start the run interlocked.
        self.show(self.session.view())
        self.window.draw(0.0)
        pyglet.clock.schedule_interval(self.frame, 1.0 / self.rate)
        pyglet.app.run(interval=None)  # frame() draws, so each drawn frame is exactly one tick
        return self.frames


def run_live(
    remap: RemapSet | Remapper,
    source: InputSource | Callable[[], InputSource] | str = "mouse",
    *,
    frames: int | None = None,
    screenshot: str | os.PathLike[str] | None = None,
    smoothing: bool = False,
    notes: Sequence[StatusLine] = (),
    width: int | None = None,
    height: int | None = None,
    output: OutputSink | None = None,
) -> int:
    """Opens the live window for a map and runs it.

    Args:
        remap: the map (a Remapper with default options is made, ADR_s if ``smoothing``), or a
            ready Remapper.
        source: an input source, a function that makes one, or "mouse" for the mouse in the
            window (wheel or Q/E for twist).
        frames: stop after this many frames (None: until Escape or the window is closed).
        screenshot: save the last frame as a PNG.
        notes: extra status lines shown at the top of the panel.
        width, height: the window's size (None: the default, shrunk to fit the screen).
        output: a sink that receives every tick's command, as ``adr drive`` sends it; it is
            closed (exact neutral) when the window closes.

    Returns:
        the number of frames drawn.

    Raises:
        RuntimeError: no window could be opened.
    """
    from adr.input import MouseKeyboardSource

    remapper = remap if isinstance(remap, Remapper) else Remapper(remap, smoothing=smoothing)
    mouse = None
    if isinstance(source, str):
        if source != "mouse":
            raise ValueError(f"source must be an input source or 'mouse', got {source!r}")
        lay = Layout.fit(*DEFAULT_SIZE)  # the window sets the real size when it opens
        mouse = MouseKeyboardSource(size=(lay.side, lay.side))
        src: InputSource = mouse
    elif callable(source) and not isinstance(source, InputSource):
        src = source()
    else:
        src = source
    try:
        session = LiveSession(
            remapper,
            src,
            Layout.fit(*DEFAULT_SIZE),
            notes=notes,
            output=output,
        )
        win = LiveWindow(session, width=width, height=height, mouse=mouse)
        return win.run(frames=frames, screenshot=screenshot)
    finally:
        if output is not None:
            output.close()
        src.close()
