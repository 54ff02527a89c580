"""Output sinks: the virtual joystick's events against a fake writer, the OSC encoding against
python-osc's decoder, and exact neutral on every stop path (fault, deadman, close, exit, SIGTERM,
Ctrl-C) through real UDP sockets and real processes."""

import os
import signal
import socket
import subprocess
import sys
import textwrap
import time

import numpy as np
import pytest
from pythonosc.osc_message import OscMessage

import adr
from adr.output import (
    OscSink,
    OutputSink,
    PrintSink,
    UInputSink,
    UInputUnavailable,
    decode_joy,
    encode_joy,
    open_output,
    parse_output,
)
from adr.output.uinput import ABS_RZ, ABS_X, ABS_Y, EV_ABS, EV_KEY, button_codes
from test_runtime_support import person_map, released

SYN = ("syn",)


class FakeWriter:
    """Records what a sink writes, as evdev.UInput would receive it."""

    def __init__(self):
        self.events = []
        self.closed = False

    def write(self, etype, code, value):
        assert not self.closed, "write after close"
        self.events.append((etype, code, value))

    def syn(self):
        self.events.append(SYN)

    def close(self):
        self.closed = True

    def take(self):
        out, self.events = self.events, []
        return out


def uinput(**kw):
    w = FakeWriter()
    return UInputSink(writer=w, **kw), w


# --------------------------------------------------------------------------------------------
# UInputSink against a fake writer


@pytest.mark.parametrize(
    "command, want",
    [
        # hand-worked: value = round(c * 32767), ABS_Y carries -y
        ((1.0, 1.0, 1.0), (32767, -32767, 32767)),
        ((-1.0, -1.0, -1.0), (-32767, 32767, -32767)),
        ((0.25, 0.5, -0.75), (8192, -16384, -24575)),  # 8191.75, 16383.5 (to even), 24575.25
        ((1e-4, -1e-4, 2e-5), (3, 3, 1)),  # 3.2767, 0.65534: small commands survive
        ((3.0, -7.0, 1.5), (32767, 32767, 32767)),  # clipped to U first
    ],
)
def test_axes_are_scaled_to_32767_with_y_flipped(command, want):
    sink, w = uinput()
    sink.send(command, 1.0)
    events = w.take()
    assert events[-1] == SYN
    got = {code: v for (etype, code, v) in events[:-1] if etype == EV_ABS}
    assert got == dict(zip((ABS_X, ABS_Y, ABS_RZ), want))


def test_only_changes_are_written_and_nothing_when_nothing_changes():
    sink, w = uinput()
    sink.send((0.5, 0.0, 0.0), 1.0)
    assert w.take() == [(EV_ABS, ABS_X, 16384), SYN]
    sink.send((0.5, 0.0, 0.0), 1.001)
    assert w.take() == []
    sink.send((0.5, 0.1, 0.0), 1.002)
    assert w.take() == [(EV_ABS, ABS_Y, -3277), SYN]


def test_a_two_axis_command_has_no_twist():
    sink, w = uinput()
    sink.send((0.1, 0.2, 0.9), 1.0)
    sink.send((0.1, 0.2), 1.01)
    assert w.take()[-2:] == [(EV_ABS, ABS_RZ, 0), SYN]


def test_buttons_pass_through_in_order_and_extra_buttons_are_ignored():
    sink, w = uinput(buttons=3)
    codes = button_codes(3)
    assert codes == (0x120, 0x121, 0x122)
    sink.send((0, 0, 0), 1.0, buttons=(True, False, True, True, True))
    assert w.take() == [(EV_KEY, 0x120, 1), (EV_KEY, 0x122, 1), SYN]
    sink.send((0, 0, 0), 1.1, buttons=(False,))  # fewer buttons: the rest are released
    assert w.take() == [(EV_KEY, 0x120, 0), (EV_KEY, 0x122, 0), SYN]


def test_button_codes_go_on_to_the_trigger_happy_range():
    codes = button_codes(20)
    assert codes[15] == 0x12F and codes[16] == 0x2C0 and codes[19] == 0x2C3
    assert list(codes) == sorted(codes)  # button i reads back as button i
    with pytest.raises(ValueError, match="buttons must be 1 to 56"):
        button_codes(0)


def test_deadman_released_means_neutral_held_means_the_command():
    sink, w = uinput(deadman=1)
    sink.send((0.5, 0.5, 0.5), 1.0, buttons=(False, False))
    assert [e for e in w.take() if e[0] == EV_ABS] == []  # still neutral
    sink.send((0.5, 0.5, 0.5), 1.1, buttons=(False, True))
    assert [e for e in w.take() if e[0] == EV_ABS] == [
        (EV_ABS, ABS_X, 16384),
        (EV_ABS, ABS_Y, -16384),
        (EV_ABS, ABS_RZ, 16384),
    ]
    sink.send((0.5, 0.5, 0.5), 1.2, buttons=(False, False))  # let go: back to exact neutral
    assert [e for e in w.take() if e[0] == EV_ABS] == [
        (EV_ABS, ABS_X, 0),
        (EV_ABS, ABS_Y, 0),
        (EV_ABS, ABS_RZ, 0),
    ]
    sink.send((0.5, 0.5, 0.5), 1.3)  # a source without buttons: the deadman is not held
    assert [e for e in w.take() if e[0] == EV_ABS] == []


def test_close_sends_exact_neutral_releases_buttons_then_closes_the_device():
    sink, w = uinput(buttons=2)
    sink.send((0.3, -0.2, 0.1), 1.0, buttons=(True, True))
    w.take()
    sink.close()
    assert w.take() == [
        (EV_ABS, ABS_X, 0),
        (EV_ABS, ABS_Y, 0),
        (EV_ABS, ABS_RZ, 0),
        (EV_KEY, 0x120, 0),
        (EV_KEY, 0x121, 0),
        SYN,
    ]
    assert w.closed
    sink.close()  # again: nothing more
    assert w.take() == []
    with pytest.raises(RuntimeError, match="closed"):
        sink.send((0.1, 0.1, 0.1), 2.0)


def test_with_block_closes_to_neutral_when_the_body_raises():
    w = FakeWriter()
    with pytest.raises(KeyboardInterrupt):
        with UInputSink(writer=w) as sink:
            sink.send((0.4, 0.4, 0.4), 1.0)
            raise KeyboardInterrupt
    assert w.events[-4:] == [(EV_ABS, ABS_X, 0), (EV_ABS, ABS_Y, 0), (EV_ABS, ABS_RZ, 0), SYN]
    assert w.closed


def test_non_finite_command_is_exact_neutral():
    sink, w = uinput()
    sink.send((0.4, 0.4, 0.4), 1.0)
    w.take()
    sink.send((0.4, float("nan"), 0.4), 1.01)
    assert [v for (_, _, v) in w.take()[:-1]] == [0, 0, 0]


def test_bad_command_shape_and_deadman_are_refused():
    sink, _ = uinput()
    with pytest.raises(ValueError, match="2 or 3 values"):
        sink.send((0.1,), 1.0)
    with pytest.raises(ValueError, match="deadman"):
        UInputSink(writer=FakeWriter(), deadman=-1)


def test_guard_fault_sends_exact_neutral_though_the_runtime_holds_its_output():
    r = adr.Remapper(person_map())
    t = released(r, rate=100.0)
    sink, w = uinput()
    for k in range(1, 30):  # ease out to a pose
        u = np.array([0.4, 0.2, 0.1]) * k / 29
        sink.send(r.step(u, t + k * 0.01), t + k * 0.01, r.state)
    w.take()
    t += 0.30
    held = r.step(None, t)  # a dropout: the guard holds the last output, decaying
    assert r.state.fault and np.all(np.abs(held[:2]) > 0.01)
    sink.send(held, t, r.state)
    assert [v for (_, _, v) in w.take()[:-1]] == [0, 0, 0]


def test_missing_uinput_says_how_to_enable_it(tmp_path):
    with pytest.raises(UInputUnavailable) as e:
        UInputSink(path=str(tmp_path / "uinput"))
    msg = str(e.value)
    assert "does not exist" in msg
    assert "modprobe uinput" in msg
    assert 'KERNEL=="uinput", TAG+="uaccess"' in msg


def test_sinks_follow_the_protocol():
    sink, _ = uinput()
    assert isinstance(sink, OutputSink)
    with OscSink("127.0.0.1", 9) as osc:
        assert isinstance(osc, OutputSink)


# --------------------------------------------------------------------------------------------
# OSC


def test_encoding_is_read_by_python_osc():
    data = encode_joy(0.25, -0.5, 1.0, 41, 12345.678901234)
    m = OscMessage(data)
    assert m.address == "/adr/joy"
    x, y, z, seq, t = m.params
    assert (x, y, z, seq) == (0.25, -0.5, 1.0, 41)
    assert t == 12345.678901234  # a double: a monotonic clock keeps its microseconds
    assert decode_joy(data) == (0.25, -0.5, 1.0, 41, 12345.678901234)
    assert len(data) % 4 == 0


def test_float32_rounding_and_sequence_wrap():
    m = OscMessage(encode_joy(0.1, 0.2, 0.3, 2**31 + 5, 0.0))
    assert m.params[:3] == [float(np.float32(v)) for v in (0.1, 0.2, 0.3)]
    assert m.params[3] == 5


def test_decode_refuses_other_datagrams():
    with pytest.raises(ValueError, match="not an /adr/joy"):
        decode_joy(b"/other\0\0,f\0\0" + b"\0" * 4)


@pytest.fixture
def receiver():
    s = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    s.setsockopt(socket.SOL_SOCKET, socket.SO_RCVBUF, 1 << 20)
    s.bind(("127.0.0.1", 0))
    s.settimeout(5.0)
    yield s
    s.close()


def drain(sock, quiet=0.3):
    """Every datagram until the socket has been quiet for `quiet` seconds, decoded."""
    out = []
    sock.settimeout(quiet)
    try:
        while True:
            out.append(decode_joy(sock.recv(256)))
    except TimeoutError:
        return out


def test_osc_sink_gates_and_closes_with_repeated_neutral(receiver):
    port = receiver.getsockname()[1]
    sink = OscSink("127.0.0.1", port, deadman=0)
    sink.send((0.5, 0.25, -0.5), 1.0, buttons=(True,))
    sink.send((0.5, 0.25, -0.5), 1.5, buttons=(False,))
    sink.send((0.5, float("inf"), -0.5), 2.0, buttons=(True,))
    sink.close()
    got = drain(receiver)
    assert got == [
        (0.5, 0.25, -0.5, 0, 1.0),
        (0.0, 0.0, 0.0, 1, 1.5),
        (0.0, 0.0, 0.0, 2, 2.0),
        (0.0, 0.0, 0.0, 3, 2.0),
        (0.0, 0.0, 0.0, 4, 2.0),
        (0.0, 0.0, 0.0, 5, 2.0),
    ]


def test_osc_sink_keeps_going_when_nobody_listens():
    s = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    s.bind(("127.0.0.1", 0))
    port = s.getsockname()[1]
    s.close()  # nothing listens there now: ICMP port unreachable comes back
    with OscSink("127.0.0.1", port) as sink:
        for k in range(20):
            sink.send((0.1, 0.1, 0.1), k * 0.01)
        assert sink.sent == 20


def test_osc_bad_host_and_port_are_clear_errors():
    with pytest.raises(ValueError, match="cannot resolve OSC host"):
        OscSink("no-such-host.invalid", 9000)
    with pytest.raises(ValueError, match="port must be 1 to 65535"):
        OscSink("127.0.0.1", 0)


def test_output_specs():
    assert parse_output("uinput") == ("uinput", None, None)
    assert parse_output("osc://127.0.0.1:9000") == ("osc", "127.0.0.1", 9000)
    assert parse_output("osc://[::1]:9000") == ("osc", "::1", 9000)
    for bad in ("osc://host", "osc://host:0", "osc://host:70000", "udp://h:1", "osc://h:1/x"):
        with pytest.raises(ValueError, match="osc://"):
            parse_output(bad)
    sink = open_output("osc://localhost:9", deadman=2)
    assert isinstance(sink, OscSink) and sink.deadman == 2
    sink.close()


def test_print_sink_prints_what_a_device_would_get(capsys):
    sink = PrintSink(deadman=0)
    sink.send((0.5, -0.25, 0.125), 1.5, buttons=(True, False))
    sink.send((0.5, -0.25, 0.125), 1.6, buttons=(False, False))
    sink.close()
    assert capsys.readouterr().out.splitlines() == [
        "1.500000 +0.500000 -0.250000 +0.125000 10",
        "1.600000 +0.000000 +0.000000 +0.000000 00",
        "1.600000 +0.000000 +0.000000 +0.000000 -",
    ]


# --------------------------------------------------------------------------------------------
# Neutral at process exit: real processes, a real socket

CHILD = """
import sys, time
from adr.output import OscSink
sink = OscSink("127.0.0.1", {port})
for k in range(5):
    sink.send((0.5, 0.5, 0.5), k * 0.01)
print("ready", flush=True)
{then}
"""


def child(port, then):
    script = textwrap.dedent(CHILD).format(port=port, then=textwrap.dedent(then))
    return subprocess.Popen(
        [sys.executable, "-c", script],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        env={**os.environ, "PYTHONUNBUFFERED": "1"},
        # A runner started in the background inherits SIGINT ignored, and Python then installs
        # no KeyboardInterrupt handler: give the child the default, as a terminal would.
        preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL),
    )


def wait_ready(proc):
    assert proc.stdout.readline().strip() == "ready", proc.stderr.read()


def ends_neutral(got):
    assert len(got) >= 6, got
    assert got[4][:3] == (0.5, 0.5, 0.5)
    assert all(m[:3] == (0.0, 0.0, 0.0) for m in got[5:])
    assert [m[3] for m in got] == list(range(len(got)))  # none lost, none reordered


def test_exit_without_close_sends_neutral(receiver):
    proc = child(receiver.getsockname()[1], "pass")
    wait_ready(proc)
    assert proc.wait(timeout=60) == 0
    ends_neutral(drain(receiver))


def test_sigterm_sends_neutral_and_exits_143(receiver):
    proc = child(receiver.getsockname()[1], "time.sleep(60)")
    wait_ready(proc)
    proc.send_signal(signal.SIGTERM)
    assert proc.wait(timeout=30) == 128 + signal.SIGTERM
    ends_neutral(drain(receiver))


def test_sigterm_hands_over_to_an_earlier_handler(receiver):
    own = "import signal, sys\nsignal.signal(signal.SIGTERM, lambda s, f: sys.exit(7))\n"
    script = own + textwrap.dedent(CHILD).format(
        port=receiver.getsockname()[1], then="time.sleep(60)"
    )
    proc = subprocess.Popen(
        [sys.executable, "-c", script], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True
    )
    wait_ready(proc)
    proc.send_signal(signal.SIGTERM)
    assert proc.wait(timeout=30) == 7  # the program's own handler still decides the exit
    ends_neutral(drain(receiver))


def test_ctrl_c_sends_neutral(receiver):
    proc = child(receiver.getsockname()[1], "time.sleep(60)")
    wait_ready(proc)
    time.sleep(0.1)
    proc.send_signal(signal.SIGINT)
    proc.wait(timeout=30)
    assert "KeyboardInterrupt" in proc.stderr.read()
    ends_neutral(drain(receiver))
