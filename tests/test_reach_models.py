"""The reach models ("hull", "robust_hull", "star"): the engine against the independent oracles
in `adr.reference`, the map's invariants under every model, what each model is for (a bay kept,
a stray sample ignored), and clear errors on degenerate data.
"""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.spatial import cKDTree

import adr
from adr import reference
from adr.remap import REACH_MODELS

ATOL = 1e-9
EXAMPLES = settings(max_examples=12, deadline=None)
RATE = 60.0


def bay_reach(a, depth=0.45, centre=135.0, width=14.0):
    """Reach radius at angle a (radians): about 0.8, with a Gaussian bay around `centre`°."""
    off = (np.degrees(a) - centre + 180.0) % 360.0 - 180.0
    return 0.8 + 0.06 * np.cos(a) - depth * np.exp(-0.5 * (off / width) ** 2)


def pushing_recording(seed, directions=16, seconds=48.0, noise=2e-3, two_axis=False):
    """(xyz, t): a person pushing out towards targets beyond reach at evenly spread directions,
    holding at the limit, and coming back to rest, with sensor noise."""
    rng = np.random.default_rng(seed)
    n = int(seconds * RATE)
    xyz = np.zeros((n, 3))
    pos = np.zeros(3)
    target = np.zeros(3)
    switch, k = 0, int(rng.integers(directions))
    for i in range(n):
        if i >= switch:
            if target[:2].any():
                target = np.zeros(3)
                switch = i + int(rng.uniform(0.3, 0.6) * RATE)
            else:
                a = 2 * np.pi * k / directions + rng.normal(0, 0.01)
                k = (k + int(rng.integers(1, directions))) % directions
                target = np.array([1.5 * np.cos(a), 1.5 * np.sin(a), rng.uniform(-0.5, 0.5)])
                switch = i + int(rng.uniform(1.0, 1.8) * RATE)
        pos += 0.12 * (target - pos)
        r = np.hypot(pos[0], pos[1])
        lim = bay_reach(np.arctan2(pos[1], pos[0]))
        if r > lim:
            pos[:2] *= lim / r
        pos[2] = np.clip(pos[2], -0.6, 0.6)
        xyz[i] = pos + rng.normal(0.0, noise, 3)
    xyz = np.clip(xyz, -1.0, 1.0)
    t = np.arange(n) / RATE
    return (xyz[:, :2].copy() if two_axis else xyz), t


def direction(deg):
    a = np.radians(deg)
    return np.array([[np.cos(a), np.sin(a)]])


def model_distance(reach, poly, d):
    """R(d) of a model's polygon, by the oracle's formula for that kind of polygon."""
    if reach == "star":
        return reference.star_ray_distance(poly, d)
    return reference.ray_distance(poly, d)


def same_polygon(reach, mine, theirs):
    mine, theirs = np.asarray(mine), np.asarray(theirs)
    assert mine.shape == theirs.shape
    if reach != "star":  # hull vertices may start anywhere; star vertex k sits at ray k
        mine, theirs = mine[np.lexsort(mine.T)], theirs[np.lexsort(theirs.T)]
    np.testing.assert_allclose(mine, theirs, rtol=0, atol=ATOL)


# ----------------------------------------------------------------- engine against the oracle


@pytest.mark.parametrize("reach", REACH_MODELS)
@pytest.mark.parametrize("seed", [1, 2])
def test_engine_builds_the_same_polygons_and_map_as_the_oracle(reach, seed):
    xyz, t = pushing_recording(seed, seconds=30.0)
    options = dict(reach=reach, resolution=48, lookup="exact", blend=0.3)
    remap = adr.build_map(xyz, t, **options)
    ref = reference.build_map(xyz, t, **options)
    p, q = remap.profile, ref.profile
    assert p.reach_model == q["reach_model"] == reach
    assert p.fallback_bins == tuple(q["fallback_bins"])
    same_polygon(reach, p.hull, q["hull"])
    for mine, theirs in zip(p.bin_hulls, q["bin_hulls"]):
        same_polygon(reach, mine, theirs)
    for mine, theirs in zip(p.bin_convex_hulls, q["bin_convex_hulls"]):
        same_polygon("hull", mine, theirs)
    for name in ("reach", "convex_reach", "coverage", "centroid"):
        np.testing.assert_allclose(getattr(p, name), q[name], rtol=0, atol=ATOL)
    for w, v in zip(p.bin_weights, q["bin_weights"]):
        assert sorted(w.tolist()) == sorted(np.asarray(v).tolist())
    np.testing.assert_allclose(remap.table, ref.table, rtol=0, atol=ATOL)
    u = np.random.default_rng(seed).uniform(-1.1, 1.1, (3000, 3))
    np.testing.assert_allclose(remap(u), ref(u), rtol=0, atol=ATOL)


def test_robust_hull_oracle_is_the_hull_of_the_supported_samples_by_a_kd_tree():
    xyz, t = pushing_recording(3, seconds=20.0, two_axis=True)
    xyz = np.vstack([xyz, [[0.0, -0.97]]])  # one stray sample far out
    t = np.append(t, t[-1] + 1 / RATE)
    p = adr.bias_profile(xyz, t, reach="robust_hull")
    kept = reference.omission(xyz, t)["kept"]
    xy = xyz[kept]
    count = cKDTree(xy).query_ball_point(xy, 0.05, return_length=True)
    expected = reference.convex_hull(xy[count >= 5])
    same_polygon("hull", p.hull, expected)
    assert (p.hull_weights[np.any(p.hull != 0.0, axis=1)] >= 5).all()


# ------------------------------------------------------------------- what each model is for


def test_star_keeps_the_bay_the_hull_bridges():
    xyz, t = pushing_recording(4)
    bay = direction(135.0)
    truth = bay_reach(np.radians(135.0))
    ratios = {}
    for reach in REACH_MODELS:
        p = adr.bias_profile(xyz, t, reach=reach)
        ratios[reach] = float(model_distance(reach, p.hull, bay)[0])
        np.testing.assert_allclose(p.convex_reach, adr.bias_profile(xyz, t).reach, atol=ATOL)
    assert ratios["hull"] > truth + 0.15  # the hull spans the bay
    assert abs(ratios["robust_hull"] - ratios["hull"]) < 0.05
    # The star dips into the bay; data every 22.5° and the smoothing keep it a little shallower.
    assert truth - 0.02 < ratios["star"] < truth + 0.07, ratios
    # Outside the bay the star follows the reach as the hull does.
    p = adr.bias_profile(xyz, t, reach="star")
    away = [0, 45, 90, 225, 270, 315]
    np.testing.assert_allclose(p.reach[away], p.convex_reach[away], atol=0.05)


@pytest.mark.parametrize("reach", ["robust_hull", "star"])
def test_one_stray_sample_does_not_set_the_reach(reach):
    xyz, t = pushing_recording(5, two_axis=True)
    # One spasm sample out along -y, well past the reach there, between two rest samples.
    i = int(np.flatnonzero(np.hypot(xyz[:, 0], xyz[:, 1]) < 0.02)[30])
    spiked = xyz.copy()
    spiked[i] = [0.0, -0.97]
    calm = adr.bias_profile(xyz, t, reach=reach, omit_unstable=False)
    stray = adr.bias_profile(spiked, t, reach=reach, omit_unstable=False)
    hull = adr.bias_profile(spiked, t, omit_unstable=False)
    down = 270
    assert hull.reach[down] > calm.convex_reach[down] + 0.1  # the stray sample sets the hull
    assert stray.reach[down] == pytest.approx(calm.reach[down], abs=0.01)


# ----------------------------------------------------------------- invariants, every model


def build(reach, seed, two_axis, **options):
    xyz, t = pushing_recording(seed, seconds=24.0, two_axis=two_axis)
    return adr.build_map(xyz, t, reach=reach, lookup="exact", resolution=16, **options)


reaches = st.sampled_from(REACH_MODELS)
seeds = st.integers(0, 10_000)
gains = st.sampled_from([None, 2.0, 5.0])


@EXAMPLES
@given(reach=reaches, seed=seeds, max_gain=gains, gate=st.sampled_from(["square", "circle"]))
def test_neutral_is_exact_and_output_stays_in_u(reach, seed, max_gain, gate):
    remap = build(reach, seed, False, max_gain=max_gain, gate=gate, deadzone=0.03)
    for lookup in ("exact", "nearest", "bilinear"):
        m = adr.build_map(
            *pushing_recording(seed, seconds=24.0), reach=reach, lookup=lookup, resolution=16
        )
        assert np.array_equal(m(np.zeros(3)), np.zeros(3))
    u = np.random.default_rng(seed).uniform(-1.2, 1.2, (4000, 3))
    out = remap(u)
    assert np.all(np.abs(out) <= 1.0)
    inside = np.hypot(u[:, 0], u[:, 1]) <= 0.03
    assert np.all(out[inside, :2] == 0.0)
    assert np.array_equal(remap(np.zeros(3)), np.zeros(3))


@EXAMPLES
@given(reach=reaches, seed=seeds, max_gain=gains, angle=st.floats(0, 2 * np.pi))
def test_exact_map_is_monotone_along_every_ray(reach, seed, max_gain, angle):
    remap = build(reach, seed, True, max_gain=max_gain)
    r = np.linspace(0.0, 1.0, 400)
    u = np.column_stack([r * np.cos(angle), r * np.sin(angle)])
    mag = np.hypot(*remap(u).T)
    assert np.all(np.diff(mag) >= -1e-12)


@EXAMPLES
@given(reach=reaches, seed=seeds, max_gain=gains)
def test_model_boundary_maps_onto_the_gate_where_the_cap_allows(reach, seed, max_gain):
    remap = build(reach, seed, True, max_gain=max_gain)
    poly = remap.profile.bin_hulls[0]
    a = np.linspace(0, 2 * np.pi, 721)[:-1]
    d = np.column_stack([np.cos(a), np.sin(a)])
    r_h = model_distance(reach, poly, d)
    r_u = 1.0 / np.max(np.abs(d), axis=1)
    free = r_h >= (r_u / max_gain if max_gain else 0.0) + 1e-6
    assert free.any()
    out = remap(d[free] * r_h[free, None])
    np.testing.assert_allclose(np.max(np.abs(out), axis=1), 1.0, atol=1e-9)
    # Past the boundary the output saturates on the gate.
    beyond = np.minimum(r_h[free] * 1.05, r_u[free])
    out = remap(d[free] * beyond[:, None])
    np.testing.assert_allclose(np.max(np.abs(out), axis=1), 1.0, atol=1e-9)


@pytest.mark.parametrize("reach", REACH_MODELS)
def test_a_star_or_robust_map_saves_and_loads_unchanged(reach, tmp_path):
    remap = build(reach, 7, False)
    remap.save(tmp_path / "m.npz")
    back = adr.RemapSet.load(tmp_path / "m.npz")
    assert back == remap and back.options["reach"] == reach
    u = np.random.default_rng(0).uniform(-1, 1, (2000, 3))
    np.testing.assert_array_equal(back(u), remap(u))


def test_a_profile_written_before_the_reach_models_reads_as_a_hull_profile():
    p = adr.bias_profile(*pushing_recording(8, seconds=12.0))
    old = {k: v for k, v in p.to_dict().items() if k not in ("reach_model", "convex_reach")}
    old.pop("convex_hull")
    old.pop("bin_convex_hulls")
    back = adr.BiasProfile.from_dict(old)
    assert back.reach_model == "hull"
    np.testing.assert_array_equal(back.convex_reach, p.reach)
    np.testing.assert_array_equal(back.convex_hull, p.hull)


# ------------------------------------------------------------------------- bad input


def test_an_unknown_reach_model_is_refused_by_name():
    xyz, t = pushing_recording(9, seconds=6.0)
    with pytest.raises(ValueError, match=r"reach must be .*robust_hull.*star.*'blob'|\"blob\""):
        adr.build_map(xyz, t, reach="blob")
    with pytest.raises(ValueError, match="reach"):
        adr.bias_profile(xyz, t, reach=3)


@pytest.mark.parametrize("reach", REACH_MODELS)
@pytest.mark.parametrize(
    "xy",
    [
        np.zeros((50, 2)),  # never left neutral
        np.column_stack([np.linspace(-0.5, 0.5, 80), np.zeros(80)]),  # one line
        np.full((40, 2), 0.3),  # one spot
        np.array([[0.1, 0.0], [0.0, 0.1]]),  # two samples
    ],
)
def test_degenerate_data_gives_a_clear_error_for_every_model(reach, xy):
    with pytest.raises(ValueError, match="too few usable samples"):
        adr.build_map(xy, reach=reach)


def test_data_too_sparse_for_the_model_names_the_model():
    # 40 scattered samples: a hull spans them, but none has 4 others within 0.05 and no star
    # ray has enough observations beyond the rest radius.
    rng = np.random.default_rng(0)
    a = rng.uniform(0, 2 * np.pi, 40)
    xy = 0.6 * np.column_stack([np.cos(a), np.sin(a)])
    adr.build_map(xy, omit_unstable=False)
    with pytest.raises(ValueError, match="robust_hull reach model"):
        adr.build_map(xy, reach="robust_hull", omit_unstable=False)
    xy_rest = 0.04 * np.column_stack([np.cos(a), np.sin(a)])
    with pytest.raises(ValueError, match="star reach model"):
        adr.build_map(xy_rest, reach="star", omit_unstable=False)


# ------------------------------------------------------------------------- command line


def test_adr_build_reach_flag_builds_and_records_the_model(tmp_path, monkeypatch, capsys):
    from adr.cli import main

    monkeypatch.chdir(tmp_path)
    assert main(["build", "-o", "out", "--reach", "star", "--resolution", "20"]) == 0
    out = capsys.readouterr().out
    assert "reach model     star" in out
    remap = adr.RemapSet.load(tmp_path / "out" / "map.npz")
    assert remap.options["reach"] == "star" and remap.profile.reach_model == "star"
    with pytest.raises(SystemExit):
        main(["build", "--reach", "blob"])
    assert "invalid choice: 'blob'" in capsys.readouterr().err


def test_adr_task_reach_flag_reaches_the_map_build(tmp_path):
    from adr.task.cli import main

    args = ["--participant", "P01", "--out", str(tmp_path), "--input", "scripted"]
    args += ["--headless", "--phase", "baseline", "--reach", "robust_hull"]
    args += ["--map-option", "resolution=20", "--training-targets", "1", "--targets", "3"]
    assert main(args) == 0
    remap = adr.RemapSet.load(tmp_path / "map.npz")
    assert remap.options["reach"] == "robust_hull"
    assert remap.profile.reach_model == "robust_hull"


def test_adr_simulate_reach_flag_goes_to_every_participants_map(tmp_path):
    import argparse

    from adr.sim.cli import _options, add_commands

    parser = argparse.ArgumentParser()
    add_commands(parser.add_subparsers(dest="command"))
    args = parser.parse_args(
        ["simulate", "--participants", "full", "--out", "x", "--reach", "star"]
    )
    assert _options(args) == {"map_options": {"reach": "star"}}
    args = parser.parse_args(["simulate", "--participants", "full", "--out", "x"])
    assert "map_options" not in _options(args)


# ------------------------------------------------------------------ shown to the clinician


def test_live_view_shows_the_model_and_the_convex_hull_beside_it():
    from adr.live import Layout, view_model

    layout = Layout.fit(1100, 700)
    xyz, t = pushing_recording(10, seconds=24.0)
    for reach in REACH_MODELS:
        remap = adr.build_map(xyz, t, reach=reach, resolution=16)
        r = adr.Remapper(remap)
        r.step(np.array([0.0, 0.0, 0.0]), 0.0)
        vm = view_model(r.state, remap, layout)
        assert any(f"{reach} model" in line.text for line in vm.status)
        b = vm.bin if vm.bin is not None else None
        shown = remap.profile.bin_hulls[b] if b is not None else remap.profile.hull
        np.testing.assert_allclose(vm.hull, layout.to_pixel(shown))
        if reach == "hull":
            assert vm.convex_hull is None
        else:
            convex = (
                remap.profile.bin_convex_hulls[b] if b is not None else remap.profile.convex_hull
            )
            np.testing.assert_allclose(vm.convex_hull, layout.to_pixel(convex))


def test_figures_name_the_model_and_draw_the_convex_hull(tmp_path):
    from adr.analysis import figures
    from adr.task.figure import save_reach_figure

    xyz, t = pushing_recording(11, seconds=24.0)
    star = adr.build_map(xyz, t, reach="star", resolution=16)
    hull = adr.build_map(xyz, t, resolution=16)
    fig = figures.reach_hulls_figure(star, xyz, "P")
    assert "star reach" in fig._suptitle.get_text()
    dotted = [p for ax in fig.axes for p in ax.patches if p.get_linestyle() == ":"]
    assert len(dotted) == len(star.profile.bin_hulls)
    assert not [
        p
        for ax in figures.reach_hulls_figure(hull, xyz, "P").axes
        for p in ax.patches
        if p.get_linestyle() == ":"
    ]
    polar = figures.reach_profile_figure(star.profile, "P")
    labels = [line.get_label() for line in polar.axes[0].get_lines()]
    assert "reach (star)" in labels and "convex hull" in labels
    save_reach_figure(star.profile, tmp_path / "reach.png")
    assert (tmp_path / "reach.png").stat().st_size > 1000
