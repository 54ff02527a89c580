"""A crash loses at most the running trial: resume gives the same logs as an uninterrupted run."""

import json
import os
import signal
import subprocess
import sys
import textwrap

import numpy as np
import pytest

from adr.task import PHASES, TaskOptions, read_ticks, read_trials, run_protocol
from adr.task.logs import LogWriter
from adr.task.scripted import ScriptedSource

# The order is fixed: the crashed folder and its uninterrupted twin are siblings, and a new
# session's order is otherwise counterbalanced against its sibling folders.
OPTIONS = dict(
    participant="P03",
    training_targets=3,
    targets=5,
    hold=0.5,
    timeout=3.0,
    break_every=2,
    order=("ADR", "ADR_s"),
)


def options():
    return TaskOptions(**OPTIONS)


class RaiseAfter(ScriptedSource):
    """Raises inside the task loop after `n` reads (a crash mid-trial)."""

    def __init__(self, n):
        super().__init__()
        self.n = n

    def read(self):
        self.n -= 1
        if self.n < 0:
            raise RuntimeError("crash inside the loop")
        return super().read()


@pytest.fixture(scope="module")
def reference(tmp_path_factory):
    folder = tmp_path_factory.mktemp("uninterrupted")
    run_protocol(folder, options(), ScriptedSource())
    return folder


def assert_same_logs(a, b):
    for name, read in (("trials.csv", read_trials), ("ticks.csv", read_ticks)):
        x, y = read(a / name), read(b / name)
        for column in x:
            if x[column].dtype.kind == "f":
                np.testing.assert_allclose(
                    x[column],
                    y[column],
                    rtol=0,
                    atol=1e-9,
                    equal_nan=True,
                    err_msg=f"{name} {column}",
                )
            else:
                np.testing.assert_array_equal(x[column], y[column], err_msg=f"{name} {column}")


def trial_keys(folder):
    tr = read_trials(folder / "trials.csv")
    return list(zip(tr["phase"].tolist(), tr["trial"].tolist()))


@pytest.mark.parametrize("reads", [70, 250, 480, 680])  # training, baseline, ADR, ADR_s
def test_raise_inside_the_loop_then_resume(tmp_path, reference, reads):
    with pytest.raises(RuntimeError, match="crash inside the loop"):
        run_protocol(tmp_path, options(), RaiseAfter(reads))
    before = trial_keys(tmp_path)
    assert 0 < len(before) < len(trial_keys(reference))
    read_ticks(tmp_path / "ticks.csv")  # readable as left by the crash
    session = json.loads((tmp_path / "session.json").read_text())
    assert session["runs"][-1]["result"].startswith("error: RuntimeError")

    assert run_protocol(tmp_path, options(), ScriptedSource()) == {p: "done" for p in PHASES}
    keys = trial_keys(tmp_path)
    assert keys[: len(before)] == before
    assert len(keys) == len(set(keys)) == len(trial_keys(reference))
    assert_same_logs(tmp_path, reference)


def test_crash_while_writing_a_trial_then_resume(tmp_path, reference, monkeypatch):
    writes = []
    real = LogWriter._append

    def cut_off(f, text):
        writes.append(text)
        if len(writes) == 9:  # the ticks of the fifth trial: half of them reach the disk
            f.write(text[: len(text) // 2])
            f.flush()
            raise OSError("the disk went away")
        real(f, text)

    monkeypatch.setattr(LogWriter, "_append", staticmethod(cut_off))
    with pytest.raises(OSError, match="disk went away"):
        run_protocol(tmp_path, options(), ScriptedSource())
    monkeypatch.undo()
    with pytest.raises(ValueError, match=r"ticks\.csv: line \d+: .*truncated"):
        read_ticks(tmp_path / "ticks.csv")
    assert len(trial_keys(tmp_path)) == 4

    run_protocol(tmp_path, options(), ScriptedSource())
    session = json.loads((tmp_path / "session.json").read_text())
    assert session["runs"][-1]["dropped_ticks_of_interrupted_trial"] > 0
    assert_same_logs(tmp_path, reference)


def test_crash_between_ticks_and_trial_row_then_resume(tmp_path, reference, monkeypatch):
    writes = []
    real = LogWriter._append

    def stop_before_row(f, text):
        writes.append(text)
        if len(writes) == 10:  # the fifth trial's row: its ticks are on disk, it is not
            raise OSError("power cut")
        real(f, text)

    monkeypatch.setattr(LogWriter, "_append", staticmethod(stop_before_row))
    with pytest.raises(OSError, match="power cut"):
        run_protocol(tmp_path, options(), ScriptedSource())
    monkeypatch.undo()
    tk = read_ticks(tmp_path / "ticks.csv")
    assert len(set(zip(tk["phase"], tk["trial"]))) == 5 and len(trial_keys(tmp_path)) == 4

    run_protocol(tmp_path, options(), ScriptedSource())
    assert_same_logs(tmp_path, reference)


CHILD = textwrap.dedent("""
    import json, os, signal, sys
    from adr.task import TaskOptions, run_protocol
    from adr.task.scripted import ScriptedSource

    class KillAfter(ScriptedSource):
        reads = 0
        def read(self):
            KillAfter.reads += 1
            if KillAfter.reads > int(sys.argv[3]):
                os.kill(os.getpid(), signal.SIGKILL)  # no cleanup of any kind
            return super().read()

    run_protocol(sys.argv[1], TaskOptions(**json.loads(sys.argv[2])), KillAfter())
""")


@pytest.mark.skipif(not hasattr(signal, "SIGKILL"), reason="needs POSIX signals")
@pytest.mark.parametrize("reads", [250, 480])
def test_killed_process_then_resume(tmp_path, reference, reads):
    folder = tmp_path / "study"
    proc = subprocess.run(
        [sys.executable, "-c", CHILD, str(folder), json.dumps(OPTIONS), str(reads)],
        capture_output=True,
        text=True,
        timeout=120,
        env={**os.environ, "PYTHONHASHSEED": "random"},
    )
    assert proc.returncode == -signal.SIGKILL, proc.stderr
    before = trial_keys(folder)
    assert 0 < len(before) < len(trial_keys(reference))
    session = json.loads((folder / "session.json").read_text())
    assert session["runs"][-1]["ended"] is None  # the killed sitting never recorded its end

    run_protocol(folder, options(), ScriptedSource())
    keys = trial_keys(folder)
    assert keys[: len(before)] == before and len(keys) == len(set(keys))
    assert_same_logs(folder, reference)


def test_crash_before_the_map_is_built_then_resume(tmp_path, reference, monkeypatch):
    from adr.task.session import Session

    def killed(self):
        raise OSError("stopped during the map build")

    monkeypatch.setattr(Session, "_build_map", killed)
    with pytest.raises(OSError, match="map build"):
        run_protocol(tmp_path, options(), ScriptedSource())
    monkeypatch.undo()
    assert not (tmp_path / "map.npz").exists()
    assert json.loads((tmp_path / "session.json").read_text())["phases"]["baseline"] == "done"

    run_protocol(tmp_path, options(), ScriptedSource())
    ours = json.loads((tmp_path / "session.json").read_text())["map_checksum"]
    assert ours == json.loads((reference / "session.json").read_text())["map_checksum"]
    assert_same_logs(tmp_path, reference)
