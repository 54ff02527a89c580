"""The guided calibration window: instructions, the reach growing live, then the summary.

:class:`RecordLayout` places a large polar plot of the pooled coverage (with the stick's
position) on the left and one small plot per twist bin on the right; each plot fills the 5°
wedges the stick has reached and tints the ones not reached yet. :class:`RecordWindow` only
draws; the logic is :class:`adr.record.calibration.Calibration`.

pyglet is imported only when a window is opened: importing :mod:`pyglet.window` needs a display.
"""

from __future__ import annotations

import math
import os
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from adr.input import InputSource
from adr.live.view import AXES, BACKGROUND, DIM, HULL_LINE, RAW, SQUARE, TEXT, WARN

from .calibration import INSTRUCTIONS, Calibration, CalibrationStatus

if TYPE_CHECKING:  # pragma: no cover - typing only
    from adr.input import MouseKeyboardSource

__all__ = ["COVERED", "UNVISITED", "DEFAULT_SIZE", "PolarPlot", "RecordLayout", "RecordWindow"]

RGB = tuple[int, int, int]
#: Wedges the stick has reached, and wedges not reached yet.
COVERED: RGB = HULL_LINE
UNVISITED: RGB = (92, 62, 30)
DEFAULT_SIZE = (1100, 700)


@dataclass(frozen=True)
class PolarPlot:
    """A polar plot of the control space: centre pixel and the pixels per unit deflection."""

    cx: float
    cy: float
    scale: float

    def to_pixel(self, x: float, y: float) -> tuple[float, float]:
        """Control-space (x, y) to window pixels."""
        return (self.cx + x * self.scale, self.cy + y * self.scale)


@dataclass(frozen=True)
class RecordLayout:
    """Where the plots and text go in a window of ``width`` x ``height`` pixels."""

    width: int
    height: int
    pooled: PolarPlot
    bins: tuple[PolarPlot, ...]
    text_x: float
    text_top: float
    line_height: float = 22.0

    @classmethod
    def fit(cls, width: int, height: int, z_bins: int) -> RecordLayout:
        """The layout for a window of this size and this many twist bins."""
        m = 30.0
        top = 70.0  # the instructions
        side = max(60.0, min(height - top - 2 * m, width * 0.45))
        pooled = PolarPlot(m + side / 2, m + side / 2, side / 2)
        right = m + side + 40.0
        cols = min(z_bins, 3)
        rows = math.ceil(z_bins / cols)
        cell = max(40.0, min((width - right - m) / cols, (height - top - m) * 0.55 / rows))
        plots = []
        for b in range(z_bins):
            r, c = divmod(b, cols)
            cx = right + (c + 0.5) * cell
            cy = height - top - (r + 0.5) * cell
            plots.append(PolarPlot(cx, cy, cell * 0.4))
        text_top = height - top - rows * cell - 10
        return cls(int(width), int(height), pooled, tuple(plots), right, text_top)


def _wedges(plot: PolarPlot, radii: np.ndarray, gate: str) -> list[tuple[float, ...]]:
    """Pixel triangles (origin and the two edges) of each 5° wedge at reach ratio ``radii``:
    each edge ends at that ratio of the gate's radius along it, so a full wedge stays inside."""
    n = len(radii)
    out = []
    for k, ratio in enumerate(radii):
        pts: list[float] = [plot.cx, plot.cy]
        for a in (2 * math.pi * k / n, 2 * math.pi * (k + 1) / n):
            c, s = math.cos(a), math.sin(a)
            ru = 1.0 if gate == "circle" else 1.0 / max(abs(c), abs(s))
            pts += plot.to_pixel(float(ratio) * ru * c, float(ratio) * ru * s)
        out.append(tuple(pts))
    return out


class RecordWindow:
    """A pyglet window that runs a guided calibration.

    Args:
        calibration: collects the samples and says when the recording is complete.
        source: where samples come from.
        summary: called once the recording ends with its samples ``(xyz, t)``; returns the
            lines to show (the profile summary and its warnings).
        mouse: a :class:`~adr.input.MouseKeyboardSource` fed by the window's events.
        buttons: returns whether a joystick button is pressed (it finishes the recording).
        per_frame: source reads per frame (more than 1 plays a fast replay quicker).
        width, height: the window's size.

    Space, Enter or a joystick button finish the recording; Escape closes the window (what was
    recorded is kept).
    """

    def __init__(
        self,
        calibration: Calibration,
        source: InputSource,
        summary: Callable[[np.ndarray, np.ndarray], list[str]],
        *,
        mouse: MouseKeyboardSource | None = None,
        buttons: Callable[[], bool] | None = None,
        per_frame: int = 1,
        width: int | None = None,
        height: int | None = None,
        rate: float = 60.0,
    ) -> None:
        try:
            import pyglet
            import pyglet.shapes  # imports pyglet.window, which needs a display
        except Exception as e:
            raise RuntimeError(f"cannot open a window ({type(e).__name__}: {e})") from e
        self._pyglet = pyglet
        try:
            size = (width or DEFAULT_SIZE[0], height or DEFAULT_SIZE[1])
            self.window = pyglet.window.Window(*size, caption="adr record")
        except Exception as e:
            raise RuntimeError(f"cannot open a window ({type(e).__name__}: {e})") from e
        self.calibration = calibration
        self.source = source
        self._summary = summary
        self._mouse = mouse
        self._buttons = buttons
        self.per_frame = max(1, int(per_frame))
        self.rate = float(rate)
        self.frames = 0
        self.finished = False
        self.finished_by: str | None = None
        self.summary_lines: list[str] = []
        self.status: CalibrationStatus | None = None
        self._limit: int | None = None
        self._screenshot: Path | None = None
        width, height = self.window.get_size()
        self.layout = RecordLayout.fit(width, height, calibration.z_bins)
        self._batch = pyglet.graphics.Batch()
        self._groups = [pyglet.graphics.Group(order=i) for i in range(4)]
        self._build()
        self.window.push_handlers(self)
        if mouse is not None:
            p = self.layout.pooled
            mouse.on_resize(2 * p.scale, 2 * p.scale)

    # Shapes --------------------------------------------------------------------------------

    def _plot_shapes(self, plot: PolarPlot) -> tuple[list[Any], list[Any]]:
        shapes, b, g = self._pyglet.shapes, self._batch, self._groups
        n = self.calibration_sectors
        cover = [
            shapes.Triangle(0, 0, 0, 0, 0, 0, color=COVERED, batch=b, group=g[1]) for _ in range(n)
        ]
        gaps = [
            shapes.Triangle(*t, color=UNVISITED, batch=b, group=g[0])
            for t in _wedges(plot, np.ones(n), self.calibration.gate)
        ]
        s = plot.scale
        self._static += [
            shapes.Box(
                plot.cx - s,
                plot.cy - s,
                2 * s,
                2 * s,
                thickness=1.5,
                color=SQUARE,
                batch=b,
                group=g[2],
            ),
            shapes.Line(
                plot.cx - s, plot.cy, plot.cx + s, plot.cy, color=AXES, batch=b, group=g[2]
            ),
            shapes.Line(
                plot.cx, plot.cy - s, plot.cx, plot.cy + s, color=AXES, batch=b, group=g[2]
            ),
        ]
        if self.calibration.gate == "circle":
            self._static.append(
                shapes.Arc(plot.cx, plot.cy, s, segments=96, color=AXES, batch=b, group=g[2])
            )
        return cover, gaps

    def _build(self) -> None:
        text = self._pyglet.text
        b, g, lay = self._batch, self._groups, self.layout
        self.calibration_sectors = 72
        self._static: list[Any] = []
        self._pooled = self._plot_shapes(lay.pooled)
        self._per_bin = [self._plot_shapes(p) for p in lay.bins]
        self._dot = self._pyglet.shapes.Circle(0, 0, 7, color=RAW, batch=b, group=g[3])
        self._dot.visible = False
        for i, line in enumerate(INSTRUCTIONS):
            self._static.append(
                text.Label(
                    line,
                    x=30,
                    y=lay.height - 24 - i * 24,
                    anchor_y="center",
                    font_size=13,
                    color=(*TEXT, 255),
                    batch=b,
                    group=g[3],
                )
            )
        for plot in lay.bins:
            self._static.append(
                text.Label(
                    "",
                    x=plot.cx,
                    y=plot.cy - plot.scale - 4,
                    anchor_x="center",
                    anchor_y="top",
                    font_size=9,
                    color=(*DIM, 255),
                    batch=b,
                    group=g[3],
                )
            )
        self._bin_labels = self._static[-len(lay.bins) :]
        self._lines = [
            text.Label(
                "",
                x=lay.text_x,
                y=lay.text_top - i * lay.line_height,
                anchor_y="top",
                font_name=["DejaVu Sans Mono", "monospace"],
                font_size=10,
                color=(*TEXT, 255),
                batch=b,
                group=g[3],
            )
            for i in range(14)
        ]

    def _show_status(self, s: CalibrationStatus) -> None:
        gate = self.calibration.gate
        plots = [(self.layout.pooled, self._pooled, s.reach.max(axis=0))]
        plots += [
            (p, sh, s.reach[i]) for i, (p, sh) in enumerate(zip(self.layout.bins, self._per_bin))
        ]
        for plot, (cover, gaps), radii in plots:
            for tri, pts in zip(cover, _wedges(plot, radii, gate)):
                tri.x, tri.y, tri.x2, tri.y2, tri.x3, tri.y3 = pts
            for gap, r in zip(gaps, radii):
                gap.visible = bool(r < 0.15)
        edges = np.linspace(*(s.z_range or (0.0, 0.0)), len(self.layout.bins) + 1)
        for i, lab in enumerate(self._bin_labels):
            lab.text = f"twist {edges[i]:+.2f}..{edges[i + 1]:+.2f}  {s.coverage[i]:.0%}"
        lines = self.summary_lines if self.finished else self.calibration.lines(s)
        hint = (
            "Esc closes the window"
            if self.finished
            else "Space, Enter or a button: finish now.  Esc: close (samples kept)"
        )
        for i, lab in enumerate(self._lines):
            text = (lines + ["", hint])[i] if i < len(lines) + 2 else ""
            if lab.text != text:
                lab.text = text
            lab.color = (*(WARN if text.startswith("warning") else TEXT), 255)

    # Running -------------------------------------------------------------------------------

    def finish(self, why: str) -> None:
        """Ends the recording (by itself, a key or a button) and shows the summary."""
        if self.finished:
            return
        self.finished = True
        self.finished_by = why
        xyz, t = self.calibration.samples
        self.summary_lines = [f"recording finished ({why})"] + self._summary(xyz, t)
        self.status = self.calibration.status()
        self._show_status(self.status)

    def frame(self, dt: float = 0.0) -> None:
        """Reads the source, updates the plots a few times a second, draws."""
        if not self.window.context:
            return
        if not self.finished:
            for _ in range(self.per_frame):
                t, u = self.source.read()
                self.calibration.add(t, u)
                if u is not None:
                    p = self.layout.pooled.to_pixel(float(u[0]), float(u[1]))
                    self._dot.position = p
                    self._dot.visible = True
            if self.status is None or self.frames % 15 == 0:
                self.status = self.calibration.status()
                self._show_status(self.status)
                if self.status.done:
                    self.finish("the reach stopped growing")
            if getattr(self.source, "finished", False):
                self.finish("the replay ended")
            if self._buttons is not None and self._buttons():
                self.finish("button")
        self.frames += 1
        self.window.draw(dt)
        if self._limit is not None and self.frames >= self._limit:
            self.close()

    def on_draw(self) -> None:
        gl = self._pyglet.gl
        gl.glClearColor(*(c / 255 for c in BACKGROUND), 1.0)
        self.window.clear()
        self._batch.draw()
        if self._screenshot is not None and self._limit is not None and self.frames >= self._limit:
            img = self._pyglet.image.get_buffer_manager().get_color_buffer().get_image_data()
            img.save(os.fspath(self._screenshot))

    def on_key_press(self, symbol: int, modifiers: int) -> Any:
        key = self._pyglet.window.key
        if symbol in (key.SPACE, key.RETURN, key.ENTER) and not self.finished:
            self.finish("key")
            return True
        if symbol == key.ESCAPE:
            self.close()
            return True
        if self._mouse is not None:
            self._mouse.on_key_press(symbol, modifiers)
        return None

    def on_key_release(self, symbol: int, modifiers: int) -> None:
        if self._mouse is not None:
            self._mouse.on_key_release(symbol, modifiers)

    def _to_plot(self, x: float, y: float) -> tuple[float, float]:
        p = self.layout.pooled
        return x - (p.cx - p.scale), y - (p.cy - p.scale)

    def on_mouse_motion(self, x: float, y: float, dx: float, dy: float) -> None:
        if self._mouse is not None:
            self._mouse.on_mouse_motion(*self._to_plot(x, y), dx, dy)

    def on_mouse_drag(
        self, x: float, y: float, dx: float, dy: float, buttons: int, modifiers: int
    ) -> None:
        if self._mouse is not None:
            self._mouse.on_mouse_drag(*self._to_plot(x, y), dx, dy, buttons, modifiers)

    def on_mouse_scroll(self, x: float, y: float, sx: float, sy: float) -> None:
        if self._mouse is not None:
            self._mouse.on_mouse_scroll(x, y, sx, sy)

    def close(self) -> None:
        """Stops the frames and closes the window."""
        self._pyglet.clock.unschedule(self.frame)
        if self.window.context:
            self.window.close()

    def run(
        self, frames: int | None = None, screenshot: str | os.PathLike[str] | None = None
    ) -> int:
        """Runs until Escape or the window is closed, or for ``frames`` frames.

        Returns:
            the number of frames drawn.
        """
        self._limit = frames
        self._screenshot = Path(screenshot) if screenshot is not None else None
        self._show_status(self.calibration.status())
        self.window.draw(0.0)
        self._pyglet.clock.schedule_interval(self.frame, 1.0 / self.rate)
        self._pyglet.app.run(interval=None)
        return self.frames
