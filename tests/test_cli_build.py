"""`adr build`: from the shipped example or a recording to a saved map and profile.

The main paths run as a user would, in a subprocess (`python -m adr build ...`); the many ways a
recording can be bad run through the same entry point in-process (`adr.cli.main`), where an
escaping exception would fail the test just as a traceback would.
"""

from __future__ import annotations

import json
import subprocess
import sys

import pytest

import adr
from adr.cli import main
from adr.example import example_path
from adr.recording import read_recording
from conftest import center_out_recording


def run_build(*args, cwd):
    return subprocess.run(
        [sys.executable, "-m", "adr", "build", *map(str, args)],
        cwd=cwd,
        capture_output=True,
        text=True,
        timeout=120,
    )


def write_csv(path, xyz, t):
    """A recording in the documented CSV format, written here without adr's writer."""
    header = "t,x,y,z" if xyz.shape[1] == 3 else "t,x,y"
    lines = [header] + [",".join(repr(float(v)) for v in (ti, *row)) for ti, row in zip(t, xyz)]
    path.write_text("\n".join(lines) + "\n")


def build_in_process(*args, cwd, monkeypatch, capsys):
    """Runs `adr build ARGS` in this process; returns (exit code, stdout, stderr)."""
    monkeypatch.chdir(cwd)
    code = main(["build", *map(str, args)])
    out, err = capsys.readouterr()
    return code, out, err


def assert_clean_failure(code, err, out_dir, *words):
    assert code != 0
    assert "Traceback" not in err
    assert err.startswith("adr build:"), err
    for w in words:
        assert w in err, err
    assert not (out_dir / "map.npz").exists()


@pytest.fixture(scope="module")
def example_build(tmp_path_factory):
    """`adr build -o out` without a LOG, run once for the tests that read what it wrote."""
    cwd = tmp_path_factory.mktemp("example")
    return cwd / "out", run_build("-o", "out", cwd=cwd)


def test_build_without_a_log_maps_the_shipped_example(example_build):
    out, result = example_build
    assert result.returncode == 0, result.stderr
    assert "Traceback" not in result.stderr
    assert adr.RemapSet.load(out / "map.npz") == adr.build_map(*read_recording(example_path()))


def test_build_reports_the_profile_summary(example_build):
    out, result = example_build
    assert "coverage" in result.stdout and "example" in result.stdout
    assert "map.npz" in result.stdout


def test_build_writes_the_profile_as_json_beside_the_map(example_build):
    out, _ = example_build
    profile = json.loads((out / "profile.json").read_text())
    assert adr.BiasProfile.from_dict(profile) == adr.RemapSet.load(out / "map.npz").profile


def test_build_from_a_log_gives_the_map_build_map_gives(tmp_path):
    xyz, t = center_out_recording(3, 30.0, jitter=0.5)
    write_csv(tmp_path / "session.csv", xyz, t)
    result = run_build(
        "session.csv",
        "-o",
        "out",
        "--resolution",
        32,
        "--z-bins",
        3,
        "--gate",
        "circle",
        "--lookup",
        "bilinear",
        "--max-gain",
        0,
        "--deadzone",
        0.05,
        "--blend",
        0.5,
        cwd=tmp_path,
    )
    assert result.returncode == 0, result.stderr
    assert "session.csv" in result.stdout
    expected = adr.build_map(
        xyz,
        t,
        resolution=32,
        z_bins=3,
        gate="circle",
        lookup="bilinear",
        max_gain=None,
        deadzone=0.05,
        blend=0.5,
    )
    assert adr.RemapSet.load(tmp_path / "out" / "map.npz") == expected


def test_bad_log_fails_with_a_message_and_no_traceback(tmp_path):
    (tmp_path / "bad.csv").write_text("t,x,y,z\n0,0,0,0\n0.1,nan,0,0\n0.2,0.1,0.1,0\n")
    result = run_build("bad.csv", "-o", "out", cwd=tmp_path)
    assert_clean_failure(result.returncode, result.stderr, tmp_path / "out", "row 1", "finite")


def test_build_from_a_two_axis_log(tmp_path, monkeypatch, capsys):
    xyz, t = center_out_recording(4, 30.0, two_axis=True)
    write_csv(tmp_path / "xy.csv", xyz, t)
    code, _, err = build_in_process(
        "xy.csv",
        "-o",
        "out",
        "--resolution",
        16,
        cwd=tmp_path,
        monkeypatch=monkeypatch,
        capsys=capsys,
    )
    assert code == 0, err
    remap = adr.RemapSet.load(tmp_path / "out" / "map.npz")
    assert remap.columns == 2
    assert remap == adr.build_map(xyz, t, resolution=16)


def test_building_again_replaces_the_map(tmp_path, monkeypatch, capsys):
    xyz, t = center_out_recording(5, 30.0)
    write_csv(tmp_path / "a.csv", xyz, t)
    run = dict(cwd=tmp_path, monkeypatch=monkeypatch, capsys=capsys)
    assert build_in_process("a.csv", "-o", "out", "--resolution", 12, **run)[0] == 0
    assert build_in_process("a.csv", "-o", "out", "--resolution", 8, **run)[0] == 0
    assert adr.RemapSet.load(tmp_path / "out" / "map.npz") == adr.build_map(xyz, t, resolution=8)
    assert sorted(p.name for p in (tmp_path / "out").iterdir()) == [
        "build.json",
        "map.npz",
        "profile.json",
    ]


BAD_LOGS = {
    "missing_file": (None, ["missing.csv"]),
    "empty_file": ("", ["empty"]),
    "bad_header": ("time,a,b\n0,0,0\n", ["header"]),
    "not_a_number": ("t,x,y,z\n0,0,0,0\n0.1,zero,0,0\n", ["line 3"]),
    "truncated_last_line": ("t,x,y,z\n0,0,0,0\n0.1,0.2", ["truncated"]),
    "infinite_value": ("t,x,y,z\n0,0,0,0\n0.1,0.1,0.2,0\n0.2,0.1,inf,0\n", ["row 2"]),
    "value_outside_range": (
        "t,x,y,z\n0,0,0,0\n0.1,0.2,1.5,0\n0.2,0.1,0.1,0\n",
        ["row 1", "outside"],
    ),
    "time_going_back": ("t,x,y,z\n0,0,0,0\n0.1,0.2,0.1,0\n0.05,0.1,0.3,0\n", ["t[2]", "t[1]"]),
    "too_few_samples": ("t,x,y,z\n0,0,0,0\n0.1,0.2,0.1,0\n", ["too few usable samples", "kept"]),
    "header_only": ("t,x,y,z\n", ["no samples"]),
    "not_text": (b"\xff\xfe\x00\x01binary", []),
}


@pytest.mark.parametrize("name", sorted(BAD_LOGS))
def test_bad_log_gives_a_clear_message_and_a_failing_exit_code(tmp_path, monkeypatch, capsys, name):
    text, words = BAD_LOGS[name]
    log = tmp_path / ("missing.csv" if text is None else f"{name}.csv")
    if isinstance(text, bytes):
        log.write_bytes(text)
    elif text is not None:
        log.write_text(text)
    code, _, err = build_in_process(
        log.name, "-o", "out", cwd=tmp_path, monkeypatch=monkeypatch, capsys=capsys
    )
    assert_clean_failure(code, err, tmp_path / "out", *words)


def test_log_that_is_a_folder_gives_a_clear_message(tmp_path, monkeypatch, capsys):
    (tmp_path / "folder.csv").mkdir()
    code, _, err = build_in_process(
        "folder.csv", "-o", "out", cwd=tmp_path, monkeypatch=monkeypatch, capsys=capsys
    )
    assert_clean_failure(code, err, tmp_path / "out")


def test_bad_option_value_gives_a_clear_message(tmp_path, monkeypatch, capsys):
    code, _, err = build_in_process(
        "-o", "out", "--resolution", 1, cwd=tmp_path, monkeypatch=monkeypatch, capsys=capsys
    )
    assert_clean_failure(code, err, tmp_path / "out", "resolution")


def test_unknown_gate_is_refused_by_the_argument_parser(tmp_path, monkeypatch, capsys):
    with pytest.raises(SystemExit) as info:
        build_in_process(
            "-o", "out", "--gate", "hexagon", cwd=tmp_path, monkeypatch=monkeypatch, capsys=capsys
        )
    assert info.value.code == 2
    assert "hexagon" in capsys.readouterr().err
    assert not (tmp_path / "out").exists()


def test_failed_build_keeps_an_earlier_map(tmp_path, monkeypatch, capsys):
    xyz, t = center_out_recording(5, 30.0)
    write_csv(tmp_path / "good.csv", xyz, t)
    (tmp_path / "bad.csv").write_text("t,x,y,z\n0,0,0,0\n0.1,nan,0,0\n")
    run = dict(cwd=tmp_path, monkeypatch=monkeypatch, capsys=capsys)
    assert build_in_process("good.csv", "-o", "out", "--resolution", 8, **run)[0] == 0
    before = (tmp_path / "out" / "map.npz").read_bytes()
    assert build_in_process("bad.csv", "-o", "out", **run)[0] != 0
    assert (tmp_path / "out" / "map.npz").read_bytes() == before
