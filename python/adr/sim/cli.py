"""``adr simulate`` and ``adr demo``: simulated studies from the command line.

The main ``adr`` command adds both subcommands with :func:`add_commands`; each parser's
default ``run`` is its handler, which returns the exit status.
"""

from __future__ import annotations

import argparse
import os
import sys
import time
from typing import Any

from adr.cli import positive_int
from adr.remap import REACH_MODELS
from adr.sim.presets import PRESETS

__all__ = ["add_commands", "run_demo", "run_simulate"]


def _presets(text: str) -> list[str]:
    names = [t.strip() for t in text.split(",") if t.strip()]
    unknown = [n for n in names if n not in PRESETS]
    if unknown or not names:
        raise argparse.ArgumentTypeError(
            f"unknown preset(s) {', '.join(unknown) or '(none given)'}; choose from "
            f"{', '.join(PRESETS)}"
        )
    return names


def _population(text: str) -> int:
    try:
        n = int(text)
    except ValueError:
        n = 0
    if n < 1:
        raise argparse.ArgumentTypeError(
            f"population size must be a whole number >= 1, got {text!r}"
        )
    return n


def _task_rules(p: argparse.ArgumentParser) -> None:
    g = p.add_argument_group("task rules (default: the task's own)")
    g.add_argument("--targets", type=int, help="targets per main phase (default all 125)")
    g.add_argument("--training-targets", type=int, help="targets in training")
    g.add_argument("--timeout", type=float, help="seconds before a trial times out")
    g.add_argument("--hold", type=float, help="seconds to hold on a target")
    g.add_argument(
        "--reach",
        choices=REACH_MODELS,
        help="reach model of the map built after the baseline (default hull)",
    )
    g.add_argument(
        "--paper",
        action="store_true",
        help="build each map exactly as the paper did: twist=keep, max_gain=None, nearest "
        "lookup, blend=0, 5 equal-width bins of 160x160 (guards stay on; see docs/departures.md)",
    )


def _options(args: argparse.Namespace) -> dict[str, Any]:
    keys = ("targets", "training_targets", "timeout", "hold")
    options: dict[str, Any] = {
        k: getattr(args, k) for k in keys if getattr(args, k, None) is not None
    }
    if getattr(args, "reach", None) is not None:
        options["map_options"] = {"reach": args.reach}
    if getattr(args, "paper", False):
        from adr.task.conditions import paper_map_options

        options["map_options"] = paper_map_options(options.get("map_options"))
    return options


def add_commands(subparsers: Any) -> tuple[argparse.ArgumentParser, argparse.ArgumentParser]:
    """Add ``simulate`` and ``demo`` to an ``argparse`` subparsers object."""
    sim = subparsers.add_parser(
        "simulate",
        help="run simulated participants through the whole study protocol",
        description="Each participant (a preset person model, or a person drawn at random "
        "from the population's distributions) plays training, baseline, the "
        "map build, ADR and ADR_s in the counterbalanced order, headless and "
        "faster than real time, in its own folder DIR/ID and its own process. "
        f"Presets: {', '.join(PRESETS)}. Analyse with: adr analyze DIR.",
    )
    who = sim.add_mutually_exclusive_group(required=True)
    who.add_argument(
        "--participants",
        type=_presets,
        metavar="PRESET[,PRESET...]",
        help="one participant per preset; a repeated preset gives ID preset-2, ...",
    )
    who.add_argument(
        "--population",
        type=_population,
        metavar="N",
        help="N participants P001, P002, ... drawn at random (seeded by --seed) from "
        "distributions over the physical parameters",
    )
    sim.add_argument("--out", required=True, metavar="DIR", help="folder for the studies")
    sim.add_argument(
        "--jobs",
        type=positive_int,
        default=os.cpu_count() or 1,
        help="participants run at once (default: the number of CPUs)",
    )
    sim.add_argument(
        "--seed",
        type=int,
        default=0,
        help="seed of the first participant; the i-th gets seed + i; with --population "
        "it also draws the people (default 0)",
    )
    _task_rules(sim)
    sim.set_defaults(run=run_simulate)

    demo = subparsers.add_parser(
        "demo",
        help="simulate the seven presets, analyse them, print the tally table",
        description="Simulate one participant per preset (the six of the paper's population "
        "and 'severe', past it) through the whole "
        "protocol, write the study report, print its tally table and path.",
    )
    demo.add_argument(
        "--out",
        default="adr-demo",
        metavar="DIR",
        help="folder for the studies and the report (default adr-demo)",
    )
    demo.add_argument(
        "--jobs",
        type=positive_int,
        default=os.cpu_count() or 1,
        help="processes (default: the number of CPUs)",
    )
    demo.add_argument("--seed", type=int, default=0, help="seed (default 0)")
    _task_rules(demo)
    demo.set_defaults(run=run_demo)
    return sim, demo


def _failures(results: list[Any]) -> int:
    bad = [r for r in results if r.error]
    for r in bad:
        print(f"{r.planned.participant}: failed: {r.error}", file=sys.stderr)
    return len(bad)


def run_simulate(args: argparse.Namespace) -> int:
    """Run ``adr simulate``; 0 when every participant finished its protocol, else 1."""
    from adr.sim.study import simulate

    start = time.perf_counter()
    if args.population is not None:
        from adr.sim.population import draw_population

        who: list[Any] = list(draw_population(args.population, seed=args.seed))
    else:
        who = args.participants
    results = simulate(
        who,
        args.out,
        jobs=args.jobs,
        seed=args.seed,
        options=_options(args),
        progress=True,
    )
    for r in results:
        phases = ", ".join(f"{k} {v}" for k, v in r.phases.items())
        print(
            f"{r.planned.participant:<16} {r.planned.preset:<13} seed {r.planned.seed:<4} "
            f"{r.seconds:6.1f} s  {phases or '-'}  -> {r.planned.folder}"
        )
    print(
        f"{len(results)} participants in {time.perf_counter() - start:.1f} s; "
        f"analyse with: adr analyze {args.out}"
    )
    return 1 if _failures(results) else 0


def run_demo(args: argparse.Namespace) -> int:
    """Run ``adr demo``; 0 when every participant finished and the report was written."""
    from adr.analysis.report import summary_table_text, tally_table_text
    from adr.sim.study import demo

    d = demo(args.out, jobs=args.jobs, seed=args.seed, options=_options(args), progress=True)
    print(tally_table_text(d.report.analyses))
    print()
    print(summary_table_text(d.report.analyses))
    print(
        f"\nsimulated {len(d.results)} participants in {d.simulate_seconds:.1f} s, "
        f"analysed in {d.analyze_seconds:.1f} s "
        f"(total {d.simulate_seconds + d.analyze_seconds:.1f} s, {args.jobs} processes)"
    )
    if d.report.problems:
        print(f"could not compute: {len(d.report.problems)} item(s), listed in the report")
    print(f"report: {d.report.html}")
    return 1 if _failures(d.results) else 0


def main(argv: list[str] | None = None) -> int:
    """``python -m adr.sim simulate|demo ...``: the subcommands on their own, through the same
    command line as ``adr`` (one-line errors, the same exit statuses)."""
    from adr.cli import Parser, run

    parser = Parser(prog="adr")
    add_commands(parser.add_subparsers(dest="command", required=True))
    return run(parser, argv)
