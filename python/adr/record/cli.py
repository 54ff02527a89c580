"""``adr record``: make the recording a map is built from.

With a window (the default) it runs the guided calibration; with ``--seconds`` it records that
long without one (a joystick in real time, a replay as fast as it reads). Either way it writes
the ``t,x,y,z`` CSV and its JSON sidecar, and with ``--build DIR`` builds the map at once.
"""

from __future__ import annotations

import argparse
import sys
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np

from adr.input import InputSource
from adr.recording import now_iso, sidecar_path, write_recording, write_sidecar

from .calibration import Calibration

__all__ = ["add_command", "record_headless", "summary_lines"]


def summary_lines(xyz: np.ndarray, t: np.ndarray, options: dict[str, Any]) -> list[str]:
    """The profile summary with the build's warnings, or why no map could be built."""
    import adr

    if len(t) == 0:
        return ["warning         no samples were recorded"]
    try:
        profile = adr.bias_profile(xyz, t, **options)
    except ValueError as e:
        return [f"warning         no map can be built from this recording: {e}"]
    return profile.summary().splitlines()


def record_headless(
    source: InputSource,
    calibration: Calibration,
    seconds: float,
    *,
    realtime: bool,
    rate: float = 60.0,
    clock: Callable[[], float] = time.monotonic,
    sleep: Callable[[float], None] = time.sleep,
) -> None:
    """Records for ``seconds`` without a window.

    A real-time source (a joystick) is read ``rate`` times a second for ``seconds`` of the
    clock; a fast replay is read sample by sample until ``seconds`` of its own time have passed
    or it ends.
    """
    if realtime:
        start = clock()
        while clock() - start < seconds:
            calibration.add(*source.read())
            sleep(1.0 / rate)
        return
    first: float | None = None
    while not getattr(source, "finished", False):
        t, u = source.read()
        first = t if first is None else first
        if t - first > seconds:
            break
        calibration.add(t, u)


def _open_source(args: argparse.Namespace) -> tuple[InputSource | None, dict[str, Any]]:
    """The source and what the sidecar says about it; None for the mouse (the window feeds it)."""
    from adr.input import JoystickSource, ReplaySource

    if args.source == "joystick":
        device: int | str = int(args.device) if args.device.isdigit() else args.device
        axes = tuple(None if a in ("", "none") else a for a in args.axes.split(","))
        if args.calibrate > 0:
            print(f"adr record: leave the stick at rest for {args.calibrate:g} s (centring)")
        js = JoystickSource(device, axes=axes, calibrate_seconds=args.calibrate)
        meta = {"device": js.name, "axes": list(js.axes), "centre": js.offset.tolist()}
        return js, meta
    if args.source == "replay":
        from adr.example import example_path

        path = Path(args.recording) if args.recording else example_path()
        # Headless, and the tests' fast window (--per-frame), read it as fast as they go.
        src = ReplaySource(path, realtime=args.seconds is None and args.per_frame == 1)
        meta = {"device": f"replay of {path.name}", "axes": ["x", "y", "z"], "centre": [0.0] * 3}
        return src, meta
    meta = {"device": "mouse", "axes": ["mouse x", "mouse y", "wheel or Q/E"], "centre": [0.0] * 3}
    return None, meta


def _run(args: argparse.Namespace) -> int:
    from adr.input import MouseKeyboardSource, NoJoystickError

    if args.recording and args.source != "replay":
        raise ValueError(f"--recording is for --source replay, not --source {args.source}")
    if args.seconds is not None and not args.seconds > 0:
        raise ValueError(f"--seconds must be positive, got {args.seconds}")
    if args.seconds is not None and args.source == "mouse":
        raise ValueError("--seconds records without a window; the mouse needs one")
    out = Path(args.out)
    if out.suffix.lower() != ".csv":
        raise ValueError(f"--out must name a .csv file, got {args.out!r}")
    options = {"z_bins": args.z_bins, "gate": args.gate}
    calibration = Calibration(z_bins=args.z_bins, gate=args.gate, settle=args.settle)

    try:
        source, meta = _open_source(args)
    except NoJoystickError as e:
        print(f"adr record: error: {e}", file=sys.stderr)
        print(
            "adr record: without a joystick, use --source mouse or --source replay", file=sys.stderr
        )
        return 1
    started = now_iso()
    finished_by = "time"
    try:
        if args.seconds is not None:
            assert source is not None
            record_headless(source, calibration, args.seconds, realtime=args.source == "joystick")
        else:
            from .window import RecordWindow

            mouse = None
            if source is None:
                mouse = MouseKeyboardSource(size=(400, 400))
                source = mouse
            js = getattr(source, "joystick", None)
            buttons = (lambda: any(js.buttons)) if js is not None else None
            win = RecordWindow(
                calibration,
                source,
                lambda xyz, t: summary_lines(xyz, t, options),
                mouse=mouse,
                buttons=buttons,
                per_frame=args.per_frame,
            )
            win.run(frames=args.frames, screenshot=args.screenshot)
            finished_by = win.finished_by or "window closed"
    except RuntimeError as e:
        print(
            f"adr record: error: {e}; is there a display (DISPLAY)? --seconds records without one",
            file=sys.stderr,
        )
        return 1
    finally:
        if source is not None:
            source.close()

    xyz, t = calibration.samples
    rate = (len(t) - 1) / (t[-1] - t[0]) if len(t) > 1 and t[-1] > t[0] else None
    status = calibration.status()
    warnings = [
        line.split(None, 1)[1]
        for line in summary_lines(xyz, t, options)
        if line.startswith("warning")
    ]
    out.parent.mkdir(parents=True, exist_ok=True)
    write_recording(out, xyz, t)
    write_sidecar(
        sidecar_path(out),
        {
            **meta,
            "source": args.source,
            "date": started,
            "rate": rate,
            "seconds": float(t[-1] - t[0]) if len(t) else 0.0,
            "samples": int(len(t)),
            "missing_reads": calibration.missing,
            "finished_by": finished_by,
            "coverage": list(status.coverage),
            "warnings": warnings,
        },
    )
    print(f"recorded        {len(t)} samples, {status.overall:.0%} mean coverage per twist bin")
    for line in summary_lines(xyz, t, options):
        print(line)
    print(f"wrote           {out}, {sidecar_path(out)}")
    if args.build:
        from adr.cli import main as adr_main

        return adr_main(
            ["build", str(out), "-o", args.build, "--z-bins", str(args.z_bins), "--gate", args.gate]
        )
    return 0


DESCRIPTION = (
    "Record a person's reach for a map: a guided calibration in a window that shows the reach "
    "growing and what is not reached yet, and finishes by itself when the reach stops growing "
    "(or on Space, Enter or a joystick button). Writes a t,x,y,z CSV and a JSON sidecar."
)


def add_command(subparsers: Any) -> argparse.ArgumentParser:
    """Adds the ``record`` subcommand to an ``adr`` command line's subparsers."""
    p: argparse.ArgumentParser = subparsers.add_parser(
        "record", help="record a person's reach (guided calibration)", description=DESCRIPTION
    )
    p.add_argument(
        "--out", required=True, help="the recording to write (.csv; a .json sidecar goes beside it)"
    )
    p.add_argument("--source", choices=["joystick", "mouse", "replay"], default="joystick")
    p.add_argument(
        "--recording", help="for --source replay: the CSV to play (default: the example)"
    )
    p.add_argument("--device", default="0", help="joystick index or part of its name (default: 0)")
    p.add_argument(
        "--axes", default="x,y,rz", help="joystick axes for x, y and twist (default: x,y,rz)"
    )
    p.add_argument(
        "--calibrate",
        type=float,
        default=1.0,
        help="seconds to measure the joystick's resting centre (0: none)",
    )
    p.add_argument(
        "--seconds", type=float, help="record this long without a window (joystick or replay)"
    )
    p.add_argument(
        "--settle",
        type=float,
        default=5.0,
        help="finish when the reach has not grown by 1%% for this many seconds (default: 5)",
    )
    p.add_argument("--z-bins", type=int, default=5, help="twist bins shown and built (default: 5)")
    p.add_argument("--gate", choices=["square", "circle"], default="square")
    p.add_argument("--build", metavar="DIR", help="build the map into DIR straight away")
    p.add_argument("--frames", type=int, help=argparse.SUPPRESS)  # tests: close after N frames
    p.add_argument("--screenshot", help=argparse.SUPPRESS)  # tests: save the last frame
    p.add_argument("--per-frame", type=int, default=1, help=argparse.SUPPRESS)  # tests: fast replay
    p.set_defaults(run=_run)
    return p
