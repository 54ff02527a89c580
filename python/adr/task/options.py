"""The options of a study session: what a participant is shown and how it is scored."""

from __future__ import annotations

import re
from dataclasses import asdict, dataclass, field
from typing import Any
from collections.abc import Mapping

from .targets import N_TARGETS, check_order, derive_seed
from .trial import TrialConfig

__all__ = ["TaskOptions"]

_ID = re.compile(r"[A-Za-z0-9][A-Za-z0-9_.-]{0,63}")


@dataclass(frozen=True)
class TaskOptions:
    """Everything that decides what a participant is shown and how it is scored.

    A resumed session must have the same options (compared after :meth:`resolved`); the
    input device, the display and which phase to run may change between sittings.

    Attributes:
        participant: ID, letters, digits and ``_ . -`` (it goes into every log row).
        seed: seed of all presentation orders; None derives it from the participant ID.
        order: ("ADR", "ADR_s") or the reverse; None balances it across the sessions in the
            folder's parent folder when the session is created (see
            :func:`adr.task.targets.condition_order`); a resume keeps the recorded order.
        position_tol, size_tol, hold, timeout, neutral_tol, twist_neutral_tol: the trial
            rules (see :class:`adr.task.trial.TrialConfig`).
        break_every: a break screen after every this many targets of a phase.
        training_targets: targets in the training phase.
        targets: targets in each of baseline, ADR and ADR_s: the first ones of each phase's
            order; None for all 125 (the protocol). Fewer are for pilots and tests.
        map_options: keyword options for :func:`adr.build_map` after the baseline.
    """

    participant: str
    seed: int | None = None
    order: tuple[str, str] | None = None
    # The trial rules, flat for the command line and the session file; defaults from TrialConfig.
    position_tol: float = TrialConfig.position_tol
    size_tol: float = TrialConfig.size_tol
    hold: float = TrialConfig.hold
    timeout: float = TrialConfig.timeout
    neutral_tol: float = TrialConfig.neutral_tol
    twist_neutral_tol: float = TrialConfig.twist_neutral_tol
    break_every: int = 25
    training_targets: int = 25
    targets: int | None = None
    map_options: Mapping[str, Any] = field(default_factory=dict)

    def __post_init__(self) -> None:
        if not isinstance(self.participant, str) or not _ID.fullmatch(self.participant):
            raise ValueError(
                f"participant ID must be 1-64 letters, digits, '_', '.' or '-' (starting with "
                f"a letter or digit), got {self.participant!r}"
            )
        self.trial_config()  # checks the rule values
        for name, lo, hi in (
            ("break_every", 1, None),
            ("training_targets", 1, N_TARGETS),
            ("targets", 1, N_TARGETS),
        ):
            v = getattr(self, name)
            if v is None and name == "targets":
                continue
            if isinstance(v, bool) or not isinstance(v, int) or v < lo or (hi and v > hi):
                raise ValueError(f"{name} must be a whole number in {lo}..{hi or 'inf'}, got {v!r}")
        if self.seed is not None and (
            isinstance(self.seed, bool) or not isinstance(self.seed, int) or self.seed < 0
        ):
            raise ValueError(f"seed must be a non-negative whole number, got {self.seed!r}")
        if self.order is not None:
            check_order(self.order)

    def trial_config(self) -> TrialConfig:
        """The trial rules these options set."""
        return TrialConfig(
            position_tol=self.position_tol,
            size_tol=self.size_tol,
            hold=self.hold,
            timeout=self.timeout,
            neutral_tol=self.neutral_tol,
            twist_neutral_tol=self.twist_neutral_tol,
        )

    def resolved(self) -> dict[str, Any]:
        """The options as plain JSON data, with the seed filled in (the order as given)."""
        d = asdict(self)
        d["seed"] = self.seed if self.seed is not None else derive_seed("seed", self.participant)
        d["order"] = None if self.order is None else list(self.order)
        d["map_options"] = dict(self.map_options)
        return d
