"""adr tune's costs: one candidate's block, one GP proposal, and (``--full``) a whole run.

Run with ``python benches/bench_tune.py [--preset tremor] [--repeat 5] [--full]``. It simulates
the preset's training and baseline into a temporary study folder, then times
:func:`adr.tune.block.evaluate` (the defaults and random candidates of the space, the person
already warmed up, as in a search), :func:`adr.tune.search.propose` on 40 points, and with
``--full`` the ``adr tune`` command with its defaults on two workers. Prints a Markdown table of
medians of wall and CPU seconds (CPU includes the worker processes for the full run, so on a
shared machine CPU / workers is the better guide to the wall time on free cores).
"""

from __future__ import annotations

import argparse
import resource
import tempfile
import time
from pathlib import Path

import numpy as np

from adr.sim.presets import PRESETS, make_participant
from adr.task import TaskOptions, run_protocol
from adr.tune import space
from adr.tune.block import BlockSettings, evaluate, read_baseline
from adr.tune.search import propose


def cpu() -> float:
    """CPU seconds of this process and its finished children."""
    a, b = resource.getrusage(resource.RUSAGE_SELF), resource.getrusage(resource.RUSAGE_CHILDREN)
    return a.ru_utime + a.ru_stime + b.ru_utime + b.ru_stime


def timed(fn, repeat: int) -> tuple[float, float]:
    """Median wall and CPU seconds of ``repeat`` calls."""
    wall, used = [], []
    for _ in range(repeat):
        w, c = time.perf_counter(), cpu()
        fn()
        wall.append(time.perf_counter() - w)
        used.append(cpu() - c)
    return float(np.median(wall)), float(np.median(used))


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--preset", default="tremor", choices=sorted(PRESETS))
    ap.add_argument("--repeat", type=int, default=5)
    ap.add_argument("--full", action="store_true", help="also time a whole adr tune run")
    args = ap.parse_args()
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        folder = Path(tmp) / "P1"
        opts = TaskOptions(participant="P1", seed=0)
        for phase in ("training", "baseline"):
            run_protocol(folder, opts, make_participant(args.preset, seed=0), phase=phase)
        base = read_baseline(folder)
        person = PRESETS[args.preset]
        block = BlockSettings()
        evaluate(person, base, space.decode(space.defaults_point()), 1, block)  # warm-up
        rng = np.random.default_rng(0)
        cands = [space.decode(space.defaults_point())] + [
            space.decode(rng.random(len(space.DIMS))) for _ in range(args.repeat - 1)
        ]
        it = iter(cands)
        w, c = timed(lambda: evaluate(person, base, next(it), 1, block), len(cands))
        rows.append((f"one evaluation ({block.targets} targets, warmed up)", w, c))
        x = space.snap(rng.random((40, len(space.DIMS))))
        y = np.sin(3 * x[:, 0]) + x[:, 1]
        w, c = timed(lambda: propose(x, y, [], rng, space.snap), args.repeat)
        rows.append(("one GP proposal (40 points, 13 options)", w, c))
        if args.full:
            from adr.cli import main as adr

            out = Path(tmp) / "tuned"
            w, c = timed(lambda: adr(["tune", str(folder), "--out", str(out), "--quiet"]), 1)
            rows.append(("adr tune, defaults (budget 40, 2 workers)", w, c))
    print(f"| {args.preset} | wall (s) | CPU (s) |\n|---|---:|---:|")
    for name, w, c in rows:
        print(f"| {name} | {w:.2f} | {c:.2f} |")


if __name__ == "__main__":
    main()
