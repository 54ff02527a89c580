"""Whole simulated studies: each participant plays the task's full protocol, headless.

:func:`simulate` runs one participant per preset through :func:`adr.task.run_protocol` (training,
baseline, map build, ADR and ADR_s in the counterbalanced order), each in its own folder under
``out`` and its own process, on the task's virtual clock (faster than real time). The folders are
ordinary study folders: :func:`adr.analysis.analyze` reads them as it reads real ones.

Progress comes from the folders themselves: the parent counts the rows each participant's
``trials.csv`` has committed, so it needs nothing from the workers but their files.
"""

from __future__ import annotations

import os
import sys
import time
from concurrent.futures import FIRST_COMPLETED, ProcessPoolExecutor, wait
from dataclasses import dataclass
from pathlib import Path
from typing import Any
from collections.abc import Callable, Mapping, Sequence

from adr.sim.participant import ParticipantParams
from adr.sim.presets import PAPER_PRESETS, PRESETS, make_participant
from adr.task.logs import TRIALS_FILE, count_trials
from adr.task.targets import CONDITION_ORDERS

__all__ = [
    "DEMO_PRESETS",
    "Demo",
    "Planned",
    "Progress",
    "SimResult",
    "demo",
    "plan",
    "simulate",
    "simulate_one",
]

#: The demo's participants: the six of the paper's population, and "severe" past it.
DEMO_PRESETS: tuple[str, ...] = (*PAPER_PRESETS, "severe")


@dataclass(frozen=True)
class Planned:
    """One simulated participant to run: who, from which preset, with which seed, where, and
    the order of the remapped phases (with the rule that chose it).

    ``params`` is the person when it is not a preset (drawn from a population); ``preset`` is
    then its name.
    """

    participant: str
    preset: str
    seed: int
    folder: Path
    order: tuple[str, str] = ("ADR", "ADR_s")
    order_rule: str = ""
    params: ParticipantParams | None = None


@dataclass(frozen=True)
class SimResult:
    """How a simulated participant's run ended: each phase's status and the time it took."""

    planned: Planned
    phases: dict[str, str]
    seconds: float
    error: str | None = None


def plan(
    presets: Sequence[str | ParticipantParams], out: str | os.PathLike[str], *, seed: int = 0
) -> list[Planned]:
    """Participants for ``presets`` (names, or :class:`ParticipantParams` of people drawn with
    :func:`adr.sim.population.draw_population`): the preset's name as ID (``name-2``,
    ``name-3`` … for repeats), seed ``seed + i`` for the i-th, folder ``out/ID``, and the
    remapped order alternating with the position (the 1st, 3rd, … ADR first; the 2nd, 4th, …
    ADR_s first), so half start with each whatever the presets.

    Raises:
        ValueError: an unknown preset (the message lists them), or no presets.
    """
    if not presets:
        raise ValueError(f"no participants given; choose presets from {', '.join(PRESETS)}")
    unknown = [p for p in presets if not isinstance(p, ParticipantParams) and p not in PRESETS]
    if unknown:
        raise ValueError(
            f"unknown participant preset(s) {', '.join(map(repr, unknown))}; "
            f"choose from {', '.join(PRESETS)}"
        )
    seen: dict[str, int] = {}
    out_dir = Path(out)
    planned = []
    for i, who in enumerate(presets):
        params = who if isinstance(who, ParticipantParams) else None
        preset = who.name if isinstance(who, ParticipantParams) else who
        seen[preset] = seen.get(preset, 0) + 1
        pid = preset if seen[preset] == 1 else f"{preset}-{seen[preset]}"
        order = CONDITION_ORDERS[i % 2]
        rule = (
            f"alternating by position in the simulated study: participant {i + 1} of "
            f"{len(presets)} ({'odd' if i % 2 == 0 else 'even'} positions start with {order[0]})"
        )
        planned.append(Planned(pid, preset, seed + i, out_dir / pid, order, rule, params))
    return planned


def _task_options(p: Planned, options: Mapping[str, Any]) -> Any:
    from adr.task import TaskOptions

    return TaskOptions(participant=p.participant, seed=p.seed, order=p.order, **dict(options))


def simulate_one(
    p: Planned,
    options: Mapping[str, Any] | None = None,
    phases: Sequence[str] | None = None,
) -> SimResult:
    """Run (or resume) one participant's whole protocol in ``p.folder``, or only ``phases``
    of it (in protocol order, e.g. ``("training", "baseline")``)."""
    from adr.task import run_protocol

    start = time.perf_counter()
    source = make_participant(p.params or p.preset, seed=p.seed)
    run: dict[str, Any] = {"input": "simulated", "preset": p.preset, "participant_seed": p.seed}
    if p.params is not None:
        run.update(preset=None, participant_params=p.params.as_dict())
    try:
        status: dict[str, str] = {}
        for phase in phases or (None,):
            status = run_protocol(
                p.folder,
                _task_options(p, options or {}),
                source,
                phase=phase,
                headless=True,
                run=run,
                order_rule=p.order_rule,
            )
    except Exception as e:  # one participant's failure is reported, the others go on
        return SimResult(p, {}, time.perf_counter() - start, f"{type(e).__name__}: {e}")
    return SimResult(p, dict(status), time.perf_counter() - start)


def _bar(
    done: int,
    total: int,
    finished: int,
    count: int,
    elapsed: float,
    units: tuple[str, str] = ("trials", "participants"),
) -> str:
    width = 30
    frac = min(done / total, 1.0) if total else 1.0
    fill = int(round(frac * width))
    return (
        f"[{'#' * fill}{'.' * (width - fill)}] {frac:4.0%}  {done}/{total} {units[0]}, "
        f"{finished}/{count} {units[1]}, {elapsed:4.0f} s"
    )


class Progress:
    """Shows the bar: redrawn in place on a terminal, a line per 10 % elsewhere (a log), or
    each line handed to the caller's function. ``units`` names what the two counts count
    (``adr tune`` counts evaluations and stages)."""

    def __init__(
        self,
        progress: bool | Callable[[str], None],
        units: tuple[str, str] = ("trials", "participants"),
    ) -> None:
        self.sink = progress if callable(progress) else None
        self.tty = sys.stderr.isatty()
        self.last = -1
        self.units = units

    def show(self, done: int, total: int, finished: int, count: int, elapsed: float) -> None:
        line = _bar(done, total, finished, count, elapsed, self.units)
        if self.sink is not None:
            self.sink(line)
        elif self.tty:
            sys.stderr.write("\r" + line)
            sys.stderr.flush()
        elif (tenth := 10 * done // max(total, 1)) != self.last:
            self.last = tenth
            sys.stderr.write(line + "\n")
            sys.stderr.flush()

    def close(self) -> None:
        if self.sink is None and self.tty:
            sys.stderr.write("\n")


def simulate(
    presets: Sequence[str | ParticipantParams],
    out: str | os.PathLike[str],
    *,
    jobs: int = 1,
    seed: int = 0,
    options: Mapping[str, Any] | None = None,
    progress: bool | Callable[[str], None] = False,
    phases: Sequence[str] | None = None,
) -> list[SimResult]:
    """Simulate a study: one participant per preset, each through the whole protocol.

    Args:
        presets: preset names (see :data:`adr.sim.PRESETS`), or people as
            :class:`ParticipantParams` (e.g. :func:`adr.sim.population.draw_population`); a
            name given twice makes two participants.
        out: the folder for the participants' study folders (``out/ID``).
        jobs: participants run at the same time, each in its own process.
        seed: the first participant's seed (the i-th gets ``seed + i``): it seeds both the
            person model and the task's target orders.
        options: :class:`adr.task.TaskOptions` fields for every participant (e.g.
            ``{"timeout": 10.0}``); ``participant``, ``seed`` and ``order`` are set here.
        progress: True draws a progress bar on stderr; a function gets each bar line instead.
        phases: run only these phases (e.g. ``("training", "baseline")``); None: all.

    Returns:
        one :class:`SimResult` per participant, in the order given. A participant whose run
        failed has its ``error`` set; the others are unaffected.

    Raises:
        ValueError: unknown presets, bad options (checked before anything runs), bad ``jobs``.
    """
    if isinstance(jobs, bool) or not isinstance(jobs, int) or jobs < 1:
        raise ValueError(f"jobs must be a whole number >= 1, got {jobs!r}")
    planned = plan(presets, out, seed=seed)
    opts = dict(options or {})
    for key in ("participant", "seed", "order"):
        if key in opts:
            raise ValueError(f"options must not set {key!r}: it is set per participant")
    for p in planned:
        _task_options(p, opts)  # bad options fail now, not in a worker
    opts_first = _task_options(planned[0], opts)
    n_phase = opts_first.targets or 125
    per_person = sum(
        opts_first.training_targets if ph == "training" else n_phase
        for ph in (phases or ("training", "baseline", "ADR", "ADR_s"))
    )
    total = per_person * len(planned)
    Path(out).mkdir(parents=True, exist_ok=True)

    bar = Progress(progress) if progress else None
    start = time.perf_counter()
    results: dict[int, SimResult] = {}
    if jobs == 1 and bar is None:
        return [simulate_one(p, opts, phases) for p in planned]
    with ProcessPoolExecutor(max_workers=min(jobs, len(planned))) as pool:
        futures = {pool.submit(simulate_one, p, opts, phases): i for i, p in enumerate(planned)}
        pending = set(futures)
        while pending:
            finished, pending = wait(pending, timeout=0.25, return_when=FIRST_COMPLETED)
            for f in finished:
                results[futures[f]] = f.result()
            if bar is not None:
                done = sum(
                    per_person if i in results else count_trials(p.folder / TRIALS_FILE)
                    for i, p in enumerate(planned)
                )
                bar.show(done, total, len(results), len(planned), time.perf_counter() - start)
    if bar is not None:
        bar.close()
    return [results[i] for i in range(len(planned))]


@dataclass(frozen=True)
class Demo:
    """What :func:`demo` did: the simulations, the report, and how long each part took."""

    results: list[SimResult]
    report: Any  # adr.analysis.Report
    simulate_seconds: float
    analyze_seconds: float


def demo(
    out: str | os.PathLike[str],
    *,
    jobs: int | None = None,
    seed: int = 0,
    options: Mapping[str, Any] | None = None,
    progress: bool | Callable[[str], None] = False,
) -> Demo:
    """Simulate :data:`DEMO_PRESETS` through the whole protocol into ``out/participants`` and
    write the report into ``out/report``.

    Args:
        jobs: processes (default: the number of CPUs).
        seed, options, progress: as for :func:`simulate`.
    """
    from adr.analysis.report import analyze

    jobs = jobs or os.cpu_count() or 1
    root = Path(out)
    t0 = time.perf_counter()
    results = simulate(
        DEMO_PRESETS,
        root / "participants",
        jobs=jobs,
        seed=seed,
        options=options,
        progress=progress,
    )
    t1 = time.perf_counter()
    report = analyze([r.planned.folder for r in results], root / "report", jobs=jobs)
    t2 = time.perf_counter()
    return Demo(results, report, t1 - t0, t2 - t1)
