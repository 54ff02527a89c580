"""A participant's study folder on disk: session.json, resume checks, log repair and the map.

:class:`Session` creates or resumes the folder. It records the options, seeds and progress in
``session.json``, refuses to continue a folder that another participant or other options
started, repairs the logs after a crash (``logs.repair_logs``), commits finished trials, and
builds, checks or adopts the map of the ADR phases. Running the phases is ``protocol``'s job.
"""

from __future__ import annotations

import contextlib
import datetime as _dt
import os
from typing import Any
from collections.abc import Mapping, Sequence

import numpy as np

from . import logs
from .logs import PHASES, LogWriter, TrialKey
from .options import TaskOptions
from .targets import (
    CONDITION_ORDERS,
    condition_order,
    derive_seed,
    presentation_order,
    training_draw,
)
from .trial import Trial

__all__ = [
    "MAP_FILE",
    "PROFILE_FILE",
    "REACH_FILE",
    "SESSION_FILE",
    "TICK_RATE",
    "Session",
    "SessionMismatch",
    "baseline_samples",
]

#: Ticks per second (the paper logged at 60 Hz).
TICK_RATE = 60.0
SESSION_FILE = "session.json"
MAP_FILE = "map.npz"
PROFILE_FILE = "profile.json"
REACH_FILE = "reach.png"
_FORMAT = "adr-task-session"
_VERSION = 1


def _remove_stale_temporaries(folder: str) -> None:
    """Temporary files of whole-file writes that a killed process left (we hold the lock)."""
    names = (SESSION_FILE, MAP_FILE, PROFILE_FILE, REACH_FILE, logs.TICKS_FILE, logs.TRIALS_FILE)
    for entry in os.listdir(folder):
        if entry.endswith(".tmp") and any(entry.startswith(f".{n}.") for n in names):
            with contextlib.suppress(FileNotFoundError):
                os.unlink(os.path.join(folder, entry))


class SessionMismatch(ValueError):
    """The folder holds a session that this command cannot continue (other options, ...)."""


def _now() -> str:
    return _dt.datetime.now(_dt.UTC).astimezone().isoformat(timespec="seconds")


def _phase_seeds(seed: int) -> dict[str, int]:
    return {"session": seed, **{p: derive_seed(seed, p) for p in PHASES}}


def _describe_difference(stored: dict[str, Any], new: dict[str, Any]) -> list[str]:
    """One line per differing option, named as on the command line."""
    out = []
    for k in sorted(set(stored) | set(new)):
        if stored.get(k) != new.get(k):
            flag = "--map-option" if k == "map_options" else "--" + k.replace("_", "-")
            out.append(f"{flag}: started with {stored.get(k)!r}, now {new.get(k)!r}")
    return out


class _FolderLock:
    """An exclusive lock on the study folder, so two programs never append to one log."""

    def __init__(self, folder: str) -> None:
        self._path = os.path.join(folder, ".lock")
        try:
            import fcntl
        except ImportError:  # not POSIX: no lock, as before
            self._f = None
            return
        while True:
            f = open(self._path, "a+")
            try:
                fcntl.flock(f.fileno(), fcntl.LOCK_EX | fcntl.LOCK_NB)
            except OSError:
                f.close()
                raise SessionMismatch(
                    f"{folder}: another adr task is running on this folder; close it first"
                ) from None
            # The program before may have ended (and removed the file) between our open and
            # our lock: then we hold a file nobody else finds, so take the one that is there.
            try:
                same = os.stat(self._path).st_ino == os.fstat(f.fileno()).st_ino
            except FileNotFoundError:
                same = False
            if same:
                self._f = f
                return
            f.close()

    def release(self) -> None:
        """Removes the lock file, then drops the lock (so no empty file is left behind)."""
        if self._f is None:
            return
        try:
            os.unlink(self._path)  # still locked: whoever opens the name next gets a new file
        except FileNotFoundError:
            pass
        self._f.close()  # closing drops the lock
        self._f = None


class Session:
    """A participant's study folder, created or resumed.

    Args:
        folder: the study folder (created if missing).
        options: the protocol options.
        map_path: a map file to use for the ADR phases instead of one built from this
            folder's baseline (copied into the folder).
        run: facts about this sitting recorded in session.json's ``runs`` (input, display).
        order_rule: how a given ``options.order`` was chosen, recorded with it (default
            "given (--order)"); a caller that counterbalances itself says its rule here.

    Raises:
        SessionMismatch: the folder belongs to another participant, was started with other
            options, holds another map, or is in use by another program.
        ValueError: a damaged file (the message names it and the line).

    Use as a context manager (or call :meth:`close`) so the sitting's end is recorded and
    the folder lock released.
    """

    def __init__(
        self,
        folder: str | os.PathLike[str],
        options: TaskOptions,
        *,
        map_path: str | os.PathLike[str] | None = None,
        run: Mapping[str, Any] | None = None,
        order_rule: str | None = None,
    ) -> None:
        self.folder = os.fspath(folder)
        self._order_rule = order_rule
        #: Warnings about the map built in this sitting (see :meth:`map_warnings`).
        self.warnings: list[str] = []
        os.makedirs(self.folder, exist_ok=True)
        self.options = options
        self._lock = _FolderLock(self.folder)
        self._writer: LogWriter | None = None
        self._remap: Any = None
        #: How this sitting ended, recorded in session.json's runs on close.
        self.result = "stopped"
        try:
            self._open(map_path, dict(run or {}))
        except BaseException:
            if self._writer is not None:
                self._writer.close()
            self._lock.release()
            raise

    # -- opening ---------------------------------------------------------------------------

    def path(self, name: str) -> str:
        """A file in the study folder."""
        return os.path.join(self.folder, name)

    def _open(self, map_path: str | os.PathLike[str] | None, run: dict[str, Any]) -> None:
        resolved = self.options.resolved()
        session_path = self.path(SESSION_FILE)
        if os.path.exists(session_path):
            self.record = self._check_record(logs.read_json(session_path), resolved)
            self.resumed = True
        else:
            for name in (logs.TICKS_FILE, logs.TRIALS_FILE):
                if os.path.exists(self.path(name)):
                    raise SessionMismatch(
                        f"{self.folder}: has {name} but no {SESSION_FILE}; "
                        "use an empty folder for a new session"
                    )
            self.record = self._new_record(resolved)
            self.resumed = False
        seeds = self.record["seeds"]
        self._targets = {
            p: training_draw(seeds[p], self.options.training_targets)
            if p == "training"
            else presentation_order(seeds[p], self.options.targets)
            for p in PHASES
        }
        _remove_stale_temporaries(self.folder)
        self.repaired = logs.repair_logs(self.folder)
        self._done = self._count_done()
        self._check_progress()
        self._writer = LogWriter(self.folder)  # creates the logs with their headers
        self.record["phases"] = {p: self.phase_status(p) for p in PHASES}
        self.record.setdefault("runs", []).append(
            {
                "started": _now(),
                "ended": None,
                "software": _software(),
                **run,
                "dropped_ticks_of_interrupted_trial": self.repaired["ticks_dropped"],
                "repair_backups": self.repaired["backups"],
            }
        )
        self._save()
        if self.record["map_checksum"] is None:
            # The map step is committed by session.json recording the checksum; files of a
            # step that did not get that far are redone.
            self._discard_uncommitted_map()
        if map_path is not None:
            self._adopt_map(map_path)
        elif self.record["map_checksum"] is not None:
            self._load_map()
        elif self.phase_status("baseline") == "done":
            self._build_map()  # the baseline finished but the program stopped before the build

    def _new_record(self, resolved: dict[str, Any]) -> dict[str, Any]:
        order, rule = condition_order(self.folder, self.options.order)
        if self.options.order is not None and self._order_rule:
            rule = self._order_rule
        return {
            "format": _FORMAT,
            "version": _VERSION,
            "software": _software(),
            "participant": self.options.participant,
            "options": resolved,
            "seeds": _phase_seeds(resolved["seed"]),
            "order": list(order),
            "order_rule": rule,
            "map_checksum": None,
            "map_source": None,
            "started": _now(),
            "ended": None,
            "phases": {p: "pending" for p in PHASES},
            "runs": [],
        }

    def _check_record(self, record: Any, resolved: dict[str, Any]) -> dict[str, Any]:
        where = self.path(SESSION_FILE)
        if not isinstance(record, dict) or record.get("format") != _FORMAT:
            raise ValueError(f"{where}: not an adr task session file")
        if record.get("version") != _VERSION:
            raise ValueError(
                f"{where}: session file version {record.get('version')!r}; this "
                f"adr reads version {_VERSION}"
            )
        for key, kind in (
            ("participant", str),
            ("options", dict),
            ("seeds", dict),
            ("order", list),
            ("phases", dict),
            ("runs", list),
        ):
            if not isinstance(record.get(key), kind):
                raise ValueError(f"{where}: {key!r} is missing or not a {kind.__name__}")
        if record["participant"] != self.options.participant:
            raise SessionMismatch(
                f"{self.folder} holds participant {record['participant']!r}, not "
                f"{self.options.participant!r}; give the right --participant or another --out"
            )
        if tuple(record["order"]) not in CONDITION_ORDERS:
            raise ValueError(f"{where}: order {record['order']!r} is not a known order")
        compared = dict(resolved)
        if resolved["order"] is None or resolved["order"] == record["order"]:
            compared["order"] = record["options"].get("order")  # no --order keeps the recorded
        diff = _describe_difference(record["options"], compared)
        if diff:
            raise SessionMismatch(
                f"{self.folder} was started with other options, so it cannot be resumed with "
                "these (the sittings would not be comparable):\n  "
                + "\n  ".join(diff)
                + "\nrun the same command as before, or use a new --out folder"
            )
        if record["seeds"] != _phase_seeds(resolved["seed"]):
            raise ValueError(
                f"{where}: seeds do not match its own options; the file was edited by hand"
            )
        return record

    def _check_progress(self) -> None:
        """The logs hold at least the progress session.json recorded (nothing was lost)."""
        rank = {"pending": 0, "partial": 1, "done": 2}
        for p in PHASES:
            recorded = self.record["phases"].get(p, "pending")
            if rank.get(recorded, 0) > rank[self.phase_status(p)]:
                raise logs.LogsDisagree(
                    f"{self.path(SESSION_FILE)} records phase {p} as {recorded}, but "
                    f"{self.path(logs.TRIALS_FILE)} holds {self.done(p)} of its "
                    f"{len(self.targets(p))} trials; committed trials were lost. Restore the "
                    "logs from a backup (nothing was changed)"
                )

    def _count_done(self) -> dict[str, int]:
        """Committed trials per phase, checked against each phase's presentation order."""
        done = {p: 0 for p in PHASES}
        path = self.path(logs.TRIALS_FILE)
        if not os.path.exists(path):
            return done
        trials = logs.read_trials(path)
        for i, (phase, trial, tid, who) in enumerate(
            zip(trials["phase"], trials["trial"], trials["target_id"], trials["participant"])
        ):
            order = self.targets(str(phase))
            where = f"{path}: line {i + 2}"
            if who != self.options.participant:
                raise ValueError(
                    f"{where}: participant {who!r}, but this session is "
                    f"{self.options.participant!r}"
                )
            if trial != done[phase]:
                raise ValueError(
                    f"{where}: trial {trial} of phase {phase}, expected trial "
                    f"{done[phase]} (a trial is missing or listed twice)"
                )
            if trial >= len(order) or order[trial] != tid:
                raise ValueError(
                    f"{where}: target {tid} is not trial {trial} of phase {phase}'s "
                    "presentation order"
                )
            done[phase] += 1
        return done

    # -- the state of the study ------------------------------------------------------------

    @property
    def order(self) -> tuple[str, str]:
        """The order of the two remapped phases."""
        return tuple(self.record["order"])  # type: ignore[return-value]

    @property
    def phases(self) -> tuple[str, ...]:
        """All phases in the order this participant runs them."""
        return ("training", "baseline", *self.order)

    def targets(self, phase: str) -> list[int]:
        """The target ids of a phase, in presentation order."""
        return list(self._targets[phase])

    def done(self, phase: str) -> int:
        """How many trials of a phase are finished and logged."""
        return self._done[phase]

    def phase_status(self, phase: str) -> str:
        """``"done"``, ``"partial"`` or ``"pending"``."""
        n = self._done[phase]
        return "pending" if n == 0 else "done" if n >= len(self.targets(phase)) else "partial"

    @property
    def remap(self) -> Any:
        """The map of the ADR phases (an :class:`adr.RemapSet`), or None before there is one."""
        return self._remap

    # -- writing ---------------------------------------------------------------------------

    def _save(self) -> None:
        logs.write_json(self.path(SESSION_FILE), self.record)

    def commit_trial(self, key: TrialKey, ticks: Sequence[Any], trial: Trial) -> None:
        """Log a finished trial and update the session's progress."""
        if self._writer is None:
            raise ValueError("the session is closed")
        assert trial.start is not None
        self._writer.commit_trial(
            key,
            ticks,
            start=trial.start,
            completed=trial.state == "done",
            time_to_first_reach=trial.first_reach,
            time_to_complete=trial.completed_at,
            path_length=trial.path_length,
            raw_path_length=trial.raw_path_length,
            reach_path_length=trial.reach_path_length,
            raw_reach_path_length=trial.raw_reach_path_length,
        )
        self._done[key.phase] += 1
        status = self.phase_status(key.phase)
        if self.record["phases"][key.phase] != status:
            self.record["phases"][key.phase] = status
            if all(self.phase_status(p) == "done" for p in PHASES):
                self.record["ended"] = _now()
            self._save()
        if key.phase == "baseline" and status == "done" and self._remap is None:
            self._build_map()

    # -- the map ---------------------------------------------------------------------------

    def _set_map(self, remap: Any, source: str, warnings: Sequence[str] | None = None) -> None:
        """The map step: the map, its profile and figure, then session.json commits them."""
        from adr.mapfile import map_checksum

        remap.save(self.path(MAP_FILE))
        self._write_map_companions(remap, warnings)
        self.record["map_checksum"] = map_checksum(remap)
        self.record["map_source"] = source
        self._save()
        self._remap = remap

    def _write_map_companions(self, remap: Any, warnings: Sequence[str] | None = None) -> None:
        from .figure import save_reach_figure

        self.warnings = list(self.map_warnings(remap) if warnings is None else warnings)
        logs.write_json(
            self.path(PROFILE_FILE), {**remap.profile.to_dict(), "warnings": self.warnings}
        )
        save_reach_figure(remap.profile, self.path(REACH_FILE))

    def _discard_uncommitted_map(self) -> None:
        for name in (MAP_FILE, PROFILE_FILE, REACH_FILE):
            with contextlib.suppress(FileNotFoundError):
                os.unlink(self.path(name))

    def _build_map(self) -> None:
        import adr

        xyz, t = baseline_samples(logs.read_ticks(self.path(logs.TICKS_FILE)))
        try:
            remap = adr.build_map(xyz, t, **self.options.map_options)
        except ValueError as e:
            raise ValueError(
                f"cannot build the map from the baseline in {self.folder}: {e}"
            ) from None
        self._set_map(remap, "baseline", self.map_warnings(remap, xyz, t))

    def map_warnings(self, remap: Any, xyz: Any = None, t: Any = None) -> list[str]:
        """The profile's warnings in this task's context: its target range and tolerance, and
        a higher omission threshold to try when omission dropped most samples (needs the
        baseline samples ``xyz``, ``t``)."""
        from adr.checks import suggest_f_omit

        from .targets import LEVELS

        p = remap.profile
        suggestion = None
        if xyz is not None and p.n_kept < p.n_samples / 2:
            suggestion = suggest_f_omit(xyz, t, dict(self.options.map_options))
        return p.warnings(
            target_range=max(LEVELS),
            position_tol=self.options.position_tol,
            suggested_f_omit=suggestion,
        )

    def _load_map(self) -> None:
        from adr.mapfile import read_map

        # The file's own checksum: the tables rebuilt on another machine may differ from the
        # stored ones by a rounding step, which does not make it another map.
        remap, checksum = read_map(self.path(MAP_FILE))
        if self.record["map_checksum"] != checksum:
            raise SessionMismatch(
                f"{self.path(MAP_FILE)} is not the map this session recorded (checksum "
                f"{checksum[:12]}..., expected "
                f"{str(self.record['map_checksum'])[:12]}...); it was replaced"
            )
        if not all(os.path.exists(self.path(n)) for n in (PROFILE_FILE, REACH_FILE)):
            self._write_map_companions(remap)  # derived from the map: made again if lost
        self._remap = remap

    def _adopt_map(self, map_path: str | os.PathLike[str]) -> None:
        from adr.mapfile import read_map

        remap, checksum = read_map(map_path)
        stored = self.record["map_checksum"]
        if stored is not None and stored != checksum:
            raise SessionMismatch(
                f"{os.fspath(map_path)} is not the map this session already uses "
                f"({self.record['map_source']}); leave out --map to keep using it"
            )
        if stored is None:
            self._set_map(remap, f"file {os.path.basename(os.fspath(map_path))}")
        else:
            self._remap = remap

    # -- closing ---------------------------------------------------------------------------

    def close(self, result: str = "stopped") -> None:
        """Record the end of this sitting and release the folder."""
        if self._writer is not None:
            self._writer.close()
            self._writer = None
        if self._lock is None:
            return
        try:
            self.record["runs"][-1].update(ended=_now(), result=result)
            self._save()
        finally:
            self._lock.release()
            self._lock = None  # type: ignore[assignment]

    def __enter__(self) -> Session:
        return self

    def __exit__(self, exc_type: Any, exc: Any, tb: Any) -> None:
        if exc_type is None:
            self.close(self.result)
        else:
            self.close(f"error: {exc_type.__name__}: {exc}")


def _software() -> str:
    import adr

    return str(adr.__version__)


def baseline_samples(ticks: Mapping[str, np.ndarray]) -> tuple[np.ndarray, np.ndarray]:
    """The baseline's raw stick samples as one recording ``(xyz (n, 3), t (n,))``.

    Every tick of the baseline phase with a sample, in order, clipped to [-1, 1]. Tick times
    are per trial, so the trials are laid end to end one tick apart: the time steps inside a
    trial (which the omission of unstable samples reads) are kept exactly.
    """
    sel = ticks["phase"] == "baseline"
    raw = np.column_stack([ticks["raw_x"][sel], ticks["raw_y"][sel], ticks["raw_z"][sel]])
    t = ticks["t"][sel].astype(np.float64)
    trial = ticks["trial"][sel]
    if len(t) == 0:
        return raw, t
    new_trial = np.flatnonzero(np.diff(trial) != 0) + 1
    timeline = t.copy()
    offset = 0.0
    bounds = [0, *new_trial.tolist(), len(t)]
    for a, b in zip(bounds[:-1], bounds[1:]):
        timeline[a:b] = t[a:b] - t[a] + offset
        offset = timeline[b - 1] + 1.0 / TICK_RATE
    ok = np.all(np.isfinite(raw), axis=1)
    return np.clip(raw[ok], -1.0, 1.0), timeline[ok]
