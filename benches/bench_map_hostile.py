"""How long, and how much memory, refusing a hostile map file takes.

Cases: a zip bomb (a small .npz holding a map and one deflated entry of zeros), a FIFO no one
writes to, and /dev/zero. Each load runs in a child process, timed, with its peak resident
memory; a load still running after --timeout seconds is killed and reported as a hang.

    python benches/bench_map_hostile.py [--bomb-gib 1] [--timeout 30]
"""

from __future__ import annotations

import argparse
import os
import subprocess
import sys
import tempfile
import time
import zipfile

import numpy as np

# The child caps its address space (a read without end fails instead of taking the machine)
# and prints its own peak resident memory after the outcome.
CHILD = """
import resource, sys
resource.setrlimit(resource.RLIMIT_AS, (8 * 2**30, 8 * 2**30))
import adr
try:
    adr.RemapSet.load(sys.argv[1])
    outcome = "loaded"
except Exception as e:
    outcome = f"{type(e).__name__}: {str(e)[:90]}"
print(resource.getrusage(resource.RUSAGE_SELF).ru_maxrss)
print(outcome)
"""


def make_bomb(folder: str, nbytes: int) -> str:
    import adr
    from adr.example import synthetic_recording

    path = os.path.join(folder, "bomb.npz")
    adr.build_map(*synthetic_recording(), resolution=40).save(path)
    with zipfile.ZipFile(path) as z:
        entries = {i.filename: z.read(i) for i in z.infolist()}
    with zipfile.ZipFile(path, "w") as z:
        for name, data in entries.items():
            z.writestr(name, data)
        info = zipfile.ZipInfo("zeros.npy")
        info.compress_type = zipfile.ZIP_DEFLATED
        with z.open(info, "w", force_zip64=True) as f:
            np.lib.format.write_array_header_1_0(
                f, {"descr": "<f8", "fortran_order": False, "shape": (nbytes // 8,)}
            )
            chunk = bytes(1 << 24)
            for _ in range(nbytes // len(chunk)):
                f.write(chunk)
    return path


def measure(path: str, timeout: float) -> tuple[float, float, str]:
    """Seconds, peak RSS in MiB, and the outcome of loading `path` in a child process."""
    start = time.perf_counter()
    try:
        proc = subprocess.run(
            [sys.executable, "-c", CHILD, path], capture_output=True, text=True, timeout=timeout
        )
    except subprocess.TimeoutExpired:
        return time.perf_counter() - start, float("nan"), f"hung: killed after {timeout:g} s"
    seconds = time.perf_counter() - start
    lines = proc.stdout.strip().splitlines()
    if len(lines) < 2:
        return seconds, float("nan"), (proc.stderr.strip().splitlines() or ["?"])[-1][:100]
    return seconds, int(lines[0]) / 1024, lines[1][:100]


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--bomb-gib", type=float, default=1.0, help="zeros in the bomb (GiB)")
    ap.add_argument("--timeout", type=float, default=30.0)
    args = ap.parse_args()
    with tempfile.TemporaryDirectory() as folder:
        bomb = make_bomb(folder, int(args.bomb_gib * 2**30))
        fifo = os.path.join(folder, "fifo.npz")
        os.mkfifo(fifo)
        cases = [
            (
                f"zip bomb ({os.path.getsize(bomb) / 2**20:.1f} MiB file, {args.bomb_gib:g} GiB)",
                bomb,
            ),
            ("FIFO", fifo),
            ("/dev/zero", "/dev/zero"),
        ]
        print(f"{'case':<40} {'seconds':>8} {'peak MiB':>9}  outcome")
        for name, path in cases:
            seconds, mib, outcome = measure(path, args.timeout)
            print(f"{name:<40} {seconds:8.2f} {mib:9.0f}  {outcome}")


if __name__ == "__main__":
    main()
