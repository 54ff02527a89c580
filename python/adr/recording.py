"""Recording files: joystick samples as CSV.

A recording is a plain CSV file whose first line is exactly ``t,x,y,z`` (or ``t,x,y`` for a
2-axis interface), followed by one sample per line: ``t`` in seconds and the deflections, which
are expected in [-1, 1]. For example::

    t,x,y,z
    0.0,0.0,0.0,0.0
    0.016,0.12,-0.5,0.0

Reading checks only the structure of the file (header, number of fields per line, that every
field is a number) and reports problems as ``ValueError`` naming the file and the line. Whether
the values are in range, finite and increasing in ``t`` is checked by the engine when a map is
built, so that every caller gets the same checks with row indices.

Writing goes through a temporary file in the same folder that is then renamed over the
destination, so a crash while writing leaves either the old file or the whole new one.

What the CSV does not hold (the device, its axes, the sample rate, the calibrated centre, the
date) goes into a JSON *sidecar* beside it, ``rec.json`` for ``rec.csv`` (:func:`write_sidecar`),
so the CSV stays exactly the format above.
"""

from __future__ import annotations

import codecs
import datetime as _dt
import json
import os
from pathlib import Path
from typing import Any, Union

import numpy as np

from adr.atomic import atomic_open
from adr.files import decode, read_bytes, read_text

__all__ = [
    "HEADER_2D",
    "HEADER_3D",
    "SIDECAR_FORMAT",
    "now_iso",
    "read_recording",
    "read_sidecar",
    "sidecar_path",
    "write_recording",
    "write_sidecar",
]

PathLike = Union[str, "os.PathLike[str]"]

#: Header of a recording of x, y deflection and z twist.
HEADER_3D = "t,x,y,z"
#: Header of a recording from a 2-axis interface.
HEADER_2D = "t,x,y"
#: Fields per line for each header (the time and the axes).
_FIELDS = {HEADER_3D.encode(): 4, HEADER_2D.encode(): 3}
#: The ``format`` tag of a recording's sidecar.
SIDECAR_FORMAT = "adr-recording"


def _parse_field(field: str) -> float | None:
    """The float in ``field``, or None when it is not a number.

    ``float`` also accepts digit separators ("1_000"), which no CSV writer produces; a field
    like that is far more likely a typo than a value, so it is refused.
    """
    if "_" in field:
        return None
    try:
        return float(field)
    except ValueError:
        return None


def _parse_fast(raw: bytes) -> np.ndarray | None:
    """The file's data lines parsed at once by the engine, or None when anything is off (a
    header, a blank line, a bad field, a field count, bytes that are not ASCII): the careful
    parse then finds and names it."""
    from adr import _core

    start = len(codecs.BOM_UTF8) if raw.startswith(codecs.BOM_UTF8) else 0
    end = raw.find(b"\n", start)
    fields = _FIELDS.get(raw[start:end].strip()) if end >= 0 else None
    return None if fields is None else _core.parse_csv_rows(raw, end + 1, fields)


def read_recording(path: PathLike) -> tuple[np.ndarray, np.ndarray]:
    """Read a recording written by :func:`write_recording` (or by hand).

    Args:
        path: the CSV file.

    Returns:
        ``(xyz, t)``: ``xyz`` is a float64 array of shape (n, 3) for a ``t,x,y,z`` file or
        (n, 2) for a ``t,x,y`` file, ``t`` is float64 of shape (n,). A file holding only the
        header gives n = 0.

    Raises:
        ValueError: the file is empty, the header is not ``t,x,y,z`` or ``t,x,y``, a line has the
            wrong number of fields (a short last line is reported as a truncated file), a field
            is not a number, or a blank line is followed by more data. The message starts with
            the file name and the 1-based line number.
        OSError: the file cannot be opened or read.

    Values are not range-checked and ``nan``/``inf`` are accepted as numbers; the engine
    validates them.
    """
    name = os.fspath(path)
    raw = read_bytes(name)
    fast = _parse_fast(raw)
    if fast is not None:
        return fast[:, 1:].copy(), fast[:, 0].copy()

    # The careful parse, line by line: it finds and names the first problem.
    # utf-8-sig: spreadsheet programs often save CSV with a byte-order mark.
    text = decode(name, raw, encoding="utf-8-sig")
    if not text.strip():
        raise ValueError(
            f"{name}: the file is empty (expected a header line {HEADER_3D!r} or {HEADER_2D!r})"
        )

    lines = text.split("\n")
    # A final newline is normal; keep track of whether the last data line had one, because a
    # short last line without it is the signature of a write that was cut off.
    ends_with_newline = text.endswith("\n")
    if ends_with_newline:
        lines.pop()

    header = lines[0].strip()
    if header == HEADER_3D:
        n_fields = 4
    elif header == HEADER_2D:
        n_fields = 3
    else:
        raise ValueError(
            f"{name}: line 1: bad header {lines[0]!r}; expected exactly {HEADER_3D!r} "
            f"or {HEADER_2D!r}"
        )

    # Trailing blank lines are harmless (editors add them); a blank line with data after it is
    # not, since it means a sample is missing from the middle.
    last = len(lines)
    while last > 1 and not lines[last - 1].strip():
        last -= 1

    values = np.empty((last - 1, n_fields), dtype=np.float64)
    for i in range(1, last):
        lineno = i + 1
        line = lines[i]
        is_last = i == last - 1
        if not line.strip():
            raise ValueError(
                f"{name}: line {lineno}: empty line in the middle of the data; expected "
                f"{n_fields} fields ({header})"
            )
        fields = line.split(",")
        if len(fields) != n_fields:
            msg = (
                f"{name}: line {lineno}: {len(fields)} field{'s' if len(fields) != 1 else ''}, "
                f"expected {n_fields} ({header})"
            )
            if is_last and len(fields) < n_fields:
                msg += "; the last line is incomplete, the file looks truncated"
            raise ValueError(msg)
        for j, field in enumerate(fields):
            v = _parse_field(field)
            if v is None:
                msg = (
                    f"{name}: line {lineno}: field {j + 1} ({header.split(',')[j]}) is not a "
                    f"number: {field!r}"
                )
                if is_last and not ends_with_newline:
                    msg += "; the last line has no line ending, the file may be truncated"
                raise ValueError(msg)
            values[i - 1, j] = v

    return values[:, 1:].copy(), values[:, 0].copy()


def write_recording(path: PathLike, xyz: np.ndarray, t: np.ndarray) -> None:
    """Write a recording so that the file is either whole or absent.

    Args:
        path: destination CSV file; replaced if it exists (its permission bits are kept).
        xyz: samples, shape (n, 3) for x, y, z or (n, 2) for a 2-axis interface.
        t: times in seconds, shape (n,).

    Raises:
        ValueError: the shapes are not (n, 3) or (n, 2) and (n,).
        OSError: the folder cannot be written.

    Floats are written in their shortest round-trip form, so :func:`read_recording` gives
    back exactly the same values. Values are not range-checked.
    """
    xyz = np.asarray(xyz, dtype=np.float64)
    t = np.asarray(t, dtype=np.float64)
    if xyz.ndim != 2 or xyz.shape[1] not in (2, 3):
        raise ValueError(f"xyz must have shape (n, 3) or (n, 2), got {xyz.shape}")
    if t.shape != (xyz.shape[0],):
        raise ValueError(f"t must have shape ({xyz.shape[0]},) to match xyz, got {t.shape}")

    header = HEADER_3D if xyz.shape[1] == 3 else HEADER_2D
    rows = np.column_stack([t, xyz]).tolist()
    # repr(float) is the shortest string that parses back to the same double.
    body = "".join(",".join(map(repr, row)) + "\n" for row in rows)

    with atomic_open(path, "w", encoding="utf-8", newline="") as f:
        f.write(header + "\n")
        f.write(body)


def sidecar_path(path: PathLike) -> str:
    """The sidecar of a recording: the same name with ``.json`` for its extension."""
    return os.fspath(Path(os.fspath(path)).with_suffix(".json"))


def write_sidecar(path: PathLike, meta: dict[str, Any]) -> None:
    """Writes a recording's metadata (plain JSON values) whole or not at all.

    Args:
        path: the sidecar file (see :func:`sidecar_path`).
        meta: device, axes, rate, centre, date and whatever else describes the recording;
            ``format`` is added.
    """
    body = {"format": SIDECAR_FORMAT, **meta}
    text = json.dumps(body, indent=1, allow_nan=False) + "\n"
    with atomic_open(path, "w", encoding="utf-8") as f:
        f.write(text)


def read_sidecar(path: PathLike) -> dict[str, Any]:
    """Reads a sidecar written by :func:`write_sidecar`.

    Raises:
        ValueError: not JSON (with the line), or not a recording's sidecar.
        OSError: the file cannot be read.
    """
    name = os.fspath(path)
    text = read_text(name)
    try:
        meta = json.loads(text)
    except json.JSONDecodeError as e:
        raise ValueError(f"{name}: line {e.lineno}: not valid JSON ({e.msg})") from None
    if not isinstance(meta, dict) or meta.get("format") != SIDECAR_FORMAT:
        raise ValueError(f"{name}: not a recording's sidecar (no format {SIDECAR_FORMAT!r})")
    return meta


def now_iso() -> str:
    """The local date and time, ISO 8601 to the second with its UTC offset (for file dates)."""
    return _dt.datetime.now(_dt.UTC).astimezone().isoformat(timespec="seconds")
