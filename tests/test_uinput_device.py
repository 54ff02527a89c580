"""The virtual joystick end to end, on a kernel with uinput: made by UInputSink, read back with
evdev's InputDevice and with pyglet through adr's own JoystickSource, and compared with what
was sent: axes, signs, buttons, the deadman, and neutral on close and on SIGTERM.

These tests need a writable /dev/uinput. Where there is none they are skipped with a message;
.ci/run runs them in a virtme-ng guest (a QEMU virtual machine with the distribution's kernel),
one boot for all of them.
"""

import select
import signal
import subprocess
import sys
import threading
import time

import numpy as np
import pytest

from adr.output import UInputSink
from adr.output.uinput import ABS_RZ, ABS_X, ABS_Y, AXIS_MAX, EV_ABS, button_codes

pytestmark = pytest.mark.uinput

evdev = pytest.importorskip("evdev")

NAME = "adr test joystick"
STEP = 1.0 / AXIS_MAX  # one device unit


@pytest.fixture
def sink():
    s = UInputSink(name=NAME, buttons=4)
    yield s
    s.close()


def retry(make, timeout=10.0):
    """make(), retried until the new device is there (udev or devtmpfs may take a moment)."""
    end = time.monotonic() + timeout
    while True:
        try:
            return make()
        except Exception:
            if time.monotonic() > end:
                raise
            time.sleep(0.05)


def device_of(sink):
    """The InputDevice of the sink's event node."""
    return retry(lambda: evdev.InputDevice(sink.devnode))


def settle(dev, seconds=0.05):
    """Read whatever is pending on dev for a moment (the kernel delivers on SYN)."""
    end = time.monotonic() + seconds
    while time.monotonic() < end:
        r, _, _ = select.select([dev.fd], [], [], 0.01)
        if r:
            try:
                list(dev.read())
            except BlockingIOError:
                pass


def axes_of(dev):
    return tuple(dev.absinfo(code).value for code in (ABS_X, ABS_Y, ABS_RZ))


def test_the_device_says_what_it_is_and_has_no_fuzz_or_flat(sink):
    dev = device_of(sink)
    assert dev.name == NAME
    assert dev.info.vendor == 0x1209
    caps = dict(dev.capabilities(absinfo=True))
    axes = dict(caps[evdev.ecodes.EV_ABS])
    assert sorted(axes) == [ABS_X, ABS_Y, ABS_RZ]
    for info in axes.values():
        assert (info.min, info.max, info.fuzz, info.flat) == (-AXIS_MAX, AXIS_MAX, 0, 0)
    assert caps[evdev.ecodes.EV_KEY] == list(button_codes(4))


COMMANDS = [
    (0.0, 0.0, 0.0),
    (1.0, 1.0, 1.0),
    (-1.0, -1.0, -1.0),
    (0.25, 0.5, -0.75),
    (1e-4, -3e-4, 5e-5),  # small commands are not eaten by fuzz
    (0.123456, -0.654321, 0.999),
]


@pytest.mark.parametrize("command", COMMANDS)
def test_evdev_reads_back_the_axes_with_linux_signs(sink, command):
    dev = device_of(sink)
    sink.send(command, 1.0)
    settle(dev)
    x, y, z = command
    want = (round(x * AXIS_MAX), -round(y * AXIS_MAX), round(z * AXIS_MAX))
    assert axes_of(dev) == want


def test_buttons_pass_through_and_the_deadman_gates_the_axes():
    with UInputSink(name=NAME, buttons=3, deadman=2) as sink:
        dev = device_of(sink)
        sink.send((0.5, 0.5, 0.5), 1.0, buttons=(True, False, False))
        settle(dev)
        assert axes_of(dev) == (0, 0, 0)  # deadman released
        assert dev.active_keys() == [button_codes(3)[0]]
        sink.send((0.5, 0.5, 0.5), 1.1, buttons=(False, True, True))
        settle(dev)
        assert axes_of(dev) == (16384, -16384, 16384)
        assert sorted(dev.active_keys()) == list(button_codes(3)[1:])
        sink.send((0.5, 0.5, 0.5), 1.2, buttons=(False, True, False))  # let go of the deadman
        settle(dev)
        assert axes_of(dev) == (0, 0, 0)


def events_until_gone(dev, timeout=30.0):
    """Every (type, code, value) the device delivers until it disappears."""
    out = []
    end = time.monotonic() + timeout
    while time.monotonic() < end:
        r, _, _ = select.select([dev.fd], [], [], 0.05)
        if not r:
            continue
        try:
            out.extend((e.type, e.code, e.value) for e in dev.read())
        except BlockingIOError:
            continue
        except OSError:  # ENODEV: the device was destroyed
            return out
    raise AssertionError(f"the device did not go away within {timeout} s; got {out[-8:]}")


def last_axes(events):
    last = {}
    for etype, code, value in events:
        if etype == EV_ABS:
            last[code] = value
    return tuple(last.get(c) for c in (ABS_X, ABS_Y, ABS_RZ))


def test_close_sends_neutral_before_the_device_goes():
    sink = UInputSink(name=NAME)
    dev = device_of(sink)
    sink.send((0.4, -0.3, 0.2), 1.0, buttons=(True,))
    settle(dev)
    closer = threading.Timer(0.2, sink.close)
    closer.start()
    events = events_until_gone(dev)
    closer.join()
    assert last_axes(events) == (0, 0, 0)
    assert (evdev.ecodes.EV_KEY, button_codes(1)[0], 0) in events


# The child waits in short sleeps, as the drive loop does between ticks. One long sleep would
# race the signal: SIGTERM arriving after Python's last check for signals but before the sleep
# starts leaves the handler waiting for the whole sleep (it happened once in CI).
CHILD = """
import sys, time
from adr.output import UInputSink
sink = UInputSink(name={name!r})
sink.send((0.6, 0.6, -0.6), 1.0, buttons=(True, True))
print(sink.devnode, flush=True)
for _ in range(6000):
    time.sleep(0.01)
"""


def test_sigterm_sends_neutral_before_the_device_goes():
    proc = subprocess.Popen(
        [sys.executable, "-c", CHILD.format(name=NAME)], stdout=subprocess.PIPE, text=True
    )
    try:
        node = proc.stdout.readline().strip()
        assert node.startswith("/dev/input/event")
        dev = evdev.InputDevice(node)
        assert axes_of(dev) == (19660, -19660, -19660)
        proc.send_signal(signal.SIGTERM)
        events = events_until_gone(dev)
        assert proc.wait(timeout=30) == 128 + signal.SIGTERM
    finally:
        proc.kill()
    assert last_axes(events) == (0, 0, 0)


# --------------------------------------------------------------------------------------------
# pyglet, through adr's own JoystickSource: what adr (and an SDL program) reads


def joystick_source():
    from adr.input import JoystickSource

    return retry(lambda: JoystickSource(NAME))


def read_settled(js, seconds=0.05):
    end = time.monotonic() + seconds
    u = None
    while time.monotonic() < end:
        _, u = js.read()
        time.sleep(0.005)
    return u


def test_pyglet_reads_back_what_was_sent(sink):
    js = joystick_source()
    try:
        assert js.axes == ("x", "y", "rz")
        rng = np.random.default_rng(7)
        commands = np.vstack([COMMANDS, rng.uniform(-1, 1, (20, 3))])
        for c in commands:
            buttons = tuple(bool(b) for b in rng.integers(0, 2, 4))
            sink.send(c, 1.0, buttons=buttons)
            u = read_settled(js)
            np.testing.assert_allclose(u, c, rtol=0, atol=0.5 * STEP + 1e-12)
            assert js.buttons == buttons
    finally:
        js.close()


def test_pyglet_sees_the_deadman_and_neutral_on_close():
    sink = UInputSink(name=NAME, buttons=2, deadman=0)
    js = joystick_source()
    try:
        sink.send((0.7, 0.2, -0.1), 1.0, buttons=(False, True))
        assert np.all(read_settled(js) == 0.0) and js.buttons == (False, True)
        sink.send((0.7, 0.2, -0.1), 1.1, buttons=(True, True))
        np.testing.assert_allclose(read_settled(js), (0.7, 0.2, -0.1), atol=0.5 * STEP + 1e-12)
        closer = threading.Thread(target=sink.close)
        closer.start()
        seen = []
        end = time.monotonic() + 10.0
        while time.monotonic() < end:
            _, u = js.read()
            if u is None:  # the device is gone
                break
            seen.append(u)
            time.sleep(0.002)
        closer.join()
        assert seen and np.all(seen[-1] == 0.0), seen[-3:]
    finally:
        js.close()
        sink.close()


# --------------------------------------------------------------------------------------------
# adr drive end to end: a stand-in stick (itself a uinput device) -> adr drive -> the virtual
# joystick, read back with evdev


def stand_in_stick():
    info = evdev.AbsInfo(value=0, min=-AXIS_MAX, max=AXIS_MAX, fuzz=0, flat=0, resolution=0)
    events = {
        evdev.ecodes.EV_ABS: [(code, info) for code in (ABS_X, ABS_Y, ABS_RZ)],
        evdev.ecodes.EV_KEY: [evdev.ecodes.BTN_TRIGGER, evdev.ecodes.BTN_THUMB],
    }
    return evdev.UInput(events, name="stand-in stick", vendor=0x1209, product=0x0002)


def move(stick, x, y, z, buttons, steps=40, seconds=0.8, start=(0.0, 0.0, 0.0)):
    """Glide the stand-in stick from `start` to (x, y, z) (as device values, Linux signs)."""
    for k in range(1, steps + 1):
        s = k / steps
        for code, a, b in zip((ABS_X, ABS_Y, ABS_RZ), start, (x, y, z)):
            stick.write(EV_ABS, code, round(a + (b - a) * s))
        for code, pressed in zip((evdev.ecodes.BTN_TRIGGER, evdev.ecodes.BTN_THUMB), buttons):
            stick.write(evdev.ecodes.EV_KEY, code, int(pressed))
        stick.syn()
        time.sleep(seconds / steps)


def test_adr_drive_from_a_joystick_to_the_virtual_joystick(tmp_path):
    from adr.output.uinput import axis_value
    from test_runtime_support import person_map

    remap = person_map()
    remap.save(tmp_path / "map.npz")
    stick = stand_in_stick()
    proc = subprocess.Popen(
        [
            sys.executable,
            "-m",
            "adr",
            "drive",
            "--map",
            str(tmp_path / "map.npz"),
            "--source",
            "joystick",
            "--device",
            "stand-in",
            "--output",
            "uinput",
            "--deadman",
            "1",
            "--buttons",
            "2",
            "--quiet",
        ],
        stderr=subprocess.PIPE,
        text=True,
    )
    try:
        # adr drive says where it sends once the virtual joystick exists (a slow guest may
        # take a minute to import numpy and scipy).
        watchdog = threading.Timer(180.0, proc.kill)  # never hang the guest's one run
        watchdog.start()
        started = proc.stderr.readline()
        watchdog.cancel()
        assert started.startswith("adr drive: joystick -> uinput"), started + proc.stderr.read()
        out = retry(
            lambda: next(
                evdev.InputDevice(p)
                for p in evdev.list_devices()
                if evdev.InputDevice(p).name == "adr remapped joystick"
            )
        )
        pose = (9830, -6553, 3277)  # device values: x 0.3 right, y 0.2 forward, twist 0.1
        move(stick, *pose, buttons=(True, True))  # deadman (button 1) held
        settle(out, 0.3)
        # What adr reads (pyglet's scaling, y flipped) and what the map makes of it.
        u = np.array([pose[0], -pose[1], pose[2]]) * (2.0 / (2 * AXIS_MAX))
        want = remap(u)
        assert axes_of(out) == (
            axis_value(want[0], 1),
            axis_value(want[1], -1),
            axis_value(want[2], 1),
        )
        assert sorted(out.active_keys()) == list(button_codes(2))  # buttons passed through
        move(stick, *pose, buttons=(True, False), steps=2, seconds=0.05, start=pose)
        settle(out, 0.3)
        assert axes_of(out) == (0, 0, 0)  # deadman released: exact neutral
        move(stick, *pose, buttons=(True, True), steps=2, seconds=0.05, start=pose)
        settle(out, 0.3)
        assert axes_of(out) != (0, 0, 0)
        proc.send_signal(signal.SIGTERM)
        events = events_until_gone(out)
        assert proc.wait(timeout=30) == 128 + signal.SIGTERM, proc.stderr.read()
        assert last_axes(events) == (0, 0, 0)
    finally:
        proc.kill()
        stick.close()
