"""The guard: dropouts, non-finite samples, implausible jumps and broken clocks are faults.

A fault holds the last good output, decaying as exp(-elapsed / decay) with elapsed measured from
the last good sample, and gives exactly neutral once it has lasted max_hold (then the start-up
interlock applies). The next good sample ends a shorter fault.
"""

import math
import subprocess
import sys
import textwrap

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import adr
from test_runtime_support import glide, person_map, released

RATE = 100.0
DT = 1.0 / RATE
POSE = (0.35, 0.15, 0.2)


def holding(pose=POSE, **options):
    """A Remapper (ADR) whose stick was moved slowly to `pose`: (remapper, t of the last good
    sample, output there)."""
    r = adr.Remapper(person_map(), **options)
    t = released(r, rate=RATE)
    _, times, out = glide(r, (0.0, 0.0, 0.0), pose, t, rate=RATE)
    assert not r.state.fault and np.any(out[-1] != 0.0)
    return r, times[-1], out[-1]


def held(last_output, elapsed, decay):
    return last_output * math.exp(-elapsed / decay)


@pytest.mark.parametrize("seconds, decay", [(0.05, 0.1), (0.15, 0.1), (0.28, 0.1), (0.2, 0.05)])
def test_short_dropout_holds_the_last_output_decaying_with_time_constant(seconds, decay):
    r, t_good, last = holding(decay=decay)
    for k in range(1, int(round(seconds * RATE)) + 1):
        t = t_good + k * DT
        out = r.step(None, t)
        assert r.state.fault and r.state.fault_reason == "missing"
        np.testing.assert_allclose(out, held(last, t - t_good, decay), rtol=1e-12, atol=0.0)


@pytest.mark.parametrize("seconds", [0.05, 0.28])
def test_short_dropout_recovers_on_the_next_good_sample(seconds):
    r, t_good, _ = holding()
    n = int(round(seconds * RATE))
    for k in range(1, n + 1):
        r.step(None, t_good + k * DT)
    u = np.array(POSE) + 0.002
    out = r.step(u, t_good + (n + 1) * DT)
    np.testing.assert_array_equal(out, person_map()(u))
    assert not r.state.fault and not r.state.interlocked


@pytest.mark.parametrize("seconds, max_hold", [(0.35, 0.3), (1.0, 0.3), (3.0, 0.3), (1.0, 0.5)])
def test_long_dropout_is_exactly_neutral_once_it_has_lasted_max_hold(seconds, max_hold):
    r, t_good, last = holding(max_hold=max_hold)
    for k in range(1, int(round(seconds * RATE)) + 1):
        t = t_good + k * DT
        out = r.step(None, t)
        elapsed = t - t_good
        if elapsed >= max_hold - 1e-9:
            assert np.all(out == 0.0), (elapsed, out)
        else:
            np.testing.assert_allclose(out, held(last, elapsed, 0.1), rtol=1e-12, atol=0.0)


def test_long_dropout_interlocks_until_the_stick_is_back_at_neutral():
    m = person_map()
    r, t_good, _ = holding()
    t = t_good
    for _ in range(50):
        t += DT
        r.step(None, t)
    assert r.state.interlocked
    # The signal returns with the stick still deflected: neutral, however long it stays there.
    u, times, out = glide(r, POSE, (0.0, 0.0, 0.0), t + DT, rate=RATE)
    centred = np.flatnonzero(~np.array([np.hypot(*v[:2]) > 0.05 or abs(v[2]) > 0.05 for v in u]))
    first = centred[0]
    assert np.all(out[:first] == 0.0)
    # Once centred the interlock lets go, and the stick drives the map again.
    u2, _, out2 = glide(r, (0.0, 0.0, 0.0), POSE, times[-1] + DT, rate=RATE)
    assert not r.state.interlocked
    np.testing.assert_array_equal(out2, m(u2))


def test_short_dropout_does_not_interlock():
    r, t_good, _ = holding()
    for k in range(1, 11):
        r.step(None, t_good + k * DT)
    assert not r.state.interlocked


@pytest.mark.parametrize(
    "bad",
    [
        (math.nan, 0.1, 0.2),
        (0.35, math.inf, 0.2),
        (0.35, 0.15, -math.inf),
        (math.nan, math.nan, math.nan),
    ],
)
def test_non_finite_sample_is_held_like_a_dropout(bad):
    r, t_good, last = holding()
    for k in range(1, 6):
        t = t_good + k * DT
        out = r.step(np.array(bad), t)
        assert r.state.fault and r.state.fault_reason == "non_finite"
        np.testing.assert_allclose(out, held(last, t - t_good, 0.1), rtol=1e-12, atol=0.0)


def test_nan_burst_ends_on_the_next_good_sample():
    r, t_good, _ = holding()
    for k in range(1, 8):
        r.step([math.nan, 0.1, 0.2], t_good + k * DT)
    out = r.step(POSE, t_good + 8 * DT)
    np.testing.assert_array_equal(out, person_map()(np.array(POSE)))
    assert not r.state.fault


def test_none_and_nan_samples_give_the_same_output():
    a, t_good, _ = holding(smoothing=True)
    b, _, _ = holding(smoothing=True)
    for k in range(1, 60):
        t = t_good + k * DT
        np.testing.assert_array_equal(a.step(None, t), b.step([math.nan] * 3, t))


def test_single_sample_spike_is_rejected_and_the_next_normal_sample_accepted():
    m = person_map()
    r, t_good, last = holding()
    spike = r.step((-0.6, 0.9, 0.2), t_good + DT)
    assert r.state.fault and r.state.fault_reason == "too_fast"
    np.testing.assert_allclose(spike, held(last, DT, 0.1), rtol=1e-12, atol=0.0)
    u = np.array(POSE) + 0.001
    out = r.step(u, t_good + 2 * DT)
    assert not r.state.fault
    np.testing.assert_array_equal(out, m(u))


@pytest.mark.parametrize("margin", [1.5, 3.0])
@pytest.mark.parametrize("factor, accepted", [(0.98, True), (1.02, False)])
def test_speed_limit_is_the_profile_bound_times_the_margin(margin, factor, accepted):
    limit = person_map().profile.speed_bound * margin
    r, t_good, _ = holding(pose=(0.1, 0.0, 0.0), speed_margin=margin)
    dt = 0.02
    u = np.array([0.1 + factor * limit * dt, 0.0, 0.0])
    r.step(u, t_good + dt)
    assert r.state.fault is not accepted
    if not accepted:
        assert r.state.fault_reason == "too_fast"


def test_a_fast_return_towards_neutral_is_not_a_fault():
    # A released stick springs back faster than the person moves; that is never the danger.
    r, t_good, _ = holding(pose=(0.3, 0.0, 0.0))
    limit = person_map().profile.speed_bound * 1.5
    assert 0.3 > 2 * limit * DT
    out = r.step([0.0, 0.0, 0.0], t_good + DT)
    assert not r.state.fault
    np.testing.assert_array_equal(out, [0.0, 0.0, 0.0])


def test_a_loop_that_stalled_longer_than_max_hold_resumes_interlocked():
    r, t_good, _ = holding()
    out = r.step(POSE, t_good + 1.0)
    assert r.state.interlocked and not r.state.fault
    np.testing.assert_array_equal(out, [0.0, 0.0, 0.0])


def test_a_clock_that_restarts_earlier_is_followed_after_the_hold_runs_out():
    r, t_good, _ = holding()
    t = t_good - 100.0
    for _ in range(int(math.ceil(0.3 * RATE)) + 1):
        t += DT
        r.step([0.0, 0.0, 0.0], t)
    assert np.all(r.state.output == 0.0)
    r.step([0.0, 0.0, 0.0], t + DT)
    assert not r.state.fault and not r.state.interlocked


def test_repeated_time_is_a_fault_that_holds_the_output():
    r, t_good, last = holding()
    out = r.step(POSE, t_good)
    assert r.state.fault and r.state.fault_reason == "time_not_advancing"
    assert np.all(np.abs(out) <= np.abs(last)) and np.all(np.abs(out) <= 1.0)


def test_backward_time_is_a_fault_and_the_next_later_sample_is_good():
    m = person_map()
    r, t_good, last = holding()
    out = r.step(POSE, t_good - 0.5)
    assert r.state.fault and r.state.fault_reason == "time_not_advancing"
    assert np.all(np.abs(out) <= np.abs(last))
    out = r.step(POSE, t_good + DT)
    assert not r.state.fault
    np.testing.assert_array_equal(out, m(np.array(POSE)))


def test_stuck_clock_still_reaches_neutral_within_max_hold_worth_of_ticks():
    r, t_good, _ = holding()
    outs = [r.step(POSE, t_good) for _ in range(int(math.ceil(0.3 * RATE)) + 2)]
    assert np.all(outs[-1] == 0.0)
    magnitude = [np.abs(o).max() for o in outs]
    assert all(b <= a for a, b in zip(magnitude, magnitude[1:]))


@pytest.mark.parametrize("t", [math.nan, math.inf, -math.inf])
def test_non_finite_time_is_a_fault(t):
    r, _, last = holding()
    out = r.step(POSE, t)
    assert r.state.fault and r.state.fault_reason == "time_not_finite"
    assert np.all(np.isfinite(out)) and np.all(np.abs(out) <= np.abs(last))


# -------------------------------------------------------------- anything at all, never a crash

values = st.floats(allow_nan=True, allow_infinity=True)
near = st.floats(-1.2, 1.2)
samples = st.one_of(
    st.none(),
    st.tuples(near, near, near),
    st.tuples(values, values, values),
)
steps = st.one_of(
    st.just(1.0 / 60.0),
    st.floats(1e-4, 0.05),
    st.just(0.0),
    st.floats(-2.0, 0.0),
    st.floats(0.0, 50.0),
    st.sampled_from([math.nan, math.inf, -math.inf, 1e9, 1e300, -1e300]),
)


def times(dts):
    """Clock readings from increments, huge jumps and broken readings included."""
    t, out = 0.0, []
    for dt in dts:
        v = t + dt
        out.append(v)
        if math.isfinite(v):
            t = v
    return out


@settings(max_examples=150, deadline=None)
@given(
    st.lists(st.tuples(samples, steps), max_size=120),
    st.sampled_from([False, True, "one_euro", "lowpass"]),
)
def test_any_sequence_of_samples_and_times_gives_finite_output_inside_u(ticks, smoothing):
    r = adr.Remapper(person_map(), smoothing=smoothing)
    for (u, _), t in zip(ticks, times([dt for _, dt in ticks])):
        out = r.step(None if u is None else list(u), t)
        assert out.shape == (3,)
        assert np.all(np.isfinite(out)) and np.all(np.abs(out) <= 1.0)
        assert np.array_equal(r.state.output, out)


# Without the guard, broken times reach the frequency counter directly.
@settings(max_examples=100, deadline=None)
@given(
    st.lists(st.tuples(samples, steps), max_size=120),
    st.sampled_from([False, True, "one_euro", "lowpass"]),
)
def test_any_sequence_without_guard_gives_finite_output_inside_u(ticks, smoothing):
    r = adr.Remapper(person_map(), smoothing=smoothing, guard=False)
    for (u, _), t in zip(ticks, times([dt for _, dt in ticks])):
        out = r.step(None if u is None else list(u), t)
        assert np.all(np.isfinite(out)) and np.all(np.abs(out) <= 1.0)


# ------------------------------------------------------------- the control path never stalls


def returns_within(seconds, code):
    """Runs `code` in a fresh interpreter; True if it finished (successfully) in time."""
    prelude = textwrap.dedent("""
        import numpy as np
        import adr
        t = np.arange(600) / 60.0
        xyz = np.column_stack([0.3 * np.sin(t), 0.3 * np.cos(t) - 0.3, 0.1 * np.sin(t)])
        m = adr.build_map(xyz, t, omit_unstable=False)
    """)
    try:
        subprocess.run(
            [sys.executable, "-c", prelude + textwrap.dedent(code)], timeout=seconds, check=True
        )
    except subprocess.TimeoutExpired:
        return False
    return True


def test_step_returns_promptly_after_a_huge_forward_time_jump():
    # E.g. the clock source changes from a monotonic clock to wall-clock seconds since 1970.
    code = """
        r = adr.Remapper(m)
        r.step([0.0, 0.0, 0.0], 0.0)
        r.step([0.0, 0.0, 0.0], 0.01)
        out = r.step([0.0, 0.0, 0.0], 1.7e9)
        assert np.all(np.abs(out) <= 1.0)
    """
    assert returns_within(10.0, code), (
        "step(u, t) did not return within 10 s after t jumped by 1.7e9 s"
    )


def test_step_returns_promptly_with_infinite_time_and_guard_off():
    code = """
        r = adr.Remapper(m, guard=False)
        r.step([0.0, 0.0, 0.0], 0.0)
        out = r.step([0.1, 0.0, 0.0], float("inf"))
        assert np.all(np.abs(out) <= 1.0)
    """
    assert returns_within(10.0, code), "step(u, inf) with guard=False did not return within 10 s"


# ---------------------------------------------------- the one fast move allowed: back to neutral

LIMIT = person_map().profile.speed_bound * 1.5  # the default speed_margin
RADIUS = 0.05  # the neutral radius with no deadzone


def test_a_sign_flip_in_one_tick_is_a_fault_and_the_output_does_not_follow():
    # Measured on the old guard: (+0.3, 0, 0) -> (-0.3, 0, 0) in 10 ms (60 units/s against a
    # bound of about 8) was accepted because |u| did not grow; the command went from +0.9 to -1.
    r, t_good, last = holding(pose=(0.3, 0.0, 0.0))
    assert last[0] > 0.8
    out = r.step([-0.3, 0.0, 0.0], t_good + 0.01)
    assert r.state.fault and r.state.fault_reason == "too_fast"
    np.testing.assert_allclose(out, held(last, 0.01, 0.1), rtol=1e-12, atol=0.0)


def test_a_90_degree_jump_in_one_tick_is_a_fault():
    # Measured on the old guard: a jump of 0.42 to the side in 10 ms was accepted.
    r, t_good, last = holding(pose=(0.3, 0.0, 0.0))
    out = r.step([0.0, 0.3, 0.0], t_good + 0.01)
    assert np.hypot(0.3, 0.3) > 0.42 > 5 * LIMIT * 0.01
    assert r.state.fault and r.state.fault_reason == "too_fast"
    np.testing.assert_allclose(out, held(last, 0.01, 0.1), rtol=1e-12, atol=0.0)


def test_a_stick_that_stays_flipped_is_never_followed():
    # The flipped reading persists (an axis inverted when the stick was plugged back in): the
    # output holds and decays, reaches neutral at max_hold and then waits for the stick to be
    # centred; it never shows the flipped direction, even once enough time has passed for a
    # person to have moved there.
    r, t_good, last = holding(pose=(0.3, 0.0, 0.0))
    t = t_good
    for _ in range(60):
        t += DT
        out = r.step([-0.3, 0.0, 0.0], t)
        assert np.all(out >= 0.0) and out[0] <= last[0]
    assert np.all(out == 0.0) and r.state.interlocked


def test_a_single_spike_across_neutral_then_the_old_position_recovers_at_once():
    m = person_map()
    r, t_good, _ = holding(pose=(0.3, 0.0, 0.0))
    r.step([-0.3, 0.0, 0.0], t_good + DT)
    assert r.state.fault
    out = r.step([0.301, 0.0, 0.0], t_good + 2 * DT)
    assert not r.state.fault
    np.testing.assert_array_equal(out, m([0.301, 0.0, 0.0]))


@pytest.mark.parametrize("overshoot", [0.0, 0.02, 0.045])
def test_a_released_stick_springing_back_with_a_small_overshoot_is_followed(overshoot):
    # Released from (0.5, 0.2, 0.15): the spring returns it in three ticks, past neutral by
    # `overshoot` (at most the neutral radius), then it settles.
    m = person_map()
    pose = np.array([0.5, 0.2, 0.15])
    r, t_good, _ = holding(pose=tuple(pose))
    d = pose / np.linalg.norm(pose)
    path = [0.6 * pose, 0.15 * pose, -overshoot * d, 0.3 * -overshoot * d, np.zeros(3)]
    for k, u in enumerate(path, start=1):
        out = r.step(u, t_good + k * DT)
        assert not r.state.fault, (k, r.state.fault_reason)
        np.testing.assert_array_equal(out, m(u))
    assert np.all(out == 0.0)
    assert np.linalg.norm(path[0] - pose) > LIMIT * DT  # the return is faster than the bound


def test_a_spring_back_that_overshoots_beyond_the_neutral_radius_is_a_fault():
    r, t_good, last = holding(pose=(0.4, 0.0, 0.0))
    r.step([0.1, 0.0, 0.0], t_good + DT)
    assert not r.state.fault
    r.step([-0.15, 0.0, 0.0], t_good + 2 * DT)
    assert r.state.fault and r.state.fault_reason == "too_fast"


def test_a_fast_return_that_swerves_to_the_side_is_a_fault():
    r, t_good, _ = holding(pose=(0.4, 0.0, 0.0))
    r.step([0.1, 0.2, 0.0], t_good + DT)
    assert r.state.fault and r.state.fault_reason == "too_fast"


def test_xy_springs_back_while_the_twist_is_still_held():
    m = person_map()
    r, t_good, _ = holding(pose=(0.5, 0.0, 0.2))
    out = r.step([0.0, 0.0, 0.2], t_good + DT)
    assert not r.state.fault
    np.testing.assert_array_equal(out, m([0.0, 0.0, 0.2]))


@pytest.mark.parametrize("smoothing", [True, "moving_average", "one_euro", "lowpass"])
def test_after_a_release_the_output_is_neutral_as_soon_as_the_stick_is(smoothing):
    # A tremor while deflected turns smoothing fully on; then the stick is let go. A smoother
    # that still remembered the deflection would keep driving after the person let go.
    r = adr.Remapper(person_map(), smoothing=smoothing, f_lower=4.0, f_upper=8.0)
    t = released(r, rate=RATE)
    _, times, _ = glide(r, (0.0, 0.0, 0.0), POSE, t, rate=RATE)
    t = times[-1]
    for k in range(1, 101):
        wobble = 0.01 * (1 if k % 2 else -1)
        r.step(np.array(POSE) + [wobble, -wobble, 0.0], t + k * DT)
        assert not r.state.fault
    t += 100 * DT
    assert smoothing != "moving_average" and smoothing is not True or r.state.alpha == 1.0
    out = r.step([0.0, 0.0, 0.0], t + DT)
    assert not r.state.fault
    np.testing.assert_array_equal(out, [0.0, 0.0, 0.0])


def toward_neutral(g, c, e):
    """The rule in the issue's words, for one part (x–y or twist) of a move from g to c that is
    faster than the bound allows: not farther from neutral than g, not past neutral by more than
    the neutral radius, not farther to the side than it; each with the e the person can move."""
    gn, cn = np.linalg.norm(g), np.linalg.norm(c)
    if cn > gn + e + 1e-12:
        return False
    if gn == 0.0:
        return True
    along = float(np.dot(c, g)) / gn
    side = np.sqrt(max(cn**2 - along**2, 0.0))
    return along >= -(RADIUS + e) - 1e-12 and side <= RADIUS + e + 1e-12


walk = st.lists(
    st.tuples(
        st.one_of(
            st.tuples(*[st.floats(-0.02, 0.02)] * 3).map(lambda d: ("step", d)),
            st.tuples(*[st.floats(-1.0, 1.0)] * 3).map(lambda d: ("jump", d)),
            st.floats(0.0, 1.2).map(lambda s: ("scale", s)),
        ),
        st.sampled_from([0.001, 0.004, 0.01, 1 / 60, 0.05]),
    ),
    max_size=150,
)


@settings(max_examples=200, deadline=None)
@given(walk)
def test_no_tick_moves_the_command_faster_than_the_bound_except_toward_neutral(moves):
    m = person_map()
    r = adr.Remapper(m)
    u, t = np.zeros(3), 0.0
    r.step(u, t)
    good_u, good_t, last_out = u.copy(), t, np.zeros(3)
    for (kind, v), dt in moves:
        if kind == "step":
            u = np.clip(u + v, -1.0, 1.0)
        elif kind == "jump":
            u = np.array(v)
        else:
            u = u * v  # toward neutral (s < 1), across it never, slightly out (s > 1)
            u = np.clip(u, -1.0, 1.0)
        t += dt
        out = r.step(u, t)
        s = r.state
        if s.fault:
            # Held and decaying: never toward the faulty sample, never growing.
            assert np.all(np.abs(out) <= np.abs(last_out)) and np.all(out * last_out >= 0.0)
        else:
            e = LIMIT * (t - good_t)
            if np.linalg.norm(u - good_u) > e * (1 + 1e-9):
                assert toward_neutral(good_u[:2], u[:2], e) and toward_neutral(
                    good_u[2:], u[2:], e
                ), (good_u, u, t - good_t)
            if not s.interlocked:
                np.testing.assert_array_equal(out, m(u))
            good_u, good_t = u.copy(), t
        last_out = out
