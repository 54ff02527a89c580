"""The body of a simulated participant: where the stick can physically be put on purpose.

The x–y reach is a radius per direction, ``r(θ) = r0 + Σ_k (a_k cos kθ + b_k sin kθ)``,
optionally cut by a notch (a Gaussian dip, which makes the region non-convex), shrinking as the
twist nears its limit, and never beyond the stick's gate. The twist is limited to ``[-Z-, Z+]``.
Involuntary motion (tremor, spasms) is bounded by the gate only, not by this reach.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

__all__ = ["GATES", "ReachRegion"]

GATES = ("square", "circle")


@dataclass(frozen=True)
class ReachRegion:
    """Where a person can physically put the stick.

    Attributes:
        radius: Fourier coefficients of the x–y reach radius ``(r0, a1, b1, a2, b2, …)``:
            ``r(θ) = r0 + Σ_k a_k cos kθ + b_k sin kθ``, θ measured from +x toward +y. An ``a1``
            above 0 reaches further right than left, a ``b1`` below 0 less forward than back.
            Values beyond the gate are cut by the gate (r0 ≥ √2 covers a square gate fully).
        notch_deg: direction of a notch in the reach (degrees).
        notch_width_deg: its angular width (standard deviation of the Gaussian dip); 0 = none.
        notch_depth: fraction of the radius missing at the notch's centre, in [0, 1).
        twist_minus, twist_plus: the twist reach Z- and Z+ (the stick's z stays in [-Z-, Z+]).
        twist_shrink: fraction of the x–y radius lost at full twist, growing with (z / Z)².
        gate: the stick's mechanical limit in x–y, "square" or "circle".

    The scalar methods (:meth:`limit`, :meth:`project_point`) are what the simulation runs on
    every tick; the array methods apply them row by row, so there is one definition of reach.
    """

    radius: tuple[float, ...] = (1.5,)
    notch_deg: float = 0.0
    notch_width_deg: float = 0.0
    notch_depth: float = 0.0
    twist_minus: float = 1.0
    twist_plus: float = 1.0
    twist_shrink: float = 0.0
    gate: str = "square"

    def __post_init__(self) -> None:
        coeffs = tuple(float(c) for c in self.radius)
        object.__setattr__(self, "radius", coeffs)
        if len(coeffs) % 2 != 1:
            raise ValueError(
                f"radius must be (r0, a1, b1, a2, b2, ...), an odd number of coefficients; "
                f"got {len(coeffs)}"
            )
        if self.gate not in GATES:
            raise ValueError(f"gate must be one of {GATES}, got {self.gate!r}")
        for name in ("twist_minus", "twist_plus"):
            v = getattr(self, name)
            if not 0.0 <= v <= 1.0:
                raise ValueError(f"{name} must be in [0, 1], got {v}")
        if not 0.0 <= self.twist_shrink < 1.0:
            raise ValueError(f"twist_shrink must be in [0, 1), got {self.twist_shrink}")
        if not 0.0 <= self.notch_depth < 1.0:
            raise ValueError(f"notch_depth must be in [0, 1), got {self.notch_depth}")
        if self.notch_width_deg < 0.0:
            raise ValueError(f"notch_width_deg must be >= 0, got {self.notch_width_deg}")
        notch = math.radians(self.notch_deg)
        object.__setattr__(self, "_notch", (math.cos(notch), math.sin(notch)))
        for deg in range(0, 360):
            th = math.radians(deg)
            r = self._fourier(math.cos(th), math.sin(th))
            if r <= 0.0:
                raise ValueError(
                    f"radius coefficients {coeffs} give a reach of {r:.3f} <= 0 at {deg} "
                    f"degrees; raise r0 or lower the harmonics"
                )

    def _fourier(self, c: float, s: float) -> float:
        coeffs = self.radius
        r = coeffs[0]
        ck, sk = c, s  # cos kθ, sin kθ by the angle-addition recurrence
        for k in range(1, (len(coeffs) - 1) // 2 + 1):
            r += coeffs[2 * k - 1] * ck + coeffs[2 * k] * sk
            ck, sk = ck * c - sk * s, sk * c + ck * s
        return r

    def limit(self, c: float, s: float, z: float, scale: float = 1.0) -> float:
        """The furthest x–y deflection along the unit direction ``(c, s)`` at twist ``z``.

        ``scale`` shrinks the body's own reach (fatigue); the gate does not shrink.
        """
        r = self._fourier(c, s) * scale
        if self.notch_width_deg > 0.0 and self.notch_depth > 0.0:
            nc, ns = self._notch  # type: ignore[attr-defined]
            off = math.atan2(s * nc - c * ns, c * nc + s * ns)
            r *= 1.0 - self.notch_depth * math.exp(
                -0.5 * (off / math.radians(self.notch_width_deg)) ** 2
            )
        side = (self.twist_plus if z >= 0.0 else self.twist_minus) * scale
        if side > 0.0 and self.twist_shrink > 0.0:
            frac = min(abs(z) / side, 1.0)
            r *= 1.0 - self.twist_shrink * frac * frac
        gate = 1.0 if self.gate == "circle" else 1.0 / max(abs(c), abs(s))
        return min(r, gate)

    def project_point(
        self, x: float, y: float, z: float, scale: float = 1.0
    ) -> tuple[float, float, float]:
        """The nearest reachable stick position along the ray through ``(x, y, z)``.

        Twist is clipped to ``[-Z-, Z+]`` first, then x–y is pulled in radially to the reach at
        that twist. The region is star-shaped about neutral, so the result is inside it.
        ``scale`` (in (0, 1]) shrinks the reach and the twist limits (fatigue).
        """
        z = min(max(z, -self.twist_minus * scale), self.twist_plus * scale)
        rho = math.hypot(x, y)
        if rho > 0.0:
            lim = self.limit(x / rho, y / rho, z, scale)
            if rho > lim:
                x, y = x * lim / rho, y * lim / rho
        # The gate cut can round a hair past ±1.
        return min(max(x, -1.0), 1.0), min(max(y, -1.0), 1.0), z

    def radius_at(self, theta: ArrayLike, z: ArrayLike = 0.0) -> NDArray[np.float64]:
        """:meth:`limit` in direction ``theta`` (radians), over broadcast arrays."""
        th, zz = np.broadcast_arrays(
            np.asarray(theta, dtype=np.float64), np.asarray(z, dtype=np.float64)
        )
        out = np.array(
            [self.limit(math.cos(a), math.sin(a), b) for a, b in zip(th.ravel(), zz.ravel())]
        )
        return out.reshape(th.shape)

    def project(self, u: ArrayLike) -> NDArray[np.float64]:
        """:meth:`project_point` on a (3,) or (n, 3) array."""
        a = np.asarray(u, dtype=np.float64)
        rows = [self.project_point(*row) for row in a.reshape(-1, 3).tolist()]
        return np.array(rows, dtype=np.float64).reshape(a.shape)

    def contains(self, u: ArrayLike, tol: float = 1e-9) -> NDArray[np.bool_]:
        """Whether each stick position ((3,) or (n, 3)) is within reach, up to ``tol``."""
        a = np.asarray(u, dtype=np.float64)
        flat = a.reshape(-1, 3)
        theta = np.arctan2(flat[:, 1], flat[:, 0])
        limit = self.radius_at(theta, flat[:, 2])
        ok = (
            (flat[:, 2] >= -self.twist_minus - tol)
            & (flat[:, 2] <= self.twist_plus + tol)
            & (np.hypot(flat[:, 0], flat[:, 1]) <= limit + tol)
        )
        return ok.reshape(a.shape[:-1])

    def coverage(self, z: float = 0.0, n: int = 720) -> float:
        """Reach area at twist ``z`` as a fraction of the gate's area."""
        theta = np.linspace(0.0, 2.0 * np.pi, n, endpoint=False)
        gate_area = 4.0 if self.gate == "square" else math.pi
        return float(math.pi * np.mean(self.radius_at(theta, z) ** 2) / gate_area)

    def gate_point(self, x: float, y: float, z: float) -> tuple[float, float, float]:
        """Clip a stick position to the stick's mechanical limits only (the gate, twist ±1).

        Involuntary motion (tremor, spasms) is not bounded by the person's voluntary reach.
        """
        if self.gate == "circle":
            rho = math.hypot(x, y)
            if rho > 1.0:
                x, y = x / rho, y / rho
        return min(max(x, -1.0), 1.0), min(max(y, -1.0), 1.0), min(max(z, -1.0), 1.0)
