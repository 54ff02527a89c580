"""What adr itself recorded, read back as samples: recordings, task tick logs, study folders.

Three kinds of input give the raw samples ``(xyz, t)`` that a map is built from:

- a **recording** (``t,x,y,z`` CSV, see :mod:`adr.recording`), with the JSON sidecar
  ``adr record`` writes beside it when there is one (device, axes, rate, centre, date);
- a task's **ticks.csv** (see :mod:`adr.task.logs`): the baseline phase's raw samples, laid
  end to end exactly as the task does before it builds its own map;
- a task's **study folder**: its ticks.csv, dated by its ``session.json``.

Every reader names the file and the line of a problem; this module only decides which reader
a path needs and says, in :meth:`Recorded.describe`, which one it used.
"""

from __future__ import annotations

import os
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import NDArray

from adr.files import open_regular
from adr.recording import read_recording, read_sidecar, sidecar_path

__all__ = ["Recorded", "is_ticks_file", "read_samples"]

TICKS_FILE = "ticks.csv"
SESSION_FILE = "session.json"


@dataclass(frozen=True)
class Recorded:
    """Samples read back from something adr wrote.

    Attributes:
        path: what was given (a file or a study folder).
        kind: ``"recording"``, ``"ticks"`` or ``"study"``.
        source: the file the samples came from.
        xyz, t: the samples, (n, 3) or (n, 2) and (n,).
        date: when it was recorded (ISO 8601), from the sidecar or session.json; None if
            the input does not say.
        meta: the sidecar or session.json contents ({} when there is none).
    """

    path: str
    kind: str
    source: str
    xyz: NDArray[np.float64]
    t: NDArray[np.float64]
    date: str | None = None
    meta: dict[str, Any] = field(default_factory=dict)

    def describe(self) -> str:
        """One line saying what was read, e.g. for ``adr build``'s report."""
        n = len(self.t)
        if self.kind == "recording":
            extra = f", {self.meta['device']}" if self.meta.get("device") else ""
            return f"{self.source} (recording, {n} samples{extra})"
        what = "study folder " + self.path + ": " if self.kind == "study" else ""
        return f"{what}{self.source} (baseline phase of the task's ticks, {n} samples)"


def is_ticks_file(path: str | os.PathLike[str]) -> bool:
    """Whether a CSV file starts with the task's tick-log header (not a recording's)."""
    with open_regular(path) as f:  # a FIFO or a device is refused, not waited on
        first = f.readline(4096).decode("utf-8-sig", errors="replace")
    return first.startswith("participant,")


def _read_ticks(path: str) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    # The task's readers; imported here so a recording does not load the task package.
    from adr.task.logs import read_ticks
    from adr.task.session import baseline_samples

    xyz, t = baseline_samples(read_ticks(path))
    if len(t) == 0:
        raise ValueError(f"{path}: no baseline ticks with a sample; run the task's baseline first")
    return xyz, t


def read_samples(path: str | os.PathLike[str]) -> Recorded:
    """Reads a recording, a task's ticks.csv or a study folder.

    Raises:
        ValueError: a damaged file (named, with the line), a folder without ticks.csv, or
            ticks without a baseline phase.
        OSError: the path cannot be read.
    """
    p = os.fspath(path)
    if os.path.isdir(p):
        ticks = os.path.join(p, TICKS_FILE)
        if not os.path.isfile(ticks):
            raise ValueError(
                f"{p}: not a study folder (no {TICKS_FILE}); give a recording, a ticks.csv "
                "or the folder `adr task` wrote"
            )
        xyz, t = _read_ticks(ticks)
        meta = _session(p)
        return Recorded(p, "study", ticks, xyz, t, _str(meta.get("started")), meta)
    if is_ticks_file(p):
        xyz, t = _read_ticks(p)
        meta = _session(os.path.dirname(p) or ".")
        return Recorded(p, "ticks", p, xyz, t, _str(meta.get("started")), meta)
    xyz, t = read_recording(p)
    side = sidecar_path(p)
    meta = read_sidecar(side) if os.path.exists(side) else {}
    return Recorded(p, "recording", p, xyz, t, _str(meta.get("date")), meta)


def _session(folder: str) -> dict[str, Any]:
    """The study folder's session.json, or {} when there is none."""
    from adr.task.logs import read_json

    path = os.path.join(folder, SESSION_FILE)
    if not os.path.exists(path):
        return {}
    record = read_json(path)
    if not isinstance(record, dict):
        raise ValueError(f"{path}: not a session file (expected a JSON object)")
    return record


def _str(v: Any) -> str | None:
    return v if isinstance(v, str) else None
