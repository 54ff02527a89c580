"""``adr tune STUDY_DIR --out DIR``: recommend a person's map options, found in simulation.

Fits a simulated participant to the study folder (:func:`adr.sim.fit.fit_participant`),
searches the options on it (:func:`adr.tune.search.tune`) and writes ``recommended.json``,
``map.npz`` and ``tune.html`` into ``--out``. It only reads the study folder: ``--out`` may
not be it or lie inside it, so the person's map there is never replaced.

The main ``adr`` command adds the subcommand with :func:`add_command`; its handler is the
parser default ``run`` and returns the exit status.
"""

from __future__ import annotations

import argparse
import dataclasses
import errno
import sys
from pathlib import Path
from typing import Any

from adr.cli import UsageError, positive_int

__all__ = ["add_command", "run_command"]

#: The trial rules a block takes from the study's own session (so it is scored as the study was).
_RULES = ("position_tol", "size_tol", "hold", "timeout", "neutral_tol", "twist_neutral_tol")


def add_command(subparsers: Any) -> argparse.ArgumentParser:
    """Add ``tune`` to an ``argparse`` subparsers object; returns its parser."""
    from adr.tune.block import BlockSettings
    from adr.tune.search import SearchSettings

    s, b = SearchSettings(), BlockSettings()
    p = subparsers.add_parser(
        "tune",
        help="recommend a person's map options, searched on a simulated participant fitted "
        "to their study folder",
        description="Fit a simulated participant to a study folder, search the map and "
        "runtime options on it (Bayesian optimisation over short simulated blocks of the "
        "task, then repeats of the best over fresh seeds), and write recommended.json, "
        "map.npz (built with the recommendation from the person's recorded baseline) and "
        "tune.html. The study folder is only read: its map is never changed. The result is "
        "validated in simulation only.",
    )
    p.add_argument("study", metavar="STUDY_DIR", help="the person's study folder (adr task)")
    p.add_argument(
        "--out", required=True, metavar="DIR", help="folder for the outputs (created if needed)"
    )
    p.add_argument(
        "--budget",
        type=positive_int,
        default=s.budget,
        help=f"search evaluations, the initial design of {s.initial} included (default {s.budget})",
    )
    p.add_argument(
        "--workers",
        type=positive_int,
        default=s.workers,
        help=f"evaluations run at the same time, each in its own process (default {s.workers})",
    )
    p.add_argument(
        "--seed",
        type=int,
        default=s.seed,
        help="seed of the fit and the search; the repeats use the next ones (default 0)",
    )
    p.add_argument(
        "--targets",
        type=positive_int,
        default=b.targets,
        help=f"targets per simulated block (default {b.targets})",
    )
    p.add_argument(
        "--repeats",
        type=positive_int,
        default=s.repeats,
        help=f"fresh seeds per candidate when the best are repeated, and again to confirm "
        f"(default {s.repeats})",
    )
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    p.add_argument(
        "--ask",
        action="store_true",
        help="let the person choose instead: pairs of maps, each felt in a short block of the "
        "task, and the question which felt better (see the --ask options below)",
    )
    from adr.tune.ask import add_arguments

    add_arguments(p)
    p.set_defaults(run=run_command)
    return p


def _check_out(out: Path, study: Path) -> None:
    if out.exists() and not out.is_dir():
        raise UsageError(f"--out {out} is a file, not a folder")
    o, s = out.resolve(), study.resolve()
    if o == s or s in o.parents:
        raise UsageError(
            f"--out {out} is inside the study folder; the tuner never writes there (choose "
            "another folder)"
        )


def _study_facts(study: Path) -> tuple[str, dict[str, Any]]:
    """The participant's ID and the study's own trial rules (from session.json; without one,
    the folder's name and the task's defaults)."""
    from adr.analysis.load import load_study

    s = load_study(study)
    options = (s.session or {}).get("options") or {}
    return s.participant, {k: options[k] for k in _RULES if k in options}


def _run_ask(args: argparse.Namespace, study: Path, out: Path) -> int:
    """``adr tune --ask``: the person's own answers (:mod:`adr.tune.ask`)."""
    from adr.tune.ask import run_from_args

    try:
        from adr.tune.ask import subspace

        subspace(args.ask_options)
    except ValueError as e:
        raise UsageError(str(e)) from None
    participant, _ = _study_facts(study)
    result = run_from_args(args, study_dir=study, out=out, participant=participant)
    return 0 if result.stopped is None else 1


def run_command(args: argparse.Namespace) -> int:
    """Run ``adr tune``; 0 when the outputs were written."""
    from adr.sim.study import Progress
    from adr.tune.block import BlockSettings, read_baseline
    from adr.tune.report import write_outputs
    from adr.tune.search import SearchSettings, tune

    study = Path(args.study)
    if not study.is_dir():
        raise FileNotFoundError(errno.ENOENT, "no such study folder", str(study))
    out = Path(args.out)
    _check_out(out, study)
    try:  # usage first: nothing is read or run with options that cannot work
        settings = SearchSettings(
            budget=args.budget,
            workers=args.workers,
            seed=args.seed,
            repeats=args.repeats,
            block=BlockSettings(targets=args.targets),
        )
        settings.block.options(settings.seed)  # --targets above the task's 125 fails here
    except ValueError as e:
        raise UsageError(str(e)) from None
    if args.ask:
        return _run_ask(args, study, out)
    baseline = read_baseline(study)
    participant, rules = _study_facts(study)
    settings = dataclasses.replace(settings, block=BlockSettings(targets=args.targets, task=rules))
    say = (lambda text: None) if args.quiet else (lambda text: print(text, file=sys.stderr))

    from adr.sim.fit import baseline_match, fit_participant

    say(f"fitting a simulated participant to {study} ...")
    fit = fit_participant(study, seed=args.seed)
    match = baseline_match(fit, study, workers=settings.workers)
    say(f"searching ({settings.evaluations} evaluations at most, {settings.workers} worker(s)) ...")
    bar = None if args.quiet else Progress(True, units=("evaluations", "stages"))

    def progress(done: int, total: int, stage: int, seconds: float) -> None:
        if bar is not None:
            bar.show(done, total, stage, 3, seconds)

    result = tune(fit.params, baseline, settings, progress=progress)
    if bar is not None:  # all stages done (the confirmation is skipped when the defaults stay)
        n = len(result.evaluations)
        bar.show(n, n, 3, 3, result.seconds)
        bar.close()
    paths = write_outputs(
        out,
        result,
        settings,
        baseline,
        participant=participant,
        study=str(study),
        fit_rows=fit.rows(),
        match_rows=match.rows(),
        fit_source=str(fit.source),
        fitted=fit.params.as_dict(),
    )
    j = next(e for e in result.effects if e.measure == "objective")
    if result.defaults_kept:
        say("the defaults stay: no candidate beat them on the repeats")
    else:
        say(
            f"recommended: {result.candidate.label()}; objective gain {j.difference:+.3f} "
            f"(95 % CI {j.low:+.3f} to {j.high:+.3f}, {j.n} fresh seeds)"
        )
    for p in paths.values():
        print(p)
    return 0
