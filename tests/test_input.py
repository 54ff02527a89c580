"""Input sources and the recording format.

Joysticks are driven through pyglet's real ``Joystick`` class on top of a fake ``Device`` whose
``AbsoluteAxis`` controls are set by the test, so the normalisation and event wiring under test
are pyglet's own.
"""

from __future__ import annotations

import os
import sys

import numpy as np
import pytest

import adr.input as ai
import adr.recording as rec

KEY_BRACKETRIGHT, KEY_E, KEY_Q, KEY_R = ai.KEY_BRACKETRIGHT, ai.KEY_E, ai.KEY_Q, ai.KEY_R
InputSource, JoystickSource, NoJoystickError = ai.InputSource, ai.JoystickSource, ai.NoJoystickError
MouseKeyboardSource, ReplaySource = ai.MouseKeyboardSource, ai.ReplaySource
read_recording, write_recording = rec.read_recording, rec.write_recording

# Loads pyglet.input the way JoystickSource does (works without a display).
pyglet_input = ai._pyglet_input()
from pyglet.event import EventDispatcher  # noqa: E402
from pyglet.input.base import (  # noqa: E402
    AbsoluteAxis,
    Button,
    Device,
    DeviceOpenException,
    Joystick,
)

# --------------------------------------------------------------------------------------------
# Fake pyglet device

# Axes span [-256, 256]: pyglet's scale is 2/512 = 1/256 and bias 0, so value 128 reads
# exactly 0.5 and the expected numbers below are exact.
LO, HI = -256, 256


class FakeDevice(Device):
    """A pyglet Device with the given axes (and one button, as real joysticks have)."""

    def __init__(self, name: str = "Fake Stick", axes=("x", "y", "rz"), lo=LO, hi=HI):
        super().__init__(None, name)
        self.axes = {a: AbsoluteAxis(a, lo, hi, raw_name=f"ABS_{a.upper()}") for a in axes}
        self.button = Button(None, raw_name="BTN_TRIGGER")
        self.connected = True

    def get_controls(self):
        return [*self.axes.values(), self.button]

    def get_guid(self) -> str:
        return "03000000" + "0" * 24

    def set(self, **values: float) -> None:
        # Setting a control's value dispatches on_change, which is how the Joystick updates.
        for a, v in values.items():
            self.axes[a].value = v


class PumpedDevice(FakeDevice):
    """Like pyglet's Linux evdev device: events wait in a queue until select() is called."""

    def __init__(self, **kw):
        super().__init__(**kw)
        self.queue: list[dict] = []

    def poll(self) -> bool:
        return bool(self.queue)

    def select(self) -> None:
        self.set(**self.queue.pop(0))


class Clock:
    """A clock the test moves by hand."""

    def __init__(self, now: float = 0.0):
        self.now = now

    def __call__(self) -> float:
        return self.now


def stick(*devices: Device, **kw) -> JoystickSource:
    kw.setdefault("clock", Clock(5.0))
    return JoystickSource(joysticks=[Joystick(d) for d in devices], **kw)


# --------------------------------------------------------------------------------------------
# JoystickSource: axes


def test_sources_follow_the_protocol():
    dev = FakeDevice()
    sources = [
        stick(dev),
        MouseKeyboardSource(size=(100, 100)),
        ReplaySource((np.zeros((1, 3)), np.zeros(1))),
    ]
    assert all(isinstance(s, InputSource) for s in sources)


def test_axis_mapping_and_default_y_inversion():
    dev = FakeDevice()
    src = stick(dev)
    assert dev.is_open, "the joystick must be opened"
    assert src.axes == ("x", "y", "rz")
    dev.set(x=128, y=64, rz=-192)
    t, u = src.read()
    assert t == 5.0
    # pyglet y = +0.25 means pulled back; the default inversion makes it -0.25 (backward).
    np.testing.assert_array_equal(u, [0.5, -0.25, -0.75])
    assert u.shape == (3,) and u.dtype == np.float64
    dev.set(y=-256)  # pushed fully forward
    assert src.read()[1][1] == 1.0


def test_pyglet_normalisation_of_the_control_range_and_clipping():
    dev = FakeDevice(lo=0, hi=1023)
    src = stick(dev, invert=(False, False, False))
    dev.set(x=1023, y=0)
    # rz has not reported a value yet, so it reads pyglet's initial 0.
    np.testing.assert_allclose(src.read()[1], [1.0, -1.0, 0.0], atol=1e-12)
    dev.set(rz=255.75)  # a quarter of the range: -0.5
    np.testing.assert_allclose(src.read()[1][2], -0.5, atol=1e-12)
    dev.set(x=1100)  # devices may report beyond their advertised range
    assert src.read()[1][0] == 1.0


def test_per_axis_inversion():
    dev = FakeDevice()
    src = stick(dev, invert=(True, False, True))
    dev.set(x=128, y=64, rz=-192)
    np.testing.assert_array_equal(src.read()[1], [-0.5, 0.25, 0.75])


def test_other_axes_can_be_chosen():
    dev = FakeDevice(axes=("x", "y", "z", "rx", "ry", "rz"))
    src = stick(dev, axes=("rx", "ry", "z"))
    dev.set(x=256, y=256, rz=256, rx=-64, ry=128, z=32)
    np.testing.assert_array_equal(src.read()[1], [-0.25, -0.5, 0.125])


def test_twist_falls_back_to_z_without_rz():
    dev = FakeDevice(axes=("x", "y", "z"))
    src = stick(dev)
    assert src.axes == ("x", "y", "z")
    dev.set(z=-64)
    np.testing.assert_array_equal(src.read()[1], [0.0, 0.0, -0.25])


def test_two_axis_stick_reads_zero_twist():
    dev = FakeDevice(axes=("x", "y"))
    src = stick(dev)
    assert src.axes == ("x", "y", None)
    dev.set(x=64)
    np.testing.assert_array_equal(src.read()[1], [0.25, 0.0, 0.0])


def test_missing_xy_axis_and_unknown_axis_names():
    with pytest.raises(ValueError, match=r"no 'rx' axis for x.*'x', 'y', 'rz'"):
        stick(FakeDevice(), axes=("rx", "y", "rz"))
    with pytest.raises(ValueError, match="unknown axis 'w'"):
        stick(FakeDevice(), axes=("w", "y", "rz"))
    with pytest.raises(ValueError, match="3 axes"):
        stick(FakeDevice(), axes=("x", "y"))


def test_resting_value_stored_before_open_is_seen():
    # pyglet's evdev backend sets each control's value before the Joystick attaches its
    # handlers; the source must still see where the stick rests.
    dev = FakeDevice()
    dev.set(x=32, y=-16)
    src = stick(dev)
    np.testing.assert_array_equal(src.read()[1], [0.125, 0.0625, 0.0])


# --------------------------------------------------------------------------------------------
# JoystickSource: calibration


def test_calibration_subtracts_the_median_centre_and_clips():
    dev = FakeDevice()
    rest = [dict(x=16, y=-32, rz=8), dict(x=200, y=-32, rz=8), dict(x=16, y=-32, rz=8)]
    calls = []

    def sleep(dt):
        calls.append(dt)
        dev.set(**rest[len(calls)])  # the second reading is a twitch

    dev.set(**rest[0])
    src = stick(dev, sleep=sleep)
    offset = src.calibrate(samples=3, interval=0.02)
    assert calls == [0.02, 0.02]
    # Median of x (0.0625, 0.78125, 0.0625); y inverted: pyglet -0.125 -> 0.125.
    np.testing.assert_array_equal(offset, [0.0625, 0.125, 0.03125])
    np.testing.assert_array_equal(src.offset, offset)
    np.testing.assert_array_equal(src.read()[1], [0.0, 0.0, 0.0])  # at rest: neutral
    dev.set(x=256, y=256, rz=-256)
    # x: 1 - 0.0625; y: -1 - 0.125 clipped; rz: -1 - 0.03125 clipped.
    np.testing.assert_array_equal(src.read()[1], [0.9375, -1.0, -1.0])


def test_calibration_by_seconds_follows_the_clock():
    dev = FakeDevice()
    dev.set(x=-8)
    clock = Clock(3.0)
    sleeps = []

    def sleep(dt):
        sleeps.append(dt)
        clock.now += dt

    src = JoystickSource(joysticks=[Joystick(dev)], clock=clock, sleep=sleep)
    offset = src.calibrate(seconds=1.0, interval=0.25)
    assert sleeps == [0.25] * 4  # readings at 0, .25, .5, .75, 1.0 s
    np.testing.assert_array_equal(offset, [-0.03125, 0.0, 0.0])
    np.testing.assert_array_equal(src.read()[1], [0.0, 0.0, 0.0])


def test_calibration_refuses_a_held_stick_and_keeps_the_old_offset():
    dev = FakeDevice()
    src = stick(dev, sleep=lambda dt: None)
    dev.set(x=16)
    src.calibrate(samples=2)
    dev.set(x=128)  # 0.5: somebody is holding it
    with pytest.raises(ValueError, match="at rest"):
        src.calibrate(samples=2)
    np.testing.assert_array_equal(src.offset, [0.0625, 0.0, 0.0])
    with pytest.raises(ValueError, match="not both"):
        src.calibrate(samples=2, seconds=1.0)


def test_calibrate_seconds_calibrates_on_open():
    dev = FakeDevice()
    dev.set(rz=-4)
    clock = Clock()

    def sleep(dt):
        clock.now += dt

    src = JoystickSource(joysticks=[Joystick(dev)], calibrate_seconds=0.5, clock=clock, sleep=sleep)
    np.testing.assert_array_equal(src.offset, [0.0, 0.0, -0.015625])


# --------------------------------------------------------------------------------------------
# JoystickSource: choosing the device, errors, lifecycle


def named_devices():
    return [
        FakeDevice("Thrustmaster T.16000M"),
        FakeDevice("Logitech Extreme 3D Pro"),
        FakeDevice("Logitech Dual Action"),
    ]


def test_device_by_index_and_by_name_substring():
    devs = named_devices()
    assert stick(*devs, device=1).name == "Logitech Extreme 3D Pro"
    assert stick(*named_devices(), device="EXTREME").name == "Logitech Extreme 3D Pro"
    assert stick(*named_devices(), device="logitech").name == "Logitech Extreme 3D Pro"
    assert stick(*named_devices()).name == "Thrustmaster T.16000M"
    # The chosen joystick is the one read.
    devs = named_devices()
    src = stick(*devs, device="dual")
    devs[2].set(x=128)
    devs[0].set(x=-128)
    assert src.read()[1][0] == 0.5
    assert devs[2].is_open and not devs[0].is_open


def test_unknown_index_or_name_lists_the_devices_found():
    with pytest.raises(NoJoystickError) as e:
        stick(*named_devices(), device=3)
    msg = str(e.value)
    assert "index 3" in msg and "found 3" in msg and "[2] 'Logitech Dual Action'" in msg
    with pytest.raises(NoJoystickError) as e:
        stick(*named_devices(), device="saitek")
    msg = str(e.value)
    assert "'saitek'" in msg and "'Thrustmaster T.16000M'" in msg
    with pytest.raises(TypeError):
        stick(*named_devices(), device=True)


def test_no_joysticks_via_pyglet(monkeypatch):
    monkeypatch.setattr(pyglet_input, "get_joysticks", lambda: [])
    with pytest.raises(NoJoystickError, match="no joystick found.*index 0"):
        JoystickSource()
    with pytest.raises(NoJoystickError, match="name containing 'extreme'"):
        JoystickSource("extreme")


def test_joystick_found_via_pyglet(monkeypatch):
    dev = FakeDevice("USB Joystick")
    monkeypatch.setattr(pyglet_input, "get_joysticks", lambda: [Joystick(dev)])
    src = JoystickSource("usb", clock=Clock(1.0))
    dev.set(x=64)
    assert src.read() == (1.0, pytest.approx([0.25, 0.0, 0.0]))


def test_missing_dev_input_is_a_clear_error(monkeypatch):
    def no_dev_input():
        raise FileNotFoundError(2, "No such file or directory", "/dev/input")

    monkeypatch.setattr(pyglet_input, "get_joysticks", no_dev_input)
    with pytest.raises(NoJoystickError) as e:
        JoystickSource(2)
    assert isinstance(e.value, RuntimeError)
    assert "index 2" in str(e.value) and "/dev/input" in str(e.value)


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="pyglet's evdev backend")
def test_missing_dev_input_through_pyglets_own_code(monkeypatch):
    # pyglet's Linux get_joysticks lists /dev/input and lets FileNotFoundError escape.
    from pyglet.input.linux import evdev

    def listdir(path):
        raise FileNotFoundError(2, "No such file or directory", path)

    monkeypatch.setattr(evdev.os, "listdir", listdir)
    with pytest.raises(NoJoystickError, match=r"looked for a name containing 'pro'.*/dev/input"):
        JoystickSource("pro")


def test_open_failure_is_a_clear_error():
    class Locked(FakeDevice):
        def open(self, window=None, exclusive=False):
            raise DeviceOpenException("Permission denied")

    with pytest.raises(NoJoystickError, match="cannot open joystick 'Fake Stick'.*Permission"):
        stick(Locked())


def test_close_and_disconnect_give_no_sample():
    dev = FakeDevice()
    src = stick(dev)
    dev.connected = False
    assert src.read() == (5.0, None)
    dev.connected = True
    assert src.read()[1] is not None
    src.close()
    assert not dev.is_open
    assert src.read() == (5.0, None)
    src.close()  # idempotent


def test_context_manager_closes():
    dev = FakeDevice()
    with stick(dev) as src:
        assert dev.is_open
    assert not dev.is_open and src.read()[1] is None


def test_pending_device_events_are_processed_by_read():
    dev = PumpedDevice()
    src = stick(dev)
    dev.queue += [dict(x=64), dict(x=128, y=128)]
    np.testing.assert_array_equal(src.read()[1], [0.5, -0.5, 0.0])
    assert dev.queue == []
    dev2 = PumpedDevice()
    src2 = stick(dev2, pump=False)
    dev2.queue.append(dict(x=64))
    np.testing.assert_array_equal(src2.read()[1], [0.0, 0.0, 0.0])


# --------------------------------------------------------------------------------------------
# MouseKeyboardSource


def test_mouse_position_maps_centre_and_edges():
    src = MouseKeyboardSource(size=(200, 100), edge_margin=0, clock=Clock(2.0))
    assert src.read() == (2.0, pytest.approx([0, 0, 0]))  # neutral before any motion
    src.on_mouse_motion(100, 50, 0, 0)
    np.testing.assert_array_equal(src.read()[1], [0.0, 0.0, 0.0])
    src.on_mouse_motion(150, 75, 1, 1)  # up and right: y grows upwards in pyglet
    np.testing.assert_array_equal(src.read()[1], [0.5, 0.5, 0.0])
    src.on_mouse_motion(25, 0, 0, 0)
    np.testing.assert_array_equal(src.read()[1], [-0.75, -1.0, 0.0])
    src.on_mouse_drag(250, -10, 0, 0, 1, 0)  # dragging reports positions outside: clipped
    np.testing.assert_array_equal(src.read()[1], [1.0, -1.0, 0.0])


def test_edge_margin_makes_the_last_pixel_full_deflection():
    src = MouseKeyboardSource(size=(200, 100))  # edge_margin = 1 pixel
    src.on_mouse_motion(199, 99, 0, 0)
    np.testing.assert_array_equal(src.read()[1][:2], [1.0, 1.0])
    src.on_mouse_motion(0, 0, 0, 0)
    np.testing.assert_array_equal(src.read()[1][:2], [-1.0, -1.0])
    src.on_mouse_motion(149.5, 50, 0, 0)  # 49.5 / 99
    np.testing.assert_array_equal(src.read()[1][:2], [0.5, 0.0])


def test_wheel_and_keys_give_twist():
    src = MouseKeyboardSource(size=(100, 100))
    src.on_mouse_scroll(50, 50, 0, 3)
    assert src.read()[1][2] == pytest.approx(0.3)
    src.on_mouse_scroll(50, 50, 0, -1)
    assert src.twist == pytest.approx(0.2)
    src.on_mouse_scroll(50, 50, 0, 50)
    assert src.twist == 1.0  # clipped
    src.on_key_press(KEY_R, 0)
    assert src.twist == 0.0
    src.on_key_press(KEY_E, 0)
    assert src.twist == 1.0
    src.on_key_release(KEY_E, 0)
    assert src.twist == 0.0  # springs back
    src.on_key_press(KEY_Q, 0)
    assert src.twist == -1.0
    src.on_key_press(KEY_BRACKETRIGHT, 0)
    assert src.twist == 0.0  # both directions held cancel
    src.on_key_release(KEY_BRACKETRIGHT, 0)
    src.on_mouse_scroll(50, 50, 0, 4)
    assert src.twist == pytest.approx(-0.6)  # wheel 0.4 plus key -1
    src.on_deactivate()  # focus lost: releases are not delivered, so held keys are dropped
    assert src.twist == pytest.approx(0.4)


def test_half_strength_keys_and_other_keys_ignored():
    src = MouseKeyboardSource(size=(100, 100), key_twist=0.5, scroll_step=0.25)
    src.on_key_press(0x061, 0)  # 'a' is not a twist key
    assert src.twist == 0.0
    src.on_key_press(KEY_E, 0)
    src.on_mouse_scroll(0, 0, 0, 1)
    assert src.twist == 0.75


def test_resize_and_leaving_the_window():
    src = MouseKeyboardSource(size=(200, 100), edge_margin=0)
    src.on_resize(400, 200)
    assert src.size == (400.0, 200.0)
    src.on_mouse_motion(300, 150, 0, 0)
    np.testing.assert_array_equal(src.read()[1][:2], [0.5, 0.5])
    src.on_mouse_leave(-5, 100)  # left through the left edge: hold there
    np.testing.assert_array_equal(src.read()[1][:2], [-1.0, 0.0])
    rec = MouseKeyboardSource(size=(200, 100), recentre_on_leave=True)
    rec.on_mouse_motion(199, 99, 0, 0)
    rec.on_mouse_leave(210, 99)
    np.testing.assert_array_equal(rec.read()[1], [0.0, 0.0, 0.0])


class FakeWindow(EventDispatcher):
    """Dispatches the window events the source listens to, through pyglet's own dispatcher."""

    def get_size(self):
        return (200, 100)


for _name in (
    "on_mouse_motion",
    "on_mouse_drag",
    "on_mouse_scroll",
    "on_mouse_leave",
    "on_key_press",
    "on_key_release",
    "on_deactivate",
    "on_resize",
):
    FakeWindow.register_event_type(_name)


def test_attaches_to_a_window_and_detaches_on_close():
    win = FakeWindow()
    seen = []

    @win.event
    def on_key_press(symbol, modifiers):  # the window's own handler must still run
        seen.append(symbol)

    src = MouseKeyboardSource(win, edge_margin=0, clock=Clock(7.0))
    assert src.size == (200.0, 100.0)
    win.dispatch_event("on_mouse_motion", 150, 75, 0, 0)
    win.dispatch_event("on_key_press", KEY_Q, 0)
    assert src.read() == (7.0, pytest.approx([0.5, 0.5, -1.0]))
    assert seen == [KEY_Q]
    src.close()
    win.dispatch_event("on_mouse_motion", 100, 50, 0, 0)
    win.dispatch_event("on_key_press", KEY_E, 0)
    assert seen == [KEY_Q, KEY_E]
    assert src.read() == (7.0, None)


def test_default_key_codes_are_pyglets():
    from pyglet.window import key

    assert (KEY_Q, KEY_E, KEY_R, KEY_BRACKETRIGHT) == (key.Q, key.E, key.R, key.BRACKETRIGHT)
    assert ai.KEY_BRACKETLEFT == key.BRACKETLEFT


def test_mouse_source_needs_a_size():
    with pytest.raises(ValueError, match="window or a size"):
        MouseKeyboardSource()
    with pytest.raises(ValueError, match="positive"):
        MouseKeyboardSource(size=(0, 100))


# --------------------------------------------------------------------------------------------
# ReplaySource

XYZ = np.array([[0.0, 0.0, 0.0], [0.5, -0.5, 0.1], [1.0, 0.25, -0.2], [-0.75, 1.0, 0.3]])
T = np.array([0.0, 0.25, 0.5, 0.75])


def test_replay_fast_returns_every_sample_then_none():
    src = ReplaySource((XYZ[:3], T[:3]), realtime=False)
    assert len(src) == 3 and not src.finished
    for i in range(3):
        t, u = src.read()
        assert t == T[i]
        np.testing.assert_array_equal(u, XYZ[i])
    assert src.finished
    assert src.read() == (0.5, None)
    assert src.read() == (0.5, None)


def test_replay_returns_copies():
    src = ReplaySource((XYZ, T), realtime=False)
    u = src.read()[1]
    u[0] = 9.0
    src2 = ReplaySource((XYZ, T), realtime=False)
    assert src2.read()[1][0] == 0.0


def test_replay_realtime_follows_the_clock():
    clock = Clock(100.0)  # created long before playback: playback starts at the first read
    src = ReplaySource((XYZ, T), realtime=True, clock=clock)
    clock.now = 8.0
    expected = [  # clock -> (t on the recording's timeline, sample index or None)
        (8.0, 0.0, 0),
        (8.125, 0.125, 0),
        (8.25, 0.25, 1),
        (8.6, 0.6, 2),
        (8.75, 0.75, 3),
        (9.0, 1.0, 3),  # the last sample is held for one sample interval (0.25 s)
        (9.125, 1.125, None),
    ]
    for now, t, i in expected:
        clock.now = now
        got_t, u = src.read()
        assert got_t == pytest.approx(t)
        if i is None:
            assert u is None
        else:
            np.testing.assert_array_equal(u, XYZ[i])
            assert not src.finished
    assert src.finished


def test_replay_realtime_skips_to_the_current_sample_and_keeps_the_timeline():
    clock = Clock(0.0)
    src = ReplaySource((XYZ, T + 10.0), clock=clock)
    assert src.read()[0] == 10.0
    clock.now = 0.7  # a slow reader sees the sample of its time, not the next one in line
    t, u = src.read()
    assert t == pytest.approx(10.7)
    np.testing.assert_array_equal(u, XYZ[2])


def test_replay_from_a_two_axis_file_pads_twist(tmp_path):
    path = tmp_path / "two.csv"
    path.write_text("t,x,y\n0,0.5,-0.5\n0.1,1,0\n")
    src = ReplaySource(path, realtime=False)
    np.testing.assert_array_equal(src.read()[1], [0.5, -0.5, 0.0])
    assert src.read() == (0.1, pytest.approx([1.0, 0.0, 0.0]))


def test_replay_rejects_what_it_cannot_play():
    with pytest.raises(ValueError, match="no samples"):
        ReplaySource((np.zeros((0, 3)), np.zeros(0)))
    with pytest.raises(ValueError, match="backwards at row 2"):
        ReplaySource((XYZ[:3], np.array([0.0, 0.5, 0.4])), realtime=True)
    ReplaySource((XYZ[:3], np.array([0.0, 0.5, 0.4])), realtime=False)  # fast: order is kept
    with pytest.raises(ValueError, match="shape"):
        ReplaySource((np.zeros((3, 4)), np.zeros(3)))


def test_replay_close_stops_playback():
    src = ReplaySource((XYZ, T), realtime=False)
    src.close()
    assert src.finished and src.read()[1] is None


# --------------------------------------------------------------------------------------------
# Recording files


def test_round_trip_is_exact(tmp_path):
    path = tmp_path / "rec.csv"
    xyz = np.array([[0.1, 1 / 3, -1.0], [1e-17, -0.0, 0.7071067811865476], [1.0, -2 / 3, 0.0]])
    t = np.array([0.0, 1 / 60, 2 / 60])
    write_recording(path, xyz, t)
    assert path.read_text().split("\n")[0] == "t,x,y,z"
    got_xyz, got_t = read_recording(path)
    assert got_xyz.shape == (3, 3) and got_t.shape == (3,)
    np.testing.assert_array_equal(got_xyz, xyz)
    np.testing.assert_array_equal(got_t, t)
    assert os.listdir(tmp_path) == ["rec.csv"]  # no temporary file left behind


def test_round_trip_two_axis_and_overwrite(tmp_path):
    path = tmp_path / "rec.csv"
    write_recording(path, np.ones((5, 3)), np.arange(5.0))
    write_recording(str(path), [[0.5, -0.5]], [2.5])
    assert path.read_text() == "t,x,y\n2.5,0.5,-0.5\n"
    xyz, t = read_recording(path)
    np.testing.assert_array_equal(xyz, [[0.5, -0.5]])
    np.testing.assert_array_equal(t, [2.5])


def test_failed_write_leaves_the_old_file_whole(tmp_path, monkeypatch):
    path = tmp_path / "rec.csv"
    write_recording(path, [[0.1, 0.2, 0.3]], [0.0])
    before = path.read_text()

    def crash(src, dst):
        raise OSError("disk full")

    monkeypatch.setattr(os, "replace", crash)
    with pytest.raises(OSError, match="disk full"):
        write_recording(path, np.zeros((4, 3)), np.arange(4.0))
    assert path.read_text() == before
    assert os.listdir(tmp_path) == ["rec.csv"]


def test_write_rejects_bad_shapes(tmp_path):
    with pytest.raises(ValueError, match=r"\(n, 3\) or \(n, 2\)"):
        write_recording(tmp_path / "a.csv", np.zeros((3, 4)), np.zeros(3))
    with pytest.raises(ValueError, match=r"t must have shape \(3,\)"):
        write_recording(tmp_path / "a.csv", np.zeros((3, 3)), np.zeros(2))
    assert os.listdir(tmp_path) == []


def bad(tmp_path, text: str, match: str, name: str = "bad.csv"):
    path = tmp_path / name
    path.write_bytes(text.encode())
    with pytest.raises(ValueError, match=match) as e:
        read_recording(path)
    assert str(path) in str(e.value), "the error must name the file"
    # Without the path, which holds the test's name, so word checks below see only the message.
    return str(e.value).replace(str(path), "<file>")


def test_bad_header(tmp_path):
    msg = bad(tmp_path, "time,x,y,z\n0,0,0,0\n", "line 1: bad header 'time,x,y,z'")
    assert "'t,x,y,z'" in msg
    bad(tmp_path, "t,x,y,z,w\n0,0,0,0,0\n", "line 1: bad header")
    bad(tmp_path, "0,0,0,0\n1,0,0,0\n", "line 1: bad header")  # no header at all


def test_field_that_is_not_a_number_names_line_and_field(tmp_path):
    msg = bad(
        tmp_path,
        "t,x,y,z\n0,0,0,0\n0.1,0.2,abc,0\n0.2,0,0,0\n",
        r"line 3: field 3 \(y\) is not a number: 'abc'",
    )
    assert "truncated" not in msg
    bad(tmp_path, "t,x,y,z\n0,0,,0\n", r"line 2: field 3 \(y\) is not a number: ''")
    bad(tmp_path, "t,x,y,z\n0,1_0,0,0\n", r"line 2: field 2 \(x\) is not a number: '1_0'")


def test_truncated_last_line(tmp_path):
    msg = bad(tmp_path, "t,x,y,z\n0,0,0,0\n0.1,0.2", "line 3: 2 fields, expected 4")
    assert "truncated" in msg
    msg = bad(tmp_path, "t,x,y,z\n0,0,0,0\n0.1,0.2,0.3,-", "line 3: field 4 .* not a number")
    assert "truncated" in msg


def test_wrong_number_of_fields_in_the_middle(tmp_path):
    msg = bad(tmp_path, "t,x,y,z\n0,0,0,0,0\n0.1,0,0,0\n", "line 2: 5 fields, expected 4")
    assert "truncated" not in msg
    bad(tmp_path, "t,x,y\n0,0,0\n0.1,0,0,0\n0.2,0,0\n", "line 3: 4 fields, expected 3")
    msg = bad(tmp_path, "t,x,y,z\n0,0,0\n0.1,0,0,0\n", "line 2: 3 fields, expected 4")
    assert "truncated" not in msg  # a short line followed by more data is not a cut-off write
    bad(tmp_path, "t,x,y,z\n0,0,0,0\n\n0.2,0,0,0\n", "line 3: empty line")


def test_empty_file(tmp_path):
    bad(tmp_path, "", "the file is empty", name="empty.csv")
    bad(tmp_path, "\n \n", "the file is empty", name="blank.csv")


def test_accepted_variants(tmp_path):
    path = tmp_path / "ok.csv"
    # Spreadsheet style: byte-order mark, CRLF line ends, trailing blank lines.
    path.write_bytes(b"\xef\xbb\xbft,x,y,z\r\n0,0.5,-0.5,0\r\n1,nan,0,1\r\n\r\n")
    xyz, t = read_recording(path)
    np.testing.assert_array_equal(t, [0.0, 1.0])
    np.testing.assert_array_equal(xyz, [[0.5, -0.5, 0.0], [np.nan, 0.0, 1.0]])
    path.write_text("t,x,y,z\n")  # header only: a valid, empty recording
    xyz, t = read_recording(path)
    assert xyz.shape == (0, 3) and t.shape == (0,)
    path.write_text("t,x,y,z\n0,0,0,2")  # no final newline; range is the engine's business
    xyz, t = read_recording(path)
    np.testing.assert_array_equal(xyz, [[0.0, 0.0, 2.0]])


# --------------------------------------------------------------------------------------------
# Buttons and waiting for events (the drive loop's pace)


def test_joystick_buttons_are_read_as_pressed_flags():
    dev = FakeDevice()
    js = stick(dev)
    js.read()
    assert js.buttons == (False,)
    dev.button.value = True  # what pyglet does on a key event
    js.read()
    assert js.buttons == (True,)
    js.close()
    assert js.buttons == ()


class FdDevice(PumpedDevice):
    """A pumped device whose events arrive on a real pipe, like an evdev node."""

    def __init__(self, **kw):
        super().__init__(**kw)
        self.r, self.w = os.pipe()

    def fileno(self):
        return self.r


def test_joystick_wait_blocks_until_the_device_has_events():
    import time

    dev = FdDevice()
    js = stick(dev)
    start = time.monotonic()
    assert js.wait(0.05) is False
    assert time.monotonic() - start >= 0.045
    os.write(dev.w, b"x")
    start = time.monotonic()
    assert js.wait(5.0) is True
    assert time.monotonic() - start < 1.0
    os.close(dev.r)
    os.close(dev.w)


def test_joystick_without_a_descriptor_polls_at_most_a_millisecond():
    import time

    js = stick(FakeDevice())
    start = time.monotonic()
    assert js.wait(5.0) is True
    assert time.monotonic() - start < 0.5


def test_replay_wait_sleeps_until_the_next_sample_is_due():
    import time

    t = np.arange(5) * 0.2
    src = ai.ReplaySource((np.zeros((5, 3)), t), realtime=True)
    assert src.wait(1.0) is True  # before the first read: at once
    src.read()
    start = time.monotonic()
    assert src.wait(0.01) is False  # the next sample is 0.2 s away
    assert src.wait(5.0) is True
    waited = time.monotonic() - start
    assert 0.15 <= waited < 1.0
    now, _ = src.read()
    assert now >= 0.2 - 1e-9
    assert ai.ReplaySource((np.zeros((5, 3)), t), realtime=False).wait(5.0) is True
