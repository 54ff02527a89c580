"""`adr drive`: the pace (drift-free fixed rate, event pace with a cap), context switching, and
OSC end to end on 127.0.0.1 through a plain socket: at 1 kHz for 10 s, the values received are
the Remapper's outputs tick for tick, none is lost, and the last message is neutral."""

import os
import signal
import socket
import subprocess
import sys
import threading
import time

import numpy as np
import pytest

import adr
from adr.drive import Driver, FixedRate
from adr.drive.cli import _docstring_args, runtime_arguments
from adr.drive.loop import EventPace
from adr.input import ReplaySource
from adr.output import OscSink, PrintSink, decode_joy
from test_runtime_support import person_map


class FakeClock:
    def __init__(self, t=100.0):
        self.t = t
        self.sleeps = []

    def __call__(self):
        return self.t

    def sleep(self, s):
        assert s >= 0
        self.sleeps.append(s)
        self.t += s


# --------------------------------------------------------------------------------------------
# Pace


def test_fixed_rate_keeps_its_deadlines_however_long_the_ticks_take():
    clock = FakeClock()
    pace = FixedRate(250.0, clock=clock, sleep=clock.sleep)
    rng = np.random.default_rng(1)
    starts = []
    for _ in range(2000):
        pace.wait()
        starts.append(clock.t)
        clock.t += rng.uniform(0.0, 0.0039)  # work shorter than the 4 ms period
    k = np.arange(2000)
    np.testing.assert_allclose(np.array(starts), 100.0 + k / 250.0, rtol=0, atol=1e-9)
    assert pace.late == 0


def test_fixed_rate_skips_missed_deadlines_instead_of_bunching_up():
    clock = FakeClock(0.0)
    pace = FixedRate(100.0, clock=clock, sleep=clock.sleep)
    pace.wait()  # t = 0
    clock.t += 0.035  # a stall of 3.5 periods
    pace.wait()  # deadlines 0.01, 0.02 are gone; tick at once, on the grid from 0.03
    assert clock.t == pytest.approx(0.035) and pace.late == 2
    pace.wait()
    assert clock.t == pytest.approx(0.04)  # back on the grid start + k / rate


@pytest.mark.parametrize("bad", [0.0, -5.0, 1001.0, float("nan")])
def test_fixed_rate_out_of_range_is_refused(bad):
    with pytest.raises(ValueError, match="at most 1000"):
        FixedRate(bad)


class WaitSource:
    """Events at given clock times; wait() jumps the fake clock to the next one."""

    def __init__(self, clock, events):
        self.clock, self.events = clock, list(events)

    def wait(self, timeout):
        nxt = next((e for e in self.events if e > self.clock.t), None)
        if nxt is None or nxt - self.clock.t > timeout:
            self.clock.t += timeout
            return False
        self.clock.t = nxt
        return True


def test_event_pace_follows_events_caps_the_rate_and_keeps_alive():
    clock = FakeClock(0.0)
    # a burst every 0.1 ms (ten times the cap) for 5 ms, then a quiet spell, then one event
    events = [0.0001 * i for i in range(1, 50)] + [0.5]
    pace = EventPace(
        WaitSource(clock, events), max_rate=1000.0, keepalive=0.05, clock=clock, sleep=clock.sleep
    )
    ticks = []
    while clock.t < 0.6:
        pace.wait()
        ticks.append(clock.t)
    ticks = np.array(ticks)
    for start in np.arange(0.0, 0.6, 0.0005):  # in any window: at most rate * window + burst
        n = np.count_nonzero((ticks >= start) & (ticks < start + 0.005))
        assert n <= 5 + 2
    assert np.diff(ticks).max() <= 0.05 + 1e-12  # never quieter than the keepalive
    assert any(abs(t - 0.5) < 1e-12 for t in ticks)  # the late event is a tick at once


def test_event_pace_does_not_carry_one_delay_over_to_later_events():
    clock = FakeClock(0.0)
    events = [0.001 * k for k in range(1, 200)]  # exactly at the cap
    pace = EventPace(
        WaitSource(clock, events), max_rate=1000.0, keepalive=0.05, clock=clock, sleep=clock.sleep
    )
    lag = []
    for k in range(150):
        pace.wait()
        lag.append(clock.t - max([0.0] + [e for e in events if e <= clock.t + 1e-12]))
        clock.t += 0.0035 if k == 20 else 0.0001  # one tick takes 3.5 ms
    assert max(lag[30:]) < 1e-9  # a few ticks later every event is a tick at once again


# --------------------------------------------------------------------------------------------
# The loop


class ListSource:
    """Samples and buttons from lists; finished after the last."""

    def __init__(self, samples, buttons=None):
        self.samples = list(samples)
        self.button_rows = list(buttons) if buttons is not None else None
        self.i = -1

    def read(self):
        self.i += 1
        t, u = self.samples[self.i]
        return t, u

    @property
    def buttons(self):
        return self.button_rows[self.i] if self.button_rows else ()

    @property
    def finished(self):
        return self.i >= len(self.samples) - 1

    def close(self):
        pass


class ListSink(PrintSink):
    def __init__(self, **kw):
        self.got = []
        super().__init__(stream=open(os.devnull, "w"), **kw)

    def _emit(self, command, t, buttons):
        self.got.append((command, t, buttons))


def test_context_button_switches_to_the_next_context_on_each_press():
    maps = {"home": person_map(), "street": person_map(lookup="nearest")}
    r = adr.Remapper(maps)
    n = 12
    samples = [(k * 0.01, np.zeros(3)) for k in range(n)]
    pressed = [False] * n
    pressed[3] = pressed[4] = pressed[5] = True  # one press, held three ticks
    pressed[8] = True  # a second press
    sink = ListSink()
    contexts = []
    d = Driver(
        r,
        ListSource(samples, [(False, p) for p in pressed]),
        sink,
        context_button=1,
        switch_seconds=0.0,
    )
    for _ in range(n):
        d.pace.wait = lambda: None
        d.tick()
        contexts.append(r.state.context)
    assert contexts == ["home"] * 3 + ["street"] * 5 + ["home"] * 4
    assert d.stats.switches == 2
    assert sink.got[3][2] == (False, True)  # the buttons reached the sink


def test_run_ends_with_the_source_and_closes_the_sink_to_neutral():
    r = adr.Remapper(person_map(), guard=False)
    u = np.array([0.3, 0.2, 0.1])
    sink = ListSink()
    stats = Driver(r, ListSource([(k * 0.01, u) for k in range(5)]), sink, rate=1000.0).run()
    assert stats.ticks == 5 and sink.closed
    assert sink.got[-1][0] == (0.0, 0.0, 0.0)
    np.testing.assert_array_equal(sink.got[-2][0], person_map()(u))


def test_docstring_options_are_the_remappers():
    names = [n for n, _, _ in runtime_arguments()]
    assert "smoothing" in names and "guard" in names and "context" not in names
    helps = _docstring_args(adr.Remapper.__doc__)
    assert all(helps.get(n) for n in names), [n for n in names if not helps.get(n)]


# --------------------------------------------------------------------------------------------
# OSC end to end on 127.0.0.1


class Receiver(threading.Thread):
    """A plain UDP socket with a 1 MiB receive buffer, reading until it is stopped."""

    def __init__(self):
        super().__init__(daemon=True)
        self.sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        self.sock.setsockopt(socket.SOL_SOCKET, socket.SO_RCVBUF, 1 << 20)
        self.sock.bind(("127.0.0.1", 0))
        self.sock.settimeout(0.2)
        self.port = self.sock.getsockname()[1]
        self.got = []
        self.arrival = []
        self._done = threading.Event()

    def run(self):
        while not self._done.is_set():
            try:
                data = self.sock.recv(256)
            except TimeoutError:
                continue
            self.arrival.append(time.monotonic())
            self.got.append(decode_joy(data))

    def finish(self, quiet=0.5):
        """Stop once nothing has arrived for `quiet` seconds."""
        n = -1
        while n != len(self.got):
            n = len(self.got)
            time.sleep(quiet)
        self._done.set()
        self.join()
        self.sock.close()
        return self.got


def one_khz_recording(seconds=10.0, seed=3):
    """A smooth wander through the reach at 1 kHz, with a 0.4 s dropout (NaN) in the middle."""
    rng = np.random.default_rng(seed)
    n = int(seconds * 1000)
    t = 50.0 + np.arange(n) / 1000.0
    phase = rng.uniform(0, 2 * np.pi, 3)
    xyz = np.column_stack(
        [0.5 * np.sin(2 * np.pi * f * (t - t[0]) + p) for f, p in zip((0.3, 0.23, 0.17), phase)]
    )
    xyz *= np.minimum(1.0, (t - t[0]) / 2.0)[:, None]  # start at neutral: no interlock wait
    xyz[n // 2 : n // 2 + 400] = np.nan
    return xyz, t


def test_osc_end_to_end_at_1khz_for_10s_is_the_remapper_tick_for_tick():
    xyz, t = one_khz_recording()
    options = dict(smoothing=True)
    rx = Receiver()
    rx.start()
    source = ReplaySource((xyz, t), realtime=False)
    sink = OscSink("127.0.0.1", rx.port)
    stats = Driver(adr.Remapper(person_map(), **options), source, sink, rate=1000.0).run()
    got = rx.finish()

    n = len(t)
    assert stats.ticks == n
    assert len(got) == n + sink.final_repeats  # none lost
    assert [m[3] for m in got] == list(range(len(got)))  # in order
    # What the runtime delivers, tick by tick, and exact neutral where the guard faulted.
    r = adr.Remapper(person_map(), **options)
    want = np.zeros((n, 3))
    faults = np.zeros(n, bool)
    for i in range(n):
        out = r.step(xyz[i], t[i])
        faults[i] = r.state.fault
        want[i] = 0.0 if r.state.fault else out
    assert faults.sum() >= 300 and np.abs(want).max() > 0.5  # the dropout and real motion
    recv = np.array([m[:3] for m in got[:n]])
    np.testing.assert_array_equal(recv, want.astype(np.float32).astype(np.float64))
    np.testing.assert_array_equal(np.array([m[4] for m in got[:n]]), t)
    assert all(m[:3] == (0.0, 0.0, 0.0) for m in got[n:])  # closing: neutral last
    # The loop kept its 1 kHz on average (drift-free deadlines; stalls are skipped, counted).
    assert stats.seconds == pytest.approx((n - 1 + stats.late) / 1000.0, abs=0.05)


# --------------------------------------------------------------------------------------------
# The command


def adr_cmd(*args, **kw):
    return subprocess.run(
        [sys.executable, "-m", "adr", *args], capture_output=True, text=True, timeout=120, **kw
    )


@pytest.fixture(scope="module")
def map_file(tmp_path_factory):
    path = tmp_path_factory.mktemp("drive") / "map.npz"
    person_map().save(path)
    return path


def test_dry_run_prints_the_commands_and_ends_neutral(map_file):
    p = adr_cmd(
        "drive",
        "--map",
        str(map_file),
        "--source",
        "replay",
        "--dry-run",
        "--seconds",
        "1",
        "--quiet",
    )
    assert p.returncode == 0, p.stderr
    lines = p.stdout.splitlines()
    assert len(lines) > 30  # the example recording's 60 Hz for a second
    values = np.array([[float(v) for v in line.split()[:4]] for line in lines])
    assert np.abs(values[:-1, 1:]).max() > 0.1
    assert np.all(values[-1, 1:] == 0.0)
    assert "sent neutral and closed" in p.stderr


def test_usage_errors_exit_2(map_file):
    p = adr_cmd("drive", "--map", str(map_file), "--source", "replay")
    assert p.returncode == 2 and "--output uinput" in p.stderr
    p = adr_cmd("drive", "--map", str(map_file), "--source", "replay", "--output", "udp://x:1")
    assert p.returncode == 2 and "osc://HOST:PORT" in p.stderr
    p = adr_cmd(
        "drive", "--map", str(map_file), "--source", "replay", "--dry-run", "--rate", "5000"
    )
    assert p.returncode == 2 and "at most 1000" in p.stderr


@pytest.mark.skipif(os.path.exists("/dev/uinput"), reason="this machine has uinput")
def test_missing_uinput_exits_1_and_says_how_to_enable_it(map_file):
    p = adr_cmd("drive", "--map", str(map_file), "--source", "replay", "--output", "uinput")
    assert p.returncode == 1
    assert "adr drive: error:" in p.stderr and "modprobe uinput" in p.stderr
    assert 'TAG+="uaccess"' in p.stderr


def test_missing_joystick_exits_1_and_suggests_another_source(map_file):
    p = adr_cmd(
        "drive",
        "--map",
        str(map_file),
        "--device",
        "no such stick",
        "--dry-run",
        env={**os.environ, "DISPLAY": ""},
    )
    assert p.returncode == 1, p.stderr
    assert "adr drive: error:" in p.stderr and "--source mouse" in p.stderr


@pytest.mark.parametrize("sig, code", [(signal.SIGTERM, 128 + signal.SIGTERM), (signal.SIGINT, 0)])
def test_sigterm_or_ctrl_c_to_adr_drive_sends_neutral_last(map_file, sig, code):
    rx = Receiver()
    rx.start()
    proc = subprocess.Popen(
        [
            sys.executable,
            "-m",
            "adr",
            "drive",
            "--map",
            str(map_file),
            "--source",
            "replay",
            "--output",
            f"osc://127.0.0.1:{rx.port}",
            "--rate",
            "200",
        ],
        stderr=subprocess.PIPE,
        text=True,
        # as from a terminal: a runner started in the background would pass SIGINT ignored
        preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL),
    )
    deadline = time.monotonic() + 60
    while time.monotonic() < deadline and not (
        len(rx.got) > 20 and any(abs(m[0]) > 0.05 for m in rx.got)
    ):
        time.sleep(0.05)
    proc.send_signal(sig)
    assert proc.wait(timeout=30) == code, proc.stderr.read()
    got = rx.finish()
    assert len(got) > 20 and any(abs(m[0]) > 0.05 for m in got)
    assert got[-1][:3] == (0.0, 0.0, 0.0)
    assert [m[3] for m in got] == list(range(len(got)))


def test_mouse_source_opens_its_window_and_ticks_while_quiet(map_file, x_display):
    p = adr_cmd(
        "drive",
        "--map",
        str(map_file),
        "--source",
        "mouse",
        "--dry-run",
        "--seconds",
        "1",
        "--quiet",
        env={**os.environ, "DISPLAY": x_display},
    )
    assert p.returncode == 0, p.stderr
    lines = p.stdout.splitlines()
    assert len(lines) >= 10  # the 50 ms keepalive: a tick at least 20 times a second
    assert all(line.split()[1:4] == ["+0.000000"] * 3 for line in lines)  # mouse at rest
