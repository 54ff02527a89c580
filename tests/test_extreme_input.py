"""Valid but extreme timing never gives a NaN speed bound; complex and structured input is refused.

Reproductions: ``sample_rate=5e-324`` and ``t`` spaced 5e-324 apart gave a NaN speed bound (a
map not equal to itself after save and load); complex input lost its imaginary part with only a
warning.
"""

from __future__ import annotations

import math
import warnings

import numpy as np
import pytest
from hypothesis import assume, given, settings
from hypothesis import strategies as st

import adr
from conftest import center_out_recording


@pytest.fixture(scope="module")
def recording():
    return center_out_recording(1, 20.0)


# ------------------------------------------------------------------------- timing (item 11)


def test_sample_rate_of_the_smallest_double_is_refused_with_the_reason(recording):
    xyz, _ = recording
    with pytest.raises(ValueError, match=r"sample_rate .* too small"):
        adr.build_map(xyz, sample_rate=5e-324, resolution=8)


def test_times_the_smallest_double_apart_are_refused_with_the_reason(recording):
    xyz, _ = recording
    t = np.arange(len(xyz)) * 5e-324
    assert (np.diff(t) > 0).all()  # valid: increasing
    with pytest.raises(ValueError, match=r"speed bound .* too small to be seconds"):
        adr.build_map(xyz, t, resolution=8)


@settings(max_examples=40, deadline=None)
@given(scale=st.floats(min_value=-330.0, max_value=300.0), rate=st.booleans())
def test_any_time_scale_gives_a_finite_bound_and_a_map_that_round_trips(
    tmp_path_factory, scale, rate
):
    xyz, t = center_out_recording(1, 10.0)
    factor = 10.0**scale
    assume(0.0 < factor < math.inf)
    try:
        if rate:
            remap = adr.build_map(xyz, sample_rate=60.0 / factor, resolution=6, z_bins=2)
        else:
            tt = t * factor
            if not (np.isfinite(tt).all() and (np.diff(tt) > 0).all()):
                return  # not a valid recording at this scale
            remap = adr.build_map(xyz, tt, resolution=6, z_bins=2)
    except ValueError as e:
        assert "speed bound" in str(e) or "sample_rate" in str(e), e
        return
    bound = remap.profile.speed_bound
    assert math.isfinite(bound) and bound > 0
    path = tmp_path_factory.mktemp("m") / "m.npz"
    remap.save(path)
    assert adr.RemapSet.load(path) == remap


def test_a_recording_that_almost_never_moves_has_a_positive_bound():
    # Under 0.1% of the steps move, so the 99.9th percentile is 0: the largest speed is used.
    xyz, t = center_out_recording(1, 3.0)
    still = np.repeat(xyz[:1], 200_000, axis=0)
    xyz2 = np.concatenate([xyz, still])
    t2 = np.concatenate([t, t[-1] + (1 + np.arange(len(still))) / 60.0])
    profile = adr.bias_profile(xyz2, t2)
    steps = np.linalg.norm(np.diff(xyz2, axis=0), axis=1)
    assert np.count_nonzero(steps) < 0.001 * len(steps)
    assert profile.speed_bound > 0


# ---------------------------------------------------------------- complex input (item 12)


@pytest.mark.parametrize("fn", [adr.build_map, adr.bias_profile])
def test_complex_samples_are_refused(fn, recording):
    xyz, t = recording
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # before: a ComplexWarning, and the build went on
        with pytest.raises(ValueError, match="xyz is complex"):
            fn(xyz + 0j, t)
        with pytest.raises(ValueError, match="xyz is complex"):
            fn([[complex(0.1, 0.2), 0.0, 0.0]] * 50)
        with pytest.raises(ValueError, match="t is complex"):
            fn(xyz, t + 0j)


def test_complex_input_to_a_map_is_refused(recording):
    remap = adr.build_map(*recording, resolution=8)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        with pytest.raises(ValueError, match="u is complex"):
            remap(np.array([0.3 + 0.5j, 0.0, 0.0]))
        with pytest.raises(ValueError, match="u is complex"):
            remap([0.3j, 0.0, 0.0])


@pytest.mark.parametrize("fn", [adr.build_map, adr.bias_profile])
def test_structured_samples_are_refused_with_a_clear_message(fn, recording):
    xyz, t = recording
    rec = np.zeros(len(xyz), dtype=[("x", "f8"), ("y", "f8"), ("z", "f8")])
    rec["x"], rec["y"], rec["z"] = xyz.T
    with pytest.raises(ValueError, match="structured dtype .*np.column_stack"):
        fn(rec, t)


def test_structured_input_to_a_map_is_refused(recording):
    remap = adr.build_map(*recording, resolution=8)
    with pytest.raises(ValueError, match="structured"):
        remap(np.zeros(4, dtype=[("x", "f8"), ("y", "f8"), ("z", "f8")]))
