"""Profile warnings: omission that drops most samples, fallback bins, a hull set by the task."""

import math

import numpy as np
import pytest

import adr
from adr.checks import profile_warnings, suggest_f_omit, task_bounded_share


def _wander(n=6000, radius=0.5, square=None, seed=0, tremor_hz=None):
    """A stick wandering over a disc of ``radius`` (or a square of half-side ``square``)."""
    rng = np.random.default_rng(seed)
    t = np.arange(n) / 60.0
    if square is not None:  # a slow raster over the square, edge to edge
        u = np.linspace(0, 1, n)
        xy = np.column_stack(
            [square * np.sin(2 * np.pi * 7 * u), square * (2 * np.abs((11 * u) % 2 - 1) - 1)]
        )
    else:
        a = 0.8 * t + 0.5 * np.sin(0.37 * t) + rng.uniform(0, 1)
        r = radius * (0.5 + 0.5 * np.abs(np.sin(0.3 * t)))
        xy = np.column_stack([r * np.cos(a), r * np.sin(a)])
    z = 0.5 * np.sin(0.2 * t)
    xyz = np.column_stack([xy, z])
    if tremor_hz is not None:
        w = 0.05 * np.sin(2 * np.pi * tremor_hz * t)
        xyz[:, 0] += w
        xyz[:, 1] -= w
    return np.clip(xyz, -1, 1), t


def test_hull_radius_of_the_unit_square_hand_worked():
    from adr.checks import _radius

    sq = np.array([[1.0, -1.0], [1.0, 1.0], [-1.0, 1.0], [-1.0, -1.0]])
    d = np.array([[1.0, 0.0], [math.sqrt(0.5), math.sqrt(0.5)], [0.0, -1.0]])
    np.testing.assert_allclose(_radius(sq, d), [1.0, math.sqrt(2.0), 1.0])


def test_a_hull_that_is_the_targets_square_is_flagged_and_a_round_one_is_not():
    square = np.array([[0.86, -0.86], [0.86, 0.86], [-0.86, 0.86], [-0.86, -0.86]])
    assert task_bounded_share(square, 0.8, 0.08) == 1.0
    theta = np.linspace(0, 2 * np.pi, 64, endpoint=False)
    disc = 0.85 * np.column_stack([np.cos(theta), np.sin(theta)])
    assert task_bounded_share(disc, 0.8, 0.08) < 0.9  # corners not reached: the person's limit
    assert task_bounded_share(square * 1.16, 0.8, 0.08) == 0.0  # reached past the targets


def test_profile_of_the_targets_square_warns_in_task_context_only():
    xyz, t = _wander(square=0.84)
    prof = adr.bias_profile(xyz, t, z_bins=1, omit_unstable=False)
    assert not any("square" in w for w in prof.warnings())
    w = prof.warnings(target_range=0.8, position_tol=0.08)
    assert any("is the square the task's targets span" in x for x in w)
    assert not any(
        "square" in x for x in adr.bias_profile(*_wander(), z_bins=1).warnings(target_range=0.8)
    )


def test_omission_dropping_most_samples_warns_with_counts_and_a_threshold():
    xyz, t = _wander(tremor_hz=5.0)  # a 5 Hz tremor reads far above 8 Hz
    prof = adr.bias_profile(xyz, t)
    assert prof.n_kept < prof.n_samples / 2
    f = suggest_f_omit(xyz, t)
    assert f is not None and f > 8.0
    assert adr.bias_profile(xyz, t, f_omit=f).n_kept > prof.n_samples / 2
    (w,) = [x for x in profile_warnings(prof, suggested_f_omit=f) if x.startswith("omission")]
    dropped = prof.n_samples - prof.n_kept
    assert f"dropped {dropped} of {prof.n_samples}" in w and f"f_omit={f:g}" in w
    # Without a suggestion it still says what to try.
    assert "higher f_omit" in " ".join(prof.warnings())


def test_threshold_suggestion_takes_a_maps_build_options():
    # The task passes its map options (e.g. --paper's twist="keep", max_gain=None, lookup) on;
    # the options that only shape the map are not the profile's and must not break the search.
    xyz, t = _wander(tremor_hz=5.0)
    paper = {"twist": "keep", "max_gain": None, "lookup": "nearest", "blend": 0.0, "z_bins": 5}
    assert suggest_f_omit(xyz, t, paper) == suggest_f_omit(xyz, t, {"z_bins": 5})


def test_fallback_bins_are_named():
    xyz, t = _wander(n=3000)
    prof = adr.bias_profile(xyz, t, z_bins=8, min_bin_samples=600)
    assert prof.fallback_bins
    w = [x for x in prof.warnings() if "pooled hull" in x]
    assert w and all(str(b) in w[0] for b in prof.fallback_bins)
    assert "warning" in prof.summary()


def test_a_clean_profile_has_no_warnings():
    xyz, t = _wander()
    assert adr.bias_profile(xyz, t).warnings(target_range=0.8) == []


@pytest.mark.parametrize("kind", ["omission"])
def test_build_command_prints_the_warnings(tmp_path, capsys, kind):
    from adr.cli import main
    from adr.recording import write_recording

    xyz, t = _wander(tremor_hz=5.0)
    log = tmp_path / "rec.csv"
    write_recording(log, xyz, t)
    assert main(["build", str(log), "-o", str(tmp_path / "m"), "--resolution", "40"]) == 0
    out = capsys.readouterr().out
    assert "warning" in out and "omission dropped" in out and "try f_omit=" in out


@pytest.mark.parametrize("hz", [4.0, 5.0, 12.0])
def test_inflection_frequency_reads_a_tremor_at_twice_its_frequency_or_more(hz):
    # The departures table's claim: f reads a back-and-forth tremor at 2x (and more) its own
    # frequency, so f_omit = 8 Hz omits any tremor from about 4 Hz.
    from adr.task.conditions import identity_map

    r = adr.Remapper(identity_map(), smoothing=True)
    t = np.arange(0, 6, 1 / 60)
    x = 0.4 + 0.03 * np.sin(2 * np.pi * hz * t)
    y = 0.2 + 0.018 * np.sin(2 * np.pi * hz * t) + 0.05 * t
    f = []
    for ti, xi, yi in zip(t, x, y):
        r.step([xi, yi, 0.0], ti)
        f.append(r.state.frequency)
    assert np.median(f[120:]) >= 2 * hz > 0
