"""The task's files: tick and trial CSV logs, the session file, and how they survive a crash.

``ticks.csv`` has one row per 60 Hz tick (:data:`TICK_COLUMNS`), ``trials.csv`` one row per
finished trial (:data:`TRIAL_COLUMNS`). A trial's tick rows are kept in memory while it runs
and appended, flushed and synced to disk when it ends; its row in ``trials.csv`` is written
after them and is what makes the trial count as done. A crash therefore loses at most the
trial that was running: its ticks may be on disk (whole or cut off) without a trial row, and
:func:`repair_logs` removes them before a resume. ``session.json`` and the other files that
are rewritten go through a temporary file and a rename, so they are whole or absent.

Readers check every line and raise ``ValueError`` naming the file and the line: a file cut off
while writing, a hand edit that broke a row, a value of the wrong kind.

In ``ticks.csv``, ``t`` is seconds from the trial's start (the neutral start), so the ticks
spent waiting for the stick to come back to neutral have t < 0; a raw sample the device did
not give is ``nan``. ``trial`` is the 0-based position in the phase's presentation order.
"""

from __future__ import annotations

import datetime as _dt
import json
import math
import os
from dataclasses import dataclass
from typing import IO, Any, Union
from collections.abc import Sequence

import numpy as np

from adr.atomic import atomic_open
from adr.files import decode, naming_the_file, read_bytes, read_text

from .conditions import CONDITIONS
from .targets import N_TARGETS, grid
from .trial import FINAL_STATES, STATES

__all__ = [
    "CONDITION_OF_PHASE",
    "PHASES",
    "TICK_COLUMNS",
    "TRIAL_COLUMNS",
    "LogWriter",
    "LogsDisagree",
    "TrialKey",
    "read_json",
    "read_ticks",
    "read_trials",
    "repair_logs",
    "write_json",
]

PathLike = Union[str, "os.PathLike[str]"]

#: The study's phases in protocol order (the last two run in the counterbalanced order).
PHASES: tuple[str, ...] = ("training", "baseline", "ADR", "ADR_s")
#: The condition each phase runs under.
CONDITION_OF_PHASE: dict[str, str] = {
    "training": "noADR",
    "baseline": "noADR",
    "ADR": "ADR",
    "ADR_s": "ADR_s",
}

_KEY_COLUMNS = (
    "participant",
    "phase",
    "condition",
    "trial",
    "target_id",
    "target_x",
    "target_y",
    "target_z",
)
#: Columns of ticks.csv.
TICK_COLUMNS: tuple[str, ...] = _KEY_COLUMNS + (
    "t",
    "raw_x",
    "raw_y",
    "raw_z",
    "cmd_x",
    "cmd_y",
    "cmd_z",
    "state",
    "fault",
)
#: Columns of trials.csv.
TRIAL_COLUMNS: tuple[str, ...] = _KEY_COLUMNS + (
    "completed",
    "time_to_first_reach",
    "time_to_complete",
    "path_length",
    "raw_path_length",
    "reach_path_length",
    "raw_reach_path_length",
)

TICKS_FILE = "ticks.csv"
TRIALS_FILE = "trials.csv"

# How each column is parsed and checked: kind, and for "choice" the allowed values.
_TEXT, _CHOICE, _INT, _FLOAT, _FINITE, _OPTIONAL, _FLAG = (
    "text",
    "choice",
    "int",
    "float",
    "finite",
    "optional",
    "flag",
)
_KINDS: dict[str, tuple[str, tuple[str, ...]]] = {
    "participant": (_TEXT, ()),
    "phase": (_CHOICE, PHASES),
    "condition": (_CHOICE, CONDITIONS),
    "state": (_CHOICE, STATES),
    "trial": (_INT, ()),
    "target_id": (_INT, ()),
    "fault": (_FLAG, ()),
    "completed": (_FLAG, ()),
    "raw_x": (_FLOAT, ()),
    "raw_y": (_FLOAT, ()),
    "raw_z": (_FLOAT, ()),
    "time_to_first_reach": (_OPTIONAL, ()),
    "time_to_complete": (_OPTIONAL, ()),
}  # every other column: a finite float


def _fmt(v: float) -> str:
    # repr gives the shortest text that reads back as the same double.
    return repr(float(v))


def _fmt_optional(v: float | None) -> str:
    return "" if v is None else _fmt(v)


# --------------------------------------------------------------------------------------------
# The session file


def write_json(path: PathLike, obj: Any) -> None:
    """Write ``obj`` as indented JSON, whole or not at all."""
    text = json.dumps(obj, indent=2, allow_nan=False) + "\n"
    with atomic_open(path, "w", encoding="utf-8") as f:
        f.write(text)


def read_json(path: PathLike) -> Any:
    """Read a JSON file; damage is a ``ValueError`` naming the file, line and column."""
    name = os.fspath(path)
    text = read_text(name)
    try:
        return json.loads(text)
    except json.JSONDecodeError as e:
        raise ValueError(
            f"{name}: line {e.lineno}, column {e.colno}: not valid JSON "
            f"({e.msg}); the file is damaged or was edited by hand"
        ) from None


# --------------------------------------------------------------------------------------------
# Writing


@dataclass(frozen=True)
class TrialKey:
    """What identifies a trial in both logs."""

    participant: str
    phase: str
    condition: str
    trial: int
    target_id: int
    target: tuple[float, float, float]

    def prefix(self) -> str:
        """The first fields of this trial's rows, with the trailing comma."""
        return (
            ",".join(
                [
                    self.participant,
                    self.phase,
                    self.condition,
                    str(self.trial),
                    str(self.target_id),
                    *map(_fmt, self.target),
                ]
            )
            + ","
        )


def _header(columns: Sequence[str]) -> str:
    return ",".join(columns) + "\n"


class LogWriter:
    """Appends finished trials to ``ticks.csv`` and ``trials.csv`` in a folder.

    Missing files are created with their header (atomically); existing ones must already be
    repaired (:func:`repair_logs`). Use as a context manager or call :meth:`close`.
    """

    def __init__(self, folder: PathLike) -> None:
        self.folder = os.fspath(folder)
        self._files: list[IO[str]] = []
        for name, columns in ((TICKS_FILE, TICK_COLUMNS), (TRIALS_FILE, TRIAL_COLUMNS)):
            path = os.path.join(self.folder, name)
            if not os.path.exists(path):
                with atomic_open(path, "w", encoding="utf-8", newline="") as f:
                    f.write(_header(columns))
            self._files.append(open(path, "a", encoding="utf-8", newline=""))
        self._ticks, self._trials = self._files

    def commit_trial(
        self,
        key: TrialKey,
        ticks: Sequence[tuple[float, Sequence[float] | None, Sequence[float], str, bool]],
        *,
        start: float,
        completed: bool,
        time_to_first_reach: float | None,
        time_to_complete: float | None,
        path_length: float,
        raw_path_length: float,
        reach_path_length: float,
        raw_reach_path_length: float,
    ) -> None:
        """Write one finished trial: its ticks, then its row (which makes it count as done).

        Args:
            key: the trial.
            ticks: ``(clock time, raw or None, command, state, fault)`` per tick.
            start: clock time of the trial's start; logged times are relative to it.
            completed, time_to_first_reach, time_to_complete, path_length, raw_path_length,
                reach_path_length, raw_reach_path_length: the trial's results (times from the
                start, None when not reached; see :class:`adr.task.trial.Trial`).
        """
        prefix = key.prefix()
        nan3 = ("nan", "nan", "nan")
        lines = []
        for t, raw, cmd, state, fault in ticks:
            r = nan3 if raw is None else tuple(map(_fmt, raw))
            lines.append(
                f"{prefix}{_fmt(t - start)},{','.join(r)},"
                f"{','.join(map(_fmt, cmd))},{state},{int(bool(fault))}\n"
            )
        self._append(self._ticks, "".join(lines))
        row = (
            f"{prefix}{int(bool(completed))},{_fmt_optional(time_to_first_reach)},"
            f"{_fmt_optional(time_to_complete)},{_fmt(path_length)},"
            f"{_fmt(raw_path_length)},{_fmt(reach_path_length)},"
            f"{_fmt(raw_reach_path_length)}\n"
        )
        self._append(self._trials, row)

    @staticmethod
    def _append(f: IO[str], text: str) -> None:
        with naming_the_file(f.name):
            f.write(text)
            f.flush()
            os.fsync(f.fileno())

    def close(self) -> None:
        """Close both files."""
        for f in self._files:
            f.close()

    def __enter__(self) -> LogWriter:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()


# --------------------------------------------------------------------------------------------
# Reading


def _lines(name: str, columns: Sequence[str], text: str) -> list[str]:
    """The data lines of a log after checking its header and that it was not cut off."""
    if not text:
        raise ValueError(
            f"{name}: the file is empty (expected the header line {','.join(columns)!r})"
        )
    lines = text.split("\n")
    if lines[-1] != "":
        raise ValueError(
            f"{name}: line {len(lines)}: the last line has no line ending; the file looks "
            "truncated (was the program stopped while writing?). Resuming the session "
            "repairs it by dropping the interrupted trial"
        )
    lines.pop()
    if lines[0] != ",".join(columns):
        raise ValueError(f"{name}: line 1: bad header {lines[0]!r}; expected {','.join(columns)!r}")
    return lines[1:]


def _bad(name: str, lineno: int, column: str, field: str, why: str) -> ValueError:
    return ValueError(f"{name}: line {lineno}: column {column}: {why}, got {field!r}")


def _parse_column(name: str, column: str, fields: Sequence[str]) -> np.ndarray:
    """Parse one column; the first bad field is reported with its line (data starts on 2)."""
    kind, choices = _KINDS.get(column, (_FINITE, ()))
    if kind == _TEXT:
        if "" in fields:
            i = fields.index("")
            raise _bad(name, i + 2, column, "", "must not be empty")
        return np.array(fields, dtype=str)
    if kind == _CHOICE:
        arr = np.array(fields, dtype=str)
        ok = np.isin(arr, choices)
        if not ok.all():
            i = int(np.argmin(ok))
            raise _bad(name, i + 2, column, fields[i], f"must be one of {', '.join(choices)}")
        return arr
    if kind in (_INT, _FLAG):
        try:
            ints = np.array(fields, dtype=np.int64)
        except (ValueError, OverflowError):
            ints = None
        if ints is not None and (ints >= 0).all() and (kind == _INT or (ints <= 1).all()):
            return ints
        for i, v in enumerate(fields):
            if kind == _FLAG and v not in ("0", "1"):
                raise _bad(name, i + 2, column, v, "must be 0 or 1")
            if not (v.isascii() and v.isdigit() and len(v) <= 18):
                raise _bad(name, i + 2, column, v, "must be a whole number")
        return np.array(fields, dtype=np.int64)
    return _float_column(name, column, fields, kind)


_FLOAT_WHAT = {
    _FINITE: "a finite number",
    _FLOAT: "a finite number or nan",
    _OPTIONAL: "a finite number or empty",
}


def _float_column(name: str, column: str, fields: Sequence[str], kind: str) -> np.ndarray:
    """Floats, NaN allowed as ``nan`` (kind _FLOAT) or as an empty field (kind _OPTIONAL)."""
    values = ["nan" if kind == _OPTIONAL and v == "" else v for v in fields]

    def allowed(x: float, field: str) -> bool:
        return (
            math.isfinite(x)
            or (kind == _FLOAT and math.isnan(x))
            or (kind == _OPTIONAL and field == "")
        )

    try:
        arr = np.array(values, dtype=np.float64)
    except ValueError:
        arr = None
    if arr is not None:
        good = np.isfinite(arr)
        if good.all():
            return arr
        if all(allowed(float(x), v) for x, v in zip(arr[~good], np.asarray(fields)[~good])):
            return arr
    for i, (v, field) in enumerate(zip(values, fields)):
        try:
            x = float(v)
        except ValueError:
            raise _bad(name, i + 2, column, field, f"must be {_FLOAT_WHAT[kind]}") from None
        if not allowed(x, field):
            raise _bad(name, i + 2, column, field, f"must be {_FLOAT_WHAT[kind]}")
    return np.array([float(v) for v in values])  # numpy's parser is stricter than float()


def _read_table(
    path: PathLike, columns: Sequence[str], text: str | None = None
) -> dict[str, np.ndarray]:
    """A log as columns; `text` is the file's content when it is already read."""
    name = os.fspath(path)
    lines = _lines(name, columns, read_text(name) if text is None else text)
    n = len(columns)
    for i, line in enumerate(lines):
        if line.count(",") != n - 1:
            raise ValueError(
                f"{name}: line {i + 2}: {line.count(',') + 1} fields, expected "
                f"{n} ({','.join(columns)})"
            )
    # Every line has n fields, so one split of the whole body lays them out row by row.
    flat = ",".join(lines).split(",") if lines else []
    table = {c: _parse_column(name, c, flat[j::n]) for j, c in enumerate(columns)}
    _check_keys(name, table)
    return table


def _check_keys(name: str, table: dict[str, np.ndarray]) -> None:
    """Rows must agree with the grid and the phase's condition (catches hand edits)."""
    ids = table["target_id"]
    if len(ids) == 0:
        return
    bad = np.flatnonzero(ids >= N_TARGETS)
    if len(bad):
        i = int(bad[0])
        raise _bad(name, i + 2, "target_id", str(ids[i]), f"must be in 0..{N_TARGETS - 1}")
    xyz = np.column_stack([table["target_x"], table["target_y"], table["target_z"]])
    wrong = np.flatnonzero(np.abs(xyz - grid()[ids]).max(axis=1) > 1e-9)
    if len(wrong):
        i = int(wrong[0])
        raise ValueError(
            f"{name}: line {i + 2}: target ({', '.join(map(str, xyz[i]))}) is not "
            f"the position of target_id {ids[i]} ({grid()[ids[i]].tolist()})"
        )
    expected = np.array([CONDITION_OF_PHASE[p] for p in table["phase"]])
    wrong = np.flatnonzero(expected != table["condition"])
    if len(wrong):
        i = int(wrong[0])
        raise ValueError(
            f"{name}: line {i + 2}: condition {table['condition'][i]} does not "
            f"belong to phase {table['phase'][i]} (expected {expected[i]})"
        )


def read_ticks(path: PathLike) -> dict[str, np.ndarray]:
    """Read ``ticks.csv``: a dict from each of :data:`TICK_COLUMNS` to an array.

    Text columns are string arrays, ``trial``, ``target_id`` and ``fault`` int64, the rest
    float64 (raw values NaN where the device gave no sample).

    Raises:
        ValueError: naming the file and line, for a missing or wrong header, a truncated file,
            a row with the wrong number of fields or a bad value.
    """
    return _read_table(path, TICK_COLUMNS)


def read_trials(path: PathLike) -> dict[str, np.ndarray]:
    """Read ``trials.csv``: a dict from each of :data:`TRIAL_COLUMNS` to an array.

    Times not reached are NaN; ``completed`` is int64 0/1 and matches whether
    ``time_to_complete`` is given.

    Raises:
        ValueError: as :func:`read_ticks`, and for a row that is marked completed without a
            completion time, or the other way round.
    """
    name = os.fspath(path)
    table = _read_table(name, TRIAL_COLUMNS)
    mismatch = np.flatnonzero(
        table["completed"].astype(bool) == np.isnan(table["time_to_complete"])
    )
    if len(mismatch):
        i = int(mismatch[0])
        raise ValueError(
            f"{name}: line {i + 2}: completed is {table['completed'][i]} but "
            f"time_to_complete is {'empty' if np.isnan(table['time_to_complete'][i]) else 'given'}"
        )
    return table


# --------------------------------------------------------------------------------------------
# Repair before a resume


class LogsDisagree(ValueError):
    """The logs disagree in a way a repair cannot mend without losing committed data."""


def _key_of(line: bytes) -> tuple[str, int] | None:
    """(phase, trial) of a tick or trial row, None when the line is too short to say."""
    fields = line.split(b",", 4)
    try:
        return fields[1].decode(), int(fields[3])
    except (IndexError, ValueError, UnicodeDecodeError):
        return None


def _split_rows(data: bytes) -> tuple[int, int]:
    """(end of the header, end of the last whole line) of a log's bytes."""
    return data.find(b"\n") + 1, data.rfind(b"\n") + 1


def _backup_name(folder: str, name: str) -> str:
    stamp = _dt.datetime.now(_dt.UTC).strftime("%Y%m%dT%H%M%SZ")
    candidate = f"{name}.backup-{stamp}"
    n = 1
    while os.path.exists(os.path.join(folder, candidate)):
        n += 1
        candidate = f"{name}.backup-{stamp}-{n}"
    return candidate


def repair_logs(folder: PathLike) -> dict[str, Any]:
    """Make the logs in ``folder`` end with the last committed trial, before appending more.

    A crash leaves at most one trial that is not committed (its row in ``trials.csv`` is
    missing or cut off): its tick rows at the end of ``ticks.csv``, whole or cut off, and a
    cut-off trial row. Only those rows are removed, and a copy of exactly the bytes removed
    is kept in the folder as ``<log>.backup-<UTC time>``.

    Before anything is changed both logs are read and checked against each other: every
    committed trial must have its ticks, in one run that ends on the trial's final state, and
    every tick row must belong to a committed trial or to the one interrupted trial at the
    end. Anything else (a log deleted, cut short or edited) stops the repair with
    :class:`LogsDisagree`, naming the files and what disagrees, and changes nothing.

    Returns:
        ``{"ticks_dropped": rows, "trials_dropped": rows, "interrupted": (phase, trial) or
        None, "backups": [file names]}`` (a cut-off line counts as a row).

    Raises:
        LogsDisagree: as above.
        ValueError: a log is damaged beyond a cut-off end (see :func:`read_ticks`).
    """
    folder = os.fspath(folder)
    ticks_path = os.path.join(folder, TICKS_FILE)
    trials_path = os.path.join(folder, TRIALS_FILE)
    have_ticks, have_trials = os.path.exists(ticks_path), os.path.exists(trials_path)
    ticks_data = read_bytes(ticks_path) if have_ticks else b""
    trials_data = read_bytes(trials_path) if have_trials else b""
    tick_header, tick_end = _split_rows(ticks_data)
    trial_header, trial_end = _split_rows(trials_data)
    result: dict[str, Any] = {
        "ticks_dropped": 0,
        "trials_dropped": 0,
        "interrupted": None,
        "backups": [],
    }

    # trials.csv: a cut-off last row is the interrupted trial's; the whole rows are committed.
    if have_trials and trial_header == 0:
        raise LogsDisagree(f"{trials_path}: not even its header line is whole; not a task log")
    if not have_trials and len(ticks_data) > tick_header:
        # Both logs are created together, so ticks without trials.csv mean it was lost.
        raise LogsDisagree(
            f"{trials_path} is missing, but {ticks_path} holds ticks of trials; the record of "
            "which trials were committed is lost. Restore trials.csv from a backup (nothing "
            "was changed)"
        )
    trials = (
        _read_table(trials_path, TRIAL_COLUMNS, decode(trials_path, trials_data[:trial_end]))
        if have_trials
        else {c: np.array([], dtype=np.int64) for c in TRIAL_COLUMNS}
    )
    committed = list(zip(trials["phase"].tolist(), trials["trial"].tolist()))
    committed_set = set(committed)
    cut_trial = trials_data[trial_end:] if have_trials else b""

    # ticks.csv: after the committed trials' rows, at most one trial's rows (cut off or not).
    if not have_ticks:
        if committed:
            raise LogsDisagree(
                f"{ticks_path} is missing, but {trials_path} lists {len(committed)} committed "
                "trials; their ticks are lost. Restore ticks.csv from a backup (nothing was "
                "changed)"
            )
        tick_header = tick_end = 0
    elif tick_header == 0:
        raise LogsDisagree(f"{ticks_path}: not even its header line is whole; not a task log")
    keep = tick_end
    interrupted: set[tuple[str, int]] = set()
    cut_key = _key_of(ticks_data[tick_end:]) if tick_end < len(ticks_data) else None
    if cut_key is not None and cut_key not in committed_set:
        interrupted.add(cut_key)
    while keep > tick_header:
        start = ticks_data.rfind(b"\n", 0, keep - 1) + 1
        key = _key_of(ticks_data[start:keep])
        if key is None or key in committed_set:
            break
        interrupted.add(key)
        keep = start
    if len(interrupted) > 1:
        shown = ", ".join(f"{p} trial {t}" for p, t in sorted(interrupted))
        raise LogsDisagree(
            f"{ticks_path} ends with ticks of {len(interrupted)} trials that {trials_path} "
            f"does not list ({shown}); a crash leaves at most one, so {trials_path} has lost "
            "rows (cut short or replaced). Restore it from a backup (nothing was changed)"
        )
    if cut_trial and _key_of(cut_trial) not in (None, *interrupted):
        raise LogsDisagree(
            f"{trials_path} ends with a cut-off row of a trial whose ticks are not the last "
            f"in {ticks_path}; the logs were edited (nothing was changed)"
        )
    if have_ticks:
        _check_committed_ticks(
            ticks_path, trials_path, decode(ticks_path, ticks_data[:keep]), committed
        )

    # Everything agrees: keep a copy of what goes, then cut it off.
    for path, data, end, counter in (
        (ticks_path, ticks_data, keep, "ticks_dropped"),
        (trials_path, trials_data, trial_end, "trials_dropped"),
    ):
        removed = data[end:]
        if not removed:
            continue
        result[counter] = removed.count(b"\n") + (not removed.endswith(b"\n"))
        backup = _backup_name(folder, os.path.basename(path))
        with atomic_open(os.path.join(folder, backup), "wb") as f:
            f.write(removed)
        result["backups"].append(backup)
        with naming_the_file(path), open(path, "r+b") as f:
            f.truncate(end)
            f.flush()
            os.fsync(f.fileno())
    if interrupted:
        result["interrupted"] = next(iter(interrupted))
    return result


def _check_committed_ticks(
    ticks_path: str, trials_path: str, text: str, committed: Sequence[tuple[str, int]]
) -> None:
    """Every committed trial has one run of ticks ending on its final state; nothing else."""
    ticks = _read_table(ticks_path, TICK_COLUMNS, text)
    keys = list(zip(ticks["phase"].tolist(), ticks["trial"].tolist()))
    runs: dict[tuple[str, int], tuple[int, int]] = {}
    for i, key in enumerate(keys):
        if key in runs and runs[key][1] != i - 1:
            raise LogsDisagree(
                f"{ticks_path}: line {i + 2}: ticks of {key[0]} trial {key[1]} again after "
                "other trials' ticks; the log was edited (nothing was changed)"
            )
        runs[key] = (runs.get(key, (i, i))[0], i)
    committed_set = set(committed)
    stray = [k for k in runs if k not in committed_set]
    if stray:
        phase, trial = stray[0]
        raise LogsDisagree(
            f"{ticks_path}: has ticks of {phase} trial {trial}, which {trials_path} does not "
            "list, before ticks of committed trials; the logs were not written by this program "
            "or were edited (nothing was changed)"
        )
    missing = [k for k in committed if k not in runs]
    if missing:
        shown = ", ".join(f"{p} trial {t}" for p, t in missing[:5])
        raise LogsDisagree(
            f"{ticks_path} has no ticks of {len(missing)} trials that {trials_path} lists as "
            f"committed ({shown}{', ...' if len(missing) > 5 else ''}); ticks.csv was cut "
            "short or replaced. Restore it from a backup (nothing was changed)"
        )
    for key, (_, last) in runs.items():
        if ticks["state"][last] not in FINAL_STATES:
            raise LogsDisagree(
                f"{ticks_path}: line {last + 2}: the ticks of committed {key[0]} trial "
                f"{key[1]} end in state {ticks['state'][last]!r}, not on the trial's end; "
                "ticks.csv was cut short. Restore it from a backup (nothing was changed)"
            )
