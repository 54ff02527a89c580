"""Named simulated participants, each a table of physical parameters, and :func:`make_participant`.

The paper's six participants (3 after stroke, 3 after spinal cord injury) all completed at least
88 % of the targets without remapping: three near-full reach (S1–S3), one with twist stronger to
one side (S4), one near-full whose map was hurt by omission (S5), one with reach limited unevenly
(S6). The first six presets are people of those kinds; none is fitted to a real person. Each was
calibrated on the baseline only (¬ADR completion ≥ 88 %, checked by the tests); nothing was tuned
to a remapped result. "severe" is a seventh person outside the paper's range (about half the
targets within reach), as the participant the paper could not include.

:func:`preset_table` renders the parameters as the Markdown tables in the README and
``docs/simulation.md``.
"""

from __future__ import annotations

from typing import Any

from adr.sim.body import ReachRegion
from adr.sim.participant import ParticipantParams, SimulatedParticipant

__all__ = ["PAPER_PRESETS", "PRESETS", "make_participant", "preset_names", "preset_table"]

PRESETS: dict[str, ParticipantParams] = {
    # S1–S3: reach the whole gate, quick.
    "full": ParticipantParams(
        name="full",
        reach=ReachRegion(radius=(1.6,), twist_minus=0.95, twist_plus=0.95, twist_shrink=0.1),
        reaction_time=0.22,
        mt_slope=0.12,
        max_speed=2.0,
        max_twist_speed=2.0,
    ),
    # S6: reach limited unevenly (less forward-left than back-right), slower.
    "limited": ParticipantParams(
        name="limited",
        reach=ReachRegion(
            radius=(1.12, 0.1, -0.08, 0.05, 0.0),
            twist_minus=0.85,
            twist_plus=0.9,
            twist_shrink=0.12,
        ),
        reaction_time=0.28,
        mt_slope=0.18,
        max_speed=1.2,
        max_twist_speed=1.2,
        fatigue_time=1200.0,
    ),
    # S4: twist much weaker to one side (Z- < Z+); reach shrinks at strong twist.
    "twist_biased": ParticipantParams(
        name="twist_biased",
        reach=ReachRegion(
            radius=(1.3, 0.04, 0.0),
            twist_minus=0.76,
            twist_plus=0.95,
            twist_shrink=0.2,
        ),
        reaction_time=0.26,
        mt_slope=0.15,
        max_speed=1.5,
        max_twist_speed=1.0,
    ),
    # S5-like near-full reach, with an essential-tremor-like 5.5 Hz action tremor.
    "tremor": ParticipantParams(
        name="tremor",
        reach=ReachRegion(radius=(1.4,), twist_minus=0.88, twist_plus=0.88, twist_shrink=0.1),
        reaction_time=0.25,
        mt_slope=0.15,
        max_speed=1.6,
        max_twist_speed=1.6,
        tremor_hz=5.5,
        tremor_amplitude=0.03,
        tremor_twist=0.02,
        rest_tremor=0.15,
    ),
    # Near-full reach with a dent up-left: a region a convex hull fills in.
    "nonconvex": ParticipantParams(
        name="nonconvex",
        reach=ReachRegion(
            radius=(1.3, 0.0, 0.05),
            notch_deg=135.0,
            notch_width_deg=14.0,
            notch_depth=0.4,
            twist_minus=0.85,
            twist_plus=0.85,
            twist_shrink=0.1,
        ),
        reaction_time=0.25,
        mt_slope=0.15,
        max_speed=1.5,
        max_twist_speed=1.5,
    ),
    # Reach a little limited, with spasm bursts every ~15 s that throw the stick past it.
    "spasm": ParticipantParams(
        name="spasm",
        reach=ReachRegion(
            radius=(1.15, -0.05, 0.03),
            twist_minus=0.82,
            twist_plus=0.82,
            twist_shrink=0.12,
        ),
        reaction_time=0.28,
        mt_slope=0.17,
        max_speed=1.3,
        max_twist_speed=1.3,
        spasm_rate=1.0 / 15.0,
        spasm_duration=0.35,
        spasm_amplitude=0.45,
    ),
    # Outside the paper's range: about half the targets within reach, slow, tires fast.
    "severe": ParticipantParams(
        name="severe",
        reach=ReachRegion(
            radius=(0.78, 0.1, -0.05, 0.03, 0.0),
            twist_minus=0.75,
            twist_plus=0.8,
            twist_shrink=0.25,
        ),
        reaction_time=0.32,
        mt_slope=0.2,
        max_speed=0.9,
        max_twist_speed=0.9,
        fatigue_time=900.0,
        fatigue_speed=0.4,
        fatigue_reach=0.1,
    ),
}

#: The six presets of the kinds in the paper's population (each completes ≥ 88 % of ¬ADR).
PAPER_PRESETS: tuple[str, ...] = ("full", "limited", "twist_biased", "tremor", "nonconvex", "spasm")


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
        overrides: :class:`ParticipantParams` fields (``reaction_time=0.3``) or
            :class:`ReachRegion` fields (``twist_plus=0.4``), e.g.
            ``make_participant("full", 1, tremor_hz=6, tremor_amplitude=0.05)``.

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


# -- the tables ------------------------------------------------------------------------------

_DIRECTIONS = (
    ("+x", 0),
    ("+x +y", 45),
    ("+y", 90),
    ("−x +y", 135),
    ("−x", 180),
    ("−x −y", 225),
    ("−y", 270),
    ("+x −y", 315),
)
_REACH_ROWS: tuple[tuple[str, str], ...] = (
    *(
        (f"x–y reach toward {label} ({deg}°), of the gate", f"reach_{deg}")
        for label, deg in _DIRECTIONS
    ),
    ("notch: direction, width, depth", "notch"),
    ("twist Z− / Z+", "twist"),
    ("x–y reach lost at full twist", "twist_shrink"),
)

_ROWS: tuple[tuple[str, str, str], ...] = (
    ("reaction time", "reaction_time", "s"),
    ("stroke time a + b·bits: a", "mt_intercept", "s"),
    ("stroke time: b", "mt_slope", "s/bit"),
    ("peak speed x–y / twist", "speeds", "units/s"),
    ("aim (holds still within)", "aim", "units"),
    ("endpoint scatter per mean speed", "endpoint_noise", "s"),
    ("endpoint scatter floor", "noise_floor", "units"),
    ("gain learning: global / per direction", "rates", "per look"),
    ("direction generalisation (sd)", "direction_width_deg", "°"),
    ("extra aim scatter at first trial", "practice_boost", "×"),
    ("practice time constant", "practice_trials", "trials"),
    ("fatigue time constant (engaged)", "fatigue_time", "s"),
    ("recovery time constant / break", "recovery", "s"),
    ("speed / reach lost at full fatigue", "fatigue_loss", "fraction"),
    ("tremor centre ± jitter", "tremor_band", "Hz"),
    ("tremor amplitude x–y / twist", "tremor_amp", "units"),
    ("tremor amplitude modulation (sd of log)", "tremor_modulation", ""),
    ("spasms: every / length / size", "spasms", "s, s, units"),
)


def _g(v: float) -> str:
    return f"{v:.4g}"


def _cell(p: ParticipantParams, key: str) -> str:
    import math

    r = p.reach
    if key.startswith("reach_"):
        th = math.radians(float(key[6:]))
        c, sn = math.cos(th), math.sin(th)
        gate = 1.0 / max(abs(c), abs(sn)) if r.gate == "square" else 1.0
        return f"{r.limit(c, sn, 0.0) / gate:.0%}"
    if key == "notch":
        if r.notch_depth == 0.0 or r.notch_width_deg == 0.0:
            return "none"
        return f"{r.notch_deg:g}°, {r.notch_width_deg:g}°, {r.notch_depth:.0%}"
    if key == "twist":
        return f"{r.twist_minus:g} / {r.twist_plus:g}"
    if key == "twist_shrink":
        return f"{r.twist_shrink:.0%}"
    if key == "speeds":
        return f"{_g(p.max_speed)} / {_g(p.max_twist_speed)}"
    if key == "rates":
        return f"{_g(p.learn_rate)} / {_g(p.direction_rate)}"
    if key == "recovery":
        return f"{_g(p.recovery_time)} / {_g(p.break_seconds)}"
    if key == "fatigue_loss":
        return f"{p.fatigue_speed:.0%} / {p.fatigue_reach:.0%}"
    if key == "tremor_band":
        return (
            "none" if p.tremor_amplitude == 0.0 else f"{_g(p.tremor_hz)} ± {_g(p.tremor_jitter_hz)}"
        )
    if key == "tremor_amp":
        return (
            "—" if p.tremor_amplitude == 0.0 else f"{_g(p.tremor_amplitude)} / {_g(p.tremor_twist)}"
        )
    if key == "tremor_modulation":
        return "—" if p.tremor_amplitude == 0.0 else _g(p.tremor_modulation)
    if key == "spasms":
        if p.spasm_rate == 0.0:
            return "none"
        return f"{_g(1.0 / p.spasm_rate)} / {_g(p.spasm_duration)} / {_g(p.spasm_amplitude)}"
    return _g(getattr(p, key))


def preset_table(presets: dict[str, ParticipantParams] | None = None) -> str:
    """The presets' parameters as a Markdown table, one column per preset."""
    presets = PRESETS if presets is None else presets
    names = list(presets)
    head = "| parameter | unit | " + " | ".join(f"`{n}`" for n in names) + " |"
    sep = "|---|---|" + "---:|" * len(names)
    lines = [head, sep]
    for label, key in _REACH_ROWS:
        lines.append(f"| {label} | | " + " | ".join(_cell(presets[n], key) for n in names) + " |")
    for label, key, unit in _ROWS:
        lines.append(
            f"| {label} | {unit} | " + " | ".join(_cell(presets[n], key) for n in names) + " |"
        )
    return "\n".join(lines)
