"""``adr analyze DIR... [--out REPORT]``: the study report from the command line.

The main ``adr`` command adds the subcommand with :func:`add_command`; its handler is stored
as the parser default ``run`` and returns the exit status.
"""

from __future__ import annotations

import argparse
import errno
import sys
from pathlib import Path
from typing import Any

from adr.analysis.metrics import OUTCOMES

__all__ = ["add_command", "default_out", "main", "run_command"]


def add_command(subparsers: Any) -> argparse.ArgumentParser:
    """Add ``analyze`` to an ``argparse`` subparsers object; returns its parser."""
    p = subparsers.add_parser(
        "analyze",
        help="report on study folders: tallies, effort, time to first reach, paired tests",
        description="Analyse one or more study folders written by 'adr task' (or 'adr "
        "simulate') and write report.html (a plain-language summary per participant, then "
        "the tables and figures), tallies.csv, per_target.csv, effort_by_twist.csv, tests.csv "
        "and summary.json. Comparisons are paired by target, with Holm's adjustment over every "
        "test. A folder whose subfolders are studies counts as all of them. Missing or damaged "
        "files, and anything that could not be computed, are listed in the report, not fatal.",
    )
    p.add_argument("dirs", nargs="+", metavar="DIR", help="study folder(s)")
    p.add_argument(
        "--out",
        metavar="REPORT",
        help="folder to write the report into, created if needed (default: beside the first "
        "study folder, named after it: DIR-report)",
    )
    p.add_argument(
        "--outcome",
        choices=OUTCOMES,
        default="completed",
        help="what counts as reaching a target: completed (held for the hold "
        "time; the default, as in the paper) or reached (entered once)",
    )
    p.add_argument("--no-figures", action="store_true", help="write the tables only (faster)")
    p.add_argument("--quiet", action="store_true", help="print only the report's path")
    p.set_defaults(run=run_command)
    return p


def default_out(study: str | Path) -> Path:
    """Where the report goes without ``--out``: beside the study folder, ``<name>-report``."""
    folder = Path(study).resolve()
    return folder.with_name(folder.name + "-report")


def run_command(args: argparse.Namespace) -> int:
    """Run ``adr analyze``; 0 when the report was written and has some result, 1 when no
    study gave any trial to analyse (the report still says why)."""
    from adr.analysis.report import analyze, tally_table_text

    # A mistyped folder is an error, not an empty report.
    missing = [d for d in args.dirs if not Path(d).is_dir()]
    if missing:
        raise FileNotFoundError(
            errno.ENOENT,
            "no such study folder" + ("s" if len(missing) > 1 else ""),
            ", ".join(missing),
        )
    out = Path(args.out) if args.out else default_out(args.dirs[0])

    def progress(text: str) -> None:
        if not args.quiet:
            print(text, file=sys.stderr)

    report = analyze(
        args.dirs, out, outcome=args.outcome, figures=not args.no_figures, progress=progress
    )
    if not args.quiet:
        if report.analyses:
            print(tally_table_text(report.analyses))
        if report.problems:
            print(f"\ncould not compute ({len(report.problems)}):")
            for p in report.problems:
                print(f"  {p}")
    print(report.html)
    return 0 if any(pa.study.n_trials for pa in report.analyses) else 1


def main(argv: list[str] | None = None) -> int:
    """``python -m adr.analysis analyze ...``: the subcommand on its own, through the same
    command line as ``adr`` (one-line errors, the same exit statuses)."""
    from adr.cli import Parser, run

    parser = Parser(prog="adr")
    add_command(parser.add_subparsers(dest="command", required=True))
    return run(parser, argv)
