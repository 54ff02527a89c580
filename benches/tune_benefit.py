"""Does `adr tune` beat the defaults? Held-out simulated people, judged in a fresh simulation.

    python benches/tune_benefit.py [--people 12] [--seed 1000] [--fresh 6] [--budget 40]
        [--fit-bootstrap 200] [--baseline-targets N]

Each person is drawn from the population model, their training and baseline are simulated, the
tuner sees only that study folder (fit, then search), and the recommendation and the defaults
are then played by the true simulated person on new seeds (adr.tune.benefit). Prints one line
per person and the paired comparison table (Wilcoxon signed-rank, Holm over the table).
"""

from __future__ import annotations

import argparse
import sys
import time

from adr.tune.benefit import benefit
from adr.tune.search import SearchSettings


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--people", type=int, default=12)
    ap.add_argument("--seed", type=int, default=1000)
    ap.add_argument("--fresh", type=int, default=6)
    ap.add_argument("--budget", type=int, default=SearchSettings.budget)
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--fit-bootstrap", type=int, default=200)
    ap.add_argument("--baseline-targets", type=int, default=None)
    args = ap.parse_args()
    start = time.perf_counter()
    settings = SearchSettings(budget=args.budget, workers=args.workers)
    result = benefit(
        args.people,
        seed=args.seed,
        fresh=args.fresh,
        settings=settings,
        baseline_targets=args.baseline_targets,
        fit_bootstrap=args.fit_bootstrap,
        report=lambda line: print(line, file=sys.stderr, flush=True),
    )
    kept = sum(p.defaults_kept for p in result.people)
    print(
        f"{len(result.people)} people, the defaults kept for {kept}; budget {args.budget}, "
        f"{args.fresh} fresh seeds per arm; {time.perf_counter() - start:.0f} s wall"
    )
    print()
    print(result.table())


if __name__ == "__main__":
    main()
