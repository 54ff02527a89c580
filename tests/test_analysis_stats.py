"""The report's statistics against hand-worked cases and SciPy/statsmodels on constructed data."""

import math

import numpy as np
import pytest
from scipy import stats as sps

from adr.analysis import stats

sm_survfunc = pytest.importorskip("statsmodels.duration.survfunc")
sm_tables = pytest.importorskip("statsmodels.stats.contingency_tables")
sm_multitest = pytest.importorskip("statsmodels.stats.multitest")


def test_holm_hand_worked():
    # sorted 0.01, 0.03, 0.04 -> 3*0.01, 2*0.03, max(0.06, 1*0.04)
    np.testing.assert_allclose(stats.holm([0.01, 0.04, 0.03]), [0.03, 0.06, 0.06])
    np.testing.assert_allclose(stats.holm([0.6, 0.9]), [1.0, 1.0])


def test_holm_matches_statsmodels():
    p = np.random.default_rng(3).uniform(0, 0.2, 17)
    expected = sm_multitest.multipletests(p, method="holm")[1]
    np.testing.assert_allclose(stats.holm(p), expected, rtol=1e-12)


def test_mcnemar_exact_hand_worked_and_against_statsmodels():
    assert stats.mcnemar_exact(0, 5) == pytest.approx(2 * 0.5**5)
    assert stats.mcnemar_exact(1, 4) == pytest.approx(2 * 6 / 32)
    assert stats.mcnemar_exact(0, 0) == 1.0
    for b, c in ((24, 0), (3, 9), (7, 7), (11, 2)):
        table = [[50, b], [c, 40]]
        expected = sm_tables.mcnemar(table, exact=True).pvalue
        assert stats.mcnemar_exact(b, c) == pytest.approx(expected, rel=1e-12)


def test_kaplan_meier_hand_worked():
    t, s = stats.kaplan_meier([1, 2, 2, 3, 4], [1, 1, 0, 1, 0])
    np.testing.assert_array_equal(t, [1, 2, 3])
    # 5 at risk, 1 event; 4 at risk, 1 event; 2 at risk, 1 event
    np.testing.assert_allclose(s, [0.8, 0.8 * 0.75, 0.8 * 0.75 * 0.5])


def test_kaplan_meier_matches_statsmodels():
    rng = np.random.default_rng(5)
    time = np.round(rng.exponential(3.0, 200), 2)
    event = rng.uniform(size=200) < 0.7
    t, s = stats.kaplan_meier(time, event)
    sf = sm_survfunc.SurvfuncRight(time, event.astype(int))
    np.testing.assert_allclose(t, sf.surv_times)
    np.testing.assert_allclose(s, sf.surv_prob, rtol=1e-12)


@pytest.mark.parametrize("stratified", [False, True])
def test_logrank_matches_statsmodels(stratified):
    rng = np.random.default_rng(8)
    n = 120  # 60 targets, each in both groups
    group = np.tile([0, 1], n // 2)
    strata = np.repeat(np.arange(n // 2), 2)
    time = np.round(rng.exponential(np.where(group == 1, 2.0, 3.0)), 2)
    event = time < 5.0
    time = np.minimum(time, 5.0)  # censored at the time limit, as in the task
    got = stats.logrank(time, event, group, strata if stratified else None)
    chi2, p = sm_survfunc.survdiff(
        time, event.astype(int), group, strata=strata if stratified else None
    )
    assert got is not None
    assert got[0] == pytest.approx(chi2, rel=1e-9)
    assert got[1] == pytest.approx(p, rel=1e-9)


def test_logrank_without_events_is_undefined():
    assert stats.logrank([5.0, 5.0], [False, False], [0, 1]) is None


def test_wilcoxon_hand_worked_exact():
    # All five differences positive: W = 0, exact p = 2 / 2**5.
    w, p = stats.wilcoxon([1.0, 2.0, 3.0, 4.0, 5.0])
    assert w == 0.0 and p == pytest.approx(2 / 32)


def test_wilcoxon_drops_zeros_and_is_undefined_without_differences():
    assert stats.wilcoxon([0.0, 0.0]) is None
    w, p = stats.wilcoxon([0.0, 1.0, 2.0, 3.0, 4.0, 5.0])
    assert p == pytest.approx(2 / 32)


def test_paired_t_hand_worked():
    t, df, p = stats.paired_t([1.0, 2.0, 3.0], [2.0, 4.0, 6.0])
    # d = 1, 2, 3: mean 2, sd 1, t = 2 / (1 / sqrt 3)
    assert t == pytest.approx(2 * math.sqrt(3)) and df == 2
    assert p == pytest.approx(2 * sps.t.sf(2 * math.sqrt(3), 2))
    assert stats.paired_t([1.0, 2.0], [2.0, 3.0]) is None  # no spread in the differences
    assert stats.paired_t([1.0], [2.0]) is None


def test_median_ci_of_a_constant_is_the_constant():
    ci = stats.median_ci([0.25] * 7)
    assert (ci.median, ci.low, ci.high, ci.n) == (0.25, 0.25, 0.25, 7)
    assert stats.median_ci([]) is None


def test_median_ci_agrees_with_scipy_bootstrap():
    d = np.random.default_rng(2).normal(0.1, 1.0, 300)
    ci = stats.median_ci(d)
    ref = sps.bootstrap(
        (d,), np.median, method="percentile", n_resamples=4000, random_state=1
    ).confidence_interval
    assert ci.median == pytest.approx(np.median(d))
    assert ci.low == pytest.approx(ref.low, abs=0.03)
    assert ci.high == pytest.approx(ref.high, abs=0.03)
