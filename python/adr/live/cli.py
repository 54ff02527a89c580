"""``adr live``: the command line of the live window.

The main ``adr`` command adds this subcommand with :func:`add_command`; ``python -m adr.live``
runs it through the same command line.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path
from typing import Any

from adr.cli import UsageError, positive_int
from adr.input import InputSource
from adr.remap import RemapSet

from .view import StatusLine
from .window import run_live

__all__ = ["DESCRIPTION", "add_command", "main"]


def _example_map() -> RemapSet:
    import adr
    from adr.example import example_path
    from adr.recording import read_recording

    xyz, t = read_recording(example_path())
    return adr.build_map(xyz, t)


def _run(args: argparse.Namespace) -> int:
    from adr.input import JoystickSource, NoJoystickError, ReplaySource

    source_kind = args.source or ("replay" if args.recording else "joystick")
    if args.recording and source_kind != "replay":
        raise UsageError(f"--recording is for --source replay, not --source {source_kind}")
    if args.output is not None:
        from adr.output import parse_output

        try:
            parse_output(args.output)  # a bad spec is a usage error, before any window opens
        except ValueError as e:
            raise UsageError(str(e)) from e

    if args.map:
        remap = RemapSet.load(args.map)
        map_note = f"map      {Path(args.map).name}"
    else:
        remap = _example_map()
        map_note = "map      from the example recording"
    o = remap.options
    map_detail = (
        f"         {len(remap.profile.bin_hulls)} twist bins, {o['gate']} gate, {o['lookup']}"
    )

    # Open the device before the window, so a missing joystick is reported without one.
    source: InputSource | str
    if source_kind == "joystick":
        device: int | str = int(args.device) if args.device.isdigit() else args.device
        try:
            js = JoystickSource(device)
        except NoJoystickError as e:
            raise NoJoystickError(
                f"{e}; to try a map without a joystick, use --source mouse or --source replay"
            ) from e
        source, source_note = js, f"source   joystick {js.name!r}"
    elif source_kind == "replay":
        from adr.example import example_path

        path = Path(args.recording) if args.recording else example_path()
        source = ReplaySource(path, realtime=True)
        source_note = f"source   replay: {path.name}"
    else:
        source, source_note = "mouse", "source   mouse; twist: wheel or Q/E"

    output = None
    if args.output is not None:
        from adr.output import UInputUnavailable, open_output

        try:
            output = open_output(args.output, deadman=args.deadman)
        except UInputUnavailable as e:
            if not isinstance(source, str):
                source.close()
            print(f"adr live: error: {e}", file=sys.stderr)
            return 1
        notes_output: tuple[StatusLine, ...] = (StatusLine(f"output   {args.output}", "dim"),)
    else:
        notes_output = ()

    notes = notes_output + (
        StatusLine(source_note, "dim"),
        StatusLine(map_note, "dim"),
        StatusLine(map_detail, "dim"),
    )
    try:
        run_live(
            remap,
            source,
            frames=args.frames,
            screenshot=args.screenshot,
            smoothing=args.smoothing,
            notes=notes,
            output=output,
        )
    except RuntimeError as e:
        raise RuntimeError(f"{e}; is there a display (DISPLAY)?") from e
    finally:
        if not isinstance(source, str):
            source.close()
    return 0


def _configure(p: argparse.ArgumentParser) -> None:
    p.add_argument(
        "--map", help="a map saved by `adr build` (default: build one from the example recording)"
    )
    p.add_argument(
        "--source",
        choices=["joystick", "mouse", "replay"],
        help="where samples come from (default: replay with --recording, else joystick)",
    )
    p.add_argument(
        "--recording",
        help="CSV (t,x,y,z) to replay in real time (default for "
        "--source replay: the example recording)",
    )
    p.add_argument("--device", default="0", help="joystick index or part of its name (default: 0)")
    p.add_argument("--smoothing", action="store_true", help="run ADR_s (smooth shaky input)")
    p.add_argument(
        "--output",
        metavar="uinput|osc://HOST:PORT",
        help="also send each tick's command there, as `adr drive` does",
    )
    p.add_argument(
        "--deadman", type=int, metavar="BUTTON", help="with --output: neutral unless held"
    )
    p.add_argument("--frames", type=positive_int, help="close after this many frames")
    p.add_argument("--screenshot", help="save the last frame as a PNG")
    p.set_defaults(run=_run)


DESCRIPTION = (
    "Show a map at work: the raw stick and the output in the control square, the "
    "reach hull of the current twist bin, the twist, and the guard and smoothing."
)


def add_command(subparsers: Any) -> argparse.ArgumentParser:
    """Adds the ``live`` subcommand to an ``adr`` command line's subparsers."""
    p: argparse.ArgumentParser = subparsers.add_parser(
        "live", help="watch a map work live in a window", description=DESCRIPTION
    )
    _configure(p)
    return p


def main(argv: list[str] | None = None) -> int:
    """``python -m adr.live``: the same as ``adr live``."""
    from adr.cli import main as adr_main

    return adr_main(["live", *(sys.argv[1:] if argv is None else argv)])
