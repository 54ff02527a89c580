"""Does tuning earn its place? The tuner on held-out simulated people, judged afresh.

:func:`benefit` draws ``n`` people from the population model (:mod:`adr.sim.population`) with a
seed of its own, and for each one:

1. simulates their training and baseline into a study folder, as ``adr simulate`` does;
2. runs ``adr tune``'s pipeline on that folder alone: :func:`adr.sim.fit.fit_participant`, then
   :func:`adr.tune.search.tune` on the *fitted* person with the recorded baseline. The tuner
   never sees the true parameters (:func:`tune_folder` takes only the folder);
3. plays the recommendation and two references, the defaults as the ADR condition runs them (no
   smoothing) and as ADR_s does (the moving average), on the **true** simulated person with
   ``fresh`` seeds the tuner never used, paired by seed, and averages each measure over them.

Across people it compares tuned with each reference, measure by measure: the paired
differences (tuned - reference), the Wilcoxon signed-rank test, Holm's adjustment over every
test of the table, and the median difference with a percentile bootstrap 95 % CI. A tuner that
does not beat the defaults shows up as exactly that.
"""

from __future__ import annotations

import os
import tempfile
from collections.abc import Callable, Sequence
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any

import numpy as np

from adr.analysis.stats import fmt_p, holm, median_ci, wilcoxon
from adr.sim.participant import ParticipantParams
from adr.sim.population import draw_population
from adr.tune import space
from adr.tune.block import evaluate, read_baseline
from adr.tune.search import SearchSettings, TuneResult, tune

__all__ = ["MEASURES", "Benefit", "Comparison", "Person", "benefit", "tune_folder"]

#: The measures compared, as (label, attribute of :class:`adr.tune.objective.Measures`).
MEASURES: tuple[tuple[str, str], ...] = (
    ("objective J", "objective"),
    ("completion", "completion"),
    ("time to first reach (s)", "time_to_first_reach"),
    ("raw path", "raw_path"),
)

#: The references: the engine's defaults with the ADR condition's runtime (no smoothing) and
#: with the ADR_s condition's (the Remapper's moving average at its default window).
REFERENCES: dict[str, space.Candidate] = {
    "defaults (ADR)": space.decode(space.defaults_point()),
    "defaults (ADR_s)": replace(
        space.decode(space.defaults_point()), runtime_options={"smoothing": "moving_average"}
    ),
}


@dataclass(frozen=True)
class Person:
    """One held-out person: who, what the tuner chose, and the fresh blocks' means.

    ``means[arm][measure]`` is the mean over the fresh seeds; the arms are ``"tuned"`` and the
    keys of :data:`REFERENCES`.
    """

    name: str
    recommended: space.Candidate
    defaults_kept: bool
    means: dict[str, dict[str, float]]
    tune_seconds: float


@dataclass(frozen=True)
class Comparison:
    """Tuned against one reference on one measure, over the people."""

    reference: str
    measure: str
    n: int
    median_difference: float
    low: float
    high: float
    wins: int
    p: float
    p_holm: float


@dataclass(frozen=True)
class Benefit:
    """The whole validation: every person and every comparison."""

    people: list[Person]
    comparisons: list[Comparison]

    def table(self) -> str:
        """The comparisons as a markdown table."""
        lines = [
            "| tuned vs | measure | n | median difference [95 % CI] | tuned better | p | Holm p |",
            "|---|---|---|---|---|---|---|",
        ]
        for c in self.comparisons:
            lines.append(
                f"| {c.reference} | {c.measure} | {c.n} | {c.median_difference:+.3f} "
                f"[{c.low:+.3f}, {c.high:+.3f}] | {c.wins}/{c.n} | {fmt_p(c.p)} | "
                f"{fmt_p(c.p_holm)} |"
            )
        return "\n".join(lines)


def tune_folder(
    folder: str | os.PathLike[str], settings: SearchSettings, *, bootstrap: int = 200
) -> TuneResult:
    """``adr tune``'s pipeline on one study folder: fit the person from the folder's records
    (``bootstrap`` resamples for the fit's intervals), then search on the fitted person with the
    recorded baseline."""
    from adr.sim.fit import fit_participant

    fitted = fit_participant(folder, seed=settings.seed, bootstrap=bootstrap)
    return tune(fitted.params, read_baseline(folder), settings)


def _simulate_baseline(
    person: ParticipantParams, seed: int, folder: Path, targets: int | None
) -> None:
    from adr.sim.study import Planned, simulate_one

    planned = Planned(person.name, person.name, seed, folder, params=person)
    options = {} if targets is None else {"targets": targets}
    result = simulate_one(planned, options, phases=("training", "baseline"))
    if result.error:
        raise RuntimeError(f"{person.name}: the simulated baseline failed: {result.error}")


def _fresh_means(
    person: ParticipantParams,
    baseline: Any,
    arms: dict[str, space.Candidate],
    seeds: Sequence[int],
    settings: SearchSettings,
) -> dict[str, dict[str, float]]:
    out: dict[str, dict[str, float]] = {}
    for arm, candidate in arms.items():
        blocks = [evaluate(person, baseline, candidate, s, settings.block) for s in seeds]
        out[arm] = {
            attr: float(
                np.mean(
                    [np.nan if b.measures is None else getattr(b.measures, attr) for b in blocks]
                )
            )
            for _, attr in MEASURES
        }
    return out


def _compare(people: list[Person]) -> list[Comparison]:
    rows = []
    for ref in REFERENCES:
        for label, attr in MEASURES:
            d = np.array([p.means["tuned"][attr] - p.means[ref][attr] for p in people])
            d = d[np.isfinite(d)]
            # Higher is better for J and completion, lower for time and path.
            better = d > 0 if attr in ("objective", "completion") else d < 0
            ci = median_ci(d)
            test = wilcoxon(d)
            rows.append(
                (ref, label, d.size, ci, int(better.sum()), 1.0 if test is None else test[1])
            )
    adjusted = holm([r[5] for r in rows])
    return [
        Comparison(
            reference=ref,
            measure=label,
            n=n,
            median_difference=np.nan if ci is None else ci.median,
            low=np.nan if ci is None else ci.low,
            high=np.nan if ci is None else ci.high,
            wins=wins,
            p=p,
            p_holm=float(q),
        )
        for (ref, label, n, ci, wins, p), q in zip(rows, adjusted)
    ]


def benefit(
    n: int,
    *,
    seed: int = 1000,
    fresh: int = 6,
    settings: SearchSettings | None = None,
    baseline_targets: int | None = None,
    fit_bootstrap: int = 200,
    report: Callable[[str], None] | None = None,
) -> Benefit:
    """Tune ``n`` held-out simulated people from their recorded baselines and judge the
    recommendations against the defaults in a fresh simulation (see the module docstring).

    Args:
        n: people, drawn with ``draw_population(n, seed)``.
        seed: the population's seed; the fresh blocks use seeds from ``10 * seed`` on, apart
            from every seed the tuner uses.
        fresh: fresh seeds per person and arm.
        settings: the tuner's budget and block (default :class:`SearchSettings`).
        baseline_targets: targets in each simulated baseline; None for all 125 (the protocol).
        fit_bootstrap: the fit's bootstrap resamples (its intervals; the point fit is the same).
        report: called with a line per person done.

    Raises:
        ValueError: ``n`` or ``fresh`` is not a whole number >= 1 (``fresh`` >= 1).
    """
    if isinstance(fresh, bool) or not isinstance(fresh, int) or fresh < 1:
        raise ValueError(f"fresh must be a whole number >= 1, got {fresh!r}")
    s = settings or SearchSettings()
    used = s.seed + 1 + 2 * s.repeats  # the tuner's seeds are s.seed .. used - 1
    first_fresh = max(10 * seed, used)
    seeds = [first_fresh + i for i in range(fresh)]
    people = []
    with tempfile.TemporaryDirectory(prefix="adr-benefit-") as tmp:
        for i, person in enumerate(draw_population(n, seed)):
            folder = Path(tmp) / person.name
            _simulate_baseline(person, seed + i, folder, baseline_targets)
            result = tune_folder(folder, s, bootstrap=fit_bootstrap)
            arms = {"tuned": result.candidate, **REFERENCES}
            means = _fresh_means(person, read_baseline(folder), arms, seeds, s)
            people.append(
                Person(person.name, result.candidate, result.defaults_kept, means, result.seconds)
            )
            if report is not None:
                j = "objective"
                report(
                    f"{person.name}: tuned J {means['tuned'][j]:.3f}, defaults (ADR) "
                    f"{means['defaults (ADR)'][j]:.3f}, defaults (ADR_s) "
                    f"{means['defaults (ADR_s)'][j]:.3f}; {result.candidate.label()} "
                    f"({result.seconds:.0f} s)"
                )
    return Benefit(people, _compare(people))
