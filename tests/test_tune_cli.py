"""adr tune from the command line: the outputs, a study folder left byte-identical, and
one-line errors with the other subcommands' exit statuses."""

import hashlib
import json

import numpy as np
import pytest

from adr.cli import main
from adr.mapfile import read_map


def run(argv):
    """The exit status, whether argparse or the handler decided it."""
    try:
        return main(argv)
    except SystemExit as e:
        return e.code


def snapshot(folder):
    return {
        p.relative_to(folder).as_posix(): hashlib.sha256(p.read_bytes()).hexdigest()
        for p in sorted(folder.rglob("*"))
        if p.is_file()
    }


def test_tune_writes_its_outputs_and_never_touches_the_study(tmp_path, small_study, capsys):
    before = snapshot(small_study)
    mtimes = {p: p.stat().st_mtime_ns for p in small_study.rglob("*")}
    out = tmp_path / "tuned"
    argv = [
        "tune",
        str(small_study),
        "--out",
        str(out),
        "--budget",
        "12",
        "--repeats",
        "2",
        "--targets",
        "3",
        "--workers",
        "1",
        "--seed",
        "4",
    ]
    assert main(argv) == 0
    got = capsys.readouterr()
    assert "fitting a simulated participant" in got.err and "100%" in got.err  # the bar
    printed = got.out.split()
    assert printed == [str(out / n) for n in ("recommended.json", "map.npz", "tune.html")]
    assert snapshot(small_study) == before  # byte-identical, nothing added or removed
    assert {p: p.stat().st_mtime_ns for p in small_study.rglob("*")} == mtimes
    rec = json.loads((out / "recommended.json").read_text())
    remap, _ = read_map(out / "map.npz")
    for k, v in rec["map_options"].items():
        assert remap.options[k] == v
    assert rec["participant"] == "P1" and rec["search"]["seed"] == 4
    assert rec["search"]["evaluations"] in (12 + 4 * 2, 12 + 4 * 2 + 2 * 2)
    j = rec["predicted_effect"]["objective"]
    assert j["ci95"][0] <= j["difference"] <= j["ci95"][1]
    page = (out / "tune.html").read_text()
    assert 'id="fit-table"' in page and "reaction_time" in page  # the fit's own rows
    assert 'id="match-table"' in page and "completion" in page
    # The map in the study folder is the study's, not the recommendation's.
    study_map, _ = read_map(small_study / "map.npz")
    u = np.array([[0.2, 0.1, 0.0]])
    assert np.all(np.isfinite(study_map(u)))


@pytest.mark.parametrize(
    "extra, status, message",
    [
        (["--budget", "5"], 2, r"budget \(5\) must be at least the initial design \(12"),
        (["--repeats", "1"], 2, "repeats must be a whole number >= 2"),
        (["--targets", "200"], 2, "targets must be a whole number in 1..125"),
        (["--budget", "0"], 2, "must be at least 1"),
        (["--seed", "-1"], 2, "seed must be a non-negative"),
    ],
)
def test_usage_errors_are_one_line_exit_2(tmp_path, small_study, capsys, extra, status, message):
    before = snapshot(small_study)
    code = run(["tune", str(small_study), "--out", str(tmp_path / "o"), *extra])
    err = capsys.readouterr().err
    assert code == status and len(err.strip().splitlines()) == 1
    assert __import__("re").search(message, err), err
    assert not (tmp_path / "o").exists()
    assert snapshot(small_study) == before


def test_out_inside_the_study_or_a_file_is_refused(tmp_path, small_study, capsys):
    before = snapshot(small_study)
    for out in (small_study, small_study / "tuned"):
        assert main(["tune", str(small_study), "--out", str(out)]) == 2
        err = capsys.readouterr().err
        assert "inside the study folder" in err and len(err.strip().splitlines()) == 1
    f = tmp_path / "file"
    f.write_text("keep")
    assert main(["tune", str(small_study), "--out", str(f)]) == 2
    assert "is a file" in capsys.readouterr().err and f.read_text() == "keep"
    assert snapshot(small_study) == before


def test_a_missing_folder_or_baseline_is_one_line_exit_1(tmp_path, capsys):
    assert main(["tune", str(tmp_path / "nobody"), "--out", str(tmp_path / "o")]) == 1
    err = capsys.readouterr().err
    assert "no such study folder" in err and len(err.strip().splitlines()) == 1
    empty = tmp_path / "empty"
    empty.mkdir()
    assert main(["tune", str(empty), "--out", str(tmp_path / "o")]) == 1
    err = capsys.readouterr().err
    assert "no ticks.csv" in err and len(err.strip().splitlines()) == 1
    assert not (tmp_path / "o").exists()
