"""Type stubs for the compiled engine `adr._core` (see rust/bindings.rs)."""

from typing import Any, final

import numpy as np
from numpy.typing import NDArray

__all__ = [
    "MapEngine",
    "PolarCoverage",
    "Runtime",
    "bias_profile",
    "build_map",
    "default_options",
    "gate_radius",
    "hull_reach",
    "inflection_frequency",
    "parse_csv_rows",
]

def default_options() -> dict[str, Any]:
    """The defaults of every build option."""

def gate_radius(angles: NDArray[np.float64], gate: str) -> NDArray[np.float64]:
    """R_U along each direction angle (radians) for the gate "square" or "circle"."""

def parse_csv_rows(data: bytes, start: int, fields: int) -> NDArray[np.float64] | None:
    """(n, fields) floats from CSV data lines (the bytes from ``start``), or None when any
    line is not exactly that."""

def bias_profile(
    xyz: NDArray[np.float64], t: NDArray[np.float64] | None, options: dict[str, Any]
) -> dict[str, Any]:
    """Validates a recording and computes its bias profile."""

def build_map(
    xyz: NDArray[np.float64], t: NDArray[np.float64] | None, options: dict[str, Any]
) -> tuple[MapEngine, dict[str, Any]]:
    """Builds a map: (engine, profile dict)."""

def hull_reach(hull: NDArray[np.float64], gate: str) -> NDArray[np.float64]:
    """The reach ratio R_H/R_U of a hull (k, 2) at 360 angles, as in a profile's `reach`."""

def inflection_frequency(
    xyz: NDArray[np.float64], t: NDArray[np.float64] | None, options: dict[str, Any]
) -> NDArray[np.float64]:
    """The inflection frequency (Hz) of every sample, as omission computes it."""

@final
class PolarCoverage:
    """The live polar coverage of a recording being made."""

    def __new__(cls) -> PolarCoverage: ...
    def add(self, u: NDArray[np.float64]) -> None: ...
    @property
    def samples(self) -> int: ...
    @property
    def sectors(self) -> int: ...
    @property
    def z_range(self) -> tuple[float, float] | None: ...
    def bins(self, z_bins: int, gate: str) -> NDArray[np.float64]: ...
    def coverage(self, z_bins: int, gate: str) -> list[float]: ...

@final
class MapEngine:
    """A built map, immutable."""

    @staticmethod
    def from_parts(
        bin_hulls: list[NDArray[np.float64]],
        z_reach: tuple[float, float],
        two_axis: bool,
        options: dict[str, Any],
    ) -> MapEngine: ...
    @property
    def columns(self) -> int: ...
    @property
    def two_axis(self) -> bool: ...
    @property
    def options(self) -> dict[str, Any]: ...
    def table(self) -> NDArray[np.float64]: ...
    @property
    def bin_hulls(self) -> list[NDArray[np.float64]]: ...
    @property
    def z_reach(self) -> tuple[float, float]: ...
    @property
    def twist_limits(self) -> tuple[float, float]: ...
    @property
    def bin_edges(self) -> list[float]: ...
    def bin_index(self, z: float) -> int: ...
    def apply(self, u: NDArray[np.float64]) -> NDArray[np.float64]: ...

@final
class Runtime:
    """The per-tick runtime: guard, map with context crossfade, smoothing."""

    def __new__(
        cls,
        maps: list[MapEngine],
        names: list[str],
        speed_bounds: list[float],
        inflection: list[tuple[float, int, float, float]],
        active: int,
        *,
        smoothing: str | None,
        smooth_window: float,
        alpha: float | None,
        f_lower: float,
        f_upper: float,
        cutoff: float,
        min_cutoff: float,
        beta: float,
        d_cutoff: float,
        guard: bool,
        max_hold: float,
        decay: float,
        speed_margin: float,
    ) -> Runtime: ...
    def step(self, u: Any, t: Any) -> NDArray[np.float64]: ...
    def run(self, xyz: NDArray[np.float64], t: NDArray[np.float64]) -> NDArray[np.float64]: ...
    def switch(self, index: int, seconds: float) -> None: ...
    def reset(self) -> None: ...
    def state(self) -> dict[str, Any]: ...
    def saturation(self) -> dict[str, Any]: ...
    @property
    def names(self) -> list[str]: ...
    @property
    def columns(self) -> int: ...
