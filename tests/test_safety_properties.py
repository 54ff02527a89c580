"""Safety invariants of an applied map, as properties over data, options and inputs.

Neutral is exact, the output never leaves U = [-1, 1]^3, non-finite input is neutral, input
outside U is clipped first, the exact map is monotone along rays and keeps direction, and the
reach hull's boundary lands on the gate's boundary wherever the gain cap allows.
"""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import example, given, reject, settings
from hypothesis import strategies as st
from hypothesis.extra import numpy as hnp

import adr
from conftest import center_out_recording, map_options, probe_inputs, random_cloud, seeds

LOOKUPS = ["nearest", "bilinear", "exact"]
EXAMPLES = settings(max_examples=30, deadline=None)


def cloud_map(seed, **options):
    return adr.build_map(random_cloud(seed), omit_unstable=False, **options)


def gate_radius(d, gate):
    d = np.atleast_2d(d)
    return 1.0 / np.max(np.abs(d), axis=1) if gate == "square" else np.ones(len(d))


def bin_centre(remap, b):
    e = remap.bin_edges
    return 0.5 * (e[b] + e[b + 1])


any_float = st.floats(allow_nan=True, allow_infinity=True, width=64)


# ------------------------------------------------------------------------- neutral is exact


@EXAMPLES
@given(seed=seeds, options=map_options, z=st.floats(-1.0, 1.0))
def test_centred_stick_gives_exactly_zero_deflection_in_every_lookup_mode(seed, options, z):
    remap = cloud_map(seed, **options)
    out = remap([0.0, 0.0, z])
    assert out[0] == 0.0 and out[1] == 0.0


@pytest.mark.parametrize("lookup", LOOKUPS)
def test_zero_input_gives_exactly_zero_output(lookup):
    xyz, t = center_out_recording(1, 30.0)
    remap = adr.build_map(xyz, t, lookup=lookup, resolution=15)  # odd m: a cell centre at 0
    np.testing.assert_array_equal(remap(np.zeros(3)), np.zeros(3))
    np.testing.assert_array_equal(remap(np.zeros((4, 3))), np.zeros((4, 3)))


@EXAMPLES
@example(seed=139, options={}, deadzone=0.3, frac=0.5, angle=0.0, z=0.0)  # all inside: refused
@given(
    seed=seeds,
    options=map_options,
    deadzone=st.floats(0.01, 0.3),
    frac=st.floats(0.0, 0.999),
    angle=st.floats(0, 2 * np.pi),
    z=st.floats(-1, 1),
)
def test_input_inside_the_deadzone_gives_exactly_zero_in_every_lookup_mode(
    seed, options, deadzone, frac, angle, z
):
    options["deadzone"] = deadzone
    try:
        remap = cloud_map(seed, **options)
    except ValueError as e:
        # A small cloud can lie wholly inside a wide deadzone: the build refuses, saying so.
        assert "omitted inside the deadzone" in str(e)
        reject()
    r = frac * deadzone
    out = remap([r * np.cos(angle), r * np.sin(angle), z])
    assert out[0] == 0.0 and out[1] == 0.0


@pytest.mark.parametrize("lookup", LOOKUPS)
def test_input_on_the_deadzone_radius_gives_exactly_zero(lookup):
    remap = cloud_map(2, deadzone=0.125, lookup=lookup, resolution=16)
    for u in ([0.125, 0.0, 0.0], [0.0, -0.125, 0.3], [-0.125, 0.0, -0.2]):
        out = remap(u)
        assert out[0] == 0.0 and out[1] == 0.0


@pytest.mark.parametrize("lookup", ["nearest", "bilinear"])
def test_deadzone_is_exactly_zero_where_the_table_cell_is_not(lookup):
    # 10 cells per axis: the cell holding (0.05, 0.02) is centred at (0.1, 0.1), which lies
    # outside a deadzone of 0.07, so its table value is not 0; the input is inside it.
    remap = cloud_map(3, deadzone=0.07, lookup=lookup, resolution=10, z_bins=1, max_gain=None)
    cell = remap.table[0, 5, 5]
    assert np.abs(cell).max() > 1e-3
    out = remap([0.05, 0.02, 0.0])
    assert out[0] == 0.0 and out[1] == 0.0


@EXAMPLES
@given(seed=seeds, options=map_options, twist_deadzone=st.floats(0.01, 0.3), frac=st.floats(-1, 1))
def test_twist_inside_the_twist_deadzone_gives_exactly_zero_twist(
    seed, options, twist_deadzone, frac
):
    options["twist_deadzone"] = twist_deadzone
    remap = cloud_map(seed, **options)
    assert remap([0.3, -0.2, frac * twist_deadzone])[2] == 0.0


# --------------------------------------------------------------------- the output stays in U


@EXAMPLES
@given(
    seed=seeds,
    options=map_options,
    u=hnp.arrays(np.float64, st.tuples(st.integers(1, 40), st.just(3)), elements=any_float),
)
def test_output_never_leaves_the_control_space(seed, options, u):
    remap = cloud_map(seed, **options)
    out = remap(u)
    assert out.shape == u.shape
    assert np.all(np.isfinite(out))
    assert np.all(np.abs(out) <= 1.0)
    if options["gate"] == "circle":
        assert np.all(np.hypot(out[:, 0], out[:, 1]) <= 1.0 + 1e-12)


@pytest.mark.parametrize("lookup", LOOKUPS)
def test_output_stays_in_the_control_space_on_a_dense_grid(lookup):
    xyz, t = center_out_recording(4, 30.0)
    remap = adr.build_map(xyz, t, lookup=lookup, resolution=40, max_gain=None, anti_deadzone=0.2)
    g = np.linspace(-1.2, 1.2, 121)
    gx, gy, gz = np.meshgrid(g, g, np.linspace(-1.1, 1.1, 9), indexing="ij")
    out = remap(np.column_stack([gx.ravel(), gy.ravel(), gz.ravel()]))
    assert np.all(np.abs(out) <= 1.0)


@pytest.mark.parametrize("lookup", LOOKUPS)
@pytest.mark.parametrize("bad", [np.nan, np.inf, -np.inf])
@pytest.mark.parametrize("column", [0, 1, 2])
def test_non_finite_rows_give_exactly_neutral(lookup, bad, column):
    remap = cloud_map(5, lookup=lookup, resolution=12)
    u = np.array([[0.3, -0.4, 0.5], [0.3, -0.4, 0.5], [-0.7, 0.1, -0.2]])
    u[1, column] = bad
    out = remap(u)
    np.testing.assert_array_equal(out[1], [0.0, 0.0, 0.0])
    # The good rows are mapped as if the bad one were not there.
    np.testing.assert_array_equal(out[[0, 2]], remap(u[[0, 2]]))
    np.testing.assert_array_equal(remap(u[1]), [0.0, 0.0, 0.0])


@EXAMPLES
@given(
    seed=seeds,
    options=map_options,
    u=hnp.arrays(np.float64, (30, 3), elements=st.floats(-5.0, 5.0)),
)
def test_input_outside_the_control_space_is_clipped_first(seed, options, u):
    remap = cloud_map(seed, **options)
    np.testing.assert_array_equal(remap(u), remap(np.clip(u, -1.0, 1.0)))


@EXAMPLES
@given(seed=seeds, options=map_options)
def test_each_row_is_mapped_on_its_own(seed, options):
    remap = cloud_map(seed, **options)
    u = probe_inputs(seed, n=64)
    batch = remap(u)
    rows = np.array([remap(row) for row in u])
    np.testing.assert_array_equal(batch, rows)


# ----------------------------------------------------------------- shape of the exact map


@EXAMPLES
@given(seed=seeds, options=map_options, angle=st.floats(0, 2 * np.pi), z=st.floats(-1, 1))
def test_exact_map_is_non_decreasing_along_every_ray(seed, options, angle, z):
    options["lookup"] = "exact"
    remap = cloud_map(seed, **options)
    d = np.array([np.cos(angle), np.sin(angle)])
    r = np.linspace(0.0, gate_radius(d, "square")[0], 400)  # to the corner of U along d
    u = np.column_stack([r * d[0], r * d[1], np.full(len(r), z)])
    mag = np.hypot(*remap(u)[:, :2].T)
    assert np.all(np.diff(mag) >= -1e-12)


@EXAMPLES
@given(
    seed=seeds,
    options=map_options,
    uv=hnp.arrays(np.float64, (50, 2), elements=st.floats(-1.0, 1.0)),
    z=st.floats(-1, 1),
)
def test_exact_map_keeps_the_direction_of_the_input(seed, options, uv, z):
    options["lookup"] = "exact"
    remap = cloud_map(seed, **options)
    out = remap(np.column_stack([uv, np.full(len(uv), z)]))[:, :2]
    cross = uv[:, 0] * out[:, 1] - uv[:, 1] * out[:, 0]
    dot = np.einsum("ij,ij->i", uv, out)
    assert np.all(np.abs(cross) <= 1e-9)
    assert np.all(dot >= 0.0)


def hull_boundary_points(hull, steps=(0.0, 0.25, 0.5, 0.8)):
    """Points on the edges of a counter-clockwise hull that do not pass through the origin."""
    hull = np.asarray(hull)
    pts = []
    for a, b in zip(hull, np.roll(hull, -1, axis=0)):
        e = b - a
        n = np.array([e[1], -e[0]]) / np.hypot(*e)
        if n @ a > 1e-6:  # an edge through the origin is not where a ray leaves the hull
            pts.extend(a + s * e for s in steps)
    return np.array(pts)


@EXAMPLES
@given(seed=seeds, options=map_options)
def test_hull_boundary_maps_onto_gate_boundary_where_the_cap_allows(seed, options):
    """Every hull boundary point is checked: beyond the deadzone and where the cap allows, it
    lands on the gate boundary; where the cap binds, at the curve's value for the capped reach
    (docs/definitions.md: R_eff = R_U / max_gain, s = (r - dz) / (R_eff - dz)); inside the
    deadzone, at neutral."""
    options["lookup"] = "exact"
    remap = cloud_map(seed, **options)
    gate, g, dz = options["gate"], options["max_gain"], options["deadzone"]
    a, gamma = options["anti_deadzone"], options["gamma"]
    checked = 0
    for b, hull in enumerate(remap.profile.bin_hulls):
        p = hull_boundary_points(hull)
        if not len(p):
            continue
        r = np.hypot(p[:, 0], p[:, 1])
        r_u = gate_radius(p / r[:, None], gate)
        z = np.full(len(p), bin_centre(remap, b))
        out = remap(np.column_stack([p, z]))[:, :2]
        reach = np.abs(out).max(axis=1) if gate == "square" else np.hypot(out[:, 0], out[:, 1])
        neutral = r < dz - 1e-6
        free = r > dz + 1e-6
        capped = np.zeros(len(p), dtype=bool)
        if g is not None:
            capped = free & (r < r_u / g * (1 - 1e-6))
            free &= r >= r_u / g * (1 + 1e-6)
        np.testing.assert_array_equal(out[neutral], 0.0)
        np.testing.assert_allclose(reach[free], 1.0, rtol=0, atol=1e-9)
        if capped.any():
            r_eff = np.maximum(r_u[capped] / g, dz + 1e-9)
            frac = np.clip((r[capped] - dz) / (r_eff - dz), 0.0, 1.0)
            want = np.where(frac > 0, a + (1 - a) * frac**gamma, 0.0)
            np.testing.assert_allclose(reach[capped], want, rtol=0, atol=1e-9)
            assert np.all(reach[capped] < 1.0)  # a capped stretch stops short of the gate
        checked += int(np.count_nonzero(neutral | free | capped))
    assert checked > 0


@EXAMPLES
@given(seed=seeds, options=map_options, k=st.floats(1.01, 3.0))
def test_points_beyond_the_hull_saturate_at_the_gate_boundary(seed, options, k):
    options["lookup"] = "exact"
    options["max_gain"] = None
    remap = cloud_map(seed, **options)
    for b, hull in enumerate(remap.profile.bin_hulls):
        p = hull_boundary_points(hull) * k
        p = p[(np.abs(p).max(axis=1) <= 1.0) & (np.hypot(p[:, 0], p[:, 1]) > options["deadzone"])]
        if not len(p):
            continue
        out = remap(np.column_stack([p, np.full(len(p), bin_centre(remap, b))]))[:, :2]
        if options["gate"] == "square":
            np.testing.assert_allclose(np.abs(out).max(axis=1), 1.0, rtol=0, atol=1e-9)
        else:
            np.testing.assert_allclose(np.hypot(out[:, 0], out[:, 1]), 1.0, rtol=0, atol=1e-9)


def half_square_map(**options):
    """Data filling [-0.5, 0.5]^2 (reach 0.5 / max(|dx|, |dy|)), one bin, exact lookup."""
    g = np.linspace(-0.5, 0.5, 21)
    x, y = np.meshgrid(g, g, indexing="ij")
    xyz = np.column_stack([x.ravel(), y.ravel(), np.zeros(x.size)])
    return adr.build_map(xyz, omit_unstable=False, z_bins=1, lookup="exact", **options)


def test_full_stretch_doubles_a_half_square_hull_onto_the_square_gate():
    remap = half_square_map(max_gain=None)
    np.testing.assert_allclose(remap([0.25, 0.1, 0.0]), [0.5, 0.2, 0.0], rtol=0, atol=1e-12)
    np.testing.assert_allclose(remap([0.5, 0.2, 0.0]), [1.0, 0.4, 0.0], rtol=0, atol=1e-12)
    np.testing.assert_allclose(remap([0.8, 0.32, 0.0]), [1.0, 0.4, 0.0], rtol=0, atol=1e-12)


def test_gain_cap_limits_the_stretch_of_a_small_hull():
    # Reach 0.1 to every side, max_gain 4: R_eff = max(0.1, 1 / 4) = 0.25 along +x.
    g = np.linspace(-0.1, 0.1, 11)
    x, y = np.meshgrid(g, g, indexing="ij")
    xyz = np.column_stack([x.ravel(), y.ravel(), np.zeros(x.size)])
    remap = adr.build_map(xyz, omit_unstable=False, z_bins=1, lookup="exact", max_gain=4.0)
    np.testing.assert_allclose(remap([0.1, 0.0, 0.0]), [0.4, 0.0, 0.0], rtol=0, atol=1e-12)
    np.testing.assert_allclose(remap([0.05, 0.0, 0.0]), [0.2, 0.0, 0.0], rtol=0, atol=1e-12)
    np.testing.assert_allclose(remap([0.25, 0.0, 0.0]), [1.0, 0.0, 0.0], rtol=0, atol=1e-12)


def test_deadzone_anti_deadzone_and_gamma_shape_the_response():
    # Circle gate, reach 0.5 along +x: s = (r - 0.1) / 0.4, out = 0.2 + 0.8 s^2.
    remap = half_square_map(
        max_gain=None, gate="circle", deadzone=0.1, anti_deadzone=0.2, gamma=2.0
    )
    for r in (0.15, 0.3, 0.5):
        s = (r - 0.1) / 0.4
        np.testing.assert_allclose(
            remap([r, 0.0, 0.0]), [0.2 + 0.8 * s**2, 0.0, 0.0], rtol=0, atol=1e-12
        )


# ----------------------------------------------------------------------------------- twist


@EXAMPLES
@given(seed=seeds, options=map_options)
def test_twist_output_is_non_decreasing_and_inside_minus_one_to_one(seed, options):
    remap = cloud_map(seed, **options)
    z = np.linspace(-1.2, 1.2, 2001)
    out = remap(np.column_stack([np.full(len(z), 0.2), np.full(len(z), 0.1), z]))[:, 2]
    assert np.all(np.diff(out) >= 0.0)
    assert np.all(np.abs(out) <= 1.0)
    assert remap([0.2, 0.1, 0.0])[2] == 0.0


def test_twist_stretch_maps_each_sides_reach_to_full_twist():
    xyz = np.array(random_cloud(6, 800, z_range=(-0.3, 0.5)))
    remap = adr.build_map(xyz, omit_unstable=False, resolution=8)
    z_minus, z_plus = -xyz[:, 2].min(), xyz[:, 2].max()
    out = remap(
        np.array(
            [
                [0.1, 0.1, z_plus],
                [0.1, 0.1, -z_minus],
                [0.1, 0.1, z_plus / 2],
                [0.1, 0.1, -z_minus / 4],
                [0.1, 0.1, 0.9],
            ]
        )
    )
    np.testing.assert_allclose(out[:, 2], [1.0, -1.0, 0.5, -0.25, 1.0], rtol=0, atol=1e-12)


def test_twist_keep_passes_twist_through():
    remap = cloud_map(7, twist="keep", resolution=8)
    z = np.linspace(-1, 1, 41)
    out = remap(np.column_stack([np.full(41, 0.1), np.zeros(41), z]))
    np.testing.assert_allclose(out[:, 2], z, rtol=0, atol=1e-12)


def test_twist_side_without_reach_is_identity():
    xyz = np.array(random_cloud(8, 800, z_range=(0.1, 0.4)))  # never twisted to the minus side
    remap = adr.build_map(xyz, omit_unstable=False, resolution=8)
    np.testing.assert_allclose(remap([0.1, 0.1, -0.35])[2], -0.35, rtol=0, atol=1e-12)


# ------------------------------------------------------------- a built map cannot be changed


def test_table_is_read_only():
    remap = cloud_map(9, resolution=8)
    before = remap.table.copy()
    with pytest.raises(ValueError):
        remap.table[0, 0, 0, 0] = 0.5
    with pytest.raises(ValueError):
        remap.table.setflags(write=True)
    with pytest.raises(ValueError):
        np.asarray(remap.table)[...] = 0.0
    np.testing.assert_array_equal(remap.table, before)


@pytest.mark.parametrize("name", ["table", "profile", "_table", "_engine", "lookup", "anything"])
def test_map_attributes_cannot_be_set_or_deleted(name):
    remap = cloud_map(9, resolution=8)
    with pytest.raises(AttributeError):
        setattr(remap, name, None)
    with pytest.raises(AttributeError):
        delattr(remap, name)


def test_changing_the_options_dict_does_not_change_the_map():
    remap = cloud_map(9, resolution=8, lookup="nearest")
    u = probe_inputs(2, n=200)
    before = remap(u)
    options = remap.options
    options["lookup"] = "exact"
    options["deadzone"] = 0.5
    assert remap.options["lookup"] == "nearest" and remap.options["deadzone"] == 0.0
    np.testing.assert_array_equal(remap(u), before)


def test_changing_an_output_does_not_change_the_map():
    remap = cloud_map(9, resolution=8)
    u = probe_inputs(3, n=100)
    out = remap(u)
    out[...] = 7.0
    np.testing.assert_array_equal(remap(u), cloud_map(9, resolution=8)(u))
    assert np.abs(remap.table).max() <= 1.0
