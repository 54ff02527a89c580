"""compare.json and a self-contained compare.html (inline SVG, no scripts, opens offline)."""

from __future__ import annotations

import html
import json
import math
import os
from typing import Any

from adr.atomic import atomic_open

__all__ = ["COLOURS", "write_report"]

#: One colour per visit (Okabe–Ito: distinct for colour-blind readers), in date order.
COLOURS = ("#0072B2", "#E69F00", "#009E73", "#CC79A7", "#D55E00", "#56B4E9", "#F0E442", "#000000")


def _colour(i: int) -> str:
    return COLOURS[i % len(COLOURS)]


def _gate_radius(gate: str, a: float) -> float:
    return 1.0 if gate == "circle" else 1.0 / max(abs(math.cos(a)), abs(math.sin(a)))


def polar_svg(result: dict[str, Any], gate: str = "square", size: int = 360) -> str:
    """The pooled reach of every visit, overlaid in the control square (forward up)."""
    c, s = size / 2, size / 2 - 10
    parts = [
        f'<svg xmlns="http://www.w3.org/2000/svg" width="{size}" height="{size}" '
        f'viewBox="0 0 {size} {size}" role="img" aria-label="reach per visit">',
        f'<rect x="{c - s}" y="{c - s}" width="{2 * s}" height="{2 * s}" fill="none" '
        'stroke="#888"/>',
        f'<line x1="{c - s}" y1="{c}" x2="{c + s}" y2="{c}" stroke="#ddd"/>',
        f'<line x1="{c}" y1="{c - s}" x2="{c}" y2="{c + s}" stroke="#ddd"/>',
    ]
    for i, v in enumerate(result["visits"]):
        reach = v["measures"]["reach"][0]
        pts = []
        for k, r in enumerate(reach):
            a = 2 * math.pi * k / len(reach)
            rr = r * _gate_radius(gate, a)
            pts.append(f"{c + rr * s * math.cos(a):.1f},{c - rr * s * math.sin(a):.1f}")
        parts.append(
            f'<polygon class="visit" data-visit="{i}" points="{" ".join(pts)}" fill="none" '
            f'stroke="{_colour(i)}" stroke-width="2"/>'
        )
    parts.append("</svg>")
    return "".join(parts)


def change_svg(change: dict[str, Any], width: int = 720, height: int = 260) -> str:
    """Relative change of the pooled reach per direction (0–359°), with its 95 % band."""
    ch = change["changes"]["reach"]
    est = ch["estimate"][0]
    low = ch["low"][0] if ch["low"] is not None else None
    high = ch["high"][0] if ch["high"] is not None else None
    values = [v for v in est + (low or []) + (high or []) if v is not None and math.isfinite(v)]
    span = max([0.1] + [abs(v) for v in values])
    pad = 40

    def x(k: int) -> float:
        return pad + (width - 2 * pad) * k / 359

    def y(v: float) -> float:
        return height / 2 - (height / 2 - 20) * v / span

    parts = [
        f'<svg xmlns="http://www.w3.org/2000/svg" width="{width}" height="{height}" '
        f'viewBox="0 0 {width} {height}" role="img" aria-label="change by direction">',
        f'<line x1="{pad}" y1="{y(0)}" x2="{width - pad}" y2="{y(0)}" stroke="#888"/>',
    ]
    for deg in range(0, 360, 45):
        parts.append(
            f'<text x="{x(deg)}" y="{height - 4}" font-size="10" text-anchor="middle">{deg}°</text>'
        )
    for v in (-span, span):
        parts.append(
            f'<text x="{pad - 4}" y="{y(v) + 4}" font-size="10" text-anchor="end">'
            f"{v * 100:+.0f}%</text>"
        )
    if low is not None and high is not None:
        ok = [k for k in range(360) if low[k] is not None and high[k] is not None]
        band = [f"{x(k):.1f},{y(high[k]):.1f}" for k in ok]
        band += [f"{x(k):.1f},{y(low[k]):.1f}" for k in reversed(ok)]
        parts.append(
            f'<polygon class="band" points="{" ".join(band)}" fill="#0072B2" '
            'fill-opacity="0.2" stroke="none"/>'
        )
    line = [
        f"{x(k):.1f},{y(v):.1f}" for k, v in enumerate(est) if v is not None and math.isfinite(v)
    ]
    parts.append(
        f'<polyline class="estimate" points="{" ".join(line)}" fill="none" stroke="#0072B2" '
        'stroke-width="2"/>'
    )
    parts.append("</svg>")
    return "".join(parts)


def coverage_svg(result: dict[str, Any], width: int = 720, height: int = 220) -> str:
    """Pooled coverage per visit over time (in date order), with 95 % intervals."""
    vs = result["visits"]
    covs = [v["measures"]["coverage"][0] for v in vs]
    cis = [v["bootstrap"]["coverage_ci"] if v["bootstrap"] else None for v in vs]
    top = max(covs + [c[1] for c in cis if c]) * 1.15 or 1.0
    pad = 50

    def x(i: int) -> float:
        return pad + (width - 2 * pad) * (i / max(len(vs) - 1, 1))

    def y(v: float) -> float:
        return height - 30 - (height - 50) * v / top

    parts = [
        f'<svg xmlns="http://www.w3.org/2000/svg" width="{width}" height="{height}" '
        f'viewBox="0 0 {width} {height}" role="img" aria-label="coverage over time">',
        f'<line x1="{pad}" y1="{y(0)}" x2="{width - pad}" y2="{y(0)}" stroke="#888"/>',
        f'<text x="{pad - 6}" y="{y(top / 1.15) + 4}" font-size="10" text-anchor="end">'
        f"{top / 1.15:.0%}</text>",
    ]
    for i, (v, c) in enumerate(zip(vs, cis)):
        if c:
            parts.append(
                f'<line class="ci" x1="{x(i)}" y1="{y(c[0])}" x2="{x(i)}" y2="{y(c[1])}" '
                f'stroke="{_colour(i)}" stroke-width="2"/>'
            )
        parts.append(
            f'<text x="{x(i)}" y="{height - 10}" font-size="10" text-anchor="middle">'
            f"{html.escape(v['date'][:10])}</text>"
        )
    pts = " ".join(f"{x(i):.1f},{y(v):.1f}" for i, v in enumerate(covs))
    parts.append(f'<polyline points="{pts}" fill="none" stroke="#444" stroke-width="1.5"/>')
    for i, v in enumerate(covs):
        parts.append(f'<circle cx="{x(i):.1f}" cy="{y(v):.1f}" r="4" fill="{_colour(i)}"/>')
    parts.append("</svg>")
    return "".join(parts)


def _html(result: dict[str, Any], gate: str) -> str:
    e = html.escape
    rows = []
    for i, v in enumerate(result["visits"]):
        m = v["measures"]
        rows.append(
            f'<tr><td><span style="color:{_colour(i)}">&#9632;</span> {e(v["label"])}</td>'
            f"<td>{e(v['date'][:10])}</td><td>{e(v['kind'])}</td><td>{v['samples']}</td>"
            f"<td>{m['coverage'][0]:.1%}</td><td>{m['z_minus']:.2f}</td><td>{m['z_plus']:.2f}</td>"
            f"<td>{m['speed_bound']:.2f}</td><td>{m['omitted']:.1%}</td></tr>"
        )
    sections = []
    for c in result["changes"]:
        flags = "".join(f"<li>{e(f)}</li>" for f in c["flags"])
        bins = c["changes"]["coverage"]
        cells = []
        for b in range(len(bins["estimate"])):
            est = bins["estimate"][b]
            lo = bins["low"][b] if bins["low"] is not None else None
            hi = bins["high"][b] if bins["high"] is not None else None
            ci = (
                f" ({lo * 100:+.0f} to {hi * 100:+.0f}%)"
                if lo is not None and hi is not None
                else ""
            )
            name = "pooled" if b == 0 else f"bin {b}"
            value = "-" if est is None else f"{est * 100:+.0f}%"
            cells.append(f"<td>{name}: {value}{ci}</td>")
        sections.append(
            f"<h2>{e(c['to'])} ({e(c['to_date'][:10])}) against {e(c['from'])} "
            f'({e(c["from_date"][:10])})</h2><ul class="flags">{flags}</ul>'
            f"<p>Change of the pooled reach by direction (0° right, 90° forward); the band is "
            f"the 95% interval.</p>{change_svg(c)}"
            f"<p>Coverage change per twist bin:</p><table><tr>{''.join(cells)}</tr></table>"
        )
    notes = "".join(f"<li>{e(n)}</li>" for n in result["notes"])
    return f"""<!DOCTYPE html>
<html lang="en"><head><meta charset="utf-8"><title>adr compare</title>
<style>body{{font-family:sans-serif;max-width:900px;margin:2em auto;color:#222}}
table{{border-collapse:collapse}}td,th{{padding:2px 8px;border-bottom:1px solid #ddd}}
.flags li{{font-weight:bold}}</style></head><body>
<h1>Reach over time</h1>
<table><tr><th>visit</th><th>date</th><th>kind</th><th>samples</th><th>coverage</th>
<th>Z-</th><th>Z+</th><th>speed bound</th><th>omitted unstable</th></tr>{"".join(rows)}</table>
<h2>Reach per visit</h2>{polar_svg(result, gate)}
<h2>Coverage over time</h2>{coverage_svg(result)}
{"".join(sections)}
{f"<h2>Notes</h2><ul>{notes}</ul>" if notes else ""}
<p>Intervals: block bootstrap over {result["bootstrap"]["block_seconds"]:g} s blocks,
{result["bootstrap"]["replicates"]} replicates, seed {result["bootstrap"]["seed"]}.
A finding needs its 95% interval to exclude zero and a change of at least
{result["min_change"]:.0%}.</p>
</body></html>
"""


def write_report(
    result: dict[str, Any], folder: str | os.PathLike[str], gate: str = "square"
) -> None:
    """Writes ``compare.json`` and ``compare.html`` into ``folder`` (created if missing)."""
    os.makedirs(folder, exist_ok=True)
    with atomic_open(os.path.join(folder, "compare.json"), "w", encoding="utf-8") as f:
        json.dump(result, f, indent=1, allow_nan=False, default=_jsonable)
        f.write("\n")
    with atomic_open(os.path.join(folder, "compare.html"), "w", encoding="utf-8") as f:
        f.write(_html(result, gate))


def _jsonable(v: Any) -> Any:
    raise TypeError(f"not JSON: {type(v).__name__}")
