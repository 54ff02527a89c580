"""The live view without pyglet: where things go, and what one frame shows.

:class:`Layout` and :func:`view_model` turn a :class:`~adr.runtime.RemapperState` into a plain
:class:`ViewModel` of what to draw, in window pixels, so the geometry is tested without a
window. :class:`LiveSession` is the per-frame logic: read the source, step the
:class:`~adr.runtime.Remapper`, make the view model.
"""

from __future__ import annotations

import math
import textwrap
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from adr.input import InputSource
from adr.output.base import OutputSink
from adr.remap import RemapSet
from adr.runtime import Remapper, RemapperState

__all__ = [
    "FAULT_TEXT",
    "LEVEL_COLOURS",
    "Bar",
    "Layout",
    "LiveSession",
    "StatusLine",
    "ViewModel",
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
        convex_hull: for a reach model other than the convex hull, the convex hull of the same
            bin's samples in pixels (drawn thin, to show where the model departs from it).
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
    convex_hull: NDArray[np.float64] | None = None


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


def _convex_pixels(profile: Any, b: int | None, layout: Layout) -> NDArray[np.float64] | None:
    """The convex hull drawn beside another reach model (None for the hull model itself)."""
    hulls, pooled = profile.bin_convex_hulls, profile.convex_hull
    if profile.reach_model == "hull" or hulls is None or pooled is None:
        return None
    return layout.to_pixel(hulls[b] if b is not None else pooled)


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
        smoothing: whether ADR_s is on: True shows alpha and the inflection frequency, False
            says smoothing is off, None shows alpha and f without naming the mode.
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
        b = remap.bin_of(z_raw)  # the engine's own rule, so the hull shown is the one used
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
    status.append(StatusLine(f"reach    {profile.reach_model} model"))
    status.append(StatusLine(f"raw      {_fmt(raw)}"))
    status.append(StatusLine(f"output   {_fmt(out)}"))
    if not three:
        status.append(StatusLine("twist    none (2-axis map)", "dim"))
    elif b is None or bin_range is None:
        status.append(StatusLine("twist bin  -  (no sample: pooled reach shown)", "dim"))
    else:
        note = ", pooled" if b in profile.fallback_bins else ""
        status.append(
            StatusLine(
                f"twist bin {b + 1} of {bins}  (z {bin_range[0]:+.2f} .. {bin_range[1]:+.2f}{note})"
            )
        )
    if smoothing is False:  # ADR: alpha and f mean nothing here
        status.append(StatusLine("smooth   off (ADR)", "dim"))
    else:
        mode = "" if smoothing is None else "ADR_s  "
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
    if state.crossfade < 1.0:
        ctx += f"  (crossfading, {state.crossfade:.0%})"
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
        convex_hull=_convex_pixels(profile, b, layout),
    )


class LiveSession:
    """The per-frame logic: read the source, step the runtime, describe the frame.

    Args:
        remapper: the runtime; the hull and bins shown are those of its active context's map.
        source: where samples come from (``read()`` gives ``(t, u)`` or ``(t, None)``).
        layout: where things go; replace it (``session.layout = ...``) when the window resizes.
        notes: status lines shown above the runtime's (e.g. the source and the map).
        smoothing: whether the remapper runs ADR_s, for the panel (default: ask the remapper).
        output: a sink that receives each tick's command with the runtime's state and the
            source's buttons (the ``adr drive`` loop, paced by the window's frames).
    """

    def __init__(
        self,
        remapper: Remapper,
        source: InputSource,
        layout: Layout,
        *,
        notes: Sequence[StatusLine] = (),
        smoothing: bool | None = None,
        output: OutputSink | None = None,
    ) -> None:
        self.remapper = remapper
        self.source = source
        self.layout = layout
        self.notes = tuple(notes)
        self.smoothing = remapper.smoothing if smoothing is None else smoothing
        self.frames = 0
        self.output = output
        self._columns = next(iter(remapper.contexts.values())).columns

    def tick(self) -> ViewModel:
        """One frame: one sample through the runtime, and the view model of the result."""
        t, u = self.source.read()
        if u is not None and self._columns == 2:
            u = np.asarray(u)[:2]
        out = self.remapper.step(u, t)
        if self.output is not None:
            buttons = tuple(getattr(self.source, "buttons", ()))
            self.output.send(out, t, self.remapper.state, buttons=buttons)
        self.frames += 1
        return self.view()

    def view(self) -> ViewModel:
        """The view model of the runtime's last tick (no new sample)."""
        state = self.remapper.state
        remap = self.remapper.contexts[state.context]
        notes = self.notes
        if getattr(self.source, "finished", False):
            notes = notes + (StatusLine("source   the recording has ended", "warn"),)
        hint = self.remapper.saturation.hint
        if hint is not None:
            # The rebuild hint: said, never acted on (the map stays as it is).
            lines = textwrap.wrap(hint, 44)
            notes = notes + tuple(
                StatusLine(("rebuild  " if i == 0 else "         ") + line, "warn")
                for i, line in enumerate(lines)
            )
        return view_model(state, remap, self.layout, notes=notes, smoothing=self.smoothing)
