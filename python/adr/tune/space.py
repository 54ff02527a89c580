"""The options ``adr tune`` searches, and their encoding to the unit cube.

Each option is one coordinate of ``[0, 1]^d``. A number is mapped linearly or on a log scale
between its bounds; a choice is **rounded**: coordinate u picks choice ``floor(u k)`` of k, and
:func:`snap` moves u to that choice's centre, so every point the optimiser sees stands for
exactly one set of options (no one-hot columns: 13 coordinates, not 20, for a Gaussian process
fitted on a few dozen evaluations).

The ranges sit inside the options' own bounds (the engine refuses anything outside them; see
``adr.options`` and ``adr.Remapper``) and are narrowed to where a map stays usable:

========================  ===================  =====================================================
option                    range                engine's bound, and why this range
========================  ===================  =====================================================
max_gain                  1 .. 10 (log)        >= 1 or None; 10 stretches a reach of 1/10 of the gate
gamma                     0.5 .. 2 (log)       > 0; 1 is linear, 2 / 0.5 halve / double the gain
                                               at the middle of the reach
anti_deadzone             0 .. 0.3             [0, 1); above 0.3 the first step jumps a third of U
deadzone                  0 .. 0.15            [0, 1); the task's targets sit 0.375 from centre
blend                     0 .. 1               [0, 1], the whole range
lookup                    nearest, bilinear,   the engine's three
                          exact
reach                     hull, robust_hull,   :data:`adr.REACH_MODELS`
                          star
smoothing                 off, moving_average, False or one of :data:`adr.runtime.FILTERS`
                          one_euro, lowpass
smooth_window (s)         0.05 .. 1 (log)      (0, 10]; the moving average's length (20 ticks =
                                               1/3 s is the paper's)
cutoff (Hz)               0.5 .. 15 (log)      (0, 1000]; the low-pass cutoff, from below
                                               voluntary motion to above tremor (4-12 Hz)
min_cutoff (Hz)           0.1 .. 10 (log)      (0, 1000]; the 1€ filter's cutoff at rest
beta (Hz per unit/s)      0.01 .. 10 (log)     [0, 1000]; how fast its cutoff rises with speed
f_omit (Hz)               4 .. 40 (log)        >= 0; the inflection frequency is at most f_rate
                                               (40 Hz by default), so 40 omits nothing
========================  ===================  =====================================================

A filter's parameters only act when that filter is chosen; :func:`decode` leaves the others
out of the runtime options. :func:`defaults_point` is the engine's and the runtime's defaults
(no smoothing, as the ADR condition), which is always evaluated.
"""

from __future__ import annotations

import inspect
import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from adr.options import defaults as build_defaults
from adr.remap import REACH_MODELS
from adr.runtime import FILTERS, Remapper

__all__ = [
    "DIMS",
    "FILTER_PARAMS",
    "LOOKUPS",
    "SMOOTHING",
    "Candidate",
    "Dim",
    "decode",
    "defaults_point",
    "describe",
    "encode",
    "names",
    "snap",
]

#: The engine's lookups (``adr.build_map``'s ``lookup``).
LOOKUPS: tuple[str, ...] = ("nearest", "bilinear", "exact")
#: The smoothing choices: no smoothing, or one of the runtime's filters.
SMOOTHING: tuple[str, ...] = ("off", *FILTERS)
#: Which runtime options belong to which filter.
FILTER_PARAMS: dict[str, tuple[str, ...]] = {
    "moving_average": ("smooth_window",),
    "lowpass": ("cutoff",),
    "one_euro": ("min_cutoff", "beta"),
}


@dataclass(frozen=True)
class Dim:
    """One coordinate of the search space.

    Attributes:
        name: the option's name (a build option, a runtime option, or ``smoothing``).
        kind: ``"build"`` or ``"runtime"``: which options it goes into.
        low, high: the range of a number; ``log`` maps it on a log scale.
        choices: the choices of a categorical option (then low/high are unused).
    """

    name: str
    kind: str
    low: float = 0.0
    high: float = 1.0
    log: bool = False
    choices: tuple[str, ...] = ()

    def value(self, u: float) -> Any:
        """The option's value at coordinate u in [0, 1]."""
        u = min(max(float(u), 0.0), 1.0)
        if self.choices:
            return self.choices[min(int(u * len(self.choices)), len(self.choices) - 1)]
        if self.log:
            v = math.exp(math.log(self.low) + u * math.log(self.high / self.low))
        else:
            v = self.low + u * (self.high - self.low)
        # Six significant digits: the defaults come back exactly, and no option is finer.
        return float(f"{v:.6g}")

    def coordinate(self, value: Any) -> float:
        """The coordinate of a value (a choice's centre for a categorical option).

        Raises:
            ValueError: a choice that is not one, or a number outside the range.
        """
        if self.choices:
            if value not in self.choices:
                raise ValueError(f"{self.name} must be one of {self.choices}, got {value!r}")
            return (self.choices.index(value) + 0.5) / len(self.choices)
        v = float(value)
        if not (self.low - 1e-12 <= v <= self.high + 1e-12):
            raise ValueError(f"{self.name} must be in [{self.low}, {self.high}], got {v!r}")
        if self.log:
            u = math.log(v / self.low) / math.log(self.high / self.low)
        else:
            u = (v - self.low) / (self.high - self.low)
        return min(max(u, 0.0), 1.0)


#: The search space, in coordinate order (see the module docstring for the ranges).
DIMS: tuple[Dim, ...] = (
    Dim("max_gain", "build", 1.0, 10.0, log=True),
    Dim("gamma", "build", 0.5, 2.0, log=True),
    Dim("anti_deadzone", "build", 0.0, 0.3),
    Dim("deadzone", "build", 0.0, 0.15),
    Dim("blend", "build", 0.0, 1.0),
    Dim("lookup", "build", choices=LOOKUPS),
    Dim("reach", "build", choices=tuple(REACH_MODELS)),
    Dim("smoothing", "runtime", choices=SMOOTHING),
    Dim("smooth_window", "runtime", 0.05, 1.0, log=True),
    Dim("cutoff", "runtime", 0.5, 15.0, log=True),
    Dim("min_cutoff", "runtime", 0.1, 10.0, log=True),
    Dim("beta", "runtime", 0.01, 10.0, log=True),
    Dim("f_omit", "build", 4.0, 40.0, log=True),
)


def names() -> list[str]:
    """The options' names in coordinate order."""
    return [d.name for d in DIMS]


@dataclass(frozen=True)
class Candidate:
    """One point of the space as options.

    Attributes:
        map_options: keyword options of :func:`adr.build_map` (only the searched ones; the
            rest take the engine's defaults).
        runtime_options: keyword options of :class:`adr.Remapper` (``smoothing`` and the
            chosen filter's parameters).
    """

    map_options: dict[str, Any]
    runtime_options: dict[str, Any]

    def as_dict(self) -> dict[str, Any]:
        """``{"map_options": ..., "runtime_options": ...}`` as plain JSON data."""
        return {
            "map_options": dict(self.map_options),
            "runtime_options": dict(self.runtime_options),
        }

    def label(self) -> str:
        """A short one-line description (the options that differ from the defaults)."""
        base = decode(defaults_point())
        parts = [
            f"{k}={_short(v)}"
            for k, v in {**self.map_options, **self.runtime_options}.items()
            if {**base.map_options, **base.runtime_options}.get(k) != v
        ]
        return ", ".join(parts) or "the defaults"


def _short(v: Any) -> str:
    if isinstance(v, float):
        return f"{v:.3g}"
    return str(v)


def _runtime_defaults() -> dict[str, Any]:
    """The Remapper's own defaults of the searched runtime options."""
    sig = inspect.signature(Remapper.__init__).parameters
    return {n: sig[n].default for ps in FILTER_PARAMS.values() for n in ps}


def snap(u: ArrayLike) -> NDArray[np.float64]:
    """Points (d,) or (n, d) with every categorical coordinate moved to its choice's centre
    (and everything clipped to [0, 1])."""
    x = np.clip(np.array(u, dtype=np.float64), 0.0, 1.0)
    flat = x.reshape(-1, len(DIMS))
    for j, d in enumerate(DIMS):
        if d.choices:
            k = len(d.choices)
            flat[:, j] = (np.minimum(np.floor(flat[:, j] * k), k - 1) + 0.5) / k
    return flat.reshape(x.shape)


def decode(u: ArrayLike) -> Candidate:
    """The options at point ``u`` (d,) of the unit cube.

    Raises:
        ValueError: ``u`` has the wrong length or is not finite.
    """
    x = np.asarray(u, dtype=np.float64)
    if x.shape != (len(DIMS),) or not np.all(np.isfinite(x)):
        raise ValueError(f"a point of the space has {len(DIMS)} finite coordinates, got {x!r}")
    values = {d.name: d.value(v) for d, v in zip(DIMS, x)}
    map_options = {d.name: values[d.name] for d in DIMS if d.kind == "build"}
    smoothing = values["smoothing"]
    runtime: dict[str, Any] = {"smoothing": False if smoothing == "off" else smoothing}
    for name in FILTER_PARAMS.get(smoothing, ()):
        runtime[name] = values[name]
    return Candidate(map_options, runtime)


def encode(candidate: Candidate | Mapping[str, Any]) -> NDArray[np.float64]:
    """The point of a candidate (or of ``{"map_options": ..., "runtime_options": ...}``); an
    option it does not set takes its default (the engine's, or the Remapper's).

    Raises:
        ValueError: an unknown option, or a value outside the space.
    """
    if isinstance(candidate, Candidate):
        given = {**candidate.map_options, **candidate.runtime_options}
    else:
        unknown = set(candidate) - {"map_options", "runtime_options"}
        if unknown:
            raise ValueError(f"a candidate has map_options and runtime_options, not {unknown}")
        given = {**candidate.get("map_options", {}), **candidate.get("runtime_options", {})}
    searched = set(names())
    extra = sorted(set(given) - searched)
    if extra:
        raise ValueError(f"options not in the search space: {', '.join(extra)}")
    smoothing = given.get("smoothing", False)
    if smoothing is True:
        smoothing = "moving_average"
    given["smoothing"] = "off" if smoothing is False else smoothing
    full = {**_all_defaults(), **given}
    return np.array([d.coordinate(full[d.name]) for d in DIMS])


def _all_defaults() -> dict[str, Any]:
    engine = build_defaults()
    out: dict[str, Any] = {d.name: engine[d.name] for d in DIMS if d.kind == "build"}
    out.update(_runtime_defaults(), smoothing="off")
    return out


def defaults_point() -> NDArray[np.float64]:
    """The point of the engine's build defaults with no smoothing (the ADR condition)."""
    return encode({})


def describe(points: Sequence[ArrayLike]) -> list[dict[str, Any]]:
    """Each point's options as one flat dict (for tables)."""
    return [{d.name: d.value(v) for d, v in zip(DIMS, np.asarray(p))} for p in points]
