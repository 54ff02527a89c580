"""The protocol run headless end to end: files, columns, row counts, map, breaks, resume rules."""

import collections
from pathlib import Path
import json
import time

import numpy as np
import pytest

import adr
from adr.input import ReplaySource
from adr.mapfile import map_checksum
from adr.task import (
    PHASES,
    TICK_COLUMNS,
    TRIAL_COLUMNS,
    PhaseRunner,
    Session,
    SessionMismatch,
    TaskOptions,
    read_ticks,
    read_trials,
    run_phase,
    run_protocol,
    target,
)
from adr.task.scripted import ScriptedSource
from adr.task.targets import CONDITION_ORDERS

SMALL = dict(training_targets=3, targets=6, hold=0.5, timeout=4.0, break_every=4)


def small(participant="P01", **kw):
    return TaskOptions(participant, **{**SMALL, **kw})


def trials_by_phase(path):
    tr = read_trials(path)
    return collections.Counter(tr["phase"].tolist()), tr


def test_full_protocol_headless_writes_every_file(tmp_path):
    start = time.perf_counter()
    status = run_protocol(tmp_path, TaskOptions("P01"), ScriptedSource())
    elapsed = time.perf_counter() - start
    assert status == {p: "done" for p in PHASES}
    assert elapsed < 45, f"the full headless protocol took {elapsed:.1f} s"

    for name in ("session.json", "ticks.csv", "trials.csv", "map.npz", "profile.json"):
        assert (tmp_path / name).stat().st_size > 0
    assert (tmp_path / "reach.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert (tmp_path / "ticks.csv").read_text().split("\n")[0] == ",".join(TICK_COLUMNS)
    assert (tmp_path / "trials.csv").read_text().split("\n")[0] == ",".join(TRIAL_COLUMNS)

    counts, tr = trials_by_phase(tmp_path / "trials.csv")
    assert counts == {"training": 25, "baseline": 125, "ADR": 125, "ADR_s": 125}
    tk = read_ticks(tmp_path / "ticks.csv")
    # One tick row per tick: each trial's rows run from its neutral start (t = 0) to its end.
    keys = list(zip(tk["phase"].tolist(), tk["trial"].tolist()))
    per_trial = collections.Counter(keys)
    assert len(per_trial) == 400
    for phase, trial, done_at in zip(tr["phase"], tr["trial"], tr["time_to_complete"]):
        sel = (tk["phase"] == phase) & (tk["trial"] == trial)
        t = tk["t"][sel]
        started = t >= -1e-9
        assert started.sum() == round(done_at * 60) + 1
        assert tk["state"][sel][-1] == "done"
    assert set(tk["condition"][tk["phase"] == "ADR_s"]) == {"ADR_s"}

    session = json.loads((tmp_path / "session.json").read_text())
    assert tuple(session["order"]) in CONDITION_ORDERS and session["order_rule"]
    assert session["phases"] == {p: "done" for p in PHASES}
    assert session["ended"] is not None and session["software"] == adr.__version__
    remap = adr.RemapSet.load(tmp_path / "map.npz")
    assert map_checksum(remap) == session["map_checksum"]
    assert json.loads((tmp_path / "profile.json").read_text())["n_samples"] > 1000


def test_trials_follow_each_phases_seeded_order(tmp_path):
    opts = small()
    run_protocol(tmp_path, opts, ScriptedSource())
    _, tr = trials_by_phase(tmp_path / "trials.csv")
    with Session(tmp_path, opts) as s:
        for p in PHASES:
            assert tr["target_id"][tr["phase"] == p].tolist() == s.targets(p)
        order = s.order
        assert s.phases == ("training", "baseline", *order)
    phases_in_file = list(dict.fromkeys(tr["phase"].tolist()))
    assert phases_in_file == ["training", "baseline", *order]


def test_other_seed_gives_other_orders(tmp_path):
    with Session(tmp_path / "a", small(seed=1)) as a, Session(tmp_path / "b", small(seed=2)) as b:
        assert a.targets("baseline") != b.targets("baseline")
        assert a.targets("training") != b.targets("training")


def test_each_trial_starts_at_neutral_and_ends_on_its_last_tick(tmp_path):
    run_protocol(tmp_path, small(), ScriptedSource())
    tk = read_ticks(tmp_path / "ticks.csv")
    for key in set(zip(tk["phase"].tolist(), tk["trial"].tolist())):
        sel = (tk["phase"] == key[0]) & (tk["trial"] == key[1])
        states, t = tk["state"][sel].tolist(), tk["t"][sel]
        first = next(i for i, s in enumerate(states) if s != "waiting_neutral")
        assert all(s == "waiting_neutral" for s in states[:first])
        assert t[first] == 0.0 and np.all(t[:first] < 0)
        raw = np.column_stack([tk["raw_x"][sel], tk["raw_y"][sel]])[first]
        assert np.hypot(*raw) <= 0.05
        assert states[-1] in ("done", "timeout")
        assert not {"done", "timeout"} & set(states[:-1])


def test_breaks_come_every_n_targets_and_not_after_the_last(tmp_path):
    with Session(tmp_path, TaskOptions("P01", targets=125)) as s:
        runner = PhaseRunner(s, "baseline", ScriptedSource())
        breaks, k = [], 0
        while runner.status != "finished":
            if runner.status == "break":
                breaks.append(runner.index)
                runner.resume()
            runner.tick(k / 60)
            k += 1
        assert breaks == [0, 25, 50, 75, 100]
        assert runner.view().message.endswith("Thank you!")


def test_a_resumed_phase_keeps_its_break_points(tmp_path):
    opts = small(targets=10, break_every=4)

    class StopAfter(ScriptedSource):
        reads = 0

        def read(self):
            StopAfter.reads += 1
            if StopAfter.reads > 300:
                raise RuntimeError("stick unplugged")
            return super().read()

    with pytest.raises(RuntimeError, match="unplugged"):
        run_protocol(tmp_path, opts, StopAfter(), phase="baseline")
    with Session(tmp_path, opts) as s:
        done = s.done("baseline")
        assert 0 < done < 10
        runner = PhaseRunner(s, "baseline", ScriptedSource())
        breaks, k = [], 0
        while runner.status != "finished":
            if runner.status == "break":
                breaks.append(runner.index)
                runner.resume()
            runner.tick(k / 60)
            k += 1
    assert breaks == [done] + [b for b in (4, 8) if b > done]


def test_observe_gets_virtual_time_and_the_target_only_while_shown(tmp_path):
    seen = []

    class Watching(ScriptedSource):
        def observe(self, t, target, shown):
            seen.append((t, None if target is None else tuple(target), tuple(shown)))
            super().observe(t, target, shown)

    with Session(tmp_path, small(targets=2)) as s:
        run_phase(s, "baseline", Watching())
        targets = [tuple(target(i)) for i in s.targets("baseline")]
    ts = [t for t, _, _ in seen]
    assert ts == [k / 60 for k in range(len(ts))]
    assert seen[0][1] is None and seen[0][2] == (0.0, 0.0, 0.0)
    assert {tg for _, tg, _ in seen} == {None, *targets}


def test_resume_with_other_options_is_refused(tmp_path):
    run_protocol(tmp_path, small(), ScriptedSource(), phase="training")
    order = json.loads((tmp_path / "session.json").read_text())["order"]
    with pytest.raises(SessionMismatch, match=r"--hold: started with 0.5, now 1.0"):
        run_protocol(tmp_path, small(hold=1.0), ScriptedSource())
    with pytest.raises(SessionMismatch, match=r"--order"):
        run_protocol(tmp_path, small(order=tuple(reversed(order))), ScriptedSource())
    with pytest.raises(SessionMismatch, match=r"holds participant 'P01', not 'P02'"):
        run_protocol(tmp_path, small("P02"), ScriptedSource())


def test_resume_with_the_same_options_continues(tmp_path):
    run_protocol(tmp_path, small(), ScriptedSource(), phase="training")
    status = run_protocol(tmp_path, small(), ScriptedSource(), phase="baseline")
    assert status["training"] == status["baseline"] == "done"
    session = json.loads((tmp_path / "session.json").read_text())
    assert [r["phase"] for r in session["runs"]] == ["training", "baseline"]
    assert [r["result"] for r in session["runs"]] == ["completed", "completed"]
    assert all(r["ended"] for r in session["runs"])


def test_damaged_session_file_is_named(tmp_path):
    run_protocol(tmp_path, small(), ScriptedSource(), phase="training")
    text = (tmp_path / "session.json").read_text()
    (tmp_path / "session.json").write_text(text[: len(text) // 2])
    with pytest.raises(ValueError, match=r"session\.json: line \d+, column \d+: not valid JSON"):
        run_protocol(tmp_path, small(), ScriptedSource())


def test_folder_in_use_is_refused(tmp_path):
    with Session(tmp_path, small()):
        with pytest.raises(SessionMismatch, match="another adr task is running"):
            Session(tmp_path, small())


def test_no_lock_file_is_left_behind_and_the_folder_can_be_locked_again(tmp_path):
    run_protocol(tmp_path, small(), ScriptedSource(), phase="training")
    assert not (tmp_path / ".lock").exists()
    with Session(tmp_path, small()):
        assert (tmp_path / ".lock").exists()
        with pytest.raises(SessionMismatch, match="another adr task is running"):
            Session(tmp_path, small())
    assert not (tmp_path / ".lock").exists()


def test_a_lock_taken_on_a_lock_file_removed_meanwhile_is_taken_again(tmp_path, monkeypatch):
    """A starts; B opens the lock file; A ends (and removes it); C takes a new one; B must not
    then hold a lock on the removed file while C holds the real one."""
    from adr.task import session as session_module

    first = Session(tmp_path, small())
    real_open = open
    opened = []

    def open_then_release_first(path, *a, **kw):
        f = real_open(path, *a, **kw)
        if str(path).endswith(".lock") and not opened:
            opened.append(path)
            first.close()  # the holder ends between our open and our lock
            Path(path).touch()  # and the next program makes a new lock file
        return f

    monkeypatch.setattr(session_module, "open", open_then_release_first, raising=False)
    second = Session(tmp_path, small())
    monkeypatch.undo()
    with pytest.raises(SessionMismatch, match="another adr task is running"):
        Session(tmp_path, small())  # the lock second holds is the one a newcomer finds
    second.close()


def test_a_phase_runs_alone_and_the_rest_later(tmp_path):
    status = run_protocol(tmp_path, small(), ScriptedSource(), phase="baseline")
    assert status == {
        "training": "pending",
        "baseline": "done",
        "ADR": "pending",
        "ADR_s": "pending",
    }
    assert (tmp_path / "map.npz").exists() and (tmp_path / "reach.png").exists()
    status = run_protocol(tmp_path, small(), ScriptedSource(), phase="ADR_s")
    assert status["ADR_s"] == "done" and status["ADR"] == "pending"
    assert run_protocol(tmp_path, small(), ScriptedSource()) == {p: "done" for p in PHASES}
    counts, _ = trials_by_phase(tmp_path / "trials.csv")
    assert counts == {"training": 3, "baseline": 6, "ADR": 6, "ADR_s": 6}


def test_remapped_phase_without_a_map_is_refused(tmp_path):
    with pytest.raises(ValueError, match="phase ADR needs a map"):
        run_protocol(tmp_path, small(), ScriptedSource(), phase="ADR")


def test_a_given_map_is_copied_in_and_must_not_change(tmp_path):
    run_protocol(tmp_path / "a", small(), ScriptedSource(), phase="baseline")
    given = tmp_path / "a" / "map.npz"
    run_protocol(
        tmp_path / "b",
        small(),
        ScriptedSource(),
        phase="ADR",
        map_path=given,
    )
    session = json.loads((tmp_path / "b" / "session.json").read_text())
    assert session["map_source"] == "file map.npz"
    assert session["map_checksum"] == map_checksum(adr.RemapSet.load(given))
    other = adr.build_map(np.random.default_rng(0).uniform(-0.5, 0.5, (400, 3)))
    other.save(tmp_path / "other.npz")
    with pytest.raises(SessionMismatch, match="not the map this session already uses"):
        run_protocol(
            tmp_path / "b",
            small(),
            ScriptedSource(),
            map_path=tmp_path / "other.npz",
        )
    other.save(tmp_path / "b" / "map.npz")  # swapped behind the session's back
    with pytest.raises(SessionMismatch, match="not the map this session recorded"):
        run_protocol(tmp_path / "b", small(), ScriptedSource())


def test_an_exhausted_source_stops_the_phase_without_a_partial_trial(tmp_path):
    xyz = np.zeros((500, 3))
    source = ReplaySource((xyz, np.arange(500) / 60), realtime=False)
    status = run_protocol(tmp_path, small(), source, phase="training")
    assert status["training"] == "partial"
    tr = read_trials(tmp_path / "trials.csv")
    tk = read_ticks(tmp_path / "ticks.csv")
    assert set(tk["trial"].tolist()) == set(tr["trial"].tolist())
    result = json.loads((tmp_path / "session.json").read_text())["runs"][-1]["result"]
    assert result == "stopped: the input source has no more samples"


def test_hidden_condition_shows_only_the_part(tmp_path):
    run_protocol(tmp_path, small(), ScriptedSource(), phase="baseline")
    with Session(tmp_path, small()) as s:
        first = s.phases[2]
        hidden = PhaseRunner(s, first, ScriptedSource(), hide_condition=True)
        shown = PhaseRunner(s, first, ScriptedSource())
        assert hidden.view().label == "Part 3" and "ADR" not in hidden.view().message
        assert "ADR" in shown.view().label


def test_bad_options_are_refused():
    with pytest.raises(ValueError, match="participant ID"):
        TaskOptions("P 01")
    with pytest.raises(ValueError, match="targets must be"):
        TaskOptions("P01", targets=0)
    with pytest.raises(ValueError, match="hold"):
        TaskOptions("P01", hold=30.0)


def test_map_from_a_limited_reach_baseline_helps_under_adr(tmp_path):
    opts = TaskOptions("P02", training_targets=2, targets=30, hold=0.5, timeout=5.0)
    run_protocol(tmp_path, opts, ScriptedSource(reach=(0.5, 0.5, 0.5)))
    tr = read_trials(tmp_path / "trials.csv")
    rate = {p: tr["completed"][tr["phase"] == p].mean() for p in ("baseline", "ADR", "ADR_s")}
    assert rate["baseline"] < 0.5
    assert rate["ADR"] > rate["baseline"] + 0.3 and rate["ADR_s"] > rate["baseline"] + 0.3
    tk = read_ticks(tmp_path / "ticks.csv")
    assert tk["fault"].dtype.kind == "i" and set(tk["fault"][tk["condition"] == "noADR"]) == {0}


def test_profile_json_of_the_task_carries_the_map_warnings(tmp_path):
    # The scripted stand-in reaches every target exactly: its hull is the targets' square.
    lines = []
    run_protocol(
        tmp_path,
        small(targets=None, break_every=200),
        ScriptedSource(),
        phase="baseline",
        report=lines.append,
    )
    warnings = json.loads((tmp_path / "profile.json").read_text())["warnings"]
    assert any("square the task's targets span" in w for w in warnings)
    assert any(line.startswith("warning: ") for line in lines)


class Tremoring(ScriptedSource):
    """The scripted stand-in with a 5 Hz back-and-forth tremor on top."""

    def read(self):
        t, u = super().read()
        if u is not None:
            w = 0.05 * np.sin(2 * np.pi * 5.0 * self._k / 60.0)
            self._k += 1
            u = np.clip(u + np.array([w, 0.6 * w, 0.0]), -1, 1)
        return t, u

    _k = 0


def test_a_tremor_baseline_warns_about_omission_with_a_threshold_to_try(tmp_path):
    from adr.analysis.report import analyze

    opts = small(participant="T1", targets=20, break_every=200)
    run_protocol(tmp_path / "T1", opts, Tremoring(), phase="baseline")
    warnings = json.loads((tmp_path / "T1" / "profile.json").read_text())["warnings"]
    (omission,) = [w for w in warnings if w.startswith("omission dropped")]
    assert "try f_omit=" in omission
    report = analyze([tmp_path / "T1"], tmp_path / "report", figures=False)
    assert any(
        w.startswith("omission dropped") and "try f_omit=" in w for w in report.analyses[0].warnings
    )
