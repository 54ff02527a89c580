"""The pairwise preference loop: its log, resume, judges, task blocks, and a simulated person."""

import hashlib
import io
import json

import numpy as np
import pytest

from adr.task import TaskOptions, run_protocol
from adr.task.scripted import ScriptedSource
from adr.tune.ask import (
    ASK_LOG,
    RECOMMENDED_FILE,
    AskStopped,
    Block,
    TaskBlocks,
    ask,
    read_log,
    simulated_judge,
    subspace,
    terminal_judge,
    window_judge,
)
from adr.tune.preference import PreferenceModel

# A known utility over a 2-d cube; the loop only sees the scores of the blocks.
OPT = np.array([0.8, 0.3])


def decode(u):
    return {"map_options": {"gamma": 0.5 + float(u[0])}, "runtime_options": {"x": float(u[1])}}


def fake_block(options, k, label):
    u = np.array([options["map_options"]["gamma"] - 0.5, options["runtime_options"]["x"]])
    return Block(label, score=-float(np.sum((u - OPT) ** 2)), summary={"k": k})


def tree_digest(folder):
    h = hashlib.sha256()
    for p in sorted(folder.rglob("*")):
        h.update(str(p.relative_to(folder)).encode())
        if p.is_file():
            h.update(p.read_bytes())
    return h.hexdigest()


@pytest.fixture
def study(tmp_path):
    folder = tmp_path / "study"
    folder.mkdir()
    (folder / "map.npz").write_bytes(b"the person's map")
    return folder


def run(study, out, rounds, judge=None, block=fake_block, **kw):
    return ask(
        study,
        out,
        decode=decode,
        start=[0.5, 0.5],
        run_block=block,
        judge=judge or simulated_judge(0.0),
        rounds=rounds,
        **kw,
    )


def test_the_loop_logs_each_round_and_recommends_the_best(study, tmp_path):
    before = tree_digest(study)
    out = tmp_path / "out"
    result = run(study, out, 12)
    header, rounds = read_log(out / ASK_LOG)
    assert result.rounds == len(rounds) == 12 and result.stopped is None
    assert header["start"] == [0.5, 0.5] and header["study"] == str(study.resolve())
    # The first pair is the start against the model's first proposal.
    first = PreferenceModel(2, start=[0.5, 0.5]).propose()
    assert rounds[0]["a"] == [0.5, 0.5] and rounds[0]["b"] == first[1].tolist()
    # The current best is shown first in even rounds, second in odd ones.
    assert [r["incumbent"] for r in rounds[:4]] == ["a", "b", "a", "b"]
    for r in rounds:
        assert r["options_a"] == decode(r["a"]) and r["answer"] == (
            "a" if r["score_a"] > r["score_b"] else "b"
        )
    rec = json.loads((out / RECOMMENDED_FILE).read_text())
    assert rec["map_options"] == result.options["map_options"] == decode(result.best)["map_options"]
    assert not rec["defaults_kept"] and rec["p_better_than_defaults"] == result.p_better >= 0.8
    assert np.array_equal(result.best, result.preferred)
    # The recommendation is a map that was tried, and it is better than the start.
    tried = [tuple(r[k]) for r in rounds for k in ("a", "b")]
    assert tuple(result.best) in tried
    assert (
        fake_block(decode(result.best), 0, "A").score > fake_block(decode([0.5, 0.5]), 0, "A").score
    )
    assert np.linalg.norm(result.best - OPT) < 0.25
    assert tree_digest(study) == before  # the study folder is only read


def test_a_stopped_sitting_resumes_where_it_stopped(study, tmp_path):
    whole = run(study, tmp_path / "whole", 6)
    calls = []

    def stop_at_round_3(k, a, b):
        calls.append(k)
        if k == 3:
            raise AskStopped("the window was closed")
        return simulated_judge(0.0)(k, a, b)

    out = tmp_path / "out"
    first = run(study, out, 6, judge=stop_at_round_3)
    assert first.stopped == "the window was closed" and first.rounds == 3
    assert first.recommended is None and not (out / RECOMMENDED_FILE).exists()
    again = run(study, out, 6)
    assert again.rounds == 6
    # The same questions were asked as in one sitting: proposals depend on the answers only.
    a = [(r["a"], r["b"], r["answer"]) for r in read_log(out / ASK_LOG)[1]]
    b = [(r["a"], r["b"], r["answer"]) for r in read_log(tmp_path / "whole" / ASK_LOG)[1]]
    assert a == b and np.array_equal(again.best, whole.best)


def test_a_crash_mid_round_loses_only_that_round(study, tmp_path):
    out = tmp_path / "out"

    def crash_in_round_2(options, k, label):
        if k == 2 and label == "B":
            raise KeyboardInterrupt
        return fake_block(options, k, label)

    with pytest.raises(KeyboardInterrupt):
        run(study, out, 5, block=crash_in_round_2)
    assert len(read_log(out / ASK_LOG)[1]) == 2
    assert [p.name for p in out.iterdir() if p.name.endswith(".tmp")] == []
    assert run(study, out, 5).rounds == 5


def test_more_rounds_later_continue_the_log(study, tmp_path):
    out = tmp_path / "out"
    run(study, out, 2)
    assert run(study, out, 4).rounds == 4
    assert [r["round"] for r in read_log(out / ASK_LOG)[1]] == [0, 1, 2, 3]


@pytest.mark.parametrize(
    ("damage", "message"),
    [
        (lambda lines: lines[:2] + ["{not json"], "line 3 is not JSON"),
        (lambda lines: [lines[0], lines[2]], "line 2 is not round 0"),
        (lambda lines: [lines[0], lines[1].replace('"answer": "', '"answer": "x')], "answer"),
        (lambda lines: [lines[0].replace('"seed": 0', '"seed": 7'), *lines[1:]], "seed"),
        (lambda lines: [lines[0].replace('"start": [0.5', '"start": [0.25'), *lines[1:]], "start"),
        (lambda lines: [lines[0], lines[1].replace('"a": [0.5', '"a": [7.5')], "line 2: a must"),
        (lambda lines: ["{}", *lines[1:]], "not the header"),
        (lambda lines: [], "empty"),
    ],
)
def test_a_damaged_or_foreign_log_is_refused_and_kept(study, tmp_path, damage, message):
    out = tmp_path / "out"
    run(study, out, 2)
    log = out / ASK_LOG
    log.write_text("".join(line + "\n" for line in damage(log.read_text().splitlines())))
    kept = log.read_bytes()
    with pytest.raises(ValueError, match=message):
        run(study, out, 4)
    assert log.read_bytes() == kept


def test_bad_arguments_are_refused_before_anything_is_written(study, tmp_path):
    with pytest.raises(ValueError, match="inside the study folder"):
        run(study, study / "tune", 2)
    with pytest.raises(ValueError, match="inside the study folder"):
        run(study, study, 2)
    with pytest.raises(ValueError, match="rounds must be"):
        run(study, tmp_path / "o", 0)
    with pytest.raises(ValueError, match="no such study folder"):
        run(tmp_path / "missing", tmp_path / "o", 2)
    assert not (tmp_path / "o").exists() and not (study / "tune").exists()


def test_a_judge_that_answers_nonsense_is_an_error_and_the_log_is_kept(study, tmp_path):
    out = tmp_path / "out"
    run(study, out, 1)
    kept = (out / ASK_LOG).read_bytes()
    with pytest.raises(ValueError, match="the judge answered 'A'"):
        run(study, out, 3, judge=lambda k, a, b: "A")
    assert (out / ASK_LOG).read_bytes() == kept


def test_ties_are_logged_and_pull_the_pair_together(study, tmp_path):
    out = tmp_path / "out"
    result = run(study, out, 1, judge=lambda k, a, b: "tie")
    (r,) = read_log(out / ASK_LOG)[1]
    assert r["answer"] == "tie"
    assert result.model.mode() == pytest.approx([0.0, 0.0], abs=1e-9)
    # Nothing was preferred, so the defaults are what is recommended.
    rec = json.loads((out / RECOMMENDED_FILE).read_text())
    assert rec["defaults_kept"] and result.best.tolist() == [0.5, 0.5]
    assert rec["map_options"] == decode([0.5, 0.5])["map_options"]


def test_a_preference_short_of_the_confidence_keeps_the_defaults(study, tmp_path):
    # One answer for the challenger: the model leans to it, but far from sure.
    lean = run(study, tmp_path / "lean", 1, judge=lambda k, a, b: "b")
    assert 0.5 < lean.p_better < 0.8 and lean.best.tolist() == [0.5, 0.5]
    assert not np.array_equal(lean.preferred, lean.best)
    rec = json.loads((tmp_path / "lean" / RECOMMENDED_FILE).read_text())
    assert rec["defaults_kept"] and rec["preferred"]["unit"] == lean.preferred.tolist()
    assert rec["format"] == "adr-tune-recommendation"
    taken = run(study, tmp_path / "taken", 1, judge=lambda k, a, b: "b", confidence=0.5)
    assert np.array_equal(taken.best, taken.preferred) and taken.best.tolist() != [0.5, 0.5]
    with pytest.raises(ValueError, match="confidence must be a probability"):
        run(study, tmp_path / "bad", 1, confidence=1.5)


# -- the judges --------------------------------------------------------------------------------


def test_the_terminal_prompt_reads_a_scripted_answer():
    stdin, stdout = io.StringIO("x\n A \n=\nsame\nb\n"), io.StringIO()
    judge = terminal_judge(stdin, stdout)
    a, b = Block("A"), Block("B")
    assert [judge(k, a, b) for k in range(4)] == ["a", "tie", "tie", "b"]
    assert "Round 1. Which felt better" in stdout.getvalue()
    assert stdout.getvalue().count("Please answer a, b or =") == 1
    with pytest.raises(AskStopped, match="end of input"):
        judge(4, a, b)


def test_the_simulated_judge_feels_scores_with_noise():
    a, b = Block("A", score=0.6), Block("B", score=0.5)
    assert simulated_judge(0.0)(0, a, b) == "a"
    assert simulated_judge(0.0, tie_within=0.2)(0, a, b) == "tie"
    noisy = simulated_judge(0.1, seed=3)
    answers = [noisy(k, a, b) for k in range(2000)]
    # P(A) = P(N(0.1, 0.1^2 * 2) > 0) = 0.76.
    assert answers.count("a") / 2000 == pytest.approx(0.760, abs=0.03)
    with pytest.raises(ValueError, match="needs blocks with scores"):
        noisy(0, Block("A"), b)


@pytest.fixture
def window(x_display):
    from adr.task.window import TaskWindow

    w = TaskWindow(width=400, height=400)
    w.window.dispatch_events()
    yield w
    w.close()


@pytest.mark.parametrize(("symbol", "want"), [("A", "a"), ("B", "b"), ("EQUAL", "tie")])
def test_the_window_asks_on_screen(window, symbol, want):
    from pyglet.window import key

    judge = window_judge(window, max_frames=30)
    window.window.dispatch_event("on_key_press", key.SPACE, 0)  # not an answer: ignored
    window.window.dispatch_event("on_key_press", getattr(key, symbol), 0)
    assert judge(0, Block("A"), Block("B")) == want
    assert "Which felt better" in window.last_view.message
    assert (window.pixels()[:, :, :3].min(axis=2) > 160).sum() > 100  # the question is drawn


def test_the_window_judge_stops_without_an_answer(window):
    with pytest.raises(AskStopped, match="no answer after 5 frames"):
        window_judge(window, max_frames=5)(0, Block("A"), Block("B"))
    window.window.dispatch_event("on_close")  # as the window manager's close button does
    window.window.dispatch_events()
    with pytest.raises(AskStopped, match="closed"):
        window_judge(window, max_frames=5)(0, Block("A"), Block("B"))


# -- blocks of the real task -------------------------------------------------------------------


@pytest.fixture(scope="module")
def scripted_study(tmp_path_factory):
    """A study folder whose baseline a scripted participant with limited reach played."""
    folder = tmp_path_factory.mktemp("scripted") / "P01"
    opts = TaskOptions("P01", seed=3, targets=40, training_targets=1)
    run_protocol(folder, opts, ScriptedSource(reach=(0.6, 0.7, 0.8)), phase="training")
    run_protocol(folder, opts, ScriptedSource(reach=(0.6, 0.7, 0.8)), phase="baseline")
    return folder


def test_task_blocks_play_the_same_targets_with_each_map(scripted_study, tmp_path):
    before = tree_digest(scripted_study)
    blocks = TaskBlocks(
        scripted_study, tmp_path, lambda k, label: ScriptedSource(reach=(0.6, 0.7, 0.8)), targets=4
    )
    a = blocks({"map_options": {}, "runtime_options": {}}, 0, "A")
    b = blocks({"map_options": {"max_gain": 1.0}, "runtime_options": {"smoothing": True}}, 0, "B")
    from adr.task import read_trials

    ta, tb = (read_trials(f"{blk.folder}/trials.csv") for blk in (a, b))
    assert ta["target_id"].tolist() == tb["target_id"].tolist() and len(ta["target_id"]) == 4
    session_b = json.loads((tmp_path / "blocks" / "round-000-B" / "session.json").read_text())
    assert session_b["options"]["map_options"] == {"max_gain": 1.0}
    assert session_b["participant"] == "P01"
    # The stick's reach is limited: with the map every target is reached, without it (gain
    # capped at 1 = no stretch) the far ones time out.
    assert a.summary["completed"] == 4 and a.score > b.score
    assert tree_digest(scripted_study) == before
    # A round that was not answered is played again; the first try is kept.
    again = blocks({"map_options": {}, "runtime_options": {}}, 0, "A")
    assert again.folder == a.folder
    assert (tmp_path / "blocks" / "round-000-A-interrupted-1" / "trials.csv").exists()


def test_task_blocks_need_a_finished_baseline(tmp_path):
    with pytest.raises(ValueError, match="no session.json"):
        TaskBlocks(tmp_path, tmp_path / "out", lambda k, label: ScriptedSource())


# -- a simulated person in the loop ------------------------------------------------------------


def test_a_simulated_person_leads_the_loop_from_a_poor_map_to_a_better_one(tmp_path):
    """Task blocks played by a simulated person with a third of the targets within reach; the
    judge is the objective J of the two blocks plus noise. Started from a map with no stretch
    (max_gain = 1, where the map matters most), the options it preferred beat the start on
    fresh seeds. (From the defaults it found nothing better in a few rounds: they are near the
    best this simulated person gets.)"""
    from adr.sim import make_participant

    study = tmp_path / "severe"
    for phase in ("training", "baseline"):
        run_protocol(
            study, TaskOptions("S01", seed=5), make_participant("severe", seed=5), phase=phase
        )
    sub = subspace(("max_gain", "gamma"))
    start = sub.start.copy()
    start[0] = 0.0  # max_gain = 1: the person's own reach, not stretched
    assert sub.decode(start)["map_options"]["max_gain"] == pytest.approx(1.0)

    def person(k, label):  # the same person and seed for both blocks of a round
        return make_participant("severe", seed=100 + k)

    result = ask(
        study,
        tmp_path / "ask",
        decode=sub.decode,
        start=start,
        snap=sub.snap,
        run_block=TaskBlocks(study, tmp_path / "ask", person, targets=8, seed=100),
        judge=simulated_judge(0.05, seed=1),
        rounds=4,
    )
    # Fresh seeds (people and targets the loop never saw), paired by seed.
    fresh = TaskBlocks(
        study, tmp_path / "fresh", lambda k, label: make_participant("severe", seed=900 + k),
        targets=8, seed=900,
    )  # fmt: skip
    tuned = [fresh(sub.decode(result.preferred), k, "A").score for k in range(3)]
    before = [fresh(sub.decode(start), k, "B").score for k in range(3)]
    assert np.mean(tuned) > np.mean(before) + 0.1, (result.options, tuned, before)


def test_a_subspace_keeps_the_other_options_at_their_defaults():
    from adr.tune import space

    sub = subspace(("smoothing", "gamma"))
    assert sub.decode(sub.start) == space.decode(space.defaults_point()).as_dict()
    opts = sub.decode([0.9, sub.start[1]])  # the last of the four filters
    assert opts["runtime_options"]["smoothing"] == "lowpass"
    assert opts["map_options"] == space.decode(space.defaults_point()).map_options
    snapped = sub.snap(np.array([[0.3, 0.41]]))
    assert snapped.tolist() == [[0.375, 0.41]]  # the choice to its centre, a number kept
    for bad in (("speed",), (), ("gamma", "gamma")):
        with pytest.raises(ValueError, match="options to ask about"):
            subspace(bad)


# -- the command line's front --------------------------------------------------------------------


def without_display(monkeypatch) -> None:
    """No display: the task window cannot open. pyglet keeps the display an earlier test of this
    process opened, so taking DISPLAY away is not enough; the window itself must fail."""
    import adr.task.window

    def no_display(*args, **kwargs):
        raise RuntimeError("cannot connect to display")

    monkeypatch.delenv("DISPLAY", raising=False)
    monkeypatch.setattr(adr.task.window.TaskWindow, "__init__", no_display)


def test_without_a_display_the_question_falls_back_to_the_terminal(
    scripted_study, tmp_path, monkeypatch, capsys
):
    from adr.cli import main

    without_display(monkeypatch)
    monkeypatch.setattr("sys.stdin", io.StringIO("b\n=\n"))
    before = tree_digest(scripted_study)
    out = tmp_path / "ask"
    argv = ["tune", str(scripted_study), "--out", str(out), "--ask", "--input", "scripted"]
    status = main([*argv, "--rounds", "2", "--targets", "2", "--ask-options", "max_gain"])
    assert status == 0
    printed = capsys.readouterr()
    assert "no display: the blocks run headless, the question is asked here" in printed.out
    assert printed.err.count("Which felt better") == 2
    assert [r["answer"] for r in read_log(out / ASK_LOG)[1]] == ["b", "tie"]
    rec = json.loads((out / RECOMMENDED_FILE).read_text())
    assert rec["participant"] == "P01" and rec["rounds"] == 2
    from adr.mapfile import read_map

    remap, _ = read_map(out / "map.npz")  # the map built with the recommendation
    assert (out / "blocks" / "round-001-B" / "trials.csv").exists()
    assert tree_digest(scripted_study) == before


def test_a_joystick_without_a_display_is_a_clear_error(
    scripted_study, tmp_path, monkeypatch, capsys
):
    from adr.cli import main

    without_display(monkeypatch)
    out = tmp_path / "ask"
    assert main(["tune", str(scripted_study), "--out", str(out), "--ask"]) == 1
    assert "is there a display" in capsys.readouterr().err
    assert not (out / ASK_LOG).exists()


def test_unknown_options_to_ask_about_are_a_usage_error(scripted_study, tmp_path, capsys):
    from adr.cli import main

    argv = ["tune", str(scripted_study), "--out", str(tmp_path / "o"), "--ask"]
    assert main([*argv, "--ask-options", "speed"]) == 2
    assert "options to ask about" in capsys.readouterr().err
