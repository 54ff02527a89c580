"""A simulated participant: a person model that plays the task through the joystick interface.

The model has two halves.

- **The body** (:class:`ReachRegion`): where the stick can physically be put. The x–y reach is a
  radius per direction, ``r(θ) = r0 + Σ_k (a_k cos kθ + b_k sin kθ)``, optionally cut by a
  notch (a Gaussian dip, which makes the region non-convex), shrinking as the twist nears its
  limit, and never beyond the stick's gate. The twist is limited to ``[-Z-, Z+]``.
- **The controller** (:class:`SimulatedParticipant`): a visual-feedback loop. It sees only the
  displayed dot and the target, as they were ``delay`` seconds ago, and moves the stick with a
  velocity proportional to the displayed error, capped by a speed limit. It keeps a running
  estimate of how far the dot moves per unit of its own stick movement (as people adapt to a
  new mouse speed) and divides by it, so it copes with any monotone map without knowing it.
  On top come motor noise that grows with speed, tremor (a sinusoid) and rare spasm bursts.
  Without a target it lets go, and the stick's spring brings it back to neutral.

Everything random is drawn from one ``numpy.random.Generator`` seeded at construction, in the
same order every tick, so the same seed and the same observations give the same samples.

The task drives it through the input interface of :mod:`adr.input` plus one hook: every tick it
calls ``observe(t, target, shown)`` and then ``read()``. ``shown`` is the command currently on
screen, which the task computed from the previous ``read()``.
"""

from __future__ import annotations

import math
from collections import deque
from dataclasses import dataclass, field, fields, replace
from typing import Any, NamedTuple

import numpy as np
from numpy.typing import ArrayLike, NDArray

from adr.input import _ContextSource

__all__ = ["ParticipantParams", "ParticipantState", "ReachRegion", "SimulatedParticipant"]

GATES = ("square", "circle")

# Gain estimates outside this range mean the estimate is confused (e.g. the runtime's guard held
# the dot while the stick moved), not that the map has such a gain.
_GAIN_RANGE = (0.25, 6.0)
# Span (s) over which dot motion is compared with stick motion to learn the display gain.
_GAIN_SPAN = 0.5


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

    def limit(self, c: float, s: float, z: float) -> float:
        """The furthest x–y deflection along the unit direction ``(c, s)`` at twist ``z``."""
        r = self._fourier(c, s)
        if self.notch_width_deg > 0.0 and self.notch_depth > 0.0:
            nc, ns = self._notch  # type: ignore[attr-defined]
            off = math.atan2(s * nc - c * ns, c * nc + s * ns)
            r *= 1.0 - self.notch_depth * math.exp(
                -0.5 * (off / math.radians(self.notch_width_deg)) ** 2
            )
        side = self.twist_plus if z >= 0.0 else self.twist_minus
        if side > 0.0 and self.twist_shrink > 0.0:
            frac = min(abs(z) / side, 1.0)
            r *= 1.0 - self.twist_shrink * frac * frac
        gate = 1.0 if self.gate == "circle" else 1.0 / max(abs(c), abs(s))
        return min(r, gate)

    def project_point(self, x: float, y: float, z: float) -> tuple[float, float, float]:
        """The nearest reachable stick position along the ray through ``(x, y, z)``.

        Twist is clipped to ``[-Z-, Z+]`` first, then x–y is pulled in radially to the reach at
        that twist. The region is star-shaped about neutral, so the result is inside it.
        """
        z = min(max(z, -self.twist_minus), self.twist_plus)
        rho = math.hypot(x, y)
        if rho > 0.0:
            lim = self.limit(x / rho, y / rho, z)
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


@dataclass(frozen=True)
class ParticipantParams:
    """Everything that makes one simulated person.

    Attributes:
        name: a label (the preset's name, or your own).
        reach: the body's limits (:class:`ReachRegion`).
        gain: x–y feedback gain (1/s): stick speed per unit of displayed error, after dividing by
            the learned display gain. ``twist_gain`` the same for twist.
        delay: visual reaction delay (s): the controller acts on what it saw this long ago.
        aim: how close to the target is close enough (display units, x–y and twist alike): the
            controller corrects only the error beyond it, so it holds still on the target
            instead of chasing its own delayed corrections (people aim at a target, not its
            exact centre).
        max_speed: x–y stick speed limit (units/s); ``max_twist_speed`` for twist.
        adaptation: time constant (s) of the learned display gain; None keeps it at 1 (a
            participant who does not adapt to a map's gain).
        motor_noise: velocity noise, as a fraction of the commanded speed (signal-dependent).
        noise_floor: velocity noise present at any speed (units/s, per axis).
        tremor_hz, tremor_amplitude: tremor frequency (Hz) and x–y amplitude (units);
            ``tremor_twist`` its amplitude on twist. 0 = none.
        rest_tremor: fraction of the tremor left while at rest (no target): action tremor is
            larger than rest tremor.
        spasm_rate: mean spasm bursts per second (0 = none); ``spasm_duration`` their mean length
            (s); ``spasm_amplitude`` the size of the random jerks (units); ``spasm_jerk_hz`` how
            often a burst jerks the stick to a new offset.
        release_time: time constant (s) of the stick's spring bringing it back to neutral once
            the participant lets go.
        rate: tick rate (Hz) assumed when ``read()`` is called without ``observe()``.
    """

    name: str = "custom"
    reach: ReachRegion = field(default_factory=ReachRegion)
    gain: float = 4.0
    twist_gain: float = 4.0
    delay: float = 0.15
    aim: float = 0.03
    max_speed: float = 1.6
    max_twist_speed: float = 1.6
    adaptation: float | None = 0.5
    motor_noise: float = 0.15
    noise_floor: float = 0.02
    tremor_hz: float = 0.0
    tremor_amplitude: float = 0.0
    tremor_twist: float = 0.0
    rest_tremor: float = 0.2
    spasm_rate: float = 0.0
    spasm_duration: float = 0.3
    spasm_amplitude: float = 0.5
    spasm_jerk_hz: float = 12.0
    release_time: float = 0.08
    rate: float = 60.0

    def __post_init__(self) -> None:
        positive = (
            "gain",
            "twist_gain",
            "max_speed",
            "max_twist_speed",
            "spasm_duration",
            "spasm_jerk_hz",
            "release_time",
            "rate",
        )
        for name in positive:
            if not getattr(self, name) > 0.0:
                raise ValueError(f"{name} must be > 0, got {getattr(self, name)}")
        nonneg = (
            "delay",
            "aim",
            "motor_noise",
            "noise_floor",
            "tremor_hz",
            "tremor_amplitude",
            "tremor_twist",
            "rest_tremor",
            "spasm_rate",
            "spasm_amplitude",
        )
        for name in nonneg:
            if not getattr(self, name) >= 0.0:
                raise ValueError(f"{name} must be >= 0, got {getattr(self, name)}")
        if self.adaptation is not None and not self.adaptation > 0.0:
            raise ValueError(f"adaptation must be > 0 seconds or None, got {self.adaptation}")
        if not isinstance(self.reach, ReachRegion):
            raise ValueError(f"reach must be a ReachRegion, got {type(self.reach).__name__}")

    def with_overrides(self, **overrides: Any) -> ParticipantParams:
        """A copy with some fields changed; :class:`ReachRegion` fields may be given directly.

        Raises:
            ValueError: a name that is neither a participant nor a reach parameter.
        """
        own = {f.name for f in fields(self)}
        body = {f.name for f in fields(ReachRegion)}
        unknown = sorted(set(overrides) - own - body)
        if unknown:
            raise ValueError(
                f"unknown participant parameter(s) {', '.join(unknown)}; "
                f"known: {', '.join(sorted(own | body))}"
            )
        reach_changes = {k: v for k, v in overrides.items() if k in body and k not in own}
        mine = {k: v for k, v in overrides.items() if k in own}
        reach = mine.pop("reach", self.reach)
        if reach_changes:
            reach = replace(reach, **reach_changes)
        return replace(self, reach=reach, **mine)


class ParticipantState(NamedTuple):
    """What the participant is doing, for inspection (a snapshot)."""

    t: float | None
    stick: NDArray[np.float64]
    intended: NDArray[np.float64]
    display_gain: tuple[float, float]
    engaged: bool
    in_spasm: bool


class _Seen(NamedTuple):
    t: float
    target: tuple[float, float, float] | None
    shown: tuple[float, float, float]
    stick: tuple[float, float, float]  # the stick sample the shown command was made from


# Random numbers are drawn in blocks (one generator call per block, not per tick); each tick
# takes one row, used or not, so the stream never shifts with what happens.
_BLOCK = 1024
_NORMALS = 6  # motor noise x, y, z; spasm direction x, y, z
_UNIFORMS = 3  # spasm onset, duration, size


class SimulatedParticipant(_ContextSource):
    """A person model that is also an :class:`adr.input.InputSource`.

    Args:
        params: who it is (see :class:`ParticipantParams` and :mod:`adr.sim.presets`).
        seed: seeds every random draw (noise, tremor phase, spasms).

    Each tick, ``observe(t, target, shown)`` tells it what is on screen and ``read()`` returns
    ``(t, u)``: ``t`` the time of the latest observation (or the previous ``t`` plus
    ``1 / params.rate`` when nothing was observed since the last read) and ``u`` the stick,
    shape (3,), always within :attr:`ParticipantParams.reach`. Observing the same ``t`` again
    replaces that view and ``read()`` returns the same sample. A ``t`` earlier than the last one
    is a new clock (the task starts each phase's clock at 0): the person carries on from where
    they were, one tick later.
    """

    def __init__(self, params: ParticipantParams, seed: int = 0) -> None:
        if not isinstance(params, ParticipantParams):
            raise ValueError(f"params must be ParticipantParams, got {type(params).__name__}")
        self._params = params
        self._seed = int(seed)
        self.reset()

    @property
    def params(self) -> ParticipantParams:
        return self._params

    @property
    def seed(self) -> int:
        return self._seed

    def reset(self) -> None:
        """Back to the start: stick at neutral, nothing seen, the random stream re-seeded."""
        self._rng = np.random.default_rng(self._seed)
        self._tremor_phase = tuple(self._rng.uniform(0.0, 2.0 * math.pi, size=3).tolist())
        self._normals: list[list[float]] = []
        self._uniforms: list[list[float]] = []
        self._draw = _BLOCK
        # Internal time runs on across clock restarts: caller's t + _offset.
        self._t: float | None = None
        self._offset = 0.0
        self._pending_t: float | None = None
        self._caller_t = 0.0  # the caller's clock, returned as is (no round trip via _offset)
        self._pending_caller_t = 0.0
        self._closed = False
        self._intended = (0.0, 0.0, 0.0)
        self._stick = (0.0, 0.0, 0.0)
        self._seen: deque[_Seen] = deque()
        self._past: deque[_Seen] = deque()  # views already acted on, for learning the gain
        # Running sums for the display gain (dot motion per stick motion), x–y and twist.
        self._gain_num = [0.0, 0.0]
        self._gain_den = [0.0, 0.0]
        self._gain = [1.0, 1.0]
        self._engaged = False
        self._at_edge = False  # the intended position is pressed against the reach's edge
        self._spasm_left = 0.0
        self._spasm_next_jerk = 0.0
        self._spasm_offset = (0.0, 0.0, 0.0)

    @property
    def state(self) -> ParticipantState:
        return ParticipantState(
            t=self._t,
            stick=np.array(self._stick),
            intended=np.array(self._intended),
            display_gain=(self._gain[0], self._gain[1]),
            engaged=self._engaged,
            in_spasm=self._spasm_left > 0.0,
        )

    def observe(self, t: float, target: ArrayLike | None, shown: ArrayLike) -> None:
        """What is on screen at time ``t``: the target (None when there is none) and the dot."""
        if self._closed:
            return
        tt = float(t) + self._offset
        if self._t is not None and tt < self._t - 1e-9:
            self._offset += self._t - tt + 1.0 / self._params.rate
            tt = float(t) + self._offset
        tgt = None if target is None else _triple(target)
        dot = _triple(shown)
        if not _finite(dot):
            dot = self._seen[-1].shown if self._seen else (0.0, 0.0, 0.0)
        if tgt is not None and not _finite(tgt):
            tgt = None
        if self._seen and tt <= self._seen[-1].t:
            self._seen.pop()  # a repeated time replaces the earlier view of it
        self._seen.append(_Seen(tt, tgt, dot, self._stick))
        self._pending_t = tt
        self._pending_caller_t = float(t)

    def read(self) -> tuple[float, NDArray[np.float64] | None]:
        """Advance the body to the latest observed time and return ``(t, u)``."""
        if self._closed:
            return self._caller_t, None
        p = self._params
        if self._pending_t is not None:
            t, caller_t = self._pending_t, self._pending_caller_t
        elif self._t is None:
            t = caller_t = 0.0
        else:
            t, caller_t = self._t + 1.0 / p.rate, self._caller_t + 1.0 / p.rate
        self._pending_t = None
        dt = 0.0 if self._t is None else t - self._t
        if self._t is not None and dt <= 0.0:
            return self._caller_t, np.array(self._stick)
        self._t, self._caller_t = t, caller_t

        seen = self._catch_up(t - p.delay)
        if self._draw == _BLOCK:
            self._normals = self._rng.standard_normal((_BLOCK, _NORMALS)).tolist()
            self._uniforms = self._rng.random((_BLOCK, _UNIFORMS)).tolist()
            self._draw = 0
        normals, uniforms = self._normals[self._draw], self._uniforms[self._draw]
        self._draw += 1

        ix, iy, iz = self._intended
        if seen is None or seen.target is None:
            self._engaged = False
            k = math.exp(-dt / p.release_time)
            ix, iy, iz = ix * k, iy * k, iz * k
            self._at_edge = False
        else:
            self._engaged = True
            vx, vy, vz = self._velocity(seen, normals)
            nx, ny = ix + vx * dt, iy + vy * dt
            ix, iy, iz = p.reach.project_point(nx, ny, iz + vz * dt)
            self._at_edge = ix != nx or iy != ny
        self._intended = (ix, iy, iz)

        self._spasm(dt, uniforms, normals)
        tx, ty, tz = self._tremor(t)
        ox, oy, oz = self._spasm_offset
        self._stick = p.reach.project_point(ix + tx + ox, iy + ty + oy, iz + tz + oz)
        return caller_t, np.array(self._stick)

    def close(self) -> None:
        """Stop: later reads return no sample."""
        self._closed = True

    def __repr__(self) -> str:
        return f"SimulatedParticipant({self._params.name!r}, seed={self._seed})"

    # -- the controller ------------------------------------------------------------------

    def _catch_up(self, horizon: float) -> _Seen | None:
        """The latest view at or before ``horizon``; each view that becomes visible teaches the
        display gain."""
        seen = self._seen
        while len(seen) >= 2 and seen[1].t <= horizon + 1e-12:
            self._past.append(seen.popleft())
            self._learn_gain(seen[0])
        if seen and seen[0].t <= horizon + 1e-12:
            return seen[0]
        return None

    def _learn_gain(self, b: _Seen) -> None:
        tau = self._params.adaptation
        if tau is None:
            return
        # Compare motion over a span longer than any display lag (a smoothing runtime delays
        # the dot): over single ticks a lagging dot looks like a weak gain, and a controller
        # believing that would push harder and oscillate.
        past = self._past
        while len(past) >= 2 and b.t - past[1].t >= _GAIN_SPAN:
            past.popleft()
        a = past[0]
        if b.t - a.t < _GAIN_SPAN - 1e-9:
            return
        dt = b.t - self._past[-1].t
        (sx0, sy0, sz0), (sx1, sy1, sz1) = a.shown, b.shown
        (ux0, uy0, uz0), (ux1, uy1, uz1) = a.stick, b.stick
        dsx, dsy, dsz = sx1 - sx0, sy1 - sy0, sz1 - sz0
        dux, duy, duz = ux1 - ux0, uy1 - uy0, uz1 - uz0
        lam = min(1.0, dt / tau)
        # A least-squares slope of dot motion on stick motion with exponential forgetting: when
        # the stick is still both sums shrink together and the estimate keeps its value.
        num = (dsx * dux + dsy * duy, dsz * duz)
        den = (dux * dux + duy * duy, duz * duz)
        lo, hi = _GAIN_RANGE
        for i in (0, 1):
            self._gain_num[i] = (1.0 - lam) * self._gain_num[i] + lam * num[i]
            self._gain_den[i] = (1.0 - lam) * self._gain_den[i] + lam * den[i]
            if self._gain_den[i] > 1e-12:
                self._gain[i] = min(max(self._gain_num[i] / self._gain_den[i], lo), hi)

    def _velocity(self, seen: _Seen, normals: list[float]) -> tuple[float, float, float]:
        """Stick velocity: proportional to the displayed error, speed-limited, noisy."""
        p = self._params
        assert seen.target is not None
        (tx, ty, tz), (sx, sy, sz) = seen.target, seen.shown
        ex, ey, ez = tx - sx, ty - sy, tz - sz
        exy = math.hypot(ex, ey)
        shrink = max(exy - p.aim, 0.0) / exy if exy > 0.0 else 0.0
        ex, ey = ex * shrink, ey * shrink
        ez = math.copysign(max(abs(ez) - p.aim, 0.0), ez)
        vx = p.gain * ex / self._gain[0]
        vy = p.gain * ey / self._gain[0]
        vz = p.twist_gain * ez / self._gain[1]
        speed = math.hypot(vx, vy)
        if speed > p.max_speed:
            vx, vy = vx * p.max_speed / speed, vy * p.max_speed / speed
        vz = min(max(vz, -p.max_twist_speed), p.max_twist_speed)
        # Noise grows with the motion actually made: pushing against the edge of one's reach
        # is effort, not movement, so the outward part of the velocity there does not count.
        mx, my = self._moving_part(vx, vy)
        sxy = p.motor_noise * math.hypot(mx, my) + p.noise_floor
        sz = p.motor_noise * abs(vz) + p.noise_floor
        return vx + sxy * normals[0], vy + sxy * normals[1], vz + sz * normals[2]

    def _moving_part(self, vx: float, vy: float) -> tuple[float, float]:
        if not self._at_edge:
            return vx, vy
        ix, iy, _ = self._intended
        rho = math.hypot(ix, iy)
        if rho == 0.0:
            return vx, vy
        cx, cy = ix / rho, iy / rho
        out = vx * cx + vy * cy
        if out <= 0.0:
            return vx, vy
        return vx - out * cx, vy - out * cy

    def _tremor(self, t: float) -> tuple[float, float, float]:
        p = self._params
        if p.tremor_amplitude == 0.0 and p.tremor_twist == 0.0:
            return 0.0, 0.0, 0.0
        level = 1.0 if self._engaged else p.rest_tremor
        w = 2.0 * math.pi * p.tremor_hz * t
        a, az = level * p.tremor_amplitude, level * p.tremor_twist
        px, py, pz = self._tremor_phase
        return a * math.sin(w + px), a * math.sin(w + py), az * math.sin(w + pz)

    def _spasm(self, dt: float, uniforms: list[float], normals: list[float]) -> None:
        """Rare bursts (a Poisson process) of large random jerks that push the stick around."""
        p = self._params
        if self._spasm_left > 0.0:
            self._spasm_left -= dt
            self._spasm_next_jerk -= dt
            if self._spasm_left <= 0.0:
                self._spasm_offset = (0.0, 0.0, 0.0)
                return
        elif p.spasm_rate > 0.0 and uniforms[0] < -math.expm1(-p.spasm_rate * dt):
            self._spasm_left = p.spasm_duration * (0.5 + uniforms[1])
            self._spasm_next_jerk = 0.0
        else:
            return
        if self._spasm_next_jerk <= 0.0:
            self._spasm_next_jerk = 1.0 / p.spasm_jerk_hz
            dx, dy, dz = normals[3], normals[4], normals[5]
            size = (
                p.spasm_amplitude
                * (0.5 + 0.5 * uniforms[2])
                / max(math.sqrt(dx * dx + dy * dy + dz * dz), 1e-12)
            )
            self._spasm_offset = (dx * size, dy * size, dz * size)


def _triple(v: ArrayLike) -> tuple[float, float, float]:
    if isinstance(v, np.ndarray) and v.shape == (3,):
        x, y, z = v.tolist()  # the task's own arrays: skip the conversions
    else:
        x, y, z = np.asarray(v, dtype=np.float64).reshape(3).tolist()
    return float(x), float(y), float(z)


def _finite(v: tuple[float, float, float]) -> bool:
    return math.isfinite(v[0]) and math.isfinite(v[1]) and math.isfinite(v[2])
