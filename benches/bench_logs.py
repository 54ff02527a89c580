"""Reading the task's logs: ``ticks.csv`` and ``trials.csv`` as the task reads them (strict,
for a resume or ``adr build``) and as the analysis reads them (``load_study``, bad rows left
out), on a study folder written by the task's own writer.

Run with ``python benches/bench_logs.py`` (optionally ``--trials N --ticks N --repeat N``).
Prints a Markdown table of medians (wall and CPU time).
"""

from __future__ import annotations

import argparse
import tempfile
from pathlib import Path

import numpy as np

from adr.analysis.load import load_study
from adr.task import logs
from adr.task.targets import grid
from bench_recording import timed
from bench_runtime import cpu_model


def write_logs(folder: Path, n_trials: int, ticks_per_trial: int, seed: int = 0) -> None:
    """``n_trials`` trials spread over the baseline and the remapped phases."""
    rng = np.random.default_rng(seed)
    phases = [("baseline", "noADR"), ("ADR", "ADR"), ("ADR_s", "ADR_s")]
    g = grid()
    with logs.LogWriter(folder) as w:
        for k in range(n_trials):
            phase, cond = phases[k * len(phases) // n_trials]
            tid = int(rng.integers(len(g)))
            key = logs.TrialKey("P01", phase, cond, k, tid, tuple(g[tid].tolist()))
            raw = np.clip(rng.normal(0, 0.4, (ticks_per_trial, 3)), -1, 1)
            ticks = [
                (10.0 + j / 60, raw[j].tolist(), raw[j].tolist(), "reaching", False)
                for j in range(ticks_per_trial - 1)
            ]
            ticks.append((10.0 + ticks_per_trial / 60, None, [0.0, 0.0, 0.0], "done", True))
            w.commit_trial(
                key,
                ticks,
                start=10.0,
                completed=True,
                time_to_first_reach=1.25,
                time_to_complete=3.5,
                path_length=0.8,
                raw_path_length=0.6,
                reach_path_length=0.5,
                raw_reach_path_length=0.4,
            )


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--trials", type=int, default=1000)
    ap.add_argument("--ticks", type=int, default=300, help="ticks per trial")
    ap.add_argument("--repeat", type=int, default=5)
    args = ap.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        folder = Path(tmp)
        write_logs(folder, args.trials, args.ticks)
        ticks, trials = folder / logs.TICKS_FILE, folder / logs.TRIALS_FILE
        rows = {
            "task: `read_ticks`": timed(lambda: logs.read_ticks(ticks), args.repeat),
            "task: `read_trials`": timed(lambda: logs.read_trials(trials), args.repeat),
            "analysis: `load_study` (trials)": timed(lambda: load_study(folder), args.repeat),
            "analysis: baseline samples (ticks)": timed(
                lambda: load_study(folder).baseline_samples(), args.repeat
            ),
        }
        size = ticks.stat().st_size
    n = args.trials * args.ticks
    print(f"{n:,} tick rows ({size / 1e6:.1f} MB), {args.trials} trials; {cpu_model()}\n")
    print("| read | wall (median) | CPU (median) |")
    print("| --- | ---: | ---: |")
    for what, (wall, cpu) in rows.items():
        print(f"| {what} | {wall * 1e3:.0f} ms | {cpu * 1e3:.0f} ms |")


if __name__ == "__main__":
    main()
