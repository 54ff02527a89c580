"""The simulated participant's gain learner is not fooled by the runtime.

A map built from samples that fill the cube [-s, s]^3 has the constant gain 1 / s (R_H / R_U = s
in every direction, twist stretched by Z = s), so the gain the participant should believe is
known exactly. The loop here is the task's own pattern, run through the real ``adr.Remapper``:
a trial starts when the stick is back at neutral, the target stays until the dot has been held
on it for 2 s, and the runtime is reset the moment a trial ends, so its start-up interlock
snaps the dot to neutral while the stick is still out (the snap the issue measured).
"""

from __future__ import annotations

import numpy as np
import pytest

import adr
from adr.sim import make_participant

RATE = 60.0
S = 0.8  # the map's hull half-side: gain 1 / S = 1.25


def constant_gain_map():
    rng = np.random.default_rng(0)
    xyz = rng.uniform(-S, S, size=(6000, 3))
    xyz[:8] = [[sx * S, sy * S, sz * S] for sx in (-1, 1) for sy in (-1, 1) for sz in (-1, 1)]
    return adr.build_map(xyz, max_gain=5.0, lookup="exact", z_bins=1, omit_unstable=False)


def believed_gains(participant, ctrl, trials=30, seed=1):
    """Plays ``trials`` center-out trials; the believed x–y gain at the start of each reach."""
    rng = np.random.default_rng(seed)
    targets = rng.choice([-0.6, -0.3, 0.3, 0.6], size=(trials, 3))
    shown = np.zeros(3)
    k = 0
    out = []
    delay = participant.params.reaction_time
    for target in targets:
        # Waiting for neutral: no target on screen.
        while True:
            t = k / RATE
            participant.observe(t, None, shown)
            _, u = participant.read()
            shown = ctrl.step(u, t)
            k += 1
            if np.hypot(u[0], u[1]) <= 0.05 and abs(u[2]) <= 0.05:
                break
        onset, held_since, sampled = k / RATE, None, False
        while k / RATE - onset < 10.0:
            t = k / RATE
            participant.observe(t, target, shown)
            _, u = participant.read()
            shown = ctrl.step(u, t)
            k += 1
            if not sampled and t >= onset + delay + 1.5 / RATE:
                out.append(participant.state.display_gain[0])
                sampled = True
            on = np.hypot(*(shown[:2] - target[:2])) <= 0.08 and abs(shown[2] - target[2]) <= 0.1
            held_since = (held_since if held_since is not None else t) if on else None
            if held_since is not None and t - held_since >= 2.0:
                break
        ctrl.reset()  # as the task did: the interlock snaps the dot while the stick is out
    return np.array(out)


@pytest.mark.parametrize(
    "preset, smoothing",
    [("full", False), ("limited", False), ("tremor", True)],
    ids=["full-ADR", "limited-ADR", "tremor-ADR_s"],
)
def test_believed_gain_at_reach_start_is_the_true_gain(preset, smoothing):
    # The issue measured, for "full" under ADR, a believed gain of 1.44-1.68 against a true
    # 1.17 at the start of a reach (the snap and the decayed sums during the hold), and under
    # ADR_s with tremor a median 0.82 against a true 1.24 (smoothing read as a low gain).
    # After the training-like first 10 trials, the believed gain must be within 10 % of 1/S.
    remap = constant_gain_map()
    np.testing.assert_allclose(remap(np.array([0.4, -0.2, 0.3])), [0.5, -0.25, 0.375], atol=1e-9)
    participant = make_participant(preset, seed=3)
    gains = believed_gains(participant, adr.Remapper(remap, smoothing=smoothing))
    late = gains[10:]
    assert np.all(np.abs(late / (1.0 / S) - 1.0) < 0.10), late
