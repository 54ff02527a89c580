"""Recovery of a fitted participant's parameters, on people drawn from the population model.

Run with ``python benches/tune_recovery.py [--n 12] [--seed 0] [--jobs 2] [--bootstrap 200]``.
Each person is drawn with :func:`adr.sim.population.draw_population`, plays the full training
(25 targets) and baseline (125 targets) in simulation, and is fitted from the folder alone
(:func:`adr.sim.fit.fit_participant`); :func:`adr.sim.recovery.recovery_table` prints, per
parameter, the median and 90th percentile of the absolute error, the bias and the coverage of
the 95 % bootstrap intervals. The times are wall-clock on this machine (shared: read them as
rough).
"""

from __future__ import annotations

import argparse
import tempfile
import time

from adr.sim.recovery import recover, recovery_table


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--n", type=int, default=12, help="people to draw (default 12)")
    ap.add_argument("--seed", type=int, default=0, help="population seed (default 0)")
    ap.add_argument("--jobs", type=int, default=2, help="processes (default 2)")
    ap.add_argument("--bootstrap", type=int, default=200, help="resamples per fit (default 200)")
    ap.add_argument("--targets", type=int, default=None, help="baseline targets (default 125)")
    args = ap.parse_args()
    options = {} if args.targets is None else {"targets": args.targets}
    start = time.perf_counter()
    with tempfile.TemporaryDirectory(prefix="adr-recovery-") as out:
        recovered = recover(
            args.n,
            out,
            seed=args.seed,
            bootstrap=args.bootstrap,
            jobs=args.jobs,
            options=options,
            progress=True,
        )
    seconds = time.perf_counter() - start
    print(
        f"Recovery: {args.n} people (population seed {args.seed}), "
        f"{args.targets or 125} baseline targets, {args.bootstrap} bootstrap resamples, "
        f"{args.jobs} processes, {seconds:.0f} s\n"
    )
    print(recovery_table(recovered))


if __name__ == "__main__":
    main()
