"""Reading study directories written by the task, saying what is missing instead of failing.

A study directory (one participant) holds ``session.json``, ``trials.csv``, ``ticks.csv`` and,
once the baseline is done, ``map.npz`` and ``profile.json``. Any of them may be absent (a
session that stopped early, a folder copied in part) or damaged (a crash while writing, a hand
edit). :func:`load_study` reads what it can and records every problem as a :class:`Problem`
that the report lists; it raises only for programming errors, never for a file's content.

``trials.csv`` and ``ticks.csv`` are read by the task's own reader against the task's schemas
(:data:`adr.task.logs.TRIALS`, :data:`adr.task.logs.TICKS`), so a row means here what it means
to the task; a bad row is skipped and named (file, line, column), so one damaged line costs
one trial, not the study.
"""

from __future__ import annotations

import os
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any
from collections.abc import Iterable

import numpy as np
from numpy.typing import NDArray

# The layout and its reader are the task's, so the two cannot drift apart.
from adr.csvtable import FileProblem, Schema, Table, read_table
from adr.task.logs import (
    CONDITION_OF_PHASE,
    TICK_COLUMNS,
    TICKS,
    TRIAL_COLUMNS,
    TRIALS,
    NotJson,
    read_json,
)

__all__ = [
    "ANALYSED_PHASES",
    "CONDITION_OF_PHASE",
    "Problem",
    "Study",
    "TICK_COLUMNS",
    "TRIAL_COLUMNS",
    "find_studies",
    "load_study",
]

#: Phases the analysis uses (training is practice).
ANALYSED_PHASES: tuple[str, ...] = ("baseline", "ADR", "ADR_s")

# The reach-phase path columns came later: a trials.csv without them is still read.
_REACH_COLUMNS = ("reach_path_length", "raw_reach_path_length")

# At most this many row problems are listed per file; the rest are counted.
_MAX_ROW_PROBLEMS = 5


@dataclass(frozen=True)
class Problem:
    """Something the analysis could not read or compute.

    Attributes:
        where: the participant (or folder) it concerns.
        what: the file or the quantity, e.g. "trials.csv" or "ADR_s".
        message: what is wrong and what it costs, in a sentence.
    """

    where: str
    what: str
    message: str

    def __str__(self) -> str:
        return f"{self.where}: {self.what}: {self.message}"


@dataclass
class Study:
    """What could be read of one participant's study directory.

    Attributes:
        path: the directory.
        participant: the participant ID (from session.json, else trials.csv, else the folder).
        session: session.json's content, or None.
        trials: columns of the usable trials.csv rows (analysed phases only): ``phase``,
            ``condition`` (str arrays), ``trial``, ``target_id`` (int), ``completed`` (bool),
            ``time_to_first_reach``, ``time_to_complete`` (float, NaN when not reached),
            ``path_length``, ``raw_path_length``, ``reach_path_length``,
            ``raw_reach_path_length`` (float; the last two NaN in files without them).
        remap: the map (``adr.RemapSet``) from map.npz, or None.
        profile: the bias profile (``adr.BiasProfile``), from the map or profile.json, or None.
        problems: everything that was missing or damaged.
    """

    path: Path
    participant: str
    session: dict[str, Any] | None = None
    trials: dict[str, NDArray[Any]] = field(default_factory=dict)
    remap: Any = None
    profile: Any = None
    problems: list[Problem] = field(default_factory=list)
    _ticks: dict[str, NDArray[Any]] | None = field(default=None, repr=False)
    _ticks_read: bool = field(default=False, repr=False)

    @property
    def n_trials(self) -> int:
        return len(self.trials.get("target_id", ()))

    def conditions(self) -> list[str]:
        """Conditions with at least one usable trial, in protocol order."""
        have = set(self.trials.get("condition", np.array([], dtype=str)).tolist())
        return [c for c in ("noADR", "ADR", "ADR_s") if c in have]

    @property
    def order(self) -> list[str] | None:
        """The order the remapped conditions ran in, from session.json."""
        order = (self.session or {}).get("order")
        return list(order) if isinstance(order, list) else None

    def baseline_samples(self) -> tuple[NDArray[np.float64], NDArray[np.float64]] | None:
        """Raw (x, y, z) samples of the baseline phase and their trial-relative times, from
        ticks.csv (read on first use), or None when there are none. Problems are recorded."""
        ticks = self.ticks()
        return None if ticks is None else _baseline_of(ticks)

    def ticks(self) -> dict[str, NDArray[Any]] | None:
        """The usable rows of ticks.csv (all phases; columns as :data:`adr.task.logs.TICKS`
        gives them), read on first use, or None when none can be read. Problems are
        recorded."""
        if not self._ticks_read:
            self._ticks_read = True
            self._ticks = _read_ticks(self)
        return self._ticks

    def note(self, what: str, message: str) -> None:
        self.problems.append(Problem(self.participant, what, message))


# --------------------------------------------------------------------------------------------
# Finding studies


def _is_study(path: Path) -> bool:
    return (path / "session.json").is_file() or (path / "trials.csv").is_file()


def find_studies(dirs: Iterable[str | os.PathLike[str]]) -> tuple[list[Path], list[Problem]]:
    """Study directories among ``dirs``: each one itself, or its subfolders that are studies
    (so the output folder of a simulation of several participants can be given whole)."""
    found: list[Path] = []
    problems: list[Problem] = []
    for d in dirs:
        p = Path(d)
        if not p.exists():
            problems.append(Problem(str(p), "folder", "does not exist"))
        elif not p.is_dir():
            problems.append(Problem(str(p), "folder", "is not a folder"))
        elif _is_study(p):
            found.append(p)
        else:
            subs = sorted(s for s in p.iterdir() if s.is_dir() and _is_study(s))
            if subs:
                found.extend(subs)
            else:
                problems.append(
                    Problem(
                        str(p),
                        "folder",
                        "no study here: neither session.json nor trials.csv, in it or in its "
                        "subfolders",
                    )
                )
    return found, problems


# --------------------------------------------------------------------------------------------
# Reading one study


def load_study(path: str | os.PathLike[str]) -> Study:
    """Reads one study directory; never raises for missing or damaged files.

    Returns:
        a :class:`Study` whose ``problems`` say what could not be read and what that costs.
    """
    p = Path(path)
    study = Study(path=p, participant=p.name)
    session = _read_session(study)
    if session is not None:
        study.session = session
        pid = session.get("participant")
        if isinstance(pid, str) and pid:
            study.participant = pid
    _read_trials(study)
    _read_map(study)
    _check_phases(study)
    return study


def _read_json(path: Path) -> tuple[Any, str | None]:
    """The file's JSON (the task's reader), or what is wrong with it, in a phrase."""
    if not path.exists():
        return None, "missing"
    try:
        return read_json(path), None
    except NotJson as e:
        cut = " (the file looks cut off)" if e.cut_off else ""
        return None, f"not valid JSON at line {e.lineno}, column {e.colno}: {e.msg}{cut}"
    except (OSError, ValueError) as e:
        return None, f"cannot be read ({e})"


def _read_session(study: Study) -> dict[str, Any] | None:
    data, err = _read_json(study.path / "session.json")
    if err is not None:
        study.note(
            "session.json",
            f"{err}; the condition order, options and phase status are "
            "unknown, the rest is read from the other files",
        )
        return None
    if not isinstance(data, dict):
        study.note("session.json", f"holds a {type(data).__name__}, not an object; ignored")
        return None
    return data


def _check_phases(study: Study) -> None:
    """Say which analysed phases were not run, or not to the end."""
    phases = (study.session or {}).get("phases")
    counts: dict[str, int] = {}
    if study.n_trials:
        names, n = np.unique(study.trials["phase"], return_counts=True)
        counts = dict(zip(names.tolist(), n.tolist()))
    for phase in ANALYSED_PHASES:
        status = phases.get(phase) if isinstance(phases, dict) else None
        got = counts.get(phase, 0)
        cond = CONDITION_OF_PHASE[phase]
        if got == 0:
            why = f"was not run (session.json: {status})" if status else "has no trials"
            study.note(cond, f"phase {phase} {why}; nothing is computed for {cond}")
        elif status not in (None, "done"):
            study.note(
                cond, f"phase {phase} is {status}: {got} trials; {cond} is compared on those only"
            )


# -- trials.csv and ticks.csv: the task's own reader and schemas --------------------------------


def _read_log(study: Study, schema: Schema) -> Table | None:
    """The rows of one of the task's logs that can be used, every problem noted (what a
    missing file costs is said by the caller); None when no row can be read."""
    name = schema.file
    path = study.path / name
    if not path.exists():
        return None
    try:
        table = read_table(path, schema)
    except FileProblem as e:
        study.note(name, e.detail)
        return None
    except (OSError, ValueError) as e:  # not a regular file, or not readable
        study.note(name, f"cannot be read ({e})")
        return None
    if table.problems:
        shown = "; ".join(
            f"line {line}: {what}" for line, what in table.problems[:_MAX_ROW_PROBLEMS]
        )
        n = len(table.problems)
        more = f" and {n - _MAX_ROW_PROBLEMS} more" if n > _MAX_ROW_PROBLEMS else ""
        study.note(name, f"{n} row(s) could not be read and are left out ({shown}{more})")
    if table.cut_off is not None:
        # No line ending after the last row: it was being written when the program stopped.
        study.note(name, f"line {table.cut_off} is cut off (no line ending); it is ignored")
    return table


def _read_trials(study: Study) -> None:
    table = _read_log(study, TRIALS)
    if table is None:
        if not (study.path / TRIALS.file).exists():
            study.note(
                TRIALS.file,
                "missing; no per-target outcome, path length or time to first reach can be "
                "computed",
            )
        return
    if any(c in table.absent for c in _REACH_COLUMNS):
        study.note(
            TRIALS.file,
            "has no reach-phase path columns (written by an older adr); the effort measures "
            "(raw and delivered reach path) are not computed",
        )
    columns = table.columns
    analysed = np.isin(columns["phase"], ANALYSED_PHASES)
    study.trials = {c: v[analysed] for c, v in columns.items()}
    study.trials["completed"] = study.trials["completed"].astype(bool)
    if (study.session is None or not isinstance(study.session.get("participant"), str)) and len(
        columns["participant"]
    ):
        study.participant = str(columns["participant"][0])


def _read_ticks(study: Study) -> dict[str, NDArray[Any]] | None:
    table = _read_log(study, TICKS)
    if table is None:
        if not (study.path / TICKS.file).exists():
            study.note(TICKS.file, "missing; the reach figures show the hulls without the samples")
        return None
    return table.columns


def _baseline_of(
    ticks: dict[str, NDArray[Any]],
) -> tuple[NDArray[np.float64], NDArray[np.float64]] | None:
    raw = np.column_stack([ticks["raw_x"], ticks["raw_y"], ticks["raw_z"]])
    sel = (ticks["phase"] == "baseline") & np.all(np.isfinite(raw), axis=1)  # nan: no sample
    if not sel.any():
        return None
    return raw[sel], ticks["t"][sel]


# -- map.npz and profile.json ---------------------------------------------------------------


def _read_map(study: Study) -> None:
    import adr
    from adr.mapfile import map_checksum

    map_path = study.path / "map.npz"
    if map_path.exists():
        try:
            study.remap = adr.RemapSet.load(map_path)
        except Exception as e:  # a foreign or damaged file must cost its figures, not the report
            study.note("map.npz", f"cannot be used ({e}); the map figures are left out")
    else:
        study.note("map.npz", "missing; the map figures (level sets, displacement) are left out")
    if study.remap is not None:
        study.profile = study.remap.profile
        expected = (study.session or {}).get("map_checksum")
        if isinstance(expected, str) and expected != map_checksum(study.remap):
            study.note(
                "map.npz",
                "is not the map session.json says the remapped conditions "
                "used (checksum differs); its figures may not match the trials",
            )
        return
    data, err = _read_json(study.path / "profile.json")
    if err is not None:
        study.note("profile.json", f"{err}; the reach profile is left out")
        return
    try:
        study.profile = adr.BiasProfile.from_dict(data)
    except (ValueError, TypeError, KeyError, AttributeError) as e:
        study.note("profile.json", f"not a bias profile ({e}); the reach profile is left out")
