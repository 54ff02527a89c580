"""The study's metrics: per-target reaching, effort and time to first reach, compared paired.

Each remapped condition (ADR, ADR_s) is compared with ¬ADR (the baseline), target by target;
every condition shows the same targets, so every comparison is paired by target:

- **colour** (:func:`colour`): green = reached only with the remapping, blue = with both, red =
  only without (the remapping lost it), gray = with neither. "Reached" means completed (the dot
  held on the target for the whole hold time) unless ``outcome="reached"`` is asked for, which
  counts a first entry within tolerance. The tally's test is the exact McNemar test of green
  against red (the discordant targets).
- **effort** (:class:`Effort`), over the blue targets: the stick's raw path in the reach phase
  (from the trial's start to the first entry within tolerance) is the primary measure, as the
  per-target relative change remapped / ¬ADR − 1, its median with a bootstrap 95 % CI and a
  Wilcoxon signed-rank test of the differences; the delivered command's reach path is
  secondary (no test). Both are also given per twist level. The hold phase is left out: the
  gain magnifies every tremor of a hold.
- **time to first reach** (:class:`PairedTime`), over the targets first reached in both
  conditions: the median paired difference (remapped − ¬ADR) with a bootstrap 95 % CI, a
  Wilcoxon signed-rank test of the differences and a paired t-test on log(time + 1/60 s) (the
  centre target is reached on the start tick, t = 0).
- **censored time** (:class:`CensoredTime`), over every target presented in both: a target not
  reached is censored at the trial's time limit; Kaplan–Meier curves per condition and a
  log-rank test stratified by target (so it stays paired).

A target presented more than once in a condition counts as reached if any of its trials reached
it; its path lengths and times are the means over its reaching trials. Whatever cannot be
computed is a :class:`adr.analysis.load.Problem` ("could not compute: why"), never a NaN.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import NDArray

from adr.analysis import stats
from adr.analysis.load import Problem, Study
from adr.task.targets import LEVELS as _TASK_LEVELS
from adr.task.trial import TrialConfig

__all__ = [
    "COLOURS",
    "LEVELS",
    "LOG_OFFSET",
    "OUTCOMES",
    "REFERENCE",
    "REMAPPED",
    "CensoredTime",
    "Effort",
    "GroupEffect",
    "PairedTime",
    "ParticipantAnalysis",
    "StatTest",
    "Tally",
    "TargetComparison",
    "TargetResult",
    "adjust",
    "analyse_study",
    "censored_time",
    "colour",
    "compare_targets",
    "effort",
    "group_effects",
    "paired_time",
    "per_target",
    "tally",
    "target_levels",
]

REFERENCE = "noADR"
REMAPPED: tuple[str, ...] = ("ADR", "ADR_s")
COLOURS: tuple[str, ...] = ("green", "blue", "red", "gray")
OUTCOMES: tuple[str, ...] = ("completed", "reached")
#: Target grid levels per axis (the task's); target_id = 25 iz + 5 iy + ix.
LEVELS: tuple[float, ...] = tuple(float(v) for v in _TASK_LEVELS)
#: Added to times before the log of the paired t-test: one 60 Hz tick.
LOG_OFFSET = 1.0 / 60.0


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
        path_length, raw_path_length: whole-trial paths, means over its successful trials.
        reach_path_length, raw_reach_path_length: reach-phase paths, the same way.
        time_to_first_reach: mean over its trials that reached it (NaN if none).
    """

    target_id: int
    n_trials: int
    success: bool
    path_length: float
    raw_path_length: float
    time_to_first_reach: float
    reach_path_length: float = math.nan
    raw_reach_path_length: float = math.nan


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
    nan = np.full(len(ids), math.nan)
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
            reach_path_length=_mean(trials.get("reach_path_length", nan)[good]),
            raw_reach_path_length=_mean(trials.get("raw_reach_path_length", nan)[good]),
        )
    return out


@dataclass(frozen=True)
class TargetComparison:
    """One target under a remapped condition against ¬ADR.

    The ``*_change`` properties are remapped minus ¬ADR for blue targets, NaN otherwise;
    ``*_relative`` the same as fractions of the ¬ADR value.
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
    def raw_reach_change(self) -> float:
        return self._change("raw_reach_path_length")

    @property
    def reach_change(self) -> float:
        return self._change("reach_path_length")

    @property
    def raw_reach_relative(self) -> float:
        return self._relative("raw_reach_path_length")

    @property
    def reach_relative(self) -> float:
        return self._relative("reach_path_length")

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
class StatTest:
    """One hypothesis test of a report; ``p_holm`` is set once the report's family is known.

    Attributes:
        participant: who ("all participants" for a group test).
        condition: the remapped condition compared with ¬ADR.
        measure: what was compared, e.g. "time to first reach".
        test: the test's name.
        statistic: its statistic (named in ``test``).
        p: two-sided p, uncorrected.
        n: the number of pairs (targets or participants) it used.
        p_holm: Holm-adjusted p over every test in the report (NaN until set).
    """

    participant: str
    condition: str
    measure: str
    test: str
    statistic: float
    p: float
    n: int
    p_holm: float = math.nan


@dataclass(frozen=True)
class Tally:
    """Counts of each colour (a row of the paper's Table I), plus the targets not compared
    (presented in only one of the two conditions, or in neither), and the exact McNemar p of
    green against red."""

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

    @property
    def mcnemar_p(self) -> float:
        return stats.mcnemar_exact(self.green, self.red)


def tally(
    comparisons: list[TargetComparison], participant: str, condition: str, n_targets: int = 125
) -> Tally:
    """Table I row of one participant and condition."""
    counts = {c: 0 for c in COLOURS}
    for cmp in comparisons:
        counts[cmp.colour] += 1
    return Tally(participant, condition, not_compared=n_targets - len(comparisons), **counts)


@dataclass(frozen=True)
class Effort:
    """Reach-phase path change over the blue targets (see the module docstring).

    Attributes:
        n: blue targets with both reach paths.
        raw: median relative change of the raw stick's reach path, with its CI.
        delivered: the same for the delivered command's reach path (secondary).
        raw_difference: median raw reach path difference (control units), with its CI.
        by_twist: per twist level 0..4: (n, median raw relative change, median delivered
            relative change), NaN where a level has no blue target.
    """

    n: int
    raw: stats.MedianCI
    delivered: stats.MedianCI | None
    raw_difference: stats.MedianCI
    by_twist: tuple[tuple[int, float, float], ...]


def _median(a: NDArray[np.float64]) -> float:
    a = a[np.isfinite(a)]
    return float(np.median(a)) if a.size else math.nan


def effort(comparisons: list[TargetComparison]) -> Effort | str:
    """The reach-phase effort change, or why it cannot be computed."""
    blue = [c for c in comparisons if c.colour == "blue"]
    rel = np.array([c.raw_reach_relative for c in blue], dtype=np.float64)
    ok = np.isfinite(rel)
    if not ok.any():
        if not blue:
            return "no target was reached in both conditions"
        return "no reach-phase raw path for the targets reached in both (older trials.csv?)"
    blue = [c for c, k in zip(blue, ok) if k]
    rel = rel[ok]
    drel = np.array([c.reach_relative for c in blue], dtype=np.float64)
    diff = np.array([c.raw_reach_change for c in blue], dtype=np.float64)
    iz = np.array([target_levels(c.target_id)[2] for c in blue])
    by = tuple(
        (int((iz == k).sum()), _median(rel[iz == k]), _median(drel[iz == k]))
        for k in range(len(LEVELS))
    )
    raw = stats.median_ci(rel)
    rdiff = stats.median_ci(diff)
    assert raw is not None and rdiff is not None
    return Effort(len(blue), raw, stats.median_ci(drel), rdiff, by)


@dataclass(frozen=True)
class PairedTime:
    """Time to first reach, paired per target over those first reached in both conditions.

    Attributes:
        n: targets reached in both.
        difference: median of remapped − ¬ADR (s) with its bootstrap CI.
        median_reference, median_condition: the conditions' median times (s) over them.
    """

    n: int
    difference: stats.MedianCI
    median_reference: float
    median_condition: float


def _first_reach(targets: dict[int, TargetResult]) -> dict[int, float]:
    return {
        tid: r.time_to_first_reach
        for tid, r in targets.items()
        if math.isfinite(r.time_to_first_reach)
    }


def paired_time(
    before: dict[int, TargetResult], after: dict[int, TargetResult]
) -> tuple[PairedTime, NDArray[np.float64], NDArray[np.float64]] | str:
    """The paired times (and the two time arrays), or why they cannot be computed."""
    a, b = _first_reach(before), _first_reach(after)
    common = sorted(set(a) & set(b))
    if not common:
        if not a or not b:
            which = "¬ADR" if not a else "the remapped condition"
            return f"no target was reached in {which} (every trial censored)"
        return "no target was reached in both conditions"
    ta = np.array([a[t] for t in common])
    tb = np.array([b[t] for t in common])
    ci = stats.median_ci(tb - ta)
    assert ci is not None
    return PairedTime(len(common), ci, float(np.median(ta)), float(np.median(tb))), ta, tb


@dataclass(frozen=True)
class CensoredTime:
    """Time to first reach with unreached targets censored at the time limit.

    Attributes:
        n: targets presented in both conditions.
        limit: the time limit (s) the unreached are censored at.
        reached_reference, reached_condition: targets reached in each.
        curve_reference, curve_condition: Kaplan–Meier ``(t, S(t))`` of each.
    """

    n: int
    limit: float
    reached_reference: int
    reached_condition: int
    curve_reference: tuple[NDArray[np.float64], NDArray[np.float64]]
    curve_condition: tuple[NDArray[np.float64], NDArray[np.float64]]


def censored_time(
    before: dict[int, TargetResult], after: dict[int, TargetResult], limit: float
) -> tuple[CensoredTime, tuple[float, float] | None]:
    """Kaplan–Meier curves and the stratified log-rank test (None when undefined)."""
    common = sorted(set(before) & set(after))
    times: list[float] = []
    events: list[bool] = []
    groups: list[int] = []
    for tid in common:
        for group, r in ((0, before[tid]), (1, after[tid])):
            hit = math.isfinite(r.time_to_first_reach)
            times.append(min(r.time_to_first_reach, limit) if hit else limit)
            events.append(hit)
            groups.append(group)
    t = np.array(times)
    e = np.array(events, dtype=bool)
    g = np.array(groups)
    strata = np.repeat(np.arange(len(common)), 2)
    res = CensoredTime(
        len(common),
        limit,
        int(e[g == 0].sum()),
        int(e[g == 1].sum()),
        stats.kaplan_meier(t[g == 0], e[g == 0]),
        stats.kaplan_meier(t[g == 1], e[g == 1]),
    )
    return res, stats.logrank(t, e, g, strata) if common else None


@dataclass
class ParticipantAnalysis:
    """Everything computed for one participant.

    Attributes:
        study: what was read.
        outcome: "completed" or "reached", what counts as reaching a target.
        targets: per condition, target_id -> :class:`TargetResult`.
        comparisons: per remapped condition with data in both, the per-target comparison.
        tallies, efforts, times, censored: per remapped condition, what could be computed.
        tests: every hypothesis test computed for this participant.
        warnings: what to check about the map's profile (:func:`profile_warnings`).
        problems: what could not be computed (besides the study's reading problems).
    """

    study: Study
    outcome: str
    targets: dict[str, dict[int, TargetResult]] = field(default_factory=dict)
    comparisons: dict[str, list[TargetComparison]] = field(default_factory=dict)
    tallies: dict[str, Tally] = field(default_factory=dict)
    efforts: dict[str, Effort] = field(default_factory=dict)
    times: dict[str, PairedTime] = field(default_factory=dict)
    censored: dict[str, CensoredTime] = field(default_factory=dict)
    tests: list[StatTest] = field(default_factory=list)
    problems: list[Problem] = field(default_factory=list)
    warnings: list[str] = field(default_factory=list)

    @property
    def participant(self) -> str:
        return self.study.participant

    def note(self, what: str, message: str) -> None:
        self.problems.append(Problem(self.participant, what, message))

    def test(self, condition: str, measure: str) -> StatTest | None:
        """The test of ``measure`` (its full name, as in :attr:`StatTest.test`) or None."""
        for t in self.tests:
            if t.condition == condition and t.test == measure:
                return t
        return None


#: Names of the tests, as they appear in :attr:`StatTest.test` and the report.
TEST_MCNEMAR = "exact McNemar (green vs red)"
TEST_EFFORT = "Wilcoxon signed-rank (raw reach path)"
TEST_TIME_WILCOXON = "Wilcoxon signed-rank (time to first reach)"
TEST_TIME_T = "paired t on log time (time to first reach)"
TEST_LOGRANK = "log-rank stratified by target (censored time)"


def profile_warnings(study: Study) -> list[str]:
    """The warnings of the study's profile in the task's context (target range, tolerance);
    the omission warning names a threshold to try, found on the baseline samples."""
    from adr.checks import suggest_f_omit

    p = study.profile
    if p is None:
        return []
    opts = (study.session or {}).get("options")
    opts = opts if isinstance(opts, dict) else {}
    tol = opts.get("position_tol")
    suggestion = None
    ticks = study.ticks() if p.n_kept < p.n_samples / 2 else None
    if ticks is not None:
        from adr.task.session import baseline_samples

        map_options = opts.get("map_options")
        xyz, t = baseline_samples(ticks)  # as the task built its map (trials laid end to end)
        try:
            suggestion = suggest_f_omit(
                xyz, t, map_options if isinstance(map_options, dict) else {}
            )
        except ValueError:
            suggestion = None  # too few samples, or options this adr does not know
    return p.warnings(
        target_range=max(LEVELS),
        position_tol=float(tol) if isinstance(tol, (int, float)) else TrialConfig.position_tol,
        suggested_f_omit=suggestion,
    )


def _time_limit(study: Study) -> float:
    opts = (study.session or {}).get("options")
    v = opts.get("timeout") if isinstance(opts, dict) else None
    return float(v) if isinstance(v, (int, float)) and v > 0 else TrialConfig.timeout


def analyse_study(study: Study, *, outcome: str = "completed") -> ParticipantAnalysis:
    """All metrics and tests of one study; what cannot be computed is recorded, not raised."""
    if outcome not in OUTCOMES:
        raise ValueError(f"outcome must be one of {OUTCOMES}, got {outcome!r}")
    pa = ParticipantAnalysis(study=study, outcome=outcome)
    pa.warnings = profile_warnings(study)
    who = study.participant
    present = study.conditions()
    for cond in present:
        pa.targets[cond] = per_target(study.trials, cond, outcome=outcome)
    for cond in REMAPPED:
        if cond not in present:
            continue  # the study's reading problems already say it was not run
        if REFERENCE not in present:
            pa.note(cond, "could not compute: no ¬ADR (baseline) trials to compare with")
            continue
        before, after = pa.targets[REFERENCE], pa.targets[cond]
        cmp = compare_targets(before, after, cond)
        if not cmp:
            pa.note(cond, "could not compute: no target was presented in both ¬ADR and " + cond)
            continue
        pa.comparisons[cond] = cmp
        t = tally(cmp, who, cond)
        pa.tallies[cond] = t
        pa.tests.append(
            StatTest(who, cond, "reaching", TEST_MCNEMAR, t.green, t.mcnemar_p, t.green + t.red)
        )

        eff = effort(cmp)
        if isinstance(eff, str):
            pa.note(cond, f"effort: could not compute: {eff}")
        else:
            pa.efforts[cond] = eff
            diffs = np.array([c.raw_reach_change for c in cmp if c.colour == "blue"])
            w = stats.wilcoxon(diffs[np.isfinite(diffs)])
            if w is None:
                pa.note(cond, "effort test: could not compute: every raw reach path is unchanged")
            else:
                pa.tests.append(StatTest(who, cond, "effort", TEST_EFFORT, w[0], w[1], eff.n))

        paired = paired_time(before, after)
        if isinstance(paired, str):
            pa.note(cond, f"time to first reach (paired): could not compute: {paired}")
        else:
            pt, ta, tb = paired
            pa.times[cond] = pt
            w = stats.wilcoxon(tb - ta)
            if w is None:
                pa.note(cond, "time Wilcoxon test: could not compute: every paired time is equal")
            else:
                pa.tests.append(StatTest(who, cond, "time", TEST_TIME_WILCOXON, w[0], w[1], pt.n))
            tt = stats.paired_t(np.log(ta + LOG_OFFSET), np.log(tb + LOG_OFFSET))
            if tt is None:
                pa.note(
                    cond,
                    f"time paired t-test: could not compute: needs 2 targets reached in both "
                    f"with some spread in the differences; have {pt.n}",
                )
            else:
                pa.tests.append(StatTest(who, cond, "time", TEST_TIME_T, tt[0], tt[2], pt.n))

        cens, lr = censored_time(before, after, _time_limit(study))
        pa.censored[cond] = cens
        if lr is None:
            pa.note(
                cond,
                "censored time (log-rank): could not compute: no target was reached in "
                "either condition",
            )
        else:
            pa.tests.append(StatTest(who, cond, "time", TEST_LOGRANK, lr[0], lr[1], cens.n))
    return pa


# --------------------------------------------------------------------------------------------
# Across participants


@dataclass(frozen=True)
class GroupEffect:
    """One measure across participants: each one's median effect and a Wilcoxon test of them.

    Attributes:
        condition, measure: what (measure "time" in s, or "effort" as a relative change).
        values: participant -> that participant's median effect.
    """

    condition: str
    measure: str
    values: dict[str, float]


GROUP = "all participants"


def _participant_effect(pa: ParticipantAnalysis, cond: str, measure: str) -> float | None:
    """The participant's median effect: time difference (s) or raw reach path change."""
    if measure == "time":
        return pa.times[cond].difference.median if cond in pa.times else None
    return pa.efforts[cond].raw.median if cond in pa.efforts else None


TEST_GROUP = "Wilcoxon signed-rank across participants"


def group_effects(
    analyses: list[ParticipantAnalysis],
) -> tuple[list[GroupEffect], list[StatTest], list[Problem]]:
    """Per condition, the participants' median time differences and raw reach path changes,
    each with a Wilcoxon signed-rank test across participants (at least 2 needed)."""
    effects: list[GroupEffect] = []
    tests: list[StatTest] = []
    problems: list[Problem] = []
    for cond in REMAPPED:
        for measure in ("time", "effort"):
            values: dict[str, float] = {}
            for pa in analyses:
                v = _participant_effect(pa, cond, measure)
                if v is not None:
                    values[pa.participant] = v
            if not values:
                continue
            effects.append(GroupEffect(cond, measure, values))
            label = f"{measure} across participants ({cond})"
            if len(values) < 2:
                problems.append(
                    Problem(GROUP, label, "could not compute: needs at least 2 participants")
                )
                continue
            w = stats.wilcoxon(np.array(list(values.values())))
            if w is None:
                problems.append(Problem(GROUP, label, "could not compute: every effect is 0"))
                continue
            tests.append(
                StatTest(GROUP, cond, measure, f"{TEST_GROUP} ({measure})", w[0], w[1], len(values))
            )
    return effects, tests, problems


def adjust(tests: list[StatTest]) -> list[StatTest]:
    """The tests with ``p_holm`` set: Holm over all of them (the report's whole family)."""
    if not tests:
        return []
    adj = stats.holm([t.p for t in tests])
    from dataclasses import replace

    return [replace(t, p_holm=float(a)) for t, a in zip(tests, adj)]
