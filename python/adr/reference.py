"""Pure NumPy/SciPy reference implementation of the adr map.

This module is the oracle the tests compare the engine against and the baseline the
benchmarks time it against. It is written to be read next to the specification: each
function follows one definition (omission, hull, radial distances, per-bin map, twist,
bins and blending, tables and lookups, bias profile) in the same order and with the same
names. It is not a fallback and imports nothing else from ``adr``.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
from scipy.spatial import ConvexHull, QhullError

__all__ = [
    "DEFAULTS",
    "ReferenceMap",
    "bias_profile",
    "build_map",
    "convex_hull",
    "gate_radius",
    "inflection_frequency",
    "omission",
    "polygon_area",
    "polygon_centroid",
    "ray_distance",
    "robust_hull",
    "star_polygon",
    "star_ray_distance",
]

#: Keyword options of :func:`build_map` and their defaults (as in the design).
DEFAULTS: dict[str, Any] = dict(
    resolution=160,
    z_bins=5,
    gate="square",
    lookup="nearest",
    deadzone=0.0,
    max_gain=5.0,
    gamma=1.0,
    anti_deadzone=0.0,
    twist="stretch",
    twist_deadzone=0.0,
    blend=0.0,
    omit_unstable=True,
    f_rate=40.0,
    window=20,
    f_omit=8.0,
    turn_deg=30.0,
    min_step=1e-3,
    sample_rate=60.0,
    min_bin_samples=20,
    reach="hull",
)

_CHOICES = {
    "reach": ("hull", "robust_hull", "star"),
    "gate": ("square", "circle"),
    "lookup": ("nearest", "bilinear", "exact"),
    "twist": ("stretch", "keep"),
}
_MIN_AREA = 1e-6  # below this a hull counts as degenerate
_WEIGHT_RADIUS = 0.05  # a sample supports a hull vertex within this distance
_ROBUST_SUPPORT = 5  # robust hull: samples within _WEIGHT_RADIUS a vertex needs, itself included
_STAR_RAYS = (32, 360)  # star: fewest and most rays
_STAR_TRIM, _STAR_TAIL = 3, 0.01  # star: the top max(3, floor(1% n)) observations are set aside
_STAR_REST = 0.05  # star: observations this close to neutral are the stick at rest, not reach
_STAR_SPARSE = 1  # star: a ray needs the mean number of observations per ray (and >= 7)


# --------------------------------------------------------------------------- input


def _options(**options: Any) -> dict[str, Any]:
    """Fill in defaults and reject unknown names or values (plain ValueError is enough here)."""
    unknown = set(options) - set(DEFAULTS)
    if unknown:
        raise ValueError(f"unknown option(s): {sorted(unknown)}")
    opts = {**DEFAULTS, **options}
    for name, allowed in _CHOICES.items():
        if opts[name] not in allowed:
            raise ValueError(f"{name} must be one of {allowed}, got {opts[name]!r}")
    if int(opts["resolution"]) < 1 or int(opts["z_bins"]) < 1 or int(opts["window"]) < 1:
        raise ValueError("resolution, z_bins and window must be >= 1")
    if opts["lookup"] == "bilinear" and int(opts["resolution"]) < 2:
        raise ValueError("bilinear lookup needs resolution >= 2")
    if opts["max_gain"] is not None and not opts["max_gain"] > 0:
        raise ValueError("max_gain must be > 0 or None")
    if not 0.0 <= opts["blend"] <= 1.0:
        raise ValueError("blend must be in [0, 1]")
    if opts["f_rate"] <= 0 or opts["sample_rate"] <= 0:
        raise ValueError("f_rate and sample_rate must be > 0")
    return opts


def _samples(xyz: Any, t: Any, sample_rate: float) -> tuple[np.ndarray, np.ndarray]:
    """Validate samples and timestamps; return float arrays with values clipped to [-1, 1]."""
    xyz = np.asarray(xyz, dtype=float)
    if xyz.ndim != 2 or xyz.shape[1] not in (2, 3) or len(xyz) == 0:
        raise ValueError(f"xyz must have shape (n, 2) or (n, 3) with n >= 1, got {xyz.shape}")
    if not np.all(np.isfinite(xyz)):
        row = np.flatnonzero(~np.isfinite(xyz).all(axis=1))[0]
        raise ValueError(f"xyz has non-finite values in row {row}")
    if np.any(np.abs(xyz) > 1.0 + 1e-9):
        raise ValueError("xyz has values outside [-1, 1]")
    if t is None:
        t = np.arange(len(xyz)) / float(sample_rate)
    t = np.asarray(t, dtype=float)
    if t.shape != (len(xyz),) or not np.all(np.isfinite(t)):
        raise ValueError("t must be a finite (n,) array matching xyz")
    if np.any(np.diff(t) <= 0):
        raise ValueError("t must be strictly increasing")
    return np.clip(xyz, -1.0, 1.0), t


# ------------------------------------------------------------------------ omission


def inflection_frequency(
    xy: Any,
    t: Any,
    *,
    f_rate: float = 40.0,
    window: int = 20,
    turn_deg: float = 30.0,
    min_step: float = 1e-3,
) -> np.ndarray:
    """Inflection frequency (Hz) at every raw sample of an (n, 2) trajectory sampled at times t.

    The path is resampled at ``f_rate``; a step shorter than ``min_step`` is ignored, a turn of at
    least ``turn_deg`` between consecutive kept steps is an inflection, and f at resampled
    instant j counts the inflections among steps j - window + 1 .. j, times f_rate / window.
    A raw sample takes f of the latest resampled instant at or before it.
    """
    xy = np.asarray(xy, dtype=float)[:, :2]
    t = np.asarray(t, dtype=float)
    t0 = t[0]
    n_steps = int(math.floor((t[-1] - t0) * f_rate + 1e-9))  # J
    s = t0 + np.arange(n_steps + 1) / f_rate
    p = np.column_stack([np.interp(s, t, xy[:, 0]), np.interp(s, t, xy[:, 1])])

    # Steps v_j (j >= 1); only steps of at least min_step take part, in order.
    v = np.diff(p, axis=0)
    norm = np.hypot(v[:, 0], v[:, 1])
    kept = np.flatnonzero(norm >= min_step)  # indices into v (step j = index + 1)
    a, b = v[kept[:-1]], v[kept[1:]]
    cos = np.einsum("ij,ij->i", a, b) / (norm[kept[:-1]] * norm[kept[1:]])
    angle = np.degrees(np.arccos(np.clip(cos, -1.0, 1.0)))
    inflection = np.zeros(n_steps + 1, dtype=np.int64)  # indexed by j; f_0 = 0
    inflection[kept[1:][angle >= turn_deg - 1e-9] + 1] = 1

    # Count over the window of steps (j - window, j] with a running sum.
    c = np.cumsum(inflection)
    count = c.copy()
    count[window:] -= c[:-window]
    f_resampled = count * (f_rate / window)

    j = np.floor((t - t0) * f_rate + 1e-9).astype(np.int64)
    return f_resampled[np.clip(j, 0, n_steps)]


def omission(
    xyz: Any,
    t: Any = None,
    *,
    deadzone: float = 0.0,
    omit_unstable: bool = True,
    f_rate: float = 40.0,
    window: int = 20,
    f_omit: float = 8.0,
    turn_deg: float = 30.0,
    min_step: float = 1e-3,
    sample_rate: float = 60.0,
) -> dict[str, np.ndarray]:
    """Which samples are omitted and why.

    Returns boolean masks ``unstable`` (f > f_omit, when omit_unstable), ``deadzone``
    (|(x, y)| < deadzone, when deadzone > 0, regardless of stability), ``stable`` (not unstable)
    and ``kept`` (stable and not in the deadzone), plus ``f``, the inflection frequency per sample.
    """
    xyz, t = _samples(xyz, t, sample_rate)
    f = inflection_frequency(
        xyz[:, :2], t, f_rate=f_rate, window=window, turn_deg=turn_deg, min_step=min_step
    )
    unstable = (f > f_omit) if omit_unstable else np.zeros(len(xyz), dtype=bool)
    in_deadzone = np.zeros(len(xyz), dtype=bool)
    if deadzone > 0:
        in_deadzone = np.hypot(xyz[:, 0], xyz[:, 1]) < deadzone
    stable = ~unstable
    return {
        "unstable": unstable,
        "deadzone": in_deadzone,
        "stable": stable,
        "kept": stable & ~in_deadzone,
        "f": f,
    }


# ---------------------------------------------------------------------------- hull


def convex_hull(points: Any, *, include_origin: bool = True) -> np.ndarray:
    """Convex hull vertices of 2-D points, counter-clockwise, without repeats or collinear vertices.

    The origin is added first (``include_origin``), because the stick's spring always returns to
    neutral. Degenerate input gives its extreme points: one point, or the two ends of a segment.
    """
    pts = np.asarray(points, dtype=float).reshape(-1, 2)
    if include_origin:
        pts = np.vstack([pts, np.zeros((1, 2))])
    pts = np.unique(pts, axis=0)  # lexicographic order, no repeats
    if len(pts) < 3:
        return pts
    try:
        hull = pts[ConvexHull(pts).vertices]  # scipy gives 2-D vertices counter-clockwise
    except QhullError:
        # Qhull refuses flat input: the points lie on a line, whose ends are the
        # lexicographic extremes.
        return pts[[0, -1]]
    # Drop any vertex that is not a strict left turn (exactly on the edge between its
    # neighbours): the spec wants no collinear vertices. One pass is enough for a convex polygon.
    before, after = np.roll(hull, 1, axis=0) - hull, np.roll(hull, -1, axis=0) - hull
    turn = after[:, 0] * before[:, 1] - after[:, 1] * before[:, 0]
    return hull[turn > 0]


def polygon_area(poly: np.ndarray) -> float:
    """Area of a counter-clockwise polygon by the shoelace formula (0 for fewer than 3 vertices)."""
    if len(poly) < 3:
        return 0.0
    x, y = poly[:, 0], poly[:, 1]
    return 0.5 * float(np.sum(x * np.roll(y, -1) - np.roll(x, -1) * y))


def polygon_centroid(poly: np.ndarray) -> np.ndarray:
    """Area centroid of a polygon (mean of its vertices when it has no area)."""
    area = polygon_area(poly)
    if area == 0.0:
        return np.mean(poly, axis=0) if len(poly) else np.zeros(2)
    x, y = poly[:, 0], poly[:, 1]
    x1, y1 = np.roll(x, -1), np.roll(y, -1)
    w = x * y1 - x1 * y
    return np.array([np.sum((x + x1) * w), np.sum((y + y1) * w)]) / (6.0 * area)


# ------------------------------------------------------------------ reach models


def robust_hull(points: Any) -> np.ndarray:
    """The robust hull of 2-D samples: the convex hull of the origin and the samples that have at
    least 5 samples (themselves included) within 0.05.
    """
    pts = np.asarray(points, dtype=float).reshape(-1, 2)
    if len(pts) == 0:
        return convex_hull(pts)
    from scipy.spatial import cKDTree

    support = cKDTree(pts).query_ball_point(pts, _WEIGHT_RADIUS, return_length=True)
    return convex_hull(pts[np.asarray(support) >= _ROBUST_SUPPORT])


def star_polygon(points: Any, joined: Any) -> np.ndarray:
    """The star polygon of a track of 2-D samples in recording order.

    ``joined[i]`` says the segment from sample i - 1 to sample i is a movement. K rays at angles
    2 pi k / K (K = 8 floor(sqrt(n) / 8) within [32, 360]) collect observations: each sample
    farther than 0.05 from neutral its length, at its nearest ray; each joined segment between
    two such samples the distance at which it crosses a ray, for every ray it crosses strictly
    farther than 0.05 out. A ray with at least max(7, the mean count per ray) observations
    takes the largest once the top max(3, floor(0.01 n_k)) are set aside; the others
    are bridged by the straight segment between the nearest such rays on either side (0 when
    those are half a turn or more apart); then one circular pass of weights (1/4, 1/2, 1/4).
    Returns the K vertices counter-clockwise, or an empty array when no ray has enough data.
    """
    pts = np.asarray(points, dtype=float).reshape(-1, 2)
    joined = np.asarray(joined, dtype=bool).reshape(-1)
    n = len(pts)
    k_rays = int(np.clip(8 * int(math.sqrt(n) / 8), *_STAR_RAYS))
    theta = 2 * np.pi * np.arange(k_rays) / k_rays
    e = np.column_stack([np.cos(theta), np.sin(theta)])
    obs: list[list[float]] = [[] for _ in range(k_rays)]

    r = np.hypot(pts[:, 0], pts[:, 1])
    nz = r > _STAR_REST
    angle = np.mod(np.arctan2(pts[:, 1], pts[:, 0]), 2 * np.pi)
    nearest = np.floor(angle / (2 * np.pi) * k_rays + 0.5).astype(np.int64) % k_rays
    for k, length in zip(nearest[nz], r[nz]):
        obs[k].append(float(length))

    seg = np.flatnonzero(joined[1:] & nz[1:] & nz[:-1]) + 1
    a, b = pts[seg - 1], pts[seg]
    for k in range(k_rays):
        # Signed sides of the ray's line; a strict sign change is a crossing of the line.
        sa = e[k, 0] * a[:, 1] - e[k, 1] * a[:, 0]
        sb = e[k, 0] * b[:, 1] - e[k, 1] * b[:, 0]
        hit = sa * sb < 0
        lam = sa[hit] / (sa[hit] - sb[hit])  # how far from a towards b the line is crossed
        x = a[hit] + lam[:, None] * (b[hit] - a[hit])
        along = x @ e[k]
        obs[k].extend(along[along > _STAR_REST].tolist())

    radius = np.zeros(k_rays)
    own = np.zeros(k_rays, dtype=bool)
    total = sum(len(o) for o in obs)
    least = max(2 * _STAR_TRIM + 1, math.ceil(total / (_STAR_SPARSE * k_rays)))
    for k, o in enumerate(obs):
        if len(o) >= least:
            trim = max(_STAR_TRIM, int(_STAR_TAIL * len(o)))
            radius[k] = np.sort(o)[len(o) - 1 - trim]
            own[k] = True
    if not own.any():
        return np.zeros((0, 2))
    supported = np.flatnonzero(own)
    step = 2 * np.pi / k_rays
    filled = radius.copy()
    for k in np.flatnonzero(~own):
        after = supported[supported > k][0] if np.any(supported > k) else supported[0]
        before = supported[supported < k][-1] if np.any(supported < k) else supported[-1]
        gap_ab = ((after - before) % k_rays) * step
        gap_ak = ((k - before) % k_rays) * step
        gap_kb = ((after - k) % k_rays) * step
        ra, rb = radius[before], radius[after]
        den = ra * math.sin(gap_ak) + rb * math.sin(gap_kb)
        filled[k] = 0.0 if gap_ab >= np.pi or den <= 0 else ra * rb * math.sin(gap_ab) / den
    smooth = 0.25 * np.roll(filled, 1) + 0.5 * filled + 0.25 * np.roll(filled, -1)
    return e * smooth[:, None]


def star_ray_distance(poly: Any, d: Any) -> np.ndarray:
    """R(d) of a polygon star-shaped around the origin, vertices counter-clockwise in angle.

    The ray along d leaves through the edge a -> b whose angular span holds d (a x d >= 0 and
    d x b >= 0, a x b > 0), at distance (a x b) / (d x (b - a)). No such edge: 0.
    """
    poly = np.asarray(poly, dtype=float).reshape(-1, 2)
    d = np.asarray(d, dtype=float).reshape(-1, 2)
    best = np.zeros(len(d))
    for a, b in zip(poly, np.roll(poly, -1, axis=0)):
        ab = a[0] * b[1] - a[1] * b[0]
        if ab <= 1e-12 * max(1.0, np.hypot(*a) * np.hypot(*b)):
            continue
        ad = a[0] * d[:, 1] - a[1] * d[:, 0]
        db = d[:, 0] * b[1] - d[:, 1] * b[0]
        span = (ad >= -1e-12) & (db >= -1e-12)
        den = d[:, 0] * (b[1] - a[1]) - d[:, 1] * (b[0] - a[0])
        with np.errstate(divide="ignore", invalid="ignore"):
            best = np.where(span & (den > 0), np.maximum(best, ab / den), best)
    return best


def _reach_polygon(reach: str, xy: np.ndarray, joined: np.ndarray) -> np.ndarray:
    """The reach model's polygon of one bin's (or all) kept samples, in recording order."""
    if reach == "robust_hull":
        return robust_hull(xy)
    if reach == "star":
        return star_polygon(xy, joined)
    return convex_hull(xy)


def _distance(reach: str, poly: np.ndarray, d: np.ndarray) -> np.ndarray:
    """R_H(d) of a model's polygon: the convex formula for hulls, the star one for stars."""
    return star_ray_distance(poly, d) if reach == "star" else ray_distance(poly, d)


# ---------------------------------------------------------------- radial distances


def ray_distance(hull: Any, d: Any) -> np.ndarray:
    """R_H(d): distance from the origin to the hull boundary along each unit direction d (n, 2).

    Each edge a -> b of the counter-clockwise hull lies on the line n . x = c with outward
    normal n = (e_y, -e_x), e = b - a, and c = n . a >= 0 since the origin is inside. Along d the
    ray leaves through the nearest edge it points towards: R_H = min over edges with n . d > 0
    of c / (n . d). No such edge (a hull without area) gives 0.
    """
    hull = np.asarray(hull, dtype=float).reshape(-1, 2)
    d = np.asarray(d, dtype=float).reshape(-1, 2)
    best = np.full(len(d), np.inf)
    if len(hull) >= 2:
        for a, b in zip(hull, np.roll(hull, -1, axis=0)):  # one pass per edge, vectorised over d
            n = np.array([b[1] - a[1], a[0] - b[0]])
            c = max(float(n @ a), 0.0)  # the origin may sit on an edge: c is 0, not -0 or -tiny
            nd = d @ n
            with np.errstate(divide="ignore", invalid="ignore"):
                best = np.where(nd > 0, np.minimum(best, c / nd), best)
    return np.where(np.isfinite(best), best, 0.0)


def gate_radius(d: Any, gate: str) -> np.ndarray:
    """R_U(d) for unit directions d (n, 2): 1 / max(|dx|, |dy|) (square gate) or 1 (circle)."""
    d = np.asarray(d, dtype=float).reshape(-1, 2)
    if gate == "square":
        return 1.0 / np.max(np.abs(d), axis=1)
    if gate == "circle":
        return np.ones(len(d))
    raise ValueError(f"gate must be 'square' or 'circle', got {gate!r}")


# ---------------------------------------------------------------------- x–y map


def _phi(hull: np.ndarray, uv: np.ndarray, opts: dict[str, Any]) -> np.ndarray:
    """phi_b of one bin's hull at (n, 2) points (already clipped to [-1, 1])."""
    dz, a, gamma = opts["deadzone"], opts["anti_deadzone"], opts["gamma"]
    max_gain = opts["max_gain"]
    out = np.zeros_like(uv)
    r = np.hypot(uv[:, 0], uv[:, 1])
    live = (r > 0) & (r > dz)  # r == 0 or r <= deadzone maps to exactly 0
    if not np.any(live):
        return out
    d = uv[live] / r[live, None]
    r_u = gate_radius(d, opts["gate"])
    r_eff = _distance(opts["reach"], hull, d)
    if max_gain is not None:
        r_eff = np.maximum(r_eff, r_u / max_gain)  # the gain cap: never stretch more than max_gain
    r_eff = np.maximum(r_eff, dz + 1e-9)
    s = np.clip((r[live] - dz) / (r_eff - dz), 0.0, 1.0)
    curve = np.where(s == 0, 0.0, a + (1.0 - a) * s**gamma)
    out[live] = d * (r_u * curve)[:, None]
    if opts["gate"] == "square":
        np.clip(out, -1.0, 1.0, out=out)  # only rounding can push a component past 1
    return out


def _twist(z: np.ndarray, z_plus: float, z_minus: float, twist_deadzone: float) -> np.ndarray:
    """z' from clipped raw z: stretch each side by its own reach, with a twist deadzone."""
    mag = np.abs(z)
    reach = np.where(z > 0, z_plus, z_minus)
    out = np.sign(z) * np.clip((mag - twist_deadzone) / (reach - twist_deadzone), 0.0, 1.0)
    return np.where(mag <= twist_deadzone, 0.0, out)


# -------------------------------------------------------------------- the map


class ReferenceMap:
    """A built map: per-bin hulls, tables and twist reach, applied exactly as the spec says.

    ``table`` has shape (z_bins, m, m, 2), indexed [bin, ix, iy, component]; ``hulls`` are the
    hulls actually used per bin; ``z_plus``/``z_minus`` are the twist reaches after floors.
    """

    def __init__(self, profile: dict[str, Any], options: dict[str, Any], n_axes: int) -> None:
        self.profile = profile
        self.options = options
        self.n_axes = n_axes
        self.bin_edges: np.ndarray = profile["bin_edges"]
        self.hulls: list[np.ndarray] = profile["bin_hulls"]
        self.z_plus, self.z_minus = _twist_reach(profile["z_reach"], options)

        m = int(options["resolution"])
        centres = -1.0 + (np.arange(m) + 0.5) * 2.0 / m
        cx, cy = np.meshgrid(centres, centres, indexing="ij")  # [ix, iy]
        grid = np.column_stack([cx.ravel(), cy.ravel()])
        self.table = np.stack([self.phi(b, grid).reshape(m, m, 2) for b in range(len(self.hulls))])
        self.table.flags.writeable = False

    @property
    def z_bins(self) -> int:
        """Number of twist bins (1 for a map built from x–y data)."""
        return len(self.hulls)

    def __repr__(self) -> str:
        m = self.table.shape[1]
        return (
            f"ReferenceMap(z_bins={self.z_bins}, resolution={m}, gate={self.options['gate']!r}, "
            f"lookup={self.options['lookup']!r}, n_kept={self.profile['n_kept']})"
        )

    def phi(self, b: int, uv: Any) -> np.ndarray:
        """Exact x–y map of bin b at an (n, 2) array of points (clipped to [-1, 1] first)."""
        uv = np.clip(np.asarray(uv, dtype=float).reshape(-1, 2), -1.0, 1.0)
        return _phi(self.hulls[b], uv, self.options)

    def bin_of(self, z: Any) -> np.ndarray:
        """Bin index of raw z values (clipped to the bins' range)."""
        zlo, zhi = self.bin_edges[0], self.bin_edges[-1]
        w = (zhi - zlo) / self.z_bins
        z = np.clip(np.asarray(z, dtype=float), zlo, zhi)
        if w == 0:
            return np.zeros(z.shape, dtype=np.int64)
        return np.clip(np.floor((z - zlo) / w), 0, self.z_bins - 1).astype(np.int64)

    def bin_weights(self, z: Any) -> np.ndarray:
        """(n, z_bins) weight of each bin's x–y map at raw z.

        One-hot on the bin of z, or the linear blend of two neighbours near an inner edge.
        """
        z = np.clip(np.asarray(z, dtype=float).reshape(-1), -1.0, 1.0)
        zlo, zhi = self.bin_edges[0], self.bin_edges[-1]
        z = np.clip(z, zlo, zhi)
        weights = np.zeros((len(z), self.z_bins))
        weights[np.arange(len(z)), self.bin_of(z)] = 1.0
        h = self.options["blend"] * (zhi - zlo) / self.z_bins / 2.0
        if h > 0:
            for j in range(1, self.z_bins):  # h <= w / 2, so at most one inner edge applies
                near = np.abs(z - self.bin_edges[j]) < h
                lam = (z[near] - (self.bin_edges[j] - h)) / (2.0 * h)
                weights[near] = 0.0
                weights[near, j - 1] = 1.0 - lam
                weights[near, j] = lam
        return weights

    def _lookup(self, b: int, uv: np.ndarray) -> np.ndarray:
        """Bin b's x–y value at clipped points in the configured lookup mode."""
        mode = self.options["lookup"]
        if mode == "exact":
            return _phi(self.hulls[b], uv, self.options)
        table, m = self.table[b], self.table.shape[1]
        if mode == "nearest":
            i = np.clip(np.floor((uv + 1.0) / 2.0 * m), 0, m - 1).astype(np.int64)
            return table[i[:, 0], i[:, 1]]
        p = (uv + 1.0) / 2.0 * m - 0.5  # bilinear between cell centres
        i0 = np.clip(np.floor(p), 0, m - 2).astype(np.int64)
        f = np.clip(p - i0, 0.0, 1.0)
        fx, fy = f[:, :1], f[:, 1:]
        ix, iy = i0[:, 0], i0[:, 1]
        return (
            (1 - fx) * (1 - fy) * table[ix, iy]
            + fx * (1 - fy) * table[ix + 1, iy]
            + (1 - fx) * fy * table[ix, iy + 1]
            + fx * fy * table[ix + 1, iy + 1]
        )

    def __call__(self, u: Any) -> np.ndarray:
        """Apply the map to (k,) or (n, k) inputs, k = 3 (or 2 for an x–y map); same shape out."""
        u = np.asarray(u, dtype=float)
        if u.shape[-1:] != (self.n_axes,) or u.ndim not in (1, 2):
            k = self.n_axes
            raise ValueError(f"u must have shape ({k},) or (n, {k}), got {u.shape}")
        rows = u.reshape(-1, self.n_axes)
        out = np.zeros_like(rows)
        good = np.all(np.isfinite(rows), axis=1)  # non-finite rows stay exactly neutral
        v = np.clip(rows[good], -1.0, 1.0)
        uv = v[:, :2]
        z = v[:, 2] if self.n_axes == 3 else np.zeros(len(v))

        xy = np.zeros_like(uv)
        weights = self.bin_weights(z)
        for b in range(self.z_bins):  # only evaluate a bin where it has weight
            w = weights[:, b]
            sel = w > 0
            if np.any(sel):
                xy[sel] += w[sel, None] * self._lookup(b, uv[sel])
        r = np.hypot(uv[:, 0], uv[:, 1])
        xy[(r == 0) | (r <= self.options["deadzone"])] = 0.0  # neutral is exact in every mode

        res = np.zeros_like(v)
        res[:, :2] = xy
        if self.n_axes == 3:
            res[:, 2] = _twist(z, self.z_plus, self.z_minus, self.options["twist_deadzone"])
        out[good] = res
        return out.reshape(u.shape)


def _twist_reach(z_reach: tuple[float, float], opts: dict[str, Any]) -> tuple[float, float]:
    """(Z+, Z-) after the identity rule for sides without reach and the gain / deadzone floors."""
    if opts["twist"] == "keep":
        zp = zm = 1.0
    else:
        zm_raw, zp_raw = z_reach

        def side(reach: float) -> float:
            if reach <= 0:
                return 1.0  # no reach on this side: leave it as identity
            return max(reach, 1.0 / opts["max_gain"]) if opts["max_gain"] is not None else reach

        zp, zm = side(zp_raw), side(zm_raw)
    floor = opts["twist_deadzone"] + 1e-9
    return max(zp, floor), max(zm, floor)


# ------------------------------------------------------------------ bias profile


def _vertex_weights(hull: np.ndarray, xy: np.ndarray) -> np.ndarray:
    """Number of samples within 0.05 (inclusive) of each hull vertex."""
    # Sort by x once so each vertex only measures the samples in its x-slab (slightly widened so
    # rounding of the slab bounds never drops a sample; the distance test below decides).
    xy = xy[np.argsort(xy[:, 0], kind="stable")]
    slab = _WEIGHT_RADIUS + 1e-12
    lo = np.searchsorted(xy[:, 0], hull[:, 0] - slab, side="left")
    hi = np.searchsorted(xy[:, 0], hull[:, 0] + slab, side="right")
    weights = np.zeros(len(hull), dtype=np.int64)
    for k, (v, a, b) in enumerate(zip(hull, lo, hi)):
        near = xy[a:b] - v
        weights[k] = np.count_nonzero(np.hypot(near[:, 0], near[:, 1]) <= _WEIGHT_RADIUS)
    return weights


def bias_profile(xyz: Any, t: Any = None, **options: Any) -> dict[str, Any]:
    """The bias profile of a recording: statistics, reach and per-bin hulls of the kept samples.

    Takes the same keyword options as :func:`build_map` (those that do not affect the profile are
    accepted and ignored). Raises ValueError when fewer than 3 samples are kept or their hull has
    no area.
    """
    opts = _options(**options)
    xyz, t = _samples(xyz, t, opts["sample_rate"])
    masks = omission(
        xyz,
        t,
        **{
            k: opts[k]
            for k in (
                "deadzone",
                "omit_unstable",
                "f_rate",
                "window",
                "f_omit",
                "turn_deg",
                "min_step",
                "sample_rate",
            )
        },
    )
    stable, kept = masks["stable"], masks["kept"]
    n_kept = int(np.count_nonzero(kept))
    n_unstable = int(np.count_nonzero(masks["unstable"]))
    n_deadzone = int(np.count_nonzero(stable & masks["deadzone"]))
    xy = xyz[kept, :2]
    pooled = convex_hull(xy)
    if n_kept < 3 or polygon_area(pooled) < _MIN_AREA:
        raise ValueError(
            f"too few usable samples: n_kept={n_kept}, n_omitted_unstable={n_unstable}, "
            f"n_omitted_deadzone={n_deadzone} (need >= 3 kept samples spanning an area)"
        )

    # Twist: 2-axis data is z = 0 with one bin; z range and reach come from the stable samples.
    three_axes = xyz.shape[1] == 3
    z_all = xyz[:, 2] if three_axes else np.zeros(len(xyz))
    z_bins = int(opts["z_bins"]) if three_axes else 1
    zlo, zhi = float(np.min(z_all[stable])), float(np.max(z_all[stable]))
    w = (zhi - zlo) / z_bins
    edges = zlo + w * np.arange(z_bins + 1)
    edges[-1] = zhi
    z_kept = z_all[kept]
    if w == 0:
        bins = np.zeros(n_kept, dtype=np.int64)
    else:
        bins = np.floor((np.clip(z_kept, zlo, zhi) - zlo) / w)
        bins = np.clip(bins, 0, z_bins - 1).astype(np.int64)

    # Tracks for the star: a kept sample is joined to the one before it when that raw sample is
    # kept too (and, within a bin, in the same bin).
    idx = np.flatnonzero(kept)
    after_kept = np.concatenate([[False], np.diff(idx) == 1])
    reach = opts["reach"]
    model = _reach_polygon(reach, xy, after_kept)
    if polygon_area(model) < _MIN_AREA:
        raise ValueError(f"too few usable samples: the {reach} reach model has no area")

    pooled_weights = _vertex_weights(model, xy)
    bin_hulls, bin_weights, bin_convex, fallback = [], [], [], []
    for b in range(z_bins):
        sel = bins == b
        xy_b = xy[sel]
        same_bin = np.concatenate([[False], bins[1:] == bins[:-1]])
        model_b = _reach_polygon(reach, xy_b, (after_kept & same_bin)[sel])
        if len(xy_b) < opts["min_bin_samples"] or polygon_area(model_b) < _MIN_AREA:
            fallback.append(b)
            bin_hulls.append(model)
            bin_weights.append(pooled_weights)
            bin_convex.append(pooled)
        else:
            bin_hulls.append(model_b)
            bin_weights.append(_vertex_weights(model_b, xy_b))
            bin_convex.append(convex_hull(xy_b))

    kept_xyz = np.column_stack([xy, z_kept])
    theta = 2.0 * np.pi * np.arange(360) / 360.0
    d = np.column_stack([np.cos(theta), np.sin(theta)])
    seq, t_seq = xyz[kept], t[kept]
    speeds = np.linalg.norm(np.diff(seq, axis=0), axis=1) / np.diff(t_seq)
    return {
        "mean": kept_xyz.mean(axis=0),
        "std": kept_xyz.std(axis=0),
        "reach_model": reach,
        "centroid": polygon_centroid(model),
        "coverage": polygon_area(model) / (4.0 if opts["gate"] == "square" else np.pi),
        "reach": _distance(reach, model, d) / gate_radius(d, opts["gate"]),
        "convex_reach": ray_distance(pooled, d) / gate_radius(d, opts["gate"]),
        "convex_hull": pooled,
        "bin_convex_hulls": bin_convex,
        "z_reach": (0.0 - zlo, zhi + 0.0),  # (Zm_raw, Zp_raw); + 0.0 avoids -0.0
        "hull": model,
        "bin_hulls": bin_hulls,
        "bin_weights": bin_weights,
        "hull_weights": pooled_weights,
        "bin_edges": edges,
        "n_kept": n_kept,
        "n_omitted_unstable": n_unstable,
        "n_omitted_deadzone": n_deadzone,
        "speed_bound": float(np.percentile(speeds, 99.9)) if n_kept >= 2 else 0.0,
        "fallback_bins": fallback,
    }


def build_map(
    xyz: Any,
    t: Any = None,
    *,
    resolution: int = 160,
    z_bins: int = 5,
    gate: str = "square",
    lookup: str = "nearest",
    deadzone: float = 0.0,
    max_gain: float | None = 5.0,
    gamma: float = 1.0,
    anti_deadzone: float = 0.0,
    twist: str = "stretch",
    twist_deadzone: float = 0.0,
    blend: float = 0.0,
    omit_unstable: bool = True,
    f_rate: float = 40.0,
    window: int = 20,
    f_omit: float = 8.0,
    turn_deg: float = 30.0,
    min_step: float = 1e-3,
    sample_rate: float = 60.0,
    min_bin_samples: int = 20,
    reach: str = "hull",
) -> ReferenceMap:
    """Build the whole map from raw samples: omission, profile, per-bin hulls, tables and twist."""
    opts = _options(
        resolution=resolution,
        z_bins=z_bins,
        gate=gate,
        lookup=lookup,
        deadzone=deadzone,
        max_gain=max_gain,
        gamma=gamma,
        anti_deadzone=anti_deadzone,
        twist=twist,
        twist_deadzone=twist_deadzone,
        blend=blend,
        omit_unstable=omit_unstable,
        f_rate=f_rate,
        window=window,
        f_omit=f_omit,
        turn_deg=turn_deg,
        min_step=min_step,
        sample_rate=sample_rate,
        min_bin_samples=min_bin_samples,
        reach=reach,
    )
    profile = bias_profile(xyz, t, **opts)
    n_axes = np.asarray(xyz).shape[1]
    if n_axes == 2:
        opts["z_bins"] = 1  # an x–y interface has no twist bins
    return ReferenceMap(profile, opts, n_axes)
