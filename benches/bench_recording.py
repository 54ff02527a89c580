"""Reading a recording: `read_recording` on a large CSV, against the careful line-by-line parse
it falls back to, and against the build it feeds.

Run with ``python benches/bench_recording.py`` (optionally ``--samples N --repeat N``). Prints a
Markdown table (medians of wall and CPU time). Target: 500,000 samples in ≤ 0.2 s.
"""

from __future__ import annotations

import argparse
import tempfile
import time
from pathlib import Path

import numpy as np

import adr
from adr import recording
from bench_runtime import cpu_model


def timed(fn, repeat: int) -> tuple[float, float]:
    """Median wall and CPU seconds of ``repeat`` calls."""
    wall, cpu = [], []
    for _ in range(repeat):
        w, c = time.perf_counter(), time.process_time()
        fn()
        wall.append(time.perf_counter() - w)
        cpu.append(time.process_time() - c)
    return float(np.median(wall)), float(np.median(cpu))


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--samples", type=int, default=500_000)
    ap.add_argument("--repeat", type=int, default=5)
    args = ap.parse_args()
    rng = np.random.default_rng(0)
    n = args.samples
    xyz = np.clip(rng.normal(0.0, 0.4, (n, 3)), -1, 1)
    t = np.arange(n) / 250.0
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "rec.csv"
        recording.write_recording(path, xyz, t)
        size = path.stat().st_size
        fast = timed(lambda: recording.read_recording(path), args.repeat)
        # The careful parse alone: what every read cost before the fast path.
        real = recording._parse_fast
        recording._parse_fast = lambda *a: None  # type: ignore[assignment]
        try:
            careful = timed(lambda: recording.read_recording(path), max(1, args.repeat // 2))
        finally:
            recording._parse_fast = real
        build = timed(lambda: adr.build_map(xyz, t), args.repeat)
    print(f"{n:,} samples, {size / 1e6:.1f} MB CSV; {cpu_model()}\n")
    print("| step | wall (median) | CPU (median) |")
    print("| --- | ---: | ---: |")
    print(f"| `read_recording` | {fast[0] * 1e3:.0f} ms | {fast[1] * 1e3:.0f} ms |")
    print(f"| careful line-by-line parse | {careful[0] * 1e3:.0f} ms | {careful[1] * 1e3:.0f} ms |")
    print(
        f"| `build_map` of the same samples | {build[0] * 1e3:.0f} ms | {build[1] * 1e3:.0f} ms |"
    )


if __name__ == "__main__":
    main()
