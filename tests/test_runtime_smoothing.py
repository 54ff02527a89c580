"""ADR_s: the moving-average blend, its weight α(f), and the online inflection frequency f.

f is checked against `adr.reference.inflection_frequency` (an independent NumPy implementation
of the definition omission uses) on the raw signal, sample by sample.
"""

import numpy as np
import pytest

import adr
from adr import reference as ref
from test_runtime_support import person_map, tremor_signal


def stepped(remapper, xyz, t):
    """Steps through a signal; returns outputs (n, 3), frequencies (n,) and alphas (n,)."""
    out, f, alpha = [], [], []
    for u, ti in zip(xyz, t):
        out.append(remapper.step(u, ti))
        s = remapper.state
        f.append(s.frequency)
        alpha.append(s.alpha)
    return np.array(out), np.array(f), np.array(alpha)


def alpha_of(f, f_lower, f_upper):
    return np.clip((f - f_lower) / (f_upper - f_lower), 0.0, 1.0)


def jitter(out):
    """Mean |Δu| per tick, over x and y."""
    return np.abs(np.diff(out[:, :2], axis=0)).mean()


def test_adr_s_cuts_jitter_of_a_12_hz_tremor():
    xyz, t = tremor_signal(60.0, noise=3e-4)
    tremor = (t >= 2.5) & (t < 6.0)  # after the window has filled
    plain = adr.Remapper(person_map()).run(xyz, t)
    smooth = adr.Remapper(person_map(), smoothing=True).run(xyz, t)
    assert jitter(smooth[tremor]) < 0.25 * jitter(plain[tremor])


def test_adr_s_agrees_with_adr_on_a_slow_sweep():
    xyz, t = tremor_signal(60.0, tremor=(0.0, 0.0), noise=3e-4)
    plain = adr.Remapper(person_map()).run(xyz, t)
    smooth = adr.Remapper(person_map(), smoothing=True).run(xyz, t)
    assert np.any(plain != 0.0)
    np.testing.assert_allclose(smooth, plain, rtol=0.0, atol=1e-9)


@pytest.mark.parametrize("rate", [60.0, 250.0, 1000.0])
def test_online_frequency_matches_reference_sample_by_sample(rate):
    xyz, t = tremor_signal(rate, jitter=0.3, noise=3e-4)
    r = adr.Remapper(person_map(), smoothing=True, guard=False)
    _, f, _ = stepped(r, xyz, t)
    expected = ref.inflection_frequency(xyz[:, :2], t)
    assert expected.max() >= 20.0  # the tremor is seen, so the comparison covers it
    np.testing.assert_allclose(f, expected, rtol=0.0, atol=1e-9)


def test_online_frequency_honours_window_rate_and_turn_options():
    xyz, t = tremor_signal(120.0, jitter=0.3, noise=3e-4)
    opts = dict(f_rate=50.0, window=12, turn_deg=45.0)
    r = adr.Remapper(person_map(), smoothing=True, guard=False, **opts)
    _, f, _ = stepped(r, xyz, t)
    np.testing.assert_allclose(
        f, ref.inflection_frequency(xyz[:, :2], t, **opts), rtol=0.0, atol=1e-9
    )


@pytest.mark.parametrize("f_lower, f_upper", [(8.0, 20.0), (5.0, 15.0)])
def test_alpha_follows_the_frequency_ramp(f_lower, f_upper):
    xyz, t = tremor_signal(60.0, noise=3e-4)
    r = adr.Remapper(person_map(), smoothing=True, guard=False, f_lower=f_lower, f_upper=f_upper)
    _, _, alpha = stepped(r, xyz, t)
    expected = alpha_of(ref.inflection_frequency(xyz[:, :2], t), f_lower, f_upper)
    # The signal passes through no smoothing, partial smoothing and full smoothing.
    assert (
        expected.min() == 0.0 and expected.max() == 1.0 and np.any((expected > 0) & (expected < 1))
    )
    np.testing.assert_allclose(alpha, expected, rtol=0.0, atol=1e-12)


@pytest.mark.parametrize("k, f_lower, f_upper", [(20, 8.0, 20.0), (7, 5.0, 15.0)])
def test_adr_s_output_is_the_alpha_blend_of_the_map_and_its_moving_average(k, f_lower, f_upper):
    # At a steady 60 Hz, a window of k / 60 s is the paper's mean of the last k ticks.
    m = person_map()
    xyz, t = tremor_signal(60.0, noise=3e-4)
    r = adr.Remapper(
        m, smoothing=True, guard=False, smooth_window=k / 60.0, f_lower=f_lower, f_upper=f_upper
    )
    out, _, _ = stepped(r, xyz, t)
    phi = m(xyz)
    mean = np.array([phi[max(0, i - k + 1) : i + 1].mean(axis=0) for i in range(len(phi))])
    a = alpha_of(ref.inflection_frequency(xyz[:, :2], t), f_lower, f_upper)[:, None]
    np.testing.assert_allclose(out, (1.0 - a) * phi + a * mean, rtol=0.0, atol=1e-12)


def test_smoothing_off_reports_no_blend():
    xyz, t = tremor_signal(60.0)
    r = adr.Remapper(person_map(), guard=False)
    _, f, alpha = stepped(r, xyz, t)
    assert f.max() >= 20.0 and np.all(alpha == 0.0)


def zigzag(rate, seconds=6.0):
    """x–y path, piecewise linear with corners every 0.1 s (sample times at 60, 250 and 1000
    Hz alike, and on the 40 Hz resampling grid), so that every rate samples the same path: a
    slow drift, then a back-and-forth burst with a 180° turn at each corner, then drift again."""
    t = np.arange(int(round(seconds * rate))) / rate
    knots = np.arange(0.0, seconds + 0.1, 0.1)
    kx = 0.1 + 0.02 * knots
    burst = (knots >= 2.0) & (knots <= 4.0)
    kx = kx + np.where(burst, 0.04 * (np.round(knots * 10) % 2), 0.0)
    ky = 0.05 + 0.01 * knots
    xy = np.column_stack([np.interp(t, knots, kx), np.interp(t, knots, ky)])
    return np.column_stack([xy, np.zeros(len(t))]), t


def frequency_on_grid(rate, signal, grid):
    xyz, t = signal(rate)
    r = adr.Remapper(person_map(), smoothing=True, guard=False)
    _, f, _ = stepped(r, xyz, t)
    # f at the latest sample at or before each grid instant (a hair early, against rounding).
    return f[np.searchsorted(t, grid - 1e-9, side="right") - 1]


def test_frequency_does_not_depend_on_the_loop_rate_for_the_same_path():
    grid = np.arange(0.0, 6.0, 0.05)
    f = {rate: frequency_on_grid(rate, zigzag, grid) for rate in (60.0, 250.0, 1000.0)}
    assert f[60.0].max() > 0.0
    np.testing.assert_array_equal(f[250.0], f[60.0])
    np.testing.assert_array_equal(f[1000.0], f[60.0])


def test_frequency_of_a_12_hz_tremor_is_alike_at_60_250_and_1000_hz():
    grid = np.arange(3.0, 5.5, 0.05)
    f = {rate: frequency_on_grid(rate, tremor_signal, grid) for rate in (60.0, 250.0, 1000.0)}
    # A count per raw sample would scale with the rate (x16 from 60 to 1000 Hz); the definition
    # by time only sees the differences the sampling itself makes.
    for rate in (60.0, 250.0):
        assert abs(f[rate].mean() - f[1000.0].mean()) <= 3.0
        assert np.all(f[rate] >= 20.0)
