"""Context maps: `switch(name, seconds)` crossfades the outputs of the old and the new map.

The fade's clock starts at the first tick after the switch (the switch call carries no time),
so with ticks at t1, t2, … the mix is (1 - w) A(u) + w B(u), w = (t - t1) / seconds.
"""

import numpy as np
import pytest

import adr
from test_runtime_support import disc_map

RATE = 100.0
DT = 1.0 / RATE
U = np.array([0.15, 0.05, 0.05])


def maps():
    return {"home": disc_map(0.4, 0.3), "street": disc_map(0.7, 0.6), "garden": disc_map(0.55, 0.2)}


def remapper(**options):
    # Without the guard, so that the first tick already gives the map (no interlock to clear).
    return adr.Remapper(maps(), guard=False, **options)


def ticks(r, t0, n, u=U):
    """n ticks of constant input from t0: (times, outputs, blends)."""
    t = t0 + np.arange(n) * DT
    out, blend = [], []
    for ti in t:
        out.append(r.step(u, ti))
        blend.append(r.state.crossfade)
    return t, np.array(out), np.array(blend)


def test_the_maps_differ_at_the_test_input():
    a, b, c = (m(U) for m in maps().values())
    assert (
        np.all(np.abs(a - b) > 0.05)
        and np.all(np.abs(c - a) > 0.01)
        and np.all(np.abs(c - b) > 0.01)
    )


def test_starting_context_is_chosen_by_name():
    r = remapper(context="street")
    np.testing.assert_array_equal(r.step(U, 0.0), maps()["street"](U))
    assert r.context == "street"


def test_first_context_is_the_default():
    r = remapper()
    np.testing.assert_array_equal(r.step(U, 0.0), maps()["home"](U))
    assert r.state.context == "home"


def test_crossfade_mix_is_linear_in_time_from_the_first_tick():
    a, b = maps()["home"](U), maps()["street"](U)
    r = remapper()
    ticks(r, 0.0, 10)
    r.switch("street", seconds=0.5)
    t, out, blend = ticks(r, 0.1, 80)
    w = np.clip((t - t[0]) / 0.5, 0.0, 1.0)
    np.testing.assert_allclose(blend, w, rtol=0.0, atol=1e-12)
    np.testing.assert_allclose(out, (1 - w)[:, None] * a + w[:, None] * b, rtol=0.0, atol=1e-12)


def test_crossfade_blend_never_decreases_and_output_moves_monotonically():
    a, b = maps()["home"](U), maps()["street"](U)
    r = remapper()
    ticks(r, 0.0, 5)
    r.switch("street", seconds=0.37)
    _, out, blend = ticks(r, 0.05, 60)
    assert np.all(np.diff(blend) >= 0.0)
    # Each component moves from A's value towards B's and never back.
    step = np.diff(out, axis=0) * np.sign(b - a)
    assert np.all(step >= -1e-15)
    assert np.all((out - np.minimum(a, b) >= -1e-15) & (np.maximum(a, b) - out >= -1e-15))


def test_crossfade_change_per_tick_is_bounded():
    a, b = maps()["home"](U), maps()["street"](U)
    r = remapper()
    previous = ticks(r, 0.0, 5)[1][-1]
    r.switch("street", seconds=0.5)
    _, out, _ = ticks(r, 0.05, 70)
    change = np.abs(np.diff(np.vstack([previous, out]), axis=0))
    assert np.all(change <= np.abs(b - a) * DT / 0.5 + 1e-12)


def test_crossfade_reaches_the_new_map_exactly_at_seconds():
    b = maps()["street"](U)
    r = remapper()
    ticks(r, 0.0, 5)
    r.switch("street", seconds=0.5)
    t, out, blend = ticks(r, 0.05, 70)
    done = np.flatnonzero(blend == 1.0)[0]
    assert t[done] - t[0] == pytest.approx(0.5, abs=1e-9)
    assert np.all(out[done:] == b)
    assert np.all(out[:done] != b)


def test_switch_during_a_crossfade_continues_from_the_current_mix():
    a, b = maps()["home"](U), maps()["street"](U)
    r = remapper()
    ticks(r, 0.0, 5)
    r.switch("street", seconds=0.5)
    _, first, _ = ticks(r, 0.05, 26)  # 0.25 s into the fade: half way
    np.testing.assert_allclose(first[-1], 0.5 * (a + b), rtol=0.0, atol=1e-12)
    r.switch("home", seconds=1.0)
    t, back, blend = ticks(r, 0.31, 120)
    # No jump at the switch, then linear from the half-way mix to A, arriving after 1 s.
    np.testing.assert_allclose(back[0], first[-1], rtol=0.0, atol=1e-12)
    w = np.clip((t - t[0]) / 1.0, 0.0, 1.0)[:, None]
    np.testing.assert_allclose(back, (1 - w) * 0.5 * (a + b) + w * a, rtol=0.0, atol=1e-12)
    assert np.all(back[-1] == a)


def test_switch_to_a_third_map_during_a_crossfade_fades_from_the_mix():
    a, b, c = (m(U) for m in maps().values())
    r = remapper()
    ticks(r, 0.0, 5)
    r.switch("street", seconds=0.4)
    _, first, _ = ticks(r, 0.05, 11)  # 0.1 s of 0.4: a quarter
    mix = 0.75 * a + 0.25 * b
    np.testing.assert_allclose(first[-1], mix, rtol=0.0, atol=1e-12)
    r.switch("garden", seconds=0.2)
    t, out, _ = ticks(r, 0.16, 40)
    w = np.clip((t - t[0]) / 0.2, 0.0, 1.0)[:, None]
    np.testing.assert_allclose(out, (1 - w) * mix + w * c, rtol=0.0, atol=1e-12)
    assert r.state.context == "garden" and np.all(out[-1] == c)


def test_switch_with_zero_seconds_is_immediate():
    b = maps()["street"](U)
    r = remapper()
    ticks(r, 0.0, 5)
    r.switch("street", seconds=0)
    assert r.state.context == "street" and r.state.crossfade == 1.0
    np.testing.assert_array_equal(r.step(U, 0.05), b)


def test_unknown_context_is_a_key_error_that_lists_the_names():
    r = remapper()
    with pytest.raises(KeyError) as e:
        r.switch("office")
    message = str(e.value)
    assert "office" in message and all(name in message for name in ("home", "street", "garden"))
    assert r.state.context == "home"


def test_unknown_starting_context_is_a_key_error_that_lists_the_names():
    with pytest.raises(KeyError, match="home.*street.*garden"):
        remapper(context="office")


@pytest.mark.parametrize("seconds", [-0.5, float("nan"), float("inf")])
def test_switch_with_invalid_seconds_is_a_value_error(seconds):
    r = remapper()
    with pytest.raises(ValueError, match="seconds"):
        r.switch("street", seconds)
    assert r.state.context == "home"


def test_crossfade_with_guard_fades_the_guarded_output():
    # With the guard on, the fade runs after the interlock has let go and mixes mapped outputs.
    a, b = maps()["home"](U), maps()["street"](U)
    r = adr.Remapper(maps())
    r.step([0.0, 0.0, 0.0], 0.0)
    n = 50
    for i in range(1, n + 1):  # a slow approach to U
        r.step(U * i / n, i * DT)
    r.switch("street", seconds=0.2)
    t, out, _ = ticks(r, (n + 1) * DT, 30)
    w = np.clip((t - t[0]) / 0.2, 0.0, 1.0)[:, None]
    np.testing.assert_allclose(out, (1 - w) * a + w * b, rtol=0.0, atol=1e-12)
