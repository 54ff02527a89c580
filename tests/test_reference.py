"""The reference map checked against hand-worked cases, definitions and properties, not against itself."""

import functools
import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from adr import reference as ref


# ------------------------------------------------------------------------- helpers


def grid_square(half=0.5, n=11, z=0.0):
    """An n x n grid over [-half, half]^2 (corners included) with a constant or given z column."""
    g = np.linspace(-half, half, n)
    x, y = np.meshgrid(g, g, indexing="ij")
    xy = np.column_stack([x.ravel(), y.ravel()])
    zz = np.broadcast_to(np.asarray(z, dtype=float), (len(xy),))
    return np.column_stack([xy, zz])


def build(xyz, **kw):
    """Build with unstable-sample omission off: geometry tests feed unordered point clouds."""
    kw.setdefault("omit_unstable", False)
    return ref.build_map(xyz, **kw)


def unit(deg):
    a = np.radians(np.asarray(deg, dtype=float))
    return np.column_stack([np.cos(a), np.sin(a)])


def as_set(points):
    return {tuple(np.round(p, 12)) for p in np.asarray(points)}


def assert_ccw_strictly_convex(hull):
    prev, nxt = np.roll(hull, 1, axis=0), np.roll(hull, -1, axis=0)
    cross = (hull[:, 0] - prev[:, 0]) * (nxt[:, 1] - prev[:, 1]) - (hull[:, 1] - prev[:, 1]) * (
        nxt[:, 0] - prev[:, 0]
    )
    assert np.all(cross > 0)


# ---------------------------------------------------------------------------- hull


@pytest.mark.parametrize("seed", [0, 1, 2])
@pytest.mark.parametrize("offset", [0.0, 0.6])  # 0.6: the data sit away from the origin
def test_hull_meets_the_definition_of_the_convex_hull_with_origin_added(seed, offset):
    # The reference hull is computed with Qhull, so it is checked against the definition, not
    # against Qhull: a strictly convex counter-clockwise polygon whose vertices are input points
    # (or the origin) and that contains every input point and the origin is the convex hull.
    rng = np.random.default_rng(seed)
    pts = rng.uniform(-0.3, 0.3, (200, 2)) + offset
    with_origin = np.vstack([pts, [[0.0, 0.0]]])
    hull = ref.convex_hull(pts)
    assert as_set(hull) <= as_set(with_origin)
    assert_ccw_strictly_convex(hull)
    edge = np.roll(hull, -1, axis=0) - hull
    rel = with_origin[:, None, :] - hull[None, :, :]
    cross = edge[None, :, 0] * rel[:, :, 1] - edge[None, :, 1] * rel[:, :, 0]
    assert cross.min() >= -1e-12  # every point is on or left of every edge: inside
    if offset:
        assert (0.0, 0.0) in as_set(hull)


def test_hull_drops_repeated_and_collinear_boundary_points():
    corners = np.array([[0.5, 0.5], [-0.5, 0.5], [-0.5, -0.5], [0.5, -0.5]])
    edge_mids = np.array([[0.5, 0.0], [0.0, 0.5], [-0.5, 0.25], [0.125, -0.5]])
    hull = ref.convex_hull(np.vstack([corners, corners, edge_mids]))
    assert as_set(hull) == as_set(corners)
    assert len(hull) == 4
    assert_ccw_strictly_convex(hull)


def test_hull_of_degenerate_input_is_its_extreme_points():
    assert as_set(ref.convex_hull(np.empty((0, 2)))) == {(0.0, 0.0)}
    assert as_set(ref.convex_hull([[0.25, 0.5]])) == {(0.0, 0.0), (0.25, 0.5)}
    line = np.array([[-0.125, -0.25], [0.25, 0.5], [0.125, 0.25], [0.0625, 0.125], [0.25, 0.5]])
    assert as_set(ref.convex_hull(line)) == {(-0.125, -0.25), (0.25, 0.5)}


def test_polygon_area_and_centroid_of_a_triangle():
    tri = np.array([[0.0, 0.0], [0.6, 0.0], [0.0, 0.3]])
    assert ref.polygon_area(tri) == pytest.approx(0.09)
    np.testing.assert_allclose(ref.polygon_centroid(tri), [0.2, 0.1])


# ---------------------------------------------------------------- radial distances


def test_ray_distance_of_square_hull_is_scaled_max_norm():
    hull = ref.convex_hull([[0.5, 0.5], [-0.5, 0.5], [-0.5, -0.5], [0.5, -0.5]])
    d = unit(np.arange(0, 360, 0.5))
    expected = 0.5 / np.max(np.abs(d), axis=1)
    np.testing.assert_allclose(ref.ray_distance(hull, d), expected, rtol=1e-12)


def test_ray_distance_when_origin_is_a_hull_vertex():
    hull = ref.convex_hull([[1.0, 0.0], [0.0, 1.0]])  # triangle with the origin as a corner
    r = ref.ray_distance(hull, unit([45.0, 0.0, 90.0, 180.0, 225.0, 30.0]))
    # 45 deg hits x + y = 1 at sqrt(2)/2; along an edge from the origin the ray ends at the far
    # corner; pointing out of the triangle it is 0; 30 deg hits x + y = 1 at 1 / (cos + sin).
    c, s = math.cos(math.radians(30)), math.sin(math.radians(30))
    np.testing.assert_allclose(r, [math.sqrt(0.5), 1.0, 1.0, 0.0, 0.0, 1.0 / (c + s)], atol=1e-12)


def test_gate_radius_square_and_circle():
    d = unit([0.0, 45.0, 90.0, 135.0, 30.0])
    square = [1.0, math.sqrt(2), 1.0, math.sqrt(2), 1 / math.cos(math.radians(30))]
    np.testing.assert_allclose(ref.gate_radius(d, "square"), square)
    np.testing.assert_array_equal(ref.gate_radius(d, "circle"), np.ones(5))


# ----------------------------------------------------------------------- x–y map


def test_phi_maps_square_hull_boundary_onto_gate_boundary():
    d = unit(np.arange(0, 360, 7.0))
    boundary = d * (0.5 / np.max(np.abs(d), axis=1))[:, None]  # points on the square [-0.5, 0.5]^2
    square = build(grid_square(), gate="square", max_gain=None, z_bins=1)
    out = square.phi(0, boundary)
    np.testing.assert_allclose(np.max(np.abs(out), axis=1), 1.0, rtol=1e-12)
    np.testing.assert_allclose(out / np.linalg.norm(out, axis=1)[:, None], d, atol=1e-12)
    circle = build(grid_square(), gate="circle", max_gain=None, z_bins=1)
    np.testing.assert_allclose(np.linalg.norm(circle.phi(0, boundary), axis=1), 1.0, rtol=1e-12)


def test_phi_doubles_points_inside_half_square_and_saturates_outside():
    m = build(grid_square(), gate="square", z_bins=1)  # R_U / R_H = 2 in every direction
    inside = np.array([[0.1, 0.2], [-0.45, 0.3], [0.5, -0.5], [-0.01, -0.02]])
    np.testing.assert_allclose(m.phi(0, inside), 2 * inside, rtol=1e-12)
    outside = np.array([[0.9, 0.3], [-0.6, -0.8], [1.0, 1.0]])
    on_gate = outside / np.max(np.abs(outside), axis=1)[:, None]
    np.testing.assert_allclose(m.phi(0, outside), on_gate)


def test_gain_cap_limits_stretch_of_small_hull():
    data = grid_square(half=0.1)
    capped = build(data, max_gain=5.0, z_bins=1)  # R_eff = max(0.1, 1 / 5) = 0.2 along x
    np.testing.assert_allclose(
        capped.phi(0, [[0.1, 0.0], [0.2, 0.0], [0.05, 0.0]]), [[0.5, 0], [1, 0], [0.25, 0]]
    )
    full = build(data, max_gain=None, z_bins=1)
    np.testing.assert_allclose(full.phi(0, [[0.1, 0.0], [0.05, 0.0]]), [[1, 0], [0.5, 0]])


def test_deadzone_anti_deadzone_and_gamma_shape_the_curve():
    m = build(grid_square(), max_gain=None, z_bins=1, deadzone=0.1, anti_deadzone=0.2, gamma=2.0)
    # r = 0.3 along x: s = (0.3 - 0.1) / (0.5 - 0.1) = 0.5, curve = 0.2 + 0.8 * 0.25 = 0.4.
    np.testing.assert_allclose(m.phi(0, [[0.3, 0.0]]), [[0.4, 0.0]])
    # Just outside the deadzone the output jumps to the anti-deadzone level a = 0.2.
    np.testing.assert_allclose(m.phi(0, [[0.0, -0.1000001]]), [[0.0, -0.2]], atol=1e-6)
    inside = [[0.05, 0.05], [0.1, 0.0], [0.0, 0.0]]
    np.testing.assert_array_equal(m.phi(0, inside), np.zeros((3, 2)))
    for lookup in ("nearest", "bilinear", "exact"):
        mm = build(grid_square(), z_bins=1, deadzone=0.1, lookup=lookup)
        np.testing.assert_array_equal(mm([[0.06, -0.07, 0.0], [0.0, 0.0, 0.0]])[:, :2], 0.0)


# ------------------------------------------------------------------------ omission


def staircase(k, n_steps=400, a=0.002):
    """Vertices at 40 Hz of a path alternating +x and +y runs of k steps (a 90 deg turn every k)."""
    steps = np.zeros((n_steps, 2))
    along_x = (np.arange(n_steps) // k) % 2 == 0
    steps[along_x, 0] = a
    steps[~along_x, 1] = a
    return np.vstack([[-0.2, -0.2], -0.2 + np.cumsum(steps, axis=0)])


def expected_staircase_f(k, n_steps=400, window=20, f_rate=40.0):
    """By hand: steps j = k+1, 2k+1, ... turn; f_j counts turns among steps j-window+1 .. j."""
    turns = np.array([j > k and (j - 1) % k == 0 for j in range(n_steps + 1)])
    counts = [turns[max(j - window + 1, 0) : j + 1].sum() for j in range(n_steps + 1)]
    return np.array(counts) * f_rate / window


@pytest.mark.parametrize("k", [1, 2, 4, 5])
def test_staircase_inflection_frequency_equals_turn_rate(k):
    p = staircase(k)
    t = np.arange(len(p)) / 40.0
    f = ref.inflection_frequency(p, t)
    np.testing.assert_allclose(f, expected_staircase_f(k))
    assert np.all(f[21:] == pytest.approx(40.0 / k))  # 40 / k turns a second, window full


def test_inflection_frequency_resamples_faster_raw_data():
    p40 = staircase(4)
    t40 = np.arange(len(p40)) / 40.0
    t120 = np.arange(3 * (len(p40) - 1) + 1) / 120.0  # raw at 120 Hz along the same path
    raw = np.column_stack([np.interp(t120, t40, p40[:, 0]), np.interp(t120, t40, p40[:, 1])])
    f = ref.inflection_frequency(raw, t120)
    # Raw sample i takes the resampled instant floor(i / 3).
    np.testing.assert_allclose(f, expected_staircase_f(4)[np.arange(len(t120)) // 3])


def test_slow_circle_has_no_inflections():
    t = np.arange(1200) / 60.0
    phase = 2 * np.pi * t / 10  # 0.9 deg per resampled step
    xy = 0.5 * np.column_stack([np.cos(phase), np.sin(phase)])
    np.testing.assert_array_equal(ref.inflection_frequency(xy, t), 0.0)


def test_short_steps_are_ignored_and_keep_the_previous_direction():
    a, tiny = 0.01, 5e-4
    steps = (
        [(a, 0.0)] * 10
        + [(0.0, tiny), (-tiny, 0.0), (0.0, -tiny), (tiny, 0.0)] * 3  # jitter below min_step
        + [(a, 0.0)] * 10  # same direction as before the jitter: no turn
        + [(0.0, a)] * 30  # one 90 deg turn, at step 33
    )
    p = np.vstack([[-0.4, -0.4], -0.4 + np.cumsum(steps, axis=0)])
    f = ref.inflection_frequency(p, np.arange(len(p)) / 40.0)
    expected = np.zeros(len(p))
    expected[33:53] = 1 * 40.0 / 20  # one inflection in the window for 20 steps
    np.testing.assert_allclose(f, expected)


@pytest.mark.parametrize("deg, counts", [(30.0, True), (29.0, False)])
def test_turn_of_exactly_turn_deg_counts(deg, counts):
    v = 0.01 * np.array([[1.0, 0.0], [math.cos(math.radians(deg)), math.sin(math.radians(deg))]])
    p = np.vstack([[0.0, 0.0], np.cumsum(v[[0, 1, 1]], axis=0)])  # turn at step 2, then straight
    f = ref.inflection_frequency(p, np.arange(4) / 40.0)
    np.testing.assert_allclose(f, [0, 0, 2, 2] if counts else [0, 0, 0, 0])


def test_samples_above_f_omit_are_unstable():
    p = staircase(4)  # 10 Hz once the window is full
    t = np.arange(len(p)) / 40.0
    masks = ref.omission(p, t)
    np.testing.assert_array_equal(masks["unstable"], expected_staircase_f(4) > 8.0)
    assert masks["unstable"][21:].all()
    assert not ref.omission(p, t, f_omit=10.0)["unstable"].any()  # strictly greater
    assert not ref.omission(p, t, omit_unstable=False)["unstable"].any()


def test_deadzone_samples_are_omitted_and_counted():
    data = grid_square(n=11)  # grid step 0.1: r < 0.12 only at the origin and its 4 neighbours
    masks = ref.omission(data, deadzone=0.12, omit_unstable=False)
    assert masks["deadzone"].sum() == 5 and masks["kept"].sum() == 116
    prof = ref.bias_profile(data, deadzone=0.12, omit_unstable=False)
    assert (prof["n_kept"], prof["n_omitted_deadzone"], prof["n_omitted_unstable"]) == (116, 5, 0)


# ----------------------------------------------------------------- bins and blend


def binned_squares(halves=(0.2, 0.3, 0.4, 0.5, 0.6), zs=(-0.5, -0.3, -0.1, 0.1, 0.3)):
    """Per bin a 5 x 5 grid square of its own size, plus two points fixing z range [-0.6, 0.4]."""
    parts = [grid_square(h, n=5, z=z) for h, z in zip(halves, zs)]
    parts.append([[0.01, 0.0, -0.6], [0.01, 0.0, 0.4]])
    return np.vstack(parts)


def test_bin_edges_and_bin_of_worked_example():
    m = build(binned_squares())
    np.testing.assert_allclose(m.bin_edges, [-0.6, -0.4, -0.2, 0.0, 0.2, 0.4], atol=1e-15)
    assert m.bin_edges[-1] == 0.4
    z = [-1.0, -0.6, -0.5, -0.39, -0.21, 0.05, 0.25, 0.4, 1.0]
    np.testing.assert_array_equal(m.bin_of(z), [0, 0, 0, 1, 1, 3, 4, 4, 4])
    assert m.profile["fallback_bins"] == []
    for b, h in enumerate((0.2, 0.3, 0.4, 0.5, 0.6)):
        assert as_set(m.hulls[b]) == as_set([[h, h], [-h, h], [-h, -h], [h, -h]])


def test_blend_weights_worked_example():
    m = build(binned_squares(), blend=0.5)  # h = 0.5 * 0.2 / 2 = 0.05
    w = m.bin_weights([-0.42, -0.5, 0.18, -0.36, 0.9])
    expected = np.zeros((5, 5))
    expected[0, [0, 1]] = [0.7, 0.3]  # lam = (-0.42 - (-0.45)) / 0.1
    expected[1, 0] = 1.0
    expected[2, [3, 4]] = [0.7, 0.3]  # lam = (0.18 - 0.15) / 0.1
    expected[3, [0, 1]] = [0.1, 0.9]
    expected[4, 4] = 1.0  # clipped to the top of the range, no edge there
    np.testing.assert_allclose(w, expected, atol=1e-12)


def test_full_blend_interpolates_linearly_between_bin_centres():
    m = build(binned_squares(), blend=1.0)
    centres = [-0.5, -0.3, -0.1, 0.1, 0.3]
    z = np.linspace(-0.5, 0.3, 41)
    expected = np.array([np.interp(z, centres, np.eye(5)[b]) for b in range(5)]).T
    np.testing.assert_allclose(m.bin_weights(z), expected, atol=1e-9)


def test_blended_output_is_weighted_sum_of_the_two_bin_maps():
    m = build(binned_squares(), blend=0.5, lookup="exact", twist="keep")
    uv = np.array([[0.25, 0.1], [-0.3, 0.35], [0.05, -0.5]])
    out = m(np.column_stack([uv, np.full(3, -0.42)]))
    np.testing.assert_allclose(out[:, :2], 0.7 * m.phi(0, uv) + 0.3 * m.phi(1, uv), rtol=1e-12)
    hard = build(binned_squares(), blend=0.0, lookup="exact")
    # z = -0.42 lies in bin 0 ([-0.6, -0.4)): the hard switch uses bin 0 alone.
    out = hard(np.column_stack([uv, np.full(3, -0.42)]))
    np.testing.assert_allclose(out[:, :2], hard.phi(0, uv))
    # The bins differ: half-sizes 0.2 and 0.3 stretch (0.15, 0) to 0.75 and 0.5.
    np.testing.assert_allclose(hard.phi(0, [[0.15, 0.0]]), [[0.75, 0.0]])
    np.testing.assert_allclose(hard.phi(1, [[0.15, 0.0]]), [[0.5, 0.0]])


def test_sparse_and_flat_bins_fall_back_to_pooled_hull():
    data = binned_squares()
    # Bin 2 keeps only 4 samples.
    sparse = np.vstack([data[(data[:, 2] != -0.1)], grid_square(0.4, n=2, z=-0.1)])
    flat = np.column_stack([np.linspace(-0.3, 0.3, 30), np.zeros(30), np.full(30, 0.1)])
    sparse = np.vstack([sparse[sparse[:, 2] != 0.1], flat])  # bin 3: 30 samples on a line
    m = build(sparse)
    assert m.profile["fallback_bins"] == [2, 3]
    for b in (2, 3):
        assert as_set(m.hulls[b]) == as_set(m.profile["hull"])
        np.testing.assert_array_equal(m.profile["bin_weights"][b], m.profile["hull_weights"])
    assert as_set(m.profile["hull"]) == as_set([[0.6, 0.6], [-0.6, 0.6], [-0.6, -0.6], [0.6, -0.6]])


# -------------------------------------------------------------- tables and lookups


def test_table_holds_phi_at_cell_centres():
    m = build(grid_square(), resolution=4, z_bins=1)  # centres -0.75, -0.25, 0.25, 0.75
    assert m.table.shape == (1, 4, 4, 2)
    np.testing.assert_allclose(m.table[0, 2, 1], [0.5, -0.5])  # (0.25, -0.25) doubled
    np.testing.assert_allclose(m.table[0, 3, 2], [1.0, 1.0 / 3.0])  # (0.75, 0.25) saturates
    np.testing.assert_allclose(m.table[0, 0, 0], [-1.0, -1.0])
    assert not m.table.flags.writeable


def test_nearest_lookup_returns_cell_value():
    m = build(binned_squares(), resolution=8, lookup="nearest")
    rng = np.random.default_rng(3)
    u = rng.uniform(-1, 1, (500, 3))
    out = m(u)
    ix = np.minimum(((u[:, 0] + 1) * 4).astype(int), 7)
    iy = np.minimum(((u[:, 1] + 1) * 4).astype(int), 7)
    np.testing.assert_array_equal(out[:, :2], m.table[m.bin_of(u[:, 2]), ix, iy])
    edge = m(np.array([[1.0, -1.0, 0.0]]))  # the top edge belongs to the last cell
    np.testing.assert_array_equal(edge[0, :2], m.table[m.bin_of(0.0)[()], 7, 0])


def test_nearest_lookup_is_exactly_neutral_at_origin():
    m = build(grid_square(), resolution=8, z_bins=1)
    assert np.all(m.table[0, 4, 4] != 0)  # the cell holding the origin is not itself neutral
    np.testing.assert_array_equal(m([0.0, 0.0, 0.0]), [0.0, 0.0, 0.0])


def test_bilinear_lookup_hits_centres_and_averages_midpoints():
    m = build(grid_square(), resolution=4, z_bins=1, lookup="bilinear", twist="keep")
    c = np.array([-0.75, -0.25, 0.25, 0.75])
    out = m(np.array([[c[3], c[1], 0.0], [0.5, c[2], 0.0], [0.0, 0.0, 0.0], [1.0, 1.0, 0.0]]))
    np.testing.assert_allclose(out[0, :2], m.table[0, 3, 1])
    np.testing.assert_allclose(out[1, :2], (m.table[0, 2, 2] + m.table[0, 3, 2]) / 2)
    np.testing.assert_array_equal(out[2, :2], 0.0)
    np.testing.assert_allclose(out[3, :2], m.table[0, 3, 3])  # clamped beyond the last centre


# --------------------------------------------------------------------------- twist


def test_twist_stretch_worked_example():
    data = grid_square(z=np.linspace(-0.5, 0.8, 121))  # stable z in [-0.5, 0.8]
    m = build(data, z_bins=1)
    assert m.profile["z_reach"] == pytest.approx((0.5, 0.8))
    z = np.array([0.4, -0.25, 0.9, -1.0, 0.0, 0.8, -0.5])
    out = m(np.column_stack([np.full(7, 0.1), np.zeros(7), z]))
    np.testing.assert_allclose(out[:, 2], [0.5, -0.5, 1.0, -1.0, 0.0, 1.0, -1.0])


def test_twist_floor_identity_keep_and_twist_deadzone():
    data = grid_square(z=np.linspace(0.0, 0.1, 121))  # no negative twist, tiny positive reach
    m = build(data, z_bins=1)
    assert (m.z_plus, m.z_minus) == pytest.approx((0.2, 1.0))  # floored at 1 / max_gain; identity
    np.testing.assert_allclose(m(np.array([[0, 0, 0.1], [0, 0, -0.3]]))[:, 2], [0.5, -0.3])
    keep = build(data, z_bins=1, twist="keep", twist_deadzone=0.1)
    out = keep(np.array([[0, 0, 0.55], [0, 0, -0.05], [0, 0, -1.0]]))
    np.testing.assert_allclose(out[:, 2], [0.5, 0.0, -1.0])


# --------------------------------------------------------------------------- apply


def test_non_finite_rows_map_to_neutral():
    m = build(binned_squares())
    u = np.array([[0.3, 0.2, 0.1], [np.nan, 0.2, 0.1], [0.1, np.inf, 0.0], [0.2, 0.2, -np.inf]])
    out = m(u)
    np.testing.assert_array_equal(out[1:], 0.0)
    np.testing.assert_array_equal(out[0], m(u[0]))


def test_inputs_outside_the_cube_are_clipped_first():
    m = build(binned_squares(), lookup="exact")
    np.testing.assert_array_equal(m([2.0, -3.0, 5.0]), m([1.0, -1.0, 1.0]))


def test_single_rows_and_batches_keep_their_shape():
    m = build(binned_squares())
    assert m([0.1, 0.2, 0.3]).shape == (3,)
    assert m(np.zeros((7, 3))).shape == (7, 3)
    with pytest.raises(ValueError):
        m(np.zeros((4, 2)))


def test_two_axis_map_has_one_bin_and_xy_output():
    data = grid_square()[:, :2]
    m = build(data, resolution=6, z_bins=5, lookup="exact")
    assert m.table.shape == (1, 6, 6, 2)
    assert m([0.1, 0.2]).shape == (2,)
    np.testing.assert_allclose(m(np.array([[0.1, 0.2], [0.9, 0.0]])), [[0.2, 0.4], [1.0, 0.0]])
    np.testing.assert_array_equal(m.profile["mean"][2], 0.0)
    with pytest.raises(ValueError):
        m([0.1, 0.2, 0.3])


# -------------------------------------------------------------------- bias profile


def test_profile_of_half_square_hand_worked():
    data = grid_square(n=26)  # grid step 0.04 over [-0.5, 0.5]^2
    prof = ref.bias_profile(data, omit_unstable=False)
    assert prof["coverage"] == pytest.approx(0.25)
    np.testing.assert_allclose(prof["centroid"], [0.0, 0.0], atol=1e-12)
    np.testing.assert_allclose(prof["reach"], 0.5, rtol=1e-12)  # both are max-norm balls
    np.testing.assert_allclose(prof["mean"], 0.0, atol=1e-12)
    # Population std of 26 evenly spaced values over [-0.5, 0.5]: 0.5 * sqrt((n + 1) / (3 (n - 1))).
    np.testing.assert_allclose(prof["std"][:2], 0.5 * math.sqrt(27 / 75))
    # Each corner has itself and its two axis neighbours (0.04 away) within 0.05, not the
    # diagonal one (0.057 away).
    np.testing.assert_array_equal(prof["hull_weights"], [3, 3, 3, 3])
    circle = ref.bias_profile(data, omit_unstable=False, gate="circle")
    assert circle["coverage"] == pytest.approx(1 / math.pi)
    assert circle["reach"][0] == pytest.approx(0.5)
    assert circle["reach"][45] == pytest.approx(0.5 * math.sqrt(2))


def test_speed_bound_of_steady_circle():
    t = np.arange(600) / 60.0
    xyz = np.column_stack([0.5 * np.cos(t), 0.5 * np.sin(t), np.zeros_like(t)])  # 1 rad/s
    prof = ref.bias_profile(xyz, t)
    assert prof["n_kept"] == 600
    assert prof["speed_bound"] == pytest.approx(2 * 0.5 * math.sin(1 / 120) * 60, rel=1e-12)


def test_too_few_usable_samples_raise_with_counts():
    with pytest.raises(ValueError, match="n_kept=2"):
        ref.build_map([[0.1, 0.2, 0.0], [0.3, -0.2, 0.0]])
    line = np.column_stack([np.linspace(-0.5, 0.5, 50), np.zeros(50), np.zeros(50)])
    with pytest.raises(ValueError, match="n_kept=50"):
        ref.build_map(line, omit_unstable=False)


def test_bad_input_raises_value_error():
    with pytest.raises(ValueError):
        ref.build_map(grid_square(), t=np.zeros(121))
    with pytest.raises(ValueError):
        ref.build_map(grid_square() * 2.5)
    with pytest.raises(ValueError):
        ref.build_map(grid_square(), gate="hexagon")


# ---------------------------------------------------------------------- properties


@functools.cache
def random_map(seed, gate, lookup):
    rng = np.random.default_rng(seed)
    xy = rng.uniform(-0.4, 0.6, (300, 2)) * rng.uniform(0.3, 1.0, 2)
    xyz = np.column_stack([xy, rng.uniform(-0.7, 0.5, 300)])
    return build(
        xyz, z_bins=3, min_bin_samples=50, resolution=16, gate=gate, lookup=lookup, blend=0.5
    )


@settings(max_examples=60, deadline=None)
@given(
    seed=st.integers(0, 3),
    gate=st.sampled_from(["square", "circle"]),
    angle=st.floats(0, 2 * math.pi),
    r=st.lists(st.floats(0, 1.5), min_size=2, max_size=8),
    z=st.floats(-1, 1),
)
def test_exact_phi_is_monotone_along_rays_and_stays_in_gate(seed, gate, angle, r, z):
    m = random_map(seed, gate, "exact")
    radii = np.sort(np.asarray(r))
    pts = radii[:, None] * np.array([math.cos(angle), math.sin(angle)])
    out = m(np.column_stack([pts, np.full(len(pts), z)]))
    mag = np.linalg.norm(out[:, :2], axis=1)
    assert np.all(np.diff(mag) >= -1e-12)
    bound = np.max(np.abs(out[:, :2]), axis=1) if gate == "square" else mag
    assert np.all(bound <= 1 + 1e-12) and np.all(np.abs(out[:, 2]) <= 1)


@settings(max_examples=40, deadline=None)
@given(
    seed=st.integers(0, 3),
    lookup=st.sampled_from(["nearest", "bilinear", "exact"]),
    u=st.lists(st.tuples(*[st.floats(-3, 3)] * 3), min_size=1, max_size=10),
)
def test_every_lookup_mode_stays_inside_the_cube(seed, lookup, u):
    out = random_map(seed, "square", lookup)(np.array(u))
    assert np.all(np.abs(out) <= 1.0)
