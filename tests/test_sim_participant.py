"""The simulated participant on its own: body limits, controller, disturbances, determinism.

The closed loops here display the stick itself (or a fixed linear gain); the task's own loop is
tested with the task.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from adr.input import InputSource
from adr.sim import (
    PAPER_PRESETS,
    PRESETS,
    ParticipantParams,
    ReachRegion,
    SimulatedParticipant,
    make_participant,
)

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
    """A participant without scatter, drift or practice, for exact checks."""
    kw = dict(endpoint_noise=0.0, noise_floor=0.0, sway=0.0, practice_boost=0.0)
    return make_participant(preset, 0, **{**kw, **overrides})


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
def test_the_hand_never_leaves_the_reach_region_nor_the_stick_the_gate(preset):
    participant = make_participant(preset, seed=11)
    reach = participant.params.reach
    rng = np.random.default_rng(5)
    targets = rng.uniform(-1.0, 1.0, size=(40, 3))
    # Adversarial displays too: the participant must stay within its body whatever it sees.
    displays = [lambda u: u, lambda u: -u, lambda u: np.clip(4.0 * u, -1, 1)]
    for display in displays:
        participant.reset()
        shown = np.zeros(3)
        for k in range(int(20 * RATE)):
            t = k / RATE
            participant.observe(t, targets[int(t) % 40] if int(t) % 5 else None, shown)
            _, u = participant.read()
            shown = display(u)
            assert np.all(np.abs(u) <= 1.0)
            assert reach.contains(participant.state.intended, tol=1e-9)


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
    assert np.all(err[t > 2.5] < 0.1)  # any overshoot corrected, then held


def test_limited_participant_cannot_reach_beyond_its_reach_but_presses_against_it():
    participant = make_participant("severe", 1, fatigue_reach=0.0)
    reach = participant.params.reach
    target = np.array([-0.8, -0.8, 0.0])
    t, sticks = play(participant, target, 6.0)
    late = sticks[t > 3.0]
    theta = np.arctan2(late[:, 1], late[:, 0])
    limit = reach.radius_at(theta, late[:, 2])
    rho = np.hypot(late[:, 0], late[:, 1])
    assert np.all(np.max(np.abs(late - target), axis=1) > 0.2)
    assert np.median(np.abs(limit - rho)) < 0.02


def test_twist_stays_within_its_weaker_side():
    participant = quiet("twist_biased", fatigue_reach=0.0)
    _, sticks = play(participant, np.array([0.0, 0.0, -0.9]), 4.0)
    assert sticks[:, 2].min() >= -participant.params.reach.twist_minus - 1e-12
    assert sticks[-1, 2] == pytest.approx(-participant.params.reach.twist_minus, abs=0.01)


def test_copes_with_a_display_gain_it_does_not_know():
    # Shown = 3 x stick: it first overshoots, then learns the gain from where the dot settles.
    participant = make_participant("full", 4)
    targets = [np.array([0.6, 0.3, -0.6]), np.array([-0.5, 0.4, 0.5]), np.array([0.3, -0.6, 0.6])]
    for target in targets * 3:
        t, sticks = play(participant, target, 4.0, display=lambda u: np.clip(3.0 * u, -1, 1))
        play(participant, None, 0.5)
    shown = np.clip(3.0 * sticks, -1, 1)
    err = np.max(np.abs(shown - targets[-1]), axis=1)
    assert np.all(err[t > 2.5] < 0.1)
    gain_xy, gain_z = participant.state.display_gain
    assert gain_xy == pytest.approx(3.0, rel=0.15) and gain_z == pytest.approx(3.0, rel=0.15)


def test_steers_by_the_display_when_the_display_is_scaled_on_one_axis():
    # Monotone but not the identity: x shown at 0.5 x stick. It reaches shown x = 0.4.
    target = np.array([0.4, 0.0, 0.0])
    display = lambda u: np.array([0.5 * u[0], u[1], u[2]])  # noqa: E731
    t, sticks = play(make_participant("full", 2), target, 6.0, display)
    assert 0.5 * sticks[-60:, 0].mean() == pytest.approx(0.4, abs=0.03)


def test_reacts_only_after_its_reaction_time():
    participant = quiet(reaction_time=0.25)
    t, sticks = play(participant, lambda t: None if t < 1.0 else np.array([0.5, 0.5, 0.5]), 2.0)
    moved = t[np.any(sticks != 0.0, axis=1)]
    assert 1.25 <= moved.min() <= 1.25 + 1.5 / RATE


def test_respects_its_speed_limit():
    participant = quiet(max_speed=0.5, max_twist_speed=0.3)
    _, sticks = play(participant, np.array([0.8, 0.0, 0.8]), 4.0)
    steps = np.diff(sticks, axis=0) * RATE
    assert np.hypot(steps[:, 0], steps[:, 1]).max() <= 0.5 + 1e-9
    assert np.abs(steps[:, 2]).max() <= 0.3 + 1e-9
    assert np.abs(steps[:, 2]).max() > 0.25  # and the slower axis uses its limit


def test_lets_go_between_targets_and_the_stick_returns_to_neutral():
    participant = make_participant("full", 3)
    t, sticks = play(participant, lambda t: np.array([0.8, 0.8, 0.8]) if t < 2.0 else None, 3.0)
    assert np.abs(sticks[t < 2.0]).max() > 0.7
    assert np.abs(sticks[t > 2.0 + participant.params.reaction_time + 0.4]).max() < 0.02


def reach_times(participant, targets, display=lambda u: u, tol=0.08, seconds=5.0):
    """Seconds from each target's onset until the dot is first within ``tol`` of it."""
    out = []
    for target in targets:
        play(participant, None, 0.6, display)
        t, sticks = play(participant, target, seconds, display)
        shown = np.array([display(u) for u in sticks])
        on = np.hypot(*(shown[:, :2] - target[:2]).T) <= tol
        on &= np.abs(shown[:, 2] - target[2]) <= 0.1
        out.append(t[np.argmax(on)] if on.any() else np.nan)
    return np.array(out)


def ring(radius, n=24, seed=0):
    rng = np.random.default_rng(seed)
    th = rng.uniform(0, 2 * np.pi, n)
    return [np.array([radius * np.cos(a), radius * np.sin(a), 0.0]) for a in th]


def test_farther_targets_take_longer():
    near = reach_times(quiet(), ring(0.25))
    far = reach_times(quiet(), ring(0.85))
    assert np.nanmedian(far) > np.nanmedian(near) + 0.1


def test_smaller_targets_take_longer():
    # Aiming at a narrower width: more bits, longer strokes, more corrections.
    wide = reach_times(make_participant("full", 1, aim=0.06), ring(0.6), tol=0.03)
    narrow = reach_times(make_participant("full", 1, aim=0.015), ring(0.6), tol=0.03)
    assert np.nanmedian(narrow) > np.nanmedian(wide) + 0.1


def test_a_higher_gain_is_not_free_speed():
    # The same displayed targets under gain 1 and gain 2 (learned first): not faster, and the
    # dot scatters more around the target while holding, since the hand's drift is magnified.
    targets = ring(0.6, n=30, seed=2)

    def gain(g):
        return lambda u: np.clip(g * u, -1.0, 1.0)

    times, spread = {}, {}
    for g in (1.0, 2.0):
        participant = make_participant("full", 5)
        reach_times(participant, targets[:10], gain(g))  # learn the gain
        times[g] = reach_times(participant, targets[10:], gain(g))
        _, sticks = play(participant, targets[0], 6.0, gain(g))
        spread[g] = np.std(g * sticks[-120:, :2], axis=0).mean()
    assert np.nanmedian(times[2.0]) > np.nanmedian(times[1.0]) - 0.05
    assert spread[2.0] > 1.5 * spread[1.0]


def test_a_sharp_gain_change_between_neighbouring_directions_costs_corrections():
    # Gain 1.5 for directions in [0°, 45°) and 0.75 elsewhere, against the two uniform gains:
    # near the change its blurred internal model is wrong on both sides, so it needs more
    # submovements per target than under either gain alone.
    def sharp(u):
        th = np.degrees(np.arctan2(u[1], u[0])) % 360.0
        return np.clip(u * (1.5 if th < 45.0 else 0.75), -1.0, 1.0)

    def uniform(g):
        return lambda u: np.clip(g * u, -1.0, 1.0)

    rng = np.random.default_rng(4)
    angles = np.radians(np.concatenate([rng.uniform(30, 45, 20), rng.uniform(45, 60, 20)]))
    targets = [np.array([0.6 * np.cos(a), 0.6 * np.sin(a), 0.0]) for a in rng.permutation(angles)]
    strokes = {}
    for name, display in (("sharp", sharp), ("1.5", uniform(1.5)), ("0.75", uniform(0.75))):
        participant = make_participant("full", 6)
        reach_times(participant, targets, display)
        before = participant.state.strokes
        reach_times(participant, targets, display)
        strokes[name] = (participant.state.strokes - before) / len(targets)
    assert strokes["sharp"] > 1.15 * max(strokes["1.5"], strokes["0.75"]), strokes


def test_practice_improves_aim_over_the_first_trials():
    participant = make_participant("full", 7, practice_boost=1.5, practice_trials=6.0)
    targets = ring(0.6, n=60, seed=3)
    counts = []
    for target in targets:
        before = participant.state.strokes
        reach_times(participant, [target], seconds=3.0)
        counts.append(participant.state.strokes - before)
    assert np.mean(counts[:10]) > 1.2 * np.mean(counts[30:])


def test_fatigue_shrinks_reach_and_recovers_partly_at_a_break():
    participant = quiet(
        "limited", fatigue_time=60.0, fatigue_reach=0.2, recovery_time=60.0, break_seconds=30.0
    )
    far = np.array([0.8, 0.8, 0.0])  # beyond its reach: it presses as far as it can

    def pressed(seconds):
        _, sticks = play(participant, far, seconds)
        return np.hypot(sticks[-1, 0], sticks[-1, 1])

    fresh = pressed(3.0)
    tired = pressed(120.0)
    f = participant.state.fatigue
    assert f > 0.8
    participant.rest()
    rested = pressed(2.0)
    assert tired < fresh - 0.1 and tired < rested < fresh
    # Rest for 30 s at a 60 s recovery time leaves e^-0.5 of it; 2 s engaged after add a little.
    left = f * np.exp(-0.5)
    assert participant.state.fatigue == pytest.approx(
        left + (1 - left) * (1 - np.exp(-2 / 60)), abs=0.01
    )


# --- disturbances ---------------------------------------------------------------------------


def tremor_signal(seconds=60.0, **overrides):
    participant = quiet(tremor_hz=6.0, tremor_amplitude=0.03, **overrides)
    t, sticks = play(participant, np.array([0.2, 0.1, 0.0]), seconds)
    x = sticks[t > 2.0, 0]
    return x - x.mean()


def spectrum(x):
    power = np.abs(np.fft.rfft(x * np.hanning(len(x)))) ** 2
    return np.fft.rfftfreq(len(x), 1.0 / RATE), power


def test_tremor_is_a_narrow_band_around_its_centre_frequency():
    freqs, power = spectrum(tremor_signal())
    band = (freqs > 2.0) & (freqs < 20.0)  # above the voluntary corrections
    assert freqs[band][np.argmax(power[band])] == pytest.approx(6.0, abs=0.5)
    near = band & (np.abs(freqs - 6.0) < 1.5)
    assert power[near].sum() > 0.8 * power[band].sum()


def test_tremor_is_not_a_pure_sinusoid():
    # The same tremor with its jitter and modulation turned off is a spectral line: nearly all
    # its power in the three bins around the peak. The real one spreads into sidebands.
    def peak_share(x):
        freqs, power = spectrum(x)
        band = (freqs > 2.0) & (freqs < 20.0)
        i = np.flatnonzero(band)[np.argmax(power[band])]
        return power[i - 1 : i + 2].sum() / power[band].sum()

    line = peak_share(tremor_signal(tremor_jitter_hz=0.0, tremor_modulation=0.0))
    real = peak_share(tremor_signal())
    assert line > 0.9 and real < 0.5 * line


def test_tremor_amplitude_is_modulated_around_its_mean():
    from scipy.signal import hilbert

    envelope = np.abs(hilbert(tremor_signal(seconds=120.0)))
    assert envelope.mean() == pytest.approx(0.03, rel=0.3)
    assert envelope.std() / envelope.mean() > 0.2
    flat = np.abs(hilbert(tremor_signal(seconds=30.0, tremor_modulation=0.0, tremor_jitter_hz=0.0)))
    assert flat[60:-60].std() / flat[60:-60].mean() < 0.1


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


def test_spasms_throw_the_stick_past_the_voluntary_reach():
    participant = quiet("severe", spasm_rate=0.5, spasm_amplitude=0.8, fatigue_reach=0.0)
    reach = participant.params.reach
    target = np.array([0.6, 0.0, 0.0])  # at the edge of its reach
    _, sticks = play(participant, target, 120.0)
    outside = ~reach.contains(sticks, tol=1e-6)
    assert outside.sum() > 100
    assert np.all(np.abs(sticks) <= 1.0)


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
    participant = make_participant("full", 0, twist_plus=0.4, reaction_time=0.3)
    assert participant.params.reach.twist_plus == 0.4
    assert participant.params.reaction_time == 0.3
    assert PRESETS["full"].reach.twist_plus != 0.4  # the preset itself is unchanged


def test_unknown_preset_and_parameter_are_named():
    with pytest.raises(ValueError, match="choose from full, limited"):
        make_participant("athletic")
    with pytest.raises(ValueError, match="unknown participant parameter.*wobble"):
        make_participant("full", wobble=1.0)
    with pytest.raises(ValueError, match="reaction_time must be >= 0"):
        make_participant("full", reaction_time=-0.1)
    with pytest.raises(ValueError, match="fatigue_speed must be in"):
        make_participant("full", fatigue_speed=1.5)


def test_params_make_new_participants():
    params = ParticipantParams(name="mine", reach=ReachRegion(radius=(0.5,)), max_speed=1.0)
    participant = SimulatedParticipant(params, seed=1)
    _, sticks = play(participant, np.array([0.8, 0.0, 0.0]), 3.0)
    assert np.hypot(sticks[:, 0], sticks[:, 1]).max() <= 0.5 + 0.05  # drift only past it


def test_presets_are_the_papers_kinds_and_one_past_them():
    cover = {name: p.reach.coverage() for name, p in PRESETS.items()}
    assert cover["full"] > 0.99
    assert cover["severe"] < 0.6 < min(v for k, v in cover.items() if k != "severe")
    biased = PRESETS["twist_biased"].reach
    assert biased.twist_minus < 0.85 * biased.twist_plus
    assert 4.0 <= PRESETS["tremor"].tremor_hz <= 12.0  # essential tremor's band
    assert PRESETS["spasm"].spasm_rate > 0
    assert set(PAPER_PRESETS) == set(PRESETS) - {"severe"}
