"""Simulated participants: person models that play the task through the joystick interface.

See :mod:`adr.sim.participant` for the model, :mod:`adr.sim.presets` for named people and
:mod:`adr.sim.population` for people drawn at random.
"""

from adr.sim.body import ReachRegion
from adr.sim.participant import ParticipantParams, ParticipantState, SimulatedParticipant
from adr.sim.presets import PAPER_PRESETS, PRESETS, make_participant, preset_names, preset_table

__all__ = [
    "PAPER_PRESETS",
    "PRESETS",
    "ParticipantParams",
    "ParticipantState",
    "ReachRegion",
    "SimulatedParticipant",
    "make_participant",
    "preset_names",
    "preset_table",
]
