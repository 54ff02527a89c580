"""`adr live`: the view-model geometry without a window, and the window itself under Xvfb.

The geometry tests check the view model against hand-worked pixel positions and against the map
itself (`remap(u)`). The window tests run the real pyglet window in a subprocess on a private
Xvfb display (the `x_display` fixture of conftest.py) and read the drawn frame back from a PNG.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import subprocess
import sys
import textwrap

import numpy as np
import pytest

import adr
from adr import live
from adr.example import example_path
from adr.input import NoJoystickError, ReplaySource
from adr.live import Layout, LiveSession, StatusLine, view_model
from adr.recording import read_recording

WIDTH, HEIGHT = 1000, 700  # window size for the tests (fits the virtual screen)
U = np.array([0.3, 0.2, 0.3])  # a sample well inside the example person's reach, in bin 4


@pytest.fixture(scope="module")
def remap() -> adr.RemapSet:
    xyz, t = read_recording(example_path())
    return adr.build_map(xyz, t)


@pytest.fixture(scope="module")
def layout() -> Layout:
    return Layout.fit(WIDTH, HEIGHT)


def approach(u, *, rest=30, ramp=60, hold=60, rate=60.0):
    """(xyz, t): neutral, a slow ramp to u (the guard accepts it), then u held."""
    u = np.asarray(u, dtype=float)
    s = np.concatenate([np.zeros(rest), np.linspace(0.0, 1.0, ramp), np.ones(hold)])
    return s[:, None] * u[None, :], np.arange(len(s)) / rate


def run_through(remapper, xyz, t):
    for x, tt in zip(xyz, t):
        remapper.step(x, tt)
    return remapper.state


# --------------------------------------------------------------------------------------------
# Layout: control space to pixels


def test_control_corners_land_on_the_square_corners(layout):
    x, y, side = layout.square_x, layout.square_y, layout.side
    got = layout.to_pixel([[-1, -1], [1, -1], [1, 1], [-1, 1], [0, 0]])
    np.testing.assert_allclose(
        got,
        [[x, y], [x + side, y], [x + side, y + side], [x, y + side], [x + side / 2, y + side / 2]],
    )


def test_forward_is_up_and_right_is_right(layout):
    cx, cy = layout.centre
    ((px, py),) = layout.to_pixel([[0.5, 0.25]])
    assert px == pytest.approx(cx + 0.5 * layout.side / 2)
    assert py == pytest.approx(cy + 0.25 * layout.side / 2)


def test_to_pixel_ignores_twist_and_keeps_leading_shape(layout):
    assert layout.to_pixel([0.1, 0.2, 0.9]).shape == (2,)
    np.testing.assert_allclose(layout.to_pixel([0.1, 0.2, 0.9]), layout.to_pixel([0.1, 0.2]))
    assert layout.to_pixel(np.zeros((4, 7, 3))).shape == (4, 7, 2)


def test_twist_spans_the_square_height_and_clips(layout):
    assert layout.twist_y(-1.0) == pytest.approx(layout.square_y)
    assert layout.twist_y(1.0) == pytest.approx(layout.square_y + layout.side)
    assert layout.twist_y(0.0) == pytest.approx(layout.centre[1])
    assert layout.twist_y(3.0) == layout.twist_y(1.0)


@pytest.mark.parametrize("size", [(1100, 700), (800, 600), (1920, 1080), (500, 300)])
def test_layout_keeps_square_bars_and_text_apart_inside_the_window(size):
    lay = Layout.fit(*size)
    assert lay.side >= 40
    assert lay.square_x > 0 and lay.square_y > 0
    assert lay.square_x + lay.side < lay.raw_bar_x
    assert lay.raw_bar_x + lay.bar_width < lay.mapped_bar_x
    assert lay.mapped_bar_x + lay.bar_width < lay.text_x
    if size[1] >= 300 and size[0] >= 800:
        assert lay.square_y + lay.side < size[1]


# --------------------------------------------------------------------------------------------
# Twist bins


def test_the_bin_shown_follows_equal_width_bins_and_clips(remap):
    # The live view asks the map (the engine's rule); worked out by hand from the map's edges.
    e = remap.bin_edges
    assert [remap.bin_of((e[b] + e[b + 1]) / 2) for b in range(5)] == [0, 1, 2, 3, 4]
    assert remap.bin_of(e[0] - 0.5) == 0 and remap.bin_of(e[-1]) == 4
    assert remap.bin_of(5.0) == 4 and remap.bin_of(-5.0) == 0
    assert [remap.bin_of(x) for x in e[1:-1]] == [1, 2, 3, 4]  # an inner edge: the bin above


def test_the_bins_of_the_example_have_different_hulls(remap):
    # Otherwise the hull tests below could not tell one bin from another.
    hulls = remap.profile.bin_hulls
    assert len(hulls) == 5
    assert all(not np.array_equal(hulls[0], h) for h in hulls[1:])


@pytest.mark.parametrize("b", range(5))
def test_hull_shown_is_the_bin_of_the_raw_twist(remap, layout, b):
    edges = remap.bin_edges
    z = 0.5 * (edges[b] + edges[b + 1])
    r = adr.Remapper(remap)
    state = run_through(r, *approach([0.1, 0.05, z]))
    vm = view_model(state, remap, layout)
    assert vm.bin == b
    np.testing.assert_allclose(vm.hull, layout.to_pixel(remap.profile.bin_hulls[b]))
    assert vm.bin_range == pytest.approx((edges[b], edges[b + 1]))
    lo, hi = layout.twist_y(edges[b]), layout.twist_y(edges[b + 1])
    assert vm.bin_band[1] == pytest.approx(lo) and vm.bin_band[3] == pytest.approx(hi - lo)


def test_twist_beyond_the_recorded_range_shows_the_end_bins(remap, layout):
    for z, b in ((-0.9, 0), (0.95, 4)):
        state = run_through(adr.Remapper(remap, guard=False), np.array([[0.0, 0.0, z]]), [0.0])
        assert view_model(state, remap, layout).bin == b


def test_bin_edges_are_ticked_on_the_raw_twist_bar(remap, layout):
    state = run_through(adr.Remapper(remap), np.zeros((1, 3)), [0.0])
    vm = view_model(state, remap, layout)
    assert vm.bin_ticks == pytest.approx([layout.twist_y(e) for e in remap.bin_edges])


# --------------------------------------------------------------------------------------------
# The dots and bars


def test_mapped_dot_is_where_the_map_puts_the_sample(remap, layout):
    state = run_through(adr.Remapper(remap), *approach(U))
    assert not state.fault and not state.interlocked
    vm = view_model(state, remap, layout)
    want = remap(U)
    assert vm.mapped_dot == pytest.approx(tuple(layout.to_pixel(want[:2])))
    assert vm.raw_dot == pytest.approx(tuple(layout.to_pixel(U[:2])))
    # The map stretches this person's reach, so the output lies further out than the stick.
    c = np.array(layout.centre)
    assert np.hypot(*(np.array(vm.mapped_dot) - c)) > 1.5 * np.hypot(*(np.array(vm.raw_dot) - c))


def test_twist_bars_fill_from_zero_to_raw_and_mapped_twist(remap, layout):
    for z in (0.3, -0.2):
        u = np.array([0.1, 0.1, z])
        state = run_through(adr.Remapper(remap), *approach(u))
        vm = view_model(state, remap, layout)
        zero = layout.twist_y(0.0)
        for bar, value, x in (
            (vm.raw_twist, z, layout.raw_bar_x),
            (vm.mapped_twist, remap(u)[2], layout.mapped_bar_x),
        ):
            assert bar.value == pytest.approx(value)
            fx, fy, fw, fh = bar.fill
            assert fx == x and fw == layout.bar_width
            assert fh == pytest.approx(abs(layout.twist_y(value) - zero))
            assert fy == pytest.approx(min(zero, layout.twist_y(value)))


def test_smoothed_output_is_what_the_mapped_dot_shows(remap, layout):
    # With ADR_s the dot shows the delivered command, not the raw map value.
    r = adr.Remapper(remap, smoothing=True, guard=False)
    rng = np.random.default_rng(1)
    t = np.arange(120) / 60.0
    shaky = np.column_stack(
        [
            0.2 + 0.05 * np.sign(np.sin(2 * np.pi * 15 * t)),
            0.1 + 0.05 * rng.standard_normal(120),
            np.zeros(120),
        ]
    )
    state = run_through(r, shaky, t)
    assert state.alpha > 0
    vm = view_model(state, remap, layout, smoothing=True)
    assert vm.mapped_dot == pytest.approx(tuple(layout.to_pixel(state.output[:2])))
    assert any("ADR_s" in line.text for line in vm.status)


def test_missing_sample_is_a_fault_with_no_raw_dot_and_the_pooled_reach(remap, layout):
    r = adr.Remapper(remap)
    run_through(r, *approach(U))
    r.step(None, 10.0)
    vm = view_model(r.state, remap, layout)
    assert vm.fault and vm.raw_dot is None and vm.bin is None
    np.testing.assert_allclose(vm.hull, layout.to_pixel(remap.profile.hull))
    assert vm.raw_twist.value is None
    faults = [line for line in vm.status if line.level == "fault"]
    assert faults and "no sample" in faults[0].text


def test_too_fast_jump_is_reported_in_words(remap, layout):
    r = adr.Remapper(remap)
    r.step([0.0, 0.0, 0.0], 0.0)
    r.step([0.9, 0.9, 0.0], 1 / 60)
    vm = view_model(r.state, remap, layout)
    assert vm.fault and any("faster than this person" in line.text for line in vm.status)


def test_interlock_holds_the_mapped_dot_at_neutral(remap, layout):
    state = run_through(adr.Remapper(remap), np.array([U, U]), [0.0, 1 / 60])
    vm = view_model(state, remap, layout)
    assert vm.interlocked and not vm.fault
    assert vm.mapped_dot == pytest.approx(layout.centre)
    assert vm.raw_dot == pytest.approx(tuple(layout.to_pixel(U[:2])))
    assert any(line.level == "warn" and "INTERLOCK" in line.text for line in vm.status)


def test_status_shows_alpha_frequency_and_context(remap, layout):
    r = adr.Remapper({"home": remap, "street": remap})
    run_through(r, *approach(U))
    r.switch("street", 1.0)
    r.step(U, 3.0)
    vm = view_model(r.state, remap, layout, notes=[StatusLine("source   test", "dim")])
    text = [line.text for line in vm.status]
    assert text[0] == "source   test"
    assert any(s.startswith("smooth") and "alpha 0.00" in s and "Hz" in s for s in text)
    assert any(s.startswith("context  street") and "crossfading" in s for s in text)


def test_two_axis_map_shows_one_bin_and_no_twist(layout):
    xyz, t = read_recording(example_path())
    remap2 = adr.build_map(xyz[:, :2], t, resolution=40)
    r = adr.Remapper(remap2)
    state = run_through(r, *approach([0.2, 0.1]))
    vm = view_model(state, remap2, layout)
    assert vm.bin == 0 and vm.bin_band is None and vm.bin_ticks == ()
    assert vm.raw_twist.value is None and vm.mapped_twist.value is None
    assert vm.mapped_dot == pytest.approx(tuple(layout.to_pixel(remap2([0.2, 0.1]))))


# --------------------------------------------------------------------------------------------
# The per-frame loop, without a window


def test_session_ticks_one_sample_per_frame(remap, layout):
    xyz, t = approach(U)
    src = ReplaySource((xyz, t), realtime=False)
    session = LiveSession(adr.Remapper(remap), src, layout)
    for _ in range(len(t)):
        vm = session.tick()
    assert session.frames == len(t)
    assert vm.mapped_dot == pytest.approx(tuple(layout.to_pixel(remap(U)[:2])))
    vm = session.tick()  # past the end: no sample
    assert vm.fault and any("ended" in line.text for line in vm.status)


def test_session_feeds_a_two_axis_map_only_x_and_y(layout):
    xyz, t = read_recording(example_path())
    remap2 = adr.build_map(xyz[:, :2], t, resolution=40)
    src = ReplaySource(approach([0.2, 0.1, 0.7]), realtime=False)
    session = LiveSession(adr.Remapper(remap2), src, layout)
    for _ in range(150):
        vm = session.tick()
    assert vm.mapped_dot == pytest.approx(tuple(layout.to_pixel(remap2([0.2, 0.1]))))


# --------------------------------------------------------------------------------------------
# Command line


def live_parser() -> argparse.ArgumentParser:
    """The `adr` command line with only the live command, as cli.py wires it."""
    ap = argparse.ArgumentParser(prog="adr")
    sub = ap.add_subparsers(dest="command", required=True)
    live.add_command(sub)
    return ap


def test_add_command_adds_live_with_its_options():
    args = live_parser().parse_args(
        ["live", "--map", "m.npz", "--source", "mouse", "--smoothing", "--frames", "5"]
    )
    assert (args.command, args.map, args.source, args.smoothing, args.frames) == (
        "live",
        "m.npz",
        "mouse",
        True,
        5,
    )
    assert args.run is live.cli._run
    args = live_parser().parse_args(["live"])
    assert args.map is None and args.source is None and not args.smoothing and args.frames is None


def test_missing_joystick_prints_the_reason_and_exits_nonzero(monkeypatch, capsys):
    def no_joystick(*a, **kw):
        raise NoJoystickError("no joystick found (looked for index 0): pyglet reports no joysticks")

    monkeypatch.setattr("adr.input.JoystickSource", no_joystick)
    rc = live.main(["--source", "joystick"])
    err = capsys.readouterr().err
    assert rc != 0
    assert "no joystick found (looked for index 0)" in err and "--source mouse" in err
    assert "Traceback" not in err


def test_recording_with_another_source_is_refused(capsys):
    assert live.main(["--source", "mouse", "--recording", "x.csv"]) == 2
    assert "--recording is for --source replay" in capsys.readouterr().err


def test_no_display_is_a_clear_error(tmp_path):
    env = {k: v for k, v in os.environ.items() if k not in ("DISPLAY", "WAYLAND_DISPLAY")}
    proc = subprocess.run(
        [sys.executable, "-m", "adr.live", "--source", "mouse", "--frames", "1"],
        env=env,
        capture_output=True,
        text=True,
        timeout=60,
        cwd=tmp_path,
    )
    assert proc.returncode != 0
    assert "cannot open a window" in proc.stderr and "Traceback" not in proc.stderr


# --------------------------------------------------------------------------------------------
# The window, on a virtual display


def run_window(display: str, script: str, tmp_path, timeout: float = 90.0):
    env = dict(os.environ, DISPLAY=display)
    proc = subprocess.run(
        [sys.executable, "-c", textwrap.dedent(script)],
        env=env,
        capture_output=True,
        text=True,
        timeout=timeout,
        cwd=tmp_path,
    )
    assert proc.returncode == 0, proc.stderr
    return proc


def read_png(path):
    from PIL import Image

    with Image.open(path) as im:
        return np.asarray(im.convert("RGB"))


def pixel(img, xy):
    """The colour at window pixel xy (pyglet's y grows up; image rows grow down)."""
    x, y = int(math.floor(xy[0])), int(math.floor(xy[1]))
    return tuple(int(c) for c in img[img.shape[0] - 1 - y, x])


def near(colour, want, tol=3):
    return all(abs(a - b) <= tol for a, b in zip(colour, want))


def test_live_command_opens_draws_and_closes(x_display, tmp_path):
    shot = tmp_path / "live.png"
    proc = run_window(
        x_display,
        f"""
        import argparse, sys
        import adr
        from adr import live
        ap = argparse.ArgumentParser(prog="adr")
        live.add_command(ap.add_subparsers(dest="command", required=True))
        args = ap.parse_args(["live", "--source", "replay", "--frames", "20",
                              "--screenshot", {str(shot)!r}])
        sys.exit(args.run(args))
    """,
        tmp_path,
    )
    assert proc.stderr == ""
    img = read_png(shot)
    # The default size, or less on a small screen.
    assert img.shape[0] <= live.DEFAULT_SIZE[1] and img.shape[1] <= live.DEFAULT_SIZE[0]
    assert img.shape[0] >= 300 and img.shape[1] >= 400
    colours = {tuple(int(v) for v in c) for c in np.unique(img.reshape(-1, 3), axis=0)}
    assert {live.view.BACKGROUND, live.view.HULL_LINE, live.view.MAPPED} <= colours
    # The square's border where the layout puts it; its colour says ok, interlock or fault
    # (a stalled machine can legitimately interlock the replay).
    lay = Layout.fit(img.shape[1], img.shape[0])
    left = pixel(img, (lay.square_x + 0.5, lay.centre[1] + 20))
    assert left in {live.view.SQUARE, live.view.WARN, live.view.FAULT}, left


def test_screenshot_shows_the_mapped_dot_where_the_map_puts_it(x_display, tmp_path, remap, layout):
    xyz, t = approach(U)
    shot = tmp_path / "mapped.png"
    np.save(tmp_path / "xyz.npy", xyz)
    np.save(tmp_path / "t.npy", t)
    proc = run_window(
        x_display,
        f"""
        import json
        import numpy as np
        import adr
        from adr import live
        from adr.input import ReplaySource
        remap = live.cli._example_map()
        src = ReplaySource((np.load("xyz.npy"), np.load("t.npy")), realtime=False)
        n = live.run_live(remap, src, frames={len(t)}, screenshot={str(shot)!r},
                          width={WIDTH}, height={HEIGHT})
        print(json.dumps({{"frames": n}}))
    """,
        tmp_path,
    )
    assert json.loads(proc.stdout)["frames"] == len(t)
    img = read_png(shot)
    assert img.shape == (HEIGHT, WIDTH, 3)

    mapped = layout.to_pixel(remap(U)[:2])
    raw = layout.to_pixel(U[:2])
    assert near(pixel(img, mapped), live.view.MAPPED), pixel(img, mapped)
    assert near(pixel(img, raw), live.view.RAW), pixel(img, raw)
    # Nothing of the output's colour where the stick itself is: the map moved it.
    assert not near(pixel(img, raw), live.view.MAPPED)
    # The mapped twist bar is filled up to the mapped twist.
    z = remap(U)[2]
    bar_mid = (layout.mapped_bar_x + layout.bar_width / 2, layout.twist_y(z / 2))
    assert near(pixel(img, bar_mid), live.view.MAPPED)
    above = (bar_mid[0], layout.twist_y(z) + 4)
    assert not near(pixel(img, above), live.view.MAPPED)
    # The reach outline drawn is that of the raw twist's bin: its longest edge is on screen.
    hull = remap.profile.bin_hulls[remap.bin_of(U[2])]
    edges = np.roll(hull, -1, axis=0) - hull
    i = int(np.argmax(np.hypot(*edges.T)))
    mid = layout.to_pixel(hull[i] + 0.5 * edges[i])
    around = [pixel(img, mid + (dx, dy)) for dx in range(-2, 3) for dy in range(-2, 3)]
    assert any(near(c, live.view.HULL_LINE) for c in around), around


def test_escape_closes_the_window_and_saves_the_last_frame(x_display, tmp_path):
    shot = tmp_path / "closed.png"
    proc = run_window(
        x_display,
        f"""
        import pyglet
        import adr
        from adr import live
        from adr.input import MouseKeyboardSource
        remap = live.cli._example_map()
        lay = live.Layout.fit({WIDTH}, {HEIGHT})
        mouse = MouseKeyboardSource(size=(lay.side, lay.side))
        session = live.LiveSession(adr.Remapper(remap), mouse, lay)
        win = live.LiveWindow(session, mouse=mouse, width={WIDTH}, height={HEIGHT})
        press = lambda dt: win.window.dispatch_event("on_key_press", pyglet.window.key.ESCAPE, 0)
        pyglet.clock.schedule_once(press, 0.5)
        n = win.run(screenshot={str(shot)!r})  # no frame limit: only Escape ends it
        print(n)
    """,
        tmp_path,
        timeout=60,
    )
    frames = int(proc.stdout.strip())
    assert 1 <= frames < 600
    assert read_png(shot).shape == (HEIGHT, WIDTH, 3)


def test_mouse_over_the_square_is_the_raw_stick(x_display, tmp_path, layout):
    # The pointer's position in the square is the raw sample, so it and the raw dot coincide.
    px, py = layout.to_pixel([0.4, -0.3])
    proc = run_window(
        x_display,
        f"""
        import json
        import pyglet
        import adr
        from adr import live
        from adr.input import MouseKeyboardSource
        lay = live.Layout.fit({WIDTH}, {HEIGHT})
        mouse = MouseKeyboardSource(size=(lay.side, lay.side))
        session = live.LiveSession(adr.Remapper(live.cli._example_map(), guard=False), mouse, lay)
        win = live.LiveWindow(session, mouse=mouse, width={WIDTH}, height={HEIGHT})
        win.window.dispatch_event("on_mouse_motion", {px}, {py}, 0, 0)
        win.run(frames=3)
        print(json.dumps(session.remapper.state.raw.tolist()))
    """,
        tmp_path,
    )
    raw = json.loads(proc.stdout)
    assert raw[:2] == pytest.approx([0.4, -0.3], abs=2.0 / layout.side * 2)


# --------------------------------------------------------------------------------------------
# An output attached: the live loop sends what it shows


def test_session_sends_every_tick_to_the_output(remap, layout):
    from adr.output import PrintSink

    class Recorder(PrintSink):
        def __init__(self):
            self.got = []
            super().__init__(stream=open(os.devnull, "w"))

        def _emit(self, command, t, buttons):
            self.got.append(command)

    xyz, t = approach(U)
    sink = Recorder()
    r = adr.Remapper(remap)
    session = LiveSession(r, ReplaySource((xyz, t), realtime=False), layout, output=sink)
    for _ in range(len(t)):
        session.tick()
    assert len(sink.got) == len(t)
    np.testing.assert_array_equal(sink.got[-1], remap(U))  # what the mapped dot shows


def test_live_with_an_osc_output_sends_each_frame_then_neutral(x_display, tmp_path):
    import socket

    from adr.output import decode_joy

    rx = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    rx.setsockopt(socket.SOL_SOCKET, socket.SO_RCVBUF, 1 << 20)
    rx.bind(("127.0.0.1", 0))
    port = rx.getsockname()[1]
    run_window(
        x_display,
        f"""
        import sys
        from adr.cli import main
        sys.exit(main(["live", "--source", "replay", "--frames", "40",
                       "--output", "osc://127.0.0.1:{port}"]))
    """,
        tmp_path,
    )
    rx.settimeout(1.0)
    got = []
    try:
        while True:
            got.append(decode_joy(rx.recv(256)))
    except TimeoutError:
        pass
    rx.close()
    assert len(got) == 40 + 3  # one per frame, then the closing neutral
    assert [m[3] for m in got] == list(range(43))
    assert all(m[:3] == (0.0, 0.0, 0.0) for m in got[40:])


def test_live_refuses_a_bad_output_spec():
    p = subprocess.run(
        [sys.executable, "-m", "adr", "live", "--output", "osc://nowhere"],
        capture_output=True,
        text=True,
        timeout=60,
    )
    assert p.returncode == 2 and "needs a host and a port" in p.stderr


def test_status_hides_alpha_and_frequency_when_smoothing_is_off(remap, layout):
    r = adr.Remapper(remap)  # ADR: no smoothing
    run_through(r, *approach(U))
    off = [line.text for line in view_model(r.state, remap, layout, smoothing=False).status]
    assert any(s.startswith("smooth") and "off" in s for s in off)
    assert not any("alpha" in s or "Hz" in s for s in off)
    on = [line.text for line in view_model(r.state, remap, layout, smoothing=True).status]
    assert any(s.startswith("smooth") and "alpha" in s and "Hz" in s for s in on)


def test_the_session_takes_smoothing_from_the_remapper(remap, layout):
    for smoothing in (False, True):
        session = LiveSession(adr.Remapper(remap, smoothing=smoothing), ReplaySource(
            example_path()), layout)  # fmt: skip
        text = [line.text for line in session.view().status]
        assert any("alpha" in s for s in text) == smoothing
