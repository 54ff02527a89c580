"""Reading study directories written by the task, saying what is missing instead of failing.

A study directory (one participant) holds ``session.json``, ``trials.csv``, ``ticks.csv`` and,
once the baseline is done, ``map.npz`` and ``profile.json``. Any of them may be absent (a
session that stopped early, a folder copied in part) or damaged (a crash while writing, a hand
edit). :func:`load_study` reads what it can and records every problem as a :class:`Problem`
that the report lists; it raises only for programming errors, never for a file's content.

Rows of ``trials.csv`` are checked one by one: a bad row is skipped and named (file, line,
column), so one damaged line costs one trial, not the study.
"""

from __future__ import annotations

import json
import math
import os
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any
from collections.abc import Iterable

import numpy as np
from numpy.typing import NDArray

# The layout is the task's: its own names, so the two cannot drift apart.
from adr.task.logs import CONDITION_OF_PHASE, TICK_COLUMNS, TRIAL_COLUMNS
from adr.task.targets import N_TARGETS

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
_NEEDED_TRIAL_COLUMNS = tuple(c for c in TRIAL_COLUMNS if c not in _REACH_COLUMNS)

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
    _baseline: tuple[NDArray[np.float64], NDArray[np.float64]] | None = field(
        default=None, repr=False
    )
    _baseline_read: bool = field(default=False, repr=False)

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
        if not self._baseline_read:
            self._baseline_read = True
            self._baseline = _read_baseline_ticks(self)
        return self._baseline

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
    try:
        text = path.read_text(encoding="utf-8")
    except FileNotFoundError:
        return None, "missing"
    except (OSError, UnicodeDecodeError) as e:
        return None, f"cannot be read ({type(e).__name__}: {e})"
    try:
        return json.loads(text), None
    except json.JSONDecodeError as e:
        cut = "" if text.rstrip().endswith(("}", "]")) else " (the file looks cut off)"
        return None, f"not valid JSON at line {e.lineno}, column {e.colno}: {e.msg}{cut}"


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


# -- trials.csv -----------------------------------------------------------------------------


def _header(study: Study, name: str, line: str, needed: tuple[str, ...]) -> dict[str, int] | None:
    cols = [c.strip() for c in line.rstrip("\r\n").split(",")]
    missing = [c for c in needed if c not in cols]
    if missing:
        study.note(
            name,
            f"header lacks {', '.join(missing)} (found {','.join(cols)}); the file is not read",
        )
        return None
    return {c: i for i, c in enumerate(cols)}


def _lines(study: Study, name: str) -> list[str] | None:
    try:
        # utf-8-sig: a spreadsheet program may have saved the file with a byte-order mark.
        with open(study.path / name, encoding="utf-8-sig", newline="") as f:
            text = f.read()
    except FileNotFoundError:
        return None
    except (OSError, UnicodeDecodeError) as e:
        study.note(name, f"cannot be read ({type(e).__name__}: {e})")
        return []
    lines = text.split("\n")
    if lines and lines[-1] == "":
        lines.pop()
    elif lines and lines[-1] != "":
        # No line ending after the last row: it was being written when the program stopped.
        study.note(name, f"line {len(lines)} is cut off (no line ending); it is ignored")
        lines.pop()
    return lines


class _RowError(ValueError):
    pass


def _flag(v: str, column: str) -> bool:
    if v not in ("0", "1"):
        raise _RowError(f"column {column}: must be 0 or 1, got {v!r}")
    return v == "1"


def _number(v: str, column: str, *, optional: bool = False) -> float:
    if optional and v == "":
        return math.nan
    try:
        x = float(v)
    except ValueError:
        raise _RowError(f"column {column}: not a number, got {v!r}") from None
    if not math.isfinite(x):
        raise _RowError(f"column {column}: must be finite, got {v!r}")
    return x


def _whole(v: str, column: str, lo: int, hi: int | None) -> int:
    if not (v.isascii() and v.isdigit()):
        raise _RowError(f"column {column}: not a whole number, got {v!r}")
    i = int(v)
    if i < lo or (hi is not None and i > hi):
        raise _RowError(f"column {column}: must be in {lo}..{hi}, got {i}")
    return i


def _read_trials(study: Study) -> None:
    name = "trials.csv"
    lines = _lines(study, name)
    if lines is None:
        study.note(
            name,
            "missing; no per-target outcome, path length or time to first reach can be computed",
        )
        return
    if not lines:
        if not any(pr.what == name for pr in study.problems):
            study.note(name, "empty (not even a header)")
        return
    col = _header(study, name, lines[0], _NEEDED_TRIAL_COLUMNS)
    if col is None:
        return
    has_reach = all(c in col for c in _REACH_COLUMNS)
    if not has_reach:
        study.note(
            name,
            "has no reach-phase path columns (written by an older adr); the effort measures "
            "(raw and delivered reach path) are not computed",
        )
    rows: dict[str, list[Any]] = {
        k: []
        for k in (
            "participant",
            "phase",
            "condition",
            "trial",
            "target_id",
            "completed",
            "time_to_first_reach",
            "time_to_complete",
            "path_length",
            "raw_path_length",
            "reach_path_length",
            "raw_reach_path_length",
        )
    }
    bad: list[str] = []
    width = len(col)
    for lineno, line in enumerate(lines[1:], start=2):
        if not line.strip():
            continue
        f = line.rstrip("\r").split(",")
        try:
            if len(f) != width:
                raise _RowError(f"{len(f)} fields, expected {width}")
            phase = f[col["phase"]]
            if phase not in CONDITION_OF_PHASE:
                raise _RowError(f"column phase: unknown phase {phase!r}")
            condition = f[col["condition"]]
            if condition != CONDITION_OF_PHASE[phase]:
                raise _RowError(
                    f"column condition: {condition!r} does not belong to phase "
                    f"{phase} (expected {CONDITION_OF_PHASE[phase]})"
                )
            values = (
                f[col["participant"]],
                phase,
                condition,
                _whole(f[col["trial"]], "trial", 0, None),
                _whole(f[col["target_id"]], "target_id", 0, N_TARGETS - 1),
                _flag(f[col["completed"]], "completed"),
                _number(f[col["time_to_first_reach"]], "time_to_first_reach", optional=True),
                _number(f[col["time_to_complete"]], "time_to_complete", optional=True),
                _number(f[col["path_length"]], "path_length"),
                _number(f[col["raw_path_length"]], "raw_path_length"),
                *(
                    (_number(f[col[c]], c) for c in _REACH_COLUMNS)
                    if has_reach
                    else (math.nan, math.nan)
                ),
            )
        except _RowError as e:
            bad.append(f"line {lineno}: {e}")
            continue
        if phase not in ANALYSED_PHASES:
            continue
        for key, v in zip(rows, values):
            rows[key].append(v)
    if bad:
        more = f" and {len(bad) - _MAX_ROW_PROBLEMS} more" if len(bad) > _MAX_ROW_PROBLEMS else ""
        study.note(
            name,
            f"{len(bad)} row(s) could not be read and are left out ("
            + "; ".join(bad[:_MAX_ROW_PROBLEMS])
            + more
            + ")",
        )
    study.trials = {
        "participant": np.array(rows["participant"], dtype=str),
        "phase": np.array(rows["phase"], dtype=str),
        "condition": np.array(rows["condition"], dtype=str),
        "trial": np.array(rows["trial"], dtype=np.int64),
        "target_id": np.array(rows["target_id"], dtype=np.int64),
        "completed": np.array(rows["completed"], dtype=bool),
        "time_to_first_reach": np.array(rows["time_to_first_reach"], dtype=np.float64),
        "time_to_complete": np.array(rows["time_to_complete"], dtype=np.float64),
        "path_length": np.array(rows["path_length"], dtype=np.float64),
        "raw_path_length": np.array(rows["raw_path_length"], dtype=np.float64),
        **{c: np.array(rows[c], dtype=np.float64) for c in _REACH_COLUMNS},
    }
    if (study.session is None or not isinstance(study.session.get("participant"), str)) and len(
        rows["participant"]
    ):
        study.participant = str(rows["participant"][0])


# -- ticks.csv (baseline samples, for the reach figures) --------------------------------------


def _read_baseline_ticks(study: Study) -> tuple[NDArray[np.float64], NDArray[np.float64]] | None:
    name = "ticks.csv"
    lines = _lines(study, name)
    if lines is None:
        study.note(name, "missing; the reach figures show the hulls without the samples")
        return None
    if not lines:
        return None
    col = _header(study, name, lines[0], TICK_COLUMNS)
    if col is None:
        return None
    width = len(col)
    ip, it, ix, iy, iz = (col[c] for c in ("phase", "t", "raw_x", "raw_y", "raw_z"))
    out: list[tuple[float, float, float, float]] = []
    n_bad = 0
    first_bad = ""
    for lineno, line in enumerate(lines[1:], start=2):
        f = line.rstrip("\r").split(",")
        if len(f) != width:
            n_bad += 1
            first_bad = first_bad or f"line {lineno}: {len(f)} fields, expected {width}"
            continue
        if f[ip] != "baseline":
            continue
        try:
            row = (float(f[it]), float(f[ix]), float(f[iy]), float(f[iz]))
        except ValueError:
            n_bad += 1
            first_bad = first_bad or f"line {lineno}: a value is not a number"
            continue
        if all(math.isfinite(v) for v in row):  # nan = no sample that tick
            out.append(row)
    if n_bad:
        study.note(name, f"{n_bad} row(s) could not be read and are left out ({first_bad})")
    if not out:
        return None
    a = np.array(out)
    return a[:, 1:], a[:, 0]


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
