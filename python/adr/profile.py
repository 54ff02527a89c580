"""The bias profile: what a person's recorded joystick use says about their reach."""

from __future__ import annotations

import math
from dataclasses import dataclass, fields
from typing import Any, Unpack

import numpy as np
from numpy.typing import ArrayLike, NDArray

from adr import _core
from adr.options import PROFILE_OPTIONS, ProfileOptions, takes_options
from adr.samples import as_samples

#: Largest speed bound a profile may hold (units of U per second): far beyond any hand; a
#: larger value means the timestamps are not in seconds, and it would turn the guard off.
MAX_SPEED_BOUND = 1e6


def _frozen(a: ArrayLike, dtype: type = np.float64) -> NDArray[Any]:
    arr: NDArray[Any] = np.array(a, dtype=dtype)
    arr.setflags(write=False)
    return arr


#: Fields a profile written before the reach models lacks (it was a convex-hull profile).
_OPTIONAL = frozenset({"reach_model", "convex_reach", "convex_hull", "bin_convex_hulls"})


@dataclass(frozen=True, eq=False)
class BiasProfile:
    """A person's reach, measured from a recording (the paper's ξ and more).

    Attributes:
        mean, std: per-axis (x, y, z) mean and population standard deviation of the kept samples.
        reach_model: the reach model the polygons come from: "hull", "robust_hull" or "star".
        centroid: area centroid (x, y) of the pooled reach polygon.
        coverage: pooled reach polygon's area as a fraction of the gate's area.
        reach: (360,) ratio R_H/R_U at angles 0°, 1°, … 359° on the pooled reach polygon of
            the chosen model (a polar reach profile).
        convex_reach: the same ratio on the pooled convex hull (equal to `reach` for "hull").
        z_reach: (Z-, Z+), the twist reached to each side.
        hull: (k, 2) counter-clockwise vertices of the pooled reach polygon (the model's).
        hull_weights: kept samples within 0.05 of each of its vertices.
        bin_hulls, bin_weights: the same per twist bin (pooled for fallback bins).
        convex_hull, bin_convex_hulls: the convex hulls of the same samples, pooled and per
            bin, to show where the model departs from the paper's hull.
        bin_edges: (z_bins + 1,) twist bin edges.
        fallback_bins: bins that had too few samples and use the pooled polygon.
        n_samples, n_kept, n_omitted_unstable, n_omitted_deadzone: sample counts.
        speed_bound: 99.9th percentile of |Δu|/Δt over the kept samples (units/s), for the guard.
        gate: the control-space shape the ratios refer to.
    """

    mean: NDArray[np.float64]
    std: NDArray[np.float64]
    centroid: NDArray[np.float64]
    coverage: float
    reach: NDArray[np.float64]
    z_reach: NDArray[np.float64]
    hull: NDArray[np.float64]
    hull_weights: NDArray[np.int64]
    bin_hulls: tuple[NDArray[np.float64], ...]
    bin_weights: tuple[NDArray[np.int64], ...]
    bin_edges: NDArray[np.float64]
    fallback_bins: tuple[int, ...]
    n_samples: int
    n_kept: int
    n_omitted_unstable: int
    n_omitted_deadzone: int
    speed_bound: float
    gate: str
    reach_model: str = "hull"
    convex_reach: NDArray[np.float64] | None = None
    convex_hull: NDArray[np.float64] | None = None
    bin_convex_hulls: tuple[NDArray[np.float64], ...] | None = None

    def __post_init__(self) -> None:
        # A profile from before the reach models: its polygons are the convex hulls.
        if self.convex_reach is None:
            object.__setattr__(self, "convex_reach", self.reach)
        if self.convex_hull is None:
            object.__setattr__(self, "convex_hull", self.hull)
        if self.bin_convex_hulls is None:
            object.__setattr__(self, "bin_convex_hulls", self.bin_hulls)

    @classmethod
    def from_dict(cls, d: dict[str, Any], *, checked: bool = True) -> BiasProfile:
        """Builds a profile from `to_dict()` output (or the engine's dict); checks every field.

        ``checked=False`` is for the engine's own dict, whose values a build guarantees (the
        tests hold it to the same checks); every dict from a file is checked.
        """
        names = {f.name for f in fields(cls) if f.name not in _OPTIONAL}
        missing = sorted(names - set(d))
        if missing:
            raise ValueError(f"profile is missing {', '.join(missing)}")
        try:
            profile = cls(
                mean=_frozen(d["mean"]),
                std=_frozen(d["std"]),
                centroid=_frozen(d["centroid"]),
                coverage=float(d["coverage"]),
                reach=_frozen(d["reach"]),
                z_reach=_frozen(d["z_reach"]),
                hull=_frozen(np.reshape(d["hull"], (-1, 2))),
                hull_weights=_frozen(d["hull_weights"], np.int64),
                bin_hulls=tuple(_frozen(np.reshape(h, (-1, 2))) for h in d["bin_hulls"]),
                bin_weights=tuple(_frozen(w, np.int64) for w in d["bin_weights"]),
                bin_edges=_frozen(d["bin_edges"]),
                fallback_bins=tuple(int(b) for b in d["fallback_bins"]),
                n_samples=int(d["n_samples"]),
                n_kept=int(d["n_kept"]),
                n_omitted_unstable=int(d["n_omitted_unstable"]),
                n_omitted_deadzone=int(d["n_omitted_deadzone"]),
                speed_bound=float(d["speed_bound"]),
                gate=str(d["gate"]),
                reach_model=str(d.get("reach_model", "hull")),
                convex_reach=_frozen(d["convex_reach"]) if "convex_reach" in d else None,
                convex_hull=(
                    _frozen(np.reshape(d["convex_hull"], (-1, 2))) if "convex_hull" in d else None
                ),
                bin_convex_hulls=(
                    tuple(_frozen(np.reshape(h, (-1, 2))) for h in d["bin_convex_hulls"])
                    if "bin_convex_hulls" in d
                    else None
                ),
            )
        except (TypeError, ValueError, OverflowError) as e:
            raise ValueError(f"profile has a malformed field: {e}") from None
        if checked:
            profile._check()
        return profile

    def _check(self) -> None:
        """Refuses values no build gives: the guard and the figures rely on them."""
        from adr.mapfile import check_polygon

        def bad(name: str, why: str) -> ValueError:
            return ValueError(f"profile {name} {why}, got {getattr(self, name)!r}")

        for name, shape in (("mean", (3,)), ("std", (3,)), ("centroid", (2,)), ("z_reach", (2,))):
            a = getattr(self, name)
            if a.shape != shape or not np.isfinite(a).all():
                raise bad(name, f"must be {shape[0]} finite numbers")
        if (self.std < 0).any():
            raise bad("std", "must not be negative")
        if (np.abs(self.z_reach) > 1).any():
            raise bad("z_reach", "must be in [-1, 1]")
        if not 0.0 <= self.coverage <= 1.0 + 1e-9:
            raise bad("coverage", "must be in [0, 1]")
        if self.reach.ndim != 1 or not (np.isfinite(self.reach) & (self.reach >= 0)).all():
            raise bad("reach", "must be finite non-negative ratios")
        if not (math.isfinite(self.speed_bound) and 0 < self.speed_bound <= MAX_SPEED_BOUND):
            raise bad(
                "speed_bound", f"must be a positive number of units/s up to {MAX_SPEED_BOUND:g}"
            )
        for name in ("n_samples", "n_kept", "n_omitted_unstable", "n_omitted_deadzone"):
            if not 0 <= getattr(self, name) <= self.n_samples:
                raise bad(name, "must be a count in 0..n_samples")
        if self.gate not in ("square", "circle"):
            raise bad("gate", "must be 'square' or 'circle'")
        hulls = (self.hull, *self.bin_hulls)
        weights = (self.hull_weights, *self.bin_weights)
        if len(self.bin_weights) != len(self.bin_hulls) or len(self.bin_edges) != len(hulls):
            raise bad("bin_edges", "must have one more entry than there are bin hulls")
        if not (np.isfinite(self.bin_edges).all() and (np.diff(self.bin_edges) >= 0).all()):
            raise bad("bin_edges", "must be finite and non-decreasing")
        for b, (h, w) in enumerate(zip(hulls, weights)):
            what = "profile hull" if b == 0 else f"profile bin hull {b - 1}"
            check_polygon(h, what, convex=False)
            if w.shape != (len(h),) or (w < 0).any():
                raise ValueError(f"{what} needs one non-negative weight per vertex")
        if len(set(self.fallback_bins)) != len(self.fallback_bins) or not all(
            0 <= b < len(self.bin_hulls) for b in self.fallback_bins
        ):
            raise bad("fallback_bins", "must be distinct bin numbers")

    def to_dict(self) -> dict[str, Any]:
        """Plain JSON types only (lists, floats, ints, strings)."""
        out: dict[str, Any] = {}
        for f in fields(self):
            v = getattr(self, f.name)
            if isinstance(v, np.ndarray):
                out[f.name] = v.tolist()
            elif isinstance(v, tuple):
                out[f.name] = [x.tolist() if isinstance(x, np.ndarray) else x for x in v]
            else:
                out[f.name] = v
        return out

    def __eq__(self, other: object) -> bool:
        return isinstance(other, BiasProfile) and self.to_dict() == other.to_dict()

    def __hash__(self) -> int:
        return hash((self.n_samples, self.n_kept, self.coverage, self.speed_bound))

    @property
    def reach_angles(self) -> NDArray[np.float64]:
        """The angles (radians) that `reach` is sampled at."""
        return np.arange(self.reach.size, dtype=np.float64) * (2 * math.pi / self.reach.size)

    def summary(self, **context: Any) -> str:
        """A short human summary: coverage, reach per direction, kept/omitted, and the
        warnings of :meth:`warnings` (``context`` as there)."""
        deg = {"right (+x)": 0, "forward (+y)": 90, "left (-x)": 180, "back (-y)": 270}
        lines = [
            f"reach model     {self.reach_model}",
            f"coverage        {self.coverage:6.1%} of the {self.gate} gate",
            "reach           " + ", ".join(f"{k} {self.reach[v]:.0%}" for k, v in deg.items()),
            f"twist reach     Z- {self.z_reach[0]:.2f}, Z+ {self.z_reach[1]:.2f}",
            f"centroid        ({self.centroid[0]:+.3f}, {self.centroid[1]:+.3f})",
            f"samples         {self.n_kept} kept of {self.n_samples}; omitted "
            f"{self.n_omitted_unstable} unstable, {self.n_omitted_deadzone} in the deadzone",
            f"speed bound     {self.speed_bound:.2f} units/s",
        ]
        lines += [f"warning         {w}" for w in self.warnings(**context)]
        return "\n".join(lines)

    def warnings(self, **context: Any) -> list[str]:
        """What to check before trusting a map of this profile, in sentences (see
        :func:`adr.checks.profile_warnings` for ``context``: the task's target range, ...)."""
        from adr.checks import profile_warnings

        return profile_warnings(self, **context)

    def __repr__(self) -> str:
        return (
            f"BiasProfile(coverage={self.coverage:.3f}, n_kept={self.n_kept}/{self.n_samples}, "
            f"z_reach=({self.z_reach[0]:.2f}, {self.z_reach[1]:.2f}), bins={len(self.bin_hulls)})"
        )


@takes_options(PROFILE_OPTIONS)
def bias_profile(
    xyz: ArrayLike, t: ArrayLike | None = None, **options: Unpack[ProfileOptions]
) -> BiasProfile:
    """Measures a person's reach from a recording.

    Args:
        xyz: (n, 3) or (n, 2) samples in [-1, 1] (x, y deflection, z twist).
        t: (n,) increasing times in seconds; None means uniform at `sample_rate`.
        The options mean the same as in `adr.build_map`.

    Raises:
        ValueError: bad shape, non-finite or out-of-range values (with the row), t not
            increasing, too few usable samples, or an option out of range.
    """
    # The options go to the engine by name; it fills in the defaults and refuses bad values.
    x, tt = as_samples(xyz, t)
    return BiasProfile.from_dict(_core.bias_profile(x, tt, dict(options)), checked=False)
