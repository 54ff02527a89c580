"""The report's figures, drawn with matplotlib's object API (no pyplot state, no display).

- :func:`target_effects_figure`: per twist level a 5×5 grid of targets coloured by the effect of
  remapping (green / blue / red / gray), and the path length change of the blue ones, delivered
  and raw (the paper's Fig. 3 idea).
- :func:`time_figure`: the paired difference in time to first reach per participant and
  condition with its CI (the paper's Fig. 4, paired).
- :func:`survival_figure`: Kaplan–Meier curves of first reach per condition.
- :func:`tally_figure`: the colour tallies as stacked bars.
- :func:`reach_profile_figure`: the polar reach profile against the gate.
- :func:`reach_hulls_figure`: per twist bin, the baseline samples, the reach hull, the map's
  level sets and rays (the paper's Fig. 1 idea).
- :func:`displacement_figure`: where the map moves points, per twist bin, and its twist curve.

Every function returns a :class:`matplotlib.figure.Figure`; :func:`png` renders one.
"""

from __future__ import annotations

import io
import math
from typing import Any
from collections.abc import Sequence

import numpy as np
from matplotlib.cm import ScalarMappable
from matplotlib.colors import LinearSegmentedColormap, Normalize, TwoSlopeNorm
from matplotlib.lines import Line2D
from matplotlib.figure import Figure
from matplotlib.patches import Polygon, Rectangle
from numpy.typing import NDArray

from adr import _core
from adr.analysis.metrics import (
    COLOURS,
    LEVELS,
    REFERENCE,
    REMAPPED,
    ParticipantAnalysis,
    target_levels,
)

__all__ = [
    "COLOUR_HEX",
    "CONDITION_LABELS",
    "displacement_figure",
    "png",
    "reach_hulls_figure",
    "reach_profile_figure",
    "survival_figure",
    "tally_figure",
    "target_effects_figure",
    "time_figure",
]

COLOUR_HEX = {"green": "#2ca02c", "blue": "#1f77b4", "red": "#d62728", "gray": "#a0a0a0"}
CONDITION_LABELS = {"noADR": "¬ADR", "ADR": "ADR", "ADR_s": "ADR$_s$"}
# Colours keep one meaning across the report: green / blue / red / gray are the tally's only;
# the conditions are black, brown and pink; a change is purple (less) to orange (more).
_CONDITION_HEX = {"noADR": "#000000", "ADR": "#8c564b", "ADR_s": "#e377c2"}
# Black marks targets not reached both ways.
_CHANGE_CMAP = LinearSegmentedColormap.from_list("change", ["#542788", "#f7f7f7", "#e66101"])


def png(fig: Figure, dpi: int = 90) -> bytes:
    """The figure as PNG bytes."""
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=dpi)
    return buf.getvalue()


# A row of the target figure is one image: five 5x5 blocks (one per twist level) with a blank
# column between them; drawing one axes per row instead of one per panel keeps it fast.
_BLOCK = 6


def _cell(target_id: int) -> tuple[int, int]:
    """(row, column) of a target in a row image."""
    ix, iy, iz = target_levels(target_id)
    return iy, iz * _BLOCK + ix


def _rgb(hex_colour: str) -> tuple[float, float, float]:
    h = hex_colour.lstrip("#")
    return tuple(int(h[i : i + 2], 16) / 255.0 for i in (0, 2, 4))  # type: ignore[return-value]


def target_effects_figure(pa: ParticipantAnalysis) -> Figure | None:
    """Rows per remapped condition: colours, raw and delivered reach-path change; in each
    row the five twist levels side by side, x right and y up within each. None when no
    condition could be compared."""
    conds = [c for c in REMAPPED if c in pa.comparisons]
    if not conds:
        return None
    rows = [(c, kind) for c in conds for kind in ("colour", "raw", "path")]
    changes = [
        v
        for c in conds
        for cmp in pa.comparisons[c]
        for v in (cmp.reach_relative, cmp.raw_reach_relative)
        if math.isfinite(v)
    ]
    # A robust scale: one trial that wandered for its whole time limit would wash out the rest.
    vmax = float(np.percentile(np.abs(changes), 95)) if changes else 0.0
    vmax = max(vmax, 1e-6)
    norm = TwoSlopeNorm(vcenter=0.0, vmin=-vmax, vmax=vmax)
    label = {"colour": "reaching", "raw": "raw reach\npath", "path": "delivered\nreach path"}
    width = 5 * _BLOCK - 1
    fig = Figure(figsize=(9.0, 1.45 * len(rows) + 1.4))
    fig.subplots_adjust(
        left=0.12,
        right=0.86,
        top=1 - 0.85 / fig.get_figheight(),
        bottom=1.0 / fig.get_figheight(),
        hspace=0.25,
    )
    axes = fig.subplots(len(rows), 1, squeeze=False)[:, 0]
    for r, (cond, kind) in enumerate(rows):
        img = np.ones((5, width, 3))
        missing = set(range(125))
        for cmp in pa.comparisons[cond]:
            missing.discard(cmp.target_id)
            i, j = _cell(cmp.target_id)
            if kind == "colour":
                img[i, j] = _rgb(COLOUR_HEX[cmp.colour])
            else:
                v = cmp.reach_relative if kind == "path" else cmp.raw_reach_relative
                img[i, j] = (
                    _CHANGE_CMAP(norm(min(max(v, -vmax), vmax)))[:3]
                    if math.isfinite(v)
                    else (0.0, 0.0, 0.0)
                )
        ax = axes[r]
        ax.imshow(img, origin="lower", interpolation="nearest", aspect="equal")
        for tid in sorted(missing):
            i, j = _cell(tid)
            ax.add_patch(
                Rectangle(
                    (j - 0.5, i - 0.5),
                    1,
                    1,
                    fill=False,
                    hatch="////",
                    edgecolor="#bbbbbb",
                    linewidth=0,
                )
            )
        for iz in range(1, 5):
            ax.axvspan(iz * _BLOCK - 1.5, iz * _BLOCK - 0.5, color="white")
        ax.set_yticks([0, 2, 4], [f"{LEVELS[k]:g}" for k in (0, 2, 4)], fontsize=9)
        ax.set_ylabel(f"{CONDITION_LABELS[cond]}\n{label[kind]}", fontsize=9)
        for side in ("top", "right", "bottom", "left"):
            ax.spines[side].set_visible(False)
        if r == len(rows) - 1:
            ticks = [iz * _BLOCK + ix for iz in range(5) for ix in (0, 2, 4)]
            ax.set_xticks(ticks, [f"{LEVELS[t % _BLOCK]:g}" for t in ticks], fontsize=9)
            ax.set_xlabel("x within each twist level; y up", fontsize=9)
        else:
            ax.set_xticks([])
        if r == 0:
            for iz in range(5):
                ax.text(
                    iz * _BLOCK + 2,
                    5.0,
                    f"twist {LEVELS[iz]:g}",
                    ha="center",
                    va="bottom",
                    fontsize=9,
                )
    handles = [Rectangle((0, 0), 1, 1, color=COLOUR_HEX[c]) for c in COLOURS]
    handles += [
        Rectangle((0, 0), 1, 1, color="black"),
        Rectangle((0, 0), 1, 1, fill=False, hatch="////", edgecolor="#bbbbbb"),
    ]
    fig.legend(
        handles,
        [
            "only remapped",
            "both",
            "only ¬ADR",
            "neither",
            "Δ: not reached both ways",
            "not compared",
        ],
        loc="lower center",
        ncol=3,
        fontsize=9,
        frameon=False,
        bbox_to_anchor=(0.5, 0.0),
    )
    cax = fig.add_axes((0.89, 0.2, 0.018, 0.6))
    bar = fig.colorbar(ScalarMappable(norm=norm, cmap=_CHANGE_CMAP), cax=cax, extend="both")
    bar.set_label(
        "reach path change, remapped / ¬ADR − 1\n(purple less, orange more; ends: 95th pct)",
        fontsize=9,
    )
    bar.ax.tick_params(labelsize=9)
    fig.suptitle(f"{pa.participant}: effect of remapping per target", fontsize=10)
    return fig


def time_figure(analyses: Sequence[ParticipantAnalysis]) -> Figure | None:
    """Per participant and remapped condition: the median paired difference in time to first
    reach (remapped − ¬ADR) with its bootstrap 95 % CI; below 0 is faster with the map."""
    rows = [pa for pa in analyses if pa.times]
    if not rows:
        return None
    fig = Figure(figsize=(max(5.0, 1.2 * len(rows) + 3.0), 3.6), layout="constrained")
    ax = fig.subplots()
    ax.axhline(0.0, color="#888888", linewidth=0.8)
    for j, cond in enumerate(REMAPPED):
        xs, ys, lo, hi = [], [], [], []
        for i, pa in enumerate(rows):
            pt = pa.times.get(cond)
            if pt is None:
                continue
            xs.append(i + (j - 0.5) * 0.3)
            ys.append(pt.difference.median)
            lo.append(pt.difference.median - pt.difference.low)
            hi.append(pt.difference.high - pt.difference.median)
        ax.errorbar(
            xs,
            ys,
            yerr=[lo, hi],
            fmt="o" if cond == "ADR" else "s",
            color=_CONDITION_HEX[cond],
            capsize=3,
            label=f"{CONDITION_LABELS[cond]} − ¬ADR",
        )
    ax.set_xticks(range(len(rows)), [pa.participant for pa in rows], fontsize=9)
    ax.set_xlabel("participant", fontsize=9)
    ax.set_ylabel("Δ time to first reach (s)\nmedian over targets, 95 % CI", fontsize=9)
    ax.tick_params(labelsize=9)
    ax.legend(fontsize=9, frameon=False, loc="upper left", bbox_to_anchor=(1.0, 1.0))
    ax.set_title(
        "Time to first reach, paired by target (below 0: faster with the map)", fontsize=10
    )
    return fig


def survival_figure(pa: ParticipantAnalysis) -> Figure | None:
    """Kaplan–Meier curves of time to first reach per condition, shown as the fraction of
    targets reached by each time (1 − S(t)); unreached targets are censored at the limit."""
    conds = [c for c in REMAPPED if c in pa.censored]
    if not conds:
        return None
    fig = Figure(figsize=(5.2, 3.4), layout="constrained")
    ax = fig.subplots()
    first = pa.censored[conds[0]]
    curves = [(REFERENCE, first.curve_reference, first.limit)]
    curves += [(c, pa.censored[c].curve_condition, pa.censored[c].limit) for c in conds]
    for cond, (t, s), limit in curves:
        x = np.concatenate([[0.0], t, [limit]])
        y = 1.0 - np.concatenate([[1.0], s, [s[-1] if s.size else 1.0]])
        ax.step(x, y, where="post", color=_CONDITION_HEX[cond], label=CONDITION_LABELS[cond])
    ax.set_xlabel("time from the trial's start (s)", fontsize=9)
    ax.set_ylabel("fraction of targets reached", fontsize=9)
    ax.set_ylim(0, 1.02)
    ax.tick_params(labelsize=9)
    ax.legend(fontsize=9, frameon=False, loc="lower right")
    ax.set_title(
        f"{pa.participant}: first reach (Kaplan–Meier, censored at the limit)", fontsize=10
    )
    return fig


def tally_figure(analyses: Sequence[ParticipantAnalysis]) -> Figure | None:
    """Stacked bars of the colour tallies, one bar per participant and remapped condition."""
    bars = [
        (pa.participant, c, pa.tallies[c]) for pa in analyses for c in REMAPPED if c in pa.tallies
    ]
    if not bars:
        return None
    fig = Figure(figsize=(7.0, 0.32 * len(bars) + 1.0), layout="constrained")
    ax = fig.subplots()
    y = np.arange(len(bars))[::-1]
    left = np.zeros(len(bars))
    for colour_name in COLOURS:
        v = np.array([getattr(t, colour_name) for _, _, t in bars], dtype=float)
        ax.barh(y, v, left=left, color=COLOUR_HEX[colour_name], label=colour_name)
        left += v
    ax.set_yticks(y, [f"{p} {CONDITION_LABELS[c]}" for p, c, _ in bars], fontsize=9)
    ax.set_xlabel("targets")
    ax.legend(fontsize=9, frameon=False, ncol=4, loc="lower center", bbox_to_anchor=(0.5, 1.0))
    return fig


def reach_profile_figure(profile: Any, title: str = "") -> Figure:
    """The person's reach R_H(θ) (from ``profile.reach``, the ratio to the gate, of the chosen
    reach model) against the gate R_U(θ), in polar form; for a model other than the convex hull,
    the convex hull's reach too (dotted)."""
    theta = np.asarray(profile.reach_angles)
    gate = _core.gate_radius(theta, profile.gate)  # R_U as the engine defines it
    reach = np.asarray(profile.reach) * gate
    closed = np.append(theta, theta[0])
    fig = Figure(figsize=(3.6, 3.8), layout="constrained")
    ax: Any = fig.add_subplot(projection="polar")  # a PolarAxes
    ax.plot(closed, np.append(gate, gate[0]), color="black", linewidth=1, label="gate")
    ax.fill(closed, np.append(reach, reach[0]), color="#1f77b4", alpha=0.35)
    model = getattr(profile, "reach_model", "hull")
    ax.plot(
        closed, np.append(reach, reach[0]), color="#1f77b4", linewidth=1.5, label=f"reach ({model})"
    )
    if model != "hull":  # the paper's convex hull beside the chosen model
        convex = np.asarray(profile.convex_reach) * gate
        ax.plot(
            closed,
            np.append(convex, convex[0]),
            color="#1f77b4",
            linewidth=0.9,
            linestyle=":",
            label="convex hull",
        )
    ax.set_rmax(float(gate.max()) * 1.02)
    ax.set_rticks([0.5, 1.0])
    ax.tick_params(labelsize=9)
    ax.legend(fontsize=9, loc="lower left", bbox_to_anchor=(-0.15, -0.15), frameon=False)
    zm, zp = (float(v) for v in profile.z_reach)
    ax.set_title(
        f"{title}\ncoverage {profile.coverage:.0%}, twist Z- {zm:.2f}, Z+ {zp:.2f}", fontsize=9
    )
    return fig


def _bin_twists(remap: Any) -> list[tuple[float, float, float]]:
    """(low edge, centre, high edge) of raw twist for each bin."""
    if remap.columns == 2:
        return [(0.0, 0.0, 0.0)]
    e = np.asarray(remap.bin_edges, dtype=float)
    return [(float(e[b]), float((e[b] + e[b + 1]) / 2), float(e[b + 1])) for b in range(len(e) - 1)]


def _apply(remap: Any, xy: NDArray[np.float64], z: float) -> NDArray[np.float64]:
    if remap.columns == 2:
        return np.asarray(remap(xy))
    u = np.column_stack([xy, np.full(len(xy), z)])
    return np.asarray(remap(u))


def _gate_level(out_xy: NDArray[np.float64], gate: str) -> NDArray[np.float64]:
    """How far out a command is, as a fraction of the gate in its direction (1 = the edge)."""
    if gate == "circle":
        return np.hypot(out_xy[:, 0], out_xy[:, 1])
    return np.max(np.abs(out_xy[:, :2]), axis=1)


def _draw_gate(ax: Any, gate: str) -> None:
    if gate == "circle":
        t = np.linspace(0, 2 * np.pi, 200)
        ax.plot(np.cos(t), np.sin(t), color="black", linewidth=0.8)
    else:
        ax.plot([-1, 1, 1, -1, -1], [-1, -1, 1, 1, -1], color="black", linewidth=0.8)


def _square_axes(ax: Any, title: str, first: bool = True) -> None:
    # Few tick labels: laying out text is most of the drawing time.
    ax.set_xlim(-1.08, 1.08)
    ax.set_ylim(-1.08, 1.08)
    ax.set_xticks([-1, 0, 1])
    ax.set_yticks([-1, 0, 1])
    ax.set_aspect("equal")
    ax.set_title(title, fontsize=9)
    ax.tick_params(labelsize=9, labelleft=first)


def reach_hulls_figure(
    remap: Any, samples: NDArray[np.float64] | None = None, title: str = "", n_rays: int = 16
) -> Figure:
    """Per twist bin: baseline samples in the bin, its reach hull, the map's level sets (the
    stick positions sent to 25/50/75/100 % of the way to the gate) and rays (solid up to where
    the map reaches the gate, dashed beyond, where it saturates)."""
    profile = remap.profile
    gate = profile.gate
    bins = _bin_twists(remap)
    fig = Figure(figsize=(2.2 * len(bins) + 0.4, 2.8), layout="constrained")
    axes = fig.subplots(1, len(bins), squeeze=False, sharex=True, sharey=True)[0]
    n = 121
    g = np.linspace(-1.0, 1.0, n)
    gx, gy = np.meshgrid(g, g)
    grid_xy = np.column_stack([gx.ravel(), gy.ravel()])
    angles = np.linspace(0.0, 2 * np.pi, n_rays, endpoint=False)
    for b, (lo, zc, hi) in enumerate(bins):
        ax = axes[b]
        if samples is not None and len(samples):
            if samples.shape[1] == 3 and len(bins) > 1:
                z = samples[:, 2]
                inside = (z >= lo) & ((z < hi) | (b == len(bins) - 1) & (z <= hi))
            else:
                inside = np.ones(len(samples), dtype=bool)
            pts = samples[inside]
            if len(pts) > 4000:  # enough to show the cloud; keeps the image small
                pts = pts[np.linspace(0, len(pts) - 1, 4000).astype(int)]
            ax.scatter(
                pts[:, 0], pts[:, 1], s=3, color="#777777", alpha=0.3, linewidths=0, zorder=1
            )
        level = _gate_level(_apply(remap, grid_xy, zc), gate).reshape(n, n)
        cs = ax.contour(
            gx,
            gy,
            level,
            levels=[0.25, 0.5, 0.75, 0.995],
            colors=["#9ecae1", "#6baed6", "#3182bd", "#08519c"],
            linewidths=0.9,
            linestyles=["solid", "solid", "solid", "dashed"],
            zorder=2,
        )
        ax.clabel(cs, fmt=lambda v: f"{min(v, 1.0):.0%}", fontsize=9)
        hull = np.asarray(profile.bin_hulls[b] if b < len(profile.bin_hulls) else profile.hull)
        ax.add_patch(
            Polygon(hull, closed=True, fill=False, edgecolor="#d62728", linewidth=1.2, zorder=4)
        )
        if profile.reach_model != "hull" and b < len(profile.bin_convex_hulls):
            ax.add_patch(  # where the model departs from the paper's convex hull
                Polygon(
                    np.asarray(profile.bin_convex_hulls[b]),
                    closed=True,
                    fill=False,
                    edgecolor="#d62728",
                    linewidth=0.8,
                    linestyle=":",
                    zorder=3,
                )
            )
        # Each ray: solid up to where the map first sends it to the gate, dotted beyond.
        solid, dotted = [], []
        for a in angles:
            d = np.array([math.cos(a), math.sin(a)])
            r_gate = float(_core.gate_radius(np.array([a]), gate)[0])
            r = np.linspace(0.0, r_gate, 200)
            lv = _gate_level(_apply(remap, r[:, None] * d, zc), gate)
            full = np.flatnonzero(lv >= 0.995)
            r_end = float(r[full[0]]) if full.size else r_gate
            solid += [(0.0, 0.0), tuple(r_end * d), (np.nan, np.nan)]
            dotted += [tuple(r_end * d), tuple(r_gate * d), (np.nan, np.nan)]
        ax.plot(*np.array(solid).T, color="#555555", linewidth=0.6)
        ax.plot(*np.array(dotted).T, color="#555555", linewidth=0.6, linestyle=":")
        _draw_gate(ax, gate)
        label = f"twist {lo:+.2f}…{hi:+.2f}" if len(bins) > 1 else "x–y"
        if b in getattr(profile, "fallback_bins", ()):
            label += " (pooled hull)"
        _square_axes(ax, label, first=b == 0)
        ax.set_xlabel("stick x", fontsize=9)
    axes[0].set_ylabel("stick y", fontsize=9)
    model = profile.reach_model
    reach_label = {"hull": "hull", "robust_hull": "robust hull", "star": "star"}.get(model, model)
    handles = [
        Line2D([], [], marker="o", linestyle="", color="#777777", alpha=0.5, label="samples"),
        Line2D([], [], color="#d62728", linewidth=1.2, label=f"{reach_label} reach"),
    ]
    if model != "hull":
        handles.append(
            Line2D([], [], color="#d62728", linewidth=0.8, linestyle=":", label="convex hull")
        )
    handles += [
        Line2D([], [], color=c, linewidth=0.9, linestyle=ls, label=f"sent {lab} of the way")  # type: ignore[arg-type]
        for c, ls, lab in (
            ("#9ecae1", "solid", "25 %"),
            ("#6baed6", "solid", "50 %"),
            ("#3182bd", "solid", "75 %"),
            ("#08519c", "dashed", "to the gate"),
        )
    ]
    handles += [
        Line2D([], [], color="#555555", linewidth=0.6, label="ray up to the gate"),
        Line2D([], [], color="#555555", linewidth=0.6, linestyle=":", label="ray, saturated"),
        Line2D([], [], color="black", linewidth=0.8, label="gate"),
    ]
    fig.legend(handles=handles, loc="outside lower center", ncol=5, fontsize=9, frameon=False)
    fig.suptitle(
        f"{title}: {reach_label} reach and the map's level sets per twist bin", fontsize=10
    )
    return fig


def displacement_figure(remap: Any, title: str = "", n: int = 13) -> Figure:
    """Arrows from stick positions to the commands the map sends them to, per twist bin, and
    the twist curve (raw twist -> command twist)."""
    profile = remap.profile
    gate = profile.gate
    bins = _bin_twists(remap)
    panels = len(bins) + (remap.columns == 3)
    fig = Figure(figsize=(2.2 * panels + 0.4, 2.8), layout="constrained")
    axes = fig.subplots(1, panels, squeeze=False)[0]
    g = np.linspace(-0.9, 0.9, n)
    gx, gy = np.meshgrid(g, g)
    xy = np.column_stack([gx.ravel(), gy.ravel()])
    moves = [_apply(remap, xy, zc)[:, :2] - xy for _lo, zc, _hi in bins]
    # One scale for every bin, so the same colour is the same distance in each panel.
    norm = Normalize(0.0, max(max(float(np.hypot(*m.T).max()) for m in moves), 1e-9))
    for b, (_lo, zc, _hi) in enumerate(bins):
        ax = axes[b]
        move = moves[b]
        size = np.hypot(move[:, 0], move[:, 1])
        ax.quiver(
            xy[:, 0],
            xy[:, 1],
            move[:, 0],
            move[:, 1],
            size,
            cmap="viridis",
            norm=norm,
            angles="xy",
            scale_units="xy",
            scale=1.0,
            width=0.006,
        )
        hull = np.asarray(profile.bin_hulls[b] if b < len(profile.bin_hulls) else profile.hull)
        ax.add_patch(Polygon(hull, closed=True, fill=False, edgecolor="#d62728", linewidth=1.0))
        _draw_gate(ax, gate)
        _square_axes(ax, f"twist {zc:+.2f}" if len(bins) > 1 else "x–y", first=b == 0)
        ax.set_xlabel("stick x", fontsize=9)
    axes[0].set_ylabel("stick y", fontsize=9)
    bar = fig.colorbar(
        ScalarMappable(norm=norm, cmap="viridis"), ax=list(axes[: len(bins)]), shrink=0.8
    )
    bar.set_label("distance moved\n(control units)", fontsize=9)
    bar.ax.tick_params(labelsize=9)
    if remap.columns == 3:
        ax = axes[-1]
        z = np.linspace(-1.0, 1.0, 401)
        out = np.asarray(remap(np.column_stack([np.zeros_like(z), np.zeros_like(z), z])))
        ax.plot([-1, 1], [-1, 1], color="#bbbbbb", linewidth=0.8, linestyle="--")
        ax.plot(z, out[:, 2], color="#08519c", linewidth=1.5)
        zm, zp = (float(v) for v in profile.z_reach)
        ax.axvline(-zm, color="#d62728", linewidth=0.8)
        ax.axvline(zp, color="#d62728", linewidth=0.8)
        _square_axes(ax, "twist curve (red: reach)")
        ax.set_xlabel("raw twist", fontsize=9)
        ax.set_ylabel("command twist", fontsize=9)
        ax.tick_params(labelleft=True)
    fig.suptitle(
        f"{title}: where the map moves each stick position (arrow: stick → command)", fontsize=9
    )
    return fig
