"""Runtime speed from Python: `Remapper.step` latency and `Remapper.run` throughput.

Run with ``python benches/bench_runtime.py`` (optionally ``--calls N --samples N``). Prints a
Markdown table with the machine it ran on, then the targets beside what was measured: one `step`
≤ 10 µs median, and `Remapper.run` ≥ 30 M samples/s for ADR_s with the guard (judged on the
process's CPU time over all its threads, which load from other processes does not inflate and
which a second core does not shrink; wall time beside it).
"""

from __future__ import annotations

import argparse
import os
import platform
import time

import numpy as np

import adr
from adr.example import synthetic_recording


def cpu_model() -> str:
    try:
        with open("/proc/cpuinfo", encoding="utf-8") as f:
            for line in f:
                if line.lower().startswith("model name"):
                    return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or platform.machine() or "unknown CPU"


#: The control loop's rate; the maps are built from a recording at the same rate.
RATE = 250.0


def live_signal(n: int, rate: float = RATE) -> tuple[np.ndarray, np.ndarray]:
    """A replay of the example person's play (reaches, rests, tremor bursts), n ticks at `rate`,
    starting at neutral so the interlock lets go at once."""
    xyz, _ = synthetic_recording(seconds=60.0, rate=rate, seed=7)
    reps = -(-n // len(xyz))
    rows = np.tile(xyz, (reps, 1))[:n]
    return np.ascontiguousarray(rows), np.arange(n) / rate


def step_latency(
    remap: adr.RemapSet, options: dict, xyz: np.ndarray, t: np.ndarray
) -> tuple[float, float, float]:
    """Median and 99th percentile of one `step` call (each call timed on its own, the timer's
    own cost taken off), and the mean per call of a plain loop of calls, all in µs."""
    r = adr.Remapper(remap, **options)
    step, clock = r.step, time.perf_counter_ns
    for u, ti in zip(xyz[:2000], t[:2000]):  # warm up
        step(u, ti)
    r.reset()
    rows, times = list(xyz), t.tolist()
    ns = np.empty(len(rows))
    for i in range(len(rows)):
        u, ti = rows[i], times[i]
        a = clock()
        step(u, ti)
        ns[i] = clock() - a
    # The timer's own cost, measured the same way, is taken off.
    overhead = np.median([-(clock() - clock()) for _ in range(10000)])
    ns -= overhead
    r.reset()
    a = time.perf_counter()
    for u, ti in zip(rows, times):
        step(u, ti)
    loop = (time.perf_counter() - a) / len(rows)
    return float(np.median(ns)) / 1e3, float(np.percentile(ns, 99)) / 1e3, loop * 1e6


def run_throughput(
    remap: adr.RemapSet, options: dict, xyz: np.ndarray, t: np.ndarray, repeats: int = 5
) -> tuple[float, float]:
    """Samples per second of `run` over the whole signal (median of `repeats` runs), by wall
    clock and by the process's CPU time over all threads (the code's speed on a busy machine)."""
    r = adr.Remapper(remap, **options)
    wall, cpu = [], []
    for _ in range(repeats):
        r.reset()
        a, b = time.perf_counter(), time.process_time()
        r.run(xyz, t)
        wall.append(len(t) / (time.perf_counter() - a))
        cpu.append(len(t) / (time.process_time() - b))
    return float(np.median(wall)), float(np.median(cpu))


def fault_share(remap: adr.RemapSet, options: dict, xyz: np.ndarray, t: np.ndarray) -> float:
    """Share of ticks the guard did not pass to the map (faults and interlock): a replay that
    the guard mostly refuses would time the fault path, not the runtime."""
    r = adr.Remapper(remap, **options)
    refused = 0
    for u, ti in zip(xyz, t):
        r.step(u, ti)
        refused += r.state.fault or r.state.interlocked
    return refused / len(t)


#: `Remapper.run` samples/s for ADR_s with the guard, and the median `step` in µs.
TARGET_RUN = 30e6
TARGET_STEP_US = 10.0


def main() -> None:
    ap = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    ap.add_argument("--calls", type=int, default=200_000, help="step calls timed per configuration")
    ap.add_argument("--samples", type=int, default=2_000_000, help="samples per run() call")
    args = ap.parse_args()

    # A map built from a 60 Hz recording has a speed bound that the same sensor noise at 250 Hz
    # exceeds (noise over a shorter tick is a faster move): most ticks would be refused.
    xyz, t = synthetic_recording(seconds=180.0, rate=RATE)
    maps = {lookup: adr.build_map(xyz, t, lookup=lookup) for lookup in ("nearest", "exact")}
    configs = [
        ("ADR_s + guard", dict(smoothing=True, guard=True)),
        ("1€ + guard", dict(smoothing="one_euro", guard=True)),
        ("low-pass + guard", dict(smoothing="lowpass", guard=True)),
        ("ADR + guard", dict(smoothing=False, guard=True)),
        ("ADR, no guard", dict(smoothing=False, guard=False)),
    ]
    live = live_signal(args.calls)
    replay = live_signal(args.samples)
    xyz_check, t_check = live_signal(15_000)

    load = f"; load average {os.getloadavg()[0]:.1f}" if hasattr(os, "getloadavg") else ""
    print(
        f"Machine: {cpu_model()}, {os.cpu_count()} logical cores{load}; Python {platform.python_version()}, "
        f"NumPy {np.__version__}, adr {adr.__version__}"
    )
    print(
        f"step: {args.calls:,} calls per row, each timed alone; run: {args.samples:,} samples per call, "
        f"median of 5; {RATE:.0f} Hz replay of the example person, maps built at the same rate"
    )
    print()
    print(
        "| runtime | lookup | step median (µs) | step p99 (µs) | step loop mean (µs) "
        "| run, wall (M samples/s) | run, CPU time (M samples/s) | run, CPU ns a sample "
        "| refused ticks |"
    )
    print("|---|---|---:|---:|---:|---:|---:|---:|---:|")
    measured: dict[tuple[str, str], tuple[float, float, float]] = {}
    for lookup, remap in maps.items():
        for name, options in configs:
            median, p99, loop = step_latency(remap, options, *live)
            wall, cpu = run_throughput(remap, options, *replay)
            refused = fault_share(remap, options, xyz_check, t_check)
            measured[name, lookup] = (median, wall, cpu)
            print(
                f"| {name} | {lookup} | {median:.2f} | {p99:.2f} | {loop:.2f} | {wall / 1e6:.1f} "
                f"| {cpu / 1e6:.1f} | {1e9 / cpu:.0f} | {refused:.1%} |"
            )
    print()
    print("| target | measured | target | met |")
    print("|---|---:|---:|:---:|")
    for lookup in maps:
        step, wall, cpu = measured["ADR_s + guard", lookup]
        met = "yes" if cpu >= TARGET_RUN else "**no**"
        print(
            f"| `Remapper.run`, ADR_s + guard, {lookup} (CPU; wall) "
            f"| {cpu / 1e6:.1f} M/s ({1e9 / cpu:.0f} ns a sample); {wall / 1e6:.1f} M/s "
            f"| ≥ {TARGET_RUN / 1e6:.0f} M/s ({1e9 / TARGET_RUN:.0f} ns) | {met} |"
        )
    worst = max(m[0] for m in measured.values())
    met = "yes" if worst <= TARGET_STEP_US else "**no**"
    print(
        f"| `step` median, slowest runtime | {worst:.2f} µs | ≤ {TARGET_STEP_US:.0f} µs | {met} |"
    )


if __name__ == "__main__":
    main()
