"""``adr task``: run (or resume) a participant's center-out study from the command line.

The main ``adr`` command adds this subcommand with :func:`add_command`; ``python -m adr.task``
runs it on its own, through the same command line (``adr.cli``).
"""

from __future__ import annotations

import argparse
import json
import sys
from collections.abc import Sequence
from typing import Any

from adr.cli import UsageError

from adr.remap import REACH_MODELS

from .conditions import paper_map_options
from .logs import PHASES
from .protocol import SessionMismatch, TaskOptions, run_protocol
from .trial import TrialConfig

__all__ = ["add_command", "main", "run_command"]

_DEFAULTS = TrialConfig()


def _map_option(text: str) -> tuple[str, Any]:
    name, sep, value = text.partition("=")
    if not sep or not name:
        raise argparse.ArgumentTypeError(f"expected NAME=VALUE, got {text!r}")
    try:
        return name, json.loads(value)
    except json.JSONDecodeError:
        return name, value  # a bare word such as bilinear


def _order(text: str) -> tuple[str, ...]:
    return tuple(part.strip() for part in text.split(","))


def _device(text: str) -> int | str:
    return int(text) if text.isdigit() else text


def add_joystick_arguments(group: Any) -> None:
    """``--device`` and ``--axes``: which joystick plays, and which of its axes are x, y, twist."""
    group.add_argument(
        "--device", type=_device, default=0, help="joystick index or part of its name (default 0)"
    )
    group.add_argument(
        "--axes",
        type=lambda s: tuple(a or None for a in s.split(",")),
        default=("x", "y", "rz"),
        metavar="X,Y,TWIST",
        help="joystick axes for x, y and twist (default x,y,rz)",
    )


def _configure(p: argparse.ArgumentParser) -> None:
    p.add_argument(
        "--participant",
        required=True,
        metavar="ID",
        help="participant ID (letters, digits, _ . -); goes into every log row",
    )
    p.add_argument(
        "--out",
        required=True,
        metavar="DIR",
        help="the participant's study folder; running again on it resumes",
    )
    p.add_argument(
        "--phase",
        choices=PHASES,
        help="run only this phase (default: every phase not yet done, in order)",
    )
    p.add_argument(
        "--order",
        type=_order,
        metavar="A,B",
        help="order of the remapped phases: ADR,ADR_s or ADR_s,ADR (default: counterbalanced "
        "across the sessions in the parent folder of --out; session.json records the rule)",
    )
    p.add_argument("--seed", type=int, help="seed of the target orders (default: from the ID)")
    p.add_argument(
        "--map",
        metavar="FILE",
        help="use this map for the ADR phases instead of building one from the baseline",
    )

    src = p.add_argument_group("input")
    src.add_argument(
        "--input",
        choices=("joystick", "mouse", "replay", "scripted"),
        default="joystick",
        help="joystick (default), mouse (x-y; wheel or Q/E keys twist), a "
        "recording to replay, or scripted (a stand-in that reaches every "
        "target: a dry run of the protocol)",
    )
    add_joystick_arguments(src)
    src.add_argument(
        "--calibrate",
        type=float,
        default=0.0,
        metavar="SECONDS",
        help="measure the stick's resting centre for this long at start (leave the stick alone)",
    )
    src.add_argument("--replay", metavar="CSV", help="the recording for --input replay")
    src.add_argument(
        "--headless",
        action="store_true",
        help="no window, faster than real time (--input replay or scripted)",
    )

    show = p.add_argument_group("display")
    show.add_argument("--fullscreen", action="store_true", help="use the whole screen")
    show.add_argument("--screen", type=int, help="which screen to use (index)")
    show.add_argument(
        "--hide-condition",
        action="store_true",
        help='show "Part n" instead of the condition name to the participant',
    )

    rules = p.add_argument_group("trial rules (a resume must use the same)")
    rules.add_argument(
        "--position-tol",
        type=float,
        default=_DEFAULTS.position_tol,
        help="x-y tolerance in control units (default %(default)s)",
    )
    rules.add_argument(
        "--size-tol",
        type=float,
        default=_DEFAULTS.size_tol,
        help="size tolerance in control units (default %(default)s)",
    )
    rules.add_argument(
        "--hold",
        type=float,
        default=_DEFAULTS.hold,
        help="seconds to hold on the target (default %(default)s)",
    )
    rules.add_argument(
        "--timeout",
        type=float,
        default=_DEFAULTS.timeout,
        help="seconds before a trial times out (default %(default)s)",
    )
    rules.add_argument(
        "--neutral-tol",
        type=float,
        default=_DEFAULTS.neutral_tol,
        help="x-y deflection that counts as neutral for a trial's start (default %(default)s)",
    )
    rules.add_argument(
        "--twist-neutral-tol",
        type=float,
        default=_DEFAULTS.twist_neutral_tol,
        help="twist that counts as neutral (default %(default)s)",
    )
    rules.add_argument(
        "--break-every",
        type=int,
        default=25,
        help="a break after this many targets (default %(default)s)",
    )
    rules.add_argument(
        "--training-targets", type=int, default=25, help="targets in training (default %(default)s)"
    )
    rules.add_argument(
        "--targets", type=int, help="targets in each main phase (default all 125; fewer for pilots)"
    )
    rules.add_argument(
        "--reach",
        choices=REACH_MODELS,
        help="reach model of the map built after the baseline (default hull; the same as "
        "--map-option reach=NAME)",
    )
    rules.add_argument(
        "--map-option",
        type=_map_option,
        action="append",
        default=[],
        metavar="NAME=VALUE",
        help="an adr.build_map option for the map built after the baseline, "
        "e.g. max_gain=null or lookup=bilinear (repeatable)",
    )
    rules.add_argument(
        "--paper",
        action="store_true",
        help="build the map exactly as the paper did: twist=keep, max_gain=None, nearest "
        "lookup, blend=0, 5 equal-width bins of 160x160 (guards stay on; see docs/departures.md)",
    )


def add_command(subparsers: Any) -> argparse.ArgumentParser:
    """Add the ``task`` subcommand to an ``argparse`` subparsers object.

    The parsed namespace's ``run`` is :func:`run_command`; call ``args.run(args)`` and exit
    with the status it returns.
    """
    p = subparsers.add_parser(
        "task",
        help="run the 3D center-out study with a participant",
        description="Run or resume a participant's center-out study: training, baseline "
        "(no remapping), map build, then ADR and ADR_s in a counterbalanced "
        "order. Running the same command on the same --out resumes it.",
    )
    _configure(p)
    p.set_defaults(run=run_command)
    return p


def _options(args: argparse.Namespace) -> TaskOptions:
    return TaskOptions(
        participant=args.participant,
        seed=args.seed,
        order=args.order,
        position_tol=args.position_tol,
        size_tol=args.size_tol,
        hold=args.hold,
        timeout=args.timeout,
        neutral_tol=args.neutral_tol,
        twist_neutral_tol=args.twist_neutral_tol,
        break_every=args.break_every,
        training_targets=args.training_targets,
        targets=args.targets,
        map_options=_map_options(args),
    )


def _map_options(args: argparse.Namespace) -> dict[str, Any]:
    options = dict(args.map_option)
    if args.reach is not None:
        options["reach"] = args.reach
    return paper_map_options(options) if args.paper else options


def _open_source(args: argparse.Namespace, window: Any) -> tuple[Any, dict[str, Any]]:
    from adr import input as adr_input

    if args.input == "replay":
        if not args.replay:
            raise ValueError("--input replay needs --replay CSV")
        return adr_input.ReplaySource(args.replay, realtime=not args.headless), {
            "input": "replay",
            "replay": args.replay,
        }
    if args.input == "scripted":
        from .scripted import ScriptedSource

        return ScriptedSource(), {"input": "scripted"}
    if args.input == "mouse":
        mouse = adr_input.MouseKeyboardSource(window=window.window, area=window.square)
        return mouse, {"input": "mouse"}
    try:
        js = adr_input.JoystickSource(
            args.device, axes=args.axes, calibrate_seconds=args.calibrate, window=window.window
        )
    except adr_input.NoJoystickError as e:
        raise adr_input.NoJoystickError(
            f"{e}; to try the task without a joystick, use --input mouse"
        ) from e
    return js, {
        "input": "joystick",
        "device": js.name,
        "axes": list(js.axes),
        "offset": js.offset.tolist(),
    }


def run_command(args: argparse.Namespace) -> int:
    """Run the subcommand from parsed arguments; returns the exit status.

    Raises:
        UsageError: options that cannot work together, or that differ from the session's.
        ValueError, OSError, RuntimeError: what :func:`adr.cli.run` reports as a failure (bad
            files, no display, no joystick).
    """
    try:
        options = _options(args)
    except ValueError as e:  # the task's rules refuse an option value: a usage error
        raise UsageError(str(e)) from e
    if args.headless and args.input not in ("replay", "scripted"):
        raise UsageError(
            "--headless runs faster than real time, so it only works with "
            "--input replay or --input scripted"
        )
    window = None
    if not args.headless:
        from .window import TaskWindow

        try:
            window = TaskWindow(fullscreen=args.fullscreen, screen=args.screen)
        except RuntimeError as e:
            raise RuntimeError(
                f"{e}; is there a display (DISPLAY)? Without one, use --headless with "
                "--input scripted or --input replay"
            ) from e
    try:
        source, info = _open_source(args, window)
        try:
            status = run_protocol(
                args.out,
                options,
                source,
                phase=args.phase,
                headless=args.headless,
                window=window,
                map_path=args.map,
                hide_condition=args.hide_condition,
                run={**info, "fullscreen": args.fullscreen},
                report=print,
            )
        except SessionMismatch as e:  # the command differs from the session it resumes
            raise UsageError(str(e)) from e
        finally:
            source.close()
        finished = all(status[p] == "done" for p in ([args.phase] if args.phase else PHASES))
        if window is not None and not window.window.has_exit and finished:
            window.wait_for_press("All done. Thank you!")
    finally:
        if window is not None:
            window.close()
    print("status: " + ", ".join(f"{p} {s}" for p, s in status.items()))
    return 0


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of ``python -m adr.task``: the same as ``adr task``."""
    from adr.cli import main as adr_main

    return adr_main(["task", *(sys.argv[1:] if argv is None else argv)])
