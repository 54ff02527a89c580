"""The held-out validation of the tuner (adr.tune.benefit), on a tiny budget.

The statistics are checked against hand computations written here (the exact signed-rank p by
enumerating every sign flip, Holm by its definition); the honesty rule by watching what the
tuner is given.
"""

from __future__ import annotations

import itertools

import numpy as np
import pytest

import adr.tune.benefit as benefit_mod
from adr.sim.population import draw_population
from adr.tune.block import BlockSettings
from adr.tune.search import SearchSettings

TINY = SearchSettings(
    budget=3, initial=3, workers=1, repeats=2, top=1, block=BlockSettings(targets=4, warmup=4)
)


def _exact_signed_rank_p(d: np.ndarray) -> float:
    """Two-sided exact p of the signed-rank statistic, by enumerating the 2^n sign flips
    (no ties or zeros in the data this is used on)."""
    d = d[d != 0]
    ranks = np.argsort(np.argsort(np.abs(d))) + 1.0
    w_plus = ranks[d > 0].sum()
    total = ranks.sum()
    observed = min(w_plus, total - w_plus)
    flips = [
        sum(r for r, s in zip(ranks, signs) if s)
        for signs in itertools.product((0, 1), repeat=d.size)
    ]
    extreme = sum(min(w, total - w) <= observed + 1e-9 for w in flips)
    return extreme / len(flips)


@pytest.fixture(scope="module")
def run() -> tuple[benefit_mod.Benefit, list, list]:
    """One tiny validation, watching what the tuner is given and which seeds judge it."""
    seen: list = []
    fresh_seeds: list = []
    real_tune, real_evaluate = benefit_mod.tune, benefit_mod.evaluate

    def watching_tune(person, baseline, settings):
        seen.append(person)
        return real_tune(person, baseline, settings)

    def watching_evaluate(person, baseline, candidate, seed, settings):
        fresh_seeds.append(seed)
        return real_evaluate(person, baseline, candidate, seed, settings)

    mp = pytest.MonkeyPatch()
    mp.setattr(benefit_mod, "tune", watching_tune)
    mp.setattr(benefit_mod, "evaluate", watching_evaluate)
    try:
        result = benefit_mod.benefit(
            3, seed=7, fresh=2, settings=TINY, baseline_targets=30, fit_bootstrap=5
        )
    finally:
        mp.undo()
    return result, seen, fresh_seeds


def test_every_person_and_comparison_is_reported(run) -> None:
    result = run[0]
    assert [p.name for p in result.people] == ["P001", "P002", "P003"]
    arms = {"tuned", *benefit_mod.REFERENCES}
    for p in result.people:
        assert set(p.means) == arms
        for arm in arms:
            assert set(p.means[arm]) == {a for _, a in benefit_mod.MEASURES}
            assert 0.0 <= p.means[arm]["completion"] <= 1.0
    assert len(result.comparisons) == len(benefit_mod.REFERENCES) * len(benefit_mod.MEASURES)
    assert "| tuned vs |" in result.table()


def test_the_tuner_sees_the_fitted_person_never_the_true_one(run) -> None:
    seen = run[1]
    truth = draw_population(3, 7)
    assert len(seen) == 3
    for fitted, true in zip(seen, truth):
        assert fitted.name == true.name  # the folder's participant ID
        assert fitted != true
        assert fitted.reach != true.reach  # estimated from the records, not copied


def test_statistics_match_hand_computation(run) -> None:
    result = run[0]
    ps = []
    for c in result.comparisons:
        attr = dict(benefit_mod.MEASURES)[c.measure]
        d = np.array([p.means["tuned"][attr] - p.means[c.reference][attr] for p in result.people])
        d = d[np.isfinite(d)]
        assert c.n == d.size
        assert c.median_difference == pytest.approx(float(np.median(d)))
        assert c.low <= c.median_difference <= c.high
        better = d > 0 if attr in ("objective", "completion") else d < 0
        assert c.wins == int(better.sum())
        if np.any(d != 0) and len(set(np.abs(d[d != 0]).round(12))) == (d != 0).sum():
            assert c.p == pytest.approx(_exact_signed_rank_p(d))
        ps.append(c.p)
    # Holm by its definition: the k-th smallest p times (m - k), running maximum, capped at 1.
    m = len(ps)
    order = sorted(range(m), key=lambda i: ps[i])
    running = 0.0
    for k, i in enumerate(order):
        running = max(running, min(1.0, (m - k) * ps[i]))
        assert result.comparisons[i].p_holm == pytest.approx(running)


def test_fresh_seeds_are_apart_from_the_tuners(run) -> None:
    _, _, fresh_seeds = run
    tuner_seeds = set(range(TINY.seed, TINY.seed + 1 + 2 * TINY.repeats))
    # Every person plays every arm once per fresh seed, none of them a seed the tuner used.
    assert len(fresh_seeds) == 3 * (1 + len(benefit_mod.REFERENCES)) * 2
    assert not set(fresh_seeds) & tuner_seeds


@pytest.mark.parametrize("fresh", [0, -1, 1.5, True])
def test_bad_fresh_count_is_refused(fresh) -> None:
    with pytest.raises(ValueError, match="fresh must be a whole number"):
        benefit_mod.benefit(1, fresh=fresh, settings=TINY)


def test_bad_population_size_is_refused() -> None:
    with pytest.raises(ValueError, match="population size"):
        benefit_mod.benefit(0, settings=TINY)
