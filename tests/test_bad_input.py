"""Bad data and bad options are refused with a ValueError that says what and where.

Every refusal also leaves the caller's arrays as they were, and a map built before keeps working.
"""

from __future__ import annotations

import re

import numpy as np
import pytest

import adr
from adr import reference
from conftest import center_out_recording

BUILDERS = {"build_map": adr.build_map, "bias_profile": adr.bias_profile}


@pytest.fixture
def recording():
    xyz, t = center_out_recording(1, 20.0)
    return np.array(xyz), np.array(t)


def refused(fn, xyz, t=None, *, match, **options):
    """Calls fn, expects a ValueError matching `match`, checks the inputs were not touched."""
    before = [a.copy() if isinstance(a, np.ndarray) else None for a in (xyz, t)]
    with pytest.raises(ValueError, match=match) as info:
        fn(xyz, t, **options)
    for a, b in zip((xyz, t), before):
        if isinstance(a, np.ndarray):
            np.testing.assert_array_equal(a, b)  # equal_nan: a NaN put there stays there
    return str(info.value)


# ------------------------------------------------------------------------------- shape


@pytest.mark.parametrize("fn", BUILDERS.values(), ids=BUILDERS.keys())
@pytest.mark.parametrize("shape", [(50, 4), (50, 1), (50,), (50, 3, 1), (3, 50)])
def test_wrong_shape_is_refused_with_the_shape_it_got(fn, shape):
    xyz = np.zeros(shape)
    msg = refused(fn, xyz, match="shape")
    assert str(shape).replace(" ", "") in msg.replace(" ", "")


@pytest.mark.parametrize("fn", BUILDERS.values(), ids=BUILDERS.keys())
def test_empty_recording_is_refused(fn):
    refused(fn, np.zeros((0, 3)), match="no samples")


@pytest.mark.parametrize("fn", BUILDERS.values(), ids=BUILDERS.keys())
@pytest.mark.parametrize(
    "xyz",
    [[[0.1, 0.2, 0.3], [0.1, 0.2]], [["a", "b", "c"]], "xyz"],
    ids=["ragged", "strings", "text"],
)
def test_input_that_is_not_an_array_of_numbers_is_refused(fn, xyz):
    refused(fn, xyz, match="xyz")


@pytest.mark.parametrize("fn", BUILDERS.values(), ids=BUILDERS.keys())
def test_timestamps_of_the_wrong_length_are_refused_with_both_lengths(fn, recording):
    xyz, t = recording
    msg = refused(fn, xyz, t[:-1], match="t has")
    assert str(len(t) - 1) in msg and str(len(xyz)) in msg


@pytest.mark.parametrize("fn", BUILDERS.values(), ids=BUILDERS.keys())
def test_timestamps_of_the_wrong_shape_are_refused(fn, recording):
    xyz, t = recording
    refused(fn, xyz, t[:, None], match=r"t must have shape \(n,\)")


# -------------------------------------------------------------------------- non-finite


@pytest.mark.parametrize("fn", BUILDERS.values(), ids=BUILDERS.keys())
@pytest.mark.parametrize("row, column, value", [(17, 1, np.nan), (0, 0, np.inf), (-1, 2, -np.inf)])
def test_non_finite_sample_is_refused_naming_its_row_and_axis(fn, recording, row, column, value):
    xyz, t = recording
    xyz[row, column] = value
    row = row % len(xyz)
    msg = refused(fn, xyz, t, match=rf"row {row}\b")
    assert "xyz"[column] in msg and "finite" in msg


@pytest.mark.parametrize("fn", BUILDERS.values(), ids=BUILDERS.keys())
def test_non_finite_timestamp_is_refused_naming_its_index(fn, recording):
    xyz, t = recording
    t[5] = np.nan
    refused(fn, xyz, t, match=r"t\[5\]")


@pytest.mark.parametrize("fn", BUILDERS.values(), ids=BUILDERS.keys())
def test_first_bad_row_is_the_one_named(fn, recording):
    xyz, t = recording
    xyz[40, 0] = np.nan
    xyz[90, 1] = np.inf
    refused(fn, xyz, t, match=r"row 40\b")


# --------------------------------------------------------------------------------- range


@pytest.mark.parametrize("fn", BUILDERS.values(), ids=BUILDERS.keys())
@pytest.mark.parametrize("value", [1.0 + 2e-9, -1.0 - 2e-9, 1.5, -7.0])
def test_value_outside_the_control_space_is_refused_naming_row_and_value(fn, recording, value):
    xyz, t = recording
    xyz[33, 2] = value
    msg = refused(fn, xyz, t, match=r"row 33\b.*outside \[-1, 1\]")
    assert "z" in msg


def test_value_outside_by_rounding_only_is_clipped(recording):
    xyz, t = recording
    xyz[:, 2] *= 1.0 / np.abs(xyz[:, 2]).max()  # twist reaches exactly one side's limit
    i = int(np.argmax(np.abs(xyz[:, 2])))
    xyz[i, 2] = np.sign(xyz[i, 2]) * (1.0 + 5e-10)
    profile = adr.bias_profile(xyz, t, omit_unstable=False)
    assert max(profile.z_reach) == 1.0


# -------------------------------------------------------------------------------- time


@pytest.mark.parametrize("fn", BUILDERS.values(), ids=BUILDERS.keys())
@pytest.mark.parametrize("step", [0.0, -0.5], ids=["repeated", "backwards"])
def test_time_that_does_not_increase_is_refused_naming_both_samples(fn, recording, step):
    xyz, t = recording
    t[101] = t[100] + step
    t[102:] += 1.0  # the rest still increases: only one place is wrong
    msg = refused(fn, xyz, t, match=r"t must increase")
    assert "t[101]" in msg and "t[100]" in msg


# ------------------------------------------------------------------ too few usable samples


def counts_in(msg):
    """(kept, of, unstable, deadzone) as the message states them."""
    m = re.search(
        r"(\d+) of (\d+) samples kept, (\d+) omitted as unstable.*?(\d+) omitted inside "
        r"the deadzone",
        msg,
    )
    assert m, msg
    return tuple(int(g) for g in m.groups())


@pytest.mark.parametrize("fn", BUILDERS.values(), ids=BUILDERS.keys())
def test_two_samples_are_too_few_and_the_message_says_so(fn):
    msg = refused(fn, np.array([[0.1, 0.1, 0.0], [0.2, 0.1, 0.0]]), match="too few usable samples")
    assert counts_in(msg) == (2, 2, 0, 0)


@pytest.mark.parametrize("fn", BUILDERS.values(), ids=BUILDERS.keys())
def test_samples_on_a_line_through_neutral_span_no_area(fn):
    s = np.linspace(-0.5, 0.5, 100)
    msg = refused(fn, np.column_stack([s, 0.5 * s, np.zeros(100)]), match="too few usable samples")
    assert "area" in msg
    assert counts_in(msg) == (100, 100, 0, 0)


def tremor_after_rest(n=600):
    """Three samples at neutral, then a 12 Hz tremor about (0.3, 0.2): nearly all unstable."""
    k = np.arange(n - 3)
    wobble = 0.05 * np.sin(2 * np.pi * 12.0 * k / 60.0)
    xy = np.column_stack([0.3 + wobble, 0.2 - 0.6 * wobble])
    xyz = np.vstack([np.zeros((3, 3)), np.column_stack([xy, np.zeros(n - 3)])])
    return xyz


@pytest.mark.parametrize("fn", BUILDERS.values(), ids=BUILDERS.keys())
def test_recording_of_tremor_is_too_few_and_counts_the_unstable_and_deadzone_samples(fn):
    xyz = tremor_after_rest()
    opts = dict(deadzone=0.05, f_omit=1.0)
    masks = reference.omission(xyz, **opts)
    kept = int(masks["kept"].sum())
    unstable = int(masks["unstable"].sum())
    in_dz = int((masks["stable"] & masks["deadzone"]).sum())
    assert kept < 3 and unstable > 500 and in_dz == 3  # the data are what the test says
    msg = refused(fn, xyz, match="too few usable samples", **opts)
    assert counts_in(msg) == (kept, len(xyz), unstable, in_dz)
    assert "unstable" in msg and "deadzone" in msg


@pytest.mark.parametrize("fn", BUILDERS.values(), ids=BUILDERS.keys())
def test_recording_inside_the_deadzone_is_too_few_and_says_so(fn, recording):
    xyz, t = recording
    small = xyz * 0.02
    msg = refused(fn, small, t, match="too few usable samples", deadzone=0.5)
    kept, of, unstable, in_dz = counts_in(msg)
    assert kept == 0 and of == len(xyz) and unstable + in_dz == len(xyz) and in_dz > 0


# ---------------------------------------------------------------------------------- options


@pytest.mark.parametrize("fn", BUILDERS.values(), ids=BUILDERS.keys())
@pytest.mark.parametrize(
    "name, value",
    [
        ("gate", "triangle"),
        ("gate", None),
        ("z_bins", 0),
        ("z_bins", 1000),
        ("deadzone", 1.0),
        ("deadzone", -0.1),
        ("deadzone", float("nan")),
        ("window", 0),
        ("f_rate", 0.0),
        ("f_omit", -1.0),
        ("turn_deg", 0.0),
        ("turn_deg", 181.0),
        ("min_step", -1e-3),
        ("sample_rate", -60.0),
        ("min_bin_samples", -1),
        ("omit_unstable", "yes"),
    ],
)
def test_option_with_a_bad_value_is_refused_naming_the_option(fn, recording, name, value):
    xyz, t = recording
    refused(fn, xyz, t, match=name, **{name: value})


@pytest.mark.parametrize(
    "name, value",
    [
        ("lookup", "cubic"),
        ("twist", "spin"),
        ("resolution", 1),
        ("resolution", 0),
        ("resolution", -3),
        ("resolution", 100_000),
        ("resolution", 2.5),
        ("resolution", "big"),
        ("max_gain", 0.5),
        ("max_gain", float("inf")),
        ("gamma", 0.0),
        ("gamma", -1.0),
        ("anti_deadzone", 1.0),
        ("twist_deadzone", -0.2),
        ("blend", 1.5),
        ("blend", -0.1),
    ],
)
def test_map_option_with_a_bad_value_is_refused_naming_the_option(recording, name, value):
    xyz, t = recording
    refused(adr.build_map, xyz, t, match=name, **{name: value})


@pytest.mark.parametrize(
    "name, value", [("gate", "triangle"), ("lookup", "cubic"), ("twist", "spin")]
)
def test_unknown_choice_is_refused_showing_the_value_given(recording, name, value):
    xyz, t = recording
    msg = refused(adr.build_map, xyz, t, match=name, **{name: value})
    assert value in msg


# ---------------------------------------------------------------- nothing is lost on refusal


def test_refused_build_leaves_an_earlier_map_unchanged(recording):
    xyz, t = recording
    remap = adr.build_map(xyz, t, resolution=16)
    u = np.random.default_rng(0).uniform(-1, 1, (200, 3))
    before, table = remap(u), remap.table.copy()
    bad = xyz.copy()
    bad[3, 0] = np.nan
    with pytest.raises(ValueError):
        adr.build_map(bad, t, resolution=16)
    with pytest.raises(ValueError):
        adr.build_map(xyz, t, resolution=16, gate="hex")
    np.testing.assert_array_equal(remap(u), before)
    np.testing.assert_array_equal(remap.table, table)


def test_build_from_a_read_only_strided_view_leaves_it_unchanged_and_matches_a_copy(recording):
    xyz, t = recording
    wide = np.zeros((len(xyz), 6))
    wide[:, ::2] = xyz
    view = wide[:, ::2]
    view.setflags(write=False)
    remap = adr.build_map(view, t, resolution=16)
    np.testing.assert_array_equal(wide[:, 1::2], 0.0)
    np.testing.assert_array_equal(remap.table, adr.build_map(xyz.copy(), t, resolution=16).table)


# ------------------------------------------------------------------- applying a built map


@pytest.mark.parametrize(
    "u",
    [np.zeros(2), np.zeros(4), np.zeros((5, 2)), np.zeros((2, 2, 3)), np.zeros(())],
    ids=["2", "4", "5x2", "2x2x3", "scalar"],
)
def test_input_of_the_wrong_shape_is_refused_when_applying(u):
    xyz, t = center_out_recording(1, 20.0)
    remap = adr.build_map(xyz, t, resolution=8)
    with pytest.raises(ValueError, match=r"shape \(3,\) or \(n, 3\)"):
        remap(u)


def test_three_column_input_is_refused_by_a_two_axis_map():
    xyz, t = center_out_recording(1, 20.0, two_axis=True)
    remap = adr.build_map(xyz, t, resolution=8)
    with pytest.raises(ValueError, match=r"shape \(2,\) or \(n, 2\)"):
        remap(np.zeros(3))


def test_tables_too_large_to_allocate_are_refused_before_any_work(recording):
    # 4096^2 x 256 cells would be 68 GB: refused by its size, not by the allocator aborting.
    xyz, t = recording
    message = refused(adr.build_map, xyz, t, match="cells", resolution=4096, z_bins=256)
    assert "4096" in message and "256" in message
