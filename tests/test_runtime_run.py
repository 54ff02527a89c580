"""`Remapper.run` replays a recording through the same path as `step`, tick by tick."""

import math

import numpy as np
import pytest

import adr
from test_runtime_support import person_map, tremor_signal, two_axis_map


def troubled_recording():
    """A recording with every kind of fault: NaN and inf rows, a spike, a long dropout (NaN for
    0.5 s), repeated and backward times, a NaN time, and a 12 Hz tremor for ADR_s."""
    xyz, t = tremor_signal(60.0, seconds=10.0, noise=3e-4)
    xyz, t = xyz.copy(), t.copy()
    xyz[100, 0] = math.nan
    xyz[101, 1] = math.inf
    xyz[150] = (-0.8, 0.9, 0.5)  # spike
    xyz[300:330] = math.nan  # long dropout: interlock afterwards
    xyz[330:360] *= np.linspace(0.0, 1.0, 30)[:, None]  # back through neutral
    t[400] = t[399]
    t[450] = t[449] - 0.3
    t[500] = math.nan
    xyz[520:523] = 3.0  # outside U
    return xyz, t


def stepped(r, xyz, t):
    return np.array([r.step(u, ti) for u, ti in zip(xyz, t)])


def states_equal(a, b):
    sa, sb = a.state, b.state
    for name in sa.__dataclass_fields__:
        x, y = getattr(sa, name), getattr(sb, name)
        if isinstance(x, np.ndarray):
            np.testing.assert_array_equal(x, y, err_msg=name)
        elif isinstance(x, float) and math.isnan(x):
            assert math.isnan(y), name
        else:
            assert x == y, name
    return True


@pytest.mark.parametrize("smoothing", [False, True])
@pytest.mark.parametrize("guard", [False, True])
def test_run_equals_repeated_step_on_a_recording_with_faults(smoothing, guard):
    xyz, t = troubled_recording()
    a = adr.Remapper(person_map(), smoothing=smoothing, guard=guard)
    b = adr.Remapper(person_map(), smoothing=smoothing, guard=guard)
    np.testing.assert_array_equal(a.run(xyz, t), stepped(b, xyz, t))


def test_the_troubled_recording_exercises_the_faults():
    xyz, t = troubled_recording()
    r = adr.Remapper(person_map(), smoothing=True)
    reasons = set()
    for u, ti in zip(xyz, t):
        r.step(u, ti)
        reasons.add(r.state.fault_reason)
    assert reasons >= {"non_finite", "too_fast", "time_not_advancing", "time_not_finite"}


def test_run_leaves_the_same_state_as_repeated_step():
    xyz, t = troubled_recording()
    a = adr.Remapper(person_map(), smoothing=True)
    b = adr.Remapper(person_map(), smoothing=True)
    a.run(xyz, t)
    stepped(b, xyz, t)
    assert states_equal(a, b)


def test_run_continues_from_the_current_state():
    xyz, t = troubled_recording()
    a = adr.Remapper(person_map(), smoothing=True)
    b = adr.Remapper(person_map(), smoothing=True)
    stepped(a, xyz[:250], t[:250])
    tail = a.run(xyz[250:], t[250:])
    np.testing.assert_array_equal(tail, stepped(b, xyz, t)[250:])


def test_run_on_a_two_axis_map_equals_repeated_step():
    xyz, t = troubled_recording()
    xy = np.ascontiguousarray(xyz[:, :2])
    a = adr.Remapper(two_axis_map(), smoothing=True)
    b = adr.Remapper(two_axis_map(), smoothing=True)
    out = a.run(xy, t)
    assert out.shape == (len(t), 2)
    np.testing.assert_array_equal(out, stepped(b, xy, t))


def test_run_of_nothing_gives_an_empty_array():
    r = adr.Remapper(person_map())
    assert r.run(np.zeros((0, 3)), np.zeros(0)).shape == (0, 3)


@pytest.mark.parametrize(
    "xyz, t",
    [
        (np.zeros((5, 2)), np.arange(5.0)),
        (np.zeros((5, 3)), np.arange(4.0)),
        (np.zeros(3), np.arange(1.0)),
        (np.zeros((5, 3)), np.zeros((5, 1))),
    ],
)
def test_run_rejects_mismatched_shapes(xyz, t):
    r = adr.Remapper(person_map())
    with pytest.raises(ValueError, match="shape|rows"):
        r.run(xyz, t)
