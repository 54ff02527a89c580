"""Warnings about a bias profile that a clinician should see before trusting its map.

- Omission dropped more than half the samples: the map then rests on a minority of the data
  (say how many, and which ``f_omit`` would keep more than half).
- A twist bin fell back to the pooled hull (too few samples, or no area).
- No twist in the recording (or to one side), too few kept samples, a reach that covers
  almost none of the gate: a recording that did not ask for everything.
- A bin's hull stops at the task's target range rather than at the person's reach: the task's
  farthest targets are at 0.8, so a person who can reach the gate never needs to go past
  0.8 + the position tolerance in the baseline, and the map stretches that range as if it were
  their limit.

:func:`profile_warnings` gives the sentences; :func:`suggest_f_omit` tries higher omission
thresholds on the samples themselves.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

__all__ = [
    "F_OMIT_TRIES",
    "profile_warnings",
    "suggest_f_omit",
    "task_bounded_share",
]

#: Twist reach below which a side counts as not twisted; kept samples (10 s at 60 Hz) below
#: which a recording is short; coverage below which the stick was probably not moved everywhere.
NO_TWIST = 0.05
FEW_SAMPLES = 600
LOW_COVERAGE = 0.05
#: Omission thresholds (Hz) :func:`suggest_f_omit` tries, in order.
F_OMIT_TRIES: tuple[float, ...] = (12.0, 16.0, 20.0, 25.0, 30.0, 40.0)
#: A hull extent this far past the target range (plus the tolerance) still counts as set by it.
_SLACK = 0.05
#: A bin whose hull ends at the targets' square in this share of directions is flagged.
_BOUNDED_SHARE = 0.9


def suggest_f_omit(
    xyz: ArrayLike, t: ArrayLike | None, options: dict[str, Any] | None = None
) -> float | None:
    """The smallest threshold of :data:`F_OMIT_TRIES` above the current one that keeps more
    than half the samples, or None when none does."""
    import adr

    import inspect

    # Map options may hold build-only keys (twist, max_gain, lookup ...): keep the profile's.
    accepted = inspect.signature(adr.bias_profile).parameters
    opts = {k: v for k, v in (options or {}).items() if k in accepted}
    current = float(opts.get("f_omit", 8.0))
    a = np.asarray(xyz, dtype=np.float64)
    for f in F_OMIT_TRIES:
        if f <= current:
            continue
        prof = adr.bias_profile(a, t, **{**opts, "f_omit": f})
        if prof.n_kept > prof.n_samples / 2:
            return f
    return None


def _radius(hull: NDArray[np.float64], d: NDArray[np.float64]) -> NDArray[np.float64]:
    """Distance from the origin to the boundary of a convex polygon around it, along each
    unit direction in ``d`` (k, 2): the nearest edge line the ray leaves through."""
    v = hull
    w = np.roll(v, -1, axis=0)
    n = np.column_stack([w[:, 1] - v[:, 1], v[:, 0] - w[:, 0]])  # outward for CCW order
    c = np.einsum("ij,ij->i", n, v)
    keep = np.abs(c) > 1e-12
    n, c = n[keep], c[keep]
    nd = d @ n.T
    with np.errstate(divide="ignore", invalid="ignore"):
        r = np.where(nd > 1e-12, c[None, :] / nd, np.inf)
    return r.min(axis=1)


def task_bounded_share(hull: ArrayLike, target_range: float, position_tol: float) -> float:
    """The share of directions (every 10°) in which ``hull`` ends where the task's square of
    targets ends: at its edge, less the tolerance, to its edge plus the tolerance (and a
    little slack). Near 1: the hull is the targets' square, not the person's shape."""
    h = np.asarray(hull, dtype=np.float64).reshape(-1, 2)
    if len(h) < 3:
        return 0.0
    theta = np.deg2rad(np.arange(0.0, 360.0, 10.0))
    d = np.column_stack([np.cos(theta), np.sin(theta)])
    square = target_range / np.max(np.abs(d), axis=1)
    r = _radius(h, d)
    near = (r >= square - position_tol) & (r <= square + position_tol + _SLACK)
    return float(near.mean())


def profile_warnings(
    profile: Any,
    *,
    target_range: float | None = None,
    position_tol: float = 0.08,
    suggested_f_omit: float | None = None,
) -> list[str]:
    """Plain sentences, one per problem, about ``profile`` (an :class:`adr.BiasProfile`).

    Args:
        target_range: the largest |x|, |y| or |twist| of the task's targets when the samples
            came from the task's baseline; None skips that check.
        position_tol: the task's x–y tolerance.
        suggested_f_omit: a threshold known to keep more than half (see
            :func:`suggest_f_omit`), named in the omission warning.
    """
    out: list[str] = []
    n = int(profile.n_samples)
    dropped = n - int(profile.n_kept)
    if n and dropped > n / 2:
        try_this = (
            f"try f_omit={suggested_f_omit:g} (keeps more than half)"
            if suggested_f_omit is not None
            else "try a higher f_omit (the inflection frequency reads 2-3x a tremor's own "
            "frequency, so f_omit=8 Hz omits any tremor above 3-4 Hz) or omit_unstable=False"
        )
        out.append(
            f"omission dropped {dropped} of {n} samples ({dropped / n:.0%}): "
            f"{int(profile.n_omitted_unstable)} as unstable (inflection frequency above "
            f"f_omit), {int(profile.n_omitted_deadzone)} in the deadzone; the map rests on "
            f"the other {int(profile.n_kept)}; {try_this}"
        )
    fallback = list(profile.fallback_bins)
    if fallback:
        out.append(
            f"twist bin(s) {', '.join(map(str, fallback))} had too few samples (or a hull "
            "without area) and use the pooled hull of all kept samples"
        )
    z_minus, z_plus = (float(v) for v in profile.z_reach)
    if len(profile.bin_hulls) > 1 and max(z_minus, z_plus) < NO_TWIST:
        out.append(
            f"no twist in the recording (Z- {z_minus:.2f}, Z+ {z_plus:.2f}): the map leaves "
            "twist as it is; twist both ways while recording"
        )
    elif len(profile.bin_hulls) > 1:
        for name, v in (("-", z_minus), ("+", z_plus)):
            if v < NO_TWIST:
                out.append(f"no twist to the {name} side (Z{name} {v:.2f})")
    if int(profile.n_kept) < FEW_SAMPLES:
        out.append(
            f"only {int(profile.n_kept)} samples kept: a longer recording gives a steadier map"
        )
    if float(profile.coverage) < LOW_COVERAGE:
        out.append(
            f"the reach covers only {float(profile.coverage):.0%} of the gate: was the stick "
            "pushed in every direction?"
        )
    if target_range is not None:
        edges = np.asarray(profile.bin_edges, dtype=np.float64)
        bounded = [
            b
            for b, hull in enumerate(profile.bin_hulls)
            if b not in fallback
            and task_bounded_share(hull, target_range, position_tol) >= _BOUNDED_SHARE
        ]
        if bounded:
            where = ", ".join(
                f"{b} (twist {edges[b]:+.2f} to {edges[b + 1]:+.2f})"
                if len(edges) > b + 1
                else str(b)
                for b in bounded
            )
            out.append(
                f"the reach hull of twist bin(s) {where} is the square the task's targets span "
                f"(±{target_range:g}, tolerance {position_tol:g}) in most directions: it shows "
                "how far the task asked, not how far the person can reach, and the map "
                "stretches it to the gate anyway; a recording that asks for the whole range "
                "(adr record) would tell"
            )
    return out
