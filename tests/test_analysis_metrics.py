"""The metrics on hand-made trial tables: colours, tallies, path length, time to first reach."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest
from scipy import stats

from adr.analysis.load import Study
from adr.analysis.metrics import (
    TimeTest,
    analyse_study,
    colour,
    compare_targets,
    path_change,
    per_target,
    tally,
    time_stats,
    time_test,
    times_to_first_reach,
)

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
    assert cmp[1].path_change_relative == pytest.approx(1.5 / 2.0 - 1)
    assert cmp[1].raw_path_change_relative == pytest.approx(1.0 / 2.5 - 1)
    for tid in (0, 2, 3):
        assert math.isnan(cmp[tid].path_change) and math.isnan(cmp[tid].raw_path_change)


def test_path_change_summary_matches_numpy():
    rng = np.random.default_rng(1)
    before = rng.uniform(1, 3, 40)
    after = rng.uniform(1, 3, 40)
    raw_after = rng.uniform(0.5, 2, 40)
    ids = np.arange(40) * 3  # spread over the twist levels
    rows = [("noADR", int(i), True, 1.0, b, b) for i, b in zip(ids, before)]
    rows += [("ADR", int(i), True, 1.0, a, r) for i, a, r in zip(ids, after, raw_after)]
    t = trials(rows)
    cmp = compare_targets(per_target(t, "noADR"), per_target(t, "ADR"), "ADR")
    p = path_change(cmp, "P", "ADR")
    assert p.n == 40
    assert p.delivered_mean == pytest.approx(np.mean(after - before))
    assert p.delivered_sd == pytest.approx(np.std(after - before, ddof=1))
    assert p.raw_mean == pytest.approx(np.mean(raw_after - before))
    assert p.raw_relative == pytest.approx(np.mean(raw_after / before - 1))
    iz = ids // 25
    for k in range(5):
        n, d, r = p.by_twist[k]
        assert n == int((iz == k).sum())
        if n:
            assert d == pytest.approx(np.mean((after - before)[iz == k]))


def test_time_to_first_reach_uses_trials_that_got_there():
    assert sorted(times_to_first_reach(HAND, "ADR").tolist()) == [0.6, 0.7, 0.8, 0.9]
    ts = time_stats(times_to_first_reach(HAND, "noADR"), "P", "noADR")
    assert ts.n == 3
    assert ts.mean == pytest.approx(1.5) and ts.sd == pytest.approx(0.5)


def test_welch_test_matches_scipy_and_the_formula():
    rng = np.random.default_rng(2)
    a = rng.normal(2.0, 0.8, 60)
    b = rng.normal(1.6, 0.4, 45)
    res = time_test(a, b, "P", "ADR")
    ref = stats.ttest_ind(b, a, equal_var=False)
    assert res.t == pytest.approx(ref.statistic) and res.p == pytest.approx(ref.pvalue)
    va, vb = a.var(ddof=1) / a.size, b.var(ddof=1) / b.size
    assert res.t == pytest.approx((b.mean() - a.mean()) / math.sqrt(va + vb))
    df = (va + vb) ** 2 / (va**2 / (a.size - 1) + vb**2 / (b.size - 1))
    assert res.df == pytest.approx(df)
    assert res.p == pytest.approx(2 * stats.t.sf(abs(res.t), df))
    assert (res.n_reference, res.n_condition) == (60, 45)
    assert "Welch" in res.test and "two-sided" in res.test


def test_welch_test_on_known_values():
    # Worked by hand: means 3 and 6, variances 1 and 1, n = 3 each: t = 3 / sqrt(2/3).
    res = time_test(np.array([2.0, 3.0, 4.0]), np.array([5.0, 6.0, 7.0]), "P", "ADR")
    assert res.t == pytest.approx(3 / math.sqrt(2 / 3))
    assert res.df == pytest.approx(4.0)


def test_welch_test_is_undefined_without_enough_data():
    assert time_test(np.array([1.0]), np.array([1.0, 2.0]), "P", "ADR") is None
    assert time_test(np.array([1.0, 1.0]), np.array([2.0, 2.0]), "P", "ADR") is None


@pytest.mark.parametrize(
    "p, stars", [(0.0005, "***"), (0.005, "**"), (0.03, "*"), (0.2, "n.s."), (math.nan, "")]
)
def test_significance_marks(p, stars):
    assert TimeTest("P", "ADR", 1.0, p, 10.0, 5, 5).stars == stars


def test_analyse_study_says_what_it_could_not_compute():
    study = Study(path=Path("x"), participant="P", trials=HAND)
    pa = analyse_study(study)
    assert set(pa.tallies) == {"ADR"}
    t = pa.tallies["ADR"]
    assert (t.green, t.blue, t.red, t.gray) == (1, 1, 1, 1)
    assert pa.paths["ADR"].n == 1
    assert pa.tests["ADR"].n_reference == 3 and pa.tests["ADR"].n_condition == 4
    only_adr = {k: v[HAND["condition"] == "ADR"] for k, v in HAND.items()}
    pa2 = analyse_study(Study(path=Path("x"), participant="P", trials=only_adr))
    assert pa2.tallies == {}
    assert any("no ¬ADR" in p.message for p in pa2.problems)
