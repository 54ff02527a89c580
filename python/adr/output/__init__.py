"""Output sinks: where the remapped command goes.

Every sink follows :class:`OutputSink` (``send(command, t, state)`` and ``close()``) and sends
exact neutral on a guard fault, on close, on Ctrl-C and at process exit (atexit, SIGTERM):

- :class:`UInputSink`: a Linux virtual joystick (uinput, through python-evdev);
- :class:`OscSink`: OSC messages over UDP, on every OS;
- :class:`PrintSink`: lines of text, for a dry run.

:func:`open_output` makes one from a command-line spec: ``uinput`` or ``osc://HOST:PORT``.
"""

from __future__ import annotations

from urllib.parse import urlsplit

from adr.output.base import NEUTRAL, OutputSink, Sink, close_all
from adr.output.dryrun import PrintSink
from adr.output.osc import OscSink, decode_joy, encode_joy
from adr.output.uinput import UInputSink, UInputUnavailable

__all__ = [
    "NEUTRAL",
    "OscSink",
    "OutputSink",
    "PrintSink",
    "Sink",
    "UInputSink",
    "UInputUnavailable",
    "close_all",
    "decode_joy",
    "encode_joy",
    "open_output",
    "parse_output",
]


def parse_output(spec: str) -> tuple[str, str | None, int | None]:
    """("uinput", None, None) or ("osc", host, port) for a spec ``uinput`` or ``osc://HOST:PORT``.

    IPv6 hosts go in brackets: ``osc://[::1]:9000``.

    Raises:
        ValueError: any other spec, or a missing or out-of-range port.
    """
    if spec == "uinput":
        return "uinput", None, None
    parts = urlsplit(spec)
    if parts.scheme != "osc" or parts.path not in ("", "/") or parts.query or parts.fragment:
        raise ValueError(f"output must be 'uinput' or 'osc://HOST:PORT', got {spec!r}")
    try:
        port = parts.port
    except ValueError:
        port = None
    if not parts.hostname or port is None or port == 0:
        raise ValueError(f"{spec!r} needs a host and a port 1 to 65535, e.g. osc://127.0.0.1:9000")
    return "osc", parts.hostname, port


def open_output(spec: str, *, deadman: int | None = None, buttons: int = 16) -> Sink:
    """The sink a spec names (see :func:`parse_output`); ``buttons`` is for ``uinput``."""
    kind, host, port = parse_output(spec)
    if kind == "uinput":
        return UInputSink(deadman=deadman, buttons=buttons)
    assert host is not None and port is not None
    return OscSink(host, port, deadman=deadman)
