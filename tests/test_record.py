"""`adr record`: the calibration logic on constructed sweeps, the headless command against the
recording it replays, and the window under Xvfb with a replay source, read back from a PNG."""

from __future__ import annotations

import json

import numpy as np
import pytest

import adr
from adr.cli import main
from adr.record import Calibration
from adr.record.window import COVERED, UNVISITED, RecordLayout
from adr.recording import read_recording, read_sidecar, write_recording
from conftest import center_out_recording
from test_live import near, pixel, read_png, run_window

RATE = 60.0


def sweep(angles_deg, radius=0.7, z=0.0, seconds=6.0, hold=0.0):
    """(xyz, t): out to ``radius``, slowly round the arc of ``angles_deg``, then (optionally)
    held still at the end for ``hold`` seconds."""
    n = int(seconds * RATE)
    out = np.linspace(0.0, radius, 30)  # half a second out along the first direction
    a = np.radians(np.concatenate([np.full(30, angles_deg[0]), np.linspace(*angles_deg, n)]))
    r = np.concatenate([out, np.full(n, radius)])
    xyz = np.column_stack([r * np.cos(a), r * np.sin(a), np.full(n + 30, z)])
    if hold:
        xyz = np.vstack([xyz, np.repeat(xyz[-1:], int(hold * RATE), axis=0)])
    return xyz, np.arange(len(xyz)) / RATE


def feed(cal, xyz, t):
    for u, tt in zip(xyz, t):
        cal.add(tt, u)
    return cal.status()


# --------------------------------------------------------------------------------------------
# The logic, no window


def test_a_full_circle_covers_every_direction_at_its_radius():
    s = feed(Calibration(z_bins=1, gate="circle"), *sweep((0, 360), radius=0.6))
    assert s.unvisited == ()
    # Wedges of radius 0.6 on the unit circle: 0.36 of its area (up to the wedge sampling).
    assert s.overall == pytest.approx(0.36, rel=0.02)


def test_a_half_sweep_names_the_directions_not_reached():
    s = feed(Calibration(z_bins=1), *sweep((-80, 80)))
    assert set(s.unvisited) == {"upper left", "left", "lower left"}
    assert s.twist_sides == ("+", "-")


def test_twist_sides_are_reached_one_at_a_time():
    cal = Calibration(z_bins=3)
    feed(cal, *sweep((0, 360), z=0.4))
    assert cal.status().twist_sides == ("-",)
    xyz, t = sweep((0, 360), z=-0.4)
    feed(cal, xyz, t + 10)
    s = cal.status()
    assert s.twist_sides == ()
    # The sweep at z = 0.4 lies in the top bin, the one at -0.4 in the bottom one.
    assert s.coverage[0] > 0.1 and s.coverage[2] > 0.1 and s.coverage[1] == 0.0


def test_it_is_done_only_after_the_reach_stops_growing_for_settle_seconds():
    cal = Calibration(z_bins=1, settle=3.0)
    xyz, t = sweep((0, 360), seconds=8.0, hold=10.0)
    done_at = None
    for u, tt in zip(xyz, t):
        cal.add(tt, u)
        if done_at is None and cal.status().done:
            done_at = tt
    # Growing until the sweep ends at 8.5 s (0.5 s out, 8 s round), then 3 s of no growth; the
    # last 1 % of the growth takes the last 1 % of the sweep, 0.08 s.
    assert done_at == pytest.approx(8.5 - 0.08 + 3.0, abs=0.1)


def test_a_still_stick_never_finishes_by_itself():
    cal = Calibration(z_bins=1, settle=1.0)
    n = 600
    s = feed(cal, np.zeros((n, 3)), np.arange(n) / RATE)
    assert not s.done and s.samples == n


def test_missing_reads_are_counted_not_recorded():
    cal = Calibration()
    cal.add(0.0, np.array([0.1, 0.0, 0.0]))
    cal.add(0.1, None)
    cal.add(0.2, np.array([np.nan, 0.0, 0.0]))
    xyz, t = cal.samples
    assert cal.missing == 2 and len(t) == 1


# --------------------------------------------------------------------------------------------
# Headless


def record(tmp_path, monkeypatch, capsys, *args):
    monkeypatch.chdir(tmp_path)
    code = main(["record", *map(str, args)])
    out, err = capsys.readouterr()
    return code, out, err


def test_headless_replay_records_the_first_seconds_exactly(tmp_path, monkeypatch, capsys):
    xyz, t = center_out_recording(5, 30.0)
    write_recording(tmp_path / "src.csv", xyz, t)
    code, out, err = record(
        tmp_path, monkeypatch, capsys, "--out", "rec.csv", "--source", "replay",
        "--recording", "src.csv", "--seconds", "10",
    )  # fmt: skip
    assert code == 0, err
    got_xyz, got_t = read_recording(tmp_path / "rec.csv")
    keep = t - t[0] <= 10.0
    np.testing.assert_array_equal(got_xyz, xyz[keep])
    np.testing.assert_allclose(got_t, t[keep] - t[0], atol=1e-12)
    meta = read_sidecar(tmp_path / "rec.json")
    assert meta["samples"] == keep.sum() and meta["rate"] == pytest.approx(RATE)
    assert meta["device"] == "replay of src.csv" and meta["centre"] == [0.0, 0.0, 0.0]
    assert meta["axes"] == ["x", "y", "z"] and meta["date"][:4].isdigit()
    assert "coverage" in out and "rec.json" in out


def test_build_straight_away_gives_the_map_of_the_recording(tmp_path, monkeypatch, capsys):
    xyz, t = center_out_recording(6, 30.0)
    write_recording(tmp_path / "src.csv", xyz, t)
    code, out, err = record(
        tmp_path, monkeypatch, capsys, "--out", "rec.csv", "--source", "replay",
        "--recording", "src.csv", "--seconds", "60", "--build", "m",
    )  # fmt: skip
    assert code == 0, err
    built = adr.RemapSet.load(tmp_path / "m" / "map.npz")
    assert built == adr.build_map(*read_recording(tmp_path / "rec.csv"))


def test_too_few_samples_say_so_and_still_record(tmp_path, monkeypatch, capsys):
    code, out, err = record(
        tmp_path, monkeypatch, capsys, "--out", "rec.csv", "--source", "replay", "--seconds",
        "0.05",
    )  # fmt: skip
    assert code == 0, err
    assert "warning" in out and "samples kept" in out
    assert len(read_recording(tmp_path / "rec.csv")[1]) == 4
    assert read_sidecar(tmp_path / "rec.json")["warnings"]


def test_a_recording_without_twist_says_so_and_still_records(tmp_path, monkeypatch, capsys):
    xyz, t = sweep((0, 360), seconds=20.0)
    write_recording(tmp_path / "flat.csv", xyz, t)
    code, out, err = record(
        tmp_path, monkeypatch, capsys, "--out", "rec.csv", "--source", "replay",
        "--recording", "flat.csv", "--seconds", "30",
    )  # fmt: skip
    assert code == 0, err
    assert "no twist in the recording" in out
    assert any("no twist" in w for w in read_sidecar(tmp_path / "rec.json")["warnings"])
    assert (tmp_path / "rec.csv").exists()


@pytest.mark.parametrize(
    "args, words",
    [
        (["--source", "mouse", "--seconds", "3"], "mouse needs one"),
        (["--source", "joystick", "--recording", "x.csv"], "--recording is for --source replay"),
        (["--source", "replay", "--seconds", "-1"], "--seconds must be positive"),
    ],
)
def test_bad_option_combinations_are_refused(tmp_path, monkeypatch, capsys, args, words):
    code, _, err = record(tmp_path, monkeypatch, capsys, "--out", "rec.csv", *args)
    assert code != 0 and words in err and "Traceback" not in err
    assert not (tmp_path / "rec.csv").exists()


def test_the_build_prints_the_same_warnings(tmp_path, monkeypatch, capsys):
    xyz, t = sweep((0, 360), seconds=20.0)
    write_recording(tmp_path / "flat.csv", xyz, t)
    monkeypatch.chdir(tmp_path)
    assert main(["build", "flat.csv", "-o", "m"]) == 0
    out = capsys.readouterr().out
    warnings = adr.bias_profile(xyz, t).warnings()
    assert warnings and all(w in out for w in warnings)


# --------------------------------------------------------------------------------------------
# The window, on a virtual display


def test_window_draws_the_reach_and_the_gaps_and_finishes_by_itself(x_display, tmp_path):
    # The right half only, then still: the reach stops growing and the window finishes.
    xyz, t = sweep((-80, 80), radius=0.7, seconds=6.0, hold=8.0)
    write_recording(tmp_path / "src.csv", xyz, t)
    shot = tmp_path / "record.png"
    proc = run_window(
        x_display,
        f"""
        import sys
        from adr.cli import main
        sys.exit(main(["record", "--out", "rec.csv", "--source", "replay", "--recording",
                       "src.csv", "--per-frame", "10", "--frames", "150", "--settle", "3",
                       "--z-bins", "1", "--screenshot", {str(shot)!r}]))
        """,
        tmp_path,
    )
    assert "wrote" in proc.stdout
    meta = json.loads((tmp_path / "rec.json").read_text())
    assert meta["finished_by"] == "the reach stopped growing"
    img = read_png(shot)
    lay = RecordLayout.fit(img.shape[1], img.shape[0], 1)
    p = lay.pooled
    right = p.to_pixel(0.4, 0.05)
    left = p.to_pixel(-0.5, 0.05)
    far_right = p.to_pixel(0.9, 0.05)  # beyond the reach of 0.7: not filled, not a gap
    assert near(pixel(img, right), COVERED), pixel(img, right)
    assert near(pixel(img, left), UNVISITED), pixel(img, left)
    assert not near(pixel(img, far_right), COVERED) and not near(pixel(img, far_right), UNVISITED)
    # The per-bin plot shows the same reach.
    b = lay.bins[0]
    assert near(pixel(img, b.to_pixel(0.4, 0.05)), COVERED)
    assert near(pixel(img, b.to_pixel(-0.5, 0.05)), UNVISITED)


def test_space_finishes_the_recording_in_the_window(x_display, tmp_path):
    xyz, t = sweep((0, 360), radius=0.6, seconds=60.0)
    write_recording(tmp_path / "src.csv", xyz, t)
    proc = run_window(
        x_display,
        """
        import json
        import pyglet
        from adr.record import Calibration
        from adr.record.window import RecordWindow
        from adr.input import ReplaySource
        src = ReplaySource("src.csv", realtime=False)
        cal = Calibration(z_bins=2)
        win = RecordWindow(cal, src, lambda xyz, t: ["summary here"], width=900, height=600)
        press = lambda dt: win.window.dispatch_event("on_key_press", pyglet.window.key.SPACE, 0)
        pyglet.clock.schedule_once(press, 0.5)
        win.run(frames=60)
        print(json.dumps({"by": win.finished_by, "lines": win.summary_lines,
                          "samples": cal.status().samples}))
        """,
        tmp_path,
    )
    got = json.loads(proc.stdout)
    assert got["by"] == "key" and got["lines"][-1] == "summary here"
    # The key stopped the recording: fewer samples than frames were drawn after it.
    assert 0 < got["samples"] < 60
