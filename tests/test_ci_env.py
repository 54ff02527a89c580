"""Under ADR_REQUIRE_ENV (set by CI), a test that needs a missing tool fails instead of skipping."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

TESTS = Path(__file__).parent

NEEDS_A_TOOL = """
from conftest import skip_without

def test_needs_a_tool_that_is_not_there():
    skip_without("frobnicator is not installed")
"""


def run_pytest(tmp_path: Path, require: str | None) -> subprocess.CompletedProcess[str]:
    (tmp_path / "test_needs.py").write_text(NEEDS_A_TOOL)
    env = {k: v for k, v in os.environ.items() if k != "ADR_REQUIRE_ENV"}
    env["PYTHONPATH"] = os.pathsep.join([str(TESTS), env.get("PYTHONPATH", "")])
    if require is not None:
        env["ADR_REQUIRE_ENV"] = require
    return subprocess.run(
        [sys.executable, "-m", "pytest", "-q", "-p", "no:cacheprovider", "-rs", "test_needs.py"],
        cwd=tmp_path,
        env=env,
        capture_output=True,
        text=True,
        timeout=120,
    )


def test_a_missing_tool_skips_outside_ci(tmp_path):
    for require in (None, "0"):
        done = run_pytest(tmp_path, require)
        assert done.returncode == 0, done.stdout + done.stderr
        assert "1 skipped" in done.stdout and "frobnicator is not installed" in done.stdout


def test_a_missing_tool_fails_in_ci(tmp_path):
    done = run_pytest(tmp_path, "1")
    assert done.returncode == 1, done.stdout + done.stderr
    assert "1 failed" in done.stdout
    assert "frobnicator is not installed (ADR_REQUIRE_ENV is set" in done.stdout
