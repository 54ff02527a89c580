"""Map files: .npz without pickle, a format tag, a version and a checksum.

A file holds the map's parts (per-bin hulls, twist reach, options, profile) and, for other
tools, its tables. Loading rebuilds the map from the parts and checks the stored tables match,
so a file can never smuggle in values the map would not compute.
"""

from __future__ import annotations

import hashlib
import io
import json
import os
from os import PathLike
from typing import TYPE_CHECKING, Any

import numpy as np

from adr.atomic import atomic_open

if TYPE_CHECKING:
    from adr.remap import RemapSet

FORMAT = "adr-map"
VERSION = 1


def _checksum(arrays: dict[str, np.ndarray]) -> str:
    h = hashlib.sha256()
    for key in sorted(arrays):
        a = np.ascontiguousarray(arrays[key])
        h.update(key.encode())
        h.update(str(a.dtype).encode())
        h.update(repr(a.shape).encode())
        h.update(a.tobytes())
    return h.hexdigest()


def _contents(remap: RemapSet) -> dict[str, np.ndarray]:
    parts = remap.parts()
    arrays: dict[str, np.ndarray] = {
        "format": np.array(FORMAT),
        "version": np.array(VERSION, dtype=np.int64),
        "options": np.array(json.dumps(parts["options"], sort_keys=True)),
        "profile": np.array(json.dumps(parts["profile"], sort_keys=True)),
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


def save_map(remap: RemapSet, path: str | PathLike[str]) -> None:
    """Writes `remap` to `path` whole or not at all (temporary file, then rename)."""
    arrays = _contents(remap)
    arrays["checksum"] = np.array(_checksum(arrays))
    with atomic_open(path, "wb") as f:
        np.savez(f, **arrays)


def _read(path: str) -> dict[str, np.ndarray]:
    try:
        with open(path, "rb") as f:
            raw = f.read()
        with np.load(io.BytesIO(raw), allow_pickle=False) as z:
            return {k: z[k] for k in z.files}
    except FileNotFoundError:
        raise
    except Exception as e:  # a damaged zip or .npy can raise almost any error type
        raise ValueError(f"{path}: not a readable adr map file ({type(e).__name__}: {e})") from None


def load_map(path: str | PathLike[str]) -> RemapSet:
    """Reads a map file; any damage or foreign content is a ValueError naming the file."""
    from adr.remap import RemapSet

    p = os.fspath(path)
    arrays = _read(p)

    def field(key: str) -> np.ndarray:
        if key not in arrays:
            raise ValueError(f"{p}: not an adr map file (no {key!r} entry)")
        return arrays[key]

    if str(field("format")) != FORMAT:
        raise ValueError(f"{p}: not an adr map file (format {str(field('format'))!r})")
    version = field("version").tolist()  # any shape or type: compared, never converted
    if version != VERSION:
        raise ValueError(f"{p}: map file version {version}; this adr reads version {VERSION}")
    stored = str(field("checksum"))
    body = {k: v for k, v in arrays.items() if k != "checksum"}
    if _checksum(body) != stored:
        raise ValueError(f"{p}: checksum mismatch: the file was altered or damaged")
    try:
        n_bins = int(field("n_bins"))
        parts: dict[str, Any] = {
            "bin_hulls": [field(f"hull_{b}") for b in range(n_bins)],
            "z_reach": tuple(float(v) for v in field("z_reach")),
            "two_axis": bool(field("two_axis")),
            "options": json.loads(str(field("options"))),
            "profile": json.loads(str(field("profile"))),
        }
        remap = RemapSet.from_parts(parts)
    except (TypeError, KeyError, json.JSONDecodeError) as e:
        raise ValueError(f"{p}: malformed map file ({type(e).__name__}: {e})") from None
    except ValueError as e:
        raise ValueError(f"{p}: malformed map file ({e})") from None
    if not np.array_equal(remap.table, field("table")):
        raise ValueError(f"{p}: the stored tables do not match the map's hulls")
    return remap
