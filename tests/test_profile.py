"""The bias profile: against the reference field by field, on worked cases, and as a value.

Also omission, which decides the samples the profile is made of: a 12 Hz tremor burst is
dropped, a slow sweep is kept whole.
"""

from __future__ import annotations

import dataclasses
import json

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import adr
from adr import reference
from conftest import center_out_recording, random_cloud, seeds

ATOL = 1e-9


def weights_by_vertex(hull, weights):
    return {tuple(v): int(w) for v, w in zip(np.asarray(hull).reshape(-1, 2), weights)}


def vertex_set(hull):
    return {tuple(v) for v in np.asarray(hull).reshape(-1, 2)}


def close(a, b):
    np.testing.assert_allclose(
        np.asarray(a, dtype=float), np.asarray(b, dtype=float), rtol=0, atol=ATOL
    )


def same_hulls(p, r):
    assert [vertex_set(h) for h in p.bin_hulls] == [vertex_set(h) for h in r["bin_hulls"]]


def same_bin_weights(p, r):
    mine = [weights_by_vertex(h, w) for h, w in zip(p.bin_hulls, p.bin_weights)]
    theirs = [weights_by_vertex(h, w) for h, w in zip(r["bin_hulls"], r["bin_weights"])]
    assert mine == theirs


def same_pooled_hull(p, r):
    assert vertex_set(p.hull) == vertex_set(r["hull"])


def same_pooled_weights(p, r):
    assert weights_by_vertex(p.hull, p.hull_weights) == weights_by_vertex(
        r["hull"], r["hull_weights"]
    )


def same_fallback_bins(p, r):
    assert list(p.fallback_bins) == list(r["fallback_bins"])


def same_counts(p, r):
    mine = (p.n_kept, p.n_omitted_unstable, p.n_omitted_deadzone)
    assert mine == (r["n_kept"], r["n_omitted_unstable"], r["n_omitted_deadzone"])


#: Each field of the profile, compared with the reference's value for it.
FIELDS = {
    "mean": lambda p, r: close(p.mean, r["mean"]),
    "std": lambda p, r: close(p.std, r["std"]),
    "centroid": lambda p, r: close(p.centroid, r["centroid"]),
    "coverage": lambda p, r: close(p.coverage, r["coverage"]),
    "reach": lambda p, r: close(p.reach, r["reach"]),
    "z_reach": lambda p, r: close(p.z_reach, r["z_reach"]),
    "hull": same_pooled_hull,
    "hull_weights": same_pooled_weights,
    "bin_hulls": same_hulls,
    "bin_weights": same_bin_weights,
    "bin_edges": lambda p, r: close(p.bin_edges, r["bin_edges"]),
    "fallback_bins": same_fallback_bins,
    "counts": same_counts,
    "speed_bound": lambda p, r: close(p.speed_bound, r["speed_bound"]),
}


def assert_profile_matches(p, r):
    for check in FIELDS.values():
        check(p, r)


def recording_case(seed, **options):
    xyz, t = center_out_recording(seed, 40.0, jitter=0.5 * (seed % 2))
    return (xyz, t), options


CASES = {
    "recording": lambda: recording_case(1),
    "recording_jittered_deadzone": lambda: recording_case(2, deadzone=0.08),
    "recording_circle_9_bins": lambda: recording_case(3, gate="circle", z_bins=9),
    "recording_strict_omission": lambda: recording_case(4, f_omit=2.0, turn_deg=15.0),
    "recording_two_axis": lambda: ((center_out_recording(5, 40.0, two_axis=True)), {}),
    "cloud_sparse_bins": lambda: (
        (random_cloud(6, 300), None),
        dict(omit_unstable=False, z_bins=6, min_bin_samples=60),
    ),
    "cloud_away_from_origin": lambda: (
        (random_cloud(7, 800, centre=(-0.5, 0.4)), None),
        dict(omit_unstable=False),
    ),
}


@pytest.fixture(scope="module")
def profiles():
    out = {}
    for name, make in CASES.items():
        (xyz, t), options = make()
        out[name] = (adr.bias_profile(xyz, t, **options), reference.bias_profile(xyz, t, **options))
    return out


@pytest.mark.parametrize("case", sorted(CASES))
@pytest.mark.parametrize("field", sorted(FIELDS))
def test_profile_field_matches_reference(profiles, case, field):
    FIELDS[field](*profiles[case])


@settings(max_examples=30, deadline=None)
@given(
    seed=seeds,
    gate=st.sampled_from(["square", "circle"]),
    z_bins=st.integers(1, 7),
    deadzone=st.one_of(st.just(0.0), st.floats(0.0, 0.15)),
    min_bin_samples=st.integers(1, 300),
    cloud=st.booleans(),
)
def test_profile_matches_reference_on_any_data(
    seed, gate, z_bins, deadzone, min_bin_samples, cloud
):
    options = dict(gate=gate, z_bins=z_bins, deadzone=deadzone, min_bin_samples=min_bin_samples)
    if cloud:
        xyz, t = random_cloud(seed, 900), None
        options["omit_unstable"] = False
    else:
        xyz, t = center_out_recording(seed, 20.0, jitter=0.4)
    assert_profile_matches(
        adr.bias_profile(xyz, t, **options), reference.bias_profile(xyz, t, **options)
    )


def test_map_carries_the_profile_it_was_built_from():
    xyz, t = center_out_recording(1, 40.0)
    assert adr.build_map(xyz, t, resolution=8, deadzone=0.05).profile == adr.bias_profile(
        xyz, t, deadzone=0.05
    )


def test_profile_without_timestamps_assumes_the_sample_rate():
    xyz, _ = center_out_recording(1, 20.0)
    t = np.arange(len(xyz)) / 50.0
    assert adr.bias_profile(xyz, sample_rate=50.0) == adr.bias_profile(xyz, t)


# ----------------------------------------------------------------------------- worked cases


def half_square(n=26):
    """A lattice filling [-0.5, 0.5]^2 with spacing 0.04."""
    g = np.linspace(-0.5, 0.5, n)
    x, y = np.meshgrid(g, g, indexing="ij")
    return np.column_stack([x.ravel(), y.ravel(), np.zeros(x.size)])


def test_profile_of_a_half_square_is_worked_out_by_hand():
    p = adr.bias_profile(half_square(), omit_unstable=False, z_bins=1)
    assert vertex_set(p.hull) == {(-0.5, -0.5), (0.5, -0.5), (0.5, 0.5), (-0.5, 0.5)}
    assert p.coverage == pytest.approx(0.25, abs=1e-12)
    np.testing.assert_allclose(p.reach, 0.5, rtol=0, atol=1e-12)
    np.testing.assert_allclose(p.centroid, [0.0, 0.0], atol=1e-12)
    np.testing.assert_allclose(p.mean, [0.0, 0.0, 0.0], atol=1e-12)
    # Population std of 26 evenly spaced values over [-0.5, 0.5].
    g = np.linspace(-0.5, 0.5, 26)
    expected_std = np.sqrt(np.mean(g**2))
    np.testing.assert_allclose(p.std, [expected_std, expected_std, 0.0], atol=1e-12)
    # Each corner has itself and its two lattice neighbours (0.04 away) within 0.05.
    np.testing.assert_array_equal(p.hull_weights, [3, 3, 3, 3])
    assert p.n_kept == p.n_samples == 26 * 26


def test_coverage_on_the_circle_gate_is_hull_area_over_pi():
    p = adr.bias_profile(half_square(), omit_unstable=False, z_bins=1, gate="circle")
    assert p.coverage == pytest.approx(1.0 / np.pi, abs=1e-12)
    # R_U = 1 everywhere: the reach ratio is the hull's radius, 0.5 / max(|cos|, |sin|).
    a = np.radians(np.arange(360))
    np.testing.assert_allclose(
        p.reach, 0.5 / np.maximum(np.abs(np.cos(a)), np.abs(np.sin(a))), atol=1e-12
    )


def test_centroid_is_the_area_centroid_of_the_hull():
    # A box [-0.2, 0.6] x [-0.3, 0.5] around the origin; interior points do not move it.
    rng = np.random.default_rng(0)
    inner = np.column_stack([rng.uniform(-0.2, 0.0, 500), rng.uniform(-0.3, 0.0, 500)])
    corners = np.array([[-0.2, -0.3], [0.6, -0.3], [0.6, 0.5], [-0.2, 0.5]])
    xy = np.vstack([inner, corners])
    p = adr.bias_profile(np.column_stack([xy, np.zeros(len(xy))]), omit_unstable=False, z_bins=1)
    np.testing.assert_allclose(p.centroid, [0.2, 0.1], atol=1e-12)
    assert p.coverage == pytest.approx(0.64 / 4.0, abs=1e-12)


def test_speed_bound_of_a_steady_loop_is_its_speed():
    # Around the square of half side 0.4 at 0.02 per sample, corners on samples: every step is
    # 0.02 long, so every speed is 0.02 * 60 = 1.2 units/s.
    side = np.arange(40) * 0.02
    loop = np.vstack(
        [
            np.column_stack([-0.4 + side, np.full(40, -0.4)]),
            np.column_stack([np.full(40, 0.4), -0.4 + side]),
            np.column_stack([0.4 - side, np.full(40, 0.4)]),
            np.column_stack([np.full(40, -0.4), 0.4 - side]),
        ]
    )
    xy = np.vstack([loop] * 5)
    p = adr.bias_profile(np.column_stack([xy, np.zeros(len(xy))]), omit_unstable=False)
    assert p.speed_bound == pytest.approx(1.2, rel=1e-9)


def test_speed_bound_is_the_999th_permille_of_speeds_between_kept_samples():
    rng = np.random.default_rng(1)
    n = 3001
    t = np.cumsum(rng.uniform(0.01, 0.03, n))
    xyz = rng.uniform(-0.5, 0.5, (n, 3))
    p = adr.bias_profile(xyz, t, omit_unstable=False)
    speeds = np.linalg.norm(np.diff(xyz, axis=0), axis=1) / np.diff(t)
    # 3000 speeds: the 0.999 quantile is at position 0.999 * 2999 = 2996.001 in sorted order.
    s = np.sort(speeds)
    assert p.speed_bound == pytest.approx(s[2996] + 0.001 * (s[2997] - s[2996]), rel=1e-12)


def test_bin_edges_split_the_stable_twist_range_evenly():
    xyz = np.array(random_cloud(8, 1000, z_range=(-0.4, 0.6)))
    xyz[0, 2], xyz[1, 2] = -0.4, 0.6
    p = adr.bias_profile(xyz, omit_unstable=False, z_bins=5)
    np.testing.assert_allclose(p.bin_edges, [-0.4, -0.2, 0.0, 0.2, 0.4, 0.6], atol=1e-12)
    assert p.bin_edges[-1] == 0.6


def test_twist_reach_counts_twist_with_the_stick_centred():
    xyz = np.array(random_cloud(9, 1000, z_range=(-0.3, 0.3)))
    xyz[500] = [0.0, 0.0, 0.85]  # inside the deadzone: no direction, but real twist
    p = adr.bias_profile(xyz, omit_unstable=False, deadzone=0.05)
    assert p.z_reach[1] == 0.85
    assert p.z_reach[0] == pytest.approx(-xyz[:, 2].min(), abs=0)


def test_deadzone_samples_are_counted_and_kept_out_of_the_hull():
    xyz = np.array(random_cloud(10, 1000))
    r = np.hypot(xyz[:, 0], xyz[:, 1])
    p = adr.bias_profile(xyz, omit_unstable=False, deadzone=0.15)
    assert p.n_omitted_deadzone == np.count_nonzero(r < 0.15)
    assert p.n_kept == len(xyz) - p.n_omitted_deadzone
    outside = xyz[r >= 0.15]
    hull_points = vertex_set(p.hull) - {(0.0, 0.0)}
    assert hull_points <= vertex_set(outside[:, :2])


def test_counts_add_up_to_the_number_of_samples():
    xyz, t = center_out_recording(3, 40.0)
    p = adr.bias_profile(xyz, t, deadzone=0.1)
    assert p.n_samples == len(xyz)
    assert p.n_kept + p.n_omitted_unstable + p.n_omitted_deadzone == p.n_samples
    assert p.n_omitted_unstable > 0 and p.n_omitted_deadzone > 0


def binned_cloud(counts, z_values):
    """A cloud whose bin b holds counts[b] samples at twist z_values[b]."""
    rng = np.random.default_rng(11)
    parts = [
        np.column_stack([rng.uniform(-0.5, 0.5, (c, 2)), np.full(c, z)])
        for c, z in zip(counts, z_values)
    ]
    return np.vstack(parts)


def test_bin_with_fewer_than_min_bin_samples_falls_back_to_the_pooled_hull():
    # z at the bins' centres over [-0.3, 0.3] in 3 bins: 20, 19 and 40 samples.
    xyz = binned_cloud([20, 19, 40], [-0.3, 0.0, 0.3])
    p = adr.bias_profile(xyz, omit_unstable=False, z_bins=3, min_bin_samples=20)
    assert p.fallback_bins == (1,)
    assert vertex_set(p.bin_hulls[1]) == vertex_set(p.hull)
    np.testing.assert_array_equal(p.bin_weights[1], p.hull_weights)
    assert vertex_set(p.bin_hulls[0]) != vertex_set(p.hull)


def test_bin_whose_samples_span_no_area_falls_back_to_the_pooled_hull():
    xyz = binned_cloud([50, 50], [-0.2, 0.2])
    xyz[50:, 1] = 0.5 * xyz[50:, 0]  # bin 1: a line through the origin
    p = adr.bias_profile(xyz, omit_unstable=False, z_bins=2, min_bin_samples=20)
    assert p.fallback_bins == (1,)


def test_vertex_weight_counts_the_bins_samples_near_the_vertex():
    xyz = binned_cloud([300, 300], [-0.2, 0.2])
    p = adr.bias_profile(xyz, omit_unstable=False, z_bins=2)
    for b, z in enumerate([-0.2, 0.2]):
        pts = xyz[xyz[:, 2] == z, :2]
        for v, w in zip(p.bin_hulls[b], p.bin_weights[b]):
            d = np.hypot(*(pts - v).T)
            assert w == np.count_nonzero(d <= 0.05)


def test_two_axis_profile_has_one_bin_and_no_twist():
    xyz, t = center_out_recording(5, 30.0, two_axis=True)
    p = adr.bias_profile(xyz, t, z_bins=5)
    assert len(p.bin_hulls) == 1
    assert p.mean[2] == 0.0 and p.std[2] == 0.0
    assert tuple(p.z_reach) == (0.0, 0.0)


# ---------------------------------------------------------------------------------- omission


def slow_sweep(seconds=40.0):
    """Circling the stick slowly (0.5 rad/s) at a radius that breathes between 0.25 and 0.45."""
    t = np.arange(int(seconds * 60)) / 60.0
    a, r = 0.5 * t, 0.35 + 0.1 * np.sin(0.3 * t)
    return np.column_stack([r * np.cos(a), r * np.sin(a), 0.3 * np.sin(0.2 * t)]), t


BURST_START, BURST_LEN = 20 * 60, 90  # 1.5 s from 20 s on


def sweep_with_tremor():
    """The slow sweep with a 1.5 s, 12 Hz radial tremor burst pushing up to 0.12 outwards."""
    xyz, t = slow_sweep()
    k = np.arange(BURST_LEN)
    s = slice(BURST_START, BURST_START + BURST_LEN)
    outward = xyz[s, :2] / np.hypot(xyz[s, 0], xyz[s, 1])[:, None]
    xyz[s, :2] += outward * (0.06 * (1 + np.sin(2 * np.pi * 12.0 * k / 60.0)))[:, None]
    return xyz, t


def test_omission_keeps_every_sample_of_a_slow_sweep():
    xyz, t = slow_sweep()
    p = adr.bias_profile(xyz, t)
    assert p.n_omitted_unstable == 0 and p.n_kept == len(xyz)


def test_omission_drops_a_12_hz_tremor_burst():
    xyz, t = sweep_with_tremor()
    p = adr.bias_profile(xyz, t)
    # Most of the burst, plus at most the half second the count window lags behind.
    assert 0.8 * BURST_LEN <= p.n_omitted_unstable <= BURST_LEN + 30


def test_omitted_samples_are_the_burst_and_the_window_after_it():
    xyz, t = sweep_with_tremor()
    unstable = np.flatnonzero(reference.omission(xyz, t)["unstable"])
    assert adr.bias_profile(xyz, t).n_omitted_unstable == len(unstable)
    assert unstable.min() >= BURST_START and unstable.max() < BURST_START + BURST_LEN + 30


def test_omission_keeps_the_tremor_out_of_the_reach():
    xyz, t = sweep_with_tremor()
    sweep_only = adr.bias_profile(*slow_sweep())
    with_tremor = adr.bias_profile(xyz, t, omit_unstable=False)
    omitted = adr.bias_profile(xyz, t)
    grown = np.max(with_tremor.reach - sweep_only.reach)
    assert grown > 0.05  # kept, the burst reaches further out than the sweep
    # Omitted, only its first instants (before the count rises above f_omit) remain.
    assert np.max(omitted.reach - sweep_only.reach) < 0.2 * grown
    assert omitted.coverage - sweep_only.coverage < 0.1 * (
        with_tremor.coverage - sweep_only.coverage
    )


def test_no_omission_keeps_the_tremor():
    xyz, t = sweep_with_tremor()
    assert adr.bias_profile(xyz, t, omit_unstable=False).n_omitted_unstable == 0


def test_omission_does_not_depend_much_on_the_sample_rate():
    # The same motion recorded at 60 Hz and 240 Hz: omission resamples at f_rate, so the
    # omitted share of the recording is about the same.
    def record(rate):
        t = np.arange(int(40 * rate)) / rate
        a, r = 0.5 * t, 0.35 + 0.1 * np.sin(0.3 * t)
        burst = (t >= 20) & (t < 21.5)
        r = r + burst * 0.06 * (1 + np.sin(2 * np.pi * 12.0 * t))
        return np.column_stack([r * np.cos(a), r * np.sin(a), np.zeros_like(t)]), t

    share = [adr.bias_profile(*record(rate)).n_omitted_unstable / (40 * rate) for rate in (60, 240)]
    assert share[0] == pytest.approx(share[1], abs=0.005)


# ----------------------------------------------------------------------------- as a value


def test_profile_survives_a_json_round_trip():
    xyz, t = center_out_recording(2, 30.0)
    p = adr.bias_profile(xyz, t, deadzone=0.05)
    text = json.dumps(p.to_dict())
    assert adr.BiasProfile.from_dict(json.loads(text)) == p


def test_profile_dict_holds_only_plain_json_types():
    p = adr.bias_profile(*center_out_recording(2, 30.0))

    def plain(v):
        if isinstance(v, dict):
            return all(isinstance(k, str) and plain(x) for k, x in v.items())
        if isinstance(v, list):
            return all(plain(x) for x in v)
        return v is None or type(v) in (str, int, float, bool)

    assert plain(p.to_dict())


def test_profile_is_immutable():
    p = adr.bias_profile(*center_out_recording(2, 30.0))
    with pytest.raises(dataclasses.FrozenInstanceError):
        p.coverage = 1.0
    for name in (
        "mean",
        "std",
        "centroid",
        "reach",
        "z_reach",
        "hull",
        "hull_weights",
        "bin_edges",
    ):
        with pytest.raises(ValueError):
            getattr(p, name)[0] = 0
    with pytest.raises(ValueError):
        p.bin_hulls[0][0, 0] = 0.0


def test_profile_with_a_field_missing_is_refused_naming_it():
    d = adr.bias_profile(*center_out_recording(2, 30.0)).to_dict()
    del d["speed_bound"]
    with pytest.raises(ValueError, match="speed_bound"):
        adr.BiasProfile.from_dict(d)


@settings(max_examples=30, deadline=None)
@given(
    seed=st.integers(0, 10_000),
    reach=st.sampled_from(["hull", "robust_hull", "star"]),
    gate=st.sampled_from(["square", "circle"]),
    two_axis=st.booleans(),
    deadzone=st.sampled_from([0.0, 0.05]),
)
def test_engine_profiles_pass_the_checks_a_file_gets(seed, reach, gate, two_axis, deadzone):
    """A build takes the engine's profile without re-checking it, so every profile it gives must
    pass the checks a profile read from a file gets."""
    xyz, t = random_cloud(seed, two_axis=two_axis), None
    try:
        remap = adr.build_map(xyz, t, reach=reach, gate=gate, deadzone=deadzone)
    except ValueError as e:
        assert "too few usable samples" in str(e)
        return
    for p in (remap.profile, adr.bias_profile(xyz, t, reach=reach, gate=gate, deadzone=deadzone)):
        checked = adr.BiasProfile.from_dict(p.to_dict())  # checked=True: every field
        assert checked.to_dict().keys() == p.to_dict().keys()
