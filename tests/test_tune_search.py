"""The optimiser: it finds a known optimum within its budget, never proposes a point twice,
keeps its budget and initial design, and a whole small tuning run has every stage."""

import math

import numpy as np
import pytest

from adr.sim.presets import PRESETS
from adr.tune import space
from adr.tune.block import BlockSettings, read_baseline
from adr.tune.search import (
    SearchSettings,
    _Inline,
    initial_design,
    maximise,
    propose,
    tune,
)


def bump(p):
    return -((p[0] - 0.3) ** 2)


def test_finds_a_1d_optimum_within_budget():
    found = maximise(
        bump, initial_design(1, 4, seed=0), budget=14, executor=_Inline(), workers=1, seed=0
    )
    assert len(found) == 14
    best = max(found, key=lambda r: r[1])[0]
    assert abs(best[0] - 0.3) < 0.03


def test_finds_the_optimum_of_a_2d_function_with_an_irrelevant_coordinate():
    def f(p):
        return math.exp(-((p[0] - 0.7) ** 2) / 0.02)  # p[1] does not matter

    found = maximise(f, initial_design(2, 5, seed=1), budget=20, executor=_Inline(), workers=1)
    best = max(found, key=lambda r: r[1])[0]
    assert abs(best[0] - 0.7) < 0.05


def test_a_failed_evaluation_does_not_stop_the_search():
    def f(p):
        return math.nan if p[0] > 0.8 else -((p[0] - 0.5) ** 2)

    found = maximise(f, initial_design(1, 4, seed=0), budget=10, executor=_Inline(), workers=1)
    assert len(found) == 10
    assert any(np.isfinite(v) for _, v in found)


def test_propose_never_repeats_a_point_and_spreads_a_batch():
    rng = np.random.default_rng(0)
    x = initial_design(1, 5, seed=2)
    y = [bump(p) for p in x]
    a, hyper = propose(x, y, [], np.random.default_rng(1), lambda u: u)
    b, _ = propose(x, y, [a], np.random.default_rng(1), lambda u: u, start=hyper)
    assert not np.any(np.all(np.isclose(x, a), axis=1))
    assert not np.allclose(a, b)  # the pending point is believed, so the next goes elsewhere
    # a snapped space: the proposal is a snapped point that was not evaluated
    xs = space.snap(rng.random((6, len(space.DIMS))))
    p, _ = propose(xs, list(range(6)), [], rng, space.snap)
    assert np.array_equal(space.snap(p), p)
    assert not np.any(np.all(np.isclose(xs, p), axis=1))


def test_initial_design_starts_with_the_given_point():
    d = space.defaults_point()
    pts = initial_design(len(d), 12, seed=0, first=d)
    assert pts.shape == (12, len(d)) and np.array_equal(pts[0], d)
    assert np.all((pts >= 0) & (pts <= 1))
    assert len(np.unique(pts, axis=0)) == 12


@pytest.mark.parametrize(
    "kw, message",
    [
        (dict(budget=5, initial=8), r"budget \(5\) must be at least the initial design \(8"),
        (dict(workers=0), "workers must be a whole number >= 1"),
        (dict(repeats=1), "repeats must be a whole number >= 2"),
        (dict(seed=-1), "seed must be a non-negative"),
        (dict(budget=True), "budget must be a whole number"),
    ],
)
def test_bad_settings_are_value_errors(kw, message):
    with pytest.raises(ValueError, match=message):
        SearchSettings(**kw)


@pytest.mark.parametrize("workers", [1, 2])
def test_a_small_run_has_every_stage_and_pairs_by_seed(small_study, workers):
    base = read_baseline(small_study)
    s = SearchSettings(
        budget=6,
        initial=4,
        repeats=2,
        top=1,
        workers=workers,
        seed=5,
        block=BlockSettings(targets=4, warmup=2),
    )
    lines = []
    r = tune(PRESETS["full"], base, s, progress=lambda *a: lines.append(a))
    stages = [e.stage for e in r.evaluations]
    assert stages.count("initial") == 4 and stages.count("search") == 2
    assert stages.count("repeats") == 4
    assert stages.count("confirmation") == (0 if r.defaults_kept else 4)
    # the defaults are the design's first point, evaluated with the search's seed
    first = [e for e in r.evaluations if e.stage == "initial"]
    assert any(np.allclose(e.point, space.snap(space.defaults_point())) for e in first)
    assert {e.seed for e in r.evaluations if e.stage in ("initial", "search")} == {5}
    assert {e.seed for e in r.evaluations if e.stage == "repeats"} == {6, 7}
    if not r.defaults_kept:
        assert {e.seed for e in r.evaluations if e.stage == "confirmation"} == {8, 9}
    # paired by seed: the effect is the mean of the per-seed differences
    eff = {e.measure: e for e in r.effects}["objective"]
    assert eff.n == 2
    assert eff.difference == pytest.approx(eff.recommended - eff.defaults)
    assert eff.low <= eff.difference <= eff.high
    assert [i.name for i in r.importance if i.used][0] in space.names()
    assert len(r.importance) == len(space.DIMS)
    assert lines and lines[-1][0] == len(r.evaluations) and lines[-1][1] == s.evaluations
    assert r.candidate == space.decode(r.recommended)
