"""The study protocol: phases, the session loop, the map built after the baseline, resume.

A participant's study lives in one folder (see ``logs`` for the files)::

    training  (noADR, 25 targets drawn from the grid, not analysed)
    baseline  (noADR, all 125 targets)       -> map.npz, profile.json, reach.png
    ADR, ADR_s (125 targets each, in an order counterbalanced across participants)

:class:`~adr.task.session.Session` opens or resumes the folder; :class:`PhaseRunner` runs one
phase one tick at a time and is what both drivers use: :func:`run_phase` with ``headless=True``
ticks it on a virtual 60 Hz clock as fast as the computer allows, a window
(``window.TaskWindow``) ticks it in real time and draws its :class:`TaskView`. Running the same
protocol again on the same folder resumes it: finished trials are kept, the interrupted one is
repeated.
"""

from __future__ import annotations

import os
from dataclasses import dataclass
from typing import Any
from collections.abc import Callable, Mapping

import numpy as np

from .conditions import ControllerFactory, make_controller
from .logs import CONDITION_OF_PHASE, PHASES, TrialKey
from .options import TaskOptions
from .session import SESSION_FILE, TICK_RATE, Session, SessionMismatch, baseline_samples
from .targets import target
from .trial import Trial, finite_sample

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
        """Leave a break screen and start the next trial.

        A source with a ``rest()`` method (a simulated participant) is told that the break
        screen was up, as a person sees it.
        """
        if self.status != "break":
            return
        rest = getattr(self.source, "rest", None)
        if callable(rest):
            rest()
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
    order_rule: str | None = None,
) -> dict[str, str]:
    """Run (or resume) a participant's protocol, or one phase of it, in ``folder``.

    Phases already done are skipped; the map is built as soon as the baseline is done.

    Args:
        folder, options, map_path, order_rule: see :class:`Session`.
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
    with Session(folder, options, map_path=map_path, run=info, order_rule=order_rule) as session:
        if session.resumed:
            done = ", ".join(
                f"{p} {session.done(p)}/{len(session.targets(p))}" for p in session.phases
            )
            say(f"resuming {session.folder}: {done}")
        repaired = session.repaired
        if repaired["ticks_dropped"] or repaired["trials_dropped"]:
            which = repaired["interrupted"]
            say(
                f"dropped {repaired['ticks_dropped']} tick rows and {repaired['trials_dropped']} "
                "cut-off trial rows of the interrupted trial"
                + (f" ({which[0]} trial {which[1]})" if which else "")
                + f", which will be repeated; copies kept in {', '.join(repaired['backups'])}"
            )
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
                for w in session.warnings:
                    say(f"warning: {w}")
            if runner.status == "stopped":
                say(f"{p} stopped: {runner.stop_reason}; run the same command to resume")
                session.result = f"stopped: {runner.stop_reason}"
                break
        else:
            session.result = "completed"
        return {p: session.phase_status(p) for p in PHASES}
