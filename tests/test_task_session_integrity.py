"""The study folder keeps what was committed: the map step, repairs, resume checks, file errors.

Each test keeps the reproduction of a way a session was lost or damaged before.
"""

from __future__ import annotations

import json

import numpy as np
import pytest

import adr
from adr.task import TaskOptions, run_protocol
from adr.task.scripted import ScriptedSource
from test_map_files import read_arrays, write_with_checksum

pytestmark = pytest.mark.skipif(
    not hasattr(adr, "Remapper"), reason="adr.Remapper (the runtime) is not in this build"
)

OPTIONS = dict(participant="P07", training_targets=2, targets=4, hold=0.5, timeout=3.0)


def options():
    return TaskOptions(**OPTIONS)


@pytest.fixture(scope="module")
def finished(tmp_path_factory):
    folder = tmp_path_factory.mktemp("finished")
    run_protocol(folder, options(), ScriptedSource())
    return folder


def copy_of(folder, tmp_path):
    import shutil

    dest = tmp_path / "study"
    shutil.copytree(folder, dest, ignore=shutil.ignore_patterns(".lock"))
    return dest


def test_a_map_whose_tables_rebuild_a_rounding_step_apart_resumes(finished, tmp_path):
    # Another machine's libm: the stored tables differ from the rebuilt ones by 1e-16 or so.
    # The session recorded the file's checksum, and the file is unchanged, so it resumes.
    folder = copy_of(finished, tmp_path)
    arrays = read_arrays(folder / "map.npz")
    table = arrays["table"].copy()
    table[np.abs(table) < 0.5] += 4e-16
    arrays["table"] = table
    write_with_checksum(folder / "map.npz", arrays)
    record = json.loads((folder / "session.json").read_text())
    record["map_checksum"] = str(read_arrays(folder / "map.npz")["checksum"])
    (folder / "session.json").write_text(json.dumps(record))
    assert run_protocol(folder, options(), ScriptedSource())["ADR"] == "done"


def snapshot(folder):
    return {p.name: p.read_bytes() for p in sorted(folder.iterdir()) if p.name != ".lock"}


def refused_unchanged(folder, *names):
    before = snapshot(folder)
    with pytest.raises(ValueError) as info:
        run_protocol(folder, options(), ScriptedSource())
    for name in names:
        assert name in str(info.value)
    assert snapshot(folder) == before, "a refused resume changed the folder"
    return str(info.value)


# ---------------------------------------------- repair never deletes committed data (item 2)


def test_deleted_trials_log_is_refused_and_the_ticks_are_kept(finished, tmp_path):
    # Before: resume wiped every tick row and said the interrupted trial's ticks were dropped.
    folder = copy_of(finished, tmp_path)
    (folder / "trials.csv").unlink()
    refused_unchanged(folder, "trials.csv", "ticks.csv")


def test_trials_log_cut_in_half_is_refused_and_the_ticks_are_kept(finished, tmp_path):
    # Before: the ticks of every committed trial after the cut were deleted.
    folder = copy_of(finished, tmp_path)
    data = (folder / "trials.csv").read_bytes()
    (folder / "trials.csv").write_bytes(data[: len(data) // 2])
    message = refused_unchanged(folder, "trials.csv", "ticks.csv")
    assert "does not list" in message


def test_trials_log_cut_at_a_line_is_refused(finished, tmp_path):
    folder = copy_of(finished, tmp_path)
    lines = (folder / "trials.csv").read_text().splitlines(keepends=True)
    (folder / "trials.csv").write_text("".join(lines[:-3]))
    refused_unchanged(folder, "trials.csv")


# ------------------------------------------------- committed ticks must be there (item 3)


def test_deleted_ticks_log_is_refused(finished, tmp_path):
    # Before: resume said nothing, and the map was later built from a partial baseline.
    folder = copy_of(finished, tmp_path)
    (folder / "ticks.csv").unlink()
    refused_unchanged(folder, "ticks.csv", "trials.csv")


@pytest.mark.parametrize("at_a_line", [True, False])
def test_truncated_ticks_log_is_refused(finished, tmp_path, at_a_line):
    folder = copy_of(finished, tmp_path)
    data = (folder / "ticks.csv").read_bytes()
    cut = len(data) // 2
    if at_a_line:
        cut = data.rfind(b"\n", 0, cut) + 1
    (folder / "ticks.csv").write_bytes(data[:cut])
    refused_unchanged(folder, "ticks.csv")


def test_ticks_cut_inside_the_last_committed_trial_are_refused(finished, tmp_path):
    folder = copy_of(finished, tmp_path)
    lines = (folder / "ticks.csv").read_text().splitlines(keepends=True)
    (folder / "ticks.csv").write_text("".join(lines[:-2]))  # its final tick and one more
    refused_unchanged(folder, "ticks.csv", "end")


def test_both_logs_deleted_while_the_session_records_progress_is_refused(finished, tmp_path):
    folder = copy_of(finished, tmp_path)
    (folder / "ticks.csv").unlink()
    (folder / "trials.csv").unlink()
    refused_unchanged(folder, "session.json", "trials.csv")


# ------------------------------------------------------ errors name the file (item 4)


def test_undecodable_session_file_names_the_file_and_line(finished, tmp_path):
    folder = copy_of(finished, tmp_path)
    text = (folder / "session.json").read_bytes()
    (folder / "session.json").write_bytes(text.replace(b'"participant"', b'"\xe2\x28participant"'))
    message = refused_unchanged(folder, "session.json")
    assert "line " in message and "not UTF-8" in message


def test_undecodable_ticks_log_names_the_file_and_line(finished, tmp_path):
    folder = copy_of(finished, tmp_path)
    lines = (folder / "ticks.csv").read_bytes().split(b"\n")
    lines[5] = lines[5].replace(b"P07", b"P\xe207", 1)
    (folder / "ticks.csv").write_bytes(b"\n".join(lines))
    message = refused_unchanged(folder, "ticks.csv")
    assert "line 6" in message


def test_undecodable_recording_names_the_file_and_line(tmp_path):
    from adr.recording import read_recording

    path = tmp_path / "rec.csv"
    path.write_bytes(b"t,x,y,z\n0,0,0,0\n0.1,0.\xe2,0,0\n")
    with pytest.raises(ValueError, match=r"rec\.csv: line 3, column 7: not UTF-8"):
        read_recording(path)


def test_disk_full_while_logging_names_the_log(tmp_path, monkeypatch):
    import errno
    import os

    real = os.fsync
    calls = []

    def full(fd):
        calls.append(fd)
        if len(calls) > 12:
            raise OSError(errno.ENOSPC, "No space left on device")
        real(fd)

    monkeypatch.setattr(os, "fsync", full)
    with pytest.raises(OSError, match="No space left on device") as info:
        run_protocol(tmp_path, options(), ScriptedSource())
    assert str(tmp_path) in str(info.value) and info.value.filename is not None


def test_disk_full_while_saving_a_map_names_the_map(finished, tmp_path, monkeypatch):
    import errno
    import os

    def full(fd):
        raise OSError(errno.ENOSPC, "No space left on device")

    monkeypatch.setattr(os, "fsync", full)
    remap = adr.RemapSet.load(finished / "map.npz")
    with pytest.raises(OSError, match="No space left") as info:
        remap.save(tmp_path / "copy.npz")
    assert info.value.filename == str(tmp_path / "copy.npz")
    assert os.listdir(tmp_path) == []


# ------------------------------------- the map step is atomic: killed anywhere, it resumes (1)

KILL_CHILD = """
import json, os, signal, sys
import adr.atomic
from adr.task import TaskOptions, run_protocol
from adr.task.logs import LogWriter
from adr.task.scripted import ScriptedSource

folder, opts, kill_at, events_file = sys.argv[1], json.loads(sys.argv[2]), int(sys.argv[3]), sys.argv[4]
events = []

def event(name):
    events.append(name)
    if len(events) == kill_at:
        os.kill(os.getpid(), signal.SIGKILL)  # no cleanup of any kind

real_replace, real_append = os.replace, LogWriter._append

def replace(src, dst):  # each whole-file write: its temporary exists, then it is renamed
    event("before " + os.path.basename(dst))
    real_replace(src, dst)
    event("after " + os.path.basename(dst))

def append(f, text):
    real_append(f, text)
    event("append " + os.path.basename(f.name) + " " + text.split(",", 2)[1])

adr.atomic.os.replace = replace
LogWriter._append = staticmethod(append)
run_protocol(folder, TaskOptions(**opts), ScriptedSource())
with open(events_file, "w") as f:
    json.dump(events, f)
"""

KILL_OPTIONS = dict(participant="P08", training_targets=1, targets=2, hold=0.5, timeout=3.0)


def run_child(folder, kill_at, events_file):
    import os
    import subprocess
    import sys

    return subprocess.run(
        [
            sys.executable,
            "-c",
            KILL_CHILD,
            str(folder),
            json.dumps(KILL_OPTIONS),
            str(kill_at),
            str(events_file),
        ],
        capture_output=True,
        text=True,
        timeout=300,
        env={**os.environ, "PYTHONHASHSEED": "0"},
    )


def map_step_events(tmp_path_factory):
    folder = tmp_path_factory.mktemp("uninterrupted") / "study"
    events_file = folder.parent / "events.json"
    proc = run_child(folder, 0, events_file)
    assert proc.returncode == 0, proc.stderr
    events = json.loads(events_file.read_text())
    # From the last baseline trial's ticks to the first ADR-phase trial's row.
    first = max(i for i, e in enumerate(events) if e == "append ticks.csv baseline")
    last = next(
        i
        for i, e in enumerate(events)
        if e.startswith("append trials.csv") and i > first and "baseline" not in e
    )
    return folder, events, range(first + 1, last + 2)


@pytest.fixture(scope="module")
def uninterrupted(tmp_path_factory):
    return map_step_events(tmp_path_factory)


def test_the_kill_points_cover_the_whole_map_step(uninterrupted):
    _, events, points = uninterrupted
    window = [events[i - 1] for i in points]
    for name in ("map.npz", "profile.json", "reach.png", "session.json"):
        assert f"before {name}" in window and f"after {name}" in window, window


@pytest.mark.skipif(not hasattr(__import__("signal"), "SIGKILL"), reason="needs POSIX signals")
def test_killed_at_every_step_of_the_map_step_then_resumed(uninterrupted, tmp_path):
    import os
    import signal

    from test_task_crash import assert_same_logs

    reference, events, points = uninterrupted
    expected = json.loads((reference / "session.json").read_text())["map_checksum"]
    for k in points:
        folder = tmp_path / f"killed-{k}" / "study"  # alone: orders balance over siblings
        proc = run_child(folder, k, tmp_path / "unused.json")
        assert proc.returncode == -signal.SIGKILL, (k, events[k - 1], proc.stderr[-1500:])
        run_protocol(folder, TaskOptions(**KILL_OPTIONS), ScriptedSource())
        where = f"killed {events[k - 1]!r}"
        record = json.loads((folder / "session.json").read_text())
        assert record["map_checksum"] == expected, where
        assert adr.RemapSet.load(folder / "map.npz") == adr.RemapSet.load(reference / "map.npz")
        assert (folder / "profile.json").read_text() == (reference / "profile.json").read_text()
        assert (folder / "reach.png").stat().st_size > 0, where
        assert not [n for n in os.listdir(folder) if n.endswith(".tmp")], where
        assert_same_logs(folder, reference)
