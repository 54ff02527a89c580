"""One reader per log format: the task and the analysis read ticks.csv and trials.csv the same.

The task reads a log whole (``read_ticks``, ``read_trials``: the first problem is an error);
the analysis (``load_study``) keeps the good rows and names the others. Both go through
``adr.csvtable.read_table`` with the schemas in ``adr.task.logs``, so on any file, whole or
damaged, they agree: the line the task refuses is the line the analysis leaves out, for the
same reason, and the rows the analysis keeps are what the task reads once that line is gone.
The writer formats with the same schemas: what it writes reads back exactly.
"""

from __future__ import annotations

import math
import tempfile
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from adr.analysis.load import load_study
from adr.csvtable import read_table
from adr.task import logs
from adr.task.logs import TICKS, TRIALS, LogWriter, TrialKey
from adr.task.targets import N_TARGETS, target
from adr.task.trial import STATES
from test_task_logs import commit


def key(phase: str, trial: int, tid: int, participant: str = "P01") -> TrialKey:
    return TrialKey(
        participant, phase, logs.CONDITION_OF_PHASE[phase], trial, tid, tuple(target(tid))
    )


@pytest.fixture
def folder(tmp_path: Path) -> Path:
    """Logs of four trials in the analysed phases (the analysis leaves training out)."""
    with LogWriter(tmp_path) as w:
        commit(w, key("baseline", 0, 62))
        commit(w, key("baseline", 1, 0), completed=False)
        commit(w, key("ADR", 0, 124))
        commit(w, key("ADR", 1, 7))
    return tmp_path


def task_reads(path: Path) -> dict[str, np.ndarray]:
    return (logs.read_ticks if path.name == TICKS.file else logs.read_trials)(path)


def analysis_reads(folder: Path, name: str) -> tuple[dict[str, np.ndarray], str]:
    study = load_study(folder)
    columns = study.ticks() if name == TICKS.file else study.trials
    assert columns is not None
    problems = "\n".join(p.message for p in study.problems if p.what == name)
    return columns, problems


def assert_same_columns(a: dict[str, np.ndarray], b: dict[str, np.ndarray], names) -> None:
    for c in names:
        x, y = np.asarray(a[c]), np.asarray(b[c])
        if x.dtype.kind == "b" or y.dtype.kind == "b":
            x, y = x.astype(np.int64), y.astype(np.int64)
        np.testing.assert_array_equal(x, y, err_msg=c)


@pytest.mark.parametrize("schema", [TICKS, TRIALS], ids=["ticks", "trials"])
def test_task_and_analysis_read_a_whole_log_identically(folder, schema):
    task = task_reads(folder / schema.file)
    analysis, problems = analysis_reads(folder, schema.file)
    assert problems == ""
    assert_same_columns(task, analysis, schema.names)
    assert analysis["completed" if schema is TRIALS else "fault"].dtype.kind in "bi"


def _replace_field(name: str, column: str, value: str):
    def edit(line: str) -> str:
        fields = line.split(",")
        fields[TICKS.index(column) if name == TICKS.file else TRIALS.index(column)] = value
        return ",".join(fields)

    return edit


# (file, line, how the line is damaged, what both readers must say about it)
DAMAGE = [
    (
        "trials.csv",
        3,
        _replace_field("trials.csv", "path_length", "half"),
        "column path_length: must be a finite number, got 'half'",
    ),
    ("ticks.csv", 4, lambda s: s.rsplit(",", 1)[0], "16 fields, expected 17"),
    ("ticks.csv", 6, lambda s: s + ",1", "18 fields, expected 17"),
    ("trials.csv", 4, lambda s: "", "1 fields, expected 15"),
    (
        "ticks.csv",
        3,
        _replace_field("ticks.csv", "state", "holdin"),
        "column state: must be one of waiting_neutral",
    ),
    (
        "trials.csv",
        2,
        _replace_field("trials.csv", "target_y", "0.4"),
        "is not the position of target_id 62",
    ),
    (
        "ticks.csv",
        11,
        _replace_field("ticks.csv", "condition", "ADR_s"),
        "condition ADR_s does not belong to phase ADR (expected ADR)",
    ),
    (
        "trials.csv",
        3,
        _replace_field("trials.csv", "time_to_complete", "1.5"),
        "completed is 0 but time_to_complete is given",
    ),
    (
        "trials.csv",
        5,
        _replace_field("trials.csv", "target_id", "125"),
        "column target_id: must be in 0..124, got '125'",
    ),
    (
        "ticks.csv",
        7,
        _replace_field("ticks.csv", "raw_x", "inf"),
        "column raw_x: must be a finite number or nan, got 'inf'",
    ),
    (
        "trials.csv",
        2,
        _replace_field("trials.csv", "time_to_first_reach", "nan"),
        "column time_to_first_reach: must be a finite number or empty, got 'nan'",
    ),
    ("ticks.csv", 5, lambda s: s.replace("P01", "P\udce201"), "not UTF-8 text (byte 0xe2"),
]


def damage(path: Path, lineno: int, edit) -> None:
    lines = path.read_bytes().decode("utf-8", "surrogateescape").split("\n")
    lines[lineno - 1] = edit(lines[lineno - 1])
    path.write_bytes("\n".join(lines).encode("utf-8", "surrogateescape"))


def without_line(path: Path, lineno: int, dest: Path) -> Path:
    lines = path.read_bytes().split(b"\n")
    del lines[lineno - 1]
    dest.mkdir()
    (dest / path.name).write_bytes(b"\n".join(lines))
    return dest / path.name


@pytest.mark.parametrize("name, lineno, edit, what", DAMAGE)
def test_a_damaged_line_is_the_same_problem_to_both(folder, tmp_path, name, lineno, edit, what):
    path = folder / name
    damage(path, lineno, edit)
    with pytest.raises(ValueError) as refused:
        task_reads(path)
    message = str(refused.value)
    assert message.startswith(f"{path}: line {lineno}: ") and what in message
    analysis, problems = analysis_reads(folder, name)
    # The analysis names the same line for the same reason, and keeps every other row.
    assert f"1 row(s) could not be read and are left out (line {lineno}: " in problems
    assert message.split(f"line {lineno}: ", 1)[1] in problems
    rest = task_reads(without_line(path, lineno, tmp_path / "mended"))
    assert_same_columns(rest, analysis, (TICKS if name == TICKS.file else TRIALS).names)


@pytest.mark.parametrize("name", ["ticks.csv", "trials.csv"])
def test_a_cut_off_last_line_is_the_same_line_to_both(folder, tmp_path, name):
    path = folder / name
    data = path.read_bytes()
    path.write_bytes(data[:-9])
    n = data.count(b"\n")
    with pytest.raises(ValueError, match=rf"{name}: line {n}: .*truncated"):
        task_reads(path)
    analysis, problems = analysis_reads(folder, name)
    assert f"line {n} is cut off" in problems
    (tmp_path / "mended").mkdir()
    mended = tmp_path / "mended" / name
    mended.write_bytes(data[: data.rfind(b"\n", 0, len(data) - 9) + 1])
    rest = task_reads(mended)
    assert_same_columns(rest, analysis, (TICKS if name == TICKS.file else TRIALS).names)


def test_several_damaged_lines_the_task_names_the_first(folder):
    path = folder / TRIALS.file
    damage(path, 4, _replace_field(TRIALS.file, "completed", "yes"))
    damage(path, 2, _replace_field(TRIALS.file, "trial", "-1"))
    with pytest.raises(ValueError, match=r"trials\.csv: line 2: column trial: must be a whole"):
        logs.read_trials(path)
    _, problems = analysis_reads(folder, TRIALS.file)
    assert "2 row(s)" in problems and "line 2: column trial" in problems
    assert "line 4: column completed: must be 0 or 1, got 'yes'" in problems


def test_an_older_trials_log_is_read_by_the_analysis_and_refused_for_appending(folder):
    # Written before the reach-phase columns: the analysis reads it, the task will not append.
    path = folder / TRIALS.file
    lines = path.read_text().split("\n")
    path.write_text("\n".join(",".join(line.split(",")[:-2]) for line in lines[:-1]) + "\n")
    table = read_table(path, TRIALS)
    assert table.absent == ("reach_path_length", "raw_reach_path_length") and not table.problems
    assert np.isnan(table.columns["reach_path_length"]).all() and len(table) == 4
    with pytest.raises(ValueError, match=r"trials\.csv: line 1: bad header"):
        logs.read_trials(path)


def test_a_byte_order_mark_and_windows_line_endings_read_the_same(folder):
    path = folder / TICKS.file
    before = logs.read_ticks(path)
    path.write_bytes(b"\xef\xbb\xbf" + path.read_bytes().replace(b"\n", b"\r\n"))
    assert_same_columns(before, logs.read_ticks(path), TICKS.names)
    analysis, problems = analysis_reads(folder, TICKS.file)
    assert problems == ""
    assert_same_columns(before, analysis, TICKS.names)


# -- the writer and the reader agree on every value ---------------------------------------

finite = st.floats(allow_nan=False, allow_infinity=False)
clock = st.floats(-1e9, 1e9)  # seconds: a difference of two must stay finite
xyz = st.tuples(finite, finite, finite)
tick = st.tuples(clock, st.none() | xyz, xyz, st.sampled_from(STATES), st.booleans())
trial = st.fixed_dictionaries(
    {
        "phase": st.sampled_from(logs.PHASES),
        "target_id": st.integers(0, N_TARGETS - 1),
        "ticks": st.lists(tick, min_size=0, max_size=5),
        "completed": st.booleans(),
        "time_to_first_reach": st.none() | finite,
        "time_to_complete": finite,
        "paths": st.tuples(finite, finite, finite, finite),
        "start": clock,
    }
)


@settings(max_examples=40, deadline=None)
@given(
    participant=st.from_regex(r"[A-Za-z0-9][A-Za-z0-9_.-]{0,12}", fullmatch=True),
    trials=st.lists(trial, min_size=0, max_size=6),
)
def test_what_the_writer_writes_reads_back_exactly(participant, trials):
    expected_ticks: dict[str, list] = {c: [] for c in TICKS.names}
    expected_trials: dict[str, list] = {c: [] for c in TRIALS.names}
    with tempfile.TemporaryDirectory() as tmp:
        with LogWriter(tmp) as w:
            for n, tr in enumerate(trials):
                k = key(tr["phase"], n, tr["target_id"], participant)
                ttc = tr["time_to_complete"] if tr["completed"] else None
                w.commit_trial(
                    k,
                    tr["ticks"],
                    start=tr["start"],
                    completed=tr["completed"],
                    time_to_first_reach=tr["time_to_first_reach"],
                    time_to_complete=ttc,
                    path_length=tr["paths"][0],
                    raw_path_length=tr["paths"][1],
                    reach_path_length=tr["paths"][2],
                    raw_reach_path_length=tr["paths"][3],
                )
                head = (participant, k.phase, k.condition, n, k.target_id, *k.target)
                for t, raw, cmd, state, fault in tr["ticks"]:
                    raw = raw if raw is not None else (math.nan,) * 3
                    row = (*head, t - tr["start"], *raw, *cmd, state, int(fault))
                    for c, v in zip(TICKS.names, row):
                        expected_ticks[c].append(v)
                none = math.nan
                results = (
                    int(tr["completed"]),
                    none if tr["time_to_first_reach"] is None else tr["time_to_first_reach"],
                    none if ttc is None else ttc,
                    *tr["paths"],
                )
                for c, v in zip(TRIALS.names, (*head, *results)):
                    expected_trials[c].append(v)
        task_ticks = logs.read_ticks(Path(tmp) / TICKS.file)
        task_trials = logs.read_trials(Path(tmp) / TRIALS.file)
        study = load_study(tmp)
        analysis_ticks = study.ticks()
    assert analysis_ticks is not None
    assert not [p for p in study.problems if p.what in (TICKS.file, TRIALS.file)]
    analysed = np.isin(np.array(expected_trials["phase"], dtype=str), ("baseline", "ADR", "ADR_s"))
    for c in TICKS.names:
        want = np.array(expected_ticks[c], dtype=task_ticks[c].dtype)
        np.testing.assert_array_equal(task_ticks[c], want, err_msg=c)
        np.testing.assert_array_equal(analysis_ticks[c], want, err_msg=c)
    for c in TRIALS.names:
        want = np.array(expected_trials[c], dtype=task_trials[c].dtype)
        np.testing.assert_array_equal(task_trials[c], want, err_msg=c)
        got = study.trials[c]
        np.testing.assert_array_equal(got.astype(want.dtype), want[analysed], err_msg=c)
