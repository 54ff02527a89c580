"""A simulated participant: a person model that plays the task through the joystick interface.

It sees only what a person sees: the displayed dot (position and size), the target, and when a
break screen is up. It never sees the map. Its parts:

- **The body** (:class:`adr.sim.body.ReachRegion`): where the stick can be put on purpose.
- **Reaching by submovements.** When it sees the target (after its reaction time) it plans a
  submovement: a minimum-jerk stroke of the stick (Flash & Hogan 1985, J Neurosci 5:1688) from
  where it is to where it believes the target will be, given its internal model of the
  display's gain. The stroke's duration follows a Fitts-like law in the displayed distance and
  the width it aims at, ``MT = a + b log2(1 + D / W)`` (Fitts 1954), and its endpoint scatters
  with a standard deviation proportional to the stroke's mean speed (Schmidt et al. 1979,
  Psychol Rev 86:415), larger along the movement than across it (Gordon, Ghilardi & Ghez 1994,
  Exp Brain Res 99:97), plus a floor. When the stroke has ended and the dot has settled, it
  looks again and corrects with a new submovement if the dot is not on target (Meyer et al.
  1988, Psychol Rev 95:340). Because the stroke's time is set by the displayed distance and its
  scatter by its speed, a higher gain is not free speed: the floor is magnified with the gain,
  and a gain it has not learned makes it overshoot or fall short.
- **An internal model of the gain** (:class:`adr.sim.internal_model.GainModel`), learned only
  from its own voluntary motion: after a stroke, with the dot at rest, it compares where the
  dot settled with where it meant the stick to be. It learns only while engaged with a target,
  not during a spasm or just after one, not while the dot is still moving (a smoothing runtime
  lags, a guard decays), not with the dot pinned at the edge of the screen. The runtime's
  interlock and resets act while no target is shown, so they teach nothing either.
- **Practice and fatigue.** Aim scatter starts larger and shrinks exponentially with the trials
  done (Heathcote, Brown & Mewhort 2000, Psychon Bull Rev 7:185). Fatigue rises while engaged
  with a target and recovers between trials and at breaks; it slows the strokes and shrinks the
  reach.
- **Involuntary motion** (:mod:`adr.sim.disturbance`): narrow-band tremor and spasm bursts,
  added to the stick after the voluntary command and bounded only by the gate.

Everything random is drawn from generators seeded at construction; the same seed and the same
observations give the same samples.

The task drives it through the input interface of :mod:`adr.input` plus two hooks: every tick
it calls ``observe(t, target, shown)`` and then ``read()``; at every break screen it calls
``rest()``. ``shown`` is the command on screen, computed from the previous ``read()``.
"""

from __future__ import annotations

import math
from collections import deque
from dataclasses import dataclass, field, fields, replace
from typing import Any, NamedTuple

import numpy as np
from numpy.typing import ArrayLike, NDArray

from adr.input import _ContextSource
from adr.sim.body import GATES, ReachRegion
from adr.sim.disturbance import NarrowBandTremor, Spasms, Sway
from adr.sim.internal_model import GainModel

__all__ = ["GATES", "ParticipantParams", "ParticipantState", "ReachRegion", "SimulatedParticipant"]

# Perception: the dot's position is taken as its mean over this span (s), which a person's eye
# does for a shaking dot; steadiness is judged over this lag between two such means.
_PERCEIVE = 0.25
_STEADY_LAG = 0.15
# Looking again after a stroke: at least this long after its end (s) ...
_DWELL = 0.1
# ... and at most this long waiting for the dot to settle (a shaking dot never settles).
_MAX_WAIT = 0.4
# No learning within this time (s) after a spasm, nor from a hand this close to neutral.
_AFTER_SPASM = 0.5
_MIN_LEARN_XY = 0.12
_MIN_LEARN_Z = 0.1
# The dot counts as pinned against the edge of the screen beyond this fraction of the gate.
_EDGE = 0.97


@dataclass(frozen=True)
class ParticipantParams:
    """Everything that makes one simulated person, in physical units.

    Attributes:
        name: a label (the preset's name, or your own).
        reach: the body's voluntary limits (:class:`ReachRegion`).
        reaction_time: visual feedback delay (s): it acts on what it saw this long ago.
        mt_intercept, mt_slope: the Fitts-like stroke duration ``a + b log2(1 + D / W)``,
            ``a`` in s and ``b`` in s per bit, D the displayed distance and W = 2 * aim.
        max_speed: peak x–y stick speed (units/s); ``max_twist_speed`` for twist. A stroke is
            lengthened until its minimum-jerk peak speed (1.875 × mean) stays within it.
        aim: how close to the target's centre is close enough (display units, x–y and twist):
            within it the person holds still.
        endpoint_noise: endpoint standard deviation along the stroke per unit of its mean
            speed (s); across the stroke it is half of this.
        noise_floor: endpoint standard deviation at any speed (stick units).
        sway: standard deviation of the hand's slow postural drift (stick units, every axis),
            which it does not mean and corrects only when it sees the dot drift off;
            ``sway_time`` its correlation time (s).
        learn_rate: fraction of its log-gain error the global gain corrects per observation;
            ``direction_rate`` the same for the direction- and twist-specific part; 0 and 0
            make a person who never adapts to a map.
        direction_width_deg: spread (sd, degrees) of one observation over directions;
            ``twist_width`` over twist positions (stick units).
        gain_perception: standard deviation of the multiplicative error in seeing a gain.
        practice_boost: extra aim scatter on the first trial, as a fraction (1 = twice);
            ``practice_trials`` the number of trials over which it falls by e.
        fatigue_time: seconds engaged with targets over which fatigue rises by 1 - 1/e of
            what is left; ``recovery_time`` the time constant of recovery at rest;
            ``break_seconds`` how long the person rests at a break screen.
        fatigue_speed: fraction of speed lost at full fatigue; ``fatigue_reach`` of reach.
        tremor_hz: tremor centre frequency (Hz), 0 = none; ``tremor_jitter_hz`` the sd of its
            instantaneous frequency, ``tremor_jitter_time`` that wander's correlation time (s).
        tremor_amplitude: mean x–y tremor amplitude (stick units); ``tremor_twist`` on twist.
        tremor_modulation: sd of the log amplitude; ``tremor_modulation_time`` its
            correlation time (s).
        rest_tremor: fraction of the tremor left at rest (no target): action tremor is larger.
        spasm_rate: mean spasm bursts per second (0 = none); ``spasm_duration`` their mean
            length (s); ``spasm_amplitude`` the size of the jerks (stick units);
            ``spasm_jerk_hz`` how often a burst jerks the stick to a new offset.
        release_time: time constant (s) of the stick's spring when the person lets go.
        rate: tick rate (Hz) assumed when ``read()`` is called without ``observe()``.
    """

    name: str = "custom"
    reach: ReachRegion = field(default_factory=ReachRegion)
    reaction_time: float = 0.22
    mt_intercept: float = 0.15
    mt_slope: float = 0.12
    max_speed: float = 2.0
    max_twist_speed: float = 2.0
    aim: float = 0.03
    endpoint_noise: float = 0.04
    noise_floor: float = 0.004
    sway: float = 0.006
    sway_time: float = 0.6
    learn_rate: float = 0.3
    direction_rate: float = 0.15
    direction_width_deg: float = 30.0
    twist_width: float = 0.3
    gain_perception: float = 0.05
    practice_boost: float = 1.0
    practice_trials: float = 8.0
    fatigue_time: float = 1800.0
    recovery_time: float = 120.0
    break_seconds: float = 60.0
    fatigue_speed: float = 0.3
    fatigue_reach: float = 0.05
    tremor_hz: float = 0.0
    tremor_jitter_hz: float = 0.3
    tremor_jitter_time: float = 1.0
    tremor_amplitude: float = 0.0
    tremor_twist: float = 0.0
    tremor_modulation: float = 0.3
    tremor_modulation_time: float = 2.0
    rest_tremor: float = 0.2
    spasm_rate: float = 0.0
    spasm_duration: float = 0.3
    spasm_amplitude: float = 0.5
    spasm_jerk_hz: float = 12.0
    release_time: float = 0.08
    rate: float = 60.0

    def __post_init__(self) -> None:
        positive = (
            "mt_slope",
            "max_speed",
            "max_twist_speed",
            "direction_width_deg",
            "twist_width",
            "practice_trials",
            "fatigue_time",
            "recovery_time",
            "sway_time",
            "tremor_jitter_time",
            "tremor_modulation_time",
            "spasm_duration",
            "spasm_jerk_hz",
            "release_time",
            "rate",
        )
        for name in positive:
            v = getattr(self, name)
            if not (isinstance(v, (int, float)) and math.isfinite(v) and v > 0.0):
                raise ValueError(f"{name} must be > 0, got {v!r}")
        nonneg = (
            "reaction_time",
            "mt_intercept",
            "aim",
            "endpoint_noise",
            "noise_floor",
            "sway",
            "learn_rate",
            "direction_rate",
            "gain_perception",
            "practice_boost",
            "break_seconds",
            "tremor_hz",
            "tremor_jitter_hz",
            "tremor_amplitude",
            "tremor_twist",
            "tremor_modulation",
            "rest_tremor",
            "spasm_rate",
            "spasm_amplitude",
        )
        for name in nonneg:
            v = getattr(self, name)
            if not (isinstance(v, (int, float)) and math.isfinite(v) and v >= 0.0):
                raise ValueError(f"{name} must be >= 0, got {v!r}")
        for name in ("learn_rate", "direction_rate", "fatigue_speed", "fatigue_reach"):
            v = getattr(self, name)
            if not (isinstance(v, (int, float)) and 0.0 <= v < 1.0):
                raise ValueError(f"{name} must be in [0, 1), got {v!r}")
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

    def as_dict(self) -> dict[str, Any]:
        """The parameters as plain JSON data (the reach as a nested dict)."""
        out: dict[str, Any] = {f.name: getattr(self, f.name) for f in fields(self)}
        out["reach"] = {f.name: getattr(self.reach, f.name) for f in fields(ReachRegion)}
        out["reach"]["radius"] = list(self.reach.radius)
        return out


class ParticipantState(NamedTuple):
    """What the participant is doing, for inspection (a snapshot).

    ``display_gain`` is what it believes the x–y and twist gains are, in the direction and at
    the twist of its hand now; ``trials`` counts the targets it has seen, ``strokes`` the
    submovements it has made.
    """

    t: float | None
    stick: NDArray[np.float64]
    intended: NDArray[np.float64]
    display_gain: tuple[float, float]
    engaged: bool
    in_spasm: bool
    fatigue: float
    trials: int
    strokes: int


class _Seen(NamedTuple):
    t: float
    target: tuple[float, float, float] | None
    shown: tuple[float, float, float]
    intended: tuple[float, float, float]  # what it meant the stick to be when shown was made


class _Stroke(NamedTuple):
    t0: float
    duration: float
    start: tuple[float, float, float]
    end: tuple[float, float, float]


class SimulatedParticipant(_ContextSource):
    """A person model that is also an :class:`adr.input.InputSource`.

    Args:
        params: who it is (see :class:`ParticipantParams` and :mod:`adr.sim.presets`).
        seed: seeds every random draw (tremor, spasms, aim scatter, perception).

    Each tick, ``observe(t, target, shown)`` tells it what is on screen and ``read()`` returns
    ``(t, u)``: ``t`` the time of the latest observation (or the previous ``t`` plus
    ``1 / params.rate`` when nothing was observed since the last read) and ``u`` the stick,
    shape (3,), always within the gate. Observing the same ``t`` again replaces that view and
    ``read()`` returns the same sample. A ``t`` earlier than the last one is a new clock (the
    task starts each phase's clock at 0): the person carries on from where they were, one tick
    later.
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
        """Back to the start: stick at neutral, nothing seen or learned, streams re-seeded."""
        p = self._params
        tremor_seq, spasm_seq, motor_seq, sway_seq = np.random.SeedSequence(self._seed).spawn(4)
        self._tremor = NarrowBandTremor(
            np.random.default_rng(tremor_seq),
            hz=p.tremor_hz,
            jitter_hz=p.tremor_jitter_hz,
            jitter_time=p.tremor_jitter_time,
            amplitude=p.tremor_amplitude,
            twist=p.tremor_twist,
            modulation=p.tremor_modulation,
            modulation_time=p.tremor_modulation_time,
        )
        self._spasms = Spasms(
            np.random.default_rng(spasm_seq),
            rate=p.spasm_rate,
            duration=p.spasm_duration,
            amplitude=p.spasm_amplitude,
            jerk_hz=p.spasm_jerk_hz,
        )
        self._motor = np.random.default_rng(motor_seq)
        self._sway = Sway(np.random.default_rng(sway_seq), sd=p.sway, time=p.sway_time)
        self.model = GainModel(p.learn_rate, p.direction_rate, p.direction_width_deg, p.twist_width)
        # Internal time runs on across clock restarts: caller's t + _offset.
        self._t: float | None = None
        self._offset = 0.0
        self._pending_t: float | None = None
        self._caller_t = 0.0  # the caller's clock, returned as is (no round trip via _offset)
        self._pending_caller_t = 0.0
        self._closed = False
        self._intended = (0.0, 0.0, 0.0)
        self._stick = (0.0, 0.0, 0.0)
        self._seen: deque[_Seen] = deque()  # views not yet visible (within the reaction time)
        self._recent: deque[_Seen] = deque()  # visible views within _PERCEIVE
        self._sums = [0.0] * 6  # shown x, y, z and meant x, y, z over _recent
        self._perceived: deque[tuple[float, tuple[float, float, float]]] = deque()
        self._target: tuple[float, float, float] | None = None
        self._stroke: _Stroke | None = None
        self._last_end = -math.inf
        self._ready_since: float | None = None
        self._learn_pending = False
        self._engaged = False
        self._fatigue = 0.0
        self._trials = 0
        self._strokes = 0

    @property
    def state(self) -> ParticipantState:
        ix, iy, iz = self._intended
        return ParticipantState(
            t=self._t,
            stick=np.array(self._stick),
            intended=np.array(self._intended),
            display_gain=(self.model.xy(math.atan2(iy, ix), iz), self.model.twist(iz)),
            engaged=self._engaged,
            in_spasm=self._spasms.active,
            fatigue=self._fatigue,
            trials=self._trials,
            strokes=self._strokes,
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
        self._seen.append(_Seen(tt, tgt, dot, self._intended))
        self._pending_t = tt
        self._pending_caller_t = float(t)

    def rest(self) -> None:
        """A break screen: the person lets go and rests for ``params.break_seconds``."""
        p = self._params
        self._fatigue *= math.exp(-p.break_seconds / p.recovery_time)
        self._stroke = None
        self._intended = (0.0, 0.0, 0.0)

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

        horizon = t - p.reaction_time
        self._catch_up(horizon)
        target = self._recent[-1].target if self._recent else None
        if target is None:
            self._engaged = False
            self._target = None
            self._stroke = None
            self._fatigue *= math.exp(-dt / p.recovery_time)
            k = math.exp(-dt / p.release_time)
            ix, iy, iz = self._intended
            self._intended = (ix * k, iy * k, iz * k)
        else:
            self._engaged = True
            self._fatigue += (1.0 - self._fatigue) * -math.expm1(-dt / p.fatigue_time)
            if target != self._target:
                self._new_target(target)
            self._control(t, horizon)

        spasm = self._spasms.step(dt)
        tremor = self._tremor.step(dt, 1.0 if self._engaged else p.rest_tremor)
        sway = self._sway.step(dt, 1.0 if self._engaged else 0.0)
        ix, iy, iz = self._intended
        self._stick = p.reach.gate_point(
            ix + tremor[0] + spasm[0] + sway[0],
            iy + tremor[1] + spasm[1] + sway[1],
            iz + tremor[2] + spasm[2] + sway[2],
        )
        return caller_t, np.array(self._stick)

    def close(self) -> None:
        """Stop: later reads return no sample."""
        self._closed = True

    def __repr__(self) -> str:
        return f"SimulatedParticipant({self._params.name!r}, seed={self._seed})"

    # -- perception ----------------------------------------------------------------------

    def _catch_up(self, horizon: float) -> None:
        """Make the views up to ``horizon`` visible; keep the perceived dot (their mean over
        the last :data:`_PERCEIVE` s), the mean meant stick over the same views, and the
        perceived dot's recent history."""
        seen, recent, sums = self._seen, self._recent, self._sums
        moved = False
        while seen and seen[0].t <= horizon + 1e-12:
            v = seen.popleft()
            recent.append(v)
            for i in (0, 1, 2):
                sums[i] += v.shown[i]
                sums[i + 3] += v.intended[i]
            moved = True
        if not moved:
            return
        while len(recent) > 1 and recent[0].t <= horizon - _PERCEIVE:
            old = recent.popleft()
            for i in (0, 1, 2):
                sums[i] -= old.shown[i]
                sums[i + 3] -= old.intended[i]
        n = len(recent)
        self._perceived.append((horizon, (sums[0] / n, sums[1] / n, sums[2] / n)))
        while len(self._perceived) > 1 and self._perceived[1][0] <= horizon - _STEADY_LAG:
            self._perceived.popleft()

    def _dot(self, latest: bool = False) -> tuple[float, float, float]:
        """Where the person expects the dot to be now: what it saw, moved on by what its hand
        has done since, through its believed gain (a forward model: the view is old).

        What it saw is the perceived dot (the mean over the last views, which steadies a
        shaking dot), or with ``latest`` the last view alone: right after the target appears
        the dot has just been moving back to the centre, and the last view is what counts.
        """
        if latest:
            v = self._recent[-1]
            (dx, dy, dz), (ax, ay, az) = v.shown, v.intended
        else:
            n = len(self._recent)
            sums = self._sums
            dx, dy, dz = sums[0] / n, sums[1] / n, sums[2] / n
            ax, ay, az = sums[3] / n, sums[4] / n, sums[5] / n
        ix, iy, iz = self._intended
        mx, my, mz = ix - ax, iy - ay, iz - az
        if mx == 0.0 and my == 0.0 and mz == 0.0:
            return dx, dy, dz
        g = self.model.xy(math.atan2(iy, ix), iz)
        return dx + g * mx, dy + g * my, dz + self.model.twist(iz) * mz

    def _steady(self, horizon: float) -> bool:
        """Whether the perceived dot has stayed put over the last :data:`_STEADY_LAG` s."""
        (t0, a), (_, b) = self._perceived[0], self._perceived[-1]
        if t0 > horizon - _STEADY_LAG + 1e-9:
            return False
        tol = 0.5 * self._params.aim
        return math.hypot(b[0] - a[0], b[1] - a[1]) <= tol and abs(b[2] - a[2]) <= tol

    # -- the controller ------------------------------------------------------------------

    def _new_target(self, target: tuple[float, float, float]) -> None:
        self._target = target
        self._trials += 1
        self._stroke = None
        self._last_end = -math.inf
        self._ready_since = None
        self._learn_pending = False

    def _control(self, t: float, horizon: float) -> None:
        p = self._params
        stroke = self._stroke
        if stroke is not None:
            s = (t - stroke.t0) / stroke.duration
            if s >= 1.0:
                pos = stroke.end
                self._stroke = None
                self._last_end = stroke.t0 + stroke.duration
                self._ready_since = None
                self._learn_pending = True
            else:
                k = s * s * s * (10.0 - 15.0 * s + 6.0 * s * s)  # minimum jerk
                a, b = stroke.start, stroke.end
                pos = (a[0] + (b[0] - a[0]) * k, a[1] + (b[1] - a[1]) * k, a[2] + (b[2] - a[2]) * k)
            self._intended = p.reach.project_point(*pos, self._reach_scale())
            return
        if self._fatigue > 0.0 and p.fatigue_reach > 0.0:  # a tiring arm sinks back
            self._intended = p.reach.project_point(*self._intended, self._reach_scale())
        if horizon < self._last_end + _DWELL or not self._perceived:
            return
        if self._ready_since is None:
            self._ready_since = t
        if self._last_end == -math.inf:
            self._plan(t, latest=True)  # the target has just appeared: go at once
            return
        steady = self._steady(horizon)
        if not steady and t - self._ready_since < _MAX_WAIT:
            return
        if self._learn_pending:
            self._learn_pending = False
            if steady:
                self._learn(horizon)
        self._plan(t)

    def _learn(self, horizon: float) -> None:
        """One observation of the gain from the settled dot against the meant stick."""
        if self._spasms.active or self._spasms.since < _AFTER_SPASM + self._params.reaction_time:
            return
        views = [v for v in self._recent if v.t > self._last_end]
        if len(views) < 3 or any(v.target != self._target for v in views):
            return
        meant = views[-1].intended
        if any(max(abs(v.intended[i] - meant[i]) for i in (0, 1, 2)) > 1e-3 for v in views):
            return  # not held still on purpose over the whole span
        n = len(views)
        dot = tuple(sum(v.shown[i] for v in views) / n for i in (0, 1, 2))
        mx, my, mz = meant
        sd = self._params.gain_perception
        r2 = mx * mx + my * my
        if r2 >= _MIN_LEARN_XY**2 and not self._at_edge(dot[0], dot[1]):
            ratio = (dot[0] * mx + dot[1] * my) / r2
            noise = math.exp(sd * float(self._motor.standard_normal()))
            self.model.learn_xy(math.atan2(my, mx), mz, ratio * noise)
        if abs(mz) >= _MIN_LEARN_Z and abs(dot[2]) < _EDGE:
            noise = math.exp(sd * float(self._motor.standard_normal()))
            self.model.learn_twist(mz, dot[2] / mz * noise)

    def _at_edge(self, x: float, y: float) -> bool:
        if self._params.reach.gate == "circle":
            return math.hypot(x, y) >= _EDGE
        return max(abs(x), abs(y)) >= _EDGE

    def _plan(self, t: float, latest: bool = False) -> None:
        """A new stroke if the dot is off target, aimed by the internal model."""
        p = self._params
        assert self._target is not None
        tx, ty, tz = self._target
        dx, dy, dz = self._dot(latest)
        ex, ey, ez = tx - dx, ty - dy, tz - dz
        exy = math.hypot(ex, ey)
        move_xy, move_z = exy > p.aim, abs(ez) > p.aim
        if not (move_xy or move_z):
            return
        ix, iy, iz = self._intended
        uz = 0.0
        if move_z:
            uz = ez / self.model.twist(iz + ez)
        ux = uy = 0.0
        if move_xy:
            # The map keeps directions, so the hand ends in the target's direction.
            theta = math.atan2(ty, tx) if math.hypot(tx, ty) > 0.05 else math.atan2(ey, ex)
            g = self.model.xy(theta, iz + uz)
            ux, uy = ex / g, ey / g
        amp, amp_z = math.hypot(ux, uy), abs(uz)
        speed = 1.0 - p.fatigue_speed * self._fatigue
        bits = math.log2(
            1.0 + max(exy if move_xy else 0.0, abs(ez) if move_z else 0.0) / (2 * p.aim)
        )
        duration = max(
            (p.mt_intercept + p.mt_slope * bits) / speed,
            1.875 * amp / (p.max_speed * speed),
            1.875 * amp_z / (p.max_twist_speed * speed),
            1.0 / p.rate,
        )
        scatter = 1.0 + p.practice_boost * math.exp(-(self._trials - 1) / p.practice_trials)
        n = self._motor.standard_normal(3).tolist()
        along = scatter * (p.endpoint_noise * amp / duration + p.noise_floor)
        if amp > 0.0:
            cx, cy = ux / amp, uy / amp
            ux += along * n[0] * cx - 0.5 * along * n[1] * cy
            uy += along * n[0] * cy + 0.5 * along * n[1] * cx
        if move_z:
            uz += scatter * (p.endpoint_noise * amp_z / duration + p.noise_floor) * n[2]
        end = (ix + ux, iy + uy, iz + uz)
        self._stroke = _Stroke(t, duration, self._intended, end)
        self._strokes += 1

    def _reach_scale(self) -> float:
        return 1.0 - self._params.fatigue_reach * self._fatigue


def _triple(v: ArrayLike) -> tuple[float, float, float]:
    if isinstance(v, np.ndarray) and v.shape == (3,):
        x, y, z = v.tolist()  # the task's own arrays: skip the conversions
    else:
        x, y, z = np.asarray(v, dtype=np.float64).reshape(3).tolist()
    return float(x), float(y), float(z)


def _finite(v: tuple[float, float, float]) -> bool:
    return math.isfinite(v[0]) and math.isfinite(v[1]) and math.isfinite(v[2])
