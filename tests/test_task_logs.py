"""Logs: columns, round trip, clear errors for damaged files, repair of an interrupted trial."""

import math
import os

import numpy as np
import pytest

from adr.task import logs
from adr.task.logs import TICK_COLUMNS, TRIAL_COLUMNS, LogWriter, TrialKey

KEY = TrialKey("P01", "baseline", "noADR", 0, 62, (0.0, 0.0, 0.0))
KEY2 = TrialKey("P01", "baseline", "noADR", 1, 0, (-0.8, -0.8, -0.8))


def ticks(n, start=10.0):
    out = [(start - 1 / 60, [0.2, 0.0, 0.0], [0.2, 0.0, 0.0], "waiting_neutral", False)]
    for k in range(n):
        out.append(
            (
                start + k / 60,
                None if k == 1 else [0.0, 0.0, 0.0],
                [0.0, 0.0, 0.0],
                "done" if k == n - 1 else "holding",  # a trial ends on its final state
                k == 1,
            )
        )
    return out


def commit(w, key, n=3, completed=True):
    w.commit_trial(
        key,
        ticks(n),
        start=10.0,
        completed=completed,
        time_to_first_reach=0.0,
        time_to_complete=2.0 if completed else None,
        path_length=0.5,
        raw_path_length=0.25,
        reach_path_length=0.3,
        raw_reach_path_length=0.2,
    )


def test_columns_are_the_contracts():
    assert ",".join(TICK_COLUMNS) == (
        "participant,phase,condition,trial,target_id,target_x,target_y,target_z,t,raw_x,raw_y,"
        "raw_z,cmd_x,cmd_y,cmd_z,state,fault"
    )
    assert ",".join(TRIAL_COLUMNS) == (
        "participant,phase,condition,trial,target_id,target_x,target_y,target_z,completed,"
        "time_to_first_reach,time_to_complete,path_length,raw_path_length,reach_path_length,"
        "raw_reach_path_length"
    )


def test_written_trials_read_back(tmp_path):
    with LogWriter(tmp_path) as w:
        commit(w, KEY, n=3)
        commit(w, KEY2, n=2, completed=False)
    tk = logs.read_ticks(tmp_path / "ticks.csv")
    tr = logs.read_trials(tmp_path / "trials.csv")
    assert list(tk) == list(TICK_COLUMNS) and list(tr) == list(TRIAL_COLUMNS)
    assert len(tk["t"]) == 4 + 3 and len(tr["trial"]) == 2
    np.testing.assert_allclose(tk["t"][:4], [-1 / 60, 0.0, 1 / 60, 2 / 60])
    assert math.isnan(tk["raw_x"][2]) and tk["fault"].tolist()[:4] == [0, 0, 1, 0]
    assert tk["state"][0] == "waiting_neutral"
    assert tr["completed"].tolist() == [1, 0]
    assert math.isnan(tr["time_to_complete"][1]) and tr["time_to_complete"][0] == 2.0
    assert tr["target_id"].tolist() == [62, 0]


def test_new_logs_have_only_the_header(tmp_path):
    LogWriter(tmp_path).close()
    assert len(logs.read_ticks(tmp_path / "ticks.csv")["t"]) == 0
    assert len(logs.read_trials(tmp_path / "trials.csv")["trial"]) == 0


def written(tmp_path):
    with LogWriter(tmp_path) as w:
        commit(w, KEY)
        commit(w, KEY2)
    return tmp_path / "ticks.csv", tmp_path / "trials.csv"


def edit_line(path, lineno, fn):
    lines = path.read_text().split("\n")
    lines[lineno - 1] = fn(lines[lineno - 1])
    path.write_text("\n".join(lines))


def test_truncated_log_names_the_file_and_line(tmp_path):
    tick_path, _ = written(tmp_path)
    data = tick_path.read_bytes()
    tick_path.write_bytes(data[:-7])
    n = data.count(b"\n")
    with pytest.raises(ValueError, match=rf"ticks\.csv: line {n}: .*truncated"):
        logs.read_ticks(tick_path)


def test_hand_edited_value_names_line_and_column(tmp_path):
    tick_path, trial_path = written(tmp_path)
    edit_line(tick_path, 3, lambda s: s.replace(",holding,", ",holdin,"))
    with pytest.raises(ValueError, match=r"ticks\.csv: line 3: column state: must be one of"):
        logs.read_ticks(tick_path)
    edit_line(trial_path, 2, lambda s: s.replace(",0.5,", ",half,"))
    with pytest.raises(
        ValueError,
        match=r"trials\.csv: line 2: column path_length: must be a "
        r"finite number, got 'half'",
    ):
        logs.read_trials(trial_path)


def test_row_with_missing_field_is_reported(tmp_path):
    tick_path, _ = written(tmp_path)
    edit_line(tick_path, 4, lambda s: s.rsplit(",", 1)[0])
    with pytest.raises(ValueError, match=r"line 4: 16 fields, expected 17"):
        logs.read_ticks(tick_path)


def test_bad_header_is_reported(tmp_path):
    _, trial_path = written(tmp_path)
    edit_line(trial_path, 1, lambda s: s.replace("completed", "complete"))
    with pytest.raises(ValueError, match=r"trials\.csv: line 1: bad header"):
        logs.read_trials(trial_path)


def test_target_that_does_not_match_its_id_is_reported(tmp_path):
    _, trial_path = written(tmp_path)
    edit_line(trial_path, 3, lambda s: s.replace(",-0.8,-0.8,-0.8,", ",-0.8,-0.4,-0.8,"))
    with pytest.raises(ValueError, match=r"line 3: target .* is not the position of target_id 0"):
        logs.read_trials(trial_path)


def test_condition_must_belong_to_the_phase(tmp_path):
    _, trial_path = written(tmp_path)
    edit_line(trial_path, 2, lambda s: s.replace(",noADR,", ",ADR,"))
    with pytest.raises(
        ValueError, match=r"line 2: condition ADR does not belong to phase baseline"
    ):
        logs.read_trials(trial_path)


def test_completed_needs_a_completion_time(tmp_path):
    _, trial_path = written(tmp_path)
    edit_line(trial_path, 2, lambda s: s.replace(",2.0,", ",,"))
    with pytest.raises(ValueError, match=r"line 2: completed is 1 but time_to_complete is empty"):
        logs.read_trials(trial_path)


def test_repair_drops_the_interrupted_trials_ticks_and_cut_lines(tmp_path):
    with LogWriter(tmp_path) as w:
        commit(w, KEY)
    tick_path, trial_path = tmp_path / "ticks.csv", tmp_path / "trials.csv"
    good_ticks, good_trials = tick_path.read_bytes(), trial_path.read_bytes()
    # The next trial's ticks got to disk, the last one cut off; its trial row half written.
    with open(tick_path, "a") as f:
        f.write(KEY2.prefix() + "0.0,0.0,0.0,0.0,0.0,0.0,0.0,reaching,0\n")
        f.write(KEY2.prefix() + "0.01,0.0,0.0,0.0,0.0,0.0,0.0,reach")
    with open(trial_path, "a") as f:
        f.write(KEY2.prefix() + "1,0.0,")
    added_ticks = tick_path.read_bytes()[len(good_ticks) :]
    added_trial = trial_path.read_bytes()[len(good_trials) :]
    dropped = logs.repair_logs(tmp_path)
    assert {k: dropped[k] for k in ("ticks_dropped", "trials_dropped", "interrupted")} == {
        "ticks_dropped": 2,
        "trials_dropped": 1,
        "interrupted": ("baseline", 1),
    }
    assert tick_path.read_bytes() == good_ticks and trial_path.read_bytes() == good_trials
    # What was removed is kept, byte for byte, in files named as backups.
    backups = {
        name.split(".backup-")[0]: (tmp_path / name).read_bytes() for name in dropped["backups"]
    }
    assert backups == {"ticks.csv": added_ticks, "trials.csv": added_trial}


def test_repair_leaves_whole_logs_alone(tmp_path):
    tick_path, trial_path = written(tmp_path)
    before = tick_path.read_bytes(), trial_path.read_bytes()
    assert logs.repair_logs(tmp_path) == {
        "ticks_dropped": 0,
        "trials_dropped": 0,
        "interrupted": None,
        "backups": [],
    }
    assert (tick_path.read_bytes(), trial_path.read_bytes()) == before


def test_repair_refuses_ticks_of_unlisted_trials_in_the_middle(tmp_path):
    tick_path, trial_path = written(tmp_path)
    lines = trial_path.read_text().split("\n")
    trial_path.write_text("\n".join([lines[0], lines[2], ""]))  # drop trial 0's row
    with pytest.raises(ValueError, match="does not list"):
        logs.repair_logs(tmp_path)


def test_json_is_written_whole_and_damage_is_reported(tmp_path):
    p = tmp_path / "s.json"
    logs.write_json(p, {"a": [1, 2]})
    assert logs.read_json(p) == {"a": [1, 2]}
    assert not [n for n in os.listdir(tmp_path) if n.endswith(".tmp")]
    p.write_text('{"a": [1,\n')
    with pytest.raises(ValueError, match=r"s\.json: line 2, column 1: not valid JSON"):
        logs.read_json(p)
