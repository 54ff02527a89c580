"""The README works as written: its Python example runs, and no file points to a missing document."""

from __future__ import annotations

import re
import subprocess
import sys
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]


def python_blocks() -> list[str]:
    return re.findall(r"```python\n(.*?)```", (ROOT / "README.md").read_text(), re.S)


def test_the_first_python_example_runs_and_shows_the_interlock(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)  # it saves alice.npz
    ns: dict = {}
    exec(compile(python_blocks()[0], "README.md", "exec"), ns)
    ctrl, command, remap = ns["ctrl"], ns["command"], ns["remap"]
    # After coming back to neutral and out again, the command is the map's, not the interlock's.
    assert not ctrl.state.interlocked and not ctrl.state.fault
    assert np.allclose(command, remap(np.array([0.3, -0.1, 0.2])))
    assert np.linalg.norm(command) > 0.3
    assert (tmp_path / "alice.npz").stat().st_size > 0


def test_input_and_sim_load_on_first_use_after_import_adr():
    code = "import adr; adr.input.ReplaySource; adr.sim.make_participant; print('ok')"
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert done.returncode == 0 and done.stdout.strip() == "ok", done.stderr


def test_no_file_names_a_design_document_that_is_not_shipped():
    name = ("DESIGN" + ".md").encode()
    files = [ROOT / "README.md", ROOT / "pyproject.toml", ROOT / "Cargo.toml"]
    for folder in ("python", "rust", "benches", "docs", "tests", "examples", ".ci"):
        files += [
            f for f in (ROOT / folder).rglob("*") if f.is_file() and "__pycache__" not in f.parts
        ]
    mentions = [str(f.relative_to(ROOT)) for f in files if f.exists() and name in f.read_bytes()]
    assert mentions == []
