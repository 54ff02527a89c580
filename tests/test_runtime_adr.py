"""ADR: without smoothing the runtime's command is the map itself, u_ADR = φ(u)."""

import numpy as np
import pytest

import adr
from test_runtime_support import glide, person_map, released, two_axis_map


@pytest.mark.parametrize("lookup", ["exact", "nearest", "bilinear"])
def test_step_equals_the_map_for_random_inputs_without_guard(lookup):
    m = person_map(lookup)
    r = adr.Remapper(m, guard=False)
    u = np.random.default_rng(1).uniform(-1.0, 1.0, (2000, 3))
    out = np.array([r.step(ui, 0.01 * i) for i, ui in enumerate(u)])
    np.testing.assert_array_equal(out, m(u))


def test_step_clips_inputs_outside_u_like_the_map():
    m = person_map()
    r = adr.Remapper(m, guard=False)
    u = np.random.default_rng(2).uniform(-3.0, 3.0, (500, 3))
    out = np.array([r.step(ui, 0.01 * i) for i, ui in enumerate(u)])
    np.testing.assert_array_equal(out, m(np.clip(u, -1.0, 1.0)))


def test_step_equals_the_map_with_guard_once_the_interlock_has_released():
    m = person_map()
    r = adr.Remapper(m)
    t = released(r)
    # A slow tour: out to the right, round to the back, and home.
    path = [(0.0, 0.0, 0.0), (0.5, 0.1, 0.3), (-0.2, -0.4, -0.2), (0.0, 0.0, 0.0)]
    for a, b in zip(path, path[1:]):
        u, times, out = glide(r, a, b, t)
        np.testing.assert_array_equal(out, m(u))
        t = times[-1] + 0.01
    assert not r.state.fault


def test_state_reports_the_raw_sample_and_its_image():
    m = person_map()
    r = adr.Remapper(m, guard=False)
    u = np.array([0.3, -0.2, 0.1])
    out = r.step(u, 0.0)
    s = r.state
    np.testing.assert_array_equal(s.raw, u)
    np.testing.assert_array_equal(s.mapped, m(u))
    np.testing.assert_array_equal(s.output, out)
    assert s.t == 0.0 and not s.fault and s.fault_reason is None


def test_step_accepts_lists_and_returns_a_numpy_vector():
    m = person_map()
    r = adr.Remapper(m, guard=False)
    out = r.step([0.3, -0.2, 0.1], 0.0)
    assert isinstance(out, np.ndarray) and out.shape == (3,) and out.dtype == np.float64
    np.testing.assert_array_equal(out, m(np.array([0.3, -0.2, 0.1])))


def test_two_axis_map_steps_with_two_values():
    m = two_axis_map()
    r = adr.Remapper(m, guard=False)
    u = np.random.default_rng(3).uniform(-1.0, 1.0, (200, 2))
    out = np.array([r.step(ui, 0.01 * i) for i, ui in enumerate(u)])
    assert out.shape == (200, 2)
    np.testing.assert_array_equal(out, m(u))


def test_sample_of_the_wrong_length_is_a_value_error():
    r = adr.Remapper(person_map())
    with pytest.raises(ValueError, match="3 values"):
        r.step([0.1, 0.2], 0.0)
