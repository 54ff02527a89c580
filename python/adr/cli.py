"""The `adr` command line, and the one way its commands fail.

Every subcommand's handler (the parser default ``run``) returns the exit status, and
:func:`run` turns an expected failure into one line ``adr <cmd>: error: ...``: a
:class:`UsageError` (options that cannot work together, found after parsing) and argparse's own
usage errors exit 2; a runtime failure (``ValueError`` for bad data, ``OSError`` for files,
``RuntimeError`` for a missing display or device) exits 1. The module entry points
(``python -m adr.sim``, ``python -m adr.analysis``, ...) go through :func:`run` as well.
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

from adr.atomic import atomic_open
from adr.remap import REACH_MODELS

__all__ = ["Parser", "UsageError", "main", "parser", "positive_int", "run"]


class UsageError(ValueError):
    """Options that cannot work (together), found after parsing: exit status 2."""


class Parser(argparse.ArgumentParser):
    """An ``ArgumentParser`` whose usage errors are one line (and still exit 2)."""

    def error(self, message: str) -> Any:  # argparse's hook; never returns
        self.exit(2, f"{self.prog}: error: {message} (see {self.prog} --help)\n")


def positive_int(text: str) -> int:
    """An argparse type: an integer of at least 1."""
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a whole number, got {text!r}") from None
    if value < 1:
        raise argparse.ArgumentTypeError(f"must be at least 1, got {value}")
    return value


def _message(e: BaseException) -> str:
    if isinstance(e, OSError) and e.strerror:
        where = f"{e.filename}: " if e.filename else ""
        return f"{where}{e.strerror}"
    return str(e) or type(e).__name__


def run(ap: argparse.ArgumentParser, argv: Sequence[str] | None = None) -> int:
    """Parses ``argv`` with ``ap`` and runs the chosen subcommand's handler; returns the exit
    status, with an expected failure as one line on stderr (see the module docstring)."""
    args = ap.parse_args(None if argv is None else list(argv))
    handler: Callable[[argparse.Namespace], int] = args.run
    name = f"adr {args.command}"
    try:
        return int(handler(args))
    except UsageError as e:
        print(f"{name}: error: {_message(e)} (see {name} --help)", file=sys.stderr)
        return 2
    except (ValueError, OSError, RuntimeError) as e:
        print(f"{name}: error: {_message(e)}", file=sys.stderr)
        return 1
    except KeyboardInterrupt:
        print(f"{name}: interrupted", file=sys.stderr)
        return 130


def _build(args: argparse.Namespace) -> int:
    import adr
    from adr.example import example_path
    from adr.recorded import read_samples
    from adr.recording import now_iso

    recorded = read_samples(args.log if args.log else example_path())
    xyz, t = recorded.xyz, recorded.t
    options = {
        "resolution": args.resolution,
        "z_bins": args.z_bins,
        "gate": args.gate,
        "lookup": args.lookup,
        "max_gain": None if args.max_gain <= 0 else args.max_gain,
        "deadzone": args.deadzone,
        "blend": args.blend,
        "reach": args.reach,
    }
    start = time.perf_counter()
    remap = adr.build_map(xyz, t, **options)
    elapsed = time.perf_counter() - start
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    remap.save(out / "map.npz")
    with atomic_open(out / "profile.json", "w", encoding="utf-8") as f:
        json.dump(remap.profile.to_dict(), f, indent=1)
        f.write("\n")
    # Where the samples came from and when they were recorded: `adr compare` dates the map by
    # it and, while the samples are still there, bootstraps them.
    with atomic_open(out / "build.json", "w", encoding="utf-8") as f:
        built = now_iso()
        record = {
            "source": str(Path(recorded.path).resolve()),
            "kind": recorded.kind,
            "date": recorded.date or built,
            "built": built,
        }
        json.dump(record, f, indent=1)
        f.write("\n")
    if args.log:
        print(f"read            {recorded.describe()}")
    else:
        print(f"read            {recorded.source} (the example recording shipped with adr)")
    from adr.checks import suggest_f_omit

    context: dict[str, Any] = {}
    if recorded.kind in ("ticks", "study"):  # the task's baseline: its targets stop at 0.8
        from adr.task.targets import LEVELS

        context["target_range"] = max(LEVELS)
    if remap.profile.n_kept < remap.profile.n_samples / 2:
        context["suggested_f_omit"] = suggest_f_omit(xyz, t, {})
    print(remap.profile.summary(**context))
    print(
        f"map             {remap.table.shape[0]} twist bins x {args.resolution}x{args.resolution} cells, "
        f"built in {elapsed * 1e3:.1f} ms"
    )
    print(f"wrote           {out / 'map.npz'}, {out / 'profile.json'}, {out / 'build.json'}")
    return 0


def _add_build(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(
        "build",
        help="build a personal map from a recording, a task's ticks.csv or a study folder",
        description="Build a map from a recording (CSV t,x,y,z, e.g. from `adr record`), a "
        "task's ticks.csv or its study folder (the baseline phase, as the task builds its map); "
        "without LOG, from the example recording.",
    )
    p.add_argument(
        "log",
        nargs="?",
        help="recording CSV (t,x,y,z), ticks.csv or study folder (default: the shipped example)",
    )
    p.add_argument("-o", "--out", default="adr-map", help="output folder (default: adr-map)")
    from adr import _core

    d = _core.default_options()  # the engine's defaults, so the help cannot drift from them
    p.add_argument(
        "--resolution",
        type=positive_int,
        default=d["resolution"],
        help=f"table cells per axis of each twist bin's table (default: {d['resolution']})",
    )
    p.add_argument(
        "--z-bins",
        type=positive_int,
        default=d["z_bins"],
        help=f"twist bins: each has its own reach hull and table (default: {d['z_bins']})",
    )
    p.add_argument(
        "--gate",
        choices=["square", "circle"],
        default=d["gate"],
        help=f"shape of the control space the reach is stretched onto (default: {d['gate']})",
    )
    p.add_argument(
        "--lookup",
        choices=["nearest", "bilinear", "exact"],
        default=d["lookup"],
        help="how a sample is mapped: the nearest table cell, bilinear between cells, or the "
        f"exact map without a table (default: {d['lookup']})",
    )
    p.add_argument(
        "--max-gain",
        type=float,
        default=d["max_gain"],
        help="cap on how much the map may stretch a movement; 0 for the paper's full stretch "
        f"(default: {d['max_gain']})",
    )
    p.add_argument(
        "--deadzone",
        type=float,
        default=d["deadzone"],
        help=f"radius around neutral that maps to neutral, in [0, 1) (default: {d['deadzone']})",
    )
    p.add_argument(
        "--blend",
        type=float,
        default=d["blend"],
        help="0: switch between twist bins at their edges; 1: blend linearly between bin "
        f"centres (default: {d['blend']})",
    )
    p.add_argument(
        "--reach",
        choices=REACH_MODELS,
        default=d["reach"],
        help="reach model per twist bin: the convex hull (the paper), a hull stray samples "
        f"cannot set, or a star-shaped polygon that keeps a bay (default: {d['reach']})",
    )
    p.set_defaults(run=_build)


def parser() -> argparse.ArgumentParser:
    """The whole ``adr`` command line."""
    import adr
    from adr import live
    from adr.drive import cli as drive_cli
    from adr import record
    from adr.analysis import cli as analysis_cli
    from adr.compare import cli as compare_cli
    from adr.sim import cli as sim_cli
    from adr.task import cli as task_cli
    from adr.tune import cli as tune_cli

    ap = Parser(prog="adr", description="Fit a joystick to the person who uses it.")
    ap.add_argument("--version", action="version", version=f"adr {adr.__version__}")
    sub = ap.add_subparsers(dest="command", required=True)
    record.add_command(sub)
    _add_build(sub)
    live.add_command(sub)
    drive_cli.add_command(sub)
    task_cli.add_command(sub)
    analysis_cli.add_command(sub)
    sim_cli.add_commands(sub)
    compare_cli.add_command(sub)
    tune_cli.add_command(sub)
    return ap


def main(argv: Sequence[str] | None = None) -> int:
    """``adr``: runs the command line; returns the exit status."""
    return run(parser(), argv)


if __name__ == "__main__":
    sys.exit(main())
