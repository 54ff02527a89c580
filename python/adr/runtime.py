"""The real-time runtime: `Remapper` runs a map between a joystick and a device, tick by tick.

Each tick: the guard checks the sample (dropouts, non-finite values, time faults, jumps faster
than the person can move), the map φ is applied (crossfading between context maps after a
`switch`), and with smoothing on (ADR_s) the command is blended with its recent moving average
as far as the raw signal's inflection frequency says it shakes. The per-sample work is in Rust.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
import numpy as np
from numpy.typing import ArrayLike, NDArray

from adr import _core
from adr.remap import RemapSet


@dataclass(frozen=True)
class RemapperState:
    """What happened on the last tick.

    Attributes:
        t: the tick's time (NaN before the first tick).
        raw: the sample as given (NaN where missing).
        mapped: φ of the sample (the crossfaded mix of context maps); NaN on a fault.
        smoothed: the moving average of mapped commands (ADR_s); equal to `mapped` for ADR.
        output: the command delivered.
        alpha: ADR_s blend weight of the moving average (0 for ADR).
        frequency: the raw signal's inflection frequency, Hz.
        fault: the guard did not trust the sample; fault_reason says why
            ("missing", "non_finite", "time_not_finite", "time_not_advancing", "too_fast").
        interlocked: output held at neutral until the stick is seen back at neutral.
        context: name of the active (target) context map.
        blend: progress of the crossfade to `context`, 0 to 1 (1 = done).
    """

    t: float
    raw: NDArray[np.float64]
    mapped: NDArray[np.float64]
    smoothed: NDArray[np.float64]
    output: NDArray[np.float64]
    alpha: float
    frequency: float
    fault: bool
    fault_reason: str | None
    interlocked: bool
    context: str
    blend: float


class Remapper:
    """ADR or ADR_s with a signal guard and named context maps.

    Args:
        remap: one RemapSet, or a mapping of context name to RemapSet (e.g. "home", "street").
        context: the starting context (default: the first).
        smoothing: False for ADR, True for ADR_s.
        k: ticks in the ADR_s moving average.
        f_lower, f_upper: inflection frequencies (Hz) where smoothing starts and is full.
        f_rate, window, turn_deg: the online inflection frequency (same definition as omission).
        guard: the signal guard and the start-up interlock (False turns both off).
        max_hold: seconds of fault after which the output is exactly neutral.
        decay: time constant (s) of the held output's decay during a fault.
        speed_margin: the guard allows up to the profile's speed bound times this.
    """

    __slots__ = ("_rt", "_names", "_maps")

    def __init__(
        self,
        remap: RemapSet | Mapping[str, RemapSet],
        *,
        context: str | None = None,
        smoothing: bool = False,
        k: int = 20,
        f_lower: float = 8.0,
        f_upper: float = 20.0,
        f_rate: float = 40.0,
        window: int = 20,
        turn_deg: float = 30.0,
        guard: bool = True,
        max_hold: float = 0.3,
        decay: float = 0.1,
        speed_margin: float = 1.5,
    ) -> None:
        if isinstance(remap, RemapSet):
            maps = {"default": remap}
        elif isinstance(remap, Mapping):
            maps = dict(remap)
        else:
            raise TypeError(
                f"remap must be a RemapSet or a mapping of context names to RemapSets, "
                f"got {type(remap).__name__}"
            )
        if not maps:
            raise ValueError("Remapper needs at least one map")
        for name, m in maps.items():
            if not isinstance(m, RemapSet):
                raise TypeError(f"context {name!r} is a {type(m).__name__}, not a RemapSet")
        names = list(maps)
        if context is None:
            context = names[0]
        active = self._index(names, context)
        first = next(iter(maps.values()))
        self._rt = _core.Runtime(
            [m.engine for m in maps.values()],
            names,
            [m.profile.speed_bound for m in maps.values()],
            active,
            smoothing=bool(smoothing),
            k=k,
            f_lower=f_lower,
            f_upper=f_upper,
            f_rate=f_rate,
            window=window,
            turn_deg=turn_deg,
            min_step=float(first.options["min_step"]),
            guard=bool(guard),
            max_hold=max_hold,
            decay=decay,
            speed_margin=speed_margin,
        )
        self._names = names
        self._maps = maps

    @staticmethod
    def _index(names: list[str], name: str) -> int:
        try:
            return names.index(name)
        except ValueError:
            raise KeyError(
                f"no context {name!r}; contexts are {', '.join(map(repr, names))}"
            ) from None

    def step(self, u: ArrayLike | None, t: float) -> NDArray[np.float64]:
        """One tick: the command for sample `u` (None or NaN when missing) at time `t` (s)."""
        return self._rt.step(u, t)

    def run(self, xyz: ArrayLike, t: ArrayLike) -> NDArray[np.float64]:
        """Replays a recording through the same code path as `step` (from the current state)."""
        x = np.ascontiguousarray(xyz, dtype=np.float64)
        tt = np.ascontiguousarray(t, dtype=np.float64)
        if x.ndim != 2 or tt.ndim != 1:
            raise ValueError(
                f"run takes xyz of shape (n, {self._rt.columns}) and t of shape (n,), "
                f"got {x.shape} and {tt.shape}"
            )
        return self._rt.run(x, tt)

    def switch(self, name: str, seconds: float = 0.5) -> None:
        """Crossfades to context `name` over `seconds` (0: at once), from the current mix."""
        self._rt.switch(self._index(self._names, name), float(seconds))

    def reset(self) -> None:
        """Back to the state after construction: interlocked, histories empty."""
        self._rt.reset()

    @property
    def state(self) -> RemapperState:
        """The last tick (a fresh read-only record)."""
        return RemapperState(**self._rt.state())

    @property
    def contexts(self) -> dict[str, RemapSet]:
        return dict(self._maps)

    @property
    def context(self) -> str:
        return self.state.context

    def __repr__(self) -> str:
        s = self.state
        return (
            f"Remapper(contexts={self._names}, active={s.context!r}, interlocked={s.interlocked})"
        )
