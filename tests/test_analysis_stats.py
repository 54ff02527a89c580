"""The report's statistics against hand-worked cases, their definitions worked out in the test
(``hand_stats``), and statsmodels where it has the same test; never against the SciPy call the
code itself makes.
"""

import math

import numpy as np
import pytest
from scipy import stats as sps

from adr.analysis import stats
from hand_stats import (
    binomial_two_sided,
    paired_t_by_formula,
    student_t_two_sided,
    wilcoxon_by_enumeration,
    wilcoxon_normal,
)

sm_survfunc = pytest.importorskip("statsmodels.duration.survfunc")
sm_tables = pytest.importorskip("statsmodels.stats.contingency_tables")
sm_multitest = pytest.importorskip("statsmodels.stats.multitest")
sm_weightstats = pytest.importorskip("statsmodels.stats.weightstats")


def test_holm_hand_worked():
    # sorted 0.01, 0.03, 0.04 -> 3*0.01, 2*0.03, max(0.06, 1*0.04)
    np.testing.assert_allclose(stats.holm([0.01, 0.04, 0.03]), [0.03, 0.06, 0.06])
    np.testing.assert_allclose(stats.holm([0.6, 0.9]), [1.0, 1.0])


def test_holm_matches_statsmodels():
    p = np.random.default_rng(3).uniform(0, 0.2, 17)
    expected = sm_multitest.multipletests(p, method="holm")[1]
    np.testing.assert_allclose(stats.holm(p), expected, rtol=1e-12)


def test_mcnemar_exact_hand_worked_and_by_the_binomial_sum():
    assert stats.mcnemar_exact(0, 5) == pytest.approx(2 * 0.5**5)
    assert stats.mcnemar_exact(1, 4) == pytest.approx(2 * 6 / 32)
    assert stats.mcnemar_exact(0, 0) == 1.0
    # statsmodels' exact McNemar is the same SciPy binomial call the code makes; the sum of
    # binomial coefficients is not.
    for b, c in ((24, 0), (3, 9), (7, 7), (11, 2), (40, 61)):
        assert stats.mcnemar_exact(b, c) == pytest.approx(binomial_two_sided(b, c), rel=1e-12)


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
    # statsmodels takes p from the same SciPy chi-squared call; with 1 df it is erfc(sqrt(x/2)).
    assert got[1] == pytest.approx(math.erfc(math.sqrt(got[0] / 2)), rel=1e-12)


def test_logrank_without_events_is_undefined():
    assert stats.logrank([5.0, 5.0], [False, False], [0, 1]) is None


def test_wilcoxon_hand_worked_exact():
    # All five differences positive: W = 0, exact p = 2 / 2**5.
    w, p = stats.wilcoxon([1.0, 2.0, 3.0, 4.0, 5.0])
    assert w == 0.0 and p == pytest.approx(2 / 32)
    # d = 1, -2, 3, 4: W- = 2. Of the 16 sign flips, 3 give W+ <= 2 ({}, {1}, {2}) and 3 give
    # W- <= 2: p = 6 / 16.
    w, p = stats.wilcoxon([1.0, -2.0, 3.0, 4.0])
    assert w == 2.0 and p == pytest.approx(6 / 16)


def test_wilcoxon_drops_zeros_and_is_undefined_without_differences():
    assert stats.wilcoxon([0.0, 0.0]) is None
    w, p = stats.wilcoxon([0.0, 1.0, 2.0, 3.0, 4.0, 5.0])
    assert p == pytest.approx(2 / 32)


@pytest.mark.parametrize("n", [6, 9, 12])
def test_wilcoxon_exact_p_is_the_share_of_sign_flips(n):
    rng = np.random.default_rng(n)
    for _ in range(3):
        d = rng.normal(0.3, 1.0, n)  # distinct magnitudes, mixed signs
        w, p = stats.wilcoxon(d)
        ref_w, ref_p = wilcoxon_by_enumeration(d)
        assert w == ref_w and p == pytest.approx(ref_p, rel=1e-12)


def test_wilcoxon_with_ties_in_a_small_sample_is_exact_over_mid_ranks():
    d = [0.5, -0.5, 1.0, 1.0, 2.0, -3.0, 3.0, 4.0, 4.0, 0.25]  # ties: mid-ranks
    w, p = stats.wilcoxon(d)
    ref_w, ref_p = wilcoxon_by_enumeration(d)
    assert w == ref_w and p == pytest.approx(ref_p, rel=1e-9)


@pytest.mark.parametrize("ties", [False, True])
def test_wilcoxon_large_samples_use_the_normal_approximation(ties):
    rng = np.random.default_rng(4)
    d = rng.normal(0.2, 1.0, 60 if not ties else 40)
    if ties:
        d = np.round(d, 1)  # many equal magnitudes: the variance's tie correction matters
    w, p = stats.wilcoxon(d)
    ref_w, ref_p = wilcoxon_normal(d)
    assert w == ref_w and p == pytest.approx(ref_p, rel=1e-9)


def test_paired_t_hand_worked():
    t, df, p = stats.paired_t([1.0, 2.0, 3.0], [2.0, 4.0, 6.0])
    # d = 1, 2, 3: mean 2, sd 1, t = 2 / (1 / sqrt 3); for 2 df, P(|T| >= t) = 1 - t/sqrt(t^2+2).
    assert t == pytest.approx(2 * math.sqrt(3)) and df == 2
    assert p == pytest.approx(1 - 2 * math.sqrt(3) / math.sqrt(12 + 2), rel=1e-12)
    assert stats.paired_t([1.0, 2.0], [2.0, 3.0]) is None  # no spread in the differences
    assert stats.paired_t([1.0], [2.0]) is None


def test_student_t_by_integration_matches_the_closed_forms():
    # The oracle itself: 1 df is Cauchy, 2 df has a closed form.
    assert student_t_two_sided(1.7, 1) == pytest.approx(1 - 2 * math.atan(1.7) / math.pi, 1e-10)
    assert student_t_two_sided(0.9, 2) == pytest.approx(1 - 0.9 / math.sqrt(0.81 + 2), 1e-10)


def test_paired_t_by_the_formula_and_statsmodels():
    rng = np.random.default_rng(6)
    a = rng.uniform(0.5, 3.0, 15)
    b = a - 0.1 + rng.normal(0, 0.2, 15)
    t, df, p = stats.paired_t(a, b)
    ref_t, ref_df, ref_p = paired_t_by_formula(a, b)
    assert t == pytest.approx(ref_t, rel=1e-12) and df == ref_df
    assert p == pytest.approx(ref_p, rel=1e-8)
    sm_t, sm_p, sm_df = sm_weightstats.DescrStatsW(b - a).ttest_mean(0.0)
    assert t == pytest.approx(sm_t, rel=1e-12) and df == sm_df and p == pytest.approx(sm_p)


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
