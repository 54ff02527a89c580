"""The simulated participant on its own: body limits, controller, disturbances, determinism.

The closed loops here display the stick itself (or a fixed linear gain); the task's own loop is
tested with the task.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from adr.input import InputSource
from adr.sim import PRESETS, ParticipantParams, ReachRegion, SimulatedParticipant, make_participant

RATE = 60.0


def play(participant, target, seconds, display=lambda u: u):
    """Runs observe/read at 60 Hz; ``target`` is a fixed target, None, or a function of t."""
    shown = np.zeros(3)
    sticks, times = [], []
    for k in range(int(round(seconds * RATE))):
        t = k / RATE
        tgt = target(t) if callable(target) else target
        participant.observe(t, tgt, shown)
        t_read, u = participant.read()
        assert t_read == t
        shown = np.asarray(display(u), dtype=float)
        sticks.append(u)
        times.append(t)
    return np.array(times), np.array(sticks)


def quiet(preset="full", **overrides):
    """A participant without noise, for exact checks."""
    return make_participant(preset, 0, motor_noise=0.0, noise_floor=0.0, **overrides)


# --- the body -------------------------------------------------------------------------------


def test_radius_follows_fourier_coefficients():
    reach = ReachRegion(radius=(0.5, 0.2, 0.1))
    assert reach.radius_at(0.0) == pytest.approx(0.7)
    assert reach.radius_at(math.pi) == pytest.approx(0.3)
    assert reach.radius_at(math.pi / 2) == pytest.approx(0.6)
    assert reach.radius_at(-math.pi / 2) == pytest.approx(0.4)


def test_second_harmonic_uses_double_angle():
    reach = ReachRegion(radius=(0.5, 0.0, 0.0, 0.1, 0.05))
    for th in np.linspace(0, 2 * np.pi, 17):
        expected = 0.5 + 0.1 * math.cos(2 * th) + 0.05 * math.sin(2 * th)
        assert reach.radius_at(th) == pytest.approx(expected)


def test_radius_is_cut_by_the_square_gate():
    reach = ReachRegion(radius=(3.0,))
    assert reach.radius_at(0.0) == pytest.approx(1.0)
    assert reach.radius_at(math.pi / 4) == pytest.approx(math.sqrt(2.0))
    assert ReachRegion(radius=(3.0,), gate="circle").radius_at(math.pi / 4) == pytest.approx(1.0)


def test_notch_removes_its_depth_at_its_centre_only():
    reach = ReachRegion(radius=(0.8,), notch_deg=90.0, notch_width_deg=10.0, notch_depth=0.5)
    assert reach.radius_at(math.pi / 2) == pytest.approx(0.4)
    assert reach.radius_at(-math.pi / 2) == pytest.approx(0.8)
    # A dip makes the region non-convex: the chord between its flanks passes outside it.
    a, b = math.radians(70.0), math.radians(110.0)
    pa = reach.radius_at(a) * np.array([math.cos(a), math.sin(a)])
    pb = reach.radius_at(b) * np.array([math.cos(b), math.sin(b)])
    mid = (pa + pb) / 2
    assert not reach.contains([mid[0], mid[1], 0.0])


def test_reach_shrinks_with_twist_by_side():
    reach = ReachRegion(radius=(0.8,), twist_minus=0.4, twist_plus=0.8, twist_shrink=0.5)
    assert reach.radius_at(0.0, 0.8) == pytest.approx(0.4)
    assert reach.radius_at(0.0, -0.4) == pytest.approx(0.4)
    assert reach.radius_at(0.0, 0.4) == pytest.approx(0.8 * (1 - 0.5 * 0.25))


def test_projection_keeps_reachable_points_and_pulls_others_in_radially():
    reach = PRESETS["limited"].reach
    rng = np.random.default_rng(3)
    u = rng.uniform(-1.0, 1.0, size=(2000, 3))
    p = reach.project(u)
    assert reach.contains(p).all()
    inside = reach.contains(u)
    np.testing.assert_array_equal(p[inside], u[inside])
    moved = ~inside & (np.hypot(u[:, 0], u[:, 1]) > 0)
    np.testing.assert_allclose(
        np.arctan2(p[moved, 1], p[moved, 0]), np.arctan2(u[moved, 1], u[moved, 0]), atol=1e-12
    )


def test_bad_reach_parameters_are_refused_with_the_reason():
    with pytest.raises(ValueError, match="reach of .* <= 0"):
        ReachRegion(radius=(0.2, 0.5, 0.0))
    with pytest.raises(ValueError, match="odd number"):
        ReachRegion(radius=(0.5, 0.1))
    with pytest.raises(ValueError, match="twist_plus"):
        ReachRegion(twist_plus=1.5)
    with pytest.raises(ValueError, match="gate"):
        ReachRegion(gate="hexagon")


# --- what comes out -------------------------------------------------------------------------


@pytest.mark.parametrize("preset", sorted(PRESETS))
def test_stick_never_leaves_the_reach_region(preset):
    participant = make_participant(preset, seed=11)
    reach = participant.params.reach
    rng = np.random.default_rng(5)
    targets = rng.uniform(-1.0, 1.0, size=(40, 3))
    # Adversarial displays too: the participant must stay within its body whatever it sees.
    displays = [lambda u: u, lambda u: -u, lambda u: np.clip(4.0 * u, -1, 1)]
    for display in displays:
        participant.reset()
        _, sticks = play(
            participant, lambda t: targets[int(t) % 40] if int(t) % 5 else None, 20.0, display
        )
        assert np.all(np.abs(sticks) <= 1.0)
        assert reach.contains(sticks, tol=1e-9).all()


def test_same_seed_gives_the_same_samples():
    kwargs = dict(tremor_hz=6.0, tremor_amplitude=0.03, spasm_rate=0.5)
    a = play(make_participant("spasm", 7, **kwargs), np.array([0.5, -0.3, 0.2]), 10.0)[1]
    b = play(make_participant("spasm", 7, **kwargs), np.array([0.5, -0.3, 0.2]), 10.0)[1]
    c = play(make_participant("spasm", 8, **kwargs), np.array([0.5, -0.3, 0.2]), 10.0)[1]
    np.testing.assert_array_equal(a, b)
    assert not np.array_equal(a, c)


def test_reset_replays_the_same_samples():
    participant = make_participant("tremor", 2)
    first = play(participant, np.array([0.4, 0.4, 0.0]), 5.0)[1]
    participant.reset()
    np.testing.assert_array_equal(play(participant, np.array([0.4, 0.4, 0.0]), 5.0)[1], first)


def test_is_an_input_source_that_stops_when_closed():
    participant = make_participant("full")
    assert isinstance(participant, InputSource)
    participant.close()
    assert participant.read()[1] is None


def test_without_observations_time_advances_at_the_tick_rate_and_stick_rests():
    participant = quiet()
    times, sticks = [], []
    for _ in range(30):
        t, u = participant.read()
        times.append(t)
        sticks.append(u)
    np.testing.assert_allclose(np.diff(times), 1.0 / RATE)
    np.testing.assert_array_equal(np.array(sticks), 0.0)


def test_a_clock_that_starts_again_is_a_new_phase_not_a_freeze():
    participant = make_participant("full", 1)
    target = np.array([0.6, 0.0, 0.0])
    play(participant, target, 3.0)
    before = participant.state.stick
    # The task starts each phase's clock at 0 again.
    t, sticks = play(participant, None, 1.5)
    assert t[0] == 0.0
    np.testing.assert_allclose(sticks[0], before, atol=0.1)  # one tick on, not a jump
    assert np.abs(sticks[-1]).max() < 0.02  # let go and returned: time went on


# --- the controller -------------------------------------------------------------------------


def test_full_reach_participant_gets_to_an_easy_target_and_stays():
    target = np.array([0.4, -0.4, 0.4])
    t, sticks = play(make_participant("full", 1), target, 4.0)
    err = np.max(np.abs(sticks - target), axis=1)
    first = t[np.argmax(err < 0.05)]
    assert err.min() < 0.05 and first < 2.0
    assert np.all(err[t > first + 0.5] < 0.1)


def test_limited_participant_cannot_reach_beyond_its_reach_but_presses_against_it():
    participant = make_participant("severe", 1)
    reach = participant.params.reach
    target = np.array([-0.8, -0.8, 0.0])
    t, sticks = play(participant, target, 6.0)
    late = sticks[t > 3.0]
    theta = np.arctan2(late[:, 1], late[:, 0])
    limit = reach.radius_at(theta, late[:, 2])
    rho = np.hypot(late[:, 0], late[:, 1])
    assert np.all(np.max(np.abs(late - target), axis=1) > 0.2)
    assert np.all(rho <= limit + 1e-9) and np.median(limit - rho) < 0.02


def test_twist_stays_within_its_weaker_side():
    participant = make_participant("twist_biased", 1)
    _, sticks = play(participant, np.array([0.0, 0.0, -0.8]), 4.0)
    assert sticks[:, 2].min() >= -participant.params.reach.twist_minus - 1e-12
    assert sticks[-1, 2] == pytest.approx(-participant.params.reach.twist_minus, abs=0.03)


def test_copes_with_a_display_gain_it_does_not_know():
    # Shown = 3 x stick: without adapting, a proportional loop with this delay would oscillate.
    target = np.array([0.6, 0.3, -0.6])
    participant = make_participant("full", 4)
    t, sticks = play(participant, target, 6.0, display=lambda u: np.clip(3.0 * u, -1, 1))
    shown = np.clip(3.0 * sticks, -1, 1)
    err = np.max(np.abs(shown - target), axis=1)
    assert np.all(err[t > 3.0] < 0.1)
    gain_xy, gain_z = participant.state.display_gain
    assert gain_xy == pytest.approx(3.0, rel=0.15) and gain_z == pytest.approx(3.0, rel=0.15)


def test_steers_by_the_display_when_the_display_is_mirrored():
    # Monotone but not the identity: x shown at 0.5 x stick. It reaches shown x = 0.4.
    target = np.array([0.4, 0.0, 0.0])
    display = lambda u: np.array([0.5 * u[0], u[1], u[2]])  # noqa: E731
    t, sticks = play(make_participant("full", 2), target, 6.0, display)
    assert 0.5 * sticks[-60:, 0].mean() == pytest.approx(0.4, abs=0.03)


def test_reacts_only_after_its_delay():
    participant = quiet(delay=0.25)
    t, sticks = play(participant, lambda t: None if t < 1.0 else np.array([0.5, 0.5, 0.5]), 2.0)
    moved = t[np.any(sticks != 0.0, axis=1)]
    assert moved.min() == pytest.approx(1.0 + 0.25, abs=1e-9)


def test_respects_its_speed_limit():
    participant = quiet(max_speed=0.5, max_twist_speed=0.3)
    _, sticks = play(participant, np.array([0.8, 0.0, 0.8]), 3.0)
    steps = np.diff(sticks, axis=0) * RATE
    assert np.hypot(steps[:, 0], steps[:, 1]).max() <= 0.5 + 1e-9
    assert np.abs(steps[:, 2]).max() <= 0.3 + 1e-9


def test_lets_go_between_targets_and_the_stick_returns_to_neutral():
    participant = make_participant("full", 3)
    t, sticks = play(participant, lambda t: np.array([0.8, 0.8, 0.8]) if t < 2.0 else None, 3.0)
    assert np.abs(sticks[t < 2.0]).max() > 0.7
    assert np.abs(sticks[t > 2.0 + participant.params.delay + 0.4]).max() < 0.02


# --- disturbances ---------------------------------------------------------------------------


def test_tremor_shows_at_its_frequency():
    participant = make_participant("full", 5, tremor_hz=7.0, tremor_amplitude=0.03)
    t, sticks = play(participant, np.array([0.2, 0.1, 0.0]), 16.0)
    x = sticks[t > 2.0, 0]
    x = x - x.mean()
    power = np.abs(np.fft.rfft(x * np.hanning(len(x)))) ** 2
    freqs = np.fft.rfftfreq(len(x), 1.0 / RATE)
    band = freqs > 1.0  # above the voluntary corrections
    assert freqs[band][np.argmax(power[band])] == pytest.approx(7.0, abs=0.15)


def test_tremor_amplitude_is_as_set():
    participant = quiet(tremor_hz=5.0, tremor_amplitude=0.04)
    t, sticks = play(participant, np.array([0.0, 0.0, 0.0]), 6.0)
    x = sticks[t > 1.0, 0]
    # The loop corrects a little of the tremor it sees; most of it gets through.
    assert (x.max() - x.min()) / 2 == pytest.approx(0.04, rel=0.25)


def test_spasm_bursts_come_at_their_rate_and_push_the_stick():
    rate = 0.5
    participant = quiet(spasm_rate=rate, spasm_duration=0.3, spasm_amplitude=0.5)
    onsets, spasming = 0, False
    target = np.array([0.3, 0.0, 0.0])
    shown = np.zeros(3)
    deviation = []
    for k in range(int(200 * RATE)):
        participant.observe(k / RATE, target, shown)
        _, shown = participant.read()
        state = participant.state
        onsets += state.in_spasm and not spasming
        spasming = state.in_spasm
        if state.in_spasm:
            deviation.append(np.abs(state.stick - state.intended).max())
    # Poisson with mean 100 (minus the time spent in bursts): 4 sd either side.
    assert 55 <= onsets <= 125
    assert np.median(deviation) > 0.1


def test_no_spasms_when_the_rate_is_zero():
    participant = make_participant("full", 1)
    target = np.array([0.3, 0.0, 0.0])
    shown = np.zeros(3)
    for k in range(600):
        participant.observe(k / RATE, target, shown)
        _, shown = participant.read()
        assert not participant.state.in_spasm


# --- making participants --------------------------------------------------------------------


def test_overrides_reach_parameters_by_name():
    participant = make_participant("full", 0, twist_plus=0.4, delay=0.3)
    assert participant.params.reach.twist_plus == 0.4
    assert participant.params.delay == 0.3
    assert PRESETS["full"].reach.twist_plus != 0.4  # the preset itself is unchanged


def test_unknown_preset_and_parameter_are_named():
    with pytest.raises(ValueError, match="choose from full, limited"):
        make_participant("athletic")
    with pytest.raises(ValueError, match="unknown participant parameter.*wobble"):
        make_participant("full", wobble=1.0)
    with pytest.raises(ValueError, match="delay must be >= 0"):
        make_participant("full", delay=-0.1)


def test_params_make_new_participants():
    params = ParticipantParams(name="mine", reach=ReachRegion(radius=(0.5,)), gain=2.0)
    participant = SimulatedParticipant(params, seed=1)
    _, sticks = play(participant, np.array([0.8, 0.0, 0.0]), 3.0)
    assert np.hypot(sticks[:, 0], sticks[:, 1]).max() <= 0.5 + 1e-12


def test_presets_span_the_population():
    cover = {name: p.reach.coverage() for name, p in PRESETS.items()}
    assert cover["full"] > 0.99
    assert cover["severe"] < cover["limited"] < 0.8
    biased = PRESETS["twist_biased"].reach
    assert biased.twist_minus < 0.75 * biased.twist_plus
    assert PRESETS["tremor"].tremor_amplitude > 0 and PRESETS["spasm"].spasm_rate > 0
