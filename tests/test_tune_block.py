"""One candidate tried in a block: common random numbers, the task's own targets, the
analysis's scores, the objective's formula by hand, and clear errors."""

import math

import numpy as np
import pytest

from adr.sim.presets import PRESETS
from adr.task.targets import derive_seed, presentation_order
from adr.tune import BlockSettings, decode, defaults_point, evaluate, read_baseline
from adr.tune.objective import Measures, measure, objective
from adr.tune.space import Candidate

FAST = BlockSettings(targets=6, warmup=3)
PERSON = PRESETS["full"]


def test_same_seed_same_block_and_a_fresh_seed_another(small_study):
    base = read_baseline(small_study)
    d = decode(defaults_point())
    a = evaluate(PERSON, base, d, 7, FAST)
    b = evaluate(PERSON, base, d, 7, FAST)
    assert a.error is None and a.measures == b.measures and a.targets == b.targets
    # The block is the first targets of the task's own ADR order for that seed.
    assert list(a.targets) == presentation_order(derive_seed(7, "ADR"), 6)
    c = evaluate(PERSON, base, d, 8, FAST)
    assert c.targets != a.targets


def test_candidates_with_one_seed_meet_the_same_targets_and_differ_by_their_options(small_study):
    base = read_baseline(small_study)
    d = decode(defaults_point())
    weak = Candidate(
        {**d.map_options, "max_gain": 1.0, "gamma": 2.0}, {"smoothing": "lowpass", "cutoff": 0.5}
    )
    a = evaluate(PERSON, base, d, 3, FAST)
    b = evaluate(PERSON, base, weak, 3, FAST)
    assert a.targets == b.targets
    assert a.measures != b.measures  # a heavy low-pass at 0.5 Hz changes the block


def test_the_objective_is_the_stated_formula_by_hand():
    # Four targets: two completed (paths 0.5 and 1.0, first reach 1 s and 3 s), one reached
    # but not held (first reach 5 s), one never reached (counted at the 20 s limit).
    trials = {
        "condition": np.array(["ADR"] * 4),
        "target_id": np.array([0, 1, 2, 3]),
        "completed": np.array([True, True, False, False]),
        "time_to_first_reach": np.array([1.0, 3.0, 5.0, np.nan]),
        "path_length": np.array([0.6, 1.1, 2.0, 3.0]),
        "raw_path_length": np.array([0.6, 1.1, 2.0, 3.0]),
        "reach_path_length": np.array([0.5, 1.0, 1.5, 3.0]),
        "raw_reach_path_length": np.array([0.5, 1.0, 1.5, 3.0]),
    }
    m = measure(trials, "ADR", 20.0)
    assert m.completion == 0.5
    assert m.time_to_first_reach == pytest.approx((1 + 3 + 5 + 20) / 4)
    assert m.raw_path == pytest.approx(0.75)
    assert m.objective == pytest.approx(0.5 - 0.5 * 7.25 / 20 - 0.1 * 0.75)
    assert objective(1.0, 0.0, 0.0, 20.0) == 1.0
    none = measure({**trials, "completed": np.zeros(4, bool)}, "ADR", 20.0)
    assert none.completion == 0.0 and none.raw_path == 0.0
    with pytest.raises(ValueError, match="no trials of condition 'ADR_s'"):
        measure(trials, "ADR_s", 20.0)
    with pytest.raises(ValueError, match="time limit"):
        measure(trials, "ADR", 0.0)


def test_a_map_that_cannot_be_built_is_a_result_with_the_engines_reason(small_study):
    xyz, t = read_baseline(small_study)
    r = evaluate(PERSON, (xyz[:2], t[:2]), decode(defaults_point()), 1, FAST)
    assert r.measures is None and "too few usable samples" in r.error
    assert math.isnan(r.objective)


def test_bad_runtime_options_are_a_value_error(small_study):
    base = read_baseline(small_study)
    bad = Candidate({}, {"smoothing": "lowpass", "cutoff": -1.0})
    with pytest.raises(ValueError, match="cutoff"):
        evaluate(PERSON, base, bad, 1, FAST)
    with pytest.raises(ValueError, match="targets"):
        evaluate(PERSON, base, decode(defaults_point()), 1, BlockSettings(targets=0))


def test_read_baseline_names_what_is_missing(tmp_path, small_study):
    with pytest.raises(ValueError, match="no such study folder"):
        read_baseline(tmp_path / "nobody")
    with pytest.raises(ValueError, match="no ticks.csv"):
        read_baseline(tmp_path)
    header = (small_study / "ticks.csv").read_text().splitlines()[0]
    (tmp_path / "ticks.csv").write_text(header + "\n")
    with pytest.raises(ValueError, match="no baseline samples"):
        read_baseline(tmp_path)
    xyz, t = read_baseline(small_study)
    assert xyz.shape[1] == 3 and len(t) == len(xyz) > 100


def test_measures_is_plain_data():
    m = Measures(0.8, 2.0, 1.0, 25, 20.0)
    assert m.objective == pytest.approx(0.8 - 0.05 - 0.1)
