"""``adr drive``: a person's map between their joystick (or the mouse, or a recording) and any
program, through a virtual joystick or OSC messages.

The runtime's options (smoothing, guard, ...) are the keyword arguments of
:class:`~adr.runtime.Remapper`, offered here under the same names with dashes, with the same
defaults and the help from its docstring, so the command line cannot drift from the runtime.
"""

from __future__ import annotations

import argparse
import inspect
import re
import sys
from pathlib import Path
from typing import Any

from adr.cli import UsageError
from adr.runtime import Remapper

__all__ = ["add_command", "remapper_options", "runtime_arguments"]

#: Remapper arguments the drive command sets itself, not as options.
NOT_OPTIONS = ("remap", "context")


def _docstring_args(doc: str) -> dict[str, str]:
    """``name: text`` entries of a Google-style "Args:" block (``a, b: text`` names both)."""
    out: dict[str, str] = {}
    block = doc.split("Args:", 1)[1] if "Args:" in doc else ""
    current: list[str] = []
    for line in block.splitlines():
        m = re.match(r"^\s{4,8}([a-z_][\w, ]*):\s*(.*)$", line)
        if m:
            current = [n.strip() for n in m.group(1).split(",")]
            for n in current:
                out[n] = m.group(2).strip()
        elif line.strip() and current:
            for n in current:
                out[n] += " " + line.strip()
        elif not line.strip() and out:
            current = []
    return out


def runtime_arguments() -> list[tuple[str, Any, str]]:
    """(name, default, help) of each Remapper keyword option the command line offers."""
    helps = _docstring_args(inspect.getdoc(Remapper) or "")
    out = []
    for name, p in inspect.signature(Remapper.__init__).parameters.items():
        if name == "self" or name in NOT_OPTIONS or p.kind is not p.KEYWORD_ONLY:
            continue
        if not isinstance(p.default, (bool, int, float, str)):
            continue  # options without a plain default are left to the library
        out.append((name, p.default, helps.get(name, "")))
    return out


def add_runtime_arguments(p: argparse.ArgumentParser) -> None:
    """Adds the runtime's options, in a group of their own."""
    g = p.add_argument_group("runtime options (as adr.Remapper)")
    for name, default, text in runtime_arguments():
        flag = "--" + name.replace("_", "-")
        text = (text + f" (default: {default})").replace("%", "%%")
        if isinstance(default, bool):
            g.add_argument(flag, action=argparse.BooleanOptionalAction, default=default, help=text)
        else:
            g.add_argument(flag, type=type(default), default=default, help=text)


def remapper_options(args: argparse.Namespace) -> dict[str, Any]:
    """The Remapper keyword arguments given on the command line."""
    return {name: getattr(args, name) for name, _, _ in runtime_arguments()}


def _maps(specs: list[str]) -> dict[str, Any]:
    """{context: RemapSet} from ``--map`` values ``PATH`` or ``NAME=PATH``."""
    from adr.remap import RemapSet

    maps: dict[str, Any] = {}
    for spec in specs:
        name, sep, path = spec.partition("=")
        if not sep:
            name, path = Path(spec).stem, spec
        if not name:
            raise UsageError(f"--map {spec!r}: the context name before '=' is empty")
        if name in maps:
            raise UsageError(f"--map: context {name!r} is given twice")
        maps[name] = RemapSet.load(path)
    return maps


def _source(args: argparse.Namespace, on_switch: Any) -> Any:
    from adr.input import JoystickSource, ReplaySource

    if args.source == "joystick":
        device: int | str = int(args.device) if args.device.isdigit() else args.device
        return JoystickSource(device)
    if args.source == "replay":
        from adr.example import example_path

        path = Path(args.recording) if args.recording else example_path()
        return ReplaySource(path, realtime=True)
    from .mouse import MouseWindow

    return MouseWindow(on_switch=on_switch)


def _status_writer(quiet: bool) -> tuple[Any, float]:
    if quiet:
        return None, 1.0
    if sys.stderr.isatty():
        return (
            lambda line: print("\r" + line + "\x1b[K", end="", file=sys.stderr, flush=True)
        ), 0.2
    return (lambda line: print(line, file=sys.stderr, flush=True)), 1.0


def _run(args: argparse.Namespace) -> int:
    from adr.input import NoJoystickError
    from adr.output import PrintSink, UInputUnavailable, open_output, parse_output

    from .loop import Driver

    if args.recording and args.source != "replay":
        raise UsageError(f"--recording is for --source replay, not --source {args.source}")
    if args.output is None and not args.dry_run:
        raise UsageError("give --output uinput or --output osc://HOST:PORT (or --dry-run)")
    if args.output is not None:
        try:
            parse_output(args.output)  # a bad spec is a usage error even in a dry run
        except ValueError as e:
            raise UsageError(str(e)) from e
    if args.seconds is not None and not args.seconds > 0:
        raise UsageError(f"--seconds must be positive, got {args.seconds}")
    maps = _maps(args.map)
    if args.context is not None and args.context not in maps:
        raise UsageError(f"--context {args.context!r} is not one of --map's: {', '.join(maps)}")
    remapper = Remapper(maps, context=args.context, **remapper_options(args))

    switch: list[Any] = []
    try:
        source = _source(args, lambda: switch[0]())
    except NoJoystickError as e:
        raise NoJoystickError(
            f"{e}; to try it without a joystick, use --source mouse or --source replay"
        ) from e
    try:
        if args.dry_run:
            sink: Any = PrintSink(deadman=args.deadman)
        else:
            sink = open_output(args.output, deadman=args.deadman, buttons=args.buttons)
    except UInputUnavailable:
        source.close()
        raise
    status, every = _status_writer(args.quiet)
    try:
        driver = Driver(
            remapper,
            source,
            sink,
            rate=args.rate,
            max_rate=args.max_rate,
            keepalive=args.keepalive,
            context_button=args.context_button,
            switch_seconds=args.switch_seconds,
            status=status,
            status_every=every,
        )
    except ValueError as e:  # a rate out of range
        source.close()
        sink.close()
        raise UsageError(str(e)) from e
    switch.append(driver.request_switch)
    where = "stdout (dry run)" if args.dry_run else args.output
    pace = (
        f"{args.rate:g} Hz fixed"
        if args.rate
        else f"the source's events, up to {args.max_rate:g} Hz"
    )
    print(
        f"adr drive: {args.source} -> {where}, {pace}; Ctrl-C stops (neutral first)",
        file=sys.stderr,
    )
    try:
        stats = driver.run(seconds=args.seconds)
    except KeyboardInterrupt:
        stats = driver.stats
    finally:
        source.close()
    if status is not None and sys.stderr.isatty():
        print(file=sys.stderr)
    late = f", {stats.late} late ticks skipped" if stats.late else ""
    print(
        f"adr drive: {stats.ticks} ticks in {stats.seconds:.1f} s{late}; sent neutral and closed",
        file=sys.stderr,
    )
    return 0


def _configure(p: argparse.ArgumentParser) -> None:
    p.add_argument(
        "--map",
        action="append",
        required=True,
        metavar="[NAME=]PATH",
        help="a map saved by `adr build`; repeat for several contexts (NAME= names them, "
        "otherwise the file name does)",
    )
    p.add_argument("--context", help="the context to start in (default: the first --map)")
    p.add_argument(
        "--source",
        choices=["joystick", "mouse", "replay"],
        default="joystick",
        help="where samples come from (default: joystick)",
    )
    p.add_argument("--device", default="0", help="joystick index or part of its name (default: 0)")
    p.add_argument("--recording", help="CSV (t,x,y,z) for --source replay (default: the example)")
    p.add_argument(
        "--output",
        metavar="uinput|osc://HOST:PORT",
        help="a Linux virtual joystick, or OSC /adr/joy messages over UDP",
    )
    p.add_argument(
        "--dry-run", action="store_true", help="print each command instead of sending it"
    )
    p.add_argument(
        "--rate", type=float, help="tick at this fixed rate, Hz (default: at the source's events)"
    )
    p.add_argument(
        "--max-rate", type=float, default=1000.0, help="cap of the event pace, Hz (default: 1000)"
    )
    p.add_argument(
        "--keepalive",
        type=float,
        default=0.05,
        help="longest gap between ticks while the source is quiet, s (default: 0.05)",
    )
    p.add_argument(
        "--deadman", type=int, metavar="BUTTON", help="send neutral unless this button is held"
    )
    p.add_argument(
        "--context-button",
        type=int,
        metavar="BUTTON",
        help="a press of this button switches to the next context (the mouse window: key C)",
    )
    p.add_argument(
        "--switch-seconds", type=float, default=0.5, help="crossfade of a context switch, s"
    )
    p.add_argument(
        "--buttons", type=int, default=16, help="buttons of the virtual joystick (default: 16)"
    )
    p.add_argument("--seconds", type=float, help="stop after this long (default: until Ctrl-C)")
    p.add_argument("--quiet", action="store_true", help="no live status line")
    add_runtime_arguments(p)
    p.set_defaults(run=_run)


DESCRIPTION = (
    "Drive anything with a map: read a joystick (or the mouse, or a recording), run the map, "
    "and send each command to a Linux virtual joystick or as OSC messages over UDP. "
    "Every stop (Ctrl-C, SIGTERM, a guard fault, a released deadman) sends exact neutral."
)


def add_command(subparsers: argparse._SubParsersAction) -> argparse.ArgumentParser:
    """Adds the ``drive`` subcommand to an ``adr`` command line's subparsers."""
    p: argparse.ArgumentParser = subparsers.add_parser(
        "drive", help="drive a device or program with a map", description=DESCRIPTION
    )
    _configure(p)
    return p
