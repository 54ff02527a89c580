"""The task's files: tick and trial CSV logs, the session file, and how they survive a crash.

``ticks.csv`` has one row per 60 Hz tick (:data:`TICK_COLUMNS`), ``trials.csv`` one row per
finished trial (:data:`TRIAL_COLUMNS`). A trial's tick rows are kept in memory while it runs
and appended, flushed and synced to disk when it ends; its row in ``trials.csv`` is written
after them and is what makes the trial count as done. A crash therefore loses at most the
trial that was running: its ticks may be on disk (whole or cut off) without a trial row, and
:func:`repair_logs` removes them before a resume. ``session.json`` and the other files that
are rewritten go through a temporary file and a rename, so they are whole or absent.

Both logs are described once, by the schemas :data:`TICKS` and :data:`TRIALS` (columns, kinds,
units, the rules across a row); the writer formats with them and :func:`adr.csvtable.read_table`
reads with them, for the task and for the analysis alike. :func:`read_ticks` and
:func:`read_trials` want the file whole and raise ``ValueError`` naming the file and the line
of the first problem: a file cut off while writing, a hand edit that broke a row, a value of
the wrong kind.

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
from numpy.typing import NDArray

from adr.atomic import atomic_open
from adr.csvtable import (
    CHOICE,
    FINITE,
    FLAG,
    NUMBER_OR_NAN,
    OPTIONAL,
    TEXT,
    WHOLE,
    Column,
    Columns,
    RowRule,
    Schema,
    read_table,
)
from adr.files import naming_the_file, read_bytes, read_text

from .conditions import CONDITIONS
from .targets import N_TARGETS, grid
from .trial import FINAL_STATES, STATES

__all__ = [
    "CONDITION_OF_PHASE",
    "PHASES",
    "TICKS",
    "TICK_COLUMNS",
    "TRIALS",
    "TRIAL_COLUMNS",
    "LogWriter",
    "LogsDisagree",
    "NotJson",
    "TrialKey",
    "count_trials",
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

TICKS_FILE = "ticks.csv"
TRIALS_FILE = "trials.csv"


def _key_columns() -> tuple[Column, ...]:
    stick = "stick units"
    return (
        Column("participant", TEXT, doc="the participant ID"),
        Column("phase", CHOICE, doc="the phase of the protocol", choices=PHASES),
        Column("condition", CHOICE, doc="the phase's condition", choices=CONDITIONS),
        Column("trial", WHOLE, doc="0-based position in the phase's presentation order"),
        Column("target_id", WHOLE, doc="the target's index in the grid", hi=N_TARGETS - 1),
        *(Column(f"target_{a}", FINITE, stick, f"the target's {a}") for a in "xyz"),
    )


def _target_is_its_ids(c: Columns) -> NDArray[np.bool_]:
    xyz = np.column_stack([c["target_x"], c["target_y"], c["target_z"]])
    return np.abs(xyz - _GRID[c["target_id"]]).max(axis=1) > 1e-9


def _target_message(c: Columns, i: int) -> str:
    xyz = (c["target_x"][i], c["target_y"][i], c["target_z"][i])
    tid = c["target_id"][i]
    return (
        f"target ({', '.join(map(str, xyz))}) is not the position of target_id {tid} "
        f"({_GRID[tid].tolist()})"
    )


def _condition_is_not_the_phases(c: Columns) -> NDArray[np.bool_]:
    wrong = np.zeros(len(c["phase"]), dtype=bool)
    for phase, condition in CONDITION_OF_PHASE.items():
        wrong |= (c["phase"] == phase) & (c["condition"] != condition)
    return wrong


def _condition_message(c: Columns, i: int) -> str:
    return (
        f"condition {c['condition'][i]} does not belong to phase {c['phase'][i]} "
        f"(expected {CONDITION_OF_PHASE[str(c['phase'][i])]})"
    )


def _completion_disagrees(c: Columns) -> NDArray[np.bool_]:
    return c["completed"].astype(bool) == np.isnan(c["time_to_complete"])


def _completion_message(c: Columns, i: int) -> str:
    given = "empty" if np.isnan(c["time_to_complete"][i]) else "given"
    return f"completed is {c['completed'][i]} but time_to_complete is {given}"


# Rows must agree with the grid and the phase's condition (catches hand edits).
_GRID = grid()
_KEY_RULES = (
    RowRule(_target_is_its_ids, _target_message),
    RowRule(_condition_is_not_the_phases, _condition_message),
)
_CUT_OFF_HINT = ". Resuming the session repairs it by dropping the interrupted trial"

#: ticks.csv: one row per tick of every committed trial (and of the interrupted one).
TICKS = Schema(
    TICKS_FILE,
    _key_columns()
    + (
        Column("t", FINITE, "s", "time from the trial's start (< 0 while waiting for neutral)"),
        *(
            Column(f"raw_{a}", NUMBER_OR_NAN, "stick units", f"the device's {a}; nan: no sample")
            for a in "xyz"
        ),
        *(Column(f"cmd_{a}", FINITE, "stick units", f"the command's {a}") for a in "xyz"),
        Column("state", CHOICE, doc="the trial's state after the tick", choices=STATES),
        Column("fault", FLAG, doc="1 when the guard held the output"),
    ),
    _KEY_RULES,
    _CUT_OFF_HINT,
)
#: trials.csv: one row per committed trial, written after its ticks.
TRIALS = Schema(
    TRIALS_FILE,
    _key_columns()
    + (
        Column("completed", FLAG, doc="1 when the target was held to the end"),
        Column("time_to_first_reach", OPTIONAL, "s", "first time in the target; empty: never"),
        Column("time_to_complete", OPTIONAL, "s", "end of the hold; empty: not completed"),
        Column("path_length", FINITE, "stick units", "length of the command's path"),
        Column("raw_path_length", FINITE, "stick units", "length of the raw input's path"),
        # Written since the reach-phase measures came: older files are read without them.
        Column(
            "reach_path_length",
            FINITE,
            "stick units",
            "the command's path until the first reach",
            optional_in_header=True,
        ),
        Column(
            "raw_reach_path_length",
            FINITE,
            "stick units",
            "the raw input's path until the first reach",
            optional_in_header=True,
        ),
    ),
    (*_KEY_RULES, RowRule(_completion_disagrees, _completion_message)),
    _CUT_OFF_HINT,
)
#: Columns of ticks.csv.
TICK_COLUMNS: tuple[str, ...] = TICKS.names
#: Columns of trials.csv.
TRIAL_COLUMNS: tuple[str, ...] = TRIALS.names
_N_KEY = len(_key_columns())
# Both logs start with the trial's key, so one prefix serves both.
assert TICK_COLUMNS[:_N_KEY] == TRIAL_COLUMNS[:_N_KEY]


# --------------------------------------------------------------------------------------------
# The session file


def write_json(path: PathLike, obj: Any) -> None:
    """Write ``obj`` as indented JSON, whole or not at all."""
    text = json.dumps(obj, indent=2, allow_nan=False) + "\n"
    with atomic_open(path, "w", encoding="utf-8") as f:
        f.write(text)


class NotJson(ValueError):
    """A file that is not valid JSON; ``lineno``, ``colno`` and ``msg`` say where and why,
    ``cut_off`` whether it looks cut off (it does not end with a closing bracket)."""

    def __init__(self, name: str, e: json.JSONDecodeError, cut_off: bool) -> None:
        hint = " (the file looks cut off)" if cut_off else ""
        super().__init__(
            f"{name}: line {e.lineno}, column {e.colno}: not valid JSON ({e.msg}){hint}; the "
            "file is damaged or was edited by hand"
        )
        self.lineno, self.colno, self.msg, self.cut_off = e.lineno, e.colno, e.msg, cut_off


def read_json(path: PathLike) -> Any:
    """Read a JSON file (``session.json``, ``profile.json``).

    Raises:
        NotJson: not valid JSON (a ``ValueError`` naming the file, line and column).
        ValueError: not a regular file, or not UTF-8 text (naming the line and column).
        OSError: the file cannot be read.
    """
    name = os.fspath(path)
    text = read_text(name)
    try:
        return json.loads(text)
    except json.JSONDecodeError as e:
        raise NotJson(name, e, cut_off=not text.rstrip().endswith(("}", "]"))) from None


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
        key = (self.participant, self.phase, self.condition, self.trial, self.target_id)
        return TICKS.fields((*key, *self.target)) + ","


class LogWriter:
    """Appends finished trials to ``ticks.csv`` and ``trials.csv`` in a folder.

    Missing files are created with their header (atomically); existing ones must already be
    repaired (:func:`repair_logs`). Use as a context manager or call :meth:`close`.
    """

    def __init__(self, folder: PathLike) -> None:
        self.folder = os.fspath(folder)
        self._files: list[IO[str]] = []
        for schema in (TICKS, TRIALS):
            path = os.path.join(self.folder, schema.file)
            if not os.path.exists(path):
                with atomic_open(path, "w", encoding="utf-8", newline="") as f:
                    f.write(schema.header + "\n")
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
        nan3 = (math.nan, math.nan, math.nan)
        lines = [
            prefix
            + TICKS.fields(
                (t - start, *(nan3 if raw is None else raw), *cmd, state, fault), start=_N_KEY
            )
            + "\n"
            for t, raw, cmd, state, fault in ticks
        ]
        self._append(self._ticks, "".join(lines))
        results = (
            completed,
            time_to_first_reach,
            time_to_complete,
            path_length,
            raw_path_length,
            reach_path_length,
            raw_reach_path_length,
        )
        self._append(self._trials, prefix + TRIALS.fields(results, start=_N_KEY) + "\n")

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


def read_ticks(path: PathLike) -> dict[str, np.ndarray]:
    """Read a whole ``ticks.csv`` (see :data:`TICKS`): a dict from each of
    :data:`TICK_COLUMNS` to an array.

    Text columns are string arrays, ``trial``, ``target_id`` and ``fault`` int64, the rest
    float64 (raw values NaN where the device gave no sample). :func:`adr.csvtable.read_table`
    with :data:`TICKS` reads the rows that are good of a damaged file.

    Raises:
        ValueError: naming the file and line, for a missing or wrong header, a truncated file,
            a row with the wrong number of fields or a bad value.
    """
    return read_table(path, TICKS).whole()


def read_trials(path: PathLike) -> dict[str, np.ndarray]:
    """Read a whole ``trials.csv`` (see :data:`TRIALS`): a dict from each of
    :data:`TRIAL_COLUMNS` to an array.

    Times not reached are NaN; ``completed`` is int64 0/1 and matches whether
    ``time_to_complete`` is given.

    Raises:
        ValueError: as :func:`read_ticks`, and for a row that is marked completed without a
            completion time, or the other way round.
    """
    return read_table(path, TRIALS).whole()


def count_trials(path: PathLike) -> int:
    """How many trials ``trials.csv`` lists as committed, counted without reading them (for a
    progress display while the task writes it); 0 when it cannot be read."""
    try:
        with open(path, "rb") as f:
            return max(f.read().count(b"\n") - 1, 0)
    except OSError:
        return 0


# --------------------------------------------------------------------------------------------
# Repair before a resume


class LogsDisagree(ValueError):
    """The logs disagree in a way a repair cannot mend without losing committed data."""


_PHASE_AT, _TRIAL_AT = TICKS.index("phase"), TICKS.index("trial")


def _key_of(line: bytes) -> tuple[str, int] | None:
    """(phase, trial) of a tick or trial row, None when the line is too short to say."""
    fields = line.split(b",", _TRIAL_AT + 1)
    try:
        return fields[_PHASE_AT].decode(), int(fields[_TRIAL_AT])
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
        read_table(trials_path, TRIALS, trials_data[:trial_end]).whole()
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
        _check_committed_ticks(ticks_path, trials_path, ticks_data[:keep], committed)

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
    ticks_path: str, trials_path: str, data: bytes, committed: Sequence[tuple[str, int]]
) -> None:
    """Every committed trial has one run of ticks ending on its final state; nothing else."""
    ticks = read_table(ticks_path, TICKS, data).whole()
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
