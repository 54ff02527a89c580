"""The conditions differ only in the map: ¬ADR runs the same runtime with the identity map."""

import numpy as np
import pytest

import adr
from adr.task import TaskOptions, identity_map, make_controller, read_ticks, run_protocol
from adr.task.scripted import ScriptedSource


def test_identity_map_returns_its_input():
    u = np.random.default_rng(1).uniform(-1, 1, (5000, 3))
    np.testing.assert_allclose(identity_map()(u), u, atol=1e-12, rtol=0)


def test_noADR_runs_through_the_remapper_with_a_guard():
    c = make_controller("noADR")
    assert isinstance(c, adr.Remapper)
    # The start-up interlock: a deflected stick at start gives neutral, as in every condition.
    assert np.array_equal(c.step([0.6, 0.0, 0.0], 0.0), np.zeros(3))
    assert c.state.interlocked


class Dropouts:
    """The scripted stand-in with its sample missing now and then (short and long gaps)."""

    def __init__(self):
        self.inner = ScriptedSource()
        self.k = 0

    def observe(self, *args):
        self.inner.observe(*args)

    def read(self):
        t, u = self.inner.read()
        self.k += 1
        if self.k % 97 < 3 or 500 <= self.k % 1000 < 530:  # 3 ticks, and 0.5 s > max_hold
            return t, None
        return t, u

    def close(self):
        self.inner.close()


def _ticks_of_phase_adr(folder, map_file, factory):
    opts = TaskOptions("P01", targets=12, hold=0.5, timeout=4.0, break_every=100)
    run_protocol(
        folder, opts, Dropouts(), phase="ADR", map_path=map_file, controller_factory=factory
    )
    return read_ticks(folder / "ticks.csv")


def test_identity_map_gives_the_same_commands_in_noADR_and_ADR_tick_for_tick(tmp_path):
    # An "ADR" map that stretches nothing, built from a person's recording (so it carries
    # their speed bound), against the ¬ADR controller given the same map's guard limits.
    from adr.example import synthetic_recording

    xyz, t = synthetic_recording(seconds=60.0)
    remap = adr.build_map(xyz, t, max_gain=1.0, twist="keep", lookup="exact")
    map_file = tmp_path / "identity.npz"
    remap.save(map_file)

    as_adr = _ticks_of_phase_adr(tmp_path / "adr", map_file, make_controller)
    as_noadr = _ticks_of_phase_adr(
        tmp_path / "noadr", map_file, lambda cond, m: make_controller("noADR", m)
    )
    assert len(as_adr["t"]) == len(as_noadr["t"]) > 500
    assert np.array_equal(as_adr["state"], as_noadr["state"])
    assert np.array_equal(as_adr["fault"], as_noadr["fault"])
    assert as_adr["fault"].sum() > 50  # the dropouts did reach the guard
    for k in ("cmd_x", "cmd_y", "cmd_z"):
        np.testing.assert_allclose(as_adr[k], as_noadr[k], atol=1e-12, rtol=0)


class SlowReturn(ScriptedSource):
    """The scripted stand-in that lets the stick come back to neutral slowly between trials."""

    def read(self):
        if self._target is None and not self._closed:
            self._u = self._u - np.clip(self._u, -0.04, 0.04)
            return self._t, self._u.copy()
        return super().read()


def test_the_dot_follows_the_stick_back_to_neutral_between_trials(tmp_path):
    # The controller is reset when a trial's clock starts (the stick at neutral), not when its
    # target is drawn: while the stick comes back the dot shows the map of the stick, as in
    # ¬ADR, instead of snapping to neutral under the start-up interlock.
    from adr.example import synthetic_recording

    xyz, t = synthetic_recording(seconds=60.0)
    remap = adr.build_map(xyz, t)
    opts = TaskOptions("P01", targets=8, hold=0.5, timeout=4.0, break_every=100)
    run_protocol(tmp_path, opts, SlowReturn(), phase="ADR", map_path=_saved(remap, tmp_path))
    tk = read_ticks(tmp_path / "ticks.csv")
    waiting = (tk["t"] < 0) & (tk["trial"] > 0)
    raw = np.column_stack([tk["raw_x"], tk["raw_y"], tk["raw_z"]])[waiting]
    cmd = np.column_stack([tk["cmd_x"], tk["cmd_y"], tk["cmd_z"]])[waiting]
    assert np.abs(raw).max() > 0.3  # the stick was well away from neutral while waiting
    np.testing.assert_allclose(cmd, remap(raw), atol=1e-12)


def _saved(remap, folder):
    path = folder / "map.given.npz"
    remap.save(path)
    return path


@pytest.mark.parametrize("condition", ["ADR", "ADR_s"])
def test_remapped_condition_without_a_map_is_refused(condition):
    with pytest.raises(ValueError, match="needs a map"):
        make_controller(condition)
