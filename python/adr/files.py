"""Reading files safely: regular files only, bounded reads, errors that name the file.

A path that is a FIFO, a device (``/dev/zero``), a socket or a folder is refused before it is
opened for reading: opening a FIFO blocks until something writes to it, and a device can be
read without end. Text that is not UTF-8 is reported with the file, line and column.
"""

from __future__ import annotations

import contextlib
import os
import stat
from collections.abc import Iterator
from typing import IO

__all__ = ["naming_the_file", "open_regular", "read_bytes", "read_text"]

_KINDS = {
    stat.S_IFIFO: "a FIFO (named pipe)",
    stat.S_IFCHR: "a character device",
    stat.S_IFBLK: "a block device",
    stat.S_IFSOCK: "a socket",
    stat.S_IFDIR: "a folder",
}


def _not_regular(name: str, mode: int) -> ValueError:
    kind = _KINDS.get(stat.S_IFMT(mode), "not a regular file")
    return ValueError(f"{name}: is {kind}, not a regular file; give a file")


def open_regular(path: str | os.PathLike[str], max_bytes: int | None = None) -> IO[bytes]:
    """Opens a regular file for reading in binary mode, refusing anything else first.

    Args:
        path: the file.
        max_bytes: refuse a file larger than this (checked before anything is read).

    Raises:
        FileNotFoundError, PermissionError: as :func:`open`.
        ValueError: the path is not a regular file, or is larger than ``max_bytes``.
    """
    name = os.fspath(path)
    if not stat.S_ISREG(os.stat(name).st_mode):
        raise _not_regular(name, os.stat(name).st_mode)
    # O_NONBLOCK: if the path was swapped for a FIFO since the check, opening does not hang.
    flags = os.O_RDONLY | getattr(os, "O_NONBLOCK", 0) | getattr(os, "O_NOCTTY", 0)
    fd = os.open(name, flags | getattr(os, "O_BINARY", 0))
    try:
        st = os.fstat(fd)
        if not stat.S_ISREG(st.st_mode):
            raise _not_regular(name, st.st_mode)
        if max_bytes is not None and st.st_size > max_bytes:
            raise ValueError(
                f"{name}: {st.st_size} bytes, more than the {max_bytes} bytes such a file "
                "can hold; it is not the file expected"
            )
        return os.fdopen(fd, "rb")
    except BaseException:
        os.close(fd)
        raise


def read_bytes(path: str | os.PathLike[str], max_bytes: int | None = None) -> bytes:
    """The whole content of a regular file (see :func:`open_regular`), at most ``max_bytes``."""
    with open_regular(path, max_bytes) as f:
        data = f.read() if max_bytes is None else f.read(max_bytes + 1)
    if max_bytes is not None and len(data) > max_bytes:  # it grew while being read
        raise ValueError(f"{os.fspath(path)}: more than {max_bytes} bytes; not the file expected")
    return data


def decode(name: str, data: bytes, encoding: str = "utf-8") -> str:
    """``data`` as text with universal newlines; bad bytes are named by line and column."""
    try:
        text = data.decode(encoding)
    except UnicodeDecodeError as e:
        line = data.count(b"\n", 0, e.start) + 1
        column = e.start - (data.rfind(b"\n", 0, e.start) + 1) + 1
        raise ValueError(
            f"{name}: line {line}, column {column}: not UTF-8 text (byte "
            f"0x{data[e.start]:02x}); the file is damaged or is not the file expected"
        ) from None
    return text.replace("\r\n", "\n").replace("\r", "\n")


def read_text(
    path: str | os.PathLike[str], *, encoding: str = "utf-8", max_bytes: int | None = None
) -> str:
    """A regular file's text (see :func:`decode`): the read counterpart of ``open(path)``."""
    name = os.fspath(path)
    return decode(name, read_bytes(name, max_bytes), encoding)


@contextlib.contextmanager
def naming_the_file(path: str | os.PathLike[str]) -> Iterator[None]:
    """Re-raises an ``OSError`` that names no file (a full disk, say) with ``path`` in it."""
    try:
        yield
    except OSError as e:
        if e.filename is not None:
            raise
        if e.errno is None:
            raise OSError(f"{os.fspath(path)}: {e}") from e
        raise OSError(e.errno, e.strerror, os.fspath(path)) from e
