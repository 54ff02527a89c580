"""Benchmarks of adr's build and lookups, against adr.reference in the same run (not a test).

    python benches/bench_build.py [--quick] [--json PATH]

Times `adr.build_map` (the Rust engine) and `adr.reference.build_map` (NumPy) over table sizes
and sample counts, batch lookups per mode, and single `remap(u)` calls from Python. Every figure
is a median; ratios compare calls interleaved in this run, so load from other processes hits
both sides alike. Prints Markdown tables with the project's targets beside the figures.
"""

from __future__ import annotations

import argparse
import gc
import json
import os
import platform
import statistics
import sys
import time
from functools import partial
from typing import Any
from collections.abc import Callable

import numpy as np

import adr
from adr import _core, reference
from adr.example import synthetic_recording

RATE = 60.0
SEED = 2
Z_BINS = 5
#: A reference call slower than this is not repeated, and larger sizes skip the reference.
REFERENCE_LIMIT_S = 60.0

TARGET_BUILD_S = 2e-3
TARGET_SPEEDUP = 50.0
TARGET_NEAREST = 100e6
TARGET_EXACT = 40e6
TARGET_BILINEAR = 60e6
TARGET_CALL_S = 1e-6
#: Samples of the shape series, and the time the largest may take whatever its shape.
SHAPE_SAMPLES = (500_000, 5_000_000)
TARGET_SHAPE_S = 1.0
#: A robust-hull or star build may take at most this many times the hull build.
TARGET_REACH_RATIO = 1.5
#: Growth exponent of build time in cells between the two largest tables that still counts as linear.
LINEAR_EXPONENT = 1.1


def recording(n: int) -> tuple[np.ndarray, np.ndarray]:
    xyz, t = synthetic_recording(seconds=n / RATE, rate=RATE, seed=SEED)
    return xyz[:n], t[:n]


def timed(fn: Callable[[], Any], cpu: list[float] | None = None) -> float:
    """Wall seconds of one call; appends the process CPU seconds (every thread) to `cpu`."""
    start, start_cpu = time.perf_counter_ns(), time.process_time_ns()
    fn()
    wall = (time.perf_counter_ns() - start) * 1e-9
    if cpu is not None:
        cpu.append((time.process_time_ns() - start_cpu) * 1e-9)
    return wall


def compare_builds(
    xyz: np.ndarray, t: np.ndarray, m: int, rounds: int, with_reference: bool
) -> dict[str, Any]:
    """Interleaved rounds: one reference call, then Rust calls for at least as long (≥ 3)."""
    options: dict[str, Any] = {"resolution": m, "z_bins": Z_BINS}
    rust = lambda: adr.build_map(xyz, t, **options)  # noqa: E731
    core = lambda: _core.build_map(xyz, t, options)  # noqa: E731
    ref = lambda: reference.build_map(xyz, t, **options)  # noqa: E731
    rust()  # warm-up
    res: dict[str, Any] = {"n": len(t), "resolution": m, "cells": m * m * Z_BINS}
    for key in ("rust", "core", "reference", "rust_cpu", "reference_cpu"):
        res[key] = []
    gc.collect()
    for _ in range(rounds):
        budget = 0.0
        if with_reference:
            budget = timed(ref, res["reference_cpu"])
            res["reference"].append(budget)
            if budget > REFERENCE_LIMIT_S:
                with_reference = False
        k, spent = 0, 0.0
        while k < 3 or (spent < min(budget, 1.0) and k < 50):
            spent += (dt := timed(rust, res["rust_cpu"]))
            res["rust"].append(dt)
            res["core"].append(timed(core))
            k += 1
    for key in ("rust", "core", "reference", "rust_cpu", "reference_cpu"):
        res[key + "_median"] = statistics.median(res[key]) if res[key] else None
    res["ratio"] = res["reference_median"] / res["rust_median"] if res["reference_median"] else None
    return res


def reach_models(xyz: np.ndarray, t: np.ndarray, rounds: int) -> dict[str, Any]:
    """Each reach model's engine build at 160×160×5, in interleaved rounds (hull, robust hull,
    star, hull, ...), with the oracle's build of each once for scale."""
    models = adr.REACH_MODELS
    opts = {m: {"resolution": 160, "z_bins": Z_BINS, "reach": m} for m in models}
    wall: dict[str, list[float]] = {m: [] for m in models}
    cpu: dict[str, list[float]] = {m: [] for m in models}
    for m in models:
        _core.build_map(xyz, t, opts[m])  # warm-up
    gc.collect()
    for _ in range(rounds):
        for m in models:
            for _ in range(5):
                wall[m].append(timed(partial(_core.build_map, xyz, t, opts[m]), cpu[m]))
    res: dict[str, Any] = {}
    for m in models:
        ref = timed(partial(reference.build_map, xyz, t, **opts[m]))
        res[m] = {
            "wall": statistics.median(wall[m]),
            "cpu": statistics.median(cpu[m]),
            "reference": ref,
        }
    for m in models:
        res[m]["ratio"] = res[m]["wall"] / res["hull"]["wall"]
        res[m]["cpu_ratio"] = res[m]["cpu"] / res["hull"]["cpu"]
    return res


def lookup_rates(xyz: np.ndarray, t: np.ndarray, n: int, repeats: int) -> dict[str, Any]:
    """Samples/s of one batch call on n inputs uniform over U, per lookup mode (160×160×5), and of
    a plain copy of the input (what any array-in, array-out call pays for memory)."""
    u = np.random.default_rng(SEED).uniform(-1.0, 1.0, (n, 3))
    out: dict[str, Any] = {"n": n}
    calls: dict[str, Callable[[], Any]] = {"copy": u.copy}
    for mode in ("nearest", "bilinear", "exact"):
        calls[mode] = partial(adr.build_map(xyz, t, lookup=mode), u)
    for name, call in calls.items():
        call()
        cpu: list[float] = []
        times = [timed(call, cpu) for _ in range(repeats)]
        wall = statistics.median(times)
        out[name] = {
            "times": times,
            "cpu": cpu,
            "median": wall,
            "rate": n / wall,
            "cpu_rate": n / statistics.median(cpu),
        }
    return out


def shape_cloud(shape: str, n: int) -> tuple[np.ndarray, np.ndarray]:
    """n samples at 1 kHz: uniform over a square of reach; slow sweeps along a circle of reach
    (nearly every sample a hull vertex: the hardest case for the hull); or a slow sweep whose
    radius swells and shrinks over an ellipse (samples crowd one support radius inside a dense
    rim: the hardest case for the vertex support)."""
    t = np.arange(n) / 1000.0
    if shape == "uniform":
        return np.random.default_rng(SEED).uniform(-0.6, 0.6, (n, 3)), t
    if shape == "sweep":
        r = 0.5 + 0.5 * np.abs(np.sin(0.037 * t))
        a = 0.08 * t
        return np.column_stack(
            [0.6 * r * np.cos(a), 0.4 * r * np.sin(a), 0.1 + 0.4 * np.sin(0.023 * t)]
        ), t
    a = np.linspace(0.0, 2 * np.pi * 5, n)
    return np.column_stack([0.6 * np.cos(a), 0.6 * np.sin(a), 0.3 * np.sin(a / 7)]), t


def shape_builds(counts: tuple[int, ...], repeats: int) -> list[dict[str, Any]]:
    """Build time (160×160×5) per sample count, shape and reach model (the convex hull, and the
    star, whose track crosses rays between samples): linear whatever the shape."""
    out = []
    for n in counts:
        for shape in ("uniform", "circle", "sweep"):
            xyz, t = shape_cloud(shape, n)
            for reach in ("hull", "star"):
                # Uniform jumps would all be omitted as unstable: keep them, to build from all n.
                options = {"omit_unstable": shape != "uniform", "reach": reach}
                cpu: list[float] = []
                build = partial(adr.build_map, xyz, t, **options)
                times = [timed(build, cpu) for _ in range(repeats)]
                out.append(
                    {
                        "n": n,
                        "shape": shape,
                        "reach": reach,
                        "median": statistics.median(times),
                        "cpu_median": statistics.median(cpu),
                    }
                )
                print(
                    f"shape {shape:>7} {reach:>4} n={n:>9,}: {ms(out[-1]['median'])}",
                    file=sys.stderr,
                )
    return out


def call_latency(remap: adr.RemapSet, u: Any, blocks: int, calls: int) -> dict[str, Any]:
    """Median over blocks of the mean time of one call (a block of calls hides the timer's cost)."""
    per_call = []
    for _ in range(blocks):
        start = time.perf_counter_ns()
        for _ in range(calls):
            remap(u)
        per_call.append((time.perf_counter_ns() - start) * 1e-9 / calls)
    return {"per_call": per_call, "median": statistics.median(per_call)}


def machine() -> str:
    model = platform.processor() or platform.machine()
    try:
        with open("/proc/cpuinfo") as f:
            model = next(
                line.split(":", 1)[1].strip() for line in f if line.startswith("model name")
            )
    except (OSError, StopIteration):
        pass
    return f"{model}, {os.cpu_count()} cores"


def ms(s: float | None) -> str:
    if s is None:
        return "skipped"
    return f"{s * 1e3:.2f} ms" if s < 0.1 else f"{s * 1e3:.0f} ms" if s < 1 else f"{s:.2f} s"


def rate(r: dict[str, Any]) -> str:
    return (
        f"{r['rate'] / 1e6:.1f} M/s ({r['cpu_rate'] / 1e6:.1f} M/s CPU; "
        f"{1e9 / r['cpu_rate']:.1f} ns CPU a sample)"
    )


def ok(met: bool) -> str:
    return "yes" if met else "**no**"


def report(r: dict[str, Any]) -> str:
    builds = r["builds"]
    main = next(b for b in builds if b["n"] == 50_000 and b["resolution"] == 160)
    res_series = sorted((b for b in builds if b["n"] == 50_000), key=lambda b: b["cells"])
    top, below = res_series[-1], res_series[-2]
    # Growth judged on CPU time, which load from other processes does not inflate.
    exponent = np.log(top["rust_cpu_median"] / below["rust_cpu_median"]) / np.log(
        top["cells"] / below["cells"]
    )
    wall_exponent = np.log(top["rust_median"] / below["rust_median"]) / np.log(
        top["cells"] / below["cells"]
    )
    marginal = (top["rust_cpu_median"] - below["rust_cpu_median"]) / (top["cells"] - below["cells"])
    lk, call_a, call_l = r["lookup"], r["call_array"]["median"], r["call_list"]["median"]
    reach = r["reach_models"]
    lines = [
        f"Machine: {r['machine']} (shared; medians, ratios from interleaved calls in one run). "
        f"Python {r['python']}, NumPy {r['numpy']}, adr {r['adr']}.",
        "",
        "| measure | adr | target | met |",
        "| --- | ---: | ---: | :---: |",
        f"| `build_map`, 50k samples, 160×160×5 (wall; CPU over all threads) | {ms(main['rust_median'])} "
        f"({ms(main['rust_cpu_median'])} CPU) | ≤ 2 ms | {ok(main['rust_median'] <= TARGET_BUILD_S)} |",
        f"| speed-up over `adr.reference` (same data, same run) | {main['ratio']:.1f}× "
        f"({ms(main['reference_median'])}) | ≥ 50× | {ok(main['ratio'] >= TARGET_SPEEDUP)} |",
        f"| batch lookup, nearest ({lk['n']:,} samples; wall, and per CPU second) | {rate(lk['nearest'])} | ≥ 100 M/s "
        f"| {ok(lk['nearest']['rate'] >= TARGET_NEAREST)} |",
        f"| batch lookup, bilinear | {rate(lk['bilinear'])} | ≥ 60 M/s "
        f"| {ok(lk['bilinear']['rate'] >= TARGET_BILINEAR)} |",
        f"| batch lookup, exact | {rate(lk['exact'])} | ≥ 40 M/s | {ok(lk['exact']['rate'] >= TARGET_EXACT)} |",
        f"| for scale: `u.copy()` of the same input | {rate(lk['copy'])} | — | |",
        f"| one `remap(u)` call, u a (3,) float64 array | {call_a * 1e6:.2f} µs | ≤ 1 µs "
        f"| {ok(call_a <= TARGET_CALL_S)} |",
        f"| one `remap(u)` call, u a list of 3 floats | {call_l * 1e6:.2f} µs | ≤ 1 µs "
        f"| {ok(call_l <= TARGET_CALL_S)} |",
        f"| build growth in cells, {below['resolution']}² → {top['resolution']}² (CPU; wall) "
        f"| exponent {exponent:.2f} "
        f"({wall_exponent:.2f} wall), {marginal * 1e9:.1f} ns CPU per added cell | linear (≤ {LINEAR_EXPONENT}) "
        f"| {ok(exponent <= LINEAR_EXPONENT)} |",
        "",
        "| samples | table | cells | adr | adr CPU | of which engine | adr.reference | ratio | adr per cell |",
        "| ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: |",
    ]
    for b in builds:
        ratio = "—" if b["ratio"] is None else f"{b['ratio']:.1f}×"
        # Per cell only along the resolution series (same samples), where it shows the growth.
        per_cell = f"{b['rust_median'] / b['cells'] * 1e9:.1f} ns" if b["n"] == 50_000 else "—"
        lines.append(
            f"| {b['n']:,} | {b['resolution']}×{b['resolution']}×{Z_BINS} | {b['cells']:,} | {ms(b['rust_median'])} "
            f"| {ms(b['rust_cpu_median'])} "
            f"| {ms(b['core_median'])} | {ms(b['reference_median'])} | {ratio} | {per_cell} |"
        )
    largest = [b for b in r["shapes"] if b["n"] == max(SHAPE_SAMPLES)]
    lines += [
        "",
        "| samples | shape | reach | build | build CPU | per sample |",
        "| ---: | --- | --- | ---: | ---: | ---: |",
    ]
    for b in r["shapes"]:
        lines.append(
            f"| {b['n']:,} | {b['shape']} | {b['reach']} | {ms(b['median'])} "
            f"| {ms(b['cpu_median'])} | {b['median'] / b['n'] * 1e9:.0f} ns |"
        )
    verdicts = []
    for model in ("hull", "star"):
        worst = max((b["median"] for b in largest if b["reach"] == model), default=float("nan"))
        verdicts.append(f"{model} {ok(worst <= TARGET_SHAPE_S)} (slowest {ms(worst)})")
    lines.append(
        f"\n{max(SHAPE_SAMPLES):,} samples whatever their shape ≤ {TARGET_SHAPE_S:.0f} s: "
        + "; ".join(verdicts)
        + "."
    )
    lines += [
        "",
        "Reach models, 50k samples, 160×160×5 (`adr._core.build_map`; interleaved rounds):",
        "",
        "| reach | wall | CPU | × hull (wall; CPU) | target | met | adr.reference |",
        "| --- | ---: | ---: | ---: | ---: | :---: | ---: |",
    ]
    for name, m in reach.items():
        target = "—" if name == "hull" else f"≤ {TARGET_REACH_RATIO}× hull"
        met = "" if name == "hull" else ok(m["cpu_ratio"] <= TARGET_REACH_RATIO)
        lines.append(
            f"| {name} | {ms(m['wall'])} | {ms(m['cpu'])} | {m['ratio']:.2f}×; "
            f"{m['cpu_ratio']:.2f}× | {target} | {met} | {ms(m['reference'])} |"
        )
    if r["skipped"]:
        lines += [
            "",
            f"Reference skipped for {', '.join(r['skipped'])}: one call took over {REFERENCE_LIMIT_S:.0f} s.",
        ]
    lines += [
        "",
        '"adr" is wall time; "adr CPU" is the process CPU time of the same calls, over every thread (the '
        'table fill uses all cores), which load from other processes does not inflate. "of which engine" is '
        "`adr._core.build_map` alone; the rest is Python-side conversion (the profile dict). "
        "Lookups: inputs uniform over U = [-1, 1]³.",
    ]
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> None:
    ap = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    ap.add_argument("--quick", action="store_true", help="fewer sizes and repeats (a smoke test)")
    ap.add_argument("--json", metavar="PATH", help="also save the raw numbers to PATH")
    args = ap.parse_args(argv)

    resolutions = (40, 160) if args.quick else (40, 80, 160, 320, 640)
    counts = (5_000, 50_000) if args.quick else (5_000, 50_000, 500_000)
    rounds = 2 if args.quick else 5
    lookup_n = 200_000 if args.quick else 1_000_000

    data = {n: recording(n) for n in counts}
    # Resolutions at 50k first, then sample counts at 160 (the 50k point is shared).
    plan = [(50_000, m) for m in resolutions] + [(n, 160) for n in counts if n != 50_000]
    builds, skipped = [], []
    with_reference = {"resolution": True, "samples": True}
    for n, m in plan:
        series = "resolution" if n == 50_000 else "samples"
        xyz, t = data[n]
        # Fewer rounds for the largest sizes, where one reference call takes seconds.
        big = m * m * n > 160 * 160 * 50_000
        b = compare_builds(xyz, t, m, max(2, rounds - 2) if big else rounds, with_reference[series])
        if b["reference"] and max(b["reference"]) > REFERENCE_LIMIT_S:
            with_reference[series] = False
        if not b["reference"]:
            skipped.append(f"{n:,} samples at {m}×{m}×{Z_BINS}")
        builds.append(b)
        progress = f"build n={n:>7,} m={m:>4}: adr {ms(b['rust_median'])}, reference {ms(b['reference_median'])}"
        print(progress, file=sys.stderr)

    xyz, t = data[50_000]
    reach = reach_models(xyz, t, 2 if args.quick else 6)
    lookup = lookup_rates(xyz, t, lookup_n, 5 if args.quick else 15)
    remap = adr.build_map(xyz, t)
    blocks, calls = (50, 1000) if args.quick else (200, 2000)
    call_array = call_latency(remap, np.array([0.3, -0.2, 0.1]), blocks, calls)
    call_list = call_latency(remap, [0.3, -0.2, 0.1], blocks, calls)
    shapes = shape_builds(SHAPE_SAMPLES[:1] if args.quick else SHAPE_SAMPLES, 3)

    result = {
        "machine": machine(),
        "shapes": shapes,
        "python": platform.python_version(),
        "numpy": np.__version__,
        "adr": adr.__version__,
        "quick": args.quick,
        "builds": builds,
        "skipped": skipped,
        "lookup": lookup,
        "reach_models": reach,
        "call_array": call_array,
        "call_list": call_list,
    }
    print(report(result))
    if args.json:
        with open(args.json, "w") as f:
            json.dump(result, f, indent=1)


if __name__ == "__main__":
    main()
