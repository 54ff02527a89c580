"""Simulated participants playing the real task, headless: the study's outcomes come from the
participant model and the task's own code (trials, map build, adr.Remapper), nothing tuned here.

Shortened protocols keep this quick: 40 targets per phase (each phase's own random subset, so
conditions are compared by their completion rates) and an 8 s trial limit, except where the
claim is about the map a whole baseline builds (a 40-target baseline leaves each twist bin's
hull with a handful of targets, and the gain between them changes sharply: a cost the
participant model is meant to feel).
"""

from __future__ import annotations

import numpy as np
import pytest

from adr import task
from adr.analysis.load import load_study
from adr.analysis.report import analyze
from adr.sim import make_participant

TARGETS = 40


def run_study(folder, preset, seed, *, targets=TARGETS, training=5, timeout=8.0):
    options = task.TaskOptions(
        participant=f"{preset}-{seed}",
        seed=seed,
        targets=targets,
        training_targets=training,
        timeout=timeout,
        order=("ADR", "ADR_s"),  # not counterbalanced against the sibling test folders
    )
    status = task.run_protocol(folder, options, make_participant(preset, seed=seed), headless=True)
    assert set(status.values()) == {"done"}
    return folder


def completion(folder, n=TARGETS):
    study = load_study(folder)
    assert not [p for p in study.problems if p.what in ("trials.csv", "session.json")]
    rates = {}
    for cond in ("noADR", "ADR", "ADR_s"):
        done = study.trials["completed"][study.trials["condition"] == cond]
        assert done.size == n
        rates[cond] = float(done.mean())
    return rates


@pytest.fixture(scope="module")
def limited(tmp_path_factory):
    # "severe": a third of the targets within reach, so a 40-target sample shows the gain.
    return run_study(tmp_path_factory.mktemp("sim") / "severe", "severe", 3)


@pytest.fixture(scope="module")
def full(tmp_path_factory):
    # The protocol's own phases: 25 training targets, all 125 targets, 20 s limit.
    folder = tmp_path_factory.mktemp("sim") / "full"
    return run_study(folder, "full", 3, targets=None, training=25, timeout=20.0)


def test_limited_reach_completes_clearly_more_targets_with_the_map(limited):
    rates = completion(limited)
    assert rates["noADR"] < 0.85
    assert rates["ADR"] >= rates["noADR"] + 0.2
    assert rates["ADR_s"] >= rates["noADR"] + 0.2


def test_near_full_reach_changes_little(full):
    rates = completion(full, 125)
    assert rates["noADR"] >= 0.9
    assert abs(rates["ADR"] - rates["noADR"]) <= 0.1
    assert abs(rates["ADR_s"] - rates["noADR"]) <= 0.1


def test_the_map_is_built_from_the_limited_reach(limited):
    study = load_study(limited)
    reach = make_participant("severe").params.reach
    assert study.profile.coverage < 0.75
    assert study.profile.coverage <= reach.coverage() * 1.05


def test_same_seed_gives_the_same_study(tmp_path):
    a = run_study(tmp_path / "a", "tremor", 9, targets=6, training=2)
    b = run_study(tmp_path / "b", "tremor", 9, targets=6, training=2)
    for name in ("trials.csv", "ticks.csv"):
        assert (a / name).read_bytes() == (b / name).read_bytes()
    assert (a / "map.npz").read_bytes() == (b / "map.npz").read_bytes()


def test_analysis_of_simulated_studies_has_no_gaps(limited, full, tmp_path):
    report = analyze([limited, full], tmp_path / "report", figures=False)
    assert report.problems == []
    for pa in report.analyses:
        assert set(pa.tallies) == {"ADR", "ADR_s"}
        assert {t.condition for t in pa.tests} == {"ADR", "ADR_s"}
        assert set(pa.times) == set(pa.efforts) == {"ADR", "ADR_s"}
        assert all(np.isfinite(t.p_holm) for t in pa.tests)
