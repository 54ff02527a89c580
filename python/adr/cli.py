"""The `adr` command line."""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path
from typing import Any

from adr.atomic import atomic_open
from adr.remap import REACH_MODELS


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
    p.add_argument("--resolution", type=int, default=160, help="table cells per axis")
    p.add_argument("--z-bins", type=int, default=5, help="twist bins")
    p.add_argument("--gate", choices=["square", "circle"], default="square")
    p.add_argument("--lookup", choices=["nearest", "bilinear", "exact"], default="nearest")
    p.add_argument(
        "--max-gain", type=float, default=5.0, help="stretch cap; 0 for the paper's full stretch"
    )
    p.add_argument("--deadzone", type=float, default=0.0)
    p.add_argument("--blend", type=float, default=0.0)
    p.add_argument(
        "--reach",
        choices=REACH_MODELS,
        default="hull",
        help="reach model per twist bin: the convex hull (the paper), a hull stray samples "
        "cannot set, or a star-shaped polygon that keeps a bay (default %(default)s)",
    )
    p.set_defaults(run=_build)


def parser() -> argparse.ArgumentParser:
    from adr import live
    from adr.drive import cli as drive_cli
    from adr import record
    from adr.analysis import cli as analysis_cli
    from adr.compare import cli as compare_cli
    from adr.sim import cli as sim_cli
    from adr.task import cli as task_cli

    ap = argparse.ArgumentParser(
        prog="adr", description="Fit a joystick to the person who uses it."
    )
    sub = ap.add_subparsers(dest="command", required=True)
    record.add_command(sub)
    _add_build(sub)
    live.add_command(sub)
    drive_cli.add_command(sub)
    task_cli.add_command(sub)
    analysis_cli.add_command(sub)
    sim_cli.add_commands(sub)
    compare_cli.add_command(sub)
    return ap


def main(argv: list[str] | None = None) -> int:
    args = parser().parse_args(argv)
    try:
        return int(args.run(args))
    except (ValueError, OSError) as e:
        print(f"adr {args.command}: {e}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
