"""The Rust engine against the NumPy oracle `adr.reference`, Qhull and the lookup definitions.

The engine and the reference follow the same written definitions, so on any data and options
their maps agree to rounding (1e-9): tables, outputs, bins, twist limits and hulls.
"""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.spatial import ConvexHull

import adr
from adr import reference
from conftest import center_out_recording, lattice, map_options, probe_inputs, random_cloud, seeds

ATOL = 1e-9


# ------------------------------------------------------------------------------- helpers


def vertex_set(points):
    return {tuple(p) for p in np.asarray(points, dtype=float).reshape(-1, 2)}


def build_both(xyz, t=None, **options):
    return adr.build_map(xyz, t, **options), reference.build_map(xyz, t, **options)


def assert_same_map(remap, ref, probe_seed=0):
    """Tables, outputs, bins, twist limits and per-bin hulls agree."""
    assert remap.table.shape == ref.table.shape
    np.testing.assert_allclose(remap.table, ref.table, rtol=0, atol=ATOL)
    u = probe_inputs(probe_seed, columns=ref.n_axes)
    np.testing.assert_allclose(remap(u), ref(u), rtol=0, atol=ATOL)
    np.testing.assert_allclose(remap.bin_edges, ref.bin_edges, rtol=0, atol=ATOL)
    z_minus, z_plus = remap.twist_limits
    assert z_minus == pytest.approx(ref.z_minus, abs=ATOL)
    assert z_plus == pytest.approx(ref.z_plus, abs=ATOL)
    assert len(remap.profile.bin_hulls) == len(ref.hulls)
    for mine, theirs in zip(remap.profile.bin_hulls, ref.hulls):
        assert vertex_set(mine) == vertex_set(theirs)
    if ref.n_axes == 3:  # the bin the engine picks for a raw twist (what adr live shows)
        e = np.asarray(ref.bin_edges)
        z = np.concatenate([u[:, 2], e, [-1.0, 1.0], (e[:-1] + e[1:]) / 2])
        z = z[np.isfinite(z)]
        assert [remap.bin_of(v) for v in z] == np.atleast_1d(ref.bin_of(z)).tolist()


def qhull_vertices(xy):
    """Qhull's hull of the points plus the origin, counter-clockwise."""
    pts = np.unique(np.vstack([np.asarray(xy, dtype=float)[:, :2], [[0.0, 0.0]]]), axis=0)
    return pts[ConvexHull(pts).vertices]


def is_cyclic_rotation(a, b):
    """True when the vertex sequences a and b are the same cycle (same start or not)."""
    a, b = [tuple(p) for p in np.asarray(a)], [tuple(p) for p in np.asarray(b)]
    if len(a) != len(b) or not a:
        return len(a) == len(b)
    if a[0] not in b:
        return False
    k = b.index(a[0])
    return a == b[k:] + b[:k]


def bin_index(z, edges):
    """The twist bin of raw z by the definition: equal-width bins over [edges[0], edges[-1]]."""
    lo, hi, n = edges[0], edges[-1], len(edges) - 1
    w = (hi - lo) / n
    if w == 0:
        return np.zeros(np.shape(z), dtype=np.int64)
    return np.clip(np.floor((np.clip(z, lo, hi) - lo) / w), 0, n - 1).astype(np.int64)


def bin_centre(remap, b):
    e = remap.bin_edges
    return 0.5 * (e[b] + e[b + 1])


# ------------------------------------------------- the whole map, engine against reference

NAMED_OPTIONS = {
    "defaults": dict(),
    "paper_full_stretch": dict(max_gain=None, resolution=64),
    "circle_curve": dict(
        gate="circle", deadzone=0.06, anti_deadzone=0.15, gamma=1.8, resolution=48
    ),
    "bilinear_blend": dict(lookup="bilinear", blend=0.5, resolution=40),
    "exact_full_blend_keep": dict(
        lookup="exact", blend=1.0, twist="keep", twist_deadzone=0.05, resolution=24
    ),
    "one_bin": dict(z_bins=1, resolution=32, max_gain=2.0),
    "many_bins": dict(z_bins=9, resolution=20, lookup="bilinear", blend=0.3),
    "strict_omission": dict(f_omit=2.0, turn_deg=20.0, window=10, f_rate=30.0, resolution=24),
}


@pytest.mark.parametrize("seed", [1, 2, 3])
@pytest.mark.parametrize("name", sorted(NAMED_OPTIONS))
def test_map_matches_reference_on_recordings(seed, name):
    options = NAMED_OPTIONS[name]
    xyz, t = center_out_recording(seed, 40.0)
    remap, ref = build_both(xyz, t, **options)
    assert_same_map(remap, ref, probe_seed=seed)


@settings(max_examples=30, deadline=None)
@given(seed=seeds, options=map_options, jitter=st.sampled_from([0.0, 0.6]))
def test_map_matches_reference_on_recordings_with_any_options(seed, options, jitter):
    xyz, t = center_out_recording(seed, 30.0, jitter=jitter)
    remap, ref = build_both(xyz, t, **options)
    assert_same_map(remap, ref, probe_seed=seed)


@settings(max_examples=40, deadline=None)
@given(seed=seeds, options=map_options, min_bin_samples=st.integers(1, 400))
def test_map_matches_reference_on_random_clouds(seed, options, min_bin_samples):
    xyz = random_cloud(seed)
    remap, ref = build_both(xyz, omit_unstable=False, min_bin_samples=min_bin_samples, **options)
    assert_same_map(remap, ref, probe_seed=seed)


def test_recording_without_timestamps_matches_reference():
    xyz, _ = center_out_recording(4, 30.0)
    remap, ref = build_both(xyz, None, sample_rate=50.0, resolution=32)
    assert_same_map(remap, ref)


@pytest.mark.parametrize(
    "keep",
    [
        lambda x, y: (np.abs(x) <= 0.5) & (np.abs(y) <= 0.3),  # box around the origin
        lambda x, y: np.abs(x) + np.abs(y) <= 0.6,  # diamond: diagonal rows of collinear points
        lambda x, y: np.hypot(x, y) <= 0.55,  # disc
        lambda x, y: (x >= 0.1) & (x <= 0.7) & (y >= -0.2) & (y <= 0.5),  # origin outside
        lambda x, y: (np.abs(y) <= 0.4) & (np.abs(x + 0.5 * y) <= 0.5),  # slanted sides
    ],
    ids=["box", "diamond", "disc", "off_origin_box", "parallelogram"],
)
@pytest.mark.parametrize("spacing", [0.1, 0.037])
def test_map_matches_reference_on_lattice_data(keep, spacing):
    xyz = lattice(spacing, keep)
    remap, ref = build_both(
        xyz, omit_unstable=False, z_bins=1, min_bin_samples=1, resolution=33, lookup="exact"
    )
    assert_same_map(remap, ref)


@pytest.mark.parametrize("lookup", ["nearest", "bilinear", "exact"])
def test_map_matches_reference_on_cell_boundaries_and_bin_edges(lookup):
    xyz, t = center_out_recording(5, 40.0)
    m = 16
    remap, ref = build_both(xyz, t, resolution=m, lookup=lookup, blend=0.4, z_bins=4)
    edges = ref.bin_edges
    w = edges[1] - edges[0]
    h = 0.4 * w / 2
    # Every cell boundary and centre on each axis, and twist on edges and blend-zone limits.
    g = -1.0 + np.arange(2 * m + 1) / m
    zs = np.concatenate([edges, edges[1:-1] - h, edges[1:-1] + h, [-1.0, 1.0, 0.0]])
    gx, gy, gz = np.meshgrid(g, g, zs, indexing="ij")
    u = np.column_stack([gx.ravel(), gy.ravel(), gz.ravel()])
    np.testing.assert_allclose(remap(u), ref(u), rtol=0, atol=ATOL)


def test_two_axis_map_matches_reference():
    xyz, t = center_out_recording(6, 40.0, two_axis=True)
    remap, ref = build_both(xyz, t, resolution=40, lookup="bilinear")
    assert remap.table.shape == (1, 40, 40, 2)
    assert_same_map(remap, ref)


def test_sparse_bins_fall_back_like_the_reference():
    # Most twist near 0, a few samples far out: the outer bins are sparse.
    xyz = np.array(random_cloud(11, 1200))
    xyz[:, 2] = 0.05 * np.tanh(xyz[:, 2] * 3)
    xyz[:5, 2] = [0.9, 0.85, -0.9, -0.8, 0.7]
    remap, ref = build_both(xyz, omit_unstable=False, z_bins=7, resolution=24)
    assert list(remap.profile.fallback_bins) == ref.profile["fallback_bins"]
    assert len(remap.profile.fallback_bins) >= 2
    assert_same_map(remap, ref)


def test_constant_twist_data_matches_reference():
    xyz = np.array(random_cloud(12, 800))
    xyz[:, 2] = 0.25
    remap, ref = build_both(xyz, omit_unstable=False, resolution=24, blend=0.5)
    assert_same_map(remap, ref)


@pytest.mark.parametrize("side", [1.0, -1.0])
def test_one_sided_twist_matches_reference(side):
    xyz = np.array(random_cloud(13, 800, z_range=(0.1, 0.6)))
    xyz[:, 2] *= side
    remap, ref = build_both(xyz, omit_unstable=False, resolution=24)
    assert_same_map(remap, ref)


@pytest.mark.parametrize("max_gain", [None, 1.0, 3.0])
def test_cloud_away_from_origin_matches_reference(max_gain):
    # The origin is a hull vertex; along directions away from the data R_H is 0.
    xyz = random_cloud(14, 1000, centre=(0.55, 0.35))
    remap, ref = build_both(
        xyz, omit_unstable=False, max_gain=max_gain, lookup="exact", resolution=24, deadzone=0.02
    )
    assert_same_map(remap, ref)


def test_thin_sliver_of_data_matches_reference():
    rng = np.random.default_rng(15)
    s = rng.uniform(-0.8, 0.8, 600)
    xyz = np.column_stack([s, 0.3 * s + rng.uniform(-2e-3, 2e-3, 600), rng.uniform(-0.2, 0.2, 600)])
    remap, ref = build_both(
        xyz, omit_unstable=False, lookup="exact", resolution=24, z_bins=2, max_gain=None
    )
    assert_same_map(remap, ref)


def test_many_sided_hull_matches_reference():
    # 2000 points on an ellipse: hulls with hundreds of edges.
    a = np.linspace(0, 2 * np.pi, 2000, endpoint=False)
    xyz = np.column_stack([0.1 + 0.6 * np.cos(a), -0.05 + 0.4 * np.sin(a), np.sin(7 * a) * 0.5])
    remap, ref = build_both(xyz, omit_unstable=False, lookup="exact", resolution=64, z_bins=3)
    assert len(remap.profile.hull) > 500
    assert_same_map(remap, ref)


@pytest.mark.parametrize("lookup", ["nearest", "exact"])
def test_tiny_nonzero_input_is_mapped_like_any_other_input(lookup):
    # |u| = 1.4e-300 is not 0, so the definition maps it: to its table cell (nearest), or to
    # anti_deadzone * R_U along its direction (exact). Only u = 0 is neutral by definition.
    xyz = random_cloud(0)
    remap, ref = build_both(
        xyz, omit_unstable=False, resolution=16, lookup=lookup, anti_deadzone=0.2
    )
    u = np.array([[1e-300, 1e-300, 0.0], [1e-170, 0.0, 0.0], [0.0, -1e-200, 0.0]])
    np.testing.assert_allclose(remap(u), ref(u), rtol=0, atol=ATOL)


# --------------------------------------------------------------------- hull against Qhull


@pytest.mark.parametrize("seed", range(4))
def test_pooled_hull_is_qhull_of_kept_samples_and_origin(seed):
    xyz = random_cloud(seed, 1000)
    profile = adr.bias_profile(xyz, omit_unstable=False)
    assert is_cyclic_rotation(profile.hull, qhull_vertices(xyz))


@pytest.mark.parametrize("seed", range(3))
def test_bin_hulls_are_qhull_of_each_bins_samples_and_origin(seed):
    xyz = random_cloud(20 + seed, 2000)
    profile = adr.bias_profile(xyz, omit_unstable=False, z_bins=4)
    assert not profile.fallback_bins
    b_of = bin_index(xyz[:, 2], profile.bin_edges)
    for b, hull in enumerate(profile.bin_hulls):
        assert is_cyclic_rotation(hull, qhull_vertices(xyz[b_of == b]))


def test_hull_of_a_recording_is_qhull_of_its_samples():
    xyz, t = center_out_recording(7, 40.0)
    profile = adr.bias_profile(xyz, t, omit_unstable=False)
    assert is_cyclic_rotation(profile.hull, qhull_vertices(xyz))


@pytest.mark.parametrize(
    "keep",
    [
        (lambda x, y: (np.abs(x) <= 0.5) & (np.abs(y) <= 0.3), 4),
        (lambda x, y: np.abs(x) + np.abs(y) <= 0.6 + 1e-9, 4),
        (lambda x, y: (x >= 0.1) & (x <= 0.7) & (y >= -0.2) & (y <= 0.5), 5),  # and the origin
    ],
    ids=["box", "diamond", "off_origin_box"],
)
@pytest.mark.parametrize("spacing", [0.1, 0.05, 0.03])
def test_hull_of_lattice_has_qhull_vertices_without_collinear_points(keep, spacing):
    keep, corners = keep
    xyz = lattice(spacing, keep)
    profile = adr.bias_profile(xyz, omit_unstable=False, z_bins=1)
    assert vertex_set(profile.hull) == vertex_set(qhull_vertices(xyz))
    # Only the corners: none of the lattice points along the straight sides.
    assert len(profile.hull) == corners


def test_hull_of_points_in_a_half_plane_has_the_origin_as_vertex():
    xyz = random_cloud(30, 500, centre=(0.5, 0.0))
    xyz = xyz[xyz[:, 0] > 0.05]
    profile = adr.bias_profile(xyz, omit_unstable=False, z_bins=1)
    assert (0.0, 0.0) in vertex_set(profile.hull)
    assert is_cyclic_rotation(profile.hull, qhull_vertices(xyz))


@st.composite
def hull_inputs(draw):
    """Point sets that stress a hull: free points, points snapped to a coarse lattice (collinear
    runs and exact repeats), copies of earlier points, and sometimes all on one line."""
    n = draw(st.integers(3, 2500))
    rng = np.random.default_rng(draw(seeds))
    scale = draw(st.sampled_from([1e-3, 0.05, 0.6, 1.0]))
    xy = rng.uniform(-scale, scale, (n, 2)) + rng.uniform(-0.3, 0.3, 2) * (scale < 1.0)
    snap = draw(st.sampled_from([0.0, 1 / 8, 1 / 32]))
    if snap:
        xy = np.round(xy / snap) * snap
    repeats = draw(st.integers(0, n // 2))
    xy = np.vstack([xy, xy[rng.integers(0, n, repeats)]])
    if draw(st.booleans()) and n < 50:
        xy[:, 1] = 0.5 * xy[:, 0]  # all collinear with the origin
    xy = np.clip(xy, -1.0, 1.0)
    return np.column_stack([xy, np.zeros(len(xy))])


@settings(max_examples=150, deadline=None)
@given(xyz=hull_inputs())
def test_hull_has_qhull_vertices_on_any_point_set(xyz):
    pts = np.unique(np.vstack([xyz[:, :2], [[0.0, 0.0]]]), axis=0)
    try:
        qhull = ConvexHull(pts)
    except Exception:  # Qhull refuses flat input: so must the build, with the reason
        qhull = None
    if qhull is None or qhull.volume < 1e-6:
        with pytest.raises(ValueError, match="area"):
            adr.bias_profile(xyz, omit_unstable=False, z_bins=1)
        return
    profile = adr.bias_profile(xyz, omit_unstable=False, z_bins=1)
    assert vertex_set(profile.hull) == vertex_set(pts[qhull.vertices])
    assert is_cyclic_rotation(profile.hull, pts[qhull.vertices])


# ------------------------------------------------------------------------------- lookups


def cell_of(v, m):
    """The table cell that holds each coordinate by the definition (edges clipped)."""
    return np.clip(np.floor((np.asarray(v) + 1.0) / 2.0 * m), 0, m - 1).astype(np.int64)


@pytest.mark.parametrize("m", [7, 32])
def test_nearest_lookup_returns_the_value_of_the_cell_that_holds_the_input(m):
    xyz, t = center_out_recording(8, 40.0)
    remap = adr.build_map(xyz, t, resolution=m, lookup="nearest")
    u = probe_inputs(3)
    u = u[np.all(np.isfinite(u), axis=1)]
    c = np.clip(u, -1.0, 1.0)
    b = bin_index(c[:, 2], remap.bin_edges)
    expected = remap.table[b, cell_of(c[:, 0], m), cell_of(c[:, 1], m)]
    expected[np.hypot(c[:, 0], c[:, 1]) == 0] = 0.0
    np.testing.assert_array_equal(remap(u)[:, :2], expected)


def test_nearest_lookup_is_constant_inside_a_cell():
    xyz, t = center_out_recording(8, 40.0)
    m = 10
    remap = adr.build_map(xyz, t, resolution=m, lookup="nearest", z_bins=1)
    rng = np.random.default_rng(4)
    for ix, iy in [(7, 2), (0, 9), (5, 5)]:
        lo_x, lo_y = -1 + ix * 2 / m, -1 + iy * 2 / m
        pts = np.column_stack(
            [
                lo_x + rng.uniform(0.01, 0.99, 50) * 2 / m,
                lo_y + rng.uniform(0.01, 0.99, 50) * 2 / m,
                np.zeros(50),
            ]
        )
        out = remap(pts)[:, :2]
        np.testing.assert_array_equal(out, np.broadcast_to(remap.table[0, ix, iy], out.shape))


def test_bilinear_lookup_equals_the_table_at_cell_centres():
    xyz, t = center_out_recording(9, 40.0)
    m = 12
    remap = adr.build_map(xyz, t, resolution=m, lookup="bilinear", z_bins=1)
    c = -1.0 + (np.arange(m) + 0.5) * 2.0 / m
    gx, gy = np.meshgrid(c, c, indexing="ij")
    u = np.column_stack([gx.ravel(), gy.ravel(), np.zeros(m * m)])
    np.testing.assert_allclose(remap(u)[:, :2], remap.table[0].reshape(-1, 2), rtol=0, atol=1e-12)


@pytest.mark.parametrize("m", [6, 25])
def test_bilinear_lookup_is_continuous_across_cell_boundaries(m):
    xyz, t = center_out_recording(9, 40.0)
    remap = adr.build_map(xyz, t, resolution=m, lookup="bilinear", z_bins=1, max_gain=3.0)
    # Paths crossing every cell boundary, away from neutral (where output snaps to exactly 0).
    eps = 1e-9
    boundary = -1.0 + np.arange(1, m) * 2.0 / m
    other = np.linspace(-0.95, 0.95, 7)
    bx, oy = np.meshgrid(boundary, other, indexing="ij")
    bx, oy = bx.ravel(), oy.ravel()
    away = np.hypot(bx, oy) > 4.0 / m
    bx, oy = bx[away], oy[away]
    zero = np.zeros_like(bx)
    for side in (0, 1):  # crossing x boundaries, then y boundaries
        left = np.column_stack([bx - eps, oy, zero])
        right = np.column_stack([bx + eps, oy, zero])
        if side:
            left, right = left[:, [1, 0, 2]], right[:, [1, 0, 2]]
        jump = np.abs(remap(left) - remap(right)).max()
        # The map's slope is at most ~max_gain * m per unit across a cell: 2 eps * that is tiny.
        assert jump < 1e-6


def test_nearest_lookup_steps_at_cell_boundaries():
    # The contrast the bilinear lookup removes: the paper's table jumps between cells.
    xyz, t = center_out_recording(9, 40.0)
    m = 6
    remap = adr.build_map(xyz, t, resolution=m, lookup="nearest", z_bins=1)
    b = -1.0 + 4 * 2.0 / m  # boundary between cells 3 and 4 along x
    left, right = remap([b - 1e-9, 0.3, 0.0]), remap([b + 1e-9, 0.3, 0.0])
    np.testing.assert_array_equal(left[:2], remap.table[0, 3, cell_of(0.3, m)])
    np.testing.assert_array_equal(right[:2], remap.table[0, 4, cell_of(0.3, m)])
    assert np.abs(left - right).max() > 1e-3


@settings(max_examples=25, deadline=None)
@given(seed=seeds, m=st.integers(2, 30))
def test_bilinear_lookup_stays_between_its_four_surrounding_table_values(seed, m):
    xyz = random_cloud(seed)
    remap = adr.build_map(xyz, omit_unstable=False, resolution=m, lookup="bilinear", z_bins=1)
    u = np.random.default_rng(seed).uniform(-1, 1, (500, 3))
    p = (u[:, :2] + 1.0) / 2.0 * m - 0.5
    i0 = np.clip(np.floor(p), 0, m - 2).astype(np.int64)
    corners = np.stack([remap.table[0, i0[:, 0] + a, i0[:, 1] + b] for a in (0, 1) for b in (0, 1)])
    out = remap(u)[:, :2]
    assert np.all(out >= corners.min(axis=0) - 1e-12)
    assert np.all(out <= corners.max(axis=0) + 1e-12)


def test_table_holds_exact_phi_at_cell_centres():
    xyz, t = center_out_recording(10, 40.0)
    m = 20
    table_map = adr.build_map(xyz, t, resolution=m, z_bins=3)
    exact_map = adr.build_map(xyz, t, resolution=m, z_bins=3, lookup="exact")
    c = -1.0 + (np.arange(m) + 0.5) * 2.0 / m
    gx, gy = np.meshgrid(c, c, indexing="ij")
    for b in range(3):
        z = np.full(m * m, bin_centre(exact_map, b))
        out = exact_map(np.column_stack([gx.ravel(), gy.ravel(), z]))[:, :2]
        np.testing.assert_allclose(table_map.table[b].reshape(-1, 2), out, rtol=0, atol=1e-12)


# ---------------------------------------------------------------------- bins and blending


def test_hard_switch_uses_each_bins_own_map_on_either_side_of_an_edge():
    xyz, t = center_out_recording(11, 40.0)
    remap, ref = build_both(xyz, t, lookup="exact", z_bins=3, blend=0.0, resolution=8)
    e = remap.bin_edges[1]
    uv = np.array([[0.3, 0.2], [-0.4, 0.1], [0.05, -0.6]])
    below = remap(np.column_stack([uv, np.full(3, e - 1e-9)]))[:, :2]
    above = remap(np.column_stack([uv, np.full(3, e + 1e-9)]))[:, :2]
    np.testing.assert_allclose(below, ref.phi(0, uv), rtol=0, atol=ATOL)
    np.testing.assert_allclose(above, ref.phi(1, uv), rtol=0, atol=ATOL)


@pytest.mark.parametrize("blend", [0.3, 1.0])
def test_blend_makes_the_output_continuous_in_twist(blend):
    xyz, t = center_out_recording(11, 40.0)
    remap = adr.build_map(xyz, t, lookup="exact", z_bins=3, blend=blend, resolution=8)
    lo, hi = remap.bin_edges[0], remap.bin_edges[-1]
    z = np.linspace(lo, hi, 20001)
    dz = z[1] - z[0]
    for uv in ([0.3, 0.2], [-0.4, 0.1], [0.05, -0.6]):
        out = remap(np.column_stack([np.tile(uv, (len(z), 1)), z]))[:, :2]
        step = np.abs(np.diff(out, axis=0)).max()
        # Across a blend zone of width blend * w the output moves at most |phi_a - phi_b| <= 2.
        assert step <= 2 * dz / (blend * (hi - lo) / 3) + 1e-9


def test_full_blend_interpolates_linearly_between_bin_centres():
    xyz, t = center_out_recording(11, 40.0)
    remap, ref = build_both(xyz, t, lookup="exact", z_bins=3, blend=1.0, resolution=8)
    uv = np.array([[0.3, 0.2], [-0.4, 0.1]])
    c0, c1 = bin_centre(remap, 0), bin_centre(remap, 1)
    for lam in (0.0, 0.25, 0.5, 0.9):
        z = np.full(2, c0 + lam * (c1 - c0))
        out = remap(np.column_stack([uv, z]))[:, :2]
        expected = (1 - lam) * ref.phi(0, uv) + lam * ref.phi(1, uv)
        np.testing.assert_allclose(out, expected, rtol=0, atol=1e-9)


def test_engine_gate_radius_matches_the_reference():
    angles = np.linspace(-np.pi, np.pi, 721)
    d = np.column_stack([np.cos(angles), np.sin(angles)])
    for gate in ("square", "circle"):
        np.testing.assert_allclose(
            adr._core.gate_radius(angles, gate), reference.gate_radius(d, gate), rtol=1e-12
        )
    with pytest.raises(ValueError, match="gate"):
        adr._core.gate_radius(angles, "hexagon")
