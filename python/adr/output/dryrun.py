"""`PrintSink`: prints each command instead of sending it (``adr drive --dry-run``)."""

from __future__ import annotations

import sys
from typing import TextIO

from adr.output.base import Sink

__all__ = ["PrintSink"]


class PrintSink(Sink):
    """Writes one line per command: ``t x y z buttons`` (buttons as 0/1 digits, "-" if none).

    It gates exactly like the real sinks (neutral on a fault, a released deadman and close), so
    a dry run shows what a device would receive.

    Args:
        stream: where the lines go (default: standard output).
        deadman: see :class:`~adr.output.base.Sink`.
    """

    def __init__(self, stream: TextIO | None = None, *, deadman: int | None = None) -> None:
        self._stream = stream if stream is not None else sys.stdout
        super().__init__(deadman=deadman)

    def _emit(self, command: tuple[float, float, float], t: float, buttons: tuple[bool, ...]):
        pressed = "".join("1" if b else "0" for b in buttons) or "-"
        x, y, z = command
        self._stream.write(f"{t:.6f} {x:+.6f} {y:+.6f} {z:+.6f} {pressed}\n")

    def _release(self) -> None:
        self._stream.flush()
