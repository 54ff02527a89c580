"""Does :func:`adr.sim.fit.fit_participant` recover what it fits? People with known parameters
are drawn from the population model, play training and baseline in simulation, are fitted
from their folders alone, and each fitted value is set against the truth.

:func:`recover` runs it; :func:`recovery_table` summarises it as the table of
``docs/simulation.md`` ("Fitting a participant"): per parameter, the number of people, the
median and 90th percentile of the absolute error, the bias (median signed error) and the
coverage of the 95 % intervals. Errors are relative (fitted / true − 1) for the scale
parameters (:data:`RELATIVE`) and in the parameter's units for the rest.

Besides the fitted parameters themselves, two derived ones measure what the task can see:
``reach in the targets' range`` is the x–y reach at no twist in each of the targets' 16
directions, capped at the farthest target there plus 0.1 (past it a baseline cannot tell how
far a person reaches), its absolute error averaged over the directions; ``twist_minus`` and
``twist_plus in range`` cap the twist limits at 0.85 the same way.
"""

from __future__ import annotations

import math
import os
from collections.abc import Mapping, Sequence
from concurrent.futures import ProcessPoolExecutor
from dataclasses import dataclass
from typing import Any

import numpy as np

from adr.sim.fit import FittedParticipant, fit_participant
from adr.sim.participant import ParticipantParams
from adr.sim.population import draw_population

__all__ = ["BOUNDS", "RELATIVE", "Recovered", "recover", "recovery_table", "summary"]

#: Parameters whose error is relative (fitted / true − 1).
RELATIVE = frozenset(
    {
        "mt_slope",
        "max_speed",
        "max_twist_speed",
        "endpoint_noise",
        "tremor_amplitude",
        "tremor_twist",
    }
)
#: The error within which each parameter is recovered for every person (docs/simulation.md,
#: "Fitting a participant"): relative for :data:`RELATIVE`, else in the parameter's units.
#: The reach's shape (r0, a1, b1, twist_minus, twist_plus, twist_shrink) is bounded loosely:
#: where a person reached every target the data say only "at least this far".
BOUNDS: dict[str, float] = {
    "reaction_time": 0.03,
    "mt_slope": 0.25,
    "max_speed": 0.10,
    "max_twist_speed": 0.20,
    "endpoint_noise": 0.35,
    "tremor_hz": 0.3,
    "tremor_amplitude": 0.20,
    "tremor_twist": 0.30,
    "reach in the targets' range": 0.03,
    "twist_minus in range": 0.05,
    "twist_plus in range": 0.05,
    "r0": 0.35,
    "a1": 0.12,
    "b1": 0.12,
    "twist_minus": 0.12,
    "twist_plus": 0.12,
    "twist_shrink": 0.15,
}
_TREMOR = ("tremor_hz", "tremor_amplitude", "tremor_twist")
_RANGE_CAP = 0.1
_TWIST_CAP = 0.85


@dataclass(frozen=True)
class Recovered:
    """One simulated person: the truth, the fit, and the errors per parameter.

    ``errors`` maps a parameter to (error, covered): covered is None where no interval applies.
    Tremor parameters are compared only for people with a tremor that the fit found; a
    missed or invented tremor counts in ``tremor_found``.
    """

    truth: ParticipantParams
    fit: FittedParticipant
    errors: dict[str, tuple[float, bool | None]]
    tremor_found: bool


def _truth_values(p: ParticipantParams) -> dict[str, float]:
    r = p.reach
    out = {
        f: float(getattr(p, f))
        for f in (
            "reaction_time",
            "mt_slope",
            "max_speed",
            "max_twist_speed",
            "endpoint_noise",
            *_TREMOR,
        )
    }
    out.update(
        r0=r.radius[0],
        a1=r.radius[1] if len(r.radius) > 1 else 0.0,
        b1=r.radius[2] if len(r.radius) > 2 else 0.0,
        twist_minus=r.twist_minus,
        twist_plus=r.twist_plus,
        twist_shrink=r.twist_shrink,
    )
    return out


def _target_directions() -> list[tuple[float, float]]:
    """(angle, farthest target radius) for each direction of the task's targets."""
    from adr.task.targets import LEVELS

    far: dict[float, float] = {}
    for x in LEVELS:
        for y in LEVELS:
            if x == 0 and y == 0:
                continue
            a = round(math.atan2(y, x), 9)
            far[a] = max(far.get(a, 0.0), math.hypot(x, y))
    return sorted(far.items())


def _compare(truth: ParticipantParams, fit: FittedParticipant) -> Recovered:
    true = _truth_values(truth)
    e = fit.estimates
    errors: dict[str, tuple[float, bool | None]] = {}
    has_tremor = truth.tremor_hz > 0 and truth.tremor_amplitude > 0
    found = e["tremor_hz"].value > 0
    for name, t in true.items():
        if name in _TREMOR and not (has_tremor and found):
            continue
        est = e[name]
        err = est.value / t - 1.0 if name in RELATIVE else est.value - t
        covered = bool(est.lo <= t <= est.hi) if math.isfinite(est.lo) else None
        errors[name] = (err, covered)
    dirs = _target_directions()
    cap = [(a, r + _RANGE_CAP) for a, r in dirs]
    got = [min(fit.params.reach.limit(math.cos(a), math.sin(a), 0.0), c) for a, c in cap]
    want = [min(truth.reach.limit(math.cos(a), math.sin(a), 0.0), c) for a, c in cap]
    errors["reach in the targets' range"] = (float(np.mean(np.abs(np.subtract(got, want)))), None)
    for side in ("twist_minus", "twist_plus"):
        f = min(getattr(fit.params.reach, side), _TWIST_CAP)
        t = min(getattr(truth.reach, side), _TWIST_CAP)
        errors[f"{side} in range"] = (f - t, None)
    return Recovered(truth, fit, errors, found == has_tremor)


def _fit_one(args: tuple[str, int, int]) -> FittedParticipant:
    folder, seed, bootstrap = args
    return fit_participant(folder, seed=seed, bootstrap=bootstrap)


def recover(
    n: int,
    out: str | os.PathLike[str],
    *,
    seed: int = 0,
    bootstrap: int = 200,
    jobs: int = 1,
    options: Mapping[str, Any] | None = None,
    progress: bool = False,
) -> list[Recovered]:
    """Draw ``n`` people (:func:`draw_population` with ``seed``), simulate their training and
    baseline into ``out``, fit each folder, and compare.

    Args:
        options: :class:`adr.task.TaskOptions` fields for the simulated sessions (e.g.
            fewer ``targets``).
        jobs: processes for the simulations and the fits.
    """
    from adr.sim.study import simulate

    people = draw_population(n, seed=seed)
    results = simulate(
        people,
        out,
        jobs=jobs,
        seed=seed,
        options=options,
        progress=progress,
        phases=("training", "baseline"),
    )
    failed = [r for r in results if r.error is not None]
    if failed:
        raise ValueError(f"simulating {failed[0].planned.participant} failed: {failed[0].error}")
    work = [(os.fspath(r.planned.folder), seed + i, bootstrap) for i, r in enumerate(results)]
    if jobs == 1:
        fits = [_fit_one(w) for w in work]
    else:
        with ProcessPoolExecutor(max_workers=min(jobs, n)) as pool:
            fits = list(pool.map(_fit_one, work))
    return [_compare(p, f) for p, f in zip(people, fits)]


def summary(recovered: Sequence[Recovered]) -> dict[str, dict[str, float]]:
    """Per parameter: n, median |error|, 90th percentile |error|, bias, coverage (NaN if none)."""
    names: list[str] = []
    for r in recovered:
        names += [k for k in r.errors if k not in names]
    out = {}
    for name in names:
        pairs = [r.errors[name] for r in recovered if name in r.errors]
        err = np.array([p[0] for p in pairs])
        cov = [p[1] for p in pairs if p[1] is not None]
        out[name] = {
            "n": float(len(err)),
            "median": float(np.median(np.abs(err))),
            "p90": float(np.percentile(np.abs(err), 90)),
            "bias": float(np.median(err)),
            "coverage": float(np.mean(cov)) if cov else math.nan,
        }
    return out


def recovery_table(recovered: Sequence[Recovered]) -> str:
    """The Markdown table of :func:`summary`, with how often the tremor call was right."""
    rows = [
        "| parameter | error | N | median abs error | 90th percentile | bias | 95 % coverage |",
        "|---|---|---:|---:|---:|---:|---:|",
    ]
    for name, s in summary(recovered).items():
        kind = "relative" if name in RELATIVE else "absolute"
        fmt = (lambda v: f"{v:.1%}") if name in RELATIVE else (lambda v: f"{v:.3f}")
        cov = "—" if math.isnan(s["coverage"]) else f"{s['coverage']:.0%}"
        rows.append(
            f"| {name} | {kind} | {int(s['n'])} | {fmt(s['median'])} | {fmt(s['p90'])} | "
            f"{fmt(s['bias'])} | {cov} |"
        )
    right = sum(r.tremor_found for r in recovered)
    with_tremor = sum(r.truth.tremor_hz > 0 for r in recovered)
    rows.append("")
    rows.append(
        f"Tremor present or absent called right for {right} of {len(recovered)} people "
        f"({with_tremor} had a tremor)."
    )
    return "\n".join(rows)
