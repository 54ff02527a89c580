"""The real-time runtime: `Remapper` runs a map between a joystick and a device, tick by tick.

Each tick: the guard checks the sample (dropouts, non-finite values, time faults, jumps faster
than the person can move other than back to neutral), the map φ is applied (crossfading between
context maps after a `switch`), and with smoothing on the command is blended with a filtered
copy of itself: the paper's moving average (ADR_s), the 1€ filter or a Butterworth low-pass,
by the weight α (for ADR_s, as far as the raw signal's inflection frequency says it shakes).
Every time constant is in seconds. The per-sample work is in Rust.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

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
        smoothed: the filtered command (ADR_s: the moving average); equal to `mapped` for ADR.
        output: the command delivered: (1 - alpha) mapped + alpha smoothed.
        alpha: weight of the filtered command (0 for ADR).
        frequency: the raw signal's inflection frequency, Hz (by the active context's options).
        fault: the guard did not trust the sample; fault_reason says why
            ("missing", "non_finite", "time_not_finite", "time_not_advancing", "too_fast").
        interlocked: output held at neutral until the stick is seen back at neutral.
        context: name of the active (target) context map.
        crossfade: progress of the crossfade to `context`, 0 to 1 (1 = done).

    The arrays are read-only.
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
    crossfade: float


#: The filters `smoothing` can name; True means the paper's moving average.
FILTERS = ("moving_average", "one_euro", "lowpass")

#: Options that are numbers (a boolean passed for one is refused, not taken as 0 or 1).
_NUMBER_OPTIONS = (
    "smooth_window",
    "f_lower",
    "f_upper",
    "cutoff",
    "min_cutoff",
    "beta",
    "d_cutoff",
    "f_rate",
    "window",
    "turn_deg",
    "min_step",
    "max_hold",
    "decay",
    "speed_margin",
)

#: The per-context options of the online inflection frequency, taken from each map's build
#: options unless the Remapper is given one for all.
_INFLECTION_OPTIONS = ("f_rate", "window", "turn_deg", "min_step")


def _is_bool(v: object) -> bool:
    return isinstance(v, (bool, np.bool_))


@dataclass(frozen=True)
class Saturation:
    """How often the stick sits at the edge of the active map's reach, per 45° sector
    (counter-clockwise from +x: right, upper right, forward, ...), over the last few minutes.

    Attributes:
        active: decayed seconds the stick moved in each sector (time constant 120 s).
        edge: share of that time at the edge of the recorded reach (s ≥ 0.95).
        beyond: share of that time clearly beyond it (s ≥ 1.1), which the recording the map was
            built from never shows.
        drifted: sectors with at least 10 s of activity and a fifth of it beyond the reach.
    """

    active: tuple[float, ...]
    edge: tuple[float, ...]
    beyond: tuple[float, ...]
    drifted: tuple[int, ...]

    @property
    def hint(self) -> str | None:
        """A suggestion to record again when the reach has drifted, else None."""
        if not self.drifted:
            return None
        from adr.directions import TOWARD

        where = ", ".join(TOWARD[k] for k in self.drifted)
        worst = max(self.beyond[k] for k in self.drifted)
        return f"reach {where} grew (past the recorded reach {worst:.0%} of the time): record again"


class Remapper:
    """ADR or ADR_s (or another filter) with a signal guard and named context maps.

    Args:
        remap: one RemapSet, or a mapping of context name to RemapSet (e.g. "home", "street").
        context: the starting context (default: the first).
        smoothing: False for ADR; True or "moving_average" for ADR_s (the paper's moving
            average); "one_euro" for the 1€ filter; "lowpass" for a 2nd-order Butterworth.
        smooth_window: seconds. The moving average's length (default 1/3 s: the paper's 20
            ticks at 60 Hz), and for every filter how long the mapped command must have been
            exactly neutral for the output to be exactly neutral.
        alpha: the weight of the filtered command. "inflection" is the paper's ramp on the raw
            signal's inflection frequency (0 below f_lower, 1 from f_upper, in Hz); a number in
            [0, 1] is a fixed weight. Default: "inflection" for moving_average and lowpass, 1
            for one_euro (which adapts by speed itself).
        f_lower, f_upper: the inflection frequencies (Hz) where the ramp starts and is full.
        cutoff: the low-pass cutoff, Hz.
        min_cutoff, beta, d_cutoff: the 1€ filter's cutoff at rest (Hz), its rise with speed
            (Hz per unit/s) and the cutoff of its velocity estimate (Hz).
        f_rate, window, turn_deg, min_step: the online inflection frequency (same definition as
            omission). None: each context uses the options its map was built with.
        guard: the signal guard and the start-up interlock (False turns both off; missing or
            non-finite samples then give exactly neutral).
        max_hold: seconds of fault after which the output is exactly neutral.
        decay: time constant (s) of the held output's decay during a fault.
        speed_margin: the guard allows up to each context's profile speed bound times this.

    There is no tick count anywhere: the old `k` (ticks in the moving average) is gone; a window
    of k ticks at R Hz is smooth_window = k / R.
    """

    __slots__ = ("_rt", "_names", "_maps", "_smoothing")

    def __init__(
        self,
        remap: RemapSet | Mapping[str, RemapSet],
        *,
        context: str | None = None,
        smoothing: bool | str = False,
        smooth_window: float = 1.0 / 3.0,
        alpha: float | str | None = None,
        f_lower: float = 8.0,
        f_upper: float = 20.0,
        cutoff: float = 2.5,
        min_cutoff: float = 1.0,
        beta: float = 1.0,
        d_cutoff: float = 1.0,
        f_rate: float | None = None,
        window: int | None = None,
        turn_deg: float | None = None,
        min_step: float | None = None,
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
        given = dict(locals())
        for key in _NUMBER_OPTIONS:
            if _is_bool(given[key]):
                raise ValueError(f"{key} must be a number, not a boolean ({given[key]!r})")
        names = list(maps)
        if context is None:
            context = names[0]
        active = self._index(names, context)
        filt = self._filter(smoothing)
        overrides = {k: given[k] for k in _INFLECTION_OPTIONS if given[k] is not None}
        inflection = [
            tuple({**{k: m.options[k] for k in _INFLECTION_OPTIONS}, **overrides}.values())
            for m in maps.values()
        ]
        self._rt = _core.Runtime(
            [m.engine for m in maps.values()],
            names,
            [m.profile.speed_bound for m in maps.values()],
            inflection,
            active,
            smoothing=filt,
            smooth_window=smooth_window,
            alpha=self._alpha(alpha, filt or "moving_average"),
            f_lower=f_lower,
            f_upper=f_upper,
            cutoff=cutoff,
            min_cutoff=min_cutoff,
            beta=beta,
            d_cutoff=d_cutoff,
            guard=bool(guard),
            max_hold=max_hold,
            decay=decay,
            speed_margin=speed_margin,
        )
        self._names = names
        self._maps = maps
        self._smoothing = filt is not None

    @property
    def smoothing(self) -> bool:
        """Whether this runtime smooths (ADR_s) or not (ADR)."""
        return self._smoothing

    @staticmethod
    def _filter(smoothing: object) -> str | None:
        """The filter's name, or None for ADR."""
        if smoothing is None or smoothing is False:
            return None
        if smoothing is True:
            return "moving_average"
        if isinstance(smoothing, str) and smoothing in FILTERS:
            return smoothing
        raise ValueError(
            f"smoothing must be False, True or one of {', '.join(map(repr, FILTERS))}; "
            f"got {smoothing!r}"
        )

    @staticmethod
    def _alpha(alpha: object, filt: str) -> float | None:
        """A fixed weight, or None for the inflection-frequency ramp."""
        if alpha is None:
            return 1.0 if filt == "one_euro" else None
        if alpha == "inflection":
            return None
        if _is_bool(alpha) or not isinstance(alpha, (int, float, np.floating, np.integer)):
            raise ValueError(f'alpha must be "inflection" or a number in [0, 1], got {alpha!r}')
        return float(alpha)

    @staticmethod
    def _index(names: list[str], name: str) -> int:
        try:
            return names.index(name)
        except ValueError:
            raise KeyError(
                f"no context {name!r}; contexts are {', '.join(map(repr, names))}"
            ) from None

    def step(self, u: ArrayLike | None, t: float) -> NDArray[np.float64]:
        """One tick: the command for sample `u` (None or NaN when missing) at time `t` (s).

        Never raises for a bad reading: a value or a time too large for a float (10**400) is
        taken as infinite, which the guard treats as a fault like NaN (a broken clock gives a
        `time_not_finite` fault). Only a `u` or `t` that is not numbers at all is a TypeError.
        """
        return self._rt.step(u, t)

    def run(self, xyz: ArrayLike, t: ArrayLike) -> NDArray[np.float64]:
        """Replays a recording from the current state: exactly the outputs, and the state left
        behind, of calling `step` on each sample in turn (long recordings use a second core)."""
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
        """The last tick (a fresh read-only record with read-only arrays)."""
        d: dict[str, Any] = self._rt.state()
        for v in d.values():
            if isinstance(v, np.ndarray):
                v.setflags(write=False)
        return RemapperState(**d)

    @property
    def saturation(self) -> Saturation:
        """The rebuild hint's running statistic (it never changes the output or the map)."""
        d = self._rt.saturation()
        return Saturation(
            tuple(d["active"]), tuple(d["edge"]), tuple(d["beyond"]), tuple(d["drifted"])
        )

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
