"""Simulated participants: person models that play the task through the joystick interface.

See :mod:`adr.sim.participant` for the model and :mod:`adr.sim.presets` for named people.
"""

from adr.sim.participant import (
    ParticipantParams,
    ParticipantState,
    ReachRegion,
    SimulatedParticipant,
)
from adr.sim.presets import PRESETS, make_participant, preset_names

__all__ = [
    "PRESETS",
    "ParticipantParams",
    "ParticipantState",
    "ReachRegion",
    "SimulatedParticipant",
    "make_participant",
    "preset_names",
]
