"""`OscSink`: the command as an OSC message over UDP, for any program on any OS.

Each tick is one datagram holding one OSC 1.0 message (no bundle)::

    /adr/joy  ,fffid  x y z seq t

x, y, z are the command as 32-bit floats (the OSC standard type every receiver reads; x right,
y forward, z twist, all in [-1, 1]); seq is a 32-bit signed counter that starts at 0 and wraps
to 0 after 2**31 - 1, so a receiver can see loss and reordering; t is the tick's time in
seconds as a 64-bit double (type tag ``d``), since 32 bits would round a monotonic clock to
tens of milliseconds. The encoder is adr's own (a fixed header and one ``struct.pack``): it
needs no dependency, works on every OS, and costs about a microsecond a message.
"""

from __future__ import annotations

import socket
import struct
from adr.output.base import Sink

__all__ = ["ADDRESS", "OscSink", "decode_joy", "encode_joy"]

#: The OSC address of the command messages.
ADDRESS = "/adr/joy"
TYPES = ",fffid"
SEQ_WRAP = 2**31


def _osc_string(s: str) -> bytes:
    """An OSC string: ASCII, NUL-terminated, padded with NULs to a multiple of 4 bytes."""
    b = s.encode("ascii") + b"\0"
    return b + b"\0" * (-len(b) % 4)


_HEADER = _osc_string(ADDRESS) + _osc_string(TYPES)
_ARGS = struct.Struct(">fffid")


def encode_joy(x: float, y: float, z: float, seq: int, t: float) -> bytes:
    """The ``/adr/joy`` message for one command."""
    return _HEADER + _ARGS.pack(x, y, z, seq % SEQ_WRAP, t)


def decode_joy(data: bytes) -> tuple[float, float, float, int, float]:
    """(x, y, z, seq, t) of a ``/adr/joy`` message made by :func:`encode_joy`.

    Raises:
        ValueError: the datagram is not such a message.
    """
    if len(data) != len(_HEADER) + _ARGS.size or not data.startswith(_HEADER):
        raise ValueError(f"not an {ADDRESS} {TYPES} message ({len(data)} bytes)")
    x, y, z, seq, t = _ARGS.unpack_from(data, len(_HEADER))
    return x, y, z, seq, t


class OscSink(Sink):
    """Sends each command to ``host:port`` as an OSC ``/adr/joy`` message over UDP.

    Args:
        host, port: where the receiver listens (a name or an IPv4/IPv6 address).
        deadman: see :class:`~adr.output.base.Sink`.
        final_repeats: how many neutral messages close sends (UDP may drop one; each has its
            own sequence number).

    Sending never raises in the control loop: a network error (no route, buffer full) is
    counted in :attr:`errors` and the next tick tries again.

    Raises:
        ValueError: the port is out of range or the host cannot be resolved.
    """

    def __init__(
        self,
        host: str = "127.0.0.1",
        port: int = 9000,
        *,
        deadman: int | None = None,
        final_repeats: int = 3,
    ) -> None:
        if isinstance(port, bool) or not isinstance(port, int) or not 0 < port < 65536:
            raise ValueError(f"port must be 1 to 65535, got {port!r}")
        if final_repeats < 1:
            raise ValueError(f"final_repeats must be at least 1, got {final_repeats}")
        try:
            family, kind, proto, _, address = socket.getaddrinfo(
                host, port, type=socket.SOCK_DGRAM
            )[0]
        except socket.gaierror as e:
            raise ValueError(f"cannot resolve OSC host {host!r}: {e.strerror}") from e
        self.host, self.port = host, port
        self.final_repeats = int(final_repeats)
        self.errors = 0
        self.seq = 0  # the sequence number of the next message
        # Not connect()ed: on a connected UDP socket an earlier ICMP "port unreachable" turns
        # the next send into an error, and a receiver started later must not stop the loop.
        self._socket = socket.socket(family, kind, proto)
        self._address = address
        super().__init__(deadman=deadman)

    def _emit(self, command: tuple[float, float, float], t: float, buttons: tuple[bool, ...]):
        message = encode_joy(*command, self.seq, t)
        self.seq = (self.seq + 1) % SEQ_WRAP
        try:
            self._socket.sendto(message, self._address)
        except OSError:
            self.errors += 1

    def _final_neutral(self) -> None:
        for _ in range(self.final_repeats):
            self._neutral(None)

    def _release(self) -> None:
        self._socket.close()

    def __repr__(self) -> str:
        return f"OscSink({self.host!r}, {self.port}, sent={self.sent}, errors={self.errors})"
