"""The 3D center-out reaching task: targets, trials, the study protocol, logs and the window.

Headless use needs no display: ``adr.task.window`` (the only pyglet module) is imported only
when a window is opened.
"""

from .conditions import CONDITIONS, identity_map, make_controller
from .logs import CONDITION_OF_PHASE, PHASES, TICK_COLUMNS, TRIAL_COLUMNS, read_ticks, read_trials
from .protocol import (
    TICK_RATE,
    PhaseRunner,
    Session,
    SessionMismatch,
    TaskOptions,
    TaskView,
    baseline_samples,
    run_phase,
    run_protocol,
)
from .targets import (
    LEVELS,
    N_TARGETS,
    condition_order,
    grid,
    presentation_order,
    target,
    training_draw,
)
from .trial import FINAL_STATES, STATES, Trial, TrialConfig

__all__ = [
    "CONDITIONS",
    "CONDITION_OF_PHASE",
    "FINAL_STATES",
    "LEVELS",
    "N_TARGETS",
    "PHASES",
    "STATES",
    "TICK_COLUMNS",
    "TICK_RATE",
    "TRIAL_COLUMNS",
    "PhaseRunner",
    "Session",
    "SessionMismatch",
    "TaskOptions",
    "TaskView",
    "Trial",
    "TrialConfig",
    "baseline_samples",
    "condition_order",
    "grid",
    "identity_map",
    "make_controller",
    "presentation_order",
    "read_ticks",
    "read_trials",
    "run_phase",
    "run_protocol",
    "target",
    "training_draw",
]
