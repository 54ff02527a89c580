"""Evaluate one candidate: a short block of the center-out task, played by a simulated person.

:func:`evaluate` builds the candidate's map from the person's **recorded** baseline (the
candidate's build options, the engine's defaults for the rest), runs it through
:class:`adr.Remapper` with the candidate's runtime options, and lets the simulated person play
one block of the task's ADR phase with it; the block is scored by the analysis's own
per-target results (:mod:`adr.tune.objective`).

**Warm-up.** A person who sits down for a block has practised the task first, as in the study's
protocol. So a fresh :class:`adr.sim.SimulatedParticipant` (seeded by ``seed``) first plays the
task's training phase, ``warmup`` targets under ¬ADR (the identity map), which takes it past
most of its practice curve and teaches its internal model the plain stick. The block is then
played by a copy of that warmed-up person: it meets the candidate's map for the first time at
the block's first target and adapts to it during the block, as a person trying a new map would.

**Common random numbers.** ``seed`` sets the task's presentation orders (the block is the first
``targets`` of the ADR phase's order for that seed) and every random stream of the person, and
every candidate with the same seed starts from the same warmed-up person (kept per process):
two candidates evaluated with one seed differ only by their options.

Everything runs through the task's own code (:func:`adr.task.run_phase` on a
:class:`adr.task.Session` in a temporary folder, which is removed afterwards).
"""

from __future__ import annotations

import copy
import functools
import os
import tempfile
import time
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from adr.sim.participant import ParticipantParams, SimulatedParticipant
from adr.task.options import TaskOptions
from adr.tune.objective import Measures, measure
from adr.tune.space import Candidate

__all__ = ["BlockResult", "BlockSettings", "evaluate", "read_baseline"]

Baseline = tuple[NDArray[np.float64], NDArray[np.float64]]

# The block is logged as the ADR phase of a throwaway session.
_PHASE = "ADR"
_ID = "tune"


@dataclass(frozen=True)
class BlockSettings:
    """How a candidate is tried.

    Attributes:
        targets: targets in the scored block (the first of the ADR phase's order).
        warmup: training targets under ¬ADR before it.
        task: other :class:`adr.task.TaskOptions` fields (trial rules such as ``timeout``).
    """

    targets: int = 25
    warmup: int = 25
    task: Mapping[str, Any] = field(default_factory=dict)

    def options(self, seed: int) -> TaskOptions:
        """The task options of a block with this seed.

        Raises:
            ValueError: a bad number of targets or a bad trial rule.
        """
        return TaskOptions(
            participant=_ID,
            seed=seed,
            order=(_PHASE, "ADR_s"),
            targets=self.targets,
            training_targets=self.warmup,
            **dict(self.task),
        )


@dataclass(frozen=True)
class BlockResult:
    """One candidate's block.

    Attributes:
        seed: the block's seed.
        measures: its measures and objective; None when the map could not be built.
        error: why the map could not be built (the engine's message), else None.
        seconds: wall time of the evaluation.
        targets: the block's target ids in the order shown (empty when not run).
    """

    seed: int
    measures: Measures | None
    error: str | None
    seconds: float
    targets: tuple[int, ...] = ()

    @property
    def objective(self) -> float:
        """The block's objective J, NaN when the map could not be built."""
        return float("nan") if self.measures is None else self.measures.objective


def read_baseline(study_dir: str | os.PathLike[str]) -> Baseline:
    """The recorded baseline of a study folder, ``(xyz, t)`` as :func:`adr.task.baseline_samples`
    gives it.

    Raises:
        ValueError: no such folder, no ticks.csv, or no baseline samples in it.
    """
    from adr.task import baseline_samples, read_ticks

    folder = Path(study_dir)
    if not folder.is_dir():
        raise ValueError(f"{folder}: no such study folder")
    ticks = folder / "ticks.csv"
    if not ticks.is_file():
        raise ValueError(f"{folder}: no ticks.csv, so no recorded baseline to build maps from")
    xyz, t = baseline_samples(read_ticks(ticks))
    if len(t) == 0:
        raise ValueError(f"{ticks}: no baseline samples; run the baseline phase first")
    return xyz, t


def _warmed_up(
    person: ParticipantParams, seed: int, settings: BlockSettings
) -> SimulatedParticipant:
    """A copy of the person after the warm-up (made once per person, seed and settings)."""
    key = (settings.targets, settings.warmup, tuple(sorted(dict(settings.task).items())))
    return copy.deepcopy(_warm_up(person, seed, key))


@functools.lru_cache(maxsize=16)
def _warm_up(person: ParticipantParams, seed: int, key: tuple[Any, ...]) -> SimulatedParticipant:
    from adr.task import Session, run_phase

    targets, warmup, task = key
    settings = BlockSettings(targets=targets, warmup=warmup, task=dict(task))
    source = SimulatedParticipant(person, seed=seed)
    with tempfile.TemporaryDirectory(prefix="adr-tune-") as tmp:
        with Session(tmp, settings.options(seed)) as session:
            run_phase(session, "training", source)
    return source


def _controller(runtime_options: Mapping[str, Any], condition: str, remap: Any) -> Any:
    from adr.runtime import Remapper
    from adr.task import make_controller

    if condition == "noADR":
        return make_controller(condition, remap)
    return Remapper(remap, **dict(runtime_options))


def evaluate(
    person: ParticipantParams,
    baseline: Baseline,
    candidate: Candidate,
    seed: int,
    settings: BlockSettings | None = None,
) -> BlockResult:
    """Try one candidate: build its map, run one block with it, score the block.

    Args:
        person: the simulated person (a fitted one for ``adr tune``).
        baseline: the person's recorded baseline samples ``(xyz, t)`` (:func:`read_baseline`).
        candidate: the options (:func:`adr.tune.space.decode` gives them).
        seed: the block's seed (see the module docstring: common random numbers).
        settings: the block's size, warm-up and trial rules (default :class:`BlockSettings`).

    Returns:
        the block's result; a map the engine refuses to build (e.g. an omission threshold that
        leaves too few samples) is a result with ``error`` set, not an exception.

    Raises:
        ValueError: bad runtime options or settings (the engine's message).
    """
    import adr
    from adr.analysis.load import load_study
    from adr.task import Session, run_phase

    start = time.perf_counter()
    settings = settings or BlockSettings()
    options = settings.options(seed)
    xyz, t = baseline
    try:
        remap = adr.build_map(xyz, t, **candidate.map_options)
    except ValueError as e:
        return BlockResult(seed, None, str(e), time.perf_counter() - start)
    factory = functools.partial(_controller, candidate.runtime_options)
    factory("ADR", remap)  # bad runtime options fail here, before the block
    person_now = _warmed_up(person, seed, settings)
    with tempfile.TemporaryDirectory(prefix="adr-tune-") as tmp:
        map_path = os.path.join(tmp, "candidate.npz")
        remap.save(map_path)
        folder = os.path.join(tmp, "block")
        with Session(folder, options, map_path=map_path) as session:
            run_phase(session, _PHASE, person_now, controller_factory=factory)
        study = load_study(folder)
    m = measure(study.trials, _PHASE, options.timeout)
    shown = tuple(int(i) for i in study.trials["target_id"])
    return BlockResult(seed, m, None, time.perf_counter() - start, shown)
