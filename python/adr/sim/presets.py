"""Named simulated participants spanning the paper's population, and :func:`make_participant`.

The paper's six participants fell into a few kinds: near-full reach with little to gain (S1–S3),
reach limited unevenly across directions (S6), twist stronger to one side than the other (S4),
and movement disturbed by tremor or spasms (what ADR_s's smoothing is for). Each preset is one
of those kinds; none is fitted to a real person. "severe" goes past the paper's population
(about a third of the targets within reach), "nonconvex" past its method (a reach with a dent,
which a convex hull fills in).

| preset         | x–y reach                          | twist (Z-, Z+) | disturbance              |
|----------------|------------------------------------|----------------|--------------------------|
| "full"         | the whole square gate              | 0.95, 0.95     | mild noise               |
| "limited"      | 0.8–1.2, uneven, shrinks w/ twist  | 0.85, 0.90     | noise                    |
| "severe"       | 0.65–0.9, uneven, shrinks w/ twist | 0.75, 0.80     | noise, slow              |
| "twist_biased" | near full                          | 0.60, 0.90     | noise                    |
| "tremor"       | near full                          | 0.85, 0.85     | 5 Hz tremor              |
| "nonconvex"    | 0.8–0.95, a notch up-left to 0.4   | 0.80, 0.80     | noise                    |
| "spasm"        | 0.8–1.0                            | 0.75, 0.75     | spasm bursts every ~15 s |
"""

from __future__ import annotations

from typing import Any

from adr.sim.participant import ParticipantParams, ReachRegion, SimulatedParticipant

__all__ = ["PRESETS", "make_participant", "preset_names"]

PRESETS: dict[str, ParticipantParams] = {
    "full": ParticipantParams(
        name="full",
        reach=ReachRegion(radius=(1.6,), twist_minus=0.95, twist_plus=0.95, twist_shrink=0.1),
        gain=4.5,
        twist_gain=4.5,
        delay=0.14,
        max_speed=2.0,
        max_twist_speed=2.0,
        motor_noise=0.1,
    ),
    "limited": ParticipantParams(
        name="limited",
        reach=ReachRegion(
            radius=(1.0, 0.12, -0.1, 0.04, 0.0),
            twist_minus=0.85,
            twist_plus=0.9,
            twist_shrink=0.15,
        ),
        gain=3.2,
        twist_gain=3.2,
        delay=0.18,
        max_speed=1.1,
        max_twist_speed=1.1,
        motor_noise=0.2,
    ),
    "severe": ParticipantParams(
        name="severe",
        reach=ReachRegion(
            radius=(0.78, 0.1, -0.05, 0.03, 0.0),
            twist_minus=0.75,
            twist_plus=0.8,
            twist_shrink=0.25,
        ),
        gain=3.0,
        twist_gain=3.0,
        delay=0.2,
        max_speed=0.9,
        max_twist_speed=0.9,
        motor_noise=0.2,
    ),
    "twist_biased": ParticipantParams(
        name="twist_biased",
        reach=ReachRegion(
            radius=(1.15, 0.05, 0.0),
            twist_minus=0.6,
            twist_plus=0.9,
            twist_shrink=0.4,
        ),
        gain=3.5,
        twist_gain=3.0,
        delay=0.18,
        max_speed=1.4,
        max_twist_speed=1.0,
        motor_noise=0.15,
    ),
    "tremor": ParticipantParams(
        name="tremor",
        reach=ReachRegion(radius=(1.25,), twist_minus=0.85, twist_plus=0.85, twist_shrink=0.15),
        gain=3.5,
        twist_gain=3.5,
        delay=0.16,
        max_speed=1.5,
        max_twist_speed=1.5,
        motor_noise=0.15,
        tremor_hz=5.0,
        tremor_amplitude=0.035,
        tremor_twist=0.02,
        rest_tremor=0.15,
    ),
    "nonconvex": ParticipantParams(
        name="nonconvex",
        reach=ReachRegion(
            radius=(0.85, 0.0, 0.08),
            notch_deg=135.0,
            notch_width_deg=18.0,
            notch_depth=0.55,
            twist_minus=0.8,
            twist_plus=0.8,
            twist_shrink=0.2,
        ),
        gain=3.5,
        twist_gain=3.5,
        delay=0.17,
        max_speed=1.3,
        max_twist_speed=1.3,
        motor_noise=0.15,
    ),
    "spasm": ParticipantParams(
        name="spasm",
        reach=ReachRegion(
            radius=(0.9, -0.08, 0.04),
            twist_minus=0.75,
            twist_plus=0.75,
            twist_shrink=0.25,
        ),
        gain=3.2,
        twist_gain=3.2,
        delay=0.18,
        max_speed=1.1,
        max_twist_speed=1.1,
        motor_noise=0.2,
        spasm_rate=1.0 / 15.0,
        spasm_duration=0.35,
        spasm_amplitude=0.45,
    ),
}


def preset_names() -> list[str]:
    """The preset names, in the table's order."""
    return list(PRESETS)


def make_participant(
    preset: str | ParticipantParams, seed: int = 0, **overrides: Any
) -> SimulatedParticipant:
    """A simulated participant from a preset name (or params), with some parameters changed.

    Args:
        preset: a name from :data:`PRESETS` or a :class:`ParticipantParams`.
        seed: seeds all of its randomness.
        overrides: :class:`ParticipantParams` fields (``delay=0.3``) or :class:`ReachRegion`
            fields (``twist_plus=0.4``), e.g. ``make_participant("full", 1, tremor_hz=6,
            tremor_amplitude=0.05)``.

    Raises:
        ValueError: an unknown preset (the message lists them) or parameter, or a bad value.
    """
    if isinstance(preset, ParticipantParams):
        params = preset
    else:
        try:
            params = PRESETS[preset]
        except (KeyError, TypeError):
            raise ValueError(
                f"unknown participant preset {preset!r}; choose from {', '.join(PRESETS)}"
            ) from None
    if overrides:
        params = params.with_overrides(**overrides)
    return SimulatedParticipant(params, seed=seed)
