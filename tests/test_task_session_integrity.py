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
