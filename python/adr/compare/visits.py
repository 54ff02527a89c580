"""The inputs of `adr compare`: one visit each, with its date, profile and (if any) samples.

A visit is read from a map (``map.npz``, or the folder ``adr build`` wrote), a profile
(``profile.json``), a recording (with its sidecar), a task's ``ticks.csv`` or study folder.
Maps and profiles hold no samples; when ``adr build`` recorded where its samples came from
(``build.json`` beside the map) and that file is still there, its samples are used for the
uncertainty. Visits are ordered by the date they record (the sidecar's, the session's, or the
build's); an input with no date of its own is dated by its file's modification time, and the
report says so.
"""

from __future__ import annotations

import datetime as _dt
import json
import os
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import NDArray

from adr.profile import BiasProfile, bias_profile
from adr.recorded import read_samples

__all__ = ["BUILD_FILE", "PROFILE_OPTIONS", "Visit", "option_differences", "read_visit"]

#: What ``adr build`` writes beside a map: where the samples came from and their date.
BUILD_FILE = "build.json"
#: The build options that change the profile (the others only change the map's tables).
PROFILE_OPTIONS = (
    "gate",
    "z_bins",
    "deadzone",
    "omit_unstable",
    "f_rate",
    "window",
    "f_omit",
    "turn_deg",
    "min_step",
    "sample_rate",
    "min_bin_samples",
)


@dataclass(frozen=True)
class Visit:
    """One input of a comparison.

    Attributes:
        path: as given; ``label`` a short name for tables and plots.
        kind: "map", "profile", "recording", "ticks" or "study".
        date: ISO date-time; ``date_source`` where it came from.
        profile: the bias profile compared.
        options: the build options behind the profile (a map's own; for samples, those used).
        xyz, t: the samples, when there are any (for the bootstrap).
        notes: what the reader found worth saying (e.g. a date taken from the file time).
    """

    path: str
    label: str
    kind: str
    date: str
    date_source: str
    profile: BiasProfile
    options: dict[str, Any]
    xyz: NDArray[np.float64] | None = None
    t: NDArray[np.float64] | None = None
    notes: tuple[str, ...] = field(default_factory=tuple)


def _file_date(path: str) -> str:
    ts = os.path.getmtime(path)
    return _dt.datetime.fromtimestamp(ts, _dt.UTC).astimezone().isoformat(timespec="seconds")


def _label(path: str) -> str:
    """The path as given, tidied (two visits are often files of the same name)."""
    return os.path.normpath(path)


def _build_record(folder: str) -> dict[str, Any]:
    path = os.path.join(folder, BUILD_FILE)
    if not os.path.exists(path):
        return {}
    try:
        with open(path, encoding="utf-8") as f:
            record = json.load(f)
    except json.JSONDecodeError as e:
        raise ValueError(f"{path}: line {e.lineno}: not valid JSON ({e.msg})") from None
    return record if isinstance(record, dict) else {}


def _profile_options(options: dict[str, Any]) -> dict[str, Any]:
    return {k: options[k] for k in PROFILE_OPTIONS if k in options}


def _from_map_or_profile(
    path: str, kind: str, profile: BiasProfile, options: dict[str, Any]
) -> Visit:
    folder = os.path.dirname(path) or "."
    build = _build_record(folder)
    notes: list[str] = []
    date = build.get("date") if isinstance(build.get("date"), str) else None
    source = "build.json" if date else "file time"
    if date is None:
        date = _file_date(path)
        notes.append(f"{_label(path)} records no date: dated by its file time")
    xyz = t = None
    src = build.get("source")
    if isinstance(src, str):
        if os.path.exists(src):
            rec = read_samples(src)
            xyz, t = rec.xyz, rec.t
        else:
            notes.append(f"{_label(path)}: its samples ({src}) are gone, so no uncertainty")
    else:
        notes.append(f"{_label(path)} holds no samples, so its changes have no uncertainty")
    return Visit(path, _label(path), kind, date, source, profile, options, xyz, t, tuple(notes))


def read_visit(path: str | os.PathLike[str], options: dict[str, Any]) -> Visit:
    """Reads one input.

    Args:
        path: a map, profile, recording, ticks.csv, study folder or ``adr build`` folder.
        options: profile options for inputs given as samples (ignored for maps and profiles,
            which carry their own).

    Raises:
        ValueError: an unreadable or unrecognised input, named (with the line where the
            reader knows it), or samples a profile cannot be computed from.
        OSError: the path cannot be read.
    """
    import adr

    p = os.fspath(path)
    if not os.path.exists(p):
        raise ValueError(f"{p}: no such file or folder")
    if os.path.isdir(p) and not os.path.exists(os.path.join(p, "ticks.csv")):
        if os.path.exists(os.path.join(p, "map.npz")):
            p = os.path.join(p, "map.npz")
        elif os.path.exists(os.path.join(p, "profile.json")):
            p = os.path.join(p, "profile.json")
    if p.endswith(".npz"):
        remap = adr.RemapSet.load(p)
        return _from_map_or_profile(p, "map", remap.profile, remap.options)
    if p.endswith(".json"):
        from adr.task.logs import read_json

        d = read_json(p)
        if not isinstance(d, dict):
            raise ValueError(f"{p}: not a profile (expected a JSON object)")
        try:
            profile = BiasProfile.from_dict(d)
        except ValueError as e:
            raise ValueError(f"{p}: not a profile ({e})") from None
        opts = {"gate": profile.gate, "z_bins": len(profile.bin_hulls)}
        return _from_map_or_profile(p, "profile", profile, opts)
    rec = read_samples(p)
    try:
        profile = bias_profile(rec.xyz, rec.t, **options)
    except ValueError as e:
        raise ValueError(f"{rec.source}: {e}") from None
    notes: list[str] = []
    if rec.date is not None:
        date, source = rec.date, ("sidecar" if rec.kind == "recording" else "session.json")
    else:
        date, source = _file_date(rec.source), "file time"
        notes.append(f"{_label(p)} records no date: dated by its file time")
    return Visit(
        p, _label(p), rec.kind, date, source, profile, dict(options), rec.xyz, rec.t, tuple(notes)
    )


def option_differences(visits: list[Visit]) -> list[str]:
    """One sentence per build option whose value differs between the maps compared."""
    maps = [v for v in visits if v.kind == "map"]
    if len(maps) < 2:
        return []
    keys = sorted(set().union(*(m.options for m in maps)))
    out = []
    for k in keys:
        values = [m.options.get(k) for m in maps]
        if len({json.dumps(v, sort_keys=True) for v in values}) > 1:
            listed = ", ".join(f"{m.label} {v!r}" for m, v in zip(maps, values))
            effect = "changes the profile" if k in PROFILE_OPTIONS else "changes only the map"
            out.append(f"the maps were built with different {k}: {listed} ({effect})")
    return out
