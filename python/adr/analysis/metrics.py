"""The study's metrics: per-target change in completion, path length change, time to first reach.

Each remapped condition (ADR, ADR_s) is compared with ¬ADR (the baseline), target by target:

- **colour** (:func:`colour`): green = reached only with the remapping, blue = with both, red =
  only without (the remapping lost it), gray = with neither. "Reached" means completed (the dot
  held on the target for the whole hold time) unless ``outcome="reached"`` is asked for, which
  counts a first entry within tolerance.
- **path length change**, for the blue targets only (reached both ways, so the paths do the same
  job): remapped minus ¬ADR, on the delivered command path and on the raw stick path (the
  person's effort).
- **time to first reach**: mean ± sd (sample sd, ddof = 1) over the trials that reached their
  target, and a two-sided Welch t-test (unequal variances, ``scipy.stats.ttest_ind(...,
  equal_var=False)``) of each remapped condition against ¬ADR: t > 0 means slower remapped.

A target presented more than once in a condition (a repeated trial) counts as reached if any of
its trials reached it; its path lengths and times are the means over its reaching trials.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import NDArray

from adr.analysis.load import Problem, Study
from adr.task.targets import LEVELS as _TASK_LEVELS

__all__ = [
    "COLOURS",
    "LEVELS",
    "OUTCOMES",
    "REFERENCE",
    "REMAPPED",
    "ParticipantAnalysis",
    "PathChange",
    "Tally",
    "TargetComparison",
    "TargetResult",
    "TimeStats",
    "TimeTest",
    "analyse_study",
    "colour",
    "compare_targets",
    "path_change",
    "per_target",
    "tally",
    "target_levels",
    "time_stats",
    "time_test",
    "times_to_first_reach",
]

REFERENCE = "noADR"
REMAPPED: tuple[str, ...] = ("ADR", "ADR_s")
COLOURS: tuple[str, ...] = ("green", "blue", "red", "gray")
OUTCOMES: tuple[str, ...] = ("completed", "reached")
#: Target grid levels per axis (the task's); target_id = 25 iz + 5 iy + ix.
LEVELS: tuple[float, ...] = tuple(float(v) for v in _TASK_LEVELS)


def target_levels(target_id: int) -> tuple[int, int, int]:
    """(ix, iy, iz) grid indices of a target."""
    return target_id % 5, (target_id // 5) % 5, target_id // 25


def colour(before: bool, after: bool) -> str:
    """The effect of remapping on one target: reached before (¬ADR) and/or after."""
    if after:
        return "blue" if before else "green"
    return "red" if before else "gray"


# --------------------------------------------------------------------------------------------
# Per target


@dataclass(frozen=True)
class TargetResult:
    """One target in one condition.

    Attributes:
        target_id: 0..124.
        n_trials: trials that presented it.
        success: reached by the chosen outcome in at least one of them.
        path_length, raw_path_length: means over its successful trials (NaN if none).
        time_to_first_reach: mean over its trials that reached it (NaN if none).
    """

    target_id: int
    n_trials: int
    success: bool
    path_length: float
    raw_path_length: float
    time_to_first_reach: float


def _success(trials: dict[str, NDArray[Any]], outcome: str) -> NDArray[np.bool_]:
    if outcome not in OUTCOMES:
        raise ValueError(f"outcome must be one of {OUTCOMES}, got {outcome!r}")
    if outcome == "completed":
        return trials["completed"].astype(bool)
    return np.isfinite(trials["time_to_first_reach"])


def _mean(a: NDArray[np.float64]) -> float:
    a = a[np.isfinite(a)]
    return float(a.mean()) if a.size else math.nan


def per_target(
    trials: dict[str, NDArray[Any]], condition: str, *, outcome: str = "completed"
) -> dict[int, TargetResult]:
    """Every target presented in ``condition``, keyed by target_id."""
    if not trials or "condition" not in trials:
        return {}
    rows = trials["condition"] == condition
    ok = _success(trials, outcome) & rows
    out: dict[int, TargetResult] = {}
    ids = trials["target_id"]
    for tid in np.unique(ids[rows]).tolist():
        mine = rows & (ids == tid)
        good = ok & (ids == tid)
        out[tid] = TargetResult(
            target_id=tid,
            n_trials=int(mine.sum()),
            success=bool(good.any()),
            path_length=_mean(trials["path_length"][good]),
            raw_path_length=_mean(trials["raw_path_length"][good]),
            time_to_first_reach=_mean(trials["time_to_first_reach"][mine]),
        )
    return out


@dataclass(frozen=True)
class TargetComparison:
    """One target under a remapped condition against ¬ADR.

    ``path_change`` and ``raw_path_change`` are remapped minus ¬ADR for blue targets, NaN
    otherwise; ``*_relative`` are the same as fractions of the ¬ADR path.
    """

    target_id: int
    condition: str
    colour: str
    before: TargetResult
    after: TargetResult

    @property
    def path_change(self) -> float:
        return self._change("path_length")

    @property
    def raw_path_change(self) -> float:
        return self._change("raw_path_length")

    @property
    def path_change_relative(self) -> float:
        return self._relative("path_length")

    @property
    def raw_path_change_relative(self) -> float:
        return self._relative("raw_path_length")

    def _change(self, name: str) -> float:
        if self.colour != "blue":
            return math.nan
        return getattr(self.after, name) - getattr(self.before, name)

    def _relative(self, name: str) -> float:
        base = getattr(self.before, name)
        if self.colour != "blue" or not base > 0.0:
            return math.nan
        return getattr(self.after, name) / base - 1.0


def compare_targets(
    before: dict[int, TargetResult], after: dict[int, TargetResult], condition: str
) -> list[TargetComparison]:
    """Targets presented in both conditions, in target_id order, each with its colour."""
    return [
        TargetComparison(
            tid, condition, colour(before[tid].success, after[tid].success), before[tid], after[tid]
        )
        for tid in sorted(set(before) & set(after))
    ]


# --------------------------------------------------------------------------------------------
# Per participant and condition


@dataclass(frozen=True)
class Tally:
    """Counts of each colour (a row of the paper's Table I), plus the targets not compared
    (presented in only one of the two conditions, or in neither)."""

    participant: str
    condition: str
    green: int
    blue: int
    red: int
    gray: int
    not_compared: int

    @property
    def compared(self) -> int:
        return self.green + self.blue + self.red + self.gray


def tally(
    comparisons: list[TargetComparison], participant: str, condition: str, n_targets: int = 125
) -> Tally:
    """Table I row of one participant and condition."""
    counts = {c: 0 for c in COLOURS}
    for cmp in comparisons:
        counts[cmp.colour] += 1
    return Tally(participant, condition, not_compared=n_targets - len(comparisons), **counts)


@dataclass(frozen=True)
class PathChange:
    """Path length change over the blue targets (remapped minus ¬ADR, control units).

    ``by_twist`` holds, per twist level index 0..4, (n, mean delivered change, mean raw change).
    """

    participant: str
    condition: str
    n: int
    delivered_mean: float
    delivered_sd: float
    raw_mean: float
    raw_sd: float
    delivered_relative: float
    raw_relative: float
    by_twist: tuple[tuple[int, float, float], ...]


def _sd(a: NDArray[np.float64]) -> float:
    return float(np.std(a, ddof=1)) if a.size >= 2 else math.nan


def path_change(
    comparisons: list[TargetComparison], participant: str, condition: str
) -> PathChange:
    """Summary of the path length change over the targets reached in both conditions."""
    blue = [c for c in comparisons if c.colour == "blue"]
    d = np.array([c.path_change for c in blue], dtype=np.float64)
    r = np.array([c.raw_path_change for c in blue], dtype=np.float64)
    dr = np.array([c.path_change_relative for c in blue], dtype=np.float64)
    rr = np.array([c.raw_path_change_relative for c in blue], dtype=np.float64)
    iz = np.array([target_levels(c.target_id)[2] for c in blue], dtype=np.int64)
    by = tuple(
        (int((iz == k).sum()), _mean(d[iz == k]), _mean(r[iz == k])) for k in range(len(LEVELS))
    )
    return PathChange(
        participant,
        condition,
        len(blue),
        _mean(d),
        _sd(d),
        _mean(r),
        _sd(r),
        _mean(dr),
        _mean(rr),
        by,
    )


@dataclass(frozen=True)
class TimeStats:
    """Time to first reach over the trials of a condition that reached their target (s)."""

    participant: str
    condition: str
    n: int
    mean: float
    sd: float


@dataclass(frozen=True)
class TimeTest:
    """Two-sided Welch t-test of a remapped condition's times against ¬ADR's.

    ``t`` is positive when the remapped condition is slower; ``df`` is Welch–Satterthwaite's.
    """

    participant: str
    condition: str
    t: float
    p: float
    df: float
    n_reference: int
    n_condition: int
    test: str = "Welch's t-test (unequal variances), two-sided"

    @property
    def stars(self) -> str:
        """'***' p < 0.001, '**' p < 0.01, '*' p < 0.05, 'n.s.' otherwise."""
        if not math.isfinite(self.p):
            return ""
        for cut, mark in ((0.001, "***"), (0.01, "**"), (0.05, "*")):
            if self.p < cut:
                return mark
        return "n.s."


def times_to_first_reach(trials: dict[str, NDArray[Any]], condition: str) -> NDArray[np.float64]:
    """Times to first reach (s) of the trials of ``condition`` that reached their target."""
    if not trials or "condition" not in trials:
        return np.zeros(0)
    t = trials["time_to_first_reach"][trials["condition"] == condition]
    return t[np.isfinite(t)]


def time_stats(times: NDArray[np.float64], participant: str, condition: str) -> TimeStats:
    return TimeStats(participant, condition, int(times.size), _mean(times), _sd(times))


def time_test(
    reference: NDArray[np.float64], other: NDArray[np.float64], participant: str, condition: str
) -> TimeTest | None:
    """Welch's two-sided t-test of ``other`` against ``reference``; None when undefined
    (fewer than 2 values in either, or no variance in both)."""
    if reference.size < 2 or other.size < 2:
        return None
    if np.ptp(reference) == 0.0 and np.ptp(other) == 0.0:
        return None
    from scipy import stats  # SciPy loads only when a test is run, not for the command line

    res = stats.ttest_ind(other, reference, equal_var=False)
    return TimeTest(
        participant,
        condition,
        float(res.statistic),
        float(res.pvalue),
        float(res.df),
        int(reference.size),
        int(other.size),
    )


@dataclass
class ParticipantAnalysis:
    """Everything computed for one participant.

    Attributes:
        study: what was read.
        outcome: "completed" or "reached", what counts as reaching a target.
        targets: per condition, target_id -> :class:`TargetResult`.
        comparisons: per remapped condition with data in both, the per-target comparison.
        tallies, paths, tests: per remapped condition (only those that could be computed).
        times: per condition with any reaching trial.
        problems: what could not be computed (besides the study's reading problems).
    """

    study: Study
    outcome: str
    targets: dict[str, dict[int, TargetResult]] = field(default_factory=dict)
    comparisons: dict[str, list[TargetComparison]] = field(default_factory=dict)
    tallies: dict[str, Tally] = field(default_factory=dict)
    paths: dict[str, PathChange] = field(default_factory=dict)
    times: dict[str, TimeStats] = field(default_factory=dict)
    tests: dict[str, TimeTest] = field(default_factory=dict)
    problems: list[Problem] = field(default_factory=list)

    @property
    def participant(self) -> str:
        return self.study.participant

    def note(self, what: str, message: str) -> None:
        self.problems.append(Problem(self.participant, what, message))


def analyse_study(study: Study, *, outcome: str = "completed") -> ParticipantAnalysis:
    """All metrics of one study; what cannot be computed is recorded, not raised."""
    if outcome not in OUTCOMES:
        raise ValueError(f"outcome must be one of {OUTCOMES}, got {outcome!r}")
    pa = ParticipantAnalysis(study=study, outcome=outcome)
    who = study.participant
    present = study.conditions()
    for cond in present:
        pa.targets[cond] = per_target(study.trials, cond, outcome=outcome)
        times = times_to_first_reach(study.trials, cond)
        if times.size:
            pa.times[cond] = time_stats(times, who, cond)
    ref_times = times_to_first_reach(study.trials, REFERENCE)
    for cond in REMAPPED:
        if cond not in present:
            continue  # the study's reading problems already say it was not run
        if REFERENCE not in present:
            pa.note(
                cond,
                "no ¬ADR (baseline) trials to compare with: no colours, path or time comparison",
            )
            continue
        cmp = compare_targets(pa.targets[REFERENCE], pa.targets[cond], cond)
        if not cmp:
            pa.note(
                cond,
                "no target was presented in both ¬ADR and this condition: no "
                "colours or path length change",
            )
        else:
            pa.comparisons[cond] = cmp
            pa.tallies[cond] = tally(cmp, who, cond)
            pa.paths[cond] = path_change(cmp, who, cond)
            if pa.paths[cond].n == 0:
                pa.note(cond, "no target was reached in both conditions: no path length change")
        # The times compare trials, not targets: they need no target in common.
        test = time_test(ref_times, times_to_first_reach(study.trials, cond), who, cond)
        if test is None:
            pa.note(
                cond,
                f"time-to-first-reach t-test undefined (needs at least 2 reaching "
                f"trials in each condition with some spread; have "
                f"{ref_times.size} in ¬ADR and "
                f"{times_to_first_reach(study.trials, cond).size} in {cond})",
            )
        else:
            pa.tests[cond] = test
    return pa
