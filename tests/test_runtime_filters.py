"""Smoothing in seconds, and the three filters: the moving average (time-weighted over
irregular ticks), the 1€ filter and the Butterworth low-pass, each checked against an independent
implementation (NumPy from the definitions; SciPy's Butterworth design and ZOH discretisation).
"""

import math

import numpy as np
import pytest
from scipy import signal

import adr
from test_runtime_support import person_map, released, tremor_signal

FILTERS = ["moving_average", "one_euro", "lowpass"]


def identity_map():
    """A map that is the identity on the box it was built from, so filter outputs can be
    compared with filters of the raw signal."""
    return person_map()


def run_smoothed(xyz, t, **options):
    """Outputs and filtered commands (state.smoothed) of a guard-free run, and the map's φ."""
    r = adr.Remapper(person_map(), guard=False, **options)
    out, sm = [], []
    for u, ti in zip(xyz, t):
        out.append(r.step(u, ti))
        sm.append(r.state.smoothed)
    return np.array(out), np.array(sm)


def amplitude(x, t, f):
    """Amplitude of the f Hz component of x(t) (least squares on sin, cos, and a slow trend)."""
    a = np.column_stack(
        [np.sin(2 * np.pi * f * t), np.cos(2 * np.pi * f * t), np.ones_like(t), t, t**2, t**3]
    )
    c, *_ = np.linalg.lstsq(a, x, rcond=None)
    return math.hypot(c[0], c[1])


def tremor_db(rate, **options):
    """Attenuation (dB) of a 5 Hz tremor on a slow drift, by the filter alone (alpha = 1)."""
    t = np.arange(int(6 * rate)) / rate
    x = 0.1 + 0.05 * t / 6 + 0.02 * np.sin(2 * np.pi * 5.0 * t)
    xyz = np.column_stack([x, np.zeros_like(t), np.zeros_like(t)])
    phi = person_map()(xyz)[:, 0]
    _, sm = run_smoothed(xyz, t, alpha=1.0, **options)
    late = t > 2.0
    return 20 * np.log10(amplitude(sm[late, 0], t[late], 5.0) / amplitude(phi[late], t[late], 5.0))


def test_the_moving_average_window_is_seconds_so_1000_hz_smooths_like_60_hz():
    # Measured on the old runtime (k = 20 ticks): -15 dB at 60 Hz, -0.1 dB at 1000 Hz.
    slow, fast = tremor_db(60.0, smoothing=True), tremor_db(1000.0, smoothing=True)
    assert slow < -12.0
    assert abs(fast - slow) < 2.0, (slow, fast)


def time_weighted_mean(v, t, window):
    """Mean over (t_i - window, t_i] of the signal that holds v_j over (t_{j-1}, t_j], the first
    sample standing for as long as the second, from the definition, by brute force."""
    out = np.empty_like(v)
    starts = np.concatenate([[t[0] - (t[1] - t[0])], t[:-1]])
    for i in range(len(t)):
        lo = t[i] - window
        w = np.clip(np.minimum(t[: i + 1], t[i]) - np.maximum(starts[: i + 1], lo), 0.0, None)
        if i == 0:
            out[i] = v[0]
            continue
        out[i] = (w[:, None] * v[: i + 1]).sum(axis=0) / w.sum()
    return out


def test_irregular_ticks_are_weighted_by_their_length():
    rng = np.random.default_rng(3)
    dt = rng.choice([0.001, 0.004, 0.016, 0.05], size=400)
    t = np.cumsum(dt)
    xyz = np.column_stack([0.3 * np.sin(2 * t), 0.2 * np.cos(3 * t) - 0.2, 0.1 * np.sin(t)])
    xyz += rng.normal(0, 0.01, xyz.shape)
    _, sm = run_smoothed(xyz, t, smoothing=True, alpha=1.0, smooth_window=0.2)
    expected = time_weighted_mean(person_map()(xyz), t, 0.2)
    np.testing.assert_allclose(sm, expected, rtol=0.0, atol=1e-9)


def one_euro_reference(v, t, min_cutoff, beta, d_cutoff):
    """The 1€ filter as Casiez et al. define it (velocity from consecutive raw samples), with x–y
    sharing the norm of their filtered velocity and the twist on its own."""

    def a(fc, dt):
        tau = 1.0 / (2 * np.pi * fc)
        return 1.0 / (1.0 + tau / dt)

    x, dx = v[0].copy(), np.zeros(3)
    out = [x.copy()]
    for i in range(1, len(t)):
        dt = t[i] - t[i - 1]
        dx = dx + a(d_cutoff, dt) * ((v[i] - v[i - 1]) / dt - dx)
        speed = np.array([np.hypot(dx[0], dx[1])] * 2 + [abs(dx[2])])
        x = x + a(min_cutoff + beta * speed, dt) * (v[i] - x)
        out.append(x.copy())
    return np.array(out)


@pytest.mark.parametrize("rate", [60.0, 1000.0])
def test_one_euro_matches_the_definition(rate):
    xyz, t = tremor_signal(rate, seconds=3.0, jitter=0.3, noise=1e-3)
    opts = dict(min_cutoff=0.8, beta=2.0, d_cutoff=1.5)
    _, sm = run_smoothed(xyz, t, smoothing="one_euro", **opts)
    expected = np.clip(one_euro_reference(person_map()(xyz), t, **opts), -1, 1)
    np.testing.assert_allclose(sm, expected, rtol=0.0, atol=1e-9)


@pytest.mark.parametrize("rate", [60.0, 1000.0])
def test_lowpass_matches_scipys_butterworth_discretised_per_tick(rate):
    xyz, t = tremor_signal(rate, seconds=3.0, jitter=0.3, noise=1e-3)
    cutoff = 3.0
    _, sm = run_smoothed(xyz, t, smoothing="lowpass", alpha=1.0, cutoff=cutoff)
    b, a = signal.butter(2, 2 * np.pi * cutoff, analog=True)
    A, B, C, D = signal.tf2ss(b, a)
    phi = person_map()(xyz)
    expected = np.empty_like(phi)
    for k in range(3):
        # State for output phi[0] at rest: y = C x with x'= 0, i.e. x = -A^-1 B u.
        x = -np.linalg.solve(A, B[:, 0]) * phi[0, k]
        expected[0, k] = (C @ x)[0]
        for i in range(1, len(t)):
            Ad, Bd, *_ = signal.cont2discrete((A, B, C, D), t[i] - t[i - 1], method="zoh")
            x = Ad @ x + Bd[:, 0] * phi[i, k]  # the new sample held over the tick
            expected[i, k] = (C @ x)[0]
    np.testing.assert_allclose(sm, np.clip(expected, -1, 1), rtol=0.0, atol=1e-9)


@pytest.mark.parametrize("smoothing", FILTERS)
@pytest.mark.parametrize("rate", [60.0, 1000.0])
def test_every_filter_is_exactly_neutral_once_the_stick_has_been_for_smooth_window(smoothing, rate):
    r = adr.Remapper(person_map(), guard=False, smoothing=smoothing, alpha=1.0)
    n = int(rate)
    t = np.arange(3 * n) / rate
    u = np.where((t < 1.0)[:, None], [0.5, -0.3, 0.4], 0.0)
    out = np.array([r.step(ui, ti) for ui, ti in zip(u, t)])
    after = t >= 1.0 + 1.0 / 3.0
    assert np.all(out[after] == 0.0)
    assert np.any(out[(t >= 1.0) & ~after] != 0.0)  # it did remember the deflection before


@pytest.mark.parametrize("smoothing", FILTERS)
def test_filters_sit_after_the_guard_a_refused_spike_never_reaches_them(smoothing):
    xyz, t = tremor_signal(100.0, seconds=3.0, amplitude=0.005)
    outs = []
    for spike in (np.array([-0.9, 0.9, 0.0]), None):
        r = adr.Remapper(person_map(), smoothing=smoothing, alpha=1.0)
        released(r)
        out = []
        for i, (u, ti) in enumerate(zip(xyz, t)):
            out.append(r.step(spike if i == 200 else u, ti + 0.01))
            if i == 200:
                assert r.state.fault
        outs.append(np.array(out))
    np.testing.assert_array_equal(outs[0], outs[1])


@pytest.mark.parametrize("smoothing", FILTERS)
def test_every_filter_stays_inside_u_on_full_steps(smoothing):
    t = np.arange(3000) / 1000.0
    sq = np.where((t * 4).astype(int) % 2 == 0, 1.0, -1.0)
    xyz = np.column_stack([sq, -sq, sq])
    out, sm = run_smoothed(xyz, t, smoothing=smoothing, alpha=1.0, cutoff=20.0)
    assert np.all(np.abs(sm) <= 1.0) and np.all(np.abs(out) <= 1.0)


# ------------------------------------------------------------------ contexts and odd readings


def test_each_context_counts_inflections_by_its_own_options():
    from adr import reference as ref

    xyz, t = tremor_signal(60.0, jitter=0.3, noise=3e-4)
    fine = person_map()
    from adr.example import synthetic_recording

    rx, rt = synthetic_recording(seconds=60.0)
    coarse = adr.build_map(rx, rt, lookup="exact", min_step=0.004, window=10, f_rate=30.0)
    r = adr.Remapper({"fine": fine, "coarse": coarse}, smoothing=True, guard=False)
    half = len(t) // 2
    f = []
    for i, (u, ti) in enumerate(zip(xyz, t)):
        if i == half:
            r.switch("coarse", 0.0)
        r.step(u, ti)
        f.append(r.state.frequency)
    f = np.array(f)
    want_fine = ref.inflection_frequency(xyz[:, :2], t)
    want_coarse = ref.inflection_frequency(xyz[:, :2], t, min_step=0.004, window=10, f_rate=30.0)
    assert np.any(want_fine[half:] != want_coarse[half:])
    np.testing.assert_allclose(f[:half], want_fine[:half], rtol=0, atol=1e-9)
    np.testing.assert_allclose(f[half:], want_coarse[half:], rtol=0, atol=1e-9)


def test_a_time_too_large_for_a_float_is_a_clock_fault_not_an_exception():
    r = adr.Remapper(person_map())
    t = released(r)
    out = r.step([0.0, 0.0, 0.0], 10**400)
    assert r.state.fault and r.state.fault_reason == "time_not_finite"
    assert np.all(np.isfinite(out))
    r.step([0.0, 0.0, 0.0], -(10**400))
    assert r.state.fault_reason == "time_not_finite"
    r.step([0.0, 0.0, 0.0], t + 0.01)
    assert not r.state.fault


def test_a_value_too_large_for_a_float_is_a_non_finite_sample():
    r = adr.Remapper(person_map())
    t = released(r)
    r.step([10**400, 0, 0], t)
    assert r.state.fault and r.state.fault_reason == "non_finite"
    g = adr.Remapper(person_map(), guard=False)
    np.testing.assert_array_equal(g.step([10**400, 0, 0], 0.0), [0.0, 0.0, 0.0])


def test_a_time_that_is_not_a_number_is_a_type_error():
    with pytest.raises(TypeError, match="t must be a number"):
        adr.Remapper(person_map()).step([0.0, 0.0, 0.0], "now")


def test_state_arrays_are_read_only_and_the_crossfade_is_named_so():
    r = adr.Remapper(person_map(), smoothing=True)
    r.step([0.0, 0.0, 0.0], 0.0)
    s = r.state
    for name in ("raw", "mapped", "smoothed", "output"):
        with pytest.raises(ValueError, match="read-only"):
            getattr(s, name)[0] = 1.0
    assert s.crossfade == 1.0 and not hasattr(s, "blend")
