"""What `adr compare` measures per visit, and how sure it is: a block bootstrap over time.

Per visit (a profile, and the samples it came from when there are any):

- ``reach``: (bins + 1, 360) reach ratio R_H/R_U at 1° steps, row 0 pooled, then each bin;
- ``sector``: (bins + 1, 8) the same averaged over the eight 45° compass sectors;
- ``coverage``: (bins + 1,) hull area over gate area, pooled then per bin;
- ``z_minus``, ``z_plus``: twist reach each way; ``speed_bound``: the guard's speed bound;
- ``omitted``: the share of samples omitted as unstable (inflection frequency above f_omit).

Uncertainty: the samples are cut into consecutive time blocks of ``block`` seconds (samples a
few ticks apart are strongly correlated; a block holds whole movements). Each replicate draws
half of the blocks without replacement, lays them end to end in time order with a gap between
them (so no jump is made up at a join), and computes the profile again. A change between two
visits is ``b / a - 1`` (the absolute difference for the omitted share); its 95 % interval is
normal on the log scale, with the variance of each visit's estimate taken as half the variance
of its half-sample replicates (the √n rule for a half as much data).

Why half-samples: the measures are extremes (a hull's boundary, the largest twist, a high
quantile of speed). A resample with replacement holds about 63 % of the blocks, and its hull is
then often exactly the full hull, so the ordinary bootstrap is too sure of them: in simulated
pairs of visits of one person its intervals for the sector reach missed zero in 22–27 % of
pairs instead of 5 %. Half-samples without replacement vary as the data really does, and the
same simulation gives 5 % for the sector reach (see docs/definitions.md for every measure).
"""

from __future__ import annotations

import warnings
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from adr import _core
from adr.directions import compass_sectors
from adr.profile import BiasProfile, bias_profile

__all__ = [
    "MEASURES",
    "Change",
    "bootstrap",
    "change",
    "frequency_histogram",
    "measures",
]

#: The measures and whether a change in each is relative (True) or absolute (False).
MEASURES: dict[str, bool] = {
    "reach": True,
    "sector": True,
    "coverage": True,
    "z_minus": True,
    "z_plus": True,
    "speed_bound": True,
    "omitted": False,
}

#: Seconds between resampled blocks: slow enough that the join is neither a fast move (speed
#: bound) nor a turn (inflection frequency).
GAP = 10.0
#: Edges (Hz) of the inflection-frequency histogram.
FREQUENCY_EDGES = np.arange(0.0, 42.0, 2.0)

_SECTOR = compass_sectors(360)


def _area(poly: NDArray[np.float64]) -> float:
    x, y = poly[:, 0], poly[:, 1]
    return 0.5 * abs(float(np.dot(x, np.roll(y, -1)) - np.dot(y, np.roll(x, -1))))


def measures(profile: BiasProfile) -> dict[str, NDArray[np.float64]]:
    """The measures of one profile (see the module's description)."""
    gate = profile.gate
    gate_area = 4.0 if gate == "square" else np.pi
    hulls = [np.asarray(h, dtype=np.float64) for h in profile.bin_hulls]
    reach = np.vstack([profile.reach] + [_core.hull_reach(h, gate) for h in hulls])
    sector = np.column_stack([reach[:, _SECTOR == k].mean(axis=1) for k in range(8)])
    coverage = np.array([profile.coverage] + [_area(h) / gate_area for h in hulls])
    n = max(profile.n_samples, 1)
    return {
        "reach": reach,
        "sector": sector,
        "coverage": coverage,
        "z_minus": np.array(float(profile.z_reach[0])),
        "z_plus": np.array(float(profile.z_reach[1])),
        "speed_bound": np.array(float(profile.speed_bound)),
        "omitted": np.array(profile.n_omitted_unstable / n),
    }


@dataclass(frozen=True)
class Bootstrap:
    """Replicates of a visit's measures: each key of :data:`MEASURES` to an array whose first
    axis is the replicate; ``blocks`` the number of time blocks, ``failed`` replicates whose
    resample could not be profiled (too few usable samples)."""

    replicates: dict[str, NDArray[np.float64]]
    blocks: int
    failed: int


def _blocks(t: NDArray[np.float64], block: float) -> list[NDArray[np.int64]]:
    edges = np.floor((t - t[0]) / block).astype(np.int64)
    cuts = np.flatnonzero(np.diff(edges)) + 1
    return [np.asarray(b, dtype=np.int64) for b in np.split(np.arange(len(t)), cuts)]


def bootstrap(
    xyz: NDArray[np.float64],
    t: NDArray[np.float64],
    options: dict[str, Any],
    *,
    block: float = 5.0,
    replicates: int = 200,
    rng: np.random.Generator,
) -> Bootstrap | None:
    """Half-sample block replicates of the measures; None when there are fewer than 4 blocks.

    Args:
        xyz, t: the samples the profile was computed from.
        options: the profile options (as for :func:`adr.bias_profile`).
        block: block length in seconds.
        replicates: how many half-samples.
        rng: the random generator (seeded by the caller, so a comparison repeats exactly).
    """
    blocks = _blocks(np.asarray(t, dtype=np.float64), block)
    if len(blocks) < 4:
        return None
    out: dict[str, list[NDArray[np.float64]]] = {k: [] for k in MEASURES}
    failed = 0
    half = len(blocks) // 2
    for _ in range(replicates):
        # Half of the blocks, without replacement, in time order.
        pick = np.sort(rng.permutation(len(blocks))[:half])
        parts_x, parts_t, start = [], [], 0.0
        for k in pick:
            idx = blocks[k]
            tb = t[idx] - t[idx[0]] + start
            parts_x.append(xyz[idx])
            parts_t.append(tb)
            start = tb[-1] + GAP
        try:
            p = bias_profile(np.concatenate(parts_x), np.concatenate(parts_t), **options)
        except ValueError:
            failed += 1
            continue
        for k, v in measures(p).items():
            out[k].append(v)
    if len(out["coverage"]) < replicates // 2:
        return None
    return Bootstrap({k: np.stack(v) for k, v in out.items()}, len(blocks), failed)


@dataclass(frozen=True)
class Change:
    """The change of one measure from visit A to visit B, elementwise over its shape: the
    estimate, its 95 % interval and its z score (change over its standard error, on the log
    scale for a relative change); the last three None without replicates for both visits."""

    estimate: NDArray[np.float64]
    low: NDArray[np.float64] | None
    high: NDArray[np.float64] | None
    score: NDArray[np.float64] | None = None


def _delta(a: NDArray[np.float64], b: NDArray[np.float64], relative: bool) -> NDArray[np.float64]:
    if not relative:
        return np.asarray(b - a, dtype=np.float64)
    with np.errstate(divide="ignore", invalid="ignore"):
        return np.where(a > 1e-9, b / np.where(a > 1e-9, a, 1.0) - 1.0, np.nan)


#: z of the two-sided 95 % normal interval.
Z95 = 1.959963984540054


def change(
    key: str,
    a: dict[str, NDArray[np.float64]],
    b: dict[str, NDArray[np.float64]],
    boot_a: Bootstrap | None,
    boot_b: Bootstrap | None,
) -> Change:
    """The change of measure ``key`` from A to B, with its 95 % interval."""
    relative = MEASURES[key]
    est = _delta(a[key], b[key], relative)
    if boot_a is None or boot_b is None:
        return Change(est, None, None)
    ra, rb = boot_a.replicates[key], boot_b.replicates[key]
    with np.errstate(all="ignore"), warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)  # all-NaN columns: zero reach there
        if relative:
            # Log scale: a ratio's interval stays positive. Zero reach has no log: no interval.
            ra = np.log(np.where(ra > 1e-9, ra, np.nan))
            rb = np.log(np.where(rb > 1e-9, rb, np.nan))
        sd = np.sqrt((np.nanvar(ra, axis=0) + np.nanvar(rb, axis=0)) / 2.0)
        centre = np.log1p(est) if relative else est
        score = np.where(sd > 0, centre / np.where(sd > 0, sd, 1.0), np.nan)
        if relative:
            return Change(est, np.expm1(centre - Z95 * sd), np.expm1(centre + Z95 * sd), score)
        return Change(est, est - Z95 * sd, est + Z95 * sd, score)


def frequency_histogram(
    xyz: NDArray[np.float64], t: NDArray[np.float64], options: dict[str, Any]
) -> dict[str, Any]:
    """The inflection-frequency distribution of the samples (a tremor marker).

    Returns:
        ``edges`` (Hz), ``share`` of samples per bin (the last bin holds everything above),
        ``f_omit``, and the median frequency of the omitted samples (None if none).
    """
    from adr.samples import as_samples

    x, tt = as_samples(xyz, t)
    opts = {**_core.default_options(), **options}
    f = np.asarray(_core.inflection_frequency(x, tt, opts))
    edges = FREQUENCY_EDGES
    counts, _ = np.histogram(np.minimum(f, edges[-1] - 1e-9), bins=edges)
    omitted = f[f > float(opts["f_omit"])]
    return {
        "edges": edges.tolist(),
        "share": (counts / max(len(f), 1)).tolist(),
        "f_omit": float(opts["f_omit"]),
        "omitted_median_hz": float(np.median(omitted)) if len(omitted) else None,
    }
