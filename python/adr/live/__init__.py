"""`adr live`: watch a map work, live.

A window shows, for every tick, where the stick is (raw) and the command the runtime delivers
(output) inside the control square, the reach hull of the twist bin that the raw twist selects,
the raw and mapped twist as two bars, and what the guard and the smoothing are doing. It is
how a clinician sees what a person's map does to their movements.

The work is split the way pyglet's own examples split it:

- :mod:`adr.live.view`: :class:`Layout` and :func:`view_model` turn a
  :class:`~adr.runtime.RemapperState` into a plain :class:`ViewModel` of what to draw, in
  window pixels, and :class:`LiveSession` is the per-frame logic. No pyglet, so the geometry is
  tested without a window.
- :mod:`adr.live.window`: :class:`LiveWindow` only draws a view model with a pyglet ``Batch``
  of shapes and labels; :func:`run_live` opens one for a map.
- :mod:`adr.live.cli`: the ``adr live`` command line.

pyglet is imported only when a window is opened: importing :mod:`pyglet.window` needs a display.
"""

from .cli import add_command, main
from .view import (
    Bar,
    Layout,
    LiveSession,
    StatusLine,
    ViewModel,
    view_model,
)
from .window import DEFAULT_SIZE, LiveWindow, run_live

__all__ = [
    "DEFAULT_SIZE",
    "Bar",
    "Layout",
    "LiveSession",
    "LiveWindow",
    "StatusLine",
    "ViewModel",
    "add_command",
    "main",
    "run_live",
    "view_model",
]
