"""The start-up interlock: after construction, reset() or a fault that reached neutral, the output
stays neutral until the raw stick is seen within max(deadzone, 0.05) of neutral on x–y and twist.
"""

import numpy as np
import pytest

import adr
from test_runtime_support import glide, person_map, released

RATE = 100.0
DT = 1.0 / RATE
POSE = (0.3, 0.1, 0.2)


def steady(r, u, t0, n=30):
    """Holds the stick still at `u` for n ticks; returns the outputs and the next free time."""
    out = np.array([r.step(u, t0 + i * DT) for i in range(n)])
    return out, t0 + n * DT


def test_output_is_neutral_after_construction_until_the_stick_is_centred():
    m = person_map()
    r = adr.Remapper(m)
    assert r.state.interlocked
    out, t = steady(r, POSE, 0.0)
    assert np.all(out == 0.0) and r.state.interlocked and not r.state.fault
    u, times, out = glide(r, POSE, (0.0, 0.0, 0.0), t, rate=RATE)
    assert not r.state.interlocked
    u, _, out = glide(r, (0.0, 0.0, 0.0), POSE, times[-1] + DT, rate=RATE)
    np.testing.assert_array_equal(out, m(u))


def test_interlock_lets_go_at_the_first_sample_within_the_radius():
    m = person_map()
    r = adr.Remapper(m)
    # Sliding in along x: locked at 0.051, free at 0.049 (the default radius is 0.05).
    for i, x in enumerate([0.2, 0.1, 0.06, 0.051]):
        assert np.all(r.step([x, 0.0, 0.0], i * DT) == 0.0) and r.state.interlocked
    out = r.step([0.049, 0.0, 0.0], 4 * DT)
    assert not r.state.interlocked
    np.testing.assert_array_equal(out, m(np.array([0.049, 0.0, 0.0])))


def test_interlock_radius_is_euclidean_on_x_y():
    r = adr.Remapper(person_map())
    # Each axis is within 0.05, the x–y distance (0.0566) is not.
    r.step([0.04, 0.04, 0.0], 0.0)
    assert r.state.interlocked
    r.step([0.03, 0.03, 0.0], DT)
    assert not r.state.interlocked


def test_interlock_needs_the_twist_centred_too():
    r = adr.Remapper(person_map())
    steady(r, (0.0, 0.0, 0.2), 0.0)
    assert r.state.interlocked
    r.step([0.0, 0.0, -0.06], 1.0)
    assert r.state.interlocked
    r.step([0.0, 0.0, -0.04], 1.0 + DT)
    assert not r.state.interlocked


def test_interlock_radius_grows_to_a_larger_deadzone():
    wide = adr.Remapper(person_map(deadzone=0.1))
    narrow = adr.Remapper(person_map())
    for r in (wide, narrow):
        r.step([0.3, 0.0, 0.0], 0.0)
        r.step([0.08, 0.0, 0.08], 0.5)
    assert not wide.state.interlocked
    assert narrow.state.interlocked


def test_reset_brings_the_interlock_back():
    r = adr.Remapper(person_map(), smoothing=True)
    t = released(r, rate=RATE)
    _, times, _ = glide(r, (0.0, 0.0, 0.0), POSE, t, rate=RATE)
    r.reset()
    assert r.state.interlocked
    assert np.all(r.state.output == 0.0)
    out, _ = steady(r, POSE, times[-1] + DT)
    assert np.all(out == 0.0) and r.state.interlocked


def test_reset_forgets_the_clock():
    # After reset the runtime takes any time as a fresh start, also an earlier one.
    r = adr.Remapper(person_map())
    steady(r, (0.0, 0.0, 0.0), 10.0)
    r.reset()
    r.step([0.0, 0.0, 0.0], 0.0)
    assert not r.state.fault and not r.state.interlocked


def test_fault_that_reached_neutral_brings_the_interlock_back():
    r = adr.Remapper(person_map())
    t = released(r, rate=RATE)
    _, times, _ = glide(r, (0.0, 0.0, 0.0), POSE, t, rate=RATE)
    t = times[-1]
    for _ in range(40):  # 0.4 s > max_hold
        t += DT
        r.step(None, t)
    out, _ = steady(r, POSE, t + DT)
    assert np.all(out == 0.0) and r.state.interlocked and not r.state.fault


def test_fault_shorter_than_max_hold_keeps_the_interlock_off():
    m = person_map()
    r = adr.Remapper(m)
    t = released(r, rate=RATE)
    _, times, _ = glide(r, (0.0, 0.0, 0.0), POSE, t, rate=RATE)
    t = times[-1]
    for _ in range(20):  # 0.2 s < max_hold
        t += DT
        r.step(None, t)
    out = r.step(POSE, t + DT)
    assert not r.state.interlocked
    np.testing.assert_array_equal(out, m(np.array(POSE)))


@pytest.mark.parametrize("smoothing", [False, True])
def test_guard_off_has_no_interlock(smoothing):
    m = person_map()
    r = adr.Remapper(m, guard=False, smoothing=smoothing)
    assert not r.state.interlocked
    out = r.step(POSE, 0.0)
    assert not r.state.interlocked
    np.testing.assert_array_equal(out, m(np.array(POSE)))


def test_guard_off_passes_a_dropout_as_neutral_without_interlock():
    m = person_map()
    r = adr.Remapper(m, guard=False)
    r.step(POSE, 0.0)
    assert np.all(r.step(None, 0.01) == 0.0)
    out = r.step(POSE, 2.0)
    assert not r.state.interlocked and not r.state.fault
    np.testing.assert_array_equal(out, m(np.array(POSE)))
