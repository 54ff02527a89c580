"""The tuner's objective: one number per block from the analysis's own per-target results.

For a block of N targets, with :func:`adr.analysis.metrics.per_target` giving each target's
outcome (completed or not, time to first reach, raw reach path):

- C, **completion**: the share of the N targets completed;
- T, **time to first reach** (s): the mean over the N targets, a target never reached counted
  at the trial's time limit T_lim (censored there, as the analysis's censored time does);
- P, **raw path** (stick units): the mean over the completed targets of the stick's own path
  from the trial's start to the first entry within tolerance (the analysis's primary effort
  measure); 0 when none was completed (completion then already costs the most).

The objective, to maximise, is

    J = C - 0.5 T / T_lim - 0.1 P

so one more target completed out of 25 (+0.04) is worth about a mean first reach 1.6 s
sooner at T_lim = 20 s, or a mean raw path 0.4 shorter. The same formula is in
``docs/definitions.md`` ("Tuning objective").
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from adr.analysis.metrics import per_target

__all__ = ["PATH_WEIGHT", "TIME_WEIGHT", "Measures", "measure", "objective"]

#: Weight of the censored mean time to first reach, as a fraction of the time limit.
TIME_WEIGHT = 0.5
#: Weight of the mean raw reach path of the completed targets (per stick unit).
PATH_WEIGHT = 0.1


@dataclass(frozen=True)
class Measures:
    """The three measures of one block and its objective.

    Attributes:
        completion: share of the block's targets completed (C).
        time_to_first_reach: censored mean time to first reach, s (T).
        raw_path: mean raw reach path of the completed targets (P).
        n_targets: targets in the block.
        time_limit: the trial's time limit T_lim, s.
    """

    completion: float
    time_to_first_reach: float
    raw_path: float
    n_targets: int
    time_limit: float

    @property
    def objective(self) -> float:
        """J = C - 0.5 T / T_lim - 0.1 P (see the module docstring)."""
        return objective(self.completion, self.time_to_first_reach, self.raw_path, self.time_limit)


def objective(
    completion: float, time_to_first_reach: float, raw_path: float, time_limit: float
) -> float:
    """J = C - TIME_WEIGHT T / T_lim - PATH_WEIGHT P."""
    return completion - TIME_WEIGHT * time_to_first_reach / time_limit - PATH_WEIGHT * raw_path


def measure(trials: dict[str, NDArray[Any]], condition: str, time_limit: float) -> Measures:
    """The measures of the trials of ``condition`` (columns as :class:`adr.analysis.load.Study`
    holds them).

    Raises:
        ValueError: no trial of that condition, or a time limit that is not positive.
    """
    if not (math.isfinite(time_limit) and time_limit > 0.0):
        raise ValueError(f"the time limit must be a positive number of seconds, got {time_limit!r}")
    targets = per_target(trials, condition)
    if not targets:
        raise ValueError(f"no trials of condition {condition!r} to score")
    done = [r for r in targets.values() if r.success]
    first = np.array([r.time_to_first_reach for r in targets.values()])
    first = np.where(np.isfinite(first), np.minimum(first, time_limit), time_limit)
    paths = np.array([r.raw_reach_path_length for r in done])
    paths = paths[np.isfinite(paths)]
    return Measures(
        completion=len(done) / len(targets),
        time_to_first_reach=float(first.mean()),
        raw_path=float(paths.mean()) if paths.size else 0.0,
        n_targets=len(targets),
        time_limit=float(time_limit),
    )
