"""The guided calibration's logic, free of pyglet: samples in, coverage and what is missing out.

A :class:`Calibration` collects the samples of a recording being made and keeps a live polar
coverage (:class:`adr._core.PolarCoverage`: the furthest the stick went per 5° sector and twist
bin). It says which compass directions and which twist sides are still unvisited, and when the
recording is complete: the coverage (mean over the twist bins of the outline's share of the
gate) has not grown by more than ``growth`` (1 %, relative) for ``settle`` seconds.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from adr import _core
from adr.directions import DIRECTIONS, compass_sectors

__all__ = ["Calibration", "CalibrationStatus", "INSTRUCTIONS"]

#: What the person is asked to do, in plain words.
INSTRUCTIONS = (
    "Push the stick as far as you comfortably can in every direction, slowly.",
    "Then twist it both ways, and push again while twisted.",
)

#: A compass direction counts as visited once the stick went this far towards the gate edge.
VISITED = 0.15
#: A twist side counts as visited beyond this twist.
TWIST_VISITED = 0.15


@dataclass(frozen=True)
class CalibrationStatus:
    """What the calibration screen shows at one moment.

    Attributes:
        seconds: time recorded so far; ``samples`` and ``missing`` reads.
        coverage: per twist bin, the outline's share of the gate; ``overall`` their mean.
        reach: (z_bins, sectors) reach ratio per twist bin and 5° sector.
        unvisited: compass directions (names) not yet reached, over all twist bins.
        unvisited_sectors: per twist bin, the 5° sectors not yet reached.
        twist_sides: ("+" / "-") twist sides not yet reached.
        z_range: the twist seen, or None.
        settled_for: seconds since the coverage last grew by more than the threshold.
        done: the coverage has settled.
    """

    seconds: float
    samples: int
    missing: int
    coverage: tuple[float, ...]
    overall: float
    reach: NDArray[np.float64]
    unvisited: tuple[str, ...]
    unvisited_sectors: tuple[NDArray[np.bool_], ...]
    twist_sides: tuple[str, ...]
    z_range: tuple[float, float] | None
    settled_for: float
    done: bool


class Calibration:
    """Collects samples and tracks how complete the recording is.

    Args:
        z_bins: twist bins the coverage is shown for (as the map will have).
        gate: the control space's shape ("square" or "circle").
        settle: seconds without growth after which the recording is complete.
        growth: relative growth of the overall coverage that counts as still growing.
        min_coverage: the overall coverage below which the recording never counts as complete
            (nobody has moved the stick yet).
    """

    def __init__(
        self,
        *,
        z_bins: int = 5,
        gate: str = "square",
        settle: float = 5.0,
        growth: float = 0.01,
        min_coverage: float = 0.01,
    ) -> None:
        if z_bins < 1:
            raise ValueError(f"z_bins must be at least 1, got {z_bins}")
        if gate not in ("square", "circle"):
            raise ValueError(f"gate must be 'square' or 'circle', got {gate!r}")
        if not settle > 0:
            raise ValueError(f"settle must be positive, got {settle}")
        self.z_bins = int(z_bins)
        self.gate = gate
        self.settle = float(settle)
        self.growth = float(growth)
        self.min_coverage = float(min_coverage)
        self._coverage = _core.PolarCoverage()
        self._xyz: list[NDArray[np.float64]] = []
        self._t: list[float] = []
        self.missing = 0
        self._compass = compass_sectors(self._coverage.sectors)
        # Coverage at the last growth: (time, value).
        self._mark: tuple[float, float] | None = None
        self._now: float | None = None

    def add(self, t: float, u: NDArray[np.float64] | None) -> None:
        """One read from the source: ``u`` of shape (3,), or None when there was no sample."""
        self._now = float(t)
        if u is None or not np.all(np.isfinite(u)):
            self.missing += 1
            return
        if self._t and not t > self._t[-1]:
            return  # a read without a new sample (the source polled faster than it updates)
        u = np.asarray(u, dtype=np.float64)[:3]
        self._xyz.append(u.copy())
        self._t.append(float(t))
        self._coverage.add(u)

    @property
    def samples(self) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """``(xyz (n, 3), t (n,))``, the recording so far (t from 0 at the first sample)."""
        if not self._t:
            return np.zeros((0, 3)), np.zeros(0)
        t = np.asarray(self._t)
        return np.vstack(self._xyz), t - t[0]

    def status(self) -> CalibrationStatus:
        """Where the recording stands (call it a few times a second; it updates the settling)."""
        cov = tuple(float(c) for c in self._coverage.coverage(self.z_bins, self.gate))
        overall = float(np.mean(cov))
        reach = np.asarray(self._coverage.bins(self.z_bins, self.gate))
        now = self._now if self._now is not None else 0.0
        if self._mark is None or overall > self._mark[1] * (1.0 + self.growth):
            self._mark = (now, overall)
        settled_for = now - self._mark[0]
        pooled = reach.max(axis=0)
        unvisited = tuple(
            DIRECTIONS[k]
            for k in range(len(DIRECTIONS))
            if pooled[self._compass == k].max() < VISITED
        )
        z = self._coverage.z_range
        sides = []
        if z is None or z[1] < TWIST_VISITED:
            sides.append("+")
        if z is None or z[0] > -TWIST_VISITED:
            sides.append("-")
        seconds = self._t[-1] - self._t[0] if self._t else 0.0
        return CalibrationStatus(
            seconds=seconds,
            samples=len(self._t),
            missing=self.missing,
            coverage=cov,
            overall=overall,
            reach=reach,
            unvisited=unvisited,
            unvisited_sectors=tuple(row < VISITED for row in reach),
            twist_sides=tuple(sides),
            z_range=z,
            settled_for=settled_for,
            done=overall >= self.min_coverage and settled_for >= self.settle,
        )

    def lines(self, status: CalibrationStatus | None = None) -> list[str]:
        """The progress in words, one line each."""
        s = status or self.status()
        lines = [
            f"recorded {s.seconds:5.1f} s, {s.samples} samples"
            + (f" ({s.missing} reads without a sample)" if s.missing else ""),
            "coverage " + "  ".join(f"{c:4.0%}" for c in s.coverage) + f"   mean {s.overall:.0%}",
        ]
        if s.unvisited:
            lines.append("not reached yet: " + ", ".join(s.unvisited))
        else:
            lines.append("every direction reached")
        if s.twist_sides:
            lines.append("twist not yet: " + " and ".join(f"{d} side" for d in s.twist_sides))
        else:
            lines.append("twist reached both ways")
        if s.samples == 0:
            lines.append("waiting for the first sample")
        elif s.overall < self.min_coverage:
            lines.append("keep going: push out in every direction")
        elif s.settled_for >= 1.0:
            left = max(0.0, self.settle - s.settled_for)
            lines.append(f"reach no longer growing; finishing in {left:.0f} s")
        else:
            lines.append("reach still growing")
        return lines
