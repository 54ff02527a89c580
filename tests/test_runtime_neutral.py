"""Non-finite input never drives: exact neutral with the guard off, in every smoothing mode.

With the guard on, a non-finite sample is a fault (held, decaying, then neutral; see
test_runtime_guard.py). With it off, the map's own rule applies to the whole runtime: a
non-finite row is neutral, whatever the smoothing remembers.
"""

import math

import numpy as np
import pytest

import adr
from test_runtime_support import person_map, tremor_signal

SMOOTHING = [False, True]
BAD = [
    (math.inf, 0.0, 0.0),
    (-math.inf, 0.2, 0.1),
    (0.3, math.nan, 0.0),
    (0.3, 0.1, math.inf),
    (math.nan, math.nan, math.nan),
]


@pytest.mark.parametrize("smoothing", SMOOTHING)
@pytest.mark.parametrize("bad", BAD, ids=repr)
def test_non_finite_sample_with_the_guard_off_is_exact_neutral(smoothing, bad):
    # Measured on the old runtime: step([inf, 0, 0]) with guard=False gave [1.0, 0.0063, 0.0].
    r = adr.Remapper(person_map(), guard=False, smoothing=smoothing)
    np.testing.assert_array_equal(r.step(list(bad), 0.0), [0.0, 0.0, 0.0])
    assert np.all(r.state.mapped == 0.0)


@pytest.mark.parametrize("smoothing", SMOOTHING)
@pytest.mark.parametrize("bad", BAD, ids=repr)
def test_non_finite_sample_after_smoothed_motion_is_exact_neutral(smoothing, bad):
    # Measured on the old runtime: with smoothing, a NaN gave alpha times the moving average.
    xyz, t = tremor_signal(60.0, seconds=4.0)
    r = adr.Remapper(person_map(), guard=False, smoothing=smoothing, f_lower=4.0, f_upper=8.0)
    r.run(xyz, t)
    assert np.any(r.state.output != 0.0)
    if smoothing:
        assert r.state.alpha > 0.0
    np.testing.assert_array_equal(r.step(list(bad), t[-1] + 1 / 60), [0.0, 0.0, 0.0])
    # The next good sample continues from the history the bad tick did not touch.
    a = adr.Remapper(person_map(), guard=False, smoothing=smoothing, f_lower=4.0, f_upper=8.0)
    a.run(xyz, t)
    u = xyz[-1] + 0.001
    np.testing.assert_array_equal(r.step(u, t[-1] + 2 / 60), a.step(u, t[-1] + 2 / 60))


@pytest.mark.parametrize("smoothing", SMOOTHING)
@pytest.mark.parametrize("guard", [True, False])
def test_missing_sample_in_run_is_exact_neutral_without_guard_and_held_with_it(smoothing, guard):
    xyz, t = tremor_signal(60.0, seconds=4.0)
    xyz[-1] = [math.inf, 0.0, 0.0]
    out = adr.Remapper(person_map(), guard=guard, smoothing=smoothing).run(xyz, t)
    if guard:
        assert np.all(np.abs(out[-1]) <= np.abs(out[-2]))
    else:
        np.testing.assert_array_equal(out[-1], [0.0, 0.0, 0.0])
