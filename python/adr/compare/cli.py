"""``adr compare``: one person's reach across visits, with uncertainty and plain findings."""

from __future__ import annotations

from typing import Any

import argparse
from pathlib import Path

__all__ = ["add_command"]


def _run(args: argparse.Namespace) -> int:
    from .compare import compare
    from .report import write_report
    from .visits import read_visit

    if len(args.inputs) < 2:
        raise ValueError("give at least two inputs to compare")
    if args.bootstrap < 20:
        raise ValueError(f"--bootstrap must be at least 20 replicates, got {args.bootstrap}")
    if not args.block > 0:
        raise ValueError(f"--block must be positive seconds, got {args.block}")
    options = {"z_bins": args.z_bins, "gate": args.gate}
    visits = [read_visit(p, options) for p in args.inputs]
    result = compare(
        visits,
        reference=args.reference,
        replicates=args.bootstrap,
        block=args.block,
        seed=args.seed,
        min_change=args.min_change,
    )
    out = Path(args.out)
    write_report(result, out, gate=visits[0].profile.gate)
    for v in result["visits"]:
        print(
            f"{v['date'][:10]}  {v['label']}  ({v['kind']}, {v['samples']} samples, "
            f"coverage {v['measures']['coverage'][0]:.1%})"
        )
    for c in result["changes"]:
        print(f"{c['to']} against {c['from']}:")
        for f in c["flags"]:
            print(f"  {f}")
    for n in result["notes"]:
        print(f"note: {n}")
    print(f"wrote {out / 'compare.html'}, {out / 'compare.json'}")
    return 0


def add_command(subparsers: Any) -> argparse.ArgumentParser:
    """Adds the ``compare`` subcommand to an ``adr`` command line's subparsers."""
    p: argparse.ArgumentParser = subparsers.add_parser(
        "compare",
        help="compare one person's reach across visits",
        description="Compare maps, profiles, recordings or study folders of one person, in the "
        "order of the dates they record: reach per direction and twist bin, coverage, twist "
        "reach, speed bound and unstable samples, each change with a 95%% interval from a block "
        "bootstrap, and plain findings. Writes compare.html and compare.json.",
    )
    p.add_argument(
        "inputs", nargs="+", help="maps, profiles, recordings, ticks.csv or study folders"
    )
    p.add_argument(
        "-o", "--out", default="adr-compare", help="output folder (default: adr-compare)"
    )
    p.add_argument(
        "--reference",
        choices=["first", "previous"],
        default="first",
        help="compare each visit with the first (default) or the one before it",
    )
    p.add_argument("--bootstrap", type=int, default=200, help="bootstrap replicates (default: 200)")
    p.add_argument(
        "--block", type=float, default=5.0, help="bootstrap block in seconds (default: 5)"
    )
    p.add_argument("--seed", type=int, default=0, help="bootstrap seed (default: 0)")
    p.add_argument(
        "--min-change",
        type=float,
        default=0.05,
        help="smallest change reported as a finding (default: 0.05 = 5%%)",
    )
    p.add_argument("--z-bins", type=int, default=5, help="twist bins for recordings (default: 5)")
    p.add_argument("--gate", choices=["square", "circle"], default="square")
    p.set_defaults(run=_run)
    return p
