"""The study protocol: phases, the session loop, the map built after the baseline, resume.

A participant's study lives in one folder (see ``logs`` for the files)::

    training  (noADR, 25 targets drawn from the grid, not analysed)
    baseline  (noADR, all 125 targets)       -> map.npz, profile.json, reach.png
    ADR, ADR_s (125 targets each, in an order counterbalanced across participants)

:class:`Session` opens or resumes the folder; :class:`PhaseRunner` runs one phase one tick at a
time and is what both drivers use: :func:`run_phase` with ``headless=True`` ticks it on a
virtual 60 Hz clock as fast as the computer allows, a window (``window.TaskWindow``) ticks it
in real time and draws its :class:`TaskView`. Running the same protocol again on the same
folder resumes it: finished trials are kept, the interrupted one is repeated.
"""

from __future__ import annotations

import datetime as _dt
import os
import re
from dataclasses import asdict, dataclass, field
from typing import Any
from collections.abc import Callable, Mapping, Sequence

import numpy as np

from . import logs
from .conditions import ControllerFactory, make_controller
from .logs import CONDITION_OF_PHASE, PHASES, LogWriter, TrialKey
from .targets import (
    N_TARGETS,
    condition_order,
    derive_seed,
    presentation_order,
    target,
    training_draw,
)
from .trial import Trial, TrialConfig, finite_sample

__all__ = [
    "SESSION_FILE",
    "TICK_RATE",
    "PhaseRunner",
    "Session",
    "SessionMismatch",
    "TaskOptions",
    "TaskView",
    "baseline_samples",
    "run_phase",
    "run_protocol",
]

#: Ticks per second (the paper logged at 60 Hz).
TICK_RATE = 60.0
SESSION_FILE = "session.json"
MAP_FILE = "map.npz"
PROFILE_FILE = "profile.json"
REACH_FILE = "reach.png"
_FORMAT = "adr-task-session"
_VERSION = 1
_ID = re.compile(r"[A-Za-z0-9][A-Za-z0-9_.-]{0,63}")


class SessionMismatch(ValueError):
    """The folder holds a session that this command cannot continue (other options, ...)."""


def _now() -> str:
    return _dt.datetime.now(_dt.UTC).astimezone().isoformat(timespec="seconds")


@dataclass(frozen=True)
class TaskOptions:
    """Everything that decides what a participant is shown and how it is scored.

    A resumed session must have the same options (compared after :meth:`resolved`); the
    input device, the display and which phase to run may change between sittings.

    Attributes:
        participant: ID, letters, digits and ``_ . -`` (it goes into every log row).
        seed: seed of all presentation orders; None derives it from the participant ID.
        order: ("ADR", "ADR_s") or the reverse; None derives it from the participant ID
            (see :func:`adr.task.targets.condition_order`).
        position_tol, size_tol, hold, timeout, neutral_tol, twist_neutral_tol: the trial
            rules (see :class:`adr.task.trial.TrialConfig`).
        break_every: a break screen after every this many targets of a phase.
        training_targets: targets in the training phase.
        targets: targets in each of baseline, ADR and ADR_s: the first ones of each phase's
            order; None for all 125 (the protocol). Fewer are for pilots and tests.
        map_options: keyword options for :func:`adr.build_map` after the baseline.
    """

    participant: str
    seed: int | None = None
    order: tuple[str, str] | None = None
    # The trial rules, flat for the command line and the session file; defaults from TrialConfig.
    position_tol: float = TrialConfig.position_tol
    size_tol: float = TrialConfig.size_tol
    hold: float = TrialConfig.hold
    timeout: float = TrialConfig.timeout
    neutral_tol: float = TrialConfig.neutral_tol
    twist_neutral_tol: float = TrialConfig.twist_neutral_tol
    break_every: int = 25
    training_targets: int = 25
    targets: int | None = None
    map_options: Mapping[str, Any] = field(default_factory=dict)

    def __post_init__(self) -> None:
        if not isinstance(self.participant, str) or not _ID.fullmatch(self.participant):
            raise ValueError(
                f"participant ID must be 1-64 letters, digits, '_', '.' or '-' (starting with "
                f"a letter or digit), got {self.participant!r}"
            )
        self.trial_config()  # checks the rule values
        for name, lo, hi in (
            ("break_every", 1, None),
            ("training_targets", 1, N_TARGETS),
            ("targets", 1, N_TARGETS),
        ):
            v = getattr(self, name)
            if v is None and name == "targets":
                continue
            if isinstance(v, bool) or not isinstance(v, int) or v < lo or (hi and v > hi):
                raise ValueError(f"{name} must be a whole number in {lo}..{hi or 'inf'}, got {v!r}")
        if self.seed is not None and (
            isinstance(self.seed, bool) or not isinstance(self.seed, int) or self.seed < 0
        ):
            raise ValueError(f"seed must be a non-negative whole number, got {self.seed!r}")
        if self.order is not None:
            condition_order(self.participant, self.order)  # checks it

    def trial_config(self) -> TrialConfig:
        """The trial rules these options set."""
        return TrialConfig(
            position_tol=self.position_tol,
            size_tol=self.size_tol,
            hold=self.hold,
            timeout=self.timeout,
            neutral_tol=self.neutral_tol,
            twist_neutral_tol=self.twist_neutral_tol,
        )

    def resolved(self) -> dict[str, Any]:
        """The options as plain JSON data, with the seed and the order filled in."""
        d = asdict(self)
        d["seed"] = self.seed if self.seed is not None else derive_seed("seed", self.participant)
        d["order"] = list(condition_order(self.participant, self.order)[0])
        d["map_options"] = dict(self.map_options)
        return d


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
        self._f = open(os.path.join(folder, ".lock"), "a+")
        try:
            import fcntl
        except ImportError:  # not POSIX: no lock, as before
            return
        try:
            fcntl.flock(self._f.fileno(), fcntl.LOCK_EX | fcntl.LOCK_NB)
        except OSError:
            self._f.close()
            raise SessionMismatch(
                f"{folder}: another adr task is running on this folder; close it first"
            ) from None

    def release(self) -> None:
        self._f.close()  # closing drops the lock


class Session:
    """A participant's study folder, created or resumed.

    Args:
        folder: the study folder (created if missing).
        options: the protocol options.
        map_path: a map file to use for the ADR phases instead of one built from this
            folder's baseline (copied into the folder).
        run: facts about this sitting recorded in session.json's ``runs`` (input, display).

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
    ) -> None:
        self.folder = os.fspath(folder)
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
        self.repaired = logs.repair_logs(self.folder)
        self._done = self._count_done()
        self._writer = LogWriter(self.folder)  # creates the logs with their headers
        self.record["phases"] = {p: self.phase_status(p) for p in PHASES}
        self.record.setdefault("runs", []).append(
            {
                "started": _now(),
                "ended": None,
                "software": _software(),
                **run,
                "dropped_ticks_of_interrupted_trial": self.repaired["ticks_dropped"],
            }
        )
        self._save()
        if map_path is not None:
            self._adopt_map(map_path)
        elif os.path.exists(self.path(MAP_FILE)):
            self._load_map()
        elif self.phase_status("baseline") == "done":
            self._build_map()  # the baseline finished but the program stopped before the build

    def _new_record(self, resolved: dict[str, Any]) -> dict[str, Any]:
        order, source = condition_order(self.options.participant, self.options.order)
        return {
            "format": _FORMAT,
            "version": _VERSION,
            "software": _software(),
            "participant": self.options.participant,
            "options": resolved,
            "seeds": _phase_seeds(resolved["seed"]),
            "order": list(order),
            "order_source": source,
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
        diff = _describe_difference(record["options"], resolved)
        if diff:
            raise SessionMismatch(
                f"{self.folder} was started with other options, so it cannot be resumed with "
                "these (the sittings would not be comparable):\n  "
                + "\n  ".join(diff)
                + "\nrun the same command as before, or use a new --out folder"
            )
        if (
            record["seeds"] != _phase_seeds(resolved["seed"])
            or record["order"] != resolved["order"]
        ):
            raise ValueError(
                f"{where}: seeds or order do not match its own options; the file was edited by hand"
            )
        return record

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

    def _set_map(self, remap: Any, source: str) -> None:
        from adr.mapfile import map_checksum

        remap.save(self.path(MAP_FILE))
        logs.write_json(self.path(PROFILE_FILE), remap.profile.to_dict())
        from .figure import save_reach_figure

        save_reach_figure(remap.profile, self.path(REACH_FILE))
        self._remap = remap
        self.record["map_checksum"] = map_checksum(remap)
        self.record["map_source"] = source
        self._save()

    def _build_map(self) -> None:
        import adr

        xyz, t = baseline_samples(logs.read_ticks(self.path(logs.TICKS_FILE)))
        try:
            remap = adr.build_map(xyz, t, **self.options.map_options)
        except ValueError as e:
            raise ValueError(
                f"cannot build the map from the baseline in {self.folder}: {e}"
            ) from None
        self._set_map(remap, "baseline")

    def _load_map(self) -> None:
        import adr
        from adr.mapfile import map_checksum

        remap = adr.RemapSet.load(self.path(MAP_FILE))
        if self.record["map_checksum"] != map_checksum(remap):
            raise SessionMismatch(
                f"{self.path(MAP_FILE)} is not the map this session recorded (checksum "
                f"{map_checksum(remap)[:12]}..., expected "
                f"{str(self.record['map_checksum'])[:12]}...); it was replaced"
            )
        self._remap = remap

    def _adopt_map(self, map_path: str | os.PathLike[str]) -> None:
        import adr
        from adr.mapfile import map_checksum

        remap = adr.RemapSet.load(map_path)
        stored = self.record["map_checksum"]
        if stored is not None and stored != map_checksum(remap):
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


@dataclass(frozen=True)
class TaskView:
    """What the window shows at one moment (read-only snapshot of a :class:`PhaseRunner`).

    Attributes:
        phase, condition: where the study is; ``label`` is what the participant is told
            (the condition, or "Part n" when it is hidden).
        status: ``"break"`` (a screen waiting for a button or key), ``"running"``,
            ``"finished"`` or ``"stopped"``.
        state: the trial's state while running, else None.
        trial, n_trials: 0-based index of the current trial and the phase's length.
        target: the target (3,) while it is shown, else None.
        shown: the delivered command, i.e. where the dot is and its size (3,).
        on_target: whether the dot is within tolerance of the target.
        hold_progress: fraction of the hold done, [0, 1].
        message: text for a break screen or the neutral-start wait, else None.
        position_tol, size_tol: the tolerances, to draw the target's halo.
    """

    phase: str
    condition: str
    label: str
    status: str
    state: str | None
    trial: int
    n_trials: int
    target: np.ndarray | None
    shown: np.ndarray
    on_target: bool
    hold_progress: float
    message: str | None
    position_tol: float
    size_tol: float


class PhaseRunner:
    """Runs one phase of a session one tick at a time (the same code headless and windowed).

    Each tick: tell the source what is on screen (``observe``, if it has it), read the stick,
    turn the sample into a command with the phase's controller, advance the trial, keep the
    tick for the log. The runner's clock (the ``t`` given to :meth:`tick`) times everything;
    the time a source returns with its sample is not used. A finished trial is committed to the logs at once. After every
    ``break_every`` targets, and at the start, the runner waits in ``"break"`` until
    :meth:`resume` is called.

    Args:
        session: the open session.
        phase: one of :data:`PHASES`; its remaining trials are run.
        source: an :class:`adr.input.InputSource`.
        controller_factory: makes the condition's controller (default: the real conditions).
        hide_condition: tell the participant "Part n" instead of the condition's name.
    """

    def __init__(
        self,
        session: Session,
        phase: str,
        source: Any,
        *,
        controller_factory: ControllerFactory = make_controller,
        hide_condition: bool = False,
    ) -> None:
        if phase not in PHASES:
            raise ValueError(f"unknown phase {phase!r}; expected one of {PHASES}")
        self.session = session
        self.phase = phase
        self.condition = CONDITION_OF_PHASE[phase]
        if self.condition != "noADR" and session.remap is None:
            raise ValueError(
                f"phase {phase} needs a map: run the baseline first, or give a map file"
            )
        self.source = source
        self._observe = getattr(source, "observe", None)
        # ¬ADR always gets no map: its phases run before the map, and a ¬ADR phase run again
        # later must run as it did the first time.
        self.controller = controller_factory(
            self.condition, None if self.condition == "noADR" else session.remap
        )
        self.targets = session.targets(phase)
        self.index = session.done(phase)
        part = session.phases.index(phase) + 1
        self.label = (
            f"Part {part}"
            if hide_condition
            else {"noADR": "No remapping", "ADR": "ADR", "ADR_s": "ADR (smoothed)"}[self.condition]
        )
        if phase == "training":
            self.label = f"Practice ({self.label})" if not hide_condition else "Practice"
        self.status = "break" if self.index < len(self.targets) else "finished"
        self.stop_reason: str | None = None
        self._message: str | None = self._start_message()
        self._config = session.options.trial_config()
        self._trial: Trial | None = None
        self._key: TrialKey | None = None
        self._ticks: list[tuple[Any, ...]] = []
        self._shown = np.zeros(3)
        self._last_t = 0.0

    def _start_message(self) -> str:
        n = len(self.targets)
        if self.index == 0:
            return f"{self.label}: {n} targets. Press a button or key to start."
        return (
            f"{self.label}: continuing at target {self.index + 1} of {n}. "
            "Press a button or key to start."
        )

    # -- control ---------------------------------------------------------------------------

    def resume(self) -> None:
        """Leave a break screen and start the next trial."""
        if self.status != "break":
            return
        self.status = "running"
        self._message = None
        self._begin_trial()

    def stop(self, reason: str) -> None:
        """Stop the phase; the running trial is not logged (a resume repeats it)."""
        if self.status in ("finished", "stopped"):
            return
        self.status = "stopped"
        self.stop_reason = reason
        self._trial = None
        self._ticks = []

    def _begin_trial(self) -> None:
        tid = self.targets[self.index]
        tgt = target(tid)
        self._trial = Trial(tgt, self._config)
        self._key = TrialKey(
            self.session.options.participant,
            self.phase,
            self.condition,
            self.index,
            tid,
            (float(tgt[0]), float(tgt[1]), float(tgt[2])),
        )
        self._ticks = []

    def tick(self, t: float) -> None:
        """Run one tick at clock time ``t`` (seconds, not going back); nothing during a break."""
        if self.status != "running":
            return
        trial = self._trial
        assert trial is not None and self._key is not None
        self._last_t = t
        if self._observe is not None:
            self._observe(
                t, trial.target.copy() if trial.target_shown else None, self._shown.copy()
            )
        _, u = self.source.read()
        if u is None and getattr(self.source, "finished", False):
            self.stop("the input source has no more samples")
            return
        raw = finite_sample(u)
        if trial.state == "waiting_neutral" and trial.is_neutral(raw):
            # The trial's clock starts on this tick: forget the trial before, with the stick
            # at neutral, so the interlock releases at once (no snap; see docs/definitions.md).
            reset = getattr(self.controller, "reset", None)
            if callable(reset):
                reset()
        cmd = np.asarray(self.controller.step(raw, t), dtype=np.float64)
        state = trial.update(t, raw, cmd)
        fault = bool(getattr(self.controller.state, "fault", False))
        self._ticks.append((t, None if raw is None else raw.tolist(), cmd.tolist(), state, fault))
        self._shown = cmd
        if trial.finished:
            self.session.commit_trial(self._key, self._ticks, trial)
            self._after_trial()

    def _after_trial(self) -> None:
        self.index += 1
        n = len(self.targets)
        self._trial = None
        if self.index >= n:
            self.status = "finished"
            self._message = f"{self.label} is complete. Thank you!"
        elif self.index % self.session.options.break_every == 0:
            self.status = "break"
            self._message = (
                f"{self.index} of {n} targets done. Take a rest; press a "
                "button or key when you are ready to go on."
            )
        else:
            self._begin_trial()

    # -- what to draw ----------------------------------------------------------------------

    def view(self, t: float | None = None) -> TaskView:
        """A snapshot of what to show at clock time ``t`` (default: the last tick's time)."""
        t = self._last_t if t is None else t
        trial = self._trial if self.status == "running" else None
        message = self._message
        shown_target = None
        on_target = False
        progress = 0.0
        if trial is not None:
            if trial.target_shown:
                shown_target = trial.target.copy()
                on_target = trial.state == "holding"
                progress = trial.hold_progress(t)
            else:
                message = (
                    "Return the stick to the centre: the next target appears when it is there."
                )
        return TaskView(
            phase=self.phase,
            condition=self.condition,
            label=self.label,
            status=self.status,
            state=None if trial is None else trial.state,
            trial=self.index,
            n_trials=len(self.targets),
            target=shown_target,
            shown=self._shown.copy(),
            on_target=on_target,
            hold_progress=progress,
            message=message,
            position_tol=self._config.position_tol,
            size_tol=self._config.size_tol,
        )


def run_phase(
    session: Session,
    phase: str,
    source: Any,
    *,
    headless: bool = True,
    window: Any = None,
    controller_factory: ControllerFactory = make_controller,
    hide_condition: bool = False,
) -> PhaseRunner:
    """Run the remaining trials of one phase.

    Args:
        session, phase, source, controller_factory, hide_condition: see :class:`PhaseRunner`.
        headless: tick on a virtual clock, t = k / 60 s, as fast as possible; break screens
            continue at once. False: ``window`` (a ``window.TaskWindow``) runs it in real time.

    Returns:
        the runner, whose ``status`` is ``"finished"`` or ``"stopped"`` (with
        ``stop_reason``: the source ran out, or the window was closed).
    """
    runner = PhaseRunner(
        session, phase, source, controller_factory=controller_factory, hide_condition=hide_condition
    )
    if not headless:
        if window is None:
            raise ValueError("a windowed run needs a window (adr.task.window.TaskWindow)")
        window.run(runner)
        return runner
    k = 0
    while runner.status in ("break", "running"):
        if runner.status == "break":
            runner.resume()
            continue
        runner.tick(k / TICK_RATE)
        k += 1
    return runner


def run_protocol(
    folder: str | os.PathLike[str],
    options: TaskOptions,
    source: Any,
    *,
    phase: str | None = None,
    headless: bool = True,
    window: Any = None,
    map_path: str | os.PathLike[str] | None = None,
    controller_factory: ControllerFactory = make_controller,
    hide_condition: bool = False,
    run: Mapping[str, Any] | None = None,
    report: Callable[[str], None] | None = None,
) -> dict[str, str]:
    """Run (or resume) a participant's protocol, or one phase of it, in ``folder``.

    Phases already done are skipped; the map is built as soon as the baseline is done.

    Args:
        folder, options, map_path: see :class:`Session`.
        source: where the stick samples come from (an :class:`adr.input.InputSource`).
        phase: run only this phase; None runs every phase that is not done, in order.
        headless, window, controller_factory, hide_condition: see :func:`run_phase`.
        run: facts about this sitting to record (input device, display).
        report: called with a line of progress text (phase started, map built, stopped).

    Returns:
        each phase's status afterwards (``"done"``, ``"partial"``, ``"pending"``).

    Raises:
        SessionMismatch: the folder cannot be resumed with these options.
        ValueError: a damaged log (file and line named), or an ADR phase without a map.
    """
    say = report or (lambda text: None)
    if phase is not None and phase not in PHASES:
        raise ValueError(f"unknown phase {phase!r}; expected one of {', '.join(PHASES)}")
    info = {
        "phase": phase or "all",
        "headless": headless,
        "hide_condition": hide_condition,
        **dict(run or {}),
    }
    with Session(folder, options, map_path=map_path, run=info) as session:
        if session.resumed:
            done = ", ".join(
                f"{p} {session.done(p)}/{len(session.targets(p))}" for p in session.phases
            )
            say(f"resuming {session.folder}: {done}")
        if session.repaired["ticks_dropped"]:
            say("the interrupted trial's ticks were dropped; it will be repeated")
        todo = [
            p
            for p in session.phases
            if (phase is None or p == phase) and session.phase_status(p) != "done"
        ]
        if not todo:
            say(f"nothing to do: {phase or 'every phase'} is already complete")
        for p in todo:
            had_map = session.remap is not None
            say(
                f"{p}: {len(session.targets(p)) - session.done(p)} targets "
                f"(condition {CONDITION_OF_PHASE[p]})"
            )
            runner = run_phase(
                session,
                p,
                source,
                headless=headless,
                window=window,
                controller_factory=controller_factory,
                hide_condition=hide_condition,
            )
            if session.remap is not None and not had_map:
                say(f"map built from the baseline: {session.remap!r}")
            if runner.status == "stopped":
                say(f"{p} stopped: {runner.stop_reason}; run the same command to resume")
                session.result = f"stopped: {runner.stop_reason}"
                break
        else:
            session.result = "completed"
        return {p: session.phase_status(p) for p in PHASES}
