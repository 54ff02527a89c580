"""Shared pytest fixtures."""

import os
import select
import shutil
import subprocess

import pytest


@pytest.fixture(scope="session")
def x_display():
    """A virtual X display (Xvfb) for window tests; DISPLAY names it while the tests run.

    Skips only when Xvfb is not installed (CI installs it).
    """
    exe = shutil.which("Xvfb")
    if exe is None:
        pytest.skip("Xvfb is not installed; window tests need a virtual display")
    read_end, write_end = os.pipe()
    proc = subprocess.Popen(
        [exe, "-displayfd", str(write_end), "-screen", "0", "1024x768x24", "-nolisten", "tcp"],
        pass_fds=(write_end,), stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    os.close(write_end)
    try:
        ready, _, _ = select.select([read_end], [], [], 20.0)
        number = os.read(read_end, 16).decode().strip() if ready else ""
        if not number.isdigit():
            raise RuntimeError("Xvfb did not report a display number within 20 s")
        old = os.environ.get("DISPLAY")
        os.environ["DISPLAY"] = f":{number}"
        yield os.environ["DISPLAY"]
    finally:
        os.close(read_end)
        proc.terminate()
        proc.wait(timeout=10)
        if "old" in locals():
            if old is None:
                os.environ.pop("DISPLAY", None)
            else:
                os.environ["DISPLAY"] = old
