"""With an identity map, "ADR" and "ADR_s" are ¬ADR: a simulated participant must not differ.

The conditions run through the same runtime and differ only in the map, so with a map that
stretches nothing (``max_gain=1``, twist kept, exact lookup) any difference in time to first
reach is the participant model misreading the runtime (a snap, a hold, the guard, smoothing).
The participant has no tremor, so ADR_s's smoothing has nothing to damp.

The test, stated: over the targets first reached in both conditions, paired per target,

- equivalence (two one-sided tests at α = 0.05): the 90 % t confidence interval of the mean
  paired difference lies within ±0.1 s (about a tenth of the median time to first reach, and
  about the size of the bias the issue measured); and
- no detectable shift: a two-sided Wilcoxon signed-rank test does not reject at α = 0.01.
"""

from __future__ import annotations

import numpy as np
import pytest
from scipy import stats

import adr
from adr import task
from adr.example import synthetic_recording
from adr.sim import make_participant

MARGIN = 0.1  # s
ALPHA_SHIFT = 0.01


@pytest.fixture(scope="module")
def study(tmp_path_factory):
    root = tmp_path_factory.mktemp("identity")
    xyz, t = synthetic_recording(seconds=60.0)  # a person-like recording: a real speed bound
    remap = adr.build_map(xyz, t, max_gain=1.0, twist="keep", lookup="exact")
    u = np.random.default_rng(0).uniform(-1, 1, (1000, 3))
    np.testing.assert_allclose(remap(u), u, atol=1e-9)  # it is the identity
    remap.save(root / "identity.npz")
    options = task.TaskOptions(participant="full-1", seed=1, order=("ADR", "ADR_s"))
    participant = make_participant("full", seed=1, tremor_amplitude=0.0, tremor_twist=0.0)
    status = task.run_protocol(
        root / "study", options, participant, headless=True, map_path=root / "identity.npz"
    )
    assert set(status.values()) == {"done"}
    return task.read_trials(root / "study" / "trials.csv")


def paired(trials, condition):
    def first(cond):
        sel = trials["condition"] == cond
        return dict(zip(trials["target_id"][sel].tolist(), trials["time_to_first_reach"][sel]))

    base, other = first("noADR"), first(condition)
    ids = [i for i in base if np.isfinite(base[i]) and np.isfinite(other.get(i, np.nan))]
    return np.array([other[i] - base[i] for i in ids])


@pytest.mark.parametrize("condition", ["ADR", "ADR_s"])
def test_identity_map_gives_the_same_time_to_first_reach_as_noADR(study, condition):
    d = paired(study, condition)
    assert len(d) >= 115  # nearly every target reached in both
    lo, hi = stats.t.interval(0.90, len(d) - 1, loc=d.mean(), scale=stats.sem(d))
    assert -MARGIN < lo and hi < MARGIN, (lo, hi)
    assert stats.wilcoxon(d).pvalue > ALPHA_SHIFT
