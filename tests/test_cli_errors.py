"""One way to fail on the command line: one line `adr <cmd>: error: ...`, usage errors exit 2,
runtime failures exit 1, the same from `adr` and from the module entry points."""

from __future__ import annotations

import os
import subprocess
import sys
import textwrap
import tomllib
from pathlib import Path

import pytest

from adr import _core
from adr.cli import parser
from test_analysis_studydir import write_study

ROOT = Path(__file__).resolve().parents[1]


def run(*args: str, cwd: Path, env: dict[str, str] | None = None, code: str | None = None):
    command = [sys.executable, "-c", code] if code else [sys.executable, "-m", *args]
    return subprocess.run(command, cwd=cwd, env=env, capture_output=True, text=True, timeout=300)


def one_line_error(proc: subprocess.CompletedProcess[str], command: str, status: int) -> str:
    """The single stderr line of a failed command, checked for its shape and status."""
    assert proc.returncode == status, (proc.returncode, proc.stderr)
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1, proc.stderr
    assert lines[0].startswith(f"adr {command}: error: "), lines[0]
    assert "Traceback" not in proc.stderr
    return lines[0]


def without_display() -> dict[str, str]:
    return {k: v for k, v in os.environ.items() if k not in ("DISPLAY", "WAYLAND_DISPLAY")}


def test_version_is_the_packages(tmp_path):
    proc = run("adr", "--version", cwd=tmp_path)
    version = tomllib.loads((ROOT / "pyproject.toml").read_text())["project"]["version"]
    assert proc.returncode == 0 and proc.stdout.strip() == f"adr {version}"


def test_every_build_option_has_help_and_the_engines_default():
    build = parser()._subparsers._group_actions[0].choices["build"]  # type: ignore[union-attr]
    engine = _core.default_options()
    options = [a for a in build._actions if a.option_strings and a.dest != "help"]
    assert {a.dest for a in options} >= {
        "resolution", "z_bins", "gate", "lookup", "max_gain", "deadzone", "blend", "out"
    }  # fmt: skip
    for a in options:
        assert a.help and "(default: " in a.help, a.dest
        if a.dest in engine:
            assert a.default == engine[a.dest], a.dest
            assert f"(default: {engine[a.dest]})" in a.help, a.help


def test_usage_errors_exit_2_on_one_line(tmp_path):
    line = one_line_error(run("adr", "build", "--resolution", "0", cwd=tmp_path), "build", 2)
    assert "--resolution" in line and "see adr build --help" in line
    # The case: python -m adr.sim printed a traceback for --jobs 0.
    proc = run(
        "adr.sim", "simulate", "--participants", "full", "--out", "s", "--jobs", "0", cwd=tmp_path
    )
    assert "--jobs" in one_line_error(proc, "simulate", 2)
    assert not (tmp_path / "s").exists()


def test_a_missing_recording_is_a_runtime_failure(tmp_path):
    line = one_line_error(run("adr", "build", "nothere.csv", cwd=tmp_path), "build", 1)
    assert "nothere.csv" in line and "No such file" in line


def test_task_without_a_display_says_what_to_do(tmp_path):
    proc = run(
        "adr", "task", "--participant", "P01", "--out", "P01", "--input", "mouse",
        cwd=tmp_path, env=without_display(),
    )  # fmt: skip
    line = one_line_error(proc, "task", 1)
    assert "cannot open a window" in line and "DISPLAY" in line and "--headless" in line
    assert not (tmp_path / "P01").exists()


def test_task_without_a_joystick_suggests_the_mouse(tmp_path, x_display):
    code = textwrap.dedent(
        """
        import sys
        import adr.input
        def no_joystick(*a, **kw):
            raise adr.input.NoJoystickError("no joystick found (looked for index 0)")
        adr.input.JoystickSource = no_joystick
        from adr.cli import main
        sys.exit(main(["task", "--participant", "P01", "--out", "P01"]))
        """
    )
    line = one_line_error(run(cwd=tmp_path, code=code), "task", 1)
    assert "no joystick found" in line and "--input mouse" in line


def test_analyze_on_a_missing_folder_writes_no_report(tmp_path):
    proc = run("adr.analysis", "analyze", "nothere", cwd=tmp_path)
    assert "nothere" in one_line_error(proc, "analyze", 1)
    proc = run("adr", "analyze", "nothere", "--out", "report", cwd=tmp_path)
    one_line_error(proc, "analyze", 1)
    assert sorted(p.name for p in tmp_path.iterdir()) == []


def test_analyze_writes_its_report_beside_the_study_by_default(tmp_path):
    write_study(tmp_path / "study" / "S1")
    proc = run("adr", "analyze", "study", "--no-figures", "--quiet", cwd=tmp_path)
    assert proc.returncode == 0, proc.stderr
    assert (tmp_path / "study-report" / "report.html").is_file()
    assert not (tmp_path / "study" / "report.html").exists()


@pytest.mark.parametrize("content", [b"t,x,y,z\n0,0,0,0\n", b"", b"\x93NUMPY garbage"])
def test_live_on_a_file_that_is_not_a_map_never_suggests_unpickling(tmp_path, content):
    (tmp_path / "notamap.npz").write_bytes(content)
    proc = run("adr", "live", "--map", "notamap.npz", "--source", "mouse", cwd=tmp_path)
    line = one_line_error(proc, "live", 1)
    assert "adr map file" in line and "pickle" not in line


def test_a_map_file_holding_python_objects_is_refused_without_suggesting_unpickling(tmp_path):
    import numpy as np

    import adr

    path = tmp_path / "objects.npz"
    np.savez(path, format=np.array([{"x": 1}], dtype=object))
    with pytest.raises(ValueError, match="Python objects") as info:
        adr.RemapSet.load(path)
    assert "pickle" not in str(info.value)
