"""Simulated participants drawn at random from distributions over the physical parameters.

For studies larger than the presets: :func:`draw_population` gives N people, each a
:class:`adr.sim.ParticipantParams`, the same N for the same seed. The distributions are centred
on the paper-like presets and wide enough to cover all of them, with the population's mix of
impairments as probabilities: a tremor in 30 % of people, spasms in 15 %, one twist side weaker
in 25 %, a dent in the reach in 15 %. The table of distributions is in ``docs/simulation.md``.
No distribution was fitted to a remapped result.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from adr.sim.body import ReachRegion
from adr.sim.participant import ParticipantParams

__all__ = ["central_participant", "draw_participant", "draw_population"]


def _lognormal(
    rng: np.random.Generator, median: float, sd_log: float, lo: float, hi: float
) -> float:
    return float(min(max(median * math.exp(sd_log * rng.standard_normal()), lo), hi))


def draw_participant(rng: np.random.Generator, name: str) -> ParticipantParams:
    """One person drawn from the population's distributions (see the module docstring)."""
    u = rng.uniform
    # Reach: a mean radius with uneven harmonics; r0 >= 0.75 and the harmonics stay small,
    # so the radius is positive in every direction.
    r0 = _lognormal(rng, 1.3, 0.18, 0.75, 1.8)
    harmonics = tuple(
        float(np.clip(rng.normal(0.0, sd), -3 * sd, 3 * sd)) for sd in (0.05, 0.05, 0.025, 0.025)
    )
    notch: dict[str, Any] = (
        dict(notch_deg=u(0.0, 360.0), notch_width_deg=u(10.0, 25.0), notch_depth=u(0.2, 0.5))
        if u() < 0.15
        else {}
    )
    zm, zp = (float(np.clip(rng.normal(0.88, 0.06), 0.55, 1.0)) for _ in range(2))
    if u() < 0.25:  # one side weaker
        if u() < 0.5:
            zm *= u(0.7, 0.9)
        else:
            zp *= u(0.7, 0.9)
    reach = ReachRegion(
        radius=(r0, *harmonics),
        twist_minus=zm,
        twist_plus=zp,
        twist_shrink=u(0.05, 0.3),
        **notch,
    )
    speed = _lognormal(rng, 1.5, 0.25, 0.6, 2.5)
    tremor = {}
    if u() < 0.3:
        amp = _lognormal(rng, 0.025, 0.4, 0.005, 0.07)
        tremor = dict(tremor_hz=u(4.0, 12.0), tremor_amplitude=amp, tremor_twist=0.6 * amp)
    spasm = {}
    if u() < 0.15:
        spasm = dict(spasm_rate=1.0 / u(8.0, 30.0), spasm_amplitude=u(0.3, 0.6))
    return ParticipantParams(
        name=name,
        reach=reach,
        reaction_time=_lognormal(rng, 0.25, 0.15, 0.15, 0.45),
        mt_slope=_lognormal(rng, 0.15, 0.25, 0.08, 0.3),
        max_speed=speed,
        max_twist_speed=speed * _lognormal(rng, 1.0, 0.15, 0.6, 1.4),
        learn_rate=u(0.15, 0.45),
        direction_rate=u(0.05, 0.25),
        practice_boost=u(0.5, 1.5),
        fatigue_time=_lognormal(rng, 1800.0, 0.4, 600.0, 5400.0),
        recovery_time=_lognormal(rng, 120.0, 0.3, 40.0, 400.0),
        fatigue_speed=u(0.1, 0.4),
        fatigue_reach=u(0.0, 0.1),
        **tremor,
        **spasm,
    )


def central_participant(name: str = "central") -> ParticipantParams:
    """The population's centre: every drawn parameter at the median of its distribution, no
    notch, no weaker twist side, no tremor and no spasms (each is absent in most people).

    A fit uses these values for what a baseline cannot tell (learning, fatigue, practice).
    """
    return ParticipantParams(
        name=name,
        reach=ReachRegion(
            radius=(1.3, 0.0, 0.0, 0.0, 0.0), twist_minus=0.88, twist_plus=0.88, twist_shrink=0.175
        ),
        reaction_time=0.25,
        mt_slope=0.15,
        max_speed=1.5,
        max_twist_speed=1.5,
        learn_rate=0.3,
        direction_rate=0.15,
        practice_boost=1.0,
        fatigue_time=1800.0,
        recovery_time=120.0,
        fatigue_speed=0.25,
        fatigue_reach=0.05,
    )


def draw_population(n: int, seed: int = 0) -> list[ParticipantParams]:
    """``n`` people drawn at random, named ``P001``, ``P002``, …; the same for the same seed.

    Raises:
        ValueError: ``n`` is not a whole number >= 1.
    """
    if isinstance(n, bool) or not isinstance(n, int) or n < 1:
        raise ValueError(f"population size must be a whole number >= 1, got {n!r}")
    width = max(3, len(str(n)))
    seqs = np.random.SeedSequence(seed).spawn(n)
    return [
        draw_participant(np.random.default_rng(s), f"P{i + 1:0{width}d}")
        for i, s in enumerate(seqs)
    ]
