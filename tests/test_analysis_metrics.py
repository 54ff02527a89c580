"""The metrics on hand-made trial tables: colours, tallies, path length, time to first reach."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from adr.analysis.load import Study
from adr.analysis.metrics import (
    LOG_OFFSET,
    TEST_LOGRANK,
    TEST_MCNEMAR,
    TEST_TIME_T,
    TEST_TIME_WILCOXON,
    StatTest,
    adjust,
    analyse_study,
    colour,
    compare_targets,
    effort,
    group_effects,
    per_target,
    tally,
)
from hand_stats import paired_t_by_formula, wilcoxon_by_enumeration

PHASE = {"noADR": "baseline", "ADR": "ADR", "ADR_s": "ADR_s"}


def trials(rows):
    """rows: (condition, target_id, completed, time_to_first_reach or None, path, raw path)."""
    cols = list(zip(*rows))
    return {
        "participant": np.array(["P"] * len(rows)),
        "phase": np.array([PHASE[c] for c in cols[0]]),
        "condition": np.array(cols[0]),
        "trial": np.arange(len(rows)),
        "target_id": np.array(cols[1], dtype=np.int64),
        "completed": np.array(cols[2], dtype=bool),
        "time_to_first_reach": np.array([math.nan if v is None else v for v in cols[3]]),
        "time_to_complete": np.array(
            [v + 2 if v is not None and c else math.nan for v, c in zip(cols[3], cols[2])]
        ),
        "path_length": np.array(cols[4], dtype=float),
        "raw_path_length": np.array(cols[5], dtype=float),
        "reach_path_length": 0.8 * np.array(cols[4], dtype=float),
        "raw_reach_path_length": 0.8 * np.array(cols[5], dtype=float),
    }


# target 0 green, 1 blue, 2 red, 3 gray, 4 only in noADR, 5 only in ADR
HAND = trials(
    [
        ("noADR", 0, False, None, 3.0, 3.0),
        ("noADR", 1, True, 1.0, 2.0, 2.5),
        ("noADR", 2, True, 1.5, 1.0, 1.0),
        ("noADR", 3, False, None, 4.0, 4.0),
        ("noADR", 4, True, 2.0, 1.0, 1.0),
        ("ADR", 0, True, 0.8, 1.5, 0.9),
        ("ADR", 1, True, 0.6, 1.5, 1.0),
        ("ADR", 2, False, 0.9, 5.0, 5.0),  # entered within tolerance but did not hold
        ("ADR", 3, False, None, 4.0, 4.0),
        ("ADR", 5, True, 0.7, 1.0, 1.0),
    ]
)


@pytest.mark.parametrize(
    "before, after, expected",
    [
        (False, True, "green"),
        (True, True, "blue"),
        (True, False, "red"),
        (False, False, "gray"),
    ],
)
def test_colour_of_each_case(before, after, expected):
    assert colour(before, after) == expected


def test_each_hand_made_target_gets_its_colour():
    cmp = compare_targets(per_target(HAND, "noADR"), per_target(HAND, "ADR"), "ADR")
    assert {c.target_id: c.colour for c in cmp} == {0: "green", 1: "blue", 2: "red", 3: "gray"}


def test_tally_counts_colours_and_targets_not_in_both():
    cmp = compare_targets(per_target(HAND, "noADR"), per_target(HAND, "ADR"), "ADR")
    t = tally(cmp, "P", "ADR")
    assert (t.green, t.blue, t.red, t.gray) == (1, 1, 1, 1)
    assert t.compared == 4 and t.not_compared == 121


def test_reached_outcome_counts_a_first_entry():
    cmp = compare_targets(
        per_target(HAND, "noADR", outcome="reached"),
        per_target(HAND, "ADR", outcome="reached"),
        "ADR",
    )
    assert {c.target_id: c.colour for c in cmp}[2] == "blue"


def test_unknown_outcome_is_refused():
    with pytest.raises(ValueError, match="outcome must be one of"):
        per_target(HAND, "ADR", outcome="held")


def test_repeated_target_counts_if_any_trial_reached_it():
    t = trials(
        [
            ("ADR", 7, False, None, 9.0, 9.0),
            ("ADR", 7, True, 1.0, 2.0, 3.0),
            ("ADR", 7, True, 2.0, 4.0, 5.0),
        ]
    )
    r = per_target(t, "ADR")[7]
    assert r.success and r.n_trials == 3
    assert r.path_length == pytest.approx(3.0) and r.raw_path_length == pytest.approx(4.0)
    assert r.time_to_first_reach == pytest.approx(1.5)


def test_path_change_is_remapped_minus_noadr_for_blue_targets_only():
    cmp = {
        c.target_id: c
        for c in compare_targets(per_target(HAND, "noADR"), per_target(HAND, "ADR"), "ADR")
    }
    assert cmp[1].path_change == pytest.approx(1.5 - 2.0)
    assert cmp[1].raw_path_change == pytest.approx(1.0 - 2.5)
    # The reach phase: in these hand-made rows 0.8 of each path.
    assert cmp[1].raw_reach_relative == pytest.approx(1.0 / 2.5 - 1)
    assert cmp[1].raw_reach_change == pytest.approx(0.8 * (1.0 - 2.5))
    for tid in (0, 2, 3):
        assert math.isnan(cmp[tid].path_change) and math.isnan(cmp[tid].raw_reach_relative)


def _paired(n=40, seed=1, shift=-0.1, reached=None):
    """n targets (spread over the twist levels) in noADR and ADR; ADR faster by ``shift``."""
    rng = np.random.default_rng(seed)
    ids = np.arange(n) * 3
    t0 = rng.uniform(0.5, 3.0, n)
    t1 = np.clip(t0 + shift + rng.normal(0, 0.05, n), 0.05, None)
    p0 = rng.uniform(1, 3, n)
    p1 = p0 * rng.uniform(0.6, 1.1, n)
    ok1 = np.ones(n, bool) if reached is None else reached
    rows = [("noADR", int(i), True, float(a), b, b) for i, a, b in zip(ids, t0, p0)]
    rows += [
        ("ADR", int(i), bool(k), float(a) if k else None, b, b)
        for i, a, b, k in zip(ids, t1, p1, ok1)
    ]
    return trials(rows), ids, t0, t1, p0, p1


def test_effort_is_the_raw_reach_path_change_median_with_its_ci():
    t, ids, _, _, p0, p1 = _paired()
    e = effort(compare_targets(per_target(t, "noADR"), per_target(t, "ADR"), "ADR"))
    rel = p1 / p0 - 1
    assert e.n == 40
    assert e.raw.median == pytest.approx(np.median(rel))
    assert e.raw.low <= e.raw.median <= e.raw.high
    assert e.raw_difference.median == pytest.approx(np.median(0.8 * (p1 - p0)))
    iz = ids // 25
    for k in range(5):
        n, raw, _ = e.by_twist[k]
        assert n == int((iz == k).sum())
        if n:
            assert raw == pytest.approx(np.median(rel[iz == k]))
        else:
            assert math.isnan(raw)


def test_paired_time_pairs_by_target_and_tests_by_hand():
    t, _, t0, t1, _, _ = _paired(n=12)
    pa = analyse_study(Study(path=Path("x"), participant="P", trials=t))
    pt = pa.times["ADR"]
    assert pt.n == 12 and pt.difference.median == pytest.approx(np.median(t1 - t0))
    # Independent of the SciPy calls the analysis makes: the exact signed-rank p by all 2^12
    # sign flips, the paired t on log times by its formula and Student's density.
    w = pa.test("ADR", TEST_TIME_WILCOXON)
    ref_w, ref_p = wilcoxon_by_enumeration(t1 - t0)
    assert w.statistic == ref_w and w.p == pytest.approx(ref_p, rel=1e-12)
    tt = pa.test("ADR", TEST_TIME_T)
    ref_t, _, ref_p = paired_t_by_formula(np.log(t0 + LOG_OFFSET), np.log(t1 + LOG_OFFSET))
    assert tt.statistic == pytest.approx(ref_t, rel=1e-12) and tt.p == pytest.approx(
        ref_p, rel=1e-8
    )


def test_unreached_targets_are_censored_not_dropped():
    reached = np.arange(40) % 4 != 0  # ADR misses 10 of 40 targets
    t, *_ = _paired(reached=reached)
    pa = analyse_study(Study(path=Path("x"), participant="P", trials=t))
    assert pa.times["ADR"].n == 30
    c = pa.censored["ADR"]
    assert c.n == 40 and c.reached_reference == 40 and c.reached_condition == 30
    assert c.limit == 20.0
    # The ADR curve never gets below the 10 censored targets' share.
    assert c.curve_condition[1][-1] == pytest.approx(10 / 40)
    assert pa.test("ADR", TEST_LOGRANK) is not None


def test_mcnemar_is_one_test_per_tally():
    pa = analyse_study(Study(path=Path("x"), participant="P", trials=HAND))
    m = pa.test("ADR", TEST_MCNEMAR)
    assert m.n == 2 and m.p == pytest.approx(1.0)  # one green, one red


def test_holm_over_the_whole_family():
    tests = [StatTest("P", "ADR", "x", f"t{i}", 0.0, p, 5) for i, p in enumerate([0.01, 0.04])]
    assert [t.p_holm for t in adjust(tests)] == pytest.approx([0.02, 0.04])


def test_group_test_across_participants():
    analyses = []
    for k in range(6):
        t, *_ = _paired(seed=k, shift=-0.1 - 0.02 * k)
        analyses.append(analyse_study(Study(path=Path(str(k)), participant=f"P{k}", trials=t)))
    effects, tests, problems = group_effects(analyses)
    time = next(t for t in tests if t.condition == "ADR" and t.measure == "time")
    meds = [pa.times["ADR"].difference.median for pa in analyses]
    assert time.n == 6 and time.p == pytest.approx(wilcoxon_by_enumeration(meds)[1])
    assert time.p == pytest.approx(2 / 2**6)  # all six faster: exact, hand-worked
    one = group_effects(analyses[:1])[2]
    assert any("at least 2 participants" in p.message for p in one)


def test_analyse_study_says_what_it_could_not_compute():
    study = Study(path=Path("x"), participant="P", trials=HAND)
    pa = analyse_study(study)
    assert set(pa.tallies) == {"ADR"}
    t = pa.tallies["ADR"]
    assert (t.green, t.blue, t.red, t.gray) == (1, 1, 1, 1)
    assert pa.efforts["ADR"].n == 1
    only_adr = {k: v[HAND["condition"] == "ADR"] for k, v in HAND.items()}
    pa2 = analyse_study(Study(path=Path("x"), participant="P", trials=only_adr))
    assert pa2.tallies == {}
    assert any("could not compute: no ¬ADR" in p.message for p in pa2.problems)


def test_no_common_targets_is_stated():
    t = trials([("noADR", 1, True, 1.0, 1.0, 1.0), ("ADR", 2, True, 1.0, 1.0, 1.0)])
    pa = analyse_study(Study(path=Path("x"), participant="P", trials=t))
    assert pa.tallies == {} and pa.tests == []
    assert any("no target was presented in both" in p.message for p in pa.problems)


def test_censored_only_condition_is_stated_never_nan():
    t = trials(
        [("noADR", i, True, 1.0 + i / 10, 1.0, 1.0) for i in range(5)]
        + [("ADR", i, False, None, 2.0, 2.0) for i in range(5)]
    )
    pa = analyse_study(Study(path=Path("x"), participant="P", trials=t))
    assert "ADR" not in pa.times and "ADR" not in pa.efforts
    text = " ".join(p.message for p in pa.problems)
    assert "could not compute: no target was reached in the remapped condition" in text
    assert "effort: could not compute" in text
    assert pa.censored["ADR"].reached_condition == 0
    for test in pa.tests:
        assert math.isfinite(test.p) and math.isfinite(test.statistic)
