"""`adr build` reads what adr itself writes: a recording, a task's ticks.csv, a study folder.

The study folder is made by the task itself (scripted participant, headless); the samples a
build reads from it are checked against the task's own baseline rule (`baseline_samples`) and
the map the task built after its baseline.
"""

from __future__ import annotations

import argparse
import json
import numpy as np
import pytest

import adr
from adr.cli import main
from adr.example import example_path
from adr.recorded import read_samples
from adr.recording import read_recording, write_recording
from adr.task import read_ticks
from adr.task.cli import add_command as add_task
from adr.task.session import baseline_samples
from conftest import center_out_recording

QUICK = ["--training-targets", "2", "--targets", "6", "--hold", "0.3", "--timeout", "2"]


@pytest.fixture(scope="module")
def study(tmp_path_factory):
    """A study folder written by `adr task` (scripted participant, headless)."""
    folder = tmp_path_factory.mktemp("study") / "P01"
    ap = argparse.ArgumentParser(prog="adr")
    add_task(ap.add_subparsers(dest="command", required=True))
    args = ap.parse_args(
        ["task", "--participant", "P01", "--out", str(folder), "--input", "scripted"]
        + ["--headless", *QUICK]
    )
    assert args.run(args) == 0
    return folder


def build(tmp_path, monkeypatch, capsys, *args):
    monkeypatch.chdir(tmp_path)
    code = main(["build", *map(str, args)])
    out, err = capsys.readouterr()
    return code, out, err


def test_build_accepts_the_ticks_csv_the_task_wrote(study, tmp_path, monkeypatch, capsys):
    # Before: "line 1: bad header 'participant,phase,...'; expected exactly 't,x,y,z'".
    code, out, err = build(tmp_path, monkeypatch, capsys, study / "ticks.csv", "-o", "m")
    assert code == 0, err
    assert "bad header" not in err
    assert "baseline" in out and "ticks.csv" in out
    xyz, t = baseline_samples(read_ticks(study / "ticks.csv"))
    assert adr.RemapSet.load(tmp_path / "m" / "map.npz") == adr.build_map(xyz, t)


def test_build_from_a_study_folder_uses_the_baseline_like_the_task(
    study, tmp_path, monkeypatch, capsys
):
    code, out, err = build(tmp_path, monkeypatch, capsys, study, "-o", "m")
    assert code == 0, err
    assert "study folder" in out and "baseline" in out
    built = adr.RemapSet.load(tmp_path / "m" / "map.npz")
    # The task built its own map from the same baseline with the same (default) options.
    assert built == adr.RemapSet.load(study / "map.npz")


def test_a_study_folder_reads_back_with_its_start_date(study):
    got = read_samples(study)
    assert got.kind == "study"
    assert got.date == json.loads((study / "session.json").read_text())["started"]
    xyz, t = baseline_samples(read_ticks(study / "ticks.csv"))
    np.testing.assert_array_equal(got.xyz, xyz)
    np.testing.assert_array_equal(got.t, t)


def test_a_recording_reads_back_as_a_recording(tmp_path):
    xyz, t = center_out_recording(3, 20.0)
    write_recording(tmp_path / "rec.csv", xyz, t)
    got = read_samples(tmp_path / "rec.csv")
    assert got.kind == "recording" and got.date is None
    np.testing.assert_array_equal(got.xyz, xyz)
    assert "recording" in got.describe()


def test_a_damaged_ticks_csv_is_one_line_naming_file_and_line(study, tmp_path, monkeypatch, capsys):
    bad = tmp_path / "ticks.csv"
    lines = (study / "ticks.csv").read_text().splitlines(keepends=True)
    lines[5] = lines[5].replace(",reaching,", ",flying,")
    bad.write_text("".join(lines))
    code, out, err = build(tmp_path, monkeypatch, capsys, bad, "-o", "m")
    assert code != 0
    assert err.count("\n") == 1 and err.startswith("adr build:")
    assert str(bad) in err and "line 6" in err
    assert not (tmp_path / "m").exists()


def test_a_study_folder_without_ticks_is_named(tmp_path, monkeypatch, capsys):
    (tmp_path / "empty").mkdir()
    code, _, err = build(tmp_path, monkeypatch, capsys, tmp_path / "empty", "-o", "m")
    assert code != 0 and err.count("\n") == 1
    assert "empty" in err and "ticks.csv" in err


def test_ticks_without_a_baseline_say_so(study, tmp_path, monkeypatch, capsys):
    lines = (study / "ticks.csv").read_text().splitlines(keepends=True)
    kept = [lines[0]] + [line for line in lines[1:] if ",baseline," not in line]
    (tmp_path / "ticks.csv").write_text("".join(kept))
    code, _, err = build(tmp_path, monkeypatch, capsys, tmp_path / "ticks.csv", "-o", "m")
    assert code != 0 and err.count("\n") == 1
    assert "no baseline" in err


def test_a_bad_recording_line_is_named(tmp_path, monkeypatch, capsys):
    xyz, t = read_recording(example_path())
    write_recording(tmp_path / "rec.csv", xyz[:50], t[:50])
    text = (tmp_path / "rec.csv").read_text().splitlines(keepends=True)
    text[7] = "0.1,0.2,oops,0.0\n"
    (tmp_path / "rec.csv").write_text("".join(text))
    code, _, err = build(tmp_path, monkeypatch, capsys, tmp_path / "rec.csv", "-o", "m")
    assert code != 0 and err.count("\n") == 1
    assert "rec.csv: line 8" in err
