"""`adr live`: watch a map work, live.

A window shows, for every tick, where the stick is (raw) and the command the runtime delivers
(output) inside the control square, the reach hull of the twist bin that the raw twist selects,
the raw and mapped twist as two bars, and what the guard and the smoothing are doing. It is
how a clinician sees what a person's map does to their movements.

The work is split the way pyglet's own examples split it:

- :class:`Layout` and :func:`view_model` turn a :class:`~adr.runtime.RemapperState` into a
  plain :class:`ViewModel` of what to draw, in window pixels. No pyglet, so the geometry is
  tested without a window.
- :class:`LiveSession` is the per-frame logic: read the source, step the
  :class:`~adr.runtime.Remapper`, make the view model.
- :class:`LiveWindow` only draws a view model with a pyglet ``Batch`` of shapes and labels.

pyglet is imported only when a window is opened: importing :mod:`pyglet.window` needs a display.
"""

from __future__ import annotations

import argparse
import math
import os
import sys
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any
from collections.abc import Callable, Sequence

import numpy as np
from numpy.typing import ArrayLike, NDArray

from adr.input import InputSource
from adr.remap import RemapSet
from adr.runtime import Remapper, RemapperState

if TYPE_CHECKING:  # pragma: no cover - typing only
    from adr.input import MouseKeyboardSource

__all__ = [
    "Bar",
    "Layout",
    "LiveSession",
    "LiveWindow",
    "StatusLine",
    "ViewModel",
    "add_command",
    "bin_of",
    "main",
    "run_live",
    "view_model",
]

Rect = tuple[float, float, float, float]  # x, y, width, height in window pixels (y up)
RGB = tuple[int, int, int]

# Colours: a dark background so the two dots stand out; raw and output differ in hue and
# brightness, so they stay distinct for colour-blind viewers too.
BACKGROUND: RGB = (24, 28, 34)
SQUARE: RGB = (200, 205, 212)
AXES: RGB = (62, 68, 78)
HULL_LINE: RGB = (64, 196, 180)
HULL_FILL: tuple[int, int, int, int] = (64, 196, 180, 46)
RAW: RGB = (120, 160, 255)
MAPPED: RGB = (255, 150, 30)
LINK: RGB = (110, 116, 128)
TRACK: RGB = (90, 96, 108)
BIN_BAND: RGB = (40, 84, 80)
TEXT: RGB = (222, 226, 232)
DIM: RGB = (150, 156, 166)
WARN: RGB = (255, 196, 60)
FAULT: RGB = (255, 84, 84)

LEVEL_COLOURS: dict[str, RGB] = {"info": TEXT, "dim": DIM, "warn": WARN, "fault": FAULT}

#: What each guard fault means, in words a clinician can act on.
FAULT_TEXT: dict[str, str] = {
    "missing": "no sample from the device",
    "non_finite": "the sample was not a number",
    "time_not_finite": "the sample had no valid time",
    "time_not_advancing": "the sample's time did not advance",
    "too_fast": "a jump faster than this person moves",
}


# --------------------------------------------------------------------------------------------
# Geometry, no pyglet


@dataclass(frozen=True)
class Layout:
    """Where things go in a window of ``width`` x ``height`` pixels (pyglet's y grows upwards).

    The control square U = [-1, 1]^2 is drawn with its lower-left corner at
    (``square_x``, ``square_y``) and sides of ``side`` pixels, x to the right and y (forward)
    up. The two twist bars share the square's vertical extent, so z = ±1 is level with its
    top and bottom; the status text starts at (``text_x``, ``text_top``).
    """

    width: int
    height: int
    square_x: float
    square_y: float
    side: float
    raw_bar_x: float
    mapped_bar_x: float
    bar_width: float
    text_x: float
    text_top: float
    line_height: float = 22.0
    font_size: float = 11.0

    MARGIN = 36.0
    BAR_WIDTH = 26.0
    BAR_GAP = 24.0
    PANEL = 420.0

    @classmethod
    def fit(cls, width: int, height: int) -> Layout:
        """The layout for a window of this size: the largest square that leaves room for the
        twist bars and the status panel (never smaller than 40 pixels)."""
        m, bw, gap = cls.MARGIN, cls.BAR_WIDTH, cls.BAR_GAP
        room_x = width - 2 * m - 2 * bw - 3 * gap - cls.PANEL
        room_y = height - 2 * m - 24  # 24: captions under the bars
        side = float(max(40.0, math.floor(min(room_x, room_y))))
        square_y = float(math.floor((height - side) / 2 + 12))
        raw_bar_x = m + side + gap
        mapped_bar_x = raw_bar_x + bw + gap
        return cls(
            width=int(width),
            height=int(height),
            square_x=m,
            square_y=square_y,
            side=side,
            raw_bar_x=raw_bar_x,
            mapped_bar_x=mapped_bar_x,
            bar_width=bw,
            text_x=mapped_bar_x + bw + gap,
            text_top=height - m,
        )

    @property
    def square(self) -> Rect:
        """The control square's rectangle."""
        return (self.square_x, self.square_y, self.side, self.side)

    @property
    def centre(self) -> tuple[float, float]:
        """Pixel of control-space neutral (0, 0)."""
        return (self.square_x + self.side / 2, self.square_y + self.side / 2)

    def to_pixel(self, xy: ArrayLike) -> NDArray[np.float64]:
        """Control-space (x, y) in [-1, 1] to window pixels; shape (..., 2) in and out."""
        p = np.asarray(xy, dtype=np.float64)[..., :2]
        return np.stack(
            [
                self.square_x + (p[..., 0] + 1.0) * (self.side / 2),
                self.square_y + (p[..., 1] + 1.0) * (self.side / 2),
            ],
            axis=-1,
        )

    def twist_y(self, z: float) -> float:
        """Pixel height of twist z in [-1, 1] on the bars (clipped to the track)."""
        return self.square_y + (float(np.clip(z, -1.0, 1.0)) + 1.0) * (self.side / 2)

    def track(self, x: float) -> Rect:
        """The full [-1, 1] track of the bar whose left edge is at x."""
        return (x, self.square_y, self.bar_width, self.side)


@dataclass(frozen=True)
class Bar:
    """One twist bar: its track and the part filled from zero to ``value``."""

    value: float | None  # None: no value (no twist axis, or a missing sample)
    track: Rect
    fill: Rect  # height >= 0; zero height when value is None or 0


@dataclass(frozen=True)
class StatusLine:
    """A line of the status panel; ``level`` is "info", "dim", "warn" or "fault"."""

    text: str
    level: str = "info"


@dataclass(frozen=True)
class ViewModel:
    """Everything one frame draws, in window pixels. Built by :func:`view_model`.

    Attributes:
        layout: the layout the pixels refer to.
        square: the control square; ``gate`` is "square" or "circle" (a circle is also drawn).
        hull: (k, 2) pixel vertices (counter-clockwise, closed implicitly) of the reach hull of
            the active twist bin, or of the pooled hull when there is no raw twist.
        bin: the active twist bin (None without a raw twist); ``bins`` the number of bins;
            ``bin_range`` its raw z range; ``bin_is_fallback`` whether it uses the pooled hull.
        bin_band: the active bin's span on the raw twist bar; ``bin_ticks``: pixel heights of
            the bin edges on that bar (the outer two: the twist this person reached).
        raw_dot: pixel of the raw (x, y), None when the sample is missing or not finite.
        mapped_dot: pixel of the delivered command's (x, y).
        raw_twist, mapped_twist: the two bars.
        status: the text panel, one line each.
        fault, interlocked: the guard's flags (the square's border shows them).
    """

    layout: Layout
    square: Rect
    gate: str
    hull: NDArray[np.float64]
    bin: int | None
    bins: int
    bin_range: tuple[float, float] | None
    bin_is_fallback: bool
    bin_band: Rect | None
    bin_ticks: tuple[float, ...]
    raw_dot: tuple[float, float] | None
    mapped_dot: tuple[float, float] | None
    raw_twist: Bar
    mapped_twist: Bar
    status: tuple[StatusLine, ...]
    fault: bool
    interlocked: bool


def bin_of(z: float, edges: ArrayLike) -> int:
    """The twist bin of raw twist z: equal-width bins over ``edges``, z clipped to their range.

    The same rule the engine uses (floor of the offset over the bin width), so the hull shown
    is the one the map used.
    """
    e = np.asarray(edges, dtype=np.float64)
    bins = len(e) - 1
    lo, hi = float(e[0]), float(e[-1])
    w = (hi - lo) / bins
    if not w > 0:
        return 0
    k = math.floor((min(max(z, lo), hi) - lo) / w)
    return int(min(max(k, 0), bins - 1))


def _bar(layout: Layout, x: float, value: float | None) -> Bar:
    track = layout.track(x)
    if value is None or not math.isfinite(value):
        zero = layout.twist_y(0.0)
        return Bar(None, track, (x, zero, layout.bar_width, 0.0))
    y0, y1 = layout.twist_y(0.0), layout.twist_y(value)
    return Bar(float(value), track, (x, min(y0, y1), layout.bar_width, abs(y1 - y0)))


def _pixel(layout: Layout, v: NDArray[np.float64]) -> tuple[float, float] | None:
    if v.shape[0] < 2 or not np.all(np.isfinite(v[:2])):
        return None
    p = layout.to_pixel(v[:2])
    return (float(p[0]), float(p[1]))


def _fmt(v: NDArray[np.float64]) -> str:
    names = ("x", "y", "z")
    return "  ".join(
        f"{n} {x:+.3f}" if math.isfinite(x) else f"{n}   -   " for n, x in zip(names, v)
    )


def view_model(
    state: RemapperState,
    remap: RemapSet,
    layout: Layout,
    *,
    notes: Sequence[StatusLine] = (),
    smoothing: bool | None = None,
) -> ViewModel:
    """What to draw for one tick: a pure function of the runtime's state and the active map.

    Args:
        state: the tick (``Remapper.state``).
        remap: the map of the active context (its profile gives the hulls and bin edges).
        layout: where things go.
        notes: extra status lines to show first (the source, the map).
        smoothing: whether ADR_s is on (shown in the panel; None leaves it out).
    """
    profile = remap.profile
    raw = np.asarray(state.raw, dtype=np.float64)
    out = np.asarray(state.output, dtype=np.float64)
    edges = np.asarray(profile.bin_edges, dtype=np.float64)
    bins = len(profile.bin_hulls)

    # The bin follows the raw twist, as in the map; without one (a missing sample) the pooled
    # reach is the honest thing to show.
    three = remap.columns == 3
    z_raw = float(raw[2]) if three and raw.shape[0] >= 3 and math.isfinite(raw[2]) else None
    b: int | None
    if not three:
        b = 0  # a 2-axis map has a single bin
    elif z_raw is None:
        b = None
    else:
        b = bin_of(z_raw, edges)
    hull = profile.bin_hulls[b] if b is not None else profile.hull
    bin_range = (float(edges[b]), float(edges[b + 1])) if three and b is not None else None

    raw_track = layout.raw_bar_x
    band = None
    if bin_range is not None:
        lo, hi = layout.twist_y(bin_range[0]), layout.twist_y(bin_range[1])
        band = (raw_track - 4.0, lo, layout.bar_width + 8.0, hi - lo)
    ticks = tuple(layout.twist_y(e) for e in edges) if three else ()

    raw_dot = _pixel(layout, raw)
    mapped_dot = _pixel(layout, out)
    z_out = float(out[2]) if three and out.shape[0] >= 3 and math.isfinite(out[2]) else None

    status = list(notes)
    status.append(StatusLine(f"raw      {_fmt(raw)}"))
    status.append(StatusLine(f"output   {_fmt(out)}"))
    if not three:
        status.append(StatusLine("twist    none (2-axis map)", "dim"))
    elif b is None or bin_range is None:
        status.append(StatusLine("twist bin  -  (no sample: pooled reach shown)", "dim"))
    else:
        note = ", pooled hull" if b in profile.fallback_bins else ""
        status.append(
            StatusLine(
                f"twist bin {b + 1} of {bins}  (z {bin_range[0]:+.2f} .. {bin_range[1]:+.2f}{note})"
            )
        )
    mode = "" if smoothing is None else ("ADR_s  " if smoothing else "ADR    ")
    status.append(
        StatusLine(
            f"smooth   {mode}alpha {state.alpha:.2f}  f {state.frequency:4.1f} Hz",
            "warn" if state.alpha > 0 else "info",
        )
    )
    if state.fault:
        why = FAULT_TEXT.get(state.fault_reason or "", state.fault_reason or "unknown")
        status.append(StatusLine(f"guard    FAULT: {why}", "fault"))
        status.append(StatusLine("         holding, then easing to neutral", "fault"))
    elif state.interlocked:
        status.append(StatusLine("guard    INTERLOCK: centre the stick first", "warn"))
    else:
        status.append(StatusLine("guard    ok"))
    ctx = f"context  {state.context}"
    if state.blend < 1.0:
        ctx += f"  (crossfading, {state.blend:.0%})"
    status.append(StatusLine(ctx))
    status.append(StatusLine("Esc closes", "dim"))

    return ViewModel(
        layout=layout,
        square=layout.square,
        gate=str(remap.options.get("gate", "square")),
        hull=layout.to_pixel(hull),
        bin=b,
        bins=bins,
        bin_range=bin_range,
        bin_is_fallback=b is not None and b in profile.fallback_bins,
        bin_band=band,
        bin_ticks=ticks,
        raw_dot=raw_dot,
        mapped_dot=mapped_dot,
        raw_twist=_bar(layout, layout.raw_bar_x, z_raw),
        mapped_twist=_bar(layout, layout.mapped_bar_x, z_out),
        status=tuple(status),
        fault=bool(state.fault),
        interlocked=bool(state.interlocked),
    )


class LiveSession:
    """The per-frame logic: read the source, step the runtime, describe the frame.

    Args:
        remapper: the runtime; the hull and bins shown are those of its active context's map.
        source: where samples come from (``read()`` gives ``(t, u)`` or ``(t, None)``).
        layout: where things go; replace it (``session.layout = ...``) when the window resizes.
        notes: status lines shown above the runtime's (e.g. the source and the map).
        smoothing: whether the remapper runs ADR_s (for the panel only).
    """

    def __init__(
        self,
        remapper: Remapper,
        source: InputSource,
        layout: Layout,
        *,
        notes: Sequence[StatusLine] = (),
        smoothing: bool | None = None,
    ) -> None:
        self.remapper = remapper
        self.source = source
        self.layout = layout
        self.notes = tuple(notes)
        self.smoothing = smoothing
        self.frames = 0
        self._columns = next(iter(remapper.contexts.values())).columns

    def tick(self) -> ViewModel:
        """One frame: one sample through the runtime, and the view model of the result."""
        t, u = self.source.read()
        if u is not None and self._columns == 2:
            u = np.asarray(u)[:2]
        self.remapper.step(u, t)
        self.frames += 1
        return self.view()

    def view(self) -> ViewModel:
        """The view model of the runtime's last tick (no new sample)."""
        state = self.remapper.state
        remap = self.remapper.contexts[state.context]
        notes = self.notes
        if getattr(self.source, "finished", False):
            notes = notes + (StatusLine("source   the recording has ended", "warn"),)
        return view_model(state, remap, self.layout, notes=notes, smoothing=self.smoothing)


# --------------------------------------------------------------------------------------------
# Drawing, pyglet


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


# --------------------------------------------------------------------------------------------
# Command line


def _example_map() -> RemapSet:
    import adr
    from adr.example import example_path
    from adr.recording import read_recording

    xyz, t = read_recording(example_path())
    return adr.build_map(xyz, t)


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
            smoothing=smoothing if not isinstance(remap, Remapper) else None,
        )
        win = LiveWindow(session, width=width, height=height, mouse=mouse)
        return win.run(frames=frames, screenshot=screenshot)
    finally:
        src.close()


def _run(args: argparse.Namespace) -> int:
    from adr.input import JoystickSource, NoJoystickError, ReplaySource

    source_kind = args.source or ("replay" if args.recording else "joystick")
    if args.recording and source_kind != "replay":
        raise ValueError(f"--recording is for --source replay, not --source {source_kind}")
    if args.frames is not None and args.frames < 1:
        raise ValueError(f"--frames must be at least 1, got {args.frames}")

    if args.map:
        remap = RemapSet.load(args.map)
        map_note = f"map      {Path(args.map).name}"
    else:
        remap = _example_map()
        map_note = "map      from the example recording"
    o = remap.options
    map_detail = (
        f"         {len(remap.profile.bin_hulls)} twist bins, {o['gate']} gate, {o['lookup']}"
    )

    # Open the device before the window, so a missing joystick is reported without one.
    source: InputSource | str
    if source_kind == "joystick":
        device: int | str = int(args.device) if args.device.isdigit() else args.device
        try:
            js = JoystickSource(device)
        except NoJoystickError as e:
            print(f"adr live: {e}", file=sys.stderr)
            print(
                "adr live: to try a map without a joystick, use --source mouse or --source replay",
                file=sys.stderr,
            )
            return 1
        source, source_note = js, f"source   joystick {js.name!r}"
    elif source_kind == "replay":
        from adr.example import example_path

        path = Path(args.recording) if args.recording else example_path()
        source = ReplaySource(path, realtime=True)
        source_note = f"source   replay: {path.name}"
    else:
        source, source_note = "mouse", "source   mouse; twist: wheel or Q/E"

    notes = (
        StatusLine(source_note, "dim"),
        StatusLine(map_note, "dim"),
        StatusLine(map_detail, "dim"),
    )
    try:
        run_live(
            remap,
            source,
            frames=args.frames,
            screenshot=args.screenshot,
            smoothing=args.smoothing,
            notes=notes,
        )
    except RuntimeError as e:
        print(f"adr live: {e}; is there a display (DISPLAY)?", file=sys.stderr)
        return 1
    finally:
        if not isinstance(source, str):
            source.close()
    return 0


def _configure(p: argparse.ArgumentParser) -> None:
    p.add_argument(
        "--map", help="a map saved by `adr build` (default: build one from the example recording)"
    )
    p.add_argument(
        "--source",
        choices=["joystick", "mouse", "replay"],
        help="where samples come from (default: replay with --recording, else joystick)",
    )
    p.add_argument(
        "--recording",
        help="CSV (t,x,y,z) to replay in real time (default for "
        "--source replay: the example recording)",
    )
    p.add_argument("--device", default="0", help="joystick index or part of its name (default: 0)")
    p.add_argument("--smoothing", action="store_true", help="run ADR_s (smooth shaky input)")
    p.add_argument("--frames", type=int, help="close after this many frames")
    p.add_argument("--screenshot", help="save the last frame as a PNG")
    p.set_defaults(run=_run)


DESCRIPTION = (
    "Show a map at work: the raw stick and the output in the control square, the "
    "reach hull of the current twist bin, the twist, and the guard and smoothing."
)


def add_command(
    subparsers: argparse._SubParsersAction[argparse.ArgumentParser],
) -> argparse.ArgumentParser:
    """Adds the ``live`` subcommand to an ``adr`` command line's subparsers."""
    p: argparse.ArgumentParser = subparsers.add_parser(
        "live", help="watch a map work live in a window", description=DESCRIPTION
    )
    _configure(p)
    return p


def main(argv: list[str] | None = None) -> int:
    """``python -m adr.live``: the same as ``adr live``."""
    from adr.cli import main as adr_main

    return adr_main(["live", *(sys.argv[1:] if argv is None else argv)])


if __name__ == "__main__":
    sys.exit(main())
