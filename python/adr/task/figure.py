"""The reach figure saved beside a participant's logs: where they reached, per twist bin."""

from __future__ import annotations

import os
from typing import Any

import numpy as np

from adr.atomic import atomic_open

__all__ = ["save_reach_figure"]


def _closed(points: np.ndarray) -> np.ndarray:
    p = np.asarray(points, dtype=np.float64).reshape(-1, 2)
    return np.vstack([p, p[:1]]) if len(p) else p


def save_reach_figure(profile: Any, path: str | os.PathLike[str]) -> None:
    """Draw the pooled reach polygon and each twist bin's over the gate, as a PNG; for a model
    other than the convex hull, the convex hulls too (dotted), to show where they differ.

    Args:
        profile: an :class:`adr.BiasProfile`.
        path: the PNG to write (whole or not at all).

    Uses matplotlib's Agg canvas directly, so no display and no global backend change.
    """
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    fig = Figure(figsize=(6.0, 6.0), dpi=100)
    FigureCanvasAgg(fig)
    ax = fig.add_subplot(1, 1, 1)
    if profile.gate == "circle":
        a = np.linspace(0.0, 2.0 * np.pi, 361)
        gate = np.column_stack([np.cos(a), np.sin(a)])
    else:
        gate = np.array([[-1, -1], [1, -1], [1, 1], [-1, 1], [-1, -1]], dtype=float)
    ax.plot(gate[:, 0], gate[:, 1], color="0.3", lw=1.5, label=f"control space ({profile.gate})")

    edges = np.asarray(profile.bin_edges)
    cmap = _colormap(len(profile.bin_hulls))
    model = profile.reach_model
    convex = model != "hull"  # where the model departs from the paper's hull, draw both
    for b, hull in enumerate(profile.bin_hulls):
        h = _closed(hull)
        note = " (pooled: few samples)" if b in profile.fallback_bins else ""
        ax.plot(
            h[:, 0],
            h[:, 1],
            color=cmap[b],
            lw=1.0,
            label=f"twist {edges[b]:+.2f}..{edges[b + 1]:+.2f}{note}",
        )
        if convex:
            c = _closed(profile.bin_convex_hulls[b])
            ax.plot(c[:, 0], c[:, 1], color=cmap[b], lw=0.7, ls=":")
    pooled = _closed(profile.hull)
    ax.fill(pooled[:, 0], pooled[:, 1], color="tab:orange", alpha=0.25)
    ax.plot(pooled[:, 0], pooled[:, 1], color="tab:orange", lw=2.0, label="all twist (pooled)")
    if convex:
        c = _closed(profile.convex_hull)
        ax.plot(c[:, 0], c[:, 1], color="tab:orange", lw=1.2, ls="--", label="convex hull (dotted)")
    cx, cy = np.asarray(profile.centroid)
    ax.plot([cx], [cy], marker="+", color="k", ms=10, label="reach centroid")

    ax.set_xlim(-1.1, 1.1)
    ax.set_ylim(-1.1, 1.1)
    ax.set_aspect("equal")
    ax.axhline(0.0, color="0.85", lw=0.8, zorder=0)
    ax.axvline(0.0, color="0.85", lw=0.8, zorder=0)
    ax.set_xlabel("x (right)")
    ax.set_ylabel("y (forward)")
    ax.set_title(
        f"Reach ({model}): coverage {profile.coverage:.0%}, "
        f"{profile.n_kept} of {profile.n_samples} samples kept"
    )
    ax.legend(loc="lower left", fontsize=9, framealpha=0.85)
    with atomic_open(path, "wb") as f:
        fig.savefig(f, format="png")


def _colormap(n: int) -> list[Any]:
    from matplotlib import colormaps

    cmap = colormaps["viridis"]
    return [cmap(i / max(n - 1, 1)) for i in range(n)]
