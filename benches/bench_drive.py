"""Drive latency: from an input event to the OSC message on the wire, over loopback at 1 kHz.

Three processes, as in use: a *device* process writes timestamped joystick events into a pipe at
1 kHz (on deadlines start + k / 1000, so the rate does not drift); the *drive* process (this one)
runs the real loop, :class:`adr.drive.Driver` with a Remapper (ADR_s) and an
:class:`adr.output.OscSink`, waiting on the pipe as it waits on a joystick's evdev node; a
*receiver* process reads a plain UDP socket with a 1 MiB buffer and notes when each message
arrived (the kernel's receive timestamp). Latency = arrival - the event's timestamp (both the
system clock of one machine).

Run with ``python benches/bench_drive.py`` (``--seconds 10 --rate 1000``). Prints a Markdown
table: per pace (the source's events; a fixed 1 kHz), the events written, the ticks (events
that arrive within one tick are read together), messages lost, and the median, p99 and max
latency. Targets: 0 lost, p99 ≤ 2 ms.
"""

from __future__ import annotations

import argparse
import multiprocessing as mp
import os
import select
import socket
import struct
import time

import numpy as np

import adr
from adr.drive import Driver
from adr.example import synthetic_recording
from adr.output import OscSink, decode_joy
from bench_runtime import cpu_model  # benches/ is on the path when run as a script

EVENT = struct.Struct("=dddd")  # t, x, y, z
SO_TIMESTAMPNS = getattr(socket, "SO_TIMESTAMPNS", 35)  # Linux


def device(fd: int, rate: float, seconds: float, ready, go) -> None:
    """Writes the example person's play as events at `rate` Hz, each stamped as it is sent."""
    xyz, _ = synthetic_recording(seconds=60.0, rate=rate)
    n = int(seconds * rate)
    ready.set()
    go.wait()
    start = time.monotonic()
    for k in range(n):
        deadline = start + k / rate
        while (now := time.monotonic()) < deadline:
            time.sleep(min(deadline - now, 5e-4))
        u = xyz[k % len(xyz)]
        os.write(fd, EVENT.pack(time.time(), *u))
    os.close(fd)


def receiver(sock: socket.socket, out, quiet: float) -> None:
    """Reads until the socket has been quiet for `quiet` s after the first message; notes the
    kernel's receive timestamp of each (SO_TIMESTAMPNS), so the receiver's own scheduling
    delays do not count."""
    sock.setsockopt(socket.SOL_SOCKET, SO_TIMESTAMPNS, 1)
    arrivals, seqs, stamps = [], [], []
    sock.settimeout(30.0)
    while True:
        try:
            data, anc, _, _ = sock.recvmsg(256, 64)
        except TimeoutError:
            break
        sec, nsec = next(
            struct.unpack("=qq", d[:16]) for lvl, kind, d in anc if kind == SO_TIMESTAMPNS
        )
        arrivals.append(sec + nsec * 1e-9)
        _, _, _, seq, t = decode_joy(data)
        seqs.append(seq)
        stamps.append(t)
        sock.settimeout(quiet)
    out.send((arrivals, seqs, stamps))


class PipeDevice:
    """An input source on a pipe of events: ``wait`` selects on it like a joystick's evdev node,
    ``read`` takes every pending event and returns the latest, with its own timestamp as t."""

    def __init__(self, fd: int) -> None:
        self.fd = fd
        self.events = 0
        self.finished = False
        self._buf = b""
        self._last: tuple[float, np.ndarray] = (time.time(), np.zeros(3))

    def wait(self, timeout: float) -> bool:
        return bool(select.select([self.fd], [], [], timeout)[0])

    def read(self) -> tuple[float, np.ndarray | None]:
        while select.select([self.fd], [], [], 0)[0]:
            chunk = os.read(self.fd, 65536)
            if not chunk:
                self.finished = True
                break
            self._buf += chunk
        n = len(self._buf) // EVENT.size
        if n:
            t, x, y, z = EVENT.unpack_from(self._buf, (n - 1) * EVENT.size)
            self._buf = self._buf[n * EVENT.size :]
            self.events += n
            self._last = (t, np.array([x, y, z]))
        return self._last

    def close(self) -> None:
        os.close(self.fd)


def run(remap: adr.RemapSet, pace: str, rate: float, seconds: float) -> dict:
    ctx = mp.get_context("fork")
    sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    sock.setsockopt(socket.SOL_SOCKET, socket.SO_RCVBUF, 1 << 20)
    sock.bind(("127.0.0.1", 0))
    port = sock.getsockname()[1]
    results, child_end = ctx.Pipe(duplex=False)
    rx = ctx.Process(target=receiver, args=(sock, child_end, 1.0))
    rx.start()  # before the event pipe exists, so it holds no end of it
    sock.close()
    rfd, wfd = os.pipe()
    ready, go = ctx.Event(), ctx.Event()
    dev = ctx.Process(target=device, args=(wfd, rate, seconds, ready, go))
    dev.start()
    ready.wait()
    os.close(wfd)  # the device process holds the only write end: its exit is the end of input
    source = PipeDevice(rfd)
    sink = OscSink("127.0.0.1", port, final_repeats=1)
    driver = Driver(
        adr.Remapper(remap, smoothing=True),
        source,
        sink,
        rate=rate if pace == "fixed" else None,
        max_rate=rate,
    )
    go.set()
    stats = driver.run()
    source.close()
    arrivals, seqs, stamps = results.recv()
    dev.join()
    rx.join()
    a, t = np.array(arrivals[:-1]), np.array(stamps[:-1])  # the last is the closing neutral
    ms = (a - t) * 1e3
    return {
        "pace": "source events (≤ 1 kHz)" if pace == "events" else f"fixed {rate:g} Hz",
        "ticks": stats.ticks,
        "lost": stats.ticks + 1 - len(set(seqs)),
        "events": source.events,
        "median": float(np.median(ms)),
        "p99": float(np.percentile(ms, 99)),
        "max": float(ms.max()),
    }


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seconds", type=float, default=10.0)
    ap.add_argument("--rate", type=float, default=1000.0)
    args = ap.parse_args()
    xyz, t = synthetic_recording(seconds=60.0)
    remap = adr.build_map(xyz, t)
    rows = [run(remap, pace, args.rate, args.seconds) for pace in ("events", "fixed")]
    print(f"drive latency, {args.seconds:g} s of events at {args.rate:g} Hz over loopback OSC")
    print(f"machine: {cpu_model()}, {os.cpu_count()} CPUs, load {os.getloadavg()[0]:.1f}")
    print()
    print("| pace | events | ticks | lost | median ms | p99 ms | max ms |")
    print("|---|---:|---:|---:|---:|---:|---:|")
    for r in rows:
        print(
            f"| {r['pace']} | {r['events']} | {r['ticks']} | {r['lost']} | "
            f"{r['median']:.3f} | {r['p99']:.3f} | {r['max']:.2f} |"
        )


if __name__ == "__main__":
    main()
