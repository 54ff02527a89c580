"""The rebuild hint: `Remapper.saturation` counts time at and beyond the map's reach per 45°
sector; `adr drive` and `adr live` say when the reach has drifted, and nothing else changes."""

from __future__ import annotations

import numpy as np

import adr
from adr import _core
from adr.drive import status_line
from adr.input import ReplaySource
from adr.live import Layout, LiveSession
from test_runtime_support import disc_map

RATE = 60.0


def hold_at(r, u, seconds, t0=0.0):
    """Glides from neutral to u in 1 s (slow enough for the guard), then holds it."""
    u = np.asarray(u, dtype=float)
    n_ramp, n_hold = int(RATE), int(seconds * RATE)
    s = np.concatenate([np.linspace(0.0, 1.0, n_ramp), np.ones(n_hold)])
    t = t0 + np.arange(len(s)) / RATE
    out = [r.step(si * u, ti) for si, ti in zip(s, t)]
    return t[-1] + 1.0 / RATE, np.array(out)


def test_pushing_past_the_recorded_reach_to_the_right_suggests_a_new_recording():
    m = disc_map(0.4)
    r = adr.Remapper(m)
    r.step([0.0, 0.0, 0.0], 0.0)
    t, out = hold_at(r, [0.7, 0.0, 0.0], 30.0, 1.0 / RATE)
    sat = r.saturation
    assert sat.drifted == (0,)
    assert sat.beyond[0] > 0.9 and sat.active[0] > 10.0
    assert sat.hint is not None and "toward the right" in sat.hint and "record again" in sat.hint
    # Said, never acted on: the same map, and its output, as without the statistic.
    assert r.state.context == "default"
    np.testing.assert_allclose(out[-1], m([0.7, 0.0, 0.0]), atol=1e-12)


def test_staying_within_the_reach_gives_no_hint():
    m = disc_map(0.4)
    r = adr.Remapper(m)
    r.step([0.0, 0.0, 0.0], 0.0)
    t = 1.0 / RATE
    # The reach of the twist bin at z = 0 (the statistic measures against the raw twist's bin).
    reach = _core.hull_reach(m.profile.bin_hulls[m.bin_of(0.0)], "square")
    for deg in np.arange(0, 360, 45) + 10:
        # 90 % of the way to the recorded reach in that direction (R_H = ratio * R_U).
        a = np.radians(deg)
        rad = 0.9 * reach[deg] / max(abs(np.cos(a)), abs(np.sin(a)))
        t, _ = hold_at(r, [rad * np.cos(a), rad * np.sin(a), 0.0], 10.0, t)
        t, _ = hold_at(r, [0.0, 0.0, 0.0], 0.5, t)
    assert r.saturation.drifted == () and r.saturation.hint is None
    assert sum(r.saturation.active) > 30.0


def test_a_switch_or_reset_starts_the_statistic_afresh():
    r = adr.Remapper({"home": disc_map(0.4), "street": disc_map(0.7, seed=1)})
    r.step([0.0, 0.0, 0.0], 0.0)
    t, _ = hold_at(r, [0.7, 0.0, 0.0], 30.0, 1.0 / RATE)
    assert r.saturation.drifted == (0,)
    r.switch("street", 0.0)
    assert r.saturation.drifted == () and sum(r.saturation.active) == 0.0
    hold_at(r, [0.7, 0.0, 0.0], 5.0, t)
    r.reset()
    assert sum(r.saturation.active) == 0.0


def test_drive_status_line_carries_the_hint():
    r = adr.Remapper(disc_map(0.4))
    r.step([0.0, 0.0, 0.0], 0.0)
    hold_at(r, [0.7, 0.0, 0.0], 30.0, 1.0 / RATE)
    line = status_line(60.0, r.state, 0, r.saturation.hint)
    assert line.endswith(r.saturation.hint) and "guard" in line
    assert "|" not in status_line(60.0, r.state, 0, None)


def test_live_panel_shows_the_hint():
    m = disc_map(0.4)
    n = int(32 * RATE)
    s = np.minimum(1.0, np.arange(n) / RATE)
    xyz = s[:, None] * np.array([[0.7, 0.0, 0.0]])
    src = ReplaySource((xyz, np.arange(n) / RATE), realtime=False)
    session = LiveSession(adr.Remapper(m), src, Layout.fit(1000, 700))
    for _ in range(n):
        vm = session.tick()
    lines = [line.text for line in vm.status]
    rebuild = [line for line in vm.status if line.text.startswith("rebuild")]
    assert rebuild and rebuild[0].level == "warn", lines
    assert "toward the right" in " ".join(lines)
