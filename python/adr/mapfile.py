"""Map files: .npz without pickle, a format tag, a version, a checksum and an optional signature.

A file holds the map's parts (per-bin hulls, twist reach, options, profile) and, for other
tools, its tables. Loading is defensive from the first byte:

- only a regular file is opened (never a FIFO or a device), and no larger than
  :data:`MAX_FILE_BYTES`;
- the zip's directory is checked before anything is read: only the entries of the format,
  each once, stored uncompressed (as :func:`save_map` writes them), so no entry can expand
  beyond the bytes on disk;
- each entry's declared dtype and shape are checked against the format before its data is
  read, and every read is capped at the declared size;
- the SHA-256 checksum, then the keyed signature when a key is in effect, then every field
  (hulls convex, counter-clockwise, around the origin; the profile's counts and speed bound;
  the options) are checked, the tables are rebuilt from the parts and compared with the stored
  ones within :data:`TABLE_TOLERANCE`.

The checksum detects damage and careless edits; it is no protection against a deliberate
forgery (anyone can recompute it). A map saved with a key (HMAC-SHA256, see
:func:`resolve_key`) loads only with that key, so without the key a forged map is refused.
"""

from __future__ import annotations

import hashlib
import hmac
import json
import math
import os
import re
import zipfile
from collections.abc import Callable
from os import PathLike
from typing import TYPE_CHECKING, Any

import numpy as np

from adr.atomic import atomic_open
from adr.files import open_regular, read_bytes

if TYPE_CHECKING:
    from adr.remap import RemapSet

__all__ = [
    "KEY_ENV",
    "KEY_FILE_ENV",
    "MAX_FILE_BYTES",
    "TABLE_TOLERANCE",
    "load_map",
    "map_checksum",
    "read_map",
    "resolve_key",
    "save_map",
    "validate_parts",
]

FORMAT = "adr-map"
VERSION = 1
#: Environment variable holding the signing key itself (text).
KEY_ENV = "ADR_MAP_KEY"
#: Environment variable naming a file whose content is the signing key.
KEY_FILE_ENV = "ADR_MAP_KEY_FILE"
#: Largest map file read: the largest tables (2**24 cells) are 256 MiB; the rest is small.
MAX_FILE_BYTES = 1 << 30
#: Recomputed and stored tables may differ by this much (absolute, in units of U): tables
#: depend on libm's ``hypot`` and ``pow``, which differ between machines by a rounding step.
TABLE_TOLERANCE = 1e-9
_MAX_TABLE_CELLS = 1 << 24
_MAX_Z_BINS = 256
_MAX_KEY_BYTES = 4096
_MAX_SMALL_BYTES = 4096  # format, version, checksum, signature, n_bins, two_axis, z_reach
_MAX_OPTIONS_BYTES = 1 << 16
_MAX_JSON_DEPTH = 32
_FIXED = ("format", "version", "options", "profile", "z_reach", "two_axis", "n_bins", "table")
_HULL = re.compile(r"hull_(0|[1-9][0-9]{0,2})")
_GEOMETRY_TOL = 1e-12


# ---------------------------------------------------------------------------- the contents


def _digest(arrays: dict[str, np.ndarray], h: Any) -> None:
    for key in sorted(arrays):
        a = np.ascontiguousarray(arrays[key])
        h.update(key.encode())
        h.update(str(a.dtype).encode())
        h.update(repr(a.shape).encode())
        h.update(a.tobytes())


def _checksum(arrays: dict[str, np.ndarray]) -> str:
    h = hashlib.sha256()
    _digest(arrays, h)
    return h.hexdigest()


def _signature(arrays: dict[str, np.ndarray], key: bytes) -> str:
    h = hmac.new(key, b"adr-map-signature-1\n", hashlib.sha256)
    _digest(arrays, h)
    return h.hexdigest()


def _contents(remap: RemapSet) -> dict[str, np.ndarray]:
    parts = remap.parts()
    arrays: dict[str, np.ndarray] = {
        "format": np.array(FORMAT),
        "version": np.array(VERSION, dtype=np.int64),
        "options": np.array(json.dumps(parts["options"], sort_keys=True, allow_nan=False)),
        "profile": np.array(json.dumps(parts["profile"], sort_keys=True, allow_nan=False)),
        "z_reach": np.array(parts["z_reach"], dtype=np.float64),
        "two_axis": np.array(parts["two_axis"]),
        "n_bins": np.array(len(parts["bin_hulls"]), dtype=np.int64),
        "table": np.asarray(remap.table),
    }
    for b, hull in enumerate(parts["bin_hulls"]):
        arrays[f"hull_{b}"] = np.asarray(hull, dtype=np.float64)
    return arrays


def map_checksum(remap: RemapSet) -> str:
    """SHA-256 of a map's contents: the same map gives the same checksum, whatever the file."""
    return _checksum(_contents(remap))


def resolve_key(key: bytes | str | None = None) -> bytes | None:
    """The signing key in effect: ``key`` if given, else from the environment, else None.

    The environment is read as: :data:`KEY_FILE_ENV` names a file holding the key (surrounding
    whitespace is dropped), or :data:`KEY_ENV` holds the key as text. A key is never empty.
    """
    if key is None:
        path = os.environ.get(KEY_FILE_ENV)
        if path:
            key = read_bytes(path, _MAX_KEY_BYTES).strip()
            if not key:
                raise ValueError(f"{path}: the key file ({KEY_FILE_ENV}) is empty")
        else:
            key = os.environ.get(KEY_ENV) or None
    if isinstance(key, str):
        key = key.encode("utf-8")
    if key is not None and not key:
        raise ValueError("the map key is empty")
    return key


def save_map(remap: RemapSet, path: str | PathLike[str], *, key: bytes | str | None = None) -> None:
    """Writes `remap` to `path` whole or not at all (temporary file, then rename).

    With a key (given, or from the environment: :func:`resolve_key`) the file is signed and
    loads only with the same key.
    """
    arrays = _contents(remap)
    arrays["checksum"] = np.array(_checksum(arrays))
    secret = resolve_key(key)
    if secret is not None:
        body = {k: v for k, v in arrays.items() if k != "checksum"}
        arrays["signature"] = np.array(_signature(body, secret))
    with atomic_open(path, "wb") as f:
        np.savez(f, **arrays)  # type: ignore[arg-type]  # the stub reads **kwds as allow_pickle


# ---------------------------------------------------------------------------- reading


def _entries(p: str, z: zipfile.ZipFile, size: int) -> dict[str, zipfile.ZipInfo]:
    """The zip's entries by name, checked against the format before any is read."""
    infos = z.infolist()
    if len(infos) > len(_FIXED) + 2 + _MAX_Z_BINS:
        raise ValueError(f"{p}: not an adr map file ({len(infos)} entries)")
    out: dict[str, zipfile.ZipInfo] = {}
    total = 0
    for info in infos:
        name = info.filename
        key = name[:-4] if name.endswith(".npy") else None
        if key is None or not (
            key in _FIXED or key in ("checksum", "signature") or _HULL.fullmatch(key)
        ):
            raise ValueError(f"{p}: not an adr map file (unexpected entry {name!r})")
        if key in out:
            raise ValueError(f"{p}: not an adr map file (entry {name!r} appears twice)")
        if info.compress_type != zipfile.ZIP_STORED or info.flag_bits & 0x1:
            raise ValueError(
                f"{p}: entry {name!r} is compressed or encrypted; adr map files store their "
                "entries as they are, so this file was not written by adr"
            )
        if info.file_size != info.compress_size:
            raise ValueError(f"{p}: entry {name!r} declares two different sizes; damaged file")
        total += info.file_size
        out[key] = info
    if total > size:
        raise ValueError(f"{p}: its entries declare more bytes than the file holds; damaged file")
    return out


def _member(
    p: str,
    z: zipfile.ZipFile,
    info: zipfile.ZipInfo,
    check: Callable[[tuple[int, ...], np.dtype[Any]], str | None],
) -> np.ndarray:
    """One .npy entry: its header is checked by `check` (None = fine) before the data is read."""
    name = info.filename
    with z.open(info) as f:
        try:
            major, minor = np.lib.format.read_magic(f)
            read_header = (
                np.lib.format.read_array_header_1_0
                if (major, minor) == (1, 0)
                else np.lib.format.read_array_header_2_0
            )
            shape, fortran, dtype = read_header(f)
        except ValueError as e:
            raise ValueError(f"{p}: entry {name!r} is not a NumPy array ({e})") from None
        if dtype.hasobject:
            raise ValueError(f"{p}: entry {name!r} holds Python objects; map files never do")
        why = check(shape, dtype)
        if why is not None:
            raise ValueError(f"{p}: entry {name!r}: {why}")
        nbytes = math.prod(shape) * dtype.itemsize
        if f.tell() + nbytes != info.file_size:
            raise ValueError(
                f"{p}: entry {name!r} declares shape {shape} but holds "
                f"{info.file_size - f.tell()} bytes of data; damaged file"
            )
        data = f.read(nbytes + 1)  # capped: at most one byte past the declared size
    if len(data) != nbytes:
        raise ValueError(f"{p}: entry {name!r} is cut short; damaged file")
    arr = np.frombuffer(data, dtype=dtype).reshape(shape, order="F" if fortran else "C")
    return arr.copy()


def _text(limit: int) -> Callable[[tuple[int, ...], np.dtype[Any]], str | None]:
    def check(shape: tuple[int, ...], dtype: np.dtype[Any]) -> str | None:
        if dtype.kind != "U" or shape != ():
            return f"expected a text scalar, got {dtype} of shape {shape}"
        if dtype.itemsize > limit:
            return f"{dtype.itemsize // 4} characters, more than the format allows"
        return None

    return check


def _small(shape: tuple[int, ...], dtype: np.dtype[Any]) -> str | None:
    if math.prod(shape) * dtype.itemsize > _MAX_SMALL_BYTES:
        return f"{dtype} of shape {shape} is larger than the format allows"
    return None


def _points(shape: tuple[int, ...], dtype: np.dtype[Any]) -> str | None:
    if dtype != np.float64 or len(shape) != 2 or shape[1] != 2:
        return f"expected (k, 2) float64 vertices, got {dtype} of shape {shape}"
    return None


def _read(p: str) -> dict[str, np.ndarray]:
    with open_regular(p, MAX_FILE_BYTES) as f:
        size = os.fstat(f.fileno()).st_size
        try:
            with zipfile.ZipFile(f) as z:
                return _read_entries(p, z, size)
        except (zipfile.BadZipFile, zipfile.LargeZipFile, EOFError, OSError) as e:
            raise ValueError(
                f"{p}: not a readable adr map file ({type(e).__name__}: {e})"
            ) from None
        except (KeyError, IndexError, UnicodeDecodeError, NotImplementedError) as e:
            raise ValueError(f"{p}: damaged zip ({type(e).__name__}: {e})") from None


def _read_entries(p: str, z: zipfile.ZipFile, size: int) -> dict[str, np.ndarray]:
    infos = _entries(p, z, size)

    def get(key: str, check: Callable[[tuple[int, ...], np.dtype[Any]], str | None]) -> Any:
        if key not in infos:
            raise ValueError(f"{p}: not an adr map file (no {key!r} entry)")
        return _member(p, z, infos[key], check)

    arrays: dict[str, np.ndarray] = {}
    arrays["format"] = get("format", _text(4 * 64))
    if str(arrays["format"]) != FORMAT:
        raise ValueError(f"{p}: not an adr map file (format {str(arrays['format'])!r})")
    arrays["version"] = get("version", _small)
    version = arrays["version"].tolist()  # any shape or type: compared, never converted
    if version != VERSION:
        raise ValueError(f"{p}: map file version {version}; this adr reads version {VERSION}")
    for key in ("checksum", "signature"):
        if key in infos:
            arrays[key] = get(key, _text(4 * 64))
    arrays["options"] = get("options", _text(4 * _MAX_OPTIONS_BYTES))
    arrays["profile"] = get("profile", _text(4 * MAX_FILE_BYTES))
    arrays["z_reach"] = get("z_reach", _small)
    arrays["two_axis"] = get("two_axis", _small)
    arrays["n_bins"] = get("n_bins", _small)
    n_bins = _count(p, arrays["n_bins"])
    options = strict_json(str(arrays["options"]), f"{p}: options")
    resolution = options.get("resolution") if isinstance(options, dict) else None
    for b in range(n_bins):
        arrays[f"hull_{b}"] = get(f"hull_{b}", _points)
    extra = sorted(k for k in infos if k not in arrays and k != "table")
    if extra:
        raise ValueError(f"{p}: not an adr map file (unexpected entry {extra[0]!r})")

    def table(shape: tuple[int, ...], dtype: np.dtype[Any]) -> str | None:
        if dtype != np.float64 or len(shape) != 4 or shape[3] != 2:
            return f"expected (bins, m, m, 2) float64 tables, got {dtype} of shape {shape}"
        if shape != (n_bins, resolution, resolution, 2):
            return f"shape {shape} does not fit {n_bins} bins at resolution {resolution!r}"
        if math.prod(shape[:3]) > _MAX_TABLE_CELLS:
            return f"shape {shape} is larger than the format allows"
        return None

    arrays["table"] = get("table", table)
    return arrays


def _count(p: str, a: np.ndarray) -> int:
    if a.shape != () or a.dtype.kind not in "iu" or not 1 <= int(a) <= _MAX_Z_BINS:
        raise ValueError(f"{p}: n_bins must be a whole number in 1..{_MAX_Z_BINS}, got {a!r}")
    return int(a)


def strict_json(text: str, what: str) -> Any:
    """JSON with finite numbers only and at most a few levels of nesting, else ValueError."""
    depth = 0
    deepest = 0
    in_string = escaped = False
    for ch in text:  # nesting, counted outside strings, before the parser recurses
        if in_string:
            if escaped:
                escaped = False
            elif ch == "\\":
                escaped = True
            elif ch == '"':
                in_string = False
        elif ch == '"':
            in_string = True
        elif ch in "[{":
            depth += 1
            deepest = max(deepest, depth)
            if deepest > _MAX_JSON_DEPTH:
                raise ValueError(f"{what}: JSON nested more than {_MAX_JSON_DEPTH} levels deep")
        elif ch in "]}":
            depth -= 1

    def constant(name: str) -> Any:
        raise ValueError(f"{what}: {name} is not a number a map may hold")

    def number(s: str) -> float:
        v = float(s)
        if not math.isfinite(v):
            raise ValueError(f"{what}: {s} is out of range")
        return v

    try:
        return json.loads(text, parse_constant=constant, parse_float=number)
    except json.JSONDecodeError as e:
        raise ValueError(f"{what}: not valid JSON ({e})") from None
    except RecursionError:
        raise ValueError(f"{what}: JSON nested too deeply") from None


# ---------------------------------------------------------------------------- validation


def _polygon_problem(h: np.ndarray, convex: bool) -> str | None:
    """Why `h` is not a counter-clockwise polygon around the origin (convex if asked), or None."""
    if h.ndim != 2 or h.shape[1] != 2 or len(h) < 3:
        return f"expected at least 3 (x, y) vertices, got shape {h.shape}"
    if not np.isfinite(h).all():
        return "has a non-finite vertex"
    if np.abs(h).max() > 1.0 + 1e-9:
        return "has a vertex outside [-1, 1]^2"
    e = np.roll(h, -1, axis=0) - h
    area2 = float(np.sum(h[:, 0] * np.roll(h[:, 1], -1) - np.roll(h[:, 0], -1) * h[:, 1]))
    if not area2 > 0.0:
        return "is not counter-clockwise (its signed area is not positive)"
    if convex:
        nxt = np.roll(e, -1, axis=0)
        cross = e[:, 0] * nxt[:, 1] - e[:, 1] * nxt[:, 0]
        turning = np.arctan2(cross, np.sum(e * nxt, axis=1)).sum()
        if (cross < -_GEOMETRY_TOL).any() or abs(turning - 2 * math.pi) > 1e-6:
            return "is not convex"
    # The origin: on an edge, or inside (crossing number of a ray along +x).
    a, b = h, np.roll(h, -1, axis=0)
    length = np.hypot(e[:, 0], e[:, 1])
    dist = np.abs(a[:, 0] * b[:, 1] - a[:, 1] * b[:, 0]) / np.where(length > 0, length, 1.0)
    along = -(a[:, 0] * e[:, 0] + a[:, 1] * e[:, 1])
    on_edge = (dist <= _GEOMETRY_TOL) & (along >= -_GEOMETRY_TOL) & (along <= length**2)
    straddle = (a[:, 1] > 0) != (b[:, 1] > 0)
    with np.errstate(divide="ignore", invalid="ignore"):
        x_cross = a[:, 0] - a[:, 1] * e[:, 0] / e[:, 1]
    inside = int(np.sum(straddle & (x_cross > 0))) % 2 == 1
    if not (inside or on_edge.any()):
        return "does not contain the origin"
    return None


def check_polygon(h: np.ndarray, what: str, *, convex: bool) -> None:
    """Raises ValueError unless `h` is a CCW polygon in U around the origin (convex if asked)."""
    why = _polygon_problem(np.asarray(h, dtype=np.float64), convex)
    if why is not None:
        raise ValueError(f"{what} {why}")


def validate_parts(parts: dict[str, Any]) -> None:
    """Checks a map's parts (as :meth:`RemapSet.parts` gives them) beyond what the engine does.

    Every bin hull is a counter-clockwise polygon in U containing the origin, and convex for
    the hull reach models. The options and twist reach are checked by the engine, the profile
    by :meth:`BiasProfile.from_dict`.
    """
    options = parts["options"]
    if not isinstance(options, dict):
        raise ValueError(f"options must be a dict, got {type(options).__name__}")
    convex = options.get("reach", "hull") != "star"
    hulls = parts["bin_hulls"]
    if not isinstance(hulls, list | tuple) or not 1 <= len(hulls) <= _MAX_Z_BINS:
        raise ValueError(f"expected 1..{_MAX_Z_BINS} bin hulls")
    for b, h in enumerate(hulls):
        check_polygon(np.asarray(h, dtype=np.float64), f"bin hull {b}", convex=convex)


def read_map(path: str | PathLike[str], *, key: bytes | str | None = None) -> tuple[RemapSet, str]:
    """Reads a map file and returns it with the checksum stored in the file.

    Any damage or foreign content is a ValueError naming the file (see the module's text for
    what is checked, in which order); a path that is not a regular file is refused before it
    is opened.
    """
    from adr.remap import RemapSet

    p = os.fspath(path)
    arrays = _read(p)
    if "checksum" not in arrays:
        raise ValueError(f"{p}: not an adr map file (no 'checksum' entry)")
    stored = str(arrays["checksum"])
    body = {k: v for k, v in arrays.items() if k not in ("checksum", "signature")}
    if _checksum(body) != stored:
        raise ValueError(f"{p}: checksum mismatch: the file was altered or damaged")
    secret = resolve_key(key)
    if secret is not None:
        if "signature" not in arrays:
            raise ValueError(
                f"{p}: the map is not signed, but a map key is in effect; only maps saved with "
                "that key load (unset the key to load unsigned maps)"
            )
        if not hmac.compare_digest(str(arrays["signature"]), _signature(body, secret)):
            raise ValueError(f"{p}: signature mismatch: the map was not saved with this key")
    elif "signature" in arrays:
        raise ValueError(
            f"{p}: the map is signed; give its key ({KEY_ENV} or {KEY_FILE_ENV}) to load it"
        )
    try:
        parts: dict[str, Any] = {
            "bin_hulls": [arrays[f"hull_{b}"] for b in range(int(arrays["n_bins"]))],
            "z_reach": tuple(float(v) for v in arrays["z_reach"]),
            "two_axis": _flag(arrays["two_axis"]),
            "options": strict_json(str(arrays["options"]), "options"),
            "profile": strict_json(str(arrays["profile"]), "profile"),
        }
        remap = RemapSet.from_parts(parts)
    except (TypeError, KeyError, OverflowError, ValueError) as e:
        raise ValueError(f"{p}: malformed map file ({e})") from None
    stored_table = arrays["table"]
    if remap.table.shape != stored_table.shape or not (
        np.abs(remap.table - stored_table).max(initial=0.0) <= TABLE_TOLERANCE
    ):
        raise ValueError(
            f"{p}: the stored tables do not match the map's hulls (beyond {TABLE_TOLERANCE})"
        )
    return remap, stored


def _flag(a: np.ndarray) -> bool:
    if a.shape != () or a.dtype != np.bool_:
        raise ValueError(f"two_axis must be true or false, got {a!r}")
    return bool(a)


def load_map(path: str | PathLike[str], *, key: bytes | str | None = None) -> RemapSet:
    """Reads a map file; any damage or foreign content is a ValueError naming the file."""
    return read_map(path, key=key)[0]
