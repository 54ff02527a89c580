"""The pyglet window under a virtual display: pixels of a known command, a bounded real run."""

import numpy as np
import pytest

from adr.task import PhaseRunner, Session, TaskOptions, TaskView, read_trials, target
from adr.task.scripted import ScriptedSource

# 400 x 400 window, 60 px margins: the control square is 280 px, centred at (200, 200).
SIZE = 400


def view(**kw):
    base = dict(
        phase="baseline",
        condition="noADR",
        label="No remapping",
        status="running",
        state="reaching",
        trial=3,
        n_trials=125,
        target=np.array([-0.4, -0.4, 0.0]),
        shown=np.array([0.5, 0.5, 0.0]),
        on_target=False,
        hold_progress=0.0,
        message=None,
        position_tol=0.08,
        size_tol=0.1,
    )
    base.update(kw)
    return TaskView(**base)


@pytest.fixture
def window(x_display):
    from adr.task.window import TaskWindow

    w = TaskWindow(width=SIZE, height=SIZE)
    w.window.dispatch_events()
    yield w
    w.close()


def rgb(pixels, x, y):
    return tuple(int(v) for v in pixels[int(y), int(x), :3])


def test_layout_puts_commands_on_the_control_square(x_display):
    from adr.task.window import Layout

    lay = Layout(SIZE, SIZE)
    assert lay.half == 140.0
    assert lay.position(0.0, 0.0) == (200.0, 200.0)
    assert lay.position(1.0, -1.0) == (340.0, 60.0)
    assert lay.radius(-1.0) == pytest.approx(140 * 0.04)
    assert lay.radius(0.0) == pytest.approx(21.0)


def test_window_draws_target_and_dot_at_their_pixels(window):
    from adr.task.window import COLORS

    window.draw(view())
    px = window.pixels()
    assert px.shape[:2] == (SIZE, SIZE)
    # The target (-0.4, -0.4) at (144, 144), the dot (0.5, 0.5) at (270, 270): radius 21 px.
    assert rgb(px, 144, 144) == COLORS["target"]
    assert rgb(px, 144 + 18, 144) == COLORS["target"]
    assert rgb(px, 144 + 25, 144) == COLORS["background"]
    assert rgb(px, 270, 270) == COLORS["dot"]
    assert rgb(px, 270 + 20, 270) == COLORS["dot"]  # the ring at the dot's size
    assert rgb(px, 270 + 10, 270) == COLORS["background"]  # the ring is hollow
    assert rgb(px, 270 + 25, 270) == COLORS["background"]
    assert rgb(px, 100, 300) == COLORS["background"]


def test_dot_size_follows_twist(window):
    from adr.task.window import COLORS

    window.draw(view(shown=np.array([0.5, 0.5, 1.0])))  # radius 140 * 0.26 = 36.4 px
    px = window.pixels()
    assert rgb(px, 270 + 35, 270) == COLORS["dot"]
    assert rgb(px, 270 + 20, 270) == COLORS["background"]


def test_on_target_turns_green_and_the_hold_ring_grows_clockwise(window):
    from adr.task.window import COLORS

    window.draw(view(on_target=True, hold_progress=0.5, state="holding"))
    px = window.pixels()
    assert rgb(px, 144, 144) == COLORS["target_on"]
    # The ring (radius 31 px) starts at 12 o'clock; half done covers the right side only.
    assert rgb(px, 144 + 31, 144) == COLORS["hold"]
    assert rgb(px, 144 - 31, 144) == COLORS["background"]


def test_break_screen_shows_neither_target_nor_dot(window):
    from adr.task.window import COLORS

    window.draw(view(status="break", state=None, message="Take a rest"))
    px = window.pixels()
    assert rgb(px, 144, 144) == COLORS["background"]
    assert rgb(px, 270, 270) == COLORS["background"]


class Constant:
    """Neutral for the first read, then a fixed deflection."""

    def __init__(self, u):
        self.u, self.reads = np.asarray(u, float), 0

    def read(self):
        self.reads += 1
        return 0.0, (np.zeros(3) if self.reads == 1 else self.u.copy())

    def close(self):
        pass


def test_a_bounded_real_time_run_draws_the_command_and_stops(window, tmp_path, monkeypatch):
    from adr.task.window import COLORS, Layout

    opts = TaskOptions("P01", targets=3, timeout=5.0)
    with Session(tmp_path, opts) as s:
        tgt = target(s.targets("baseline")[0])
        # A command at least 0.9 away from the target on both axes: the two never overlap.
        cmd = np.array([-0.9 if tgt[0] > 0 else 0.9, -0.9 if tgt[1] > 0 else 0.9, 0.4])
        runner = PhaseRunner(s, "baseline", Constant(cmd))
        monkeypatch.setattr(window, "_button_pressed", lambda source: True)
        window.run(runner, max_frames=20, min_break=0.0)
        assert runner.status == "stopped" and "20 frames" in runner.stop_reason
        v = window.last_view
        np.testing.assert_allclose(v.shown, cmd)
        np.testing.assert_array_equal(v.target, tgt)
        window.draw(v)
        px = window.pixels()
    lay = Layout(SIZE, SIZE)
    assert rgb(px, *lay.position(cmd[0], cmd[1])) == COLORS["dot"]
    assert rgb(px, *lay.position(tgt[0], tgt[1])) == COLORS["target"]
    assert len(read_trials(tmp_path / "trials.csv")["trial"]) == 0  # the cut trial is not logged


def test_window_runs_a_phase_to_the_end(window, tmp_path, monkeypatch):
    opts = TaskOptions("P01", training_targets=2, hold=0.2, timeout=3.0)
    with Session(tmp_path, opts) as s:
        runner = PhaseRunner(s, "training", ScriptedSource(max_step=0.2, gain=0.5))
        monkeypatch.setattr(window, "_button_pressed", lambda source: True)
        window.run(runner, max_frames=600, min_break=0.0)
        assert runner.status == "finished"
    tr = read_trials(tmp_path / "trials.csv")
    assert tr["trial"].tolist() == [0, 1] and tr["completed"].tolist() == [1, 1]


def test_break_waits_for_a_press(window, tmp_path):
    with Session(tmp_path, TaskOptions("P01", training_targets=2)) as s:
        runner = PhaseRunner(s, "training", ScriptedSource())
        window.run(runner, max_frames=10)
        assert runner.stop_reason == "stopped after 10 frames" and runner.index == 0
        assert window.last_view.status == "break" and "Press a button" in window.last_view.message


def bright_outside_the_square(px, lay, top_band=50):
    """Pixels of text (bright) outside the control square, below the top band of the label
    and counter."""
    cx, cy = lay.centre
    x0, x1, y0, y1 = cx - lay.half - 2, cx + lay.half + 2, cy - lay.half - 2, cy + lay.half + 2
    bright = px[:, :, :3].min(axis=2) > 160
    ys, xs = np.nonzero(bright)
    keep = ys < px.shape[0] - top_band
    outside = (xs < x0) | (xs > x1) | (ys < y0) | (ys > y1)
    return list(zip(xs[keep & outside].tolist(), ys[keep & outside].tolist()))


@pytest.mark.parametrize(
    "kw",
    [
        dict(status="break", state=None, target=None, message="No remapping: 125 targets. "
             "Press a button or key to start."),
        dict(state="waiting_neutral", target=None, message="Return the stick to the centre: "
             "the next target appears when it is there."),
    ],
)  # fmt: skip
def test_start_and_between_trial_messages_stay_inside_the_square(window, kw):
    from adr.task.window import Layout

    window.draw(view(**kw))
    px = window.pixels()
    assert (px[:, :, :3].min(axis=2) > 160).sum() > 100  # the text was drawn
    assert bright_outside_the_square(px, Layout(SIZE, SIZE)) == []


def test_the_mouse_maps_the_drawn_square_to_the_stick_range(window):
    from adr.input import MouseKeyboardSource
    from adr.task.window import Layout

    mouse = MouseKeyboardSource(window=window.window, area=window.square)
    lay = Layout(SIZE, SIZE)
    (cx, cy), half = lay.centre, lay.half
    m = mouse.edge_margin
    for (px, py), want in (
        ((cx, cy), (0.0, 0.0)),
        ((cx + half, cy + half), (1.0, 1.0)),  # the square's corner is the stick's corner
        ((cx - half, cy + half), (-1.0, 1.0)),
        ((cx + (half - m) / 2, cy - (half - m) / 2), (0.5, -0.5)),
    ):
        window.window.dispatch_event("on_mouse_motion", px, py, 0, 0)
        window.window.dispatch_events()  # a window queues events until it dispatches them
        _, u = mouse.read()
        np.testing.assert_allclose(u[:2], want, atol=1e-9)
    mouse.close()


def test_escape_is_reported_as_escape(window, tmp_path):
    from pyglet.window import key

    with Session(tmp_path, TaskOptions("P01", training_targets=2)) as s:
        runner = PhaseRunner(s, "training", ScriptedSource())
        window.window.dispatch_event("on_key_press", key.ESCAPE, 0)
        window.run(runner, max_frames=10)
        assert runner.status == "stopped" and runner.stop_reason == "Escape was pressed"
