"""Involuntary motion of a simulated participant: narrow-band tremor and spasm bursts.

Both are stochastic processes advanced one tick at a time from their own random stream, which
draws the same numbers every tick whatever happens, so the tremor a participant has in one
condition does not depend on what the map did in another.

**Tremor** is a narrow-band oscillation, not a pure sinusoid: a carrier at a centre frequency
whose instantaneous frequency wanders (an Ornstein–Uhlenbeck process, ``jitter_hz`` standard
deviation, ``jitter_time`` correlation time) and whose amplitude is modulated (the log amplitude
an Ornstein–Uhlenbeck process, ``modulation`` standard deviation, ``modulation_time`` correlation
time, normalised so the mean amplitude is the one set). A tremor whose frequency and amplitude
fluctuate shows a carrier with sidebands in its spectrum (Gresty & Buckwell 1990). x, y and twist
share the oscillator (one tremor of the hand) with fixed phase offsets drawn once.

**Sway** is the hand's slow postural drift while it holds the stick.

**Spasms** are rare bursts (a Poisson process of onsets) of large random jerks. They are not
limited by the voluntary reach: the stick goes where the spasm throws it, up to the gate, so the
baseline holds real outliers for omission to remove.
"""

from __future__ import annotations

import math

import numpy as np

__all__ = ["NarrowBandTremor", "Spasms", "Sway"]

# Random numbers come in blocks (one generator call per block, not per tick).
_BLOCK = 1024


class _Stream:
    """Rows of ``width`` standard normals and ``width`` uniforms, one row per tick."""

    def __init__(self, rng: np.random.Generator, width: int) -> None:
        self._rng = rng
        self._width = width
        self._i = _BLOCK
        self._normals: list[list[float]] = []
        self._uniforms: list[list[float]] = []

    def row(self) -> tuple[list[float], list[float]]:
        if self._i == _BLOCK:
            self._normals = self._rng.standard_normal((_BLOCK, self._width)).tolist()
            self._uniforms = self._rng.random((_BLOCK, self._width)).tolist()
            self._i = 0
        i = self._i
        self._i += 1
        return self._normals[i], self._uniforms[i]


class NarrowBandTremor:
    """A tremor with a wandering frequency and a modulated amplitude.

    Args:
        rng: its own random stream.
        hz: centre frequency (Hz).
        jitter_hz: standard deviation of the instantaneous frequency around ``hz`` (Hz).
        jitter_time: correlation time of the frequency wander (s).
        amplitude: mean x–y amplitude (stick units); ``twist`` the same on twist.
        modulation: standard deviation of the log amplitude (0 = constant amplitude).
        modulation_time: correlation time of the amplitude modulation (s).
    """

    def __init__(
        self,
        rng: np.random.Generator,
        *,
        hz: float,
        jitter_hz: float,
        jitter_time: float,
        amplitude: float,
        twist: float,
        modulation: float,
        modulation_time: float,
    ) -> None:
        self.hz = hz
        self.jitter_hz = jitter_hz
        self.jitter_time = jitter_time
        self.amplitude = amplitude
        self.twist = twist
        self.modulation = modulation
        self.modulation_time = modulation_time
        self.active = hz > 0.0 and (amplitude > 0.0 or twist > 0.0)
        self._stream = _Stream(rng, 2)
        phases = rng.uniform(0.0, 2.0 * math.pi, size=4).tolist()
        self._phase = phases[0]
        self._offset = phases[1:]  # x, y, twist relative to the carrier
        # Start both processes in their stationary distribution.
        start = rng.standard_normal(2).tolist()
        self._df = jitter_hz * start[0]
        self._m = modulation * start[1]
        # E[exp(m)] = exp(s^2 / 2): divide it out so the mean amplitude is the one set.
        self._norm = math.exp(-0.5 * modulation * modulation)

    def step(self, dt: float, level: float) -> tuple[float, float, float]:
        """Advance by ``dt`` seconds; the displacement at ``level`` (1 = full, action tremor)."""
        normals, _ = self._stream.row()
        if not self.active or dt <= 0.0:
            return 0.0, 0.0, 0.0
        self._df = _ou(self._df, self.jitter_hz, self.jitter_time, dt, normals[0])
        self._m = _ou(self._m, self.modulation, self.modulation_time, dt, normals[1])
        self._phase = (self._phase + 2.0 * math.pi * max(self.hz + self._df, 0.0) * dt) % (
            2.0 * math.pi
        )
        a = level * math.exp(self._m) * self._norm
        ph, (ox, oy, oz) = self._phase, self._offset
        return (
            a * self.amplitude * math.sin(ph + ox),
            a * self.amplitude * math.sin(ph + oy),
            a * self.twist * math.sin(ph + oz),
        )

    @property
    def frequency(self) -> float:
        """The instantaneous frequency (Hz)."""
        return max(self.hz + self._df, 0.0)


class Sway:
    """The hand's slow postural drift: an Ornstein–Uhlenbeck process on each axis.

    Args:
        rng: its own random stream.
        sd: stationary standard deviation (stick units); 0 = none.
        time: correlation time (s).
    """

    def __init__(self, rng: np.random.Generator, *, sd: float, time: float) -> None:
        self.sd = sd
        self.time = time
        self._stream = _Stream(rng, 3)
        self._x = [0.0, 0.0, 0.0]

    def step(self, dt: float, level: float) -> tuple[float, float, float]:
        """Advance by ``dt`` s; the drift scaled by ``level`` (0 at rest: the hand is off)."""
        normals, _ = self._stream.row()
        if self.sd <= 0.0 or dt <= 0.0:
            return 0.0, 0.0, 0.0
        x = self._x
        for i in (0, 1, 2):
            x[i] = _ou(x[i], self.sd, self.time, dt, normals[i])
        return level * x[0], level * x[1], level * x[2]


def _ou(x: float, sd: float, tau: float, dt: float, n: float) -> float:
    """One exact step of a zero-mean Ornstein–Uhlenbeck process with stationary sd ``sd``."""
    if sd <= 0.0:
        return 0.0
    k = math.exp(-dt / tau)
    return x * k + sd * math.sqrt(1.0 - k * k) * n


class Spasms:
    """Bursts of large random jerks, with onsets a Poisson process.

    Args:
        rng: its own random stream.
        rate: mean onsets per second (0 = none).
        duration: mean burst length (s); each burst lasts 0.5–1.5 times it.
        amplitude: size of the jerks (stick units); each is 0.5–1 times it.
        jerk_hz: how often a burst throws the stick to a new offset.
    """

    def __init__(
        self,
        rng: np.random.Generator,
        *,
        rate: float,
        duration: float,
        amplitude: float,
        jerk_hz: float,
    ) -> None:
        self.rate = rate
        self.duration = duration
        self.amplitude = amplitude
        self.jerk_hz = jerk_hz
        self._stream = _Stream(rng, 3)
        self._left = 0.0
        self._next_jerk = 0.0
        self.offset = (0.0, 0.0, 0.0)
        #: Seconds since the last burst ended (inf before the first).
        self.since = math.inf

    @property
    def active(self) -> bool:
        """Whether a burst is going on."""
        return self._left > 0.0

    def step(self, dt: float) -> tuple[float, float, float]:
        """Advance by ``dt`` seconds and return the spasm's offset of the stick."""
        normals, uniforms = self._stream.row()
        if self._left > 0.0:
            self._left -= dt
            self._next_jerk -= dt
            if self._left <= 0.0:
                self.offset = (0.0, 0.0, 0.0)
                self.since = 0.0
                return self.offset
        elif self.rate > 0.0 and uniforms[0] < -math.expm1(-self.rate * dt):
            self._left = self.duration * (0.5 + uniforms[1])
            self._next_jerk = 0.0
        else:
            self.since += dt
            return self.offset
        if self._next_jerk <= 0.0:
            self._next_jerk = 1.0 / self.jerk_hz
            dx, dy, dz = normals
            size = (
                self.amplitude
                * (0.5 + 0.5 * uniforms[2])
                / max(math.sqrt(dx * dx + dy * dy + dz * dz), 1e-12)
            )
            self.offset = (dx * size, dy * size, dz * size)
        return self.offset
