"""The trial state machine: neutral start, hold, resets, timeout, scores."""

import numpy as np
import pytest

from adr.task.trial import STATES, Trial, TrialConfig

DT = 1 / 60
TARGET = np.array([0.4, -0.4, 0.8])
ZERO = np.zeros(3)


def run(trial, commands, t0=0.0, raws=None):
    """Feed commands one tick apart; raw equals the command unless given."""
    states = []
    for k, cmd in enumerate(commands):
        raw = cmd if raws is None else raws[k]
        states.append(trial.update(t0 + k * DT, raw, np.asarray(cmd, float)))
    return states


def test_states_are_the_documented_ones():
    assert STATES == ("waiting_neutral", "reaching", "holding", "done", "timeout")


def test_trial_waits_for_neutral_before_its_clock_starts():
    tr = Trial(TARGET)
    off = np.array([0.3, 0.0, 0.0])
    states = run(tr, [off] * 5)
    assert states == ["waiting_neutral"] * 5
    assert not tr.target_shown and tr.start is None
    assert run(tr, [ZERO], t0=5 * DT) == ["reaching"]
    assert tr.target_shown
    assert tr.start == pytest.approx(5 * DT)


def test_neutral_needs_both_position_and_twist_near_zero():
    tr = Trial(TARGET)
    assert not tr.is_neutral(np.array([0.0, 0.0, 0.06]))
    assert not tr.is_neutral(np.array([0.04, 0.04, 0.0]))  # 0.057 from the centre
    assert tr.is_neutral(np.array([0.03, 0.03, 0.05]))
    assert not tr.is_neutral(None)
    assert not tr.is_neutral(np.array([np.nan, 0, 0]))


def test_missing_samples_do_not_start_a_trial():
    tr = Trial(TARGET)
    for k in range(3):
        assert tr.update(k * DT, None, ZERO) == "waiting_neutral"


def test_completion_requires_the_full_hold():
    tr = Trial(TARGET)
    run(tr, [ZERO])
    # On target from tick 1: the hold starts then and needs 2 s = 120 ticks more.
    states = run(tr, [TARGET] * 121, t0=DT)
    assert states[0] == "holding"
    assert states[119] == "holding"
    assert states[120] == "done"
    assert tr.completed_at == pytest.approx(121 * DT)
    assert tr.first_reach == pytest.approx(DT)


def test_leaving_the_tolerance_resets_the_hold():
    tr = Trial(TARGET)
    run(tr, [ZERO])
    away = TARGET + np.array([0.09, 0.0, 0.0])  # just outside the 0.08 position tolerance
    states = run(tr, [TARGET] * 100 + [away] + [TARGET] * 121, t0=DT)
    assert states[99] == "holding" and states[100] == "reaching"
    assert states[101] == "holding"
    assert states[220] == "holding" and states[221] == "done"
    assert tr.first_reach == pytest.approx(DT)


def test_size_outside_tolerance_is_not_on_target():
    tr = Trial(TARGET)
    assert tr.on_target(TARGET + [0.05, 0.05, 0.09])
    assert not tr.on_target(TARGET + [0.0, 0.0, 0.11])
    assert not tr.on_target(TARGET + [0.06, 0.06, 0.0])  # 0.085 away in x-y


def test_trial_times_out_after_the_limit_from_its_start():
    tr = Trial(TARGET, TrialConfig(timeout=1.0, hold=0.5))
    run(tr, [np.array([0.5, 0, 0])] * 10)  # waiting: does not count
    states = run(tr, [ZERO] * 61, t0=10 * DT)
    assert states[59] == "reaching" and states[60] == "timeout"
    assert tr.completed_at is None and tr.first_reach is None
    assert tr.ended_at == pytest.approx(1.0)


def test_finished_trial_ignores_further_ticks():
    tr = Trial(TARGET, TrialConfig(timeout=1.0, hold=0.5))
    run(tr, [ZERO] * 61)
    assert tr.state == "timeout"
    assert tr.update(5.0, TARGET, TARGET) == "timeout"


def test_centre_target_completes_from_neutral_without_moving():
    tr = Trial(ZERO)
    states = run(tr, [ZERO] * 121)
    assert states[0] == "holding" and states[-1] == "done"
    assert tr.first_reach == 0.0 and tr.path_length == 0.0


def test_path_lengths_count_from_the_start_only():
    tr = Trial(TARGET)
    raws = [np.array([0.5, 0, 0]), ZERO, np.array([0.3, 0.4, 0.0]), None, np.array([0.3, 0.4, 0.0])]
    cmds = [np.array([0.5, 0, 0]), ZERO, np.array([0.6, 0.8, 0.0]), ZERO, np.array([0.6, 0.8, 0.0])]
    for k in range(5):
        tr.update(k * DT, raws[k], cmds[k])
    assert tr.path_length == pytest.approx(1.0 + 1.0 + 1.0)
    assert tr.raw_path_length == pytest.approx(0.5)  # steps next to the missing sample left out


def test_hold_progress_grows_to_one():
    tr = Trial(ZERO)
    tr.update(0.0, ZERO, ZERO)
    assert tr.hold_progress(1.0) == pytest.approx(0.5)
    assert tr.hold_progress(5.0) == 1.0


def test_time_going_back_is_refused():
    tr = Trial(TARGET)
    tr.update(1.0, ZERO, ZERO)
    with pytest.raises(ValueError, match="time went back"):
        tr.update(0.5, ZERO, ZERO)


@pytest.mark.parametrize(
    "kw", [{"hold": 0}, {"timeout": float("nan")}, {"hold": 5, "timeout": 4}, {"position_tol": -1}]
)
def test_config_refuses_bad_rules(kw):
    with pytest.raises(ValueError):
        TrialConfig(**kw)


def test_path_splits_into_reach_and_hold_at_the_first_reach():
    # Hand-worked: neutral start, two steps of 0.2 reach the target at x = 0.4 (tolerance
    # 0.08), then a wobble of 0.05 out and back during the hold.
    from adr.task.trial import Trial, TrialConfig

    tr = Trial(np.array([0.4, 0.0, 0.0]), TrialConfig(hold=1.0, timeout=5.0))
    xs = [0.0, 0.2, 0.4, 0.45, 0.4]
    for k, x in enumerate(xs):
        u = np.array([x, 0.0, 0.0])
        tr.update(k / 60, u, u)
    assert tr.first_reach == pytest.approx(2 / 60)
    assert tr.reach_path_length == pytest.approx(0.4)
    assert tr.raw_reach_path_length == pytest.approx(0.4)
    assert tr.path_length == pytest.approx(0.5)
    assert tr.raw_path_length - tr.raw_reach_path_length == pytest.approx(0.1)


def test_a_trial_that_never_reaches_is_all_reach_phase():
    from adr.task.trial import Trial, TrialConfig

    tr = Trial(np.array([0.8, 0.0, 0.0]), TrialConfig(hold=0.5, timeout=1.0))
    for k in range(61):
        u = np.array([0.3 * (k % 2), 0.0, 0.0])
        tr.update(k / 60, u, u)
    assert tr.state == "timeout" and tr.first_reach is None
    assert tr.reach_path_length == tr.path_length > 0
